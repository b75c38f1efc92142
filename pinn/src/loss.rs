//! The composite PINN loss: data misfit + lambda_div * divergence + lambda_smooth * near-ground
//! dU_D/dz + lambda_taylor * frozen-advection residual + lambda_turbulence * the turbulent
//! part's mean square (with a mean branch), each term returned for the log.
//!
//! Frame, written out: x points north, y east, z UP (height), while the wind is (U_N, U_E, U_D)
//! with U_D positive DOWN. The vertical velocity along +z is w = -U_D, so
//!   div u = dU_N/dx_north + dU_E/dy_east + dw/dz_up = dU_N/dx + dU_E/dy - dU_D/dz.
//! (The paper writes "+ dU_D/dz"; that holds only with z pointing down.)

use burn::config::Config;
use burn::tensor::Tensor;
use serde::Serialize;

use crate::data::INPUT_COLUMNS;
use crate::model::WindPinn;

/// Weights and scales of the loss terms.
#[derive(Config, Debug)]
pub struct LossConfig {
    /// Weight of the mean squared (scaled) divergence.
    #[config(default = 1.0)]
    pub lambda_div: f64,
    /// Weight of the near-ground (dU_D/dz)^2 penalty.
    #[config(default = 0.1)]
    pub lambda_smooth: f64,
    /// The smoothness penalty applies below this height, m.
    #[config(default = 100.0)]
    pub smooth_below_m: f64,
    /// Weight of the Taylor frozen-advection residual of the turbulent part (0: off). On by
    /// default: on cross5, moderate, seed 7 (true wind observed) weight 1 cut metric (c) of the
    /// 4-D network from 0.661 / 0.357 / 0.021 to 0.351 / 0.251 / 0.016 m/s. Weight 10 beat 1 on
    /// the mean over four cross5 profile cases (seeds 1, 2, 3 with physics estimates, seed 7
    /// with `weights/default.bin`) in every component of (c) (pinn/docs/defaults.md, "Taylor weight").
    #[config(default = 10.0)]
    pub lambda_taylor: f64,
    /// Length that turns derivatives (per m) into m/s, so every term is in (m/s)^2: the
    /// divergence and dU_D/dz are multiplied by it, the Taylor residual (m/s^2) by it over the
    /// mean wind speed scale.
    #[config(default = 100.0)]
    pub length_m: f64,
    /// Weight of the mean squared turbulent part u' = U - M(z) at the collocation points, a
    /// finite-variance prior that returns the field to its mean profile away from the tracks
    /// (needs the model's mean branch; 0: off). Weight 10 cut the mean (c) over four cross5
    /// cases from 0.370 / 0.384 / 0.082 (no branch, no prior) to 0.273 / 0.294 / 0.020 m/s
    /// (pinn/docs/defaults.md, "Turbulence prior").
    #[config(default = 10.0)]
    pub lambda_turbulence: f64,
}

/// The tensors of one training step.
pub struct Batch {
    /// Input rows of the observations, [N, 6].
    pub data_x: Tensor<2>,
    /// Observed winds, [N, 3], m/s.
    pub data_y: Tensor<2>,
    /// Per-component weights 1/sigma^2 normalised to mean 1 (ones without sigmas), [N, 3].
    pub data_w: Tensor<2>,
    /// Input rows of the collocation points, [M, 6].
    pub colloc_x: Tensor<2>,
    /// 1 where a collocation point is below the smoothness height, else 0, [M, 1].
    pub colloc_low: Tensor<2>,
    /// Fraction of collocation points below the smoothness height (0 when none).
    pub low_fraction: f64,
    /// The mean horizontal wind (U_N, U_E) at each collocation point's height, [M, 2], m/s,
    /// that advects the turbulence in the Taylor residual.
    pub colloc_mean: Tensor<2>,
    /// Speed scale of the mean wind, m/s (for the Taylor residual's scaling).
    pub mean_speed: f64,
}

/// The loss terms of one step (unweighted) and their weighted total.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct LossTerms {
    /// Weighted mean squared data misfit, (m/s)^2 summed over components.
    pub data: f64,
    /// Mean squared divergence times length_m^2.
    pub div: f64,
    /// Mean squared (dU_D/dz length_m) below the threshold height.
    pub smooth: f64,
    /// Mean squared Taylor residual, scaled to (m/s)^2, summed over components.
    pub taylor: f64,
    /// Mean squared turbulent part, (m/s)^2 summed over components (0 without a mean branch).
    pub turbulence: f64,
    /// data + lambda_div div + lambda_smooth smooth + lambda_taylor taylor
    /// + lambda_turbulence turbulence.
    pub total: f64,
}

/// The loss of `model` on `batch`: the scalar to differentiate and its terms.
pub fn loss(
    model: &WindPinn,
    batch: &Batch,
    tangents: &[[f32; INPUT_COLUMNS]; 4],
    cfg: &LossConfig,
) -> (Tensor<1>, LossTerms) {
    let pred = model.forward(batch.data_x.clone());
    let data = ((pred - batch.data_y.clone()).square() * batch.data_w.clone())
        .sum_dim(1)
        .mean();

    let taylor_on = cfg.lambda_taylor > 0.0;
    let wrt: &[usize] = if taylor_on { &[0, 1, 2, 3] } else { &[0, 1, 2] };
    let jet = model.forward_jet(batch.colloc_x.clone(), tangents, wrt);
    let l = cfg.length_m;
    let (dx, dy, dz) = (&jet.d[0], &jet.d[1], &jet.d[2]);
    let div = dx.clone().narrow(1, 0, 1) + dy.clone().narrow(1, 1, 1) - dz.clone().narrow(1, 2, 1);
    let div = (div * l).square().mean();
    let du_d_dz = dz.clone().narrow(1, 2, 1) * l;
    let smooth = if batch.low_fraction > 0.0 {
        (du_d_dz.square() * batch.colloc_low.clone()).mean() / batch.low_fraction
    } else {
        div.clone() * 0.0
    };
    let mut total =
        data.clone() + div.clone() * cfg.lambda_div + smooth.clone() * cfg.lambda_smooth;
    let mut taylor_v = 0.0;
    if taylor_on {
        // dU'/dt + (U_mean . grad) U' = 0 with U_mean(z) steady and horizontal: U' and U share
        // their t, x, y derivatives.
        let um_n = batch.colloc_mean.clone().narrow(1, 0, 1);
        let um_e = batch.colloc_mean.clone().narrow(1, 1, 1);
        let r = jet.d[3].clone() + dx.clone() * um_n + dy.clone() * um_e;
        let scale = l / batch.mean_speed.max(0.5);
        let taylor = (r * scale).square().sum_dim(1).mean();
        taylor_v = scalar(&taylor);
        total = total + taylor * cfg.lambda_taylor;
    }
    let mut turbulence_v = 0.0;
    if let (true, Some(u)) = (cfg.lambda_turbulence > 0.0, &jet.turbulent) {
        let turbulence = u.clone().square().sum_dim(1).mean();
        turbulence_v = scalar(&turbulence);
        total = total + turbulence * cfg.lambda_turbulence;
    }
    let terms = LossTerms {
        data: scalar(&data),
        div: scalar(&div),
        smooth: scalar(&smooth),
        taylor: taylor_v,
        turbulence: turbulence_v,
        total: scalar(&total),
    };
    (total, terms)
}

fn scalar(t: &Tensor<1>) -> f64 {
    t.clone().into_scalar::<f32>() as f64
}

/// The divergence dU_N/dx + dU_E/dy - dU_D/dz (per s) of `model` at input rows `x`.
pub fn divergence(
    model: &WindPinn,
    x: Tensor<2>,
    tangents: &[[f32; INPUT_COLUMNS]; 4],
) -> Tensor<2> {
    let jet = model.forward_jet(x, tangents, &[0, 1, 2]);
    jet.d[0].clone().narrow(1, 0, 1) + jet.d[1].clone().narrow(1, 1, 1)
        - jet.d[2].clone().narrow(1, 2, 1)
}
