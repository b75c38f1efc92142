//! What the interpolation and the advection do to the field at t > 0: the 1-D spectrum of the
//! sampled truth against t = 0, and the divergence under each advection mode.

use rustfft::num_complex::Complex;
use sim_host::atmosphere::fft::FftPlans;
use sim_host::atmosphere::{Advection, Atmosphere, Regime, SamplePoint, WindConfig, WindNed};

/// The case: moderate regime, seed 31337.
fn atmosphere(advection: Advection) -> Atmosphere {
    let mut cfg = WindConfig::draw(Regime::Moderate, 31337);
    cfg.turbulence.advection = advection;
    Atmosphere::new(&cfg).expect("valid")
}

/// The wind sampled on every grid node at time `t`: index (iz, iy, ix), x fastest.
fn on_nodes(atmo: &Atmosphere, t: f64) -> Vec<WindNed<f64>> {
    let g = *atmo.geometry();
    let mut points = Vec::with_capacity(g.nx * g.ny * g.nz);
    for iz in 0..g.nz {
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                points.push(SamplePoint {
                    north: g.north(ix),
                    east: g.east(iy),
                    height: g.height(iz),
                    t,
                });
            }
        }
    }
    let mut out = vec![WindNed::default(); points.len()];
    atmo.sample_batch(&points, &mut out);
    out
}

/// Power spectrum of U_N along north, |FFT_x|^2 averaged over every (y, z) row.
fn spectrum_along_north(atmo: &Atmosphere, t: f64) -> Vec<f64> {
    let g = *atmo.geometry();
    let field = on_nodes(atmo, t);
    let fft = FftPlans::new().forward(g.nx);
    let mut power = vec![0.0; g.nx / 2 + 1];
    let mut row = vec![Complex::new(0.0, 0.0); g.nx];
    for r in field.chunks_exact(g.nx) {
        for (c, w) in row.iter_mut().zip(r) {
            *c = Complex::new(w.n, 0.0);
        }
        fft.process(&mut row);
        for (p, c) in power.iter_mut().zip(&row) {
            *p += c.norm_sqr();
        }
    }
    power
}

/// Spectrum ratio (t / t = 0) at 1/4, 1/2 and 3/4 of the Nyquist wavenumber, each averaged
/// over the three bins around it (the ratio of one bin is exact for a shift; averaging only
/// steadies the reading).
fn ratios_at_quarters(atmo: &Atmosphere, t: f64) -> [f64; 3] {
    let base = spectrum_along_north(atmo, 0.0);
    let now = spectrum_along_north(atmo, t);
    let nyq = base.len() - 1;
    [1, 2, 3].map(|q| {
        let k = q * nyq / 4;
        let (a, b): (f64, f64) = (k - 1..=k + 1)
            .map(|j| (now[j], base[j]))
            .fold((0.0, 0.0), |(a, b), (n, o)| (a + n, b + o));
        a / b
    })
}

#[test]
fn sampled_spectrum_at_t_positive_stays_within_ten_percent_to_half_nyquist() {
    let mut off = Vec::new();
    for advection in [Advection::Uniform, Advection::Local] {
        let atmo = atmosphere(advection);
        for t in [10.0, 77.7, 300.0] {
            let [q1, q2, q3] = ratios_at_quarters(&atmo, t);
            eprintln!(
                "{advection:?} t = {t:5.1} s: spectrum of U_N along north / t = 0 at 1/4, 1/2, \
                 3/4 Nyquist: {q1:.3} {q2:.3} {q3:.3}"
            );
            for (q, r) in [("1/4", q1), ("1/2", q2)] {
                if (r - 1.0).abs() >= 0.10 {
                    off.push(format!(
                        "{advection:?}, t = {t}: ratio {r:.3} at {q} Nyquist"
                    ));
                }
            }
        }
    }
    assert!(off.is_empty(), "{off:#?}");
}

/// RMS over the interior of the divergence dU_N/dx + dU_E/dy + dw/dz (w = -U_D up), spectral
/// in x and y (periodic), central differences in z; and the RMS of dU_N/dx for scale.
fn divergence_rms(atmo: &Atmosphere, t: f64) -> (f64, f64) {
    let g = *atmo.geometry();
    let f = on_nodes(atmo, t);
    let idx = |iz: usize, iy: usize, ix: usize| (iz * g.ny + iy) * g.nx + ix;
    let mut planner = FftPlans::new();
    // d/du of a periodic sequence along one axis, spectrally; `get`/`put` address the line.
    let derivative = |planner: &mut FftPlans, line: &[f64], length: f64| -> Vec<f64> {
        let n = line.len();
        let fwd = planner.forward(n);
        let inv = planner.inverse(n);
        let mut c: Vec<Complex<f64>> = line.iter().map(|&v| Complex::new(v, 0.0)).collect();
        fwd.process(&mut c);
        for (m, v) in c.iter_mut().enumerate() {
            let k = if m < n / 2 {
                m as f64
            } else if m == n / 2 {
                0.0
            } else {
                m as f64 - n as f64
            };
            *v *= Complex::new(0.0, 2.0 * std::f64::consts::PI * k / length) / n as f64;
        }
        inv.process(&mut c);
        c.iter().map(|v| v.re).collect()
    };
    let mut dudx = vec![0.0; f.len()];
    let mut dvdy = vec![0.0; f.len()];
    for iz in 0..g.nz {
        for iy in 0..g.ny {
            let line: Vec<f64> = (0..g.nx).map(|ix| f[idx(iz, iy, ix)].n).collect();
            for (ix, d) in derivative(&mut planner, &line, g.nx as f64 * g.dx)
                .into_iter()
                .enumerate()
            {
                dudx[idx(iz, iy, ix)] = d;
            }
        }
        for ix in 0..g.nx {
            let line: Vec<f64> = (0..g.ny).map(|iy| f[idx(iz, iy, ix)].e).collect();
            for (iy, d) in derivative(&mut planner, &line, g.ny as f64 * g.dy)
                .into_iter()
                .enumerate()
            {
                dvdy[idx(iz, iy, ix)] = d;
            }
        }
    }
    let (mut div2, mut dudx2, mut n) = (0.0, 0.0, 0.0);
    for iz in 1..g.nz - 1 {
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let i = idx(iz, iy, ix);
                let dwdz = (-f[idx(iz + 1, iy, ix)].d + f[idx(iz - 1, iy, ix)].d) / (2.0 * g.dz);
                let div = dudx[i] + dvdy[i] + dwdz;
                div2 += div * div;
                dudx2 += dudx[i] * dudx[i];
                n += 1.0;
            }
        }
    }
    ((div2 / n).sqrt(), (dudx2 / n).sqrt())
}

#[test]
fn uniform_advection_keeps_the_divergence_local_advection_raises_it() {
    let mut measured = Vec::new();
    for advection in [Advection::Uniform, Advection::Local] {
        let atmo = atmosphere(advection);
        let (d0, s0) = divergence_rms(&atmo, 0.0);
        let (d300, s300) = divergence_rms(&atmo, 300.0);
        eprintln!(
            "{advection:?}: divergence RMS {d0:.4} 1/s at t = 0, {d300:.4} at t = 300 s \
             (dU_N/dx RMS {s0:.4}, {s300:.4})"
        );
        measured.push((d0, d300));
    }
    let (u0, u300) = measured[0];
    let (l0, l300) = measured[1];
    assert_eq!(u0, l0, "the modes differ only at t > 0");
    assert!(
        (u300 / u0 - 1.0).abs() < 0.10,
        "uniform advection changed the divergence RMS: {u0:.4} -> {u300:.4} 1/s"
    );
    assert!(
        l300 > 1.5 * l0,
        "local advection no longer shears the field: {l0:.4} -> {l300:.4} 1/s"
    );
}
