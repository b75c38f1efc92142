//! The reconstruction network: an MLP from (x, y, z, t) plus Fourier features in t and z to
//! (U_N, U_E, U_D), with its input derivatives carried forward as tangents.
//!
//! burn 0.22 differentiates once (reverse mode, for the weights). The physics terms need
//! d(U)/d(x, y, z, t) inside that graph, so each layer carries the value and one tangent per
//! input coordinate as ordinary tensors in one batched forward: for h' = act(W h + b) the
//! tangent is act'(W h + b) * (W dh). The loss then differentiates through those tensors.
//!
//! Optionally the field is split U = M(z) + u'(x, y, z, t): a small height-only branch M for
//! the mean profile beside the full network for the turbulence u', so the loss can hold u' to
//! a finite variance (the prior that brings the field back to the profile where no vehicle
//! flew; an MLP alone extrapolates without one). M is either a small MLP of z and its Fourier
//! features or a Legendre polynomial of low degree in height: the mean wind of the boundary
//! layer is smooth over hundreds of metres while the turbulence decorrelates over about one
//! length scale, so a low-degree M averages the turbulence the swarm sampled at nearby
//! heights out of the profile (pinn/docs/defaults.md, "Smooth mean profile").

use burn::config::Config;
use burn::module::{Module, Param};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor, TensorData};

use crate::data::{INPUT_COLUMNS, Scaling};
use crate::power_law::{PowerLawProfile, power_law_jet};

/// A smooth activation (the physics terms differentiate it).
#[derive(Config, Debug, Copy, PartialEq, Eq)]
pub enum Activation {
    /// tanh.
    Tanh,
    /// x sigmoid(x) (SiLU / swish).
    Silu,
}

/// The height-only mean branch M(z): what the mean wind profile may look like.
#[derive(Config, Debug, Copy, PartialEq, Eq)]
pub enum MeanBranch {
    /// A small MLP of z and its Fourier features.
    Mlp {
        /// Hidden width (at least 1).
        width: usize,
        /// Hidden layers (0: a linear map of the features).
        depth: usize,
    },
    /// A Legendre polynomial in height; the output layer's bias is the P_0 term.
    Legendre {
        /// Degree (at least 1).
        degree: usize,
    },
    /// The paper's mean-wind model, a power law with linear veer (`crate::power_law`): the
    /// synthetic truth's own family (pinn/docs/defaults.md, "Power-law mean profile").
    PowerLaw,
}

impl MeanBranch {
    /// Parses the command line's spelling: `legendre:D`, `mlp:W` or `mlp:WxD` (depth 2 when
    /// left out), `power-law`; `none` is no branch.
    pub fn parse(s: &str) -> Result<Option<Self>, String> {
        let bad = |why: &str| {
            format!(
                "--mean-branch {s:?}: {why}; expected none, legendre:D (D >= 1), mlp:W or \
                 mlp:WxD (W >= 1), or power-law"
            )
        };
        let number = |v: &str, what: &str| {
            v.trim()
                .parse::<usize>()
                .map_err(|_| bad(&format!("{what} {v:?} is not a whole number")))
        };
        let (kind, arg) = s.split_once(':').unwrap_or((s, ""));
        let branch = match (kind.trim(), arg.trim()) {
            ("none", "") => None,
            ("power-law", "") => Some(Self::PowerLaw),
            ("legendre", d) if !d.is_empty() => Some(Self::Legendre {
                degree: number(d, "degree")?,
            }),
            ("mlp", a) if !a.is_empty() => {
                let (w, d) = a.split_once('x').unwrap_or((a, "2"));
                Some(Self::Mlp {
                    width: number(w, "width")?,
                    depth: number(d, "depth")?,
                })
            }
            _ => return Err(bad("unknown branch")),
        };
        branch.map(|b| b.check()).transpose().map_err(|e| bad(&e))?;
        Ok(branch)
    }

    /// Whether the branch can be built: a Legendre degree and an MLP width of at least 1.
    pub fn check(self) -> Result<Self, String> {
        match self {
            Self::Legendre { degree: 0 } => Err("a Legendre branch needs degree >= 1".into()),
            Self::Mlp { width: 0, .. } => Err("an MLP branch needs width >= 1".into()),
            b => Ok(b),
        }
    }

    /// The command line's spelling of `branch` (`none` for no branch).
    pub fn name(branch: Option<Self>) -> String {
        match branch {
            None => "none".into(),
            Some(Self::PowerLaw) => "power-law".into(),
            Some(Self::Legendre { degree }) => format!("legendre:{degree}"),
            Some(Self::Mlp { width, depth }) => format!("mlp:{width}x{depth}"),
        }
    }
}

/// Shape of the network.
#[derive(Config, Debug)]
pub struct PinnConfig {
    /// Hidden width.
    #[config(default = 64)]
    pub width: usize,
    /// Hidden layers.
    #[config(default = 4)]
    pub depth: usize,
    /// Hidden activation.
    #[config(default = "Activation::Tanh")]
    pub activation: Activation,
    /// Fourier modes k = 1..=n of sin/cos(2 pi k z / Z).
    #[config(default = 4)]
    pub z_modes: usize,
    /// Fourier modes k = 1..=n of sin/cos(2 pi k t / T).
    #[config(default = 2)]
    pub t_modes: usize,
    /// Whether the network sees time at all (false: a steady 3-D field).
    #[config(default = true)]
    pub use_time: bool,
    /// The height-only mean branch M(z) of U = M(z) + u' (None: U is one network). Any
    /// branch goes with the loss's turbulence prior (pinn/docs/defaults.md, "Turbulence
    /// prior"). Default: the cubic Legendre polynomial, the degree that scored best against the
    /// mean truth (pinn/docs/defaults.md, "Smooth mean profile").
    #[config(default = "Some(MeanBranch::Legendre { degree: 3 })")]
    pub mean: Option<MeanBranch>,
}

impl PinnConfig {
    /// Width of the feature vector the first layer reads.
    pub fn features(&self) -> usize {
        let t = usize::from(self.use_time);
        3 + t + 2 * self.z_modes + 2 * self.t_modes * t
    }

    /// Whether U = M(z) + u' (a mean branch of either kind).
    pub fn has_mean_branch(&self) -> bool {
        self.mean.is_some()
    }

    /// The polynomial branch's degree (0 for any other branch or none).
    pub fn legendre_degree(&self) -> usize {
        match self.mean {
            Some(MeanBranch::Legendre { degree }) => degree,
            _ => 0,
        }
    }

    /// A fresh network on `device` (weights drawn from the device's seeded generator).
    /// `wind_mean` and `wind_scale` set the output scaling: U = mean + scale * net.
    pub fn init(&self, wind_mean: [f64; 3], wind_scale: [f64; 3], device: &Device) -> WindPinn {
        let stack = |d_in: usize, width: usize, depth: usize| {
            let mut layers = Vec::with_capacity(depth + 1);
            let mut d_in = d_in;
            for _ in 0..depth {
                layers.push(LinearConfig::new(d_in, width).init(device));
                d_in = width;
            }
            layers.push(LinearConfig::new(d_in, 3).init(device));
            layers
        };
        let layers = stack(self.features(), self.width, self.depth);
        // The mean branch reads z and its Fourier features only, or the Legendre
        // polynomials P_1..P_d of height (the output layer's bias is the P_0 term).
        let mean_layers = match self.mean {
            None | Some(MeanBranch::PowerLaw) => Vec::new(),
            Some(MeanBranch::Mlp { width, depth }) => stack(1 + 2 * self.z_modes, width, depth),
            Some(MeanBranch::Legendre { degree }) => stack(degree, 0, 0),
        };
        // A calm placeholder until `start_mean_at_power_law` sets the fitted profile.
        let power_law = (self.mean == Some(MeanBranch::PowerLaw))
            .then(|| Param::from_tensor(Tensor::from_floats([0.0f32, 0.2, 0.0, 0.0, 0.0], device)));
        WindPinn {
            layers,
            mean_layers,
            mean_degree: self.legendre_degree(),
            power_law,
            height_scaling: [0.0, 1.0],
            activation: self.activation,
            z_modes: self.z_modes,
            t_modes: self.t_modes,
            use_time: self.use_time,
            wind_mean: wind_mean.map(|v| v as f32),
            wind_scale: wind_scale.map(|v| v as f32),
        }
    }
}

/// The wind-field network.
#[derive(Module, Debug)]
pub struct WindPinn {
    layers: Vec<Linear>,
    /// The height-only mean branch M(z) (empty: none).
    mean_layers: Vec<Linear>,
    /// Above 0: the mean branch is one linear layer over Legendre polynomials of this degree.
    mean_degree: usize,
    /// The power-law mean branch's parameters (`crate::power_law`), when it is the branch.
    power_law: Option<Param<Tensor<1>>>,
    /// Height scaling (mean, std) of the standardised height, m: the power law needs metres.
    #[module(skip)]
    height_scaling: [f32; 2],
    #[module(skip)]
    activation: Activation,
    z_modes: usize,
    t_modes: usize,
    use_time: bool,
    #[module(skip)]
    wind_mean: [f32; 3],
    #[module(skip)]
    wind_scale: [f32; 3],
}

/// The network's output and, where asked for, its derivatives.
pub struct Jet {
    /// (U_N, U_E, U_D) per point, [N, 3], m/s.
    pub value: Tensor<2>,
    /// d(U_N, U_E, U_D)/d(coordinate k) per point, [N, 3], for the coordinates asked for
    /// (0 north, 1 east, 2 height up, 3 t), per m or per s.
    pub d: Vec<Tensor<2>>,
    /// The turbulent part u' = U - M(z) per point, [N, 3], m/s, where the network has a mean
    /// branch.
    pub turbulent: Option<Tensor<2>>,
}

/// Network input rows of `points` (north, east, height, t) as a [N, 6] tensor.
pub fn input_tensor(scaling: &Scaling, points: &[[f64; 4]], device: &Device) -> Tensor<2> {
    let rows: Vec<f32> = points
        .iter()
        .flat_map(|p| scaling.input(p[0], p[1], p[2], p[3]))
        .collect();
    Tensor::from_data(TensorData::new(rows, [points.len(), INPUT_COLUMNS]), device)
}

impl WindPinn {
    /// The wind at input rows `x` ([N, 6], from [`input_tensor`]).
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.forward_jet(x, &[[0.0; INPUT_COLUMNS]; 4], &[]).value
    }

    /// The wind and its derivatives along the coordinates `wrt` (indices into
    /// `Scaling::input_tangents`), in one batched forward.
    pub fn forward_jet(
        &self,
        x: Tensor<2>,
        tangents: &[[f32; INPUT_COLUMNS]; 4],
        wrt: &[usize],
    ) -> Jet {
        let [n, _] = x.dims();
        let device = x.device();
        let k = wrt.len();
        let features = self.features(x, tangents, wrt, &device);
        let mut h = self.mlp(&self.layers, features.clone(), k, n);
        let mean = Tensor::<1>::from_floats(self.wind_mean, &device).reshape([1, 3]);
        let scale = Tensor::<1>::from_floats(self.wind_scale, &device).reshape([1, 3]);
        let mut turbulent = None;
        if let Some(p) = &self.power_law {
            turbulent = Some(h.clone().narrow(0, 0, 1).reshape([n, 3]) * scale.clone());
            h = h + power_law_jet(
                p.val(),
                features.narrow(2, 2, 1),
                self.height_scaling,
                mean.clone(),
                scale.clone(),
            );
        } else if !self.mean_layers.is_empty() {
            turbulent = Some(h.clone().narrow(0, 0, 1).reshape([n, 3]) * scale.clone());
            let z_features = if self.mean_degree > 0 {
                legendre(features.narrow(2, 2, 1), self.mean_degree)
            } else {
                // Feature columns: x, y, z, (t), sin(z) x m, cos(z) x m, ...
                let n_lin = 3 + usize::from(self.use_time);
                let mut z_features = vec![features.clone().narrow(2, 2, 1)];
                if self.z_modes > 0 {
                    z_features.push(features.narrow(2, n_lin, 2 * self.z_modes));
                }
                Tensor::cat(z_features, 2)
            };
            h = h + self.mlp(&self.mean_layers, z_features, k, n);
        }
        let value = h.clone().narrow(0, 0, 1).reshape([n, 3]) * scale.clone() + mean;
        let d = (0..k)
            .map(|j| h.clone().narrow(0, 1 + j, 1).reshape([n, 3]) * scale.clone())
            .collect();
        Jet {
            value,
            d,
            turbulent,
        }
    }

    /// A polynomial mean branch set to the weighted least-squares profile of the
    /// observations: `z_scaled` is each observation's standardised height (the input row's
    /// column 2), `wind` its wind (m/s), `weight` its per-component weight. Adam then starts
    /// from the swarm's smooth profile: its decaying steps move a dozen coefficients too
    /// slowly to reach it in a run's budget, and the turbulent part, which can, is what the
    /// prior holds down. Unchanged for an MLP branch or none.
    pub fn start_mean_at_profile(
        mut self,
        z_scaled: &[f32],
        wind: &[[f64; 3]],
        weight: &[[f64; 3]],
    ) -> Self {
        let d = self.mean_degree;
        let Some(layer) = self.mean_layers.first() else {
            return self;
        };
        if d == 0 {
            return self;
        }
        let device = layer.weight.val().device();
        let basis: Vec<Vec<f64>> = z_scaled
            .iter()
            .map(|z| legendre_values(f64::from(*z) / 3f64.sqrt(), d))
            .collect();
        let mut w = vec![0f32; d * 3];
        let mut b = [0f32; 3];
        for c in 0..3 {
            let rows = basis.iter().zip(wind).zip(weight).map(|((p, u), wt)| {
                let y = (u[c] - f64::from(self.wind_mean[c])) / f64::from(self.wind_scale[c]);
                (p.as_slice(), y, wt[c])
            });
            if let Some(coef) = weighted_least_squares(rows, d + 1) {
                b[c] = coef[0] as f32;
                for j in 1..=d {
                    w[(j - 1) * 3 + c] = coef[j] as f32;
                }
            }
        }
        self.mean_layers[0] = Linear {
            weight: Param::from_tensor(Tensor::from_data(TensorData::new(w, [d, 3]), &device)),
            bias: Some(Param::from_tensor(Tensor::from_floats(b, &device))),
        };
        self
    }

    /// A power-law mean branch set to `fit`, the weighted least-squares power law through the
    /// observations (`PowerLawProfile::fit`); `height_scaling` is the input's (mean, std) of
    /// height, m. Unchanged for any other branch; with no fit (too little to go on) the calm
    /// placeholder stays and Adam starts there.
    pub fn start_mean_at_power_law(
        mut self,
        height_scaling: [f64; 2],
        fit: Option<&PowerLawProfile>,
    ) -> Self {
        self.height_scaling = height_scaling.map(|v| v as f32);
        let (Some(old), Some(fit)) = (&self.power_law, fit) else {
            return self;
        };
        let device = old.val().device();
        let values = fit.to_array();
        self.power_law = Some(Param::from_tensor(Tensor::from_floats(values, &device)));
        self
    }

    /// The power-law branch's parameters, where it is the branch.
    pub fn power_law_profile(&self) -> Option<PowerLawProfile> {
        let p = self
            .power_law
            .as_ref()?
            .val()
            .into_data()
            .try_to_vec::<f32>()
            .ok()?;
        let v = |i: usize| f64::from(p[i]);
        Some(PowerLawProfile {
            u_ref: v(0),
            alpha: v(1),
            gamma0: v(2),
            veer_per_km: v(3),
            u_d: v(4),
        })
    }

    /// One stack of layers over stacked values and tangents [1 + k, n, F]: the linear output
    /// layer's [1 + k, n, 3].
    fn mlp(&self, layers: &[Linear], mut h: Tensor<3>, k: usize, n: usize) -> Tensor<3> {
        let last = layers.len() - 1;
        for (i, layer) in layers.iter().enumerate() {
            let [_, _, d_in] = h.dims();
            let w = layer.weight.val();
            let d_out = w.dims()[1];
            let a = h
                .reshape([(1 + k) * n, d_in])
                .matmul(w)
                .reshape([1 + k, n, d_out]);
            let mut value = a.clone().narrow(0, 0, 1);
            if let Some(b) = &layer.bias {
                value = value + b.val().reshape([1, 1, d_out]);
            }
            if i == last {
                return if k > 0 {
                    Tensor::cat(vec![value, a.narrow(0, 1, k)], 0)
                } else {
                    value
                };
            }
            let (v, slope) = self.activate(value);
            h = if k > 0 {
                Tensor::cat(vec![v, a.narrow(0, 1, k) * slope], 0)
            } else {
                v
            };
        }
        h
    }

    /// act(a) and act'(a).
    fn activate(&self, a: Tensor<3>) -> (Tensor<3>, Tensor<3>) {
        match self.activation {
            Activation::Tanh => {
                let v = a.tanh();
                let slope = v.clone().square().neg() + 1.0;
                (v, slope)
            }
            Activation::Silu => {
                let s = sigmoid(a.clone());
                let v = a.clone() * s.clone();
                // d/da (a s) = s (1 + a (1 - s)).
                let slope = s.clone() * ((s.neg() + 1.0) * a + 1.0);
                (v, slope)
            }
        }
    }

    /// The feature vector [x_s, y_s, z_s, (t_s), sin/cos(2 pi k z/Z), (sin/cos(2 pi k t/T))]
    /// and its tangents, stacked [1 + K, N, F].
    fn features(
        &self,
        x: Tensor<2>,
        tangents: &[[f32; INPUT_COLUMNS]; 4],
        wrt: &[usize],
        device: &Device,
    ) -> Tensor<3> {
        let [n, _] = x.dims();
        let n_lin = 3 + usize::from(self.use_time);
        let lin = x.clone().narrow(1, 0, n_lin);
        let modes = |m: usize| {
            let k: Vec<f32> = (1..=m)
                .map(|k| 2.0 * std::f32::consts::PI * k as f32)
                .collect();
            Tensor::<1>::from_floats(k.as_slice(), device).reshape([1, m])
        };
        // (column of x, number of modes) for each Fourier block.
        let mut blocks = vec![(4usize, self.z_modes)];
        if self.use_time {
            blocks.push((5, self.t_modes));
        }
        let mut parts = vec![lin];
        let mut trig = Vec::new();
        for &(col, m) in blocks.iter().filter(|(_, m)| *m > 0) {
            let omega = modes(m);
            let phase = x.clone().narrow(1, col, 1) * omega.clone();
            let (s, c) = (phase.clone().sin(), phase.cos());
            parts.push(s.clone());
            parts.push(c.clone());
            trig.push((col, omega, s, c));
        }
        let value = Tensor::cat(parts, 1).unsqueeze_dim::<3>(0);
        if wrt.is_empty() {
            return value;
        }
        let mut stacked = vec![value];
        for &j in wrt {
            let t = &tangents[j];
            let lin_t: Vec<f32> = t[..n_lin].to_vec();
            let mut parts = vec![
                Tensor::<1>::from_floats(lin_t.as_slice(), device)
                    .reshape([1, n_lin])
                    .repeat_dim(0, n),
            ];
            for (col, omega, s, c) in &trig {
                // d sin(w u) = w cos(w u) du, d cos(w u) = -w sin(w u) du.
                let du = omega.clone() * t[*col];
                parts.push(c.clone() * du.clone());
                parts.push(s.clone().neg() * du);
            }
            stacked.push(Tensor::cat(parts, 1).unsqueeze_dim::<3>(0));
        }
        Tensor::cat(stacked, 0)
    }
}

/// Legendre polynomials P_1..P_d of the height, [1 + K, N, d] (value, then tangents), from the
/// standardised height z_s and its tangents [1 + K, N, 1]. The height is standardised over a
/// uniform domain, z_s in [-sqrt 3, sqrt 3], so zeta = z_s / sqrt 3 spans [-1, 1], where the
/// polynomials are orthogonal and bounded by 1. Bonnet's recurrence, differentiated:
/// (n + 1) P_{n+1} = (2n + 1) zeta P_n - n P_{n-1}, and the same for the tangents with the
/// product rule.
fn legendre(z_s: Tensor<3>, degree: usize) -> Tensor<3> {
    let [k1, n, _] = z_s.dims();
    let zeta = z_s / 3f32.sqrt();
    let value = zeta.clone().narrow(0, 0, 1);
    let tangent = (k1 > 1).then(|| zeta.narrow(0, 1, k1 - 1));
    // (P_{n-1}, P_n) as values and tangents; P_0 = 1 with no tangent.
    let mut prev = (value.ones_like(), tangent.as_ref().map(|t| t.zeros_like()));
    let mut cur = (value.clone(), tangent.clone());
    let mut columns = vec![stack_jet(&cur)];
    for m in 1..degree {
        let m = m as f32;
        let a = (2.0 * m + 1.0) / (m + 1.0);
        let b = m / (m + 1.0);
        let next_value = value.clone() * cur.0.clone() * a - prev.0.clone() * b;
        let next_tangent = match (&tangent, &cur.1, &prev.1) {
            (Some(dz), Some(dc), Some(dp)) => {
                Some((dz.clone() * cur.0.clone() + dc.clone() * value.clone()) * a - dp.clone() * b)
            }
            _ => None,
        };
        prev = cur;
        cur = (next_value, next_tangent);
        columns.push(stack_jet(&cur));
    }
    let out = Tensor::cat(columns, 2);
    debug_assert_eq!(out.dims(), [k1, n, degree]);
    out
}

/// A value [1, N, 1] and its tangents [K, N, 1] stacked into [1 + K, N, 1].
fn stack_jet((value, tangent): &(Tensor<3>, Option<Tensor<3>>)) -> Tensor<3> {
    match tangent {
        Some(t) => Tensor::cat(vec![value.clone(), t.clone()], 0),
        None => value.clone(),
    }
}

/// P_0..P_d at `zeta` (Bonnet's recurrence, as `legendre`).
pub fn legendre_values(zeta: f64, degree: usize) -> Vec<f64> {
    let mut p = vec![1.0, zeta];
    for m in 1..degree {
        let m = m as f64;
        let next = ((2.0 * m + 1.0) * zeta * p[p.len() - 1] - m * p[p.len() - 2]) / (m + 1.0);
        p.push(next);
    }
    p.truncate(degree + 1);
    p
}

/// Coefficients a minimising sum w (a . basis - y)^2 over (basis, y, w) rows of `n` basis
/// values each, by the normal equations with partial pivoting; None when they are singular
/// (fewer distinct heights than coefficients, or no weight). For the few coefficients of a
/// profile fit; not for large or ill-conditioned systems.
pub fn weighted_least_squares<'a>(
    rows: impl Iterator<Item = (&'a [f64], f64, f64)>,
    n: usize,
) -> Option<Vec<f64>> {
    let mut a = vec![vec![0.0; n + 1]; n];
    for (p, y, w) in rows {
        for r in 0..n {
            for c in 0..n {
                a[r][c] += w * p[r] * p[c];
            }
            a[r][n] += w * p[r] * y;
        }
    }
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, piv);
        let pivot = a[col].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / pivot[col];
                for (x, p) in row.iter_mut().zip(&pivot).skip(col) {
                    *x -= f * p;
                }
            }
        }
    }
    Some(
        a.iter()
            .enumerate()
            .map(|(r, row)| row[n] / row[r])
            .collect(),
    )
}
