//! Z-score normalisation of the 11 features and inverse normalisation of the 3 wind outputs.

use crate::frame::{N_FEATURES, WindNed};

/// Number of model outputs (U_N, U_E, U_D).
pub const N_OUTPUTS: usize = 3;

/// Dataset statistics the model was trained with (the paper's mu_X, sigma_X, mu_y, sigma_y).
///
/// Stored in the weight blob header; validated finite with positive deviations on load.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NormStats {
    /// Mean of each feature, model order.
    pub feature_mean: [f32; N_FEATURES],
    /// Standard deviation of each feature (> 0).
    pub feature_std: [f32; N_FEATURES],
    /// Mean of the targets (U_N, U_E, U_D), m/s.
    pub target_mean: [f32; N_OUTPUTS],
    /// Standard deviation of the targets (> 0), m/s.
    pub target_std: [f32; N_OUTPUTS],
}

impl NormStats {
    /// Statistics that leave values unchanged (mean 0, deviation 1).
    pub const IDENTITY: Self = Self {
        feature_mean: [0.0; N_FEATURES],
        feature_std: [1.0; N_FEATURES],
        target_mean: [0.0; N_OUTPUTS],
        target_std: [1.0; N_OUTPUTS],
    };

    /// Normalises one frame's features: `(x - mean) / std`, as the trainer does in `f32`.
    pub fn normalise_into(&self, features: &[f32; N_FEATURES], out: &mut [f32]) {
        let stats = self.feature_mean.iter().zip(&self.feature_std);
        for ((o, x), (m, s)) in out.iter_mut().zip(features).zip(stats) {
            *o = (*x - *m) / *s;
        }
    }

    /// Maps a normalised model output back to m/s: `y * std + mean`.
    pub fn denormalise(&self, y: [f32; N_OUTPUTS]) -> WindNed {
        let [n, e, d] = y;
        let [mn, me, md] = self.target_mean;
        let [sn, se, sd] = self.target_std;
        WindNed::new(n * sn + mn, e * se + me, d * sd + md)
    }

    /// Index (features 0..11, then targets 11..14) of the first statistic that is not finite
    /// or whose deviation is not strictly positive.
    pub fn first_invalid(&self) -> Option<usize> {
        let means = self.feature_mean.iter().chain(&self.target_mean);
        let stds = self.feature_std.iter().chain(&self.target_std);
        means
            .zip(stds)
            .position(|(m, s)| !m.is_finite() || !s.is_finite() || *s <= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalise_and_denormalise() {
        let mut s = NormStats::IDENTITY;
        s.feature_mean[6] = 25.0;
        s.feature_std[6] = 2.0;
        s.target_mean = [1.0, -1.0, 0.0];
        s.target_std = [2.0, 2.0, 0.5];
        let mut f = [0.0; N_FEATURES];
        f[6] = 29.0;
        let mut out = [0.0; N_FEATURES];
        s.normalise_into(&f, &mut out);
        assert_eq!(out[6], 2.0);
        assert_eq!(s.denormalise([1.0, 1.0, 2.0]), WindNed::new(3.0, 1.0, 1.0));
        assert_eq!(s.first_invalid(), None);
        s.target_std[2] = 0.0;
        assert_eq!(s.first_invalid(), Some(13));
        s.feature_mean[1] = f32::NAN;
        assert_eq!(s.first_invalid(), Some(1));
    }
}
