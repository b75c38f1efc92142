//! Dense symmetric positive-definite algebra for the optimal interpolation, through faer:
//! a Cholesky factor and the triangular solves, on column-major buffers the caller owns.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatMut, MatRef, Par};

/// The lower Cholesky factor L of a covariance (K = L L^T).
pub struct Cholesky {
    l: Mat<f64>,
    par: Par,
}

/// A covariance that is not positive definite (a bad hyperparameter or duplicate points
/// without noise).
#[derive(Debug, thiserror::Error)]
#[error("covariance of {n} values is not positive definite")]
pub struct NotPositiveDefinite {
    /// Matrix size.
    pub n: usize,
}

impl Cholesky {
    /// Factors the n x n column-major `k` (only its lower triangle is read), the
    /// factorisation and later solves spread over every core.
    pub fn new(k: &[f64], n: usize) -> Result<Self, NotPositiveDefinite> {
        Self::factor(k, n, Par::rayon(0))
    }

    /// As [`Cholesky::new`], single-threaded (for many small systems solved in parallel).
    pub fn new_sequential(k: &[f64], n: usize) -> Result<Self, NotPositiveDefinite> {
        Self::factor(k, n, Par::Seq)
    }

    fn factor(k: &[f64], n: usize, par: Par) -> Result<Self, NotPositiveDefinite> {
        let a = MatRef::from_column_major_slice(k, n, n);
        let mut l = Mat::<f64>::zeros(n, n);
        l.copy_from_triangular_lower(a);
        let mut mem = MemBuffer::new(cholesky_in_place_scratch::<f64>(n, par, Default::default()));
        let stack = MemStack::new(&mut mem);
        cholesky_in_place(
            l.as_mut(),
            Default::default(),
            par,
            stack,
            Default::default(),
        )
        .map_err(|_| NotPositiveDefinite { n })?;
        // The factor leaves the strict upper triangle as it found it: clear it.
        for j in 1..n {
            for i in 0..j {
                l[(i, j)] = 0.0;
            }
        }
        Ok(Self { l, par })
    }

    /// Size n.
    pub fn n(&self) -> usize {
        self.l.nrows()
    }

    /// rhs <- L^-1 rhs, for n x (rhs.len() / n) column-major right-hand sides.
    pub fn solve_lower(&self, rhs: &mut [f64]) {
        let n = self.n();
        let m = MatMut::from_column_major_slice_mut(rhs, n, rhs.len() / n.max(1));
        solve_lower_triangular_in_place(self.l.as_ref(), m, self.par);
    }

    /// rhs <- L^-T rhs.
    pub fn solve_upper(&self, rhs: &mut [f64]) {
        let n = self.n();
        let m = MatMut::from_column_major_slice_mut(rhs, n, rhs.len() / n.max(1));
        solve_upper_triangular_in_place(self.l.as_ref().transpose(), m, self.par);
    }

    /// rhs <- K^-1 rhs.
    pub fn solve(&self, rhs: &mut [f64]) {
        self.solve_lower(rhs);
        self.solve_upper(rhs);
    }

    /// log det K.
    pub fn log_det(&self) -> f64 {
        (0..self.n()).map(|i| 2.0 * self.l[(i, i)].ln()).sum()
    }

    /// L z: a draw from N(0, K) for z of independent standard normals.
    pub fn lower_times(&self, z: &[f64]) -> Vec<f64> {
        (0..self.n())
            .map(|i| (0..=i).map(|j| self.l[(i, j)] * z[j]).sum())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_log_det_match_a_small_hand_case() {
        // K = [[4, 2], [2, 3]]: det 8, K^-1 [1, 1] = [1/8, 2/8].
        let k = [4.0, 2.0, 2.0, 3.0];
        let c = Cholesky::new(&k, 2).unwrap();
        let mut b = [1.0, 1.0];
        c.solve(&mut b);
        assert!(
            (b[0] - 0.125).abs() < 1e-12 && (b[1] - 0.25).abs() < 1e-12,
            "{b:?}"
        );
        assert!((c.log_det() - 8f64.ln()).abs() < 1e-12);
        assert!(Cholesky::new(&[1.0, 2.0, 2.0, 1.0], 2).is_err());
    }
}
