//! The fast activations four lanes at a time in SSE (x86_64), operation for operation the
//! scalar [`super::segment_cubic`]: the same IEEE single-precision adds and multiplies in the
//! same order, so every lane has the scalar bits.

use super::{Lanes4, SEGMENT_SCALE, SEGMENTS, SegmentTable, TABLE_LIMIT};
use core::arch::x86_64::{
    _MM_TRANSPOSE4_PS, _mm_add_ps, _mm_andnot_si128, _mm_cvtepi32_ps, _mm_cvtsi128_si32,
    _mm_cvttps_epi32, _mm_load_ps, _mm_loadu_ps, _mm_min_epi16, _mm_min_ps, _mm_mul_ps,
    _mm_set1_epi32, _mm_set1_ps, _mm_shuffle_epi32, _mm_srai_epi32, _mm_storeu_ps, _mm_sub_ps,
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

/// [`super::segment_cubic`] per lane.
///
/// `cvttps2dq` answers `i32::MIN` for NaN and for anything beyond the `i32` range, where the
/// scalar conversion saturates (and gives 0 for NaN); so `16 (x + 16)` is first capped at
/// 8192 (`minps` answers the cap for NaN). Wherever the two conversions differ the index lands
/// in an end segment (constant: `c0 + v * 0`, the same bits for any finite `v` of the same
/// sign, and NaN for NaN or infinite `x` either way), so every lane has the scalar bits.
#[inline(always)]
pub(super) fn segment_cubic4(table: &SegmentTable, x: Lanes4) -> Lanes4 {
    // SAFETY: register-only SSE and SSE2 (x86_64 baseline), and four aligned 16-byte loads of
    // table segments whose indices are clamped to 0..SEGMENTS.
    unsafe {
        let scaled = _mm_mul_ps(
            _mm_add_ps(x, _mm_set1_ps(TABLE_LIMIT)),
            _mm_set1_ps(SEGMENT_SCALE),
        );
        let k = _mm_cvttps_epi32(_mm_min_ps(scaled, _mm_set1_ps(8192.0)));
        // max(k, 0) by the sign mask, then min(k, 511) on the low 16 bits (k <= 8192 here, so
        // the high halves are zero).
        let i = _mm_min_epi16(
            _mm_andnot_si128(_mm_srai_epi32::<31>(k), k),
            _mm_set1_epi32(SEGMENTS as i32 - 1),
        );
        let seg = |lane: core::arch::x86_64::__m128i| {
            let at = (_mm_cvtsi128_si32(lane) as usize).min(SEGMENTS - 1);
            _mm_load_ps(table.0.as_ptr().add(at).cast::<f32>())
        };
        let mut c0 = seg(i);
        let mut c1 = seg(_mm_shuffle_epi32::<0b01>(i));
        let mut c2 = seg(_mm_shuffle_epi32::<0b10>(i));
        let mut c3 = seg(_mm_shuffle_epi32::<0b11>(i));
        _MM_TRANSPOSE4_PS(&mut c0, &mut c1, &mut c2, &mut c3);
        let start = _mm_sub_ps(
            _mm_mul_ps(_mm_cvtepi32_ps(k), _mm_set1_ps(1.0 / SEGMENT_SCALE)),
            _mm_set1_ps(TABLE_LIMIT),
        );
        let v = _mm_sub_ps(x, start);
        let p = _mm_add_ps(_mm_mul_ps(c3, v), c2);
        let p = _mm_add_ps(_mm_mul_ps(p, v), c1);
        _mm_add_ps(_mm_mul_ps(p, v), c0)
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
        let specials = [
            0.0f32,
            -0.0,
            16.0,
            -16.0,
            15.9375,
            -15.9375,
            511.0,
            1e10,
            -1e10,
            f32::MAX,
            f32::MIN,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1.0,
            0.5,
            -0.5,
        ];
        let stride = (0..=u32::MAX).step_by(997).map(f32::from_bits);
        let dense = (0..400_000).map(|i| i as f32 * 1e-4 - 20.0);
        let xs: std::vec::Vec<f32> = specials.into_iter().chain(stride).chain(dense).collect();
        for q in xs.chunks_exact(4) {
            let v = unsafe { _mm_loadu_ps(q.as_ptr()) };
            let mut s = [0.0f32; 4];
            let mut t = [0.0f32; 4];
            unsafe {
                _mm_storeu_ps(s.as_mut_ptr(), FastAct::sigmoid4(v));
                _mm_storeu_ps(t.as_mut_ptr(), FastAct::tanh4(v));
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
