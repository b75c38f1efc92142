//! The paper's error measures, per wind component: RMSE and relative error.

use crate::atmosphere::WindNed;
use crate::ned::{wind_of, wind_vector};
use nalgebra::Vector3;
use serde::Serialize;

/// Errors of an estimate against a reference, per wind component (N, E, D).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ComponentErrors {
    /// RMSE_k = sqrt(mean((est - ref)^2)), m/s.
    #[serde(with = "crate::ned::ned_array")]
    pub rmse: WindNed<f64>,
    /// RE_k = mean|est - ref| / mean|ref| x 100, percent (the paper's relative error).
    #[serde(with = "crate::ned::ned_array")]
    pub relative_error_pct: WindNed<f64>,
    /// RMSE of the whole vector, sqrt(mean(|est - ref|^2)), m/s.
    pub rmse_vector: f64,
    /// Number of samples.
    pub samples: usize,
}

/// Accumulates paired samples of estimate and reference.
#[derive(Clone, Debug, Default)]
pub struct ErrorAccumulator {
    sum_sq: Vector3<f64>,
    sum_abs_err: Vector3<f64>,
    sum_abs_ref: Vector3<f64>,
    n: usize,
}

impl ErrorAccumulator {
    /// Adds one pair; pairs with a non-finite value are skipped.
    pub fn add(&mut self, estimate: WindNed<f64>, reference: WindNed<f64>) {
        let (estimate, reference) = (wind_vector(estimate), wind_vector(reference));
        if !(estimate.iter().chain(&reference).all(|v| v.is_finite())) {
            return;
        }
        let e = estimate - reference;
        self.sum_sq += e.component_mul(&e);
        self.sum_abs_err += e.abs();
        self.sum_abs_ref += reference.abs();
        self.n += 1;
    }

    /// The errors so far (zeros when empty).
    pub fn finish(&self) -> ComponentErrors {
        if self.n == 0 {
            return ComponentErrors::default();
        }
        let n = self.n as f64;
        let relative = self
            .sum_abs_err
            .zip_map(&self.sum_abs_ref, |err, reference| {
                if reference > 0.0 {
                    100.0 * err / reference
                } else {
                    f64::NAN
                }
            });
        ComponentErrors {
            rmse: wind_of(self.sum_sq.map(|s| (s / n).sqrt())),
            relative_error_pct: wind_of(relative),
            rmse_vector: (self.sum_sq.iter().sum::<f64>() / n).sqrt(),
            samples: self.n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_hand_computed_values() {
        let mut acc = ErrorAccumulator::default();
        let w = WindNed::new;
        acc.add(w(1.0, 2.0, 0.0), w(0.0, 2.0, 1.0));
        acc.add(w(3.0, 2.0, 0.0), w(2.0, 4.0, -1.0));
        acc.add(w(f64::NAN, 0.0, 0.0), w(0.0, 0.0, 0.0)); // skipped
        let e = acc.finish();
        assert_eq!(e.samples, 2);
        assert!((e.rmse.n - 1.0).abs() < 1e-12);
        assert!((e.rmse.e - 2.0f64.sqrt()).abs() < 1e-12);
        assert!((e.relative_error_pct.n - 100.0 * 1.0 / 1.0).abs() < 1e-12);
        assert!((e.relative_error_pct.e - 100.0 * 1.0 / 3.0).abs() < 1e-12);
        assert!(
            (e.rmse_vector - ((1.0 + 1.0 + 0.0 + 4.0 + 1.0 + 1.0) / 2.0f64).sqrt()).abs() < 1e-12
        );
    }
}
