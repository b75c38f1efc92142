//! Read-only tensor storage, borrowed little-endian bytes or `f32` slices, and the dot kernel.
//!
//! Both storages run the same summation order, so borrowed and copied models give the same bits.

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
    /// Dot product with `x` over the common length, in the fixed order of [`dot_f32`].
    fn dot(self, x: &[f32]) -> f32;
    /// Consecutive rows of `cols` values (a trailing partial row is dropped).
    fn rows(self, cols: usize) -> impl Iterator<Item = Self>;
    /// The values in order.
    fn values(self) -> impl Iterator<Item = f32>;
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
        let w = self.0.get(..4 * n).unwrap_or(&[]);
        let x = x.get(..n).unwrap_or(&[]);
        let (wc, wr) = w.as_chunks::<32>();
        let (xc, xr) = x.as_chunks::<8>();
        let mut acc = [0.0f32; 8];
        for (w8, x8) in wc.iter().zip(xc) {
            let (lanes, _) = w8.as_chunks::<4>();
            for ((a, wb), xv) in acc.iter_mut().zip(lanes).zip(x8) {
                *a += f32::from_le_bytes(*wb) * *xv;
            }
        }
        let mut tail = 0.0f32;
        for (wb, xv) in wr.as_chunks::<4>().0.iter().zip(xr) {
            tail += f32::from_le_bytes(*wb) * *xv;
        }
        combine(acc) + tail
    }
    fn rows(self, cols: usize) -> impl Iterator<Item = Self> {
        self.0.chunks_exact(4 * cols.max(1)).map(Self)
    }
    fn values(self) -> impl Iterator<Item = f32> {
        self.0
            .as_chunks::<4>()
            .0
            .iter()
            .map(|b| f32::from_le_bytes(*b))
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
    fn rows(self, cols: usize) -> impl Iterator<Item = Self> {
        self.chunks_exact(cols.max(1))
    }
    fn values(self) -> impl Iterator<Item = f32> {
        self.iter().copied()
    }
}

/// Dot product over the common length: eight interleaved partial sums (lane `k` takes
/// elements `k, k + 8, ...` of whole blocks of 8), combined pairwise, plus the sequential tail.
///
/// The order is fixed and free of fused multiply-add, so every target gives the same bits;
/// independent lanes let the host compiler use SIMD without reassociating.
#[inline]
pub fn dot_f32(w: &[f32], x: &[f32]) -> f32 {
    let n = x.len().min(w.len());
    let w = w.get(..n).unwrap_or(&[]);
    let x = x.get(..n).unwrap_or(&[]);
    let (wc, wr) = w.as_chunks::<8>();
    let (xc, xr) = x.as_chunks::<8>();
    let mut acc = [0.0f32; 8];
    for (w8, x8) in wc.iter().zip(xc) {
        for ((a, wv), xv) in acc.iter_mut().zip(w8).zip(x8) {
            *a += *wv * *xv;
        }
    }
    let mut tail = 0.0f32;
    for (wv, xv) in wr.iter().zip(xr) {
        tail += *wv * *xv;
    }
    combine(acc) + tail
}

#[inline]
fn combine(a: [f32; 8]) -> f32 {
    let [a0, a1, a2, a3, a4, a5, a6, a7] = a;
    ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7))
}

/// `out[r] = dot(w_r, x) + b[r]` for the rows of `w` (row length `x.len()`).
#[inline]
pub(crate) fn affine<W: WeightSlice>(w: W, b: W, x: &[f32], out: &mut [f32]) {
    for ((row, bias), o) in w.rows(x.len()).zip(b.values()).zip(out.iter_mut()) {
        *o = row.dot(x) + bias;
    }
}

/// `out[r] = out[r] + (dot(w_r, x) + b[r])`: burn adds the hidden transform to the input one.
#[inline]
pub(crate) fn affine_add<W: WeightSlice>(w: W, b: W, x: &[f32], out: &mut [f32]) {
    for ((row, bias), o) in w.rows(x.len()).zip(b.values()).zip(out.iter_mut()) {
        *o += row.dot(x) + bias;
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
}
