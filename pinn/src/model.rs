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
//! flew; an MLP alone extrapolates without one).

use burn::config::Config;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor, TensorData};

use crate::data::{INPUT_COLUMNS, Scaling};

/// A smooth activation (the physics terms differentiate it).
#[derive(Config, Debug, Copy, PartialEq, Eq)]
pub enum Activation {
    /// tanh.
    Tanh,
    /// x sigmoid(x) (SiLU / swish).
    Silu,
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
    /// Width of the height-only mean branch M(z) (0: no branch, U is one network). On by
    /// default with the loss's turbulence prior (pinn/README.md, "Turbulence prior").
    #[config(default = 32)]
    pub mean_width: usize,
    /// Hidden layers of the mean branch.
    #[config(default = 2)]
    pub mean_depth: usize,
}

impl PinnConfig {
    /// Width of the feature vector the first layer reads.
    pub fn features(&self) -> usize {
        let t = usize::from(self.use_time);
        3 + t + 2 * self.z_modes + 2 * self.t_modes * t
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
        // The mean branch reads z and its Fourier features only.
        let mean_layers = match self.mean_width {
            0 => Vec::new(),
            w => stack(1 + 2 * self.z_modes, w, self.mean_depth),
        };
        WindPinn {
            layers,
            mean_layers,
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
        if !self.mean_layers.is_empty() {
            turbulent = Some(h.clone().narrow(0, 0, 1).reshape([n, 3]) * scale.clone());
            // Feature columns: x, y, z, (t), sin(z) x m, cos(z) x m, ...
            let n_lin = 3 + usize::from(self.use_time);
            let mut z_features = vec![features.clone().narrow(2, 2, 1)];
            if self.z_modes > 0 {
                z_features.push(features.narrow(2, n_lin, 2 * self.z_modes));
            }
            let z_features = Tensor::cat(z_features, 2);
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
