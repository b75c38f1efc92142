//! Complex f64 FFT plans for this crate's callers (its tests and analysis code).
//!
//! rustfft's planner is generic, and a release build compiles a generic again in every crate
//! that names it: each test that planned its own transforms spent about 20 s compiling the
//! planner. Planned here, the plans reach callers as trait objects and compile once.

use std::sync::Arc;

use rustfft::{Fft, FftPlanner};

/// Plans complex f64 transforms, unnormalised (forward `e^{-i k x}`, inverse `e^{+i k x}`),
/// reusing a plan for a length already planned.
pub struct FftPlans(FftPlanner<f64>);

impl Default for FftPlans {
    fn default() -> Self {
        Self::new()
    }
}

impl FftPlans {
    /// An empty planner.
    pub fn new() -> Self {
        Self(FftPlanner::new())
    }

    /// The forward transform of length `n`.
    pub fn forward(&mut self, n: usize) -> Arc<dyn Fft<f64>> {
        self.0.plan_fft_forward(n)
    }

    /// The inverse transform of length `n` (multiply by `1/n` to invert [`Self::forward`]).
    pub fn inverse(&mut self, n: usize) -> Arc<dyn Fft<f64>> {
        self.0.plan_fft_inverse(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustfft::num_complex::Complex;

    #[test]
    fn inverse_of_forward_is_n_times_the_input() {
        let mut plans = FftPlans::new();
        let x: Vec<Complex<f64>> = (0..12)
            .map(|i| Complex::new(i as f64, -0.5 * i as f64))
            .collect();
        let mut y = x.clone();
        plans.forward(12).process(&mut y);
        // The mean sits in bin 0 of the forward transform.
        let sum: Complex<f64> = x.iter().sum();
        assert!((y[0] - sum).norm() < 1e-12);
        plans.inverse(12).process(&mut y);
        for (a, b) in x.iter().zip(&y) {
            assert!((a * 12.0 - b).norm() < 1e-10, "{a} {b}");
        }
    }
}
