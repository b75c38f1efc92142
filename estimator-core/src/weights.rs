//! Read-only tensor storage, borrowed little-endian bytes or `f32` slices, and the matrix
//! products of inference.
//!
//! Every product runs one summation order: row `r` of `W x + b` is `b[r] + w[r][0] x[0] +
//! w[r][1] x[1] + ...` left to right (from `out[r] + b[r]` for the accumulating form), each
//! product rounded before its sum (no fused multiply-add). The weights are stored in blocks of
//! four rows, column by column ([`crate::TensorSpec::stored_index`]), so the four rows of a
//! block advance together: one load of four weights and one input value per step, in SSE on
//! x86_64 and in the Cortex-M kernel. Borrowed and copied models, every target and every path
//! give the same bits.

use crate::arch::ROW_BLOCK;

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
    /// Value `i` (0.0 past the end).
    fn value(&self, i: usize) -> f32;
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

fn le_values(b: &[u8]) -> impl Iterator<Item = f32> + '_ {
    b.as_chunks::<4>().0.iter().map(|v| f32::from_le_bytes(*v))
}

impl WeightSlice for LeF32<'_> {
    fn len(&self) -> usize {
        self.0.len() / 4
    }
    fn split_at(self, mid: usize) -> Option<(Self, Self)> {
        let (a, b) = self.0.split_at_checked(mid.checked_mul(4)?)?;
        Some((Self(a), Self(b)))
    }
    #[inline(always)]
    fn value(&self, i: usize) -> f32 {
        match self.0.get(4 * i..4 * i + 4) {
            Some(&[a, b, c, d]) => f32::from_le_bytes([a, b, c, d]),
            _ => 0.0,
        }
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
    #[inline(always)]
    fn value(&self, i: usize) -> f32 {
        self.get(i).copied().unwrap_or(0.0)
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

/// `out[r] = b[r] + (w_r . x)` over the rows of `out` (`w` in the stored layout of an
/// `out.len()` x `x.len()` matrix). Not inlined: one call per matrix keeps the kernel's setup
/// out of the callers.
#[inline(never)]
pub(crate) fn affine<W: WeightSlice>(w: W, b: W, x: &[f32], out: &mut [f32]) {
    products(false, w, b, x, out);
}

/// `out[r] = (out[r] + b[r]) + (w_r . x)`: burn adds the hidden transform to the input one.
#[inline(never)]
pub(crate) fn affine_add<W: WeightSlice>(w: W, b: W, x: &[f32], out: &mut [f32]) {
    products(true, w, b, x, out);
}

/// The whole blocks in the target's kernel, when it has one and the storage suits it; the
/// rest (the last partial block, or everything) in the portable loop, in the same order.
#[inline(always)]
fn products<W: WeightSlice>(add: bool, w: W, b: W, x: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    let done = sse::affine_blocks(add, w.le_bytes(), b.le_bytes(), x, out);
    #[cfg(mprofile_fpu)]
    let done = match (w.aligned(), b.aligned()) {
        (Some(wf), Some(bf)) => mprofile::affine_blocks(add, wf, bf, x, out),
        _ => 0,
    };
    #[cfg(not(any(target_arch = "x86_64", mprofile_fpu)))]
    let done = 0;
    let rest = |v: W, at: usize| v.split_at(at).map_or(v, |(_, r)| r);
    portable(
        add,
        rest(w, done * x.len()),
        rest(b, done),
        x,
        out.get_mut(done..).unwrap_or(&mut []),
    );
}

/// The summation order itself, block by block (the last block may hold fewer rows).
#[inline(always)]
fn portable<W: WeightSlice>(add: bool, w: W, b: W, x: &[f32], out: &mut [f32]) {
    let mut row = 0;
    for block in out.chunks_mut(ROW_BLOCK) {
        let (nb, base) = (block.len(), row * x.len());
        let mut acc = [0.0f32; ROW_BLOCK];
        for ((a, o), j) in acc.iter_mut().zip(block.iter()).zip(0..) {
            let bias = b.value(row + j);
            *a = if add { *o + bias } else { bias };
        }
        for (k, xk) in x.iter().enumerate() {
            for (j, a) in acc.iter_mut().take(nb).enumerate() {
                *a += w.value(base + k * nb + j) * *xk;
            }
        }
        for (o, a) in block.iter_mut().zip(acc) {
            *o = a;
        }
        row += nb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;
    use std::vec::Vec;

    #[test]
    fn storage_reads_values_in_place() {
        let w: Vec<f32> = (0..37).map(|i| (i as f32 * 0.37).sin()).collect();
        // Unaligned: start the bytes at offset 1.
        let mut bytes = vec![0u8];
        for v in &w {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let le = LeF32::new(&bytes[1..]);
        assert_eq!(le.len(), 37);
        assert_eq!(le.value(3), w[3]);
        assert_eq!(le.value(37), 0.0);
        assert_eq!((&w[..]).value(36), w[36]);
        let (a, b) = le.split_at(5).unwrap();
        assert_eq!((a.len(), b.len()), (5, 32));
        assert!(le.split_at(38).is_none());
        assert_eq!(le.values().nth(3), Some(w[3]));
    }

    #[test]
    fn affine_adds_bias_and_accumulates() {
        // Rows [1, 2] and [3, 4], stored as one block of two rows, column by column.
        let w: &[f32] = &[1.0, 3.0, 2.0, 4.0];
        let b: &[f32] = &[0.5, -0.5];
        let mut out = [0.0; 2];
        affine(w, b, &[1.0, 1.0], &mut out);
        assert_eq!(out, [3.5, 6.5]);
        affine_add(w, b, &[1.0, 0.0], &mut out);
        assert_eq!(out, [5.0, 9.0]);
        // The order: b + w0 x0 + w1 x1 left to right (1 + 2^24 - 2^24 is 0 in f32, 1 if the
        // large terms met first).
        let w: &[f32] = &[16_777_216.0, -16_777_216.0];
        affine(w, &[1.0], &[1.0, 1.0], &mut out[..1]);
        assert_eq!(out[0], 0.0);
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

    /// The target's kernel (SSE on x86_64, the Cortex-M kernel there) and the portable loop
    /// give the same bits for every row length 0..=40 (one to three column chunks of the
    /// Cortex-M kernel), row counts from 0 to 64 that leave 0..=3 rows to a partial block,
    /// both storages (bytes at an odd offset), both the storing and the accumulating form;
    /// including all-`-0.0` weights and biases, where only the order's handling of the sign
    /// of zero decides the bits.
    #[test]
    fn kernel_matches_the_portable_order_bitwise() {
        for n in 0..=40usize {
            for rows in [0usize, 1, 3, 4, 5, 8, 11, 16, 19, 64] {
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
                    portable(false, &w[..], &b[..], &x, &mut want[..]);
                    let mut want_add = start.clone();
                    portable(true, &w[..], &b[..], &x, &mut want_add[..]);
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
