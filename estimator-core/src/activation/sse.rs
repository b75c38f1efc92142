//! The fast activations four lanes at a time in SSE (x86_64), operation for operation the
//! scalar ones of [`super`]: the same IEEE single-precision multiplies, adds and divides in
//! the same order, and the same integer steps on the bits, so every lane has the scalar bits.

use super::{EXP_TAYLOR, LN2_HI, LN2_LO, LOG2_E, Lanes4, ROUND_MAGIC, SIGMOID_LIMIT, TANH_LIMIT};
use core::arch::x86_64::{
    _mm_add_epi32, _mm_add_ps, _mm_castps_si128, _mm_castsi128_ps, _mm_div_ps, _mm_loadu_ps,
    _mm_max_ps, _mm_min_ps, _mm_mul_ps, _mm_set1_epi32, _mm_set1_ps, _mm_slli_epi32, _mm_storeu_ps,
    _mm_sub_epi32, _mm_sub_ps, _mm_xor_ps,
};

/// `f` on each lane (the implementations without an SSE form).
#[inline(always)]
pub(super) fn per_lane(x: Lanes4, f: impl Fn(f32) -> f32) -> Lanes4 {
    let mut v = [0.0f32; 4];
    // SAFETY: `v` is 16 readable and writable bytes; `loadu`/`storeu` need no alignment.
    unsafe {
        _mm_storeu_ps(v.as_mut_ptr(), x);
        let v = v.map(f);
        _mm_loadu_ps(v.as_ptr())
    }
}

/// `clamp_keep_nan` per lane. `maxps(a, x)` is `a > x ? a : x` and `minps(a, x)` is
/// `a < x ? a : x`, each answering `x` when a comparison involves NaN: below `-limit` gives
/// `-limit`, above `limit` gives `limit`, anything else (NaN and -0.0 included) is `x`.
#[inline(always)]
fn clamp_keep_nan4(x: Lanes4, limit: f32) -> Lanes4 {
    // SAFETY: register-only SSE; SSE is part of the x86_64 baseline.
    unsafe { _mm_min_ps(_mm_set1_ps(limit), _mm_max_ps(_mm_set1_ps(-limit), x)) }
}

/// [`super::exp_clamped`] per lane.
#[inline(always)]
fn exp_clamped4(x: Lanes4) -> Lanes4 {
    // SAFETY: register-only SSE and SSE2; both are part of the x86_64 baseline.
    unsafe {
        let c = |v: f32| _mm_set1_ps(v);
        let magic = c(ROUND_MAGIC);
        let shifted = _mm_add_ps(_mm_mul_ps(x, c(LOG2_E)), magic);
        let k = _mm_sub_ps(shifted, magic);
        let r = _mm_sub_ps(
            _mm_sub_ps(x, _mm_mul_ps(k, c(LN2_HI))),
            _mm_mul_ps(k, c(LN2_LO)),
        );
        // Horner from the highest coefficient: p = c0 + r * (c1 + r * (... + r * c6)).
        let [c0, c1, c2, c3, c4, c5, c6] = EXP_TAYLOR;
        let mut p = _mm_mul_ps(r, c(c6));
        for cj in [c5, c4, c3, c2, c1] {
            p = _mm_mul_ps(r, _mm_add_ps(c(cj), p));
        }
        p = _mm_add_ps(c(c0), p);
        let bits = _mm_add_epi32(
            _mm_sub_epi32(
                _mm_castps_si128(shifted),
                _mm_set1_epi32(ROUND_MAGIC.to_bits() as i32),
            ),
            _mm_set1_epi32(127),
        );
        _mm_mul_ps(p, _mm_castsi128_ps(_mm_slli_epi32::<23>(bits)))
    }
}

/// [`super::FastAct`]'s sigmoid per lane: `1 / (1 + exp(-clamp(x, 30)))`.
#[inline(always)]
pub(super) fn sigmoid4(x: Lanes4) -> Lanes4 {
    // SAFETY: register-only SSE; SSE is part of the x86_64 baseline.
    unsafe {
        let one = _mm_set1_ps(1.0);
        // Negation flips the sign bit, as scalar `-x` does (NaN and zeros included).
        let neg = _mm_xor_ps(clamp_keep_nan4(x, SIGMOID_LIMIT), _mm_set1_ps(-0.0));
        _mm_div_ps(one, _mm_add_ps(one, exp_clamped4(neg)))
    }
}

/// [`super::FastAct`]'s tanh per lane: `1 - 2 / (1 + exp(2 clamp(x, 15)))`.
#[inline(always)]
pub(super) fn tanh4(x: Lanes4) -> Lanes4 {
    // SAFETY: register-only SSE; SSE is part of the x86_64 baseline.
    unsafe {
        let (one, two) = (_mm_set1_ps(1.0), _mm_set1_ps(2.0));
        let e = exp_clamped4(_mm_mul_ps(two, clamp_keep_nan4(x, TANH_LIMIT)));
        _mm_sub_ps(one, _mm_div_ps(two, _mm_add_ps(one, e)))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{ActivationFns, FastAct};
    use super::*;

    /// Every f32 bit pattern in a stride over the whole space (NaNs, infinities, subnormals,
    /// both zeros included), four at a time: SSE lanes equal the scalar bits (NaN: both NaN).
    #[test]
    fn sse_lanes_have_the_scalar_bits() {
        let specials = [0.0f32, -0.0, 30.0, -30.0, 15.0, -15.0, f32::NAN, -f32::NAN];
        let stride = (0..=u32::MAX).step_by(997).map(f32::from_bits);
        let xs: std::vec::Vec<f32> = specials.into_iter().chain(stride).collect();
        for q in xs.chunks_exact(4) {
            let v = unsafe { _mm_loadu_ps(q.as_ptr()) };
            let mut s = [0.0f32; 4];
            let mut t = [0.0f32; 4];
            unsafe {
                _mm_storeu_ps(s.as_mut_ptr(), sigmoid4(v));
                _mm_storeu_ps(t.as_mut_ptr(), tanh4(v));
            }
            for k in 0..4 {
                let (x, ws, wt) = (q[k], FastAct::sigmoid(q[k]), FastAct::tanh(q[k]));
                // NaN payloads may differ with operand order; NaN must stay NaN.
                let same =
                    |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
                assert!(same(s[k], ws), "sigmoid({x:e}) [{:#x}]", x.to_bits());
                assert!(same(t[k], wt), "tanh({x:e}) [{:#x}]", x.to_bits());
            }
        }
    }
}
