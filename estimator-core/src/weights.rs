//! Read-only tensor storage, borrowed little-endian bytes or `f32` slices, and the dot kernel.
//!
//! Both storages run the same summation order, so borrowed and copied models give the same bits.

#[cfg(mprofile_fpu)]
mod mprofile;
#[cfg(target_arch = "x86_64")]
mod sse;

/// A contiguous run of f32 weights, however stored. Cheap to copy (a slice).
pub trait WeightSlice: Copy {
    /// Number of f32 values.
    fn len(&self) -> usize;
    /// True when empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The first `mid` values and the rest; `None` if `mid > len`.
    fn split_at(self, mid: usize) -> Option<(Self, Self)>;
    /// Dot product with `x` over the common length, in the order of [`dot_f32`].
    fn dot(self, x: &[f32]) -> f32;
    /// Dot products of the first four rows (of `x.len()` values each) with `x`, each in the
    /// order of [`dot_f32`]: sharing the loads of `x` across rows, bit-identical to `dot`.
    fn dot4(self, x: &[f32]) -> [f32; 4];
    /// Consecutive rows of `cols` values (a trailing partial row is dropped).
    fn rows(self, cols: usize) -> impl Iterator<Item = Self>;
    /// The values in order.
    fn values(self) -> impl Iterator<Item = f32>;
    /// The values as little-endian bytes (x86_64 is little-endian), for the SSE kernel.
    #[cfg(target_arch = "x86_64")]
    fn le_bytes(&self) -> &[u8];
    /// The values as a word-aligned `&[f32]` when they are stored so, for the Cortex-M
    /// kernel (its multi-register loads need word alignment); `None` otherwise.
    #[cfg(mprofile_fpu)]
    fn aligned(&self) -> Option<&[f32]>;
}

/// f32 values stored as little-endian bytes at any alignment (a blob borrowed in place).
#[derive(Clone, Copy, Debug)]
pub struct LeF32<'a>(&'a [u8]);

impl<'a> LeF32<'a> {
    /// Wraps bytes; a trailing partial value (len not a multiple of 4) is ignored.
    pub fn new(bytes: &'a [u8]) -> Self {
        let whole = bytes.len() - bytes.len() % 4;
        Self(bytes.get(..whole).unwrap_or(&[]))
    }

    /// The underlying bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.0
    }
}

/// One block of 4 weights, however stored (16 bytes, little-endian f32 lanes).
trait Lanes: Copy {
    fn lane(&self, k: usize) -> f32;
}

impl Lanes for [f32; 4] {
    #[inline(always)]
    fn lane(&self, k: usize) -> f32 {
        self.get(k).copied().unwrap_or(0.0)
    }
}

impl Lanes for [u8; 16] {
    #[inline(always)]
    fn lane(&self, k: usize) -> f32 {
        match self.get(4 * k..4 * k + 4) {
            Some(&[a, b, c, d]) => f32::from_le_bytes([a, b, c, d]),
            _ => 0.0,
        }
    }
}

/// `acc[k] += w[k] * x[k]` for the four lanes (fully unrolled; constant indices).
#[inline(always)]
fn mac4<B: Lanes>(acc: &mut [f32; 4], w: &B, x: &[f32; 4]) {
    acc[0] += w.lane(0) * x[0];
    acc[1] += w.lane(1) * x[1];
    acc[2] += w.lane(2) * x[2];
    acc[3] += w.lane(3) * x[3];
}

#[inline(always)]
fn finish(acc: [f32; 4], tail: f32) -> f32 {
    let [a0, a1, a2, a3] = acc;
    ((a0 + a1) + (a2 + a3)) + tail
}

/// One row: lanes over whole blocks of 4, then the sequential tail.
#[inline(always)]
fn dot_blocks<B: Lanes>(wb: &[B], wt: impl Iterator<Item = f32>, x: &[f32]) -> f32 {
    let (xb, xt) = x.as_chunks::<4>();
    let mut acc = [0.0f32; 4];
    for (w, xv) in wb.iter().zip(xb) {
        mac4(&mut acc, w, xv);
    }
    let mut tail = 0.0f32;
    for (w, xv) in wt.zip(xt) {
        tail += w * *xv;
    }
    finish(acc, tail)
}

/// Four rows at once, each summed exactly as [`dot_blocks`] would.
#[inline(always)]
fn dot4_blocks<B: Lanes, T: Iterator<Item = f32>>(rows: [(&[B], T); 4], x: &[f32]) -> [f32; 4] {
    let (xb, xt) = x.as_chunks::<4>();
    let [(b0, t0), (b1, t1), (b2, t2), (b3, t3)] = rows;
    let acc = block_sums([b0, b1, b2, b3], xb);
    let tail = |t: T| {
        let mut s = 0.0f32;
        for (w, xv) in t.zip(xt) {
            s += w * *xv;
        }
        s
    };
    let [a0, a1, a2, a3] = acc;
    [
        finish(a0, tail(t0)),
        finish(a1, tail(t1)),
        finish(a2, tail(t2)),
        finish(a3, tail(t3)),
    ]
}

/// Per-row lane sums over the whole blocks: `acc[r][k] += w_r[i][k] * x[i][k]` in order of i.
#[inline(always)]
fn block_sums<B: Lanes>(w: [&[B]; 4], xb: &[[f32; 4]]) -> [[f32; 4]; 4] {
    let [b0, b1, b2, b3] = w;
    let mut acc = [[0.0f32; 4]; 4];
    for ((((xv, w0), w1), w2), w3) in xb.iter().zip(b0).zip(b1).zip(b2).zip(b3) {
        let [a0, a1, a2, a3] = &mut acc;
        mac4(a0, w0, xv);
        mac4(a1, w1, xv);
        mac4(a2, w2, xv);
        mac4(a3, w3, xv);
    }
    acc
}

fn le_values(b: &[u8]) -> impl Iterator<Item = f32> + '_ {
    b.as_chunks::<4>().0.iter().map(|v| f32::from_le_bytes(*v))
}

impl LeF32<'_> {
    /// Row `r` of `n` values split into whole 16-byte blocks and the tail bytes.
    #[inline(always)]
    fn row_parts(&self, r: usize, n: usize) -> (&[[u8; 16]], &[u8]) {
        let row = self.0.get(4 * n * r..4 * n * (r + 1)).unwrap_or(&[]);
        row.as_chunks::<16>()
    }
}

impl WeightSlice for LeF32<'_> {
    fn len(&self) -> usize {
        self.0.len() / 4
    }
    fn split_at(self, mid: usize) -> Option<(Self, Self)> {
        let (a, b) = self.0.split_at_checked(mid.checked_mul(4)?)?;
        Some((Self(a), Self(b)))
    }
    #[inline]
    fn dot(self, x: &[f32]) -> f32 {
        let n = x.len().min(self.len());
        let (wb, wt) = self.row_parts(0, n);
        dot_blocks(wb, le_values(wt), x.get(..n).unwrap_or(&[]))
    }
    #[inline(always)]
    fn dot4(self, x: &[f32]) -> [f32; 4] {
        let n = x.len();
        let rows = [0, 1, 2, 3].map(|r| {
            let (b, t) = self.row_parts(r, n);
            (b, le_values(t))
        });
        dot4_blocks(rows, x)
    }
    fn rows(self, cols: usize) -> impl Iterator<Item = Self> {
        self.0.chunks_exact(4 * cols.max(1)).map(Self)
    }
    fn values(self) -> impl Iterator<Item = f32> {
        le_values(self.0)
    }
    #[cfg(target_arch = "x86_64")]
    #[inline]
    fn le_bytes(&self) -> &[u8] {
        self.0
    }
    #[cfg(mprofile_fpu)]
    #[inline]
    fn aligned(&self) -> Option<&[f32]> {
        // The M-profile targets are little-endian: the bytes are the values.
        bytemuck::try_cast_slice(self.0).ok()
    }
}

impl WeightSlice for &[f32] {
    fn len(&self) -> usize {
        <[f32]>::len(self)
    }
    fn split_at(self, mid: usize) -> Option<(Self, Self)> {
        self.split_at_checked(mid)
    }
    #[inline]
    fn dot(self, x: &[f32]) -> f32 {
        dot_f32(self, x)
    }
    #[inline(always)]
    fn dot4(self, x: &[f32]) -> [f32; 4] {
        let n = x.len();
        let rows = [0, 1, 2, 3].map(|r| {
            let (b, t) = self.get(n * r..n * (r + 1)).unwrap_or(&[]).as_chunks::<4>();
            (b, t.iter().copied())
        });
        dot4_blocks(rows, x)
    }
    fn rows(self, cols: usize) -> impl Iterator<Item = Self> {
        self.chunks_exact(cols.max(1))
    }
    fn values(self) -> impl Iterator<Item = f32> {
        self.iter().copied()
    }
    #[cfg(target_arch = "x86_64")]
    #[inline]
    fn le_bytes(&self) -> &[u8] {
        // SAFETY: the bytes of a borrowed `[f32]` (no padding, every byte initialised), read
        // as `u8` (alignment 1) for the same lifetime. (bytemuck's `cast_slice` is not
        // inlined here: an extra call per matrix.)
        unsafe { core::slice::from_raw_parts(self.as_ptr().cast::<u8>(), size_of_val(*self)) }
    }
    #[cfg(mprofile_fpu)]
    #[inline]
    fn aligned(&self) -> Option<&[f32]> {
        Some(self)
    }
}

/// Dot product over the common length: four interleaved partial sums (lane `k` takes
/// elements `k, k + 4, ...` of whole blocks of 4), combined as `(a0 + a1) + (a2 + a3)`, plus
/// the sequential tail.
///
/// The order is fixed and free of fused multiply-add, so every target gives the same bits;
/// independent lanes let the host compiler use SIMD without reassociating.
#[inline]
pub fn dot_f32(w: &[f32], x: &[f32]) -> f32 {
    let n = x.len().min(w.len());
    let (wb, wt) = w.get(..n).unwrap_or(&[]).as_chunks::<4>();
    dot_blocks(wb, wt.iter().copied(), x.get(..n).unwrap_or(&[]))
}

/// `out[r] = dot(w_r, x) + b[r]` for the rows of `w` (row length `x.len()`), four rows at a
/// time. Not inlined: one call per matrix keeps the kernel's setup out of the callers.
#[inline(never)]
pub(crate) fn affine<W: WeightSlice>(w: W, b: W, x: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    let (w, b, out) = sse_groups(sse::Apply::Store, w, b, x, out);
    #[cfg(mprofile_fpu)]
    let (w, b, out) = mprofile_rows(false, w, b, x, out);
    rows_apply(w, b, x, out, |o, v| *o = v);
}

/// `out[r] = out[r] + (dot(w_r, x) + b[r])`: burn adds the hidden transform to the input one.
#[inline(never)]
pub(crate) fn affine_add<W: WeightSlice>(w: W, b: W, x: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    let (w, b, out) = sse_groups(sse::Apply::Add, w, b, x, out);
    #[cfg(mprofile_fpu)]
    let (w, b, out) = mprofile_rows(true, w, b, x, out);
    rows_apply(w, b, x, out, |o, v| *o += v);
}

/// Runs the SSE kernel over the whole groups of 4 rows; the rest (fewer than 4 rows, or rows
/// the storage does not fully cover) is left to the portable code, in the same order.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sse_groups<'o, W: WeightSlice>(
    apply: sse::Apply,
    w: W,
    b: W,
    x: &[f32],
    out: &'o mut [f32],
) -> (W, W, &'o mut [f32]) {
    let done = sse::affine_groups(apply, w.le_bytes(), b.le_bytes(), x, out);
    let rest = |v: W, at: usize| v.split_at(at).map_or(v, |(_, r)| r);
    (
        rest(w, done * x.len()),
        rest(b, done),
        out.get_mut(done..).unwrap_or(&mut []),
    )
}

/// Runs the Cortex-M kernel over every row when the weights and biases are word-aligned
/// `f32` (aligned blobs, copied weights); otherwise (bytes at an odd address, rows of fewer
/// than 4 values) everything is left to the portable code, in the same order.
#[cfg(mprofile_fpu)]
#[inline(always)]
fn mprofile_rows<'o, W: WeightSlice>(
    add: bool,
    w: W,
    b: W,
    x: &[f32],
    out: &'o mut [f32],
) -> (W, W, &'o mut [f32]) {
    let done = match (w.aligned(), b.aligned()) {
        (Some(wf), Some(bf)) => mprofile::affine_rows(add, wf, bf, x, out),
        _ => 0,
    };
    let rest = |v: W, at: usize| v.split_at(at).map_or(v, |(_, r)| r);
    (
        rest(w, done * x.len()),
        rest(b, done),
        out.get_mut(done..).unwrap_or(&mut []),
    )
}

#[inline(always)]
fn rows_apply<W: WeightSlice>(
    w: W,
    b: W,
    x: &[f32],
    out: &mut [f32],
    apply: impl Fn(&mut f32, f32),
) {
    let n = x.len();
    let mut rest_w = w;
    let mut biases = b.values();
    let (groups, tail) = out.as_chunks_mut::<4>();
    for o4 in groups {
        let Some((w4, rest)) = rest_w.split_at(4 * n) else {
            return;
        };
        rest_w = rest;
        let d = w4.dot4(x);
        for (o, d) in o4.iter_mut().zip(d) {
            apply(o, d + biases.next().unwrap_or(0.0));
        }
    }
    for (o, row) in tail.iter_mut().zip(rest_w.rows(n)) {
        apply(o, row.dot(x) + biases.next().unwrap_or(0.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;
    use std::vec::Vec;

    #[test]
    fn byte_and_f32_storage_agree_bitwise() {
        let w: Vec<f32> = (0..37).map(|i| (i as f32 * 0.37).sin()).collect();
        let x: Vec<f32> = (0..37).map(|i| (i as f32 * 0.11).cos()).collect();
        // Unaligned: start the bytes at offset 1.
        let mut bytes = vec![0u8];
        for v in &w {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let le = LeF32::new(&bytes[1..]);
        assert_eq!(le.len(), 37);
        assert_eq!(le.dot(&x).to_bits(), dot_f32(&w, &x).to_bits());
        // Four rows at once give each row's single-row bits, for both storages.
        let x9 = &x[..9];
        let d4 = le.dot4(x9);
        let f4 = (&w[..]).dot4(x9);
        for r in 0..4 {
            let single = dot_f32(&w[9 * r..9 * (r + 1)], x9);
            assert_eq!(d4[r].to_bits(), single.to_bits());
            assert_eq!(f4[r].to_bits(), single.to_bits());
        }
        let exact: f64 = w
            .iter()
            .zip(&x)
            .map(|(a, b)| f64::from(*a) * f64::from(*b))
            .sum();
        assert!((f64::from(dot_f32(&w, &x)) - exact).abs() < 1e-5);
        let (a, b) = le.split_at(5).unwrap();
        assert_eq!((a.len(), b.len()), (5, 32));
        assert!(le.split_at(38).is_none());
        assert_eq!(le.rows(10).count(), 3);
        assert_eq!(le.values().nth(3), Some(w[3]));
    }

    #[test]
    fn affine_adds_bias_and_accumulates() {
        let w: &[f32] = &[1.0, 2.0, 3.0, 4.0];
        let b: &[f32] = &[0.5, -0.5];
        let mut out = [0.0; 2];
        affine(w, b, &[1.0, 1.0], &mut out);
        assert_eq!(out, [3.5, 6.5]);
        affine_add(w, b, &[1.0, 0.0], &mut out);
        assert_eq!(out, [5.0, 9.0]);
    }

    /// Seeded values with many exact zeros of both signs (products and sums that are zero),
    /// a few cancelling pairs, and ordinary magnitudes.
    fn mixed_values(seed: u64, n: usize) -> Vec<f32> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                // SplitMix64.
                state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
                let mut z = state;
                z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                z ^= z >> 31;
                let u = (z >> 11) as f32 / (1u64 << 53) as f32;
                match z % 8 {
                    0 => 0.0,
                    1 => -0.0,
                    2 => 1.0,
                    3 => -1.0,
                    _ => 8.0 * u - 4.0,
                }
            })
            .collect()
    }

    /// The x86_64 SSE kernel and the portable row loop give the same bits for every row
    /// length 0..=40 (every block count and tail length, the unrolled and counted loops), row
    /// counts that leave 0..=3 rows to the portable remainder, both storages (bytes at an odd
    /// offset), both the storing and the accumulating form; including all-`-0.0` weights and
    /// biases, where only the order's handling of the sign of zero decides the bits.
    #[test]
    fn kernel_matches_the_portable_order_bitwise() {
        for n in 0..=40usize {
            for rows in [0usize, 1, 3, 4, 5, 8, 11, 16] {
                for case in 0..4u64 {
                    let seed = case * 1000 + (n * 17 + rows) as u64;
                    // Cases 2 and 3: every weight and bias -0.0; in case 3 every x positive,
                    // so every product is -0.0.
                    let (w, b) = if case >= 2 {
                        (vec![-0.0f32; rows * n], vec![-0.0f32; rows])
                    } else {
                        (mixed_values(seed, rows * n), mixed_values(seed ^ 7, rows))
                    };
                    let x = if case == 3 {
                        vec![1.5f32; n]
                    } else {
                        mixed_values(seed ^ 99, n)
                    };
                    let start = mixed_values(seed ^ 5, rows);
                    let mut wbytes = vec![0u8];
                    let mut bbytes = vec![0u8, 0, 0];
                    w.iter()
                        .for_each(|v| wbytes.extend_from_slice(&v.to_le_bytes()));
                    b.iter()
                        .for_each(|v| bbytes.extend_from_slice(&v.to_le_bytes()));
                    let (lw, lb) = (LeF32::new(&wbytes[1..]), LeF32::new(&bbytes[3..]));
                    let mut want = start.clone();
                    rows_apply(&w[..], &b[..], &x, &mut want[..], |o, v| *o = v);
                    let mut want_add = start.clone();
                    rows_apply(&w[..], &b[..], &x, &mut want_add[..], |o, v| *o += v);
                    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                    for (label, got) in [
                        ("f32 store", {
                            let mut o = start.clone();
                            affine(&w[..], &b[..], &x, &mut o);
                            (o, false)
                        }),
                        ("bytes store", {
                            let mut o = start.clone();
                            affine(lw, lb, &x, &mut o);
                            (o, false)
                        }),
                        ("f32 add", {
                            let mut o = start.clone();
                            affine_add(&w[..], &b[..], &x, &mut o);
                            (o, true)
                        }),
                        ("bytes add", {
                            let mut o = start.clone();
                            affine_add(lw, lb, &x, &mut o);
                            (o, true)
                        }),
                    ] {
                        let (got, add) = got;
                        let want = if add { &want_add } else { &want };
                        assert_eq!(
                            bits(&got),
                            bits(want),
                            "{label}: n {n}, rows {rows}, case {case}"
                        );
                    }
                }
            }
        }
    }
}
