//! The x86_64 matrix kernel: the scalar summation order of [`super`], four rows per step in SSE.
//!
//! Each row's sum is `((a0 + a1) + (a2 + a3)) + tail`, then `+ bias` (and `out + that` for the
//! accumulating form), exactly as the portable code computes it. What changes is where the
//! lanes live: four rows' lane accumulators are transposed so that one register holds lane `k`
//! of four rows, and the horizontal sums, the tail, the bias and the store each run once per
//! four rows instead of once per row. `mulps`/`addps` are the lane-wise IEEE single-precision
//! operations (round to nearest, no FMA), so the bits are those of every other target.

use core::arch::x86_64::{
    __m128, _mm_add_ps, _mm_loadu_ps, _mm_movehl_ps, _mm_movelh_ps, _mm_mul_ps, _mm_set1_ps,
    _mm_setr_ps, _mm_setzero_ps, _mm_storeu_ps, _mm_unpackhi_ps, _mm_unpacklo_ps,
};

/// What the kernel does with a finished row value `v = dot + bias`.
#[derive(Clone, Copy)]
pub(super) enum Apply {
    /// `out = v`.
    Store,
    /// `out = out + v`.
    Add,
}

/// Rows `0..4g` of `out = W x + b` (or `out += W x + b`) for the largest `g` that `out`, `w`
/// (row-major, `x.len()` values a row, little-endian f32 bytes at any alignment) and `b`
/// (the same storage) all cover; returns `4g`, the rows done. The caller does the rest.
#[inline(always)]
pub(super) fn affine_groups(apply: Apply, w: &[u8], b: &[u8], x: &[f32], out: &mut [f32]) -> usize {
    let n = x.len();
    let by_w = w.len().checked_div(16 * n).unwrap_or(usize::MAX);
    let groups = (out.len() / 4).min(b.len() / 16).min(by_w);
    // One monomorphised loop per tail length, so each keeps only the tail columns it uses.
    match (apply, n % 4) {
        (Apply::Store, 0) => quads::<false, 0>(groups, w, b, x, out),
        (Apply::Store, 1) => quads::<false, 1>(groups, w, b, x, out),
        (Apply::Store, 2) => quads::<false, 2>(groups, w, b, x, out),
        (Apply::Store, _) => quads::<false, 3>(groups, w, b, x, out),
        (Apply::Add, 0) => quads::<true, 0>(groups, w, b, x, out),
        (Apply::Add, 1) => quads::<true, 1>(groups, w, b, x, out),
        (Apply::Add, 2) => quads::<true, 2>(groups, w, b, x, out),
        (Apply::Add, _) => quads::<true, 3>(groups, w, b, x, out),
    }
    4 * groups
}

/// Lane `k` of four registers in one: `[r0[k], r1[k], r2[k], r3[k]]` for k = 0..4.
#[inline(always)]
fn transpose(r: [__m128; 4]) -> [__m128; 4] {
    let [r0, r1, r2, r3] = r;
    // SAFETY: register-only SSE operations; SSE is part of the x86_64 baseline.
    unsafe {
        let lo01 = _mm_unpacklo_ps(r0, r1);
        let lo23 = _mm_unpacklo_ps(r2, r3);
        let hi01 = _mm_unpackhi_ps(r0, r1);
        let hi23 = _mm_unpackhi_ps(r2, r3);
        [
            _mm_movelh_ps(lo01, lo23),
            _mm_movehl_ps(lo23, lo01),
            _mm_movelh_ps(hi01, hi23),
            _mm_movehl_ps(hi23, hi01),
        ]
    }
}

/// Dispatches on the number of whole blocks of 4 per row: rows of up to 8 blocks (32 values)
/// run a loop with the blocks unrolled and `x` held in registers across the rows (short rows
/// are where per-block loop overhead costs most); longer rows run the counted block loop.
#[inline(always)]
fn quads<const ADD: bool, const REM: usize>(
    groups: usize,
    w: &[u8],
    b: &[u8],
    x: &[f32],
    out: &mut [f32],
) {
    let k = (groups, w, b, x, out);
    match x.len() / 4 {
        1 => rows::<ADD, REM, 1>(k),
        2 => rows::<ADD, REM, 2>(k),
        3 => rows::<ADD, REM, 3>(k),
        4 => rows::<ADD, REM, 4>(k),
        5 => rows::<ADD, REM, 5>(k),
        6 => rows::<ADD, REM, 6>(k),
        7 => rows::<ADD, REM, 7>(k),
        8 => rows::<ADD, REM, 8>(k),
        _ => rows::<ADD, REM, 0>(k),
    }
}

/// The rows `0..4 groups`, for row length `n = x.len()` with `n % 4 == REM` and `n / 4 == NB`
/// whole blocks (`NB == 0`: any number, counted at run time); `groups` is within every bound
/// (`affine_groups`).
///
/// The lane accumulators start from the first block's products rather than from `0 + p`:
/// that differs only in the sign of a zero partial sum, and every row then adds the tail,
/// which starts as `+0.0` and so is never `-0.0`, turning a `-0.0` sum into `+0.0` exactly as
/// `+0.0` would. The result has the bits of the portable order (tested).
#[inline(always)]
fn rows<const ADD: bool, const REM: usize, const NB: usize>(
    (groups, w, b, x, out): (usize, &[u8], &[u8], &[f32], &mut [f32]),
) {
    let n = x.len();
    let nb = if NB > 0 { NB } else { n / 4 };
    let xp = x.as_ptr();
    let wp = w.as_ptr().cast::<f32>();
    let bp = b.as_ptr().cast::<f32>();
    let op = out.as_mut_ptr();
    // SAFETY: the reads are below `4 groups n` values of `w`, `4 groups` of `b` and `n` of
    // `x`, the writes below `4 groups` of `out` (the bounds of `affine_groups`); `loadu`,
    // `storeu` and `read_unaligned` need no alignment, and `x` is an f32 slice, aligned for
    // its reads.
    unsafe {
        // x in registers for the unrolled loops (unused when NB == 0).
        let xb: [__m128; NB] = core::array::from_fn(|i| _mm_loadu_ps(xp.add(4 * i)));
        // The tail columns' x values, broadcast.
        let xt: [__m128; 3] = core::array::from_fn(|k| {
            if k < REM {
                _mm_set1_ps(*xp.add(4 * nb + k))
            } else {
                _mm_setzero_ps()
            }
        });
        for g in 0..groups {
            let p = wp.add(4 * n * g);
            let rq = [p, p.add(n), p.add(2 * n), p.add(3 * n)];
            let mut acc = [_mm_setzero_ps(); 4];
            if NB > 0 {
                let x0 = xb.first().copied().unwrap_or(_mm_setzero_ps());
                acc = rq.map(|r| _mm_mul_ps(_mm_loadu_ps(r), x0));
                for (i, xv) in xb.iter().enumerate().skip(1) {
                    for (a, r) in acc.iter_mut().zip(rq) {
                        *a = _mm_add_ps(*a, _mm_mul_ps(_mm_loadu_ps(r.add(4 * i)), *xv));
                    }
                }
            } else if nb > 0 {
                let x0 = _mm_loadu_ps(xp);
                acc = rq.map(|r| _mm_mul_ps(_mm_loadu_ps(r), x0));
                for i in 1..nb {
                    let xv = _mm_loadu_ps(xp.add(4 * i));
                    for (a, r) in acc.iter_mut().zip(rq) {
                        *a = _mm_add_ps(*a, _mm_mul_ps(_mm_loadu_ps(r.add(4 * i)), xv));
                    }
                }
            }
            let [c0, c1, c2, c3] = transpose(acc);
            let s = _mm_add_ps(_mm_add_ps(c0, c1), _mm_add_ps(c2, c3));
            let mut tail = _mm_setzero_ps();
            if REM > 0 && nb > 0 {
                // The last 4 values of each row, transposed: column 4 - REM + k is tail value k.
                let cols = transpose(rq.map(|r| _mm_loadu_ps(r.add(n - 4))));
                for (c, xk) in cols.iter().skip(4 - REM).zip(xt) {
                    tail = _mm_add_ps(tail, _mm_mul_ps(*c, xk));
                }
            } else {
                for (k, xk) in xt.iter().enumerate().take(REM) {
                    let [a, b, c, d] = rq.map(|r| r.add(4 * nb + k).read_unaligned());
                    tail = _mm_add_ps(tail, _mm_mul_ps(_mm_setr_ps(a, b, c, d), *xk));
                }
            }
            let v = _mm_add_ps(_mm_add_ps(s, tail), _mm_loadu_ps(bp.add(4 * g)));
            let o = op.add(4 * g);
            if ADD {
                _mm_storeu_ps(o, _mm_add_ps(_mm_loadu_ps(o), v));
            } else {
                _mm_storeu_ps(o, v);
            }
        }
    }
}
