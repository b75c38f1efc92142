//! Spectral synthesis of isotropic, divergence-free von Karman turbulence on a periodic box.
//!
//! Plan once, execute many (as rustfft): [`TurbulenceSynth::new`] builds the FFT plans and every
//! buffer; [`TurbulenceSynth::synthesize`] fills them for one seed without allocating.
//!
//! Method: for every wavevector k of the box (physical wavenumbers per axis, 2 pi m / L_axis),
//! a complex Gaussian vector is projected onto the plane normal to k (so k . u_hat = 0, the field
//! is divergence-free) and scaled so that the expected energy per mode is
//! E(|k|) dV / (4 pi |k|^2), the isotropic spectrum tensor times the lattice cell volume. The
//! Nyquist planes and k = 0 are zero. The inverse transform is complex along north and east and
//! complex-to-real along height, on the Hermitian half-spectrum (half the work).

use std::f64::consts::PI;
use std::sync::Arc;

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use realfft::{ComplexToReal, RealFftPlanner};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::spectrum::VON_KARMAN_C;

type C64 = Complex<f64>;

/// A box that is periodic along all three axes: sizes in points and periods in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox {
    /// Points along north.
    pub nx: usize,
    /// Points along east.
    pub ny: usize,
    /// Points along height.
    pub nz: usize,
    /// Period along north, m.
    pub lx: f64,
    /// Period along east, m.
    pub ly: f64,
    /// Period along height, m.
    pub lz: f64,
}

impl PeriodicBox {
    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    /// True for a box without points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Signed physical wavenumber (rad/m) of FFT index `i` on an axis of `n` points and period `l`.
    pub fn wavenumber(i: usize, n: usize, l: f64) -> f64 {
        let m = if i <= n / 2 {
            i as f64
        } else {
            i as f64 - n as f64
        };
        2.0 * PI * m / l
    }

    /// True when index `i` is the Nyquist frequency of an even axis of `n` points.
    pub fn is_nyquist(i: usize, n: usize) -> bool {
        n.is_multiple_of(2) && i == n / 2
    }
}

/// The three velocity components of a synthesised field on a [`PeriodicBox`], unscaled
/// (the spectrum with sigma = 1). Index `(ix * ny + iy) * nz + iz`; component 2 points up.
pub struct PeriodicField<'a> {
    /// The box.
    pub dims: PeriodicBox,
    /// u (north), v (east), w (up).
    pub components: [&'a [f64]; 3],
}

/// A synthesis plan: FFT plans and buffers for one box size.
pub struct TurbulenceSynth {
    dims: PeriodicBox,
    /// Half-spectrum length along height, nz / 2 + 1.
    nzc: usize,
    fft_x: Arc<dyn Fft<f64>>,
    fft_y: Arc<dyn Fft<f64>>,
    c2r_z: Arc<dyn ComplexToReal<f64>>,
    /// One half-spectrum per component, layout [kz][iy][ix] (ix fastest).
    spectra: [Vec<C64>; 3],
    work: Vec<C64>,
    fft_scratch: Vec<C64>,
    c2r_scratch: Vec<C64>,
    field: [Vec<f64>; 3],
}

impl TurbulenceSynth {
    /// Plans the transforms and allocates every buffer for `dims`.
    pub fn new(dims: PeriodicBox) -> Self {
        let nzc = dims.nz / 2 + 1;
        let mut planner = FftPlanner::<f64>::new();
        let fft_x = planner.plan_fft_inverse(dims.nx);
        let fft_y = planner.plan_fft_inverse(dims.ny);
        let c2r_z = RealFftPlanner::<f64>::new().plan_fft_inverse(dims.nz);
        let spec_len = nzc * dims.ny * dims.nx;
        let scratch_len = fft_x
            .get_inplace_scratch_len()
            .max(fft_y.get_inplace_scratch_len());
        let c2r_scratch = c2r_z.make_scratch_vec();
        Self {
            dims,
            nzc,
            fft_x,
            fft_y,
            c2r_z,
            spectra: std::array::from_fn(|_| vec![C64::default(); spec_len]),
            work: vec![C64::default(); spec_len],
            fft_scratch: vec![C64::default(); scratch_len],
            c2r_scratch,
            field: std::array::from_fn(|_| vec![0.0; dims.len()]),
        }
    }

    /// The box this plan synthesises on.
    pub fn dims(&self) -> PeriodicBox {
        self.dims
    }

    /// Synthesises one realisation with von Karman length scale `length_scale` (m) and
    /// sigma = 1 in E(k). The same seed gives the same bits.
    pub fn synthesize(&mut self, seed: u64, length_scale: f64) -> PeriodicField<'_> {
        self.fill_spectra(seed, length_scale);
        for c in 0..3 {
            self.inverse_transform(c);
        }
        PeriodicField {
            dims: self.dims,
            components: [&self.field[0], &self.field[1], &self.field[2]],
        }
    }

    /// Draws the projected, scaled Fourier amplitudes of the three components.
    fn fill_spectra(&mut self, seed: u64, length_scale: f64) {
        let PeriodicBox {
            nx,
            ny,
            nz,
            lx,
            ly,
            lz,
        } = self.dims;
        let l = length_scale;
        let cell_volume = (2.0 * PI).powi(3) / (lx * ly * lz);
        // |u_hat| scale: sqrt(E(k) dV / (4 pi k^2)) = amp * L^2 k (1 + k^2 L^2)^(-17/12).
        let amp = (VON_KARMAN_C * l * cell_volume / (4.0 * PI)).sqrt() * l * l;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let half = std::f64::consts::FRAC_1_SQRT_2;
        let [su, sv, sw] = &mut self.spectra;
        for kz in 0..self.nzc {
            let kzv = 2.0 * PI * kz as f64 / lz;
            let kz_nyquist = PeriodicBox::is_nyquist(kz, nz);
            for iy in 0..ny {
                let kyv = PeriodicBox::wavenumber(iy, ny, ly);
                let y_nyquist = PeriodicBox::is_nyquist(iy, ny);
                for ix in 0..nx {
                    let idx = (kz * ny + iy) * nx + ix;
                    let kxv = PeriodicBox::wavenumber(ix, nx, lx);
                    let k2 = kxv * kxv + kyv * kyv + kzv * kzv;
                    if kz_nyquist || y_nyquist || PeriodicBox::is_nyquist(ix, nx) || k2 == 0.0 {
                        su[idx] = C64::default();
                        sv[idx] = C64::default();
                        sw[idx] = C64::default();
                        continue;
                    }
                    if kz == 0 {
                        // The kz = 0 plane must be Hermitian for a real field: the partner of
                        // an already drawn mode is its conjugate.
                        let mirror = ((ny - iy) % ny) * nx + (nx - ix) % nx;
                        if mirror < idx {
                            su[idx] = su[mirror].conj();
                            sv[idx] = sv[mirror].conj();
                            sw[idx] = sw[mirror].conj();
                            continue;
                        }
                    }
                    let g: [f64; 6] = std::array::from_fn(|_| {
                        let x: f64 = StandardNormal.sample(&mut rng);
                        x * half
                    });
                    let k = k2.sqrt();
                    let a = amp * k * (1.0 + k2 * l * l).powf(-17.0 / 12.0);
                    // Project real and imaginary parts onto the plane normal to k.
                    let dot_re = (kxv * g[0] + kyv * g[2] + kzv * g[4]) / k2;
                    let dot_im = (kxv * g[1] + kyv * g[3] + kzv * g[5]) / k2;
                    su[idx] = C64::new(g[0] - kxv * dot_re, g[1] - kxv * dot_im) * a;
                    sv[idx] = C64::new(g[2] - kyv * dot_re, g[3] - kyv * dot_im) * a;
                    sw[idx] = C64::new(g[4] - kzv * dot_re, g[5] - kzv * dot_im) * a;
                }
            }
        }
    }

    /// Inverse 3-D transform of component `c`: along north, along east, then complex-to-real
    /// along height. Leaves the real field in `self.field[c]` (layout [ix][iy][iz]).
    fn inverse_transform(&mut self, c: usize) {
        let PeriodicBox { nx, ny, nz, .. } = self.dims;
        let nzc = self.nzc;
        let spec = &mut self.spectra[c];
        // Along north: rows of nx are contiguous.
        self.fft_x.process_with_scratch(spec, &mut self.fft_scratch);
        // Transpose each kz slab [iy][ix] -> [ix][iy], then along east.
        let slab = nx * ny;
        for (src, dst) in spec
            .chunks_exact(slab)
            .zip(self.work.chunks_exact_mut(slab))
        {
            transpose(src, dst, ny, nx);
        }
        self.fft_y
            .process_with_scratch(&mut self.work, &mut self.fft_scratch);
        // [kz][ix][iy] -> [ix][iy][kz], so each height column is contiguous.
        transpose(&self.work, spec, nzc, slab);
        let field = &mut self.field[c];
        for (col, out) in spec.chunks_exact_mut(nzc).zip(field.chunks_exact_mut(nz)) {
            // DC and (even-length) Nyquist bins of a real signal are real; clear rounding residue.
            col[0].im = 0.0;
            if nz.is_multiple_of(2) {
                col[nzc - 1].im = 0.0;
            }
            // Lengths are fixed by construction; the transform cannot fail.
            let _ = self
                .c2r_z
                .process_with_scratch(col, out, &mut self.c2r_scratch);
        }
    }
}

/// Writes the transpose of the `rows` x `cols` row-major matrix `src` into `dst`, in tiles
/// so that both sides stay in cache.
pub(super) fn transpose(src: &[C64], dst: &mut [C64], rows: usize, cols: usize) {
    const TILE: usize = 16;
    for r0 in (0..rows).step_by(TILE) {
        for c0 in (0..cols).step_by(TILE) {
            for r in r0..(r0 + TILE).min(rows) {
                for c in c0..(c0 + TILE).min(cols) {
                    dst[c * rows + r] = src[r * cols + c];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transpose_is_exact() {
        let (r, c) = (5, 37);
        let src: Vec<C64> = (0..r * c)
            .map(|i| C64::new(i as f64, -(i as f64)))
            .collect();
        let mut dst = vec![C64::default(); r * c];
        transpose(&src, &mut dst, r, c);
        for i in 0..r {
            for j in 0..c {
                assert_eq!(dst[j * r + i], src[i * c + j]);
            }
        }
    }

    #[test]
    fn field_is_real_zero_mean_and_seeded() {
        let dims = PeriodicBox {
            nx: 8,
            ny: 6,
            nz: 10,
            lx: 40.0,
            ly: 30.0,
            lz: 50.0,
        };
        let mut plan = TurbulenceSynth::new(dims);
        let a: Vec<f64> = plan.synthesize(3, 10.0).components[0].to_vec();
        let b: Vec<f64> = plan.synthesize(3, 10.0).components[0].to_vec();
        let c: Vec<f64> = plan.synthesize(4, 10.0).components[0].to_vec();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let rms = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        assert!(
            mean.abs() < 1e-12 * rms.max(1.0),
            "k = 0 mode must be zero: mean {mean}"
        );
        assert!(rms > 0.0);
    }
}
