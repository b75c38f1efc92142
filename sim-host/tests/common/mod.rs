//! Helpers shared by the atmosphere tests: an independent forward 3-D FFT of a synthesised field.
#![allow(dead_code)]

use rustfft::num_complex::Complex;
use sim_host::atmosphere::fft::FftPlans;
use sim_host::atmosphere::synth::PeriodicBox;

/// Forward 3-D DFT of a real field laid out `(ix * ny + iy) * nz + iz`, normalised by 1/N so
/// that `u(x) = sum_k u_hat(k) exp(i k.x)`. Output has the same layout.
pub fn forward_3d(field: &[f64], dims: PeriodicBox) -> Vec<Complex<f64>> {
    let PeriodicBox { nx, ny, nz, .. } = dims;
    let mut data: Vec<Complex<f64>> = field.iter().map(|&v| Complex::new(v, 0.0)).collect();
    let mut planner = FftPlans::new();
    // Along z (contiguous).
    let fz = planner.forward(nz);
    fz.process(&mut data);
    // Along y and x through a gathered line.
    let fy = planner.forward(ny);
    let mut line = vec![Complex::default(); ny.max(nx)];
    for ix in 0..nx {
        for iz in 0..nz {
            for iy in 0..ny {
                line[iy] = data[(ix * ny + iy) * nz + iz];
            }
            fy.process(&mut line[..ny]);
            for iy in 0..ny {
                data[(ix * ny + iy) * nz + iz] = line[iy];
            }
        }
    }
    let fx = planner.forward(nx);
    for iy in 0..ny {
        for iz in 0..nz {
            for ix in 0..nx {
                line[ix] = data[(ix * ny + iy) * nz + iz];
            }
            fx.process(&mut line[..nx]);
            for ix in 0..nx {
                data[(ix * ny + iy) * nz + iz] = line[ix];
            }
        }
    }
    let n = (nx * ny * nz) as f64;
    for v in &mut data {
        *v /= n;
    }
    data
}

/// Physical wavevector of FFT indices (ix, iy, iz).
pub fn wavevector(dims: PeriodicBox, ix: usize, iy: usize, iz: usize) -> [f64; 3] {
    [
        PeriodicBox::wavenumber(ix, dims.nx, dims.lx),
        PeriodicBox::wavenumber(iy, dims.ny, dims.ly),
        PeriodicBox::wavenumber(iz, dims.nz, dims.lz),
    ]
}

/// Pearson correlation of two equally long samples.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}
