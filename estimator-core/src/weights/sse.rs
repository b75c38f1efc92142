//! The x86_64 matrix kernel: the summation order of [`super`], a block of four rows per SSE
//! register.
//!
//! A block's weights are stored column by column, so one unaligned load gives column `k` of
//! its four rows; `acc = acc + w * x[k]` (`mulps`, then `addps`: the lane-wise IEEE
//! single-precision operations, round to nearest, no FMA) advances the four rows' sums in
//! their order. Four blocks share each broadcast `x[k]`.

use core::arch::x86_64::{
    __m128, _mm_add_ps, _mm_loadu_ps, _mm_mul_ps, _mm_set1_ps, _mm_storeu_ps,
};

/// Blocks `0..g` of `out = b + W x` (or `out = (out + b) + W x` when `add`) for the largest
/// `g` whose rows `out`, `b` and `w` (the stored layout, little-endian f32 bytes at any
/// alignment) all cover in whole blocks of four; returns `4g`, the rows done.
#[inline(always)]
pub(super) fn affine_blocks(add: bool, w: &[u8], b: &[u8], x: &[f32], out: &mut [f32]) -> usize {
    // The row lengths of the default architecture get loops with constant offsets.
    match (add, x.len()) {
        (false, 11) => blocks::<false, 11>(w, b, x, out),
        (false, 14) => blocks::<false, 14>(w, b, x, out),
        (false, 16) => blocks::<false, 16>(w, b, x, out),
        (false, 32) => blocks::<false, 32>(w, b, x, out),
        (false, _) => blocks::<false, 0>(w, b, x, out),
        (true, 16) => blocks::<true, 16>(w, b, x, out),
        (true, _) => blocks::<true, 0>(w, b, x, out),
    }
}

/// [`affine_blocks`] for rows of `N` values (`N = 0`: `x.len()`, known at run time).
#[inline(always)]
fn blocks<const ADD: bool, const N: usize>(
    w: &[u8],
    b: &[u8],
    x: &[f32],
    out: &mut [f32],
) -> usize {
    let n = if N == 0 { x.len() } else { N.min(x.len()) };
    let by_w = w.len().checked_div(16 * n).unwrap_or(usize::MAX);
    let blocks = (out.len() / 4).min(b.len() / 16).min(by_w);
    let x = x.get(..n).unwrap_or(&[]);
    let mut done = 0;
    while done + 4 <= blocks {
        group::<ADD, 4, N>(done, w, b, x, out);
        done += 4;
    }
    while done < blocks {
        group::<ADD, 1, N>(done, w, b, x, out);
        done += 1;
    }
    4 * blocks
}

/// Blocks `first..first + G`, each block's `4 n` weights from byte `16 n` times its index
/// (`n = x.len()`, equal to `N` unless `N` is 0).
#[inline(always)]
fn group<const ADD: bool, const G: usize, const N: usize>(
    first: usize,
    w: &[u8],
    b: &[u8],
    x: &[f32],
    out: &mut [f32],
) {
    let n = if N == 0 { x.len() } else { N };
    // SAFETY: the caller's `blocks` bound: blocks `first..first + G` lie within `out` (4 rows
    // each), `b` (16 bytes each) and `w` (16 n bytes each), and `x` holds `n` values;
    // `loadu`/`storeu` need no alignment; the SSE operations are x86_64 baseline.
    unsafe {
        let o = out.as_mut_ptr().add(4 * first);
        let bp = b.as_ptr().add(16 * first).cast::<f32>();
        let mut acc: [__m128; G] = core::array::from_fn(|g| {
            let bias = _mm_loadu_ps(bp.add(4 * g));
            if ADD {
                _mm_add_ps(_mm_loadu_ps(o.add(4 * g)), bias)
            } else {
                bias
            }
        });
        // Block g's column k at `block0 + 4 (n g + k)`.
        let block0 = w.as_ptr().add(16 * n * first).cast::<f32>();
        for k in 0..n {
            let xs = _mm_set1_ps(*x.as_ptr().add(k));
            for (g, a) in acc.iter_mut().enumerate() {
                let col = _mm_loadu_ps(block0.add(4 * (n * g + k)));
                *a = _mm_add_ps(*a, _mm_mul_ps(col, xs));
            }
        }
        for (g, a) in acc.iter().enumerate() {
            _mm_storeu_ps(o.add(4 * g), *a);
        }
    }
}
