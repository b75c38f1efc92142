//! Augmentation by rotating the horizontal frame about the vertical (the paper's airframe is
//! nearly symmetric in yaw: J_xx 0.078 vs J_yy 0.082, one C_d,xy), so every wind direction is
//! seen in training.
//!
//! A rotation by `psi` (positive from north towards east) maps every horizontal vector
//! `(x_n, x_e)` to `(c x_n - s x_e, s x_n + c x_e)`: the velocity, the acceleration, the position
//! error `(dn, de)` and the wind target together; the vertical components and the thrust command
//! are unchanged.
//!
//! Roll and pitch are not a vector and do not rotate as one. What rotates is the tilt: the
//! body z axis in NED, which at yaw 0 (the paper's controller holds yaw at zero, and the
//! features carry none) is `z_b = (cos(roll) sin(pitch), -sin(roll), cos(roll) cos(pitch))`.
//! Its horizontal part is rotated, and roll and pitch are recomputed from the rotated axis at
//! yaw 0: `pitch' = atan2(z_n', z_d)`, `roll' = atan2(-z_e', hypot(z_n', z_d))`. The thrust then
//! points along the rotated direction, so the drag balance, and with it the drag-inversion
//! estimate, rotate exactly (tested in `tests/augment.rs` through the core's `DragInversion`).

use estimator_core::{MAX_INPUTS, N_FEATURES};

/// Feature indices of the model order `vn ve vd an ae ad thrust_cmd roll pitch dn de`.
const VN: usize = 0;
const VE: usize = 1;
const AN: usize = 3;
const AE: usize = 4;
const ROLL: usize = 7;
const PITCH: usize = 8;
const DN: usize = 9;
const DE: usize = 10;

/// Pairs of features that rotate as horizontal vectors (north, east).
pub const HORIZONTAL_PAIRS: [(usize, usize); 3] = [(VN, VE), (AN, AE), (DN, DE)];
/// The tilt pair: pitch tilts the thrust north-south, roll east-west (`z_e = -sin(roll)`).
pub const TILT_PAIR: (usize, usize) = (PITCH, ROLL);
/// The hybrid's physics features `phys_n, phys_e` (after the 11): the drag inversion's wind,
/// which rotates as the wind does.
pub const PHYSICS_PAIR: (usize, usize) = (N_FEATURES, N_FEATURES + 1);

/// A rotation of the horizontal frame about the vertical by `psi` radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HorizontalRotation {
    cos: f64,
    sin: f64,
}

impl HorizontalRotation {
    /// Rotation by `psi` (rad), positive from north towards east.
    pub fn new(psi: f64) -> Self {
        Self {
            cos: psi.cos(),
            sin: psi.sin(),
        }
    }

    fn rotate(&self, n: f64, e: f64) -> (f64, f64) {
        (self.cos * n - self.sin * e, self.sin * n + self.cos * e)
    }

    /// The rotated features of one frame (model order).
    pub fn features(&self, f: &[f32; N_FEATURES]) -> [f32; N_FEATURES] {
        let mut out = *f;
        for (a, b) in HORIZONTAL_PAIRS {
            let (n, e) = self.rotate(f64::from(f[a]), f64::from(f[b]));
            out[a] = n as f32;
            out[b] = e as f32;
        }
        let (roll, pitch) = (f64::from(f[ROLL]), f64::from(f[PITCH]));
        let z_n = roll.cos() * pitch.sin();
        let z_e = -roll.sin();
        let z_d = roll.cos() * pitch.cos();
        let (z_n, z_e) = self.rotate(z_n, z_e);
        out[PITCH] = z_n.atan2(z_d) as f32;
        out[ROLL] = (-z_e).atan2(z_n.hypot(z_d)) as f32;
        out
    }

    /// The rotated input row: the 11 features as [`Self::features`], the physics wind as
    /// [`Self::wind`].
    pub fn row(&self, r: &[f32; MAX_INPUTS]) -> [f32; MAX_INPUTS] {
        let mut paper = [0.0f32; N_FEATURES];
        paper.copy_from_slice(&r[..N_FEATURES]);
        let paper = self.features(&paper);
        let phys = self.wind(&[r[N_FEATURES], r[N_FEATURES + 1], r[N_FEATURES + 2]]);
        let mut out = [0.0f32; MAX_INPUTS];
        out[..N_FEATURES].copy_from_slice(&paper);
        out[N_FEATURES..].copy_from_slice(&phys);
        out
    }

    /// The rotated wind (U_N, U_E, U_D).
    pub fn wind(&self, w: &[f32; 3]) -> [f32; 3] {
        let (n, e) = self.rotate(f64::from(w[0]), f64::from(w[1]));
        [n as f32, e as f32, w[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turn_maps_north_to_east() {
        let r = HorizontalRotation::new(std::f64::consts::FRAC_PI_2);
        let mut f = [0.0f32; N_FEATURES];
        f[VN] = 2.0;
        f[AN] = 0.5;
        f[DN] = -1.0;
        f[6] = 25.0;
        f[PITCH] = -0.1; // nose down: thrust tilted north
        let g = r.features(&f);
        assert!((g[VE] - 2.0).abs() < 1e-6 && g[VN].abs() < 1e-6);
        assert!((g[AE] - 0.5).abs() < 1e-6 && (g[DE] + 1.0).abs() < 1e-6);
        assert_eq!(g[6], 25.0);
        // Tilted east now: roll = -asin(z_e) with z_e = sin(-0.1) -> roll = 0.1.
        assert!(g[PITCH].abs() < 1e-6, "{}", g[PITCH]);
        assert!((g[ROLL] - 0.1).abs() < 1e-6, "{}", g[ROLL]);
        let w = r.wind(&[-5.0, 0.0, 0.3]);
        assert!(w[0].abs() < 1e-6 && (w[1] + 5.0).abs() < 1e-6 && w[2] == 0.3);
    }

    #[test]
    fn full_turn_is_identity() {
        let f = [
            0.3, -1.2, 0.1, 0.2, -0.4, 0.05, 24.0, 0.07, -0.11, 0.8, -0.6,
        ];
        let mut g = f;
        let r = HorizontalRotation::new(0.4 * std::f64::consts::PI);
        for _ in 0..5 {
            g = r.features(&g);
        }
        for (a, b) in f.iter().zip(&g) {
            assert!((a - b).abs() < 1e-5, "{f:?} vs {g:?}");
        }
    }
}
