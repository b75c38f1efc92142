//! The synthesised turbulence has the von Karman spectrum, no divergence, the target intensity
//! profile and no top-to-bottom wrap-around correlation.

mod common;

use common::{correlation, forward_3d, wavevector};
use sim_host::atmosphere::spectrum::von_karman_energy;
use sim_host::atmosphere::synth::TurbulenceSynth;
use sim_host::atmosphere::{Atmosphere, IntensityProfile, WindConfig};
use std::f64::consts::PI;

#[test]
fn radial_spectrum_matches_von_karman_over_resolved_band() {
    let cfg = WindConfig::default();
    let dims = Atmosphere::synthesis_box(&cfg);
    let l = cfg.turbulence.length_scale;
    let mut plan = TurbulenceSynth::new(dims);
    let fundamental = 2.0 * PI / dims.lx.max(dims.ly);
    let nyquist = (PI * dims.nx as f64 / dims.lx)
        .min(PI * dims.ny as f64 / dims.ly)
        .min(PI * dims.nz as f64 / dims.lz);
    let (k_lo, k_hi) = (2.0 * fundamental, 0.5 * nyquist);
    let bin = 0.5 * fundamental;
    let nbins = ((k_hi - k_lo) / bin).floor() as usize;
    let cell_volume = (2.0 * PI).powi(3) / (dims.lx * dims.ly * dims.lz);
    // Per mode, E_est = 2 pi k^2 |u_hat|^2 / dV is an unbiased estimate of E(|k|); average it and
    // the formula over the same modes in each shell.
    let mut measured = vec![0.0; nbins];
    let mut expected = vec![0.0; nbins];
    let mut count = vec![0usize; nbins];
    let seeds = [11u64, 12, 13, 14];
    for &seed in &seeds {
        let field = plan.synthesize(seed, l);
        let spectra: Vec<_> = field
            .components
            .iter()
            .map(|c| forward_3d(c, dims))
            .collect();
        for ix in 0..dims.nx {
            for iy in 0..dims.ny {
                for iz in 0..dims.nz {
                    let k = wavevector(dims, ix, iy, iz);
                    let kk = (k[0] * k[0] + k[1] * k[1] + k[2] * k[2]).sqrt();
                    if kk < k_lo || kk >= k_lo + nbins as f64 * bin {
                        continue;
                    }
                    let b = ((kk - k_lo) / bin) as usize;
                    let i = (ix * dims.ny + iy) * dims.nz + iz;
                    let e2: f64 = spectra.iter().map(|s| s[i].norm_sqr()).sum();
                    measured[b] += 2.0 * PI * kk * kk * e2 / cell_volume;
                    expected[b] += von_karman_energy(kk, 1.0, l);
                    count[b] += 1;
                }
            }
        }
    }
    assert!(nbins >= 5, "band too narrow: {k_lo}..{k_hi}");
    let ratios: Vec<String> = (0..nbins)
        .map(|b| format!("{:.3}", measured[b] / expected[b]))
        .collect();
    eprintln!(
        "E measured / expected over {k_lo:.4}..{k_hi:.4} rad/m: {}",
        ratios.join(" ")
    );
    for b in 0..nbins {
        assert!(count[b] > 100, "shell {b} has only {} modes", count[b]);
        let ratio = measured[b] / expected[b];
        let k = k_lo + (b as f64 + 0.5) * bin;
        assert!(
            (ratio - 1.0).abs() < 0.15,
            "shell k = {k:.4} rad/m: measured/expected E(k) = {ratio:.3} over {} modes",
            count[b]
        );
    }
}

#[test]
fn spectral_divergence_vanishes_before_height_scaling() {
    let cfg = WindConfig::default();
    let dims = Atmosphere::synthesis_box(&cfg);
    let mut plan = TurbulenceSynth::new(dims);
    let field = plan.synthesize(5, cfg.turbulence.length_scale);
    let s: Vec<_> = field
        .components
        .iter()
        .map(|c| forward_3d(c, dims))
        .collect();
    let max_amp = (0..s[0].len())
        .map(|i| (s[0][i].norm_sqr() + s[1][i].norm_sqr() + s[2][i].norm_sqr()).sqrt())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    let mut modes = 0usize;
    for ix in 0..dims.nx {
        for iy in 0..dims.ny {
            for iz in 0..dims.nz {
                let i = (ix * dims.ny + iy) * dims.nz + iz;
                let k = wavevector(dims, ix, iy, iz);
                let kk = (k[0] * k[0] + k[1] * k[1] + k[2] * k[2]).sqrt();
                let amp = (s[0][i].norm_sqr() + s[1][i].norm_sqr() + s[2][i].norm_sqr()).sqrt();
                if kk == 0.0 || amp < 1e-9 * max_amp {
                    continue; // zeroed modes (k = 0, Nyquist planes)
                }
                let div = s[0][i] * k[0] + s[1][i] * k[1] + s[2][i] * k[2];
                worst = worst.max(div.norm() / (kk * amp));
                modes += 1;
            }
        }
    }
    assert!(modes > dims.len() / 2, "only {modes} modes carry energy");
    eprintln!("max spectral divergence ratio {worst:e} over {modes} modes");
    assert!(worst < 1e-5, "max |k.u_hat| / (|k| |u_hat|) = {worst:e}");
}

/// Ensemble RMS of each component at every level, over the horizontal plane and `seeds`.
fn level_rms(cfg: &WindConfig, seeds: impl Iterator<Item = u64>) -> (Atmosphere, Vec<[f64; 3]>) {
    let mut plan = TurbulenceSynth::new(Atmosphere::synthesis_box(cfg));
    let g = &cfg.grid;
    let mut sum2 = vec![[0.0f64; 3]; g.nz];
    let mut n = 0usize;
    let mut last = None;
    for seed in seeds {
        let mut c = cfg.clone();
        c.turbulence.seed = seed;
        let atmo = Atmosphere::with_plan(&c, &mut plan).expect("valid config");
        for (k, s) in sum2.iter_mut().enumerate() {
            for i in 0..g.nx {
                for j in 0..g.ny {
                    let w = atmo.turbulence_at_node(i, j, k).to_array();
                    for c in 0..3 {
                        s[c] += w[c] * w[c];
                    }
                }
            }
        }
        n += g.nx * g.ny;
        last = Some(atmo);
    }
    let rms = sum2
        .iter()
        .map(|s| s.map(|v| (v / n as f64).sqrt()))
        .collect();
    (last.expect("at least one seed"), rms)
}

#[test]
fn per_height_sigma_matches_mil_profile() {
    // A short length scale puts many eddies in each horizontal plane, so a few dozen
    // realisations estimate sigma(z) to about 1 %; the spectrum test covers the default L.
    let mut cfg = WindConfig::default();
    cfg.turbulence.length_scale = 20.0;
    cfg.turbulence.intensity_factor = 1.1;
    let (atmo, rms) = level_rms(&cfg, 100..124);
    let mut worst: f64 = 0.0;
    for (k, r) in rms.iter().enumerate() {
        let h = atmo.geometry().height(k);
        let target = atmo.target_sigma(h);
        for c in 0..3 {
            let rel = r[c] / target[c] - 1.0;
            worst = worst.max(rel.abs());
            assert!(
                rel.abs() < 0.05,
                "level {h:.1} m component {c}: RMS {:.4} vs target {:.4}",
                r[c],
                target[c]
            );
        }
    }
    // The profile itself: horizontal sigma falls with height to sigma_w at 1000 ft.
    let t10 = atmo.target_sigma(10.0);
    let t500 = atmo.target_sigma(500.0);
    let sigma_w = 0.1 * atmo.mean_wind().u20() * 1.1;
    assert!((t10[2] - sigma_w).abs() < 1e-12 && (t500[0] - sigma_w).abs() < 1e-12);
    assert!((t10[0] / t10[2] - 1.889).abs() < 1e-3);
    eprintln!("worst per-level sigma deviation {:.2} %", worst * 100.0);
}

#[test]
fn constant_intensity_profile_scales_with_mean_speed() {
    let mut cfg = WindConfig::default();
    cfg.turbulence.length_scale = 20.0;
    cfg.turbulence.intensity_profile = IntensityProfile::Constant;
    cfg.turbulence.constant_intensity = 0.12;
    let (atmo, rms) = level_rms(&cfg, 200..224);
    for k in [0usize, 20, 60, 127] {
        let h = atmo.geometry().height(k);
        let target = 0.12 * atmo.mean_wind().speed(h);
        for (c, r) in rms[k].iter().enumerate() {
            assert!(
                (r / target - 1.0).abs() < 0.05,
                "level {h} component {c}: {r} vs {target}"
            );
        }
    }
}

/// Mean over seeds and components of the correlation between the bottom and top levels.
fn top_bottom_correlation(vertical_padding: f64) -> f64 {
    let mut cfg = WindConfig::default();
    cfg.turbulence.length_scale = 20.0;
    cfg.turbulence.vertical_padding = vertical_padding;
    let g = cfg.grid.clone();
    let mut plan = TurbulenceSynth::new(Atmosphere::synthesis_box(&cfg));
    let mut total = 0.0;
    let seeds = 6;
    for seed in 0..seeds {
        cfg.turbulence.seed = seed;
        let atmo = Atmosphere::with_plan(&cfg, &mut plan).expect("valid");
        for c in 0..3 {
            let level = |k: usize| -> Vec<f64> {
                (0..g.nx * g.ny)
                    .map(|p| atmo.turbulence_at_node(p / g.ny, p % g.ny, k).to_array()[c])
                    .collect()
            };
            total += correlation(&level(0), &level(g.nz - 1));
        }
    }
    total / (3 * seeds) as f64
}

#[test]
fn padding_removes_top_to_bottom_wraparound_correlation() {
    let periodic = top_bottom_correlation(0.0);
    let padded = top_bottom_correlation(4.0);
    // Without padding the top level is the bottom level's neighbour (one dz = 0.4 L away).
    eprintln!("top-bottom correlation: periodic {periodic:.3}, padded {padded:.3}");
    assert!(periodic > 0.5, "periodic box: correlation {periodic:.3}");
    assert!(padded.abs() < 0.05, "padded box: correlation {padded:.3}");
}
