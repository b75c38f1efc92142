//! Gate activations (sigmoid, tanh): exact libm versions and a faster version with a tested bound.
//!
//! At small hidden sizes the transcendentals cost as much as the matrix products, so the core
//! offers [`Activation::Fast`]: `exp` by Cody-Waite range reduction to `r` in [-ln2/2, ln2/2]
//! and a degree-6 Taylor polynomial (truncation below 1.7e-7 relative), scaled by `2^k`
//! through the exponent bits. Inputs are clamped first (sigmoid to +-30, tanh to +-15, where
//! the exact functions are within 1e-13 of their limits), so `2^k` is always a normal number;
//! NaN passes the clamp and comes out as NaN. Measured bounds against `f64`, checked by the
//! tests over a dense grid: `|sigmoid error| <= 1.5e-7`, `|tanh error| <= 3.0e-7` (absolute).
//! [`Activation::Libm`] uses `libm::expf` and `libm::tanhf` (about 1 ulp).
//! Both are pure `f32` software, so host and Cortex-M4F give identical bits.

/// Which implementation of the gate activations inference uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Activation {
    /// Range-reduced polynomial `exp` (bounds in the module docs). Default.
    #[default]
    Fast,
    /// `libm::expf`-based sigmoid and `libm::tanhf`.
    Libm,
}

impl Activation {
    /// Logistic sigmoid 1 / (1 + e^-x).
    pub fn sigmoid(self, x: f32) -> f32 {
        match self {
            Self::Fast => FastAct::sigmoid(x),
            Self::Libm => LibmAct::sigmoid(x),
        }
    }

    /// Hyperbolic tangent.
    pub fn tanh(self, x: f32) -> f32 {
        match self {
            Self::Fast => FastAct::tanh(x),
            Self::Libm => LibmAct::tanh(x),
        }
    }
}

#[cfg(mprofile_fpu)]
mod mprofile;
#[cfg(target_arch = "x86_64")]
mod sse;

/// Static activation pair, so the LSTM cell loop is monomorphised per implementation.
pub(crate) trait ActivationFns {
    fn sigmoid(x: f32) -> f32;
    fn tanh(x: f32) -> f32;
    /// Four sigmoids, lane by lane the bits of [`ActivationFns::sigmoid`].
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn sigmoid4(x: Lanes4) -> Lanes4 {
        sse::per_lane(x, Self::sigmoid)
    }
    /// Four tanhs, lane by lane the bits of [`ActivationFns::tanh`].
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn tanh4(x: Lanes4) -> Lanes4 {
        sse::per_lane(x, Self::tanh)
    }
    /// The cell update of the first units in the Cortex-M kernel, with this implementation's
    /// bits; returns the units done (none: the portable loop does them all).
    #[cfg(mprofile_fpu)]
    #[inline(always)]
    fn cell_units(_gates: [&[f32]; 4], _c: &mut [f32], _h_new: &mut [f32]) -> usize {
        0
    }
}

/// Four f32 lanes in one SSE register.
#[cfg(target_arch = "x86_64")]
pub(crate) type Lanes4 = core::arch::x86_64::__m128;

/// [`Activation::Libm`].
pub(crate) struct LibmAct;

impl ActivationFns for LibmAct {
    #[inline]
    fn sigmoid(x: f32) -> f32 {
        1.0 / (1.0 + libm::expf(-x))
    }
    #[inline]
    fn tanh(x: f32) -> f32 {
        libm::tanhf(x)
    }
}

/// [`Activation::Fast`].
pub(crate) struct FastAct;

impl ActivationFns for FastAct {
    #[inline]
    fn sigmoid(x: f32) -> f32 {
        let e = exp_clamped(-clamp_keep_nan(x, SIGMOID_LIMIT));
        1.0 / (1.0 + e)
    }
    #[inline]
    fn tanh(x: f32) -> f32 {
        let e = exp_clamped(2.0 * clamp_keep_nan(x, TANH_LIMIT));
        1.0 - 2.0 / (1.0 + e)
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn sigmoid4(x: Lanes4) -> Lanes4 {
        sse::sigmoid4(x)
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn tanh4(x: Lanes4) -> Lanes4 {
        sse::tanh4(x)
    }
    #[cfg(mprofile_fpu)]
    #[inline(always)]
    fn cell_units(gates: [&[f32]; 4], c: &mut [f32], h_new: &mut [f32]) -> usize {
        mprofile::fast_units(gates, c, h_new)
    }
}

/// Where sigmoid and tanh are clamped (the exact functions are within 1e-13 of their limits).
const SIGMOID_LIMIT: f32 = 30.0;
const TANH_LIMIT: f32 = 15.0;

/// Clamps to [-limit, limit]; NaN stays NaN (both comparisons are false).
#[inline]
fn clamp_keep_nan(x: f32, limit: f32) -> f32 {
    if x < -limit {
        -limit
    } else if x > limit {
        limit
    } else {
        x
    }
}

const LOG2_E: f32 = core::f32::consts::LOG2_E;
/// ln 2 split so that `k * LN2_HI` is exact for |k| < 256 (16 significant bits).
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
/// Adding and subtracting 1.5 * 2^23 rounds to the nearest integer (ties to even).
const ROUND_MAGIC: f32 = 12_582_912.0;

/// The degree-6 Taylor coefficients of e^r, 1 / j!, rounded to f32.
const EXP_TAYLOR: [f32; 7] = [
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
];

/// e^x for x in [-30, 30] (or NaN), see the module docs.
#[inline]
pub(crate) fn exp_clamped(x: f32) -> f32 {
    let shifted = x * LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let [c0, c1, c2, c3, c4, c5, c6] = EXP_TAYLOR;
    let p = c0 + r * (c1 + r * (c2 + r * (c3 + r * (c4 + r * (c5 + r * c6)))));
    // The callers clamp x to [-30, 30], so |k| <= 44 and the biased exponent is in 83..=171
    // (a normal number); a NaN x gives some scale, and the product stays NaN through `p`.
    // k as an integer from the low mantissa bits of `shifted` (it has the exponent of
    // ROUND_MAGIC, so its bits minus the magic's are k exactly): the same value as `k as i32`
    // without Rust's saturating float-to-int conversion, whose NaN and range checks cost 6 %
    // of the default model's host instructions (callgrind, examples/infer_callgrind.rs).
    let biased = shifted
        .to_bits()
        .wrapping_sub(ROUND_MAGIC.to_bits())
        .wrapping_add(127);
    p * f32::from_bits(biased << 23)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(lo: f32, hi: f32, n: usize) -> impl Iterator<Item = f32> {
        (0..=n).map(move |i| lo + (hi - lo) * (i as f32 / n as f32))
    }

    #[test]
    fn fast_activations_meet_stated_bounds() {
        let (mut es, mut et) = (0.0f64, 0.0f64);
        let special = [
            0.0, -0.0, 1e-30, -1e-30, 1e-6, 29.9, 30.0, 31.0, -31.0, 88.0, -89.0, 1e30,
        ];
        for x in sweep(-40.0, 40.0, 2_000_000).chain(special) {
            let xd = f64::from(x);
            let s = 1.0 / (1.0 + (-xd).exp());
            es = es.max((f64::from(FastAct::sigmoid(x)) - s).abs());
            et = et.max((f64::from(FastAct::tanh(x)) - xd.tanh()).abs());
        }
        std::println!("fast activations: max |error| sigmoid {es:e}, tanh {et:e}");
        assert!(es <= 1.5e-7, "sigmoid max abs error {es:e}");
        assert!(et <= 3.0e-7, "tanh max abs error {et:e}");
        assert_eq!(FastAct::sigmoid(f32::INFINITY), 1.0);
        assert!(FastAct::sigmoid(f32::NEG_INFINITY) < 1e-13);
        assert_eq!(FastAct::tanh(f32::NEG_INFINITY), -1.0);
        assert!(FastAct::sigmoid(f32::NAN).is_nan() && FastAct::tanh(f32::NAN).is_nan());
    }

    #[test]
    fn libm_activations_are_close_to_f64() {
        for x in sweep(-20.0, 20.0, 100_000) {
            let xd = f64::from(x);
            let s = 1.0 / (1.0 + (-xd).exp());
            assert!((f64::from(LibmAct::sigmoid(x)) - s).abs() < 1.2e-7);
            assert!((f64::from(LibmAct::tanh(x)) - xd.tanh()).abs() < 1.2e-7);
        }
    }
}
