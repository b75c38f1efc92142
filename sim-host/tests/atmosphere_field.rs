//! Mean wind formulas, Taylor advection, sampling, determinism and config validation.

use sim_host::atmosphere::{
    Advection, Atmosphere, AtmosphereError, MeanWindConfig, Regime, SamplePoint, WindConfig,
    WindField, WindNed,
};
use sim_host::ned::PositionNed;

fn mean_cfg() -> MeanWindConfig {
    MeanWindConfig {
        u_ref: 5.0,
        z_ref: 10.0,
        shear_exponent: 0.25,
        direction_deg: 300.0,
        veer_deg_per_100m: 4.0,
        gust_amplitude: 0.4,
        gust_period: 90.0,
    }
}

/// The paper's formulas written out independently of the library.
fn paper_mean(z: f64, t: f64) -> [f64; 3] {
    let (u_ref, z_ref, alpha, gamma0, kappa, du, tg) =
        (5.0f64, 10.0f64, 0.25, 300.0f64, 4.0, 0.4, 90.0);
    let u = u_ref * (z.max(z_ref) / z_ref).powf(alpha);
    let gamma = (gamma0 + kappa * z / 100.0).to_radians();
    let u_eff = u + du * (2.0 * std::f64::consts::PI * t / tg).sin();
    [-u_eff * gamma.cos(), -u_eff * gamma.sin(), 0.0]
}

fn still_config(mean: MeanWindConfig) -> WindConfig {
    let mut cfg = WindConfig {
        mean,
        ..WindConfig::default()
    };
    cfg.turbulence.intensity_factor = 0.0;
    cfg
}

#[test]
fn shear_veer_and_gust_equal_the_papers_formulas() {
    let atmo = Atmosphere::new(&still_config(mean_cfg())).expect("valid");
    for (z, t) in [
        (0.0, 0.0),
        (3.0, 7.5),
        (10.0, 22.5),
        (10.7, 45.0),
        (123.4, 61.0),
        (700.0, 200.0),
        (1000.0, 399.9),
    ] {
        let want = paper_mean(z, t);
        let analytic = atmo.mean_wind().at(z, t).to_array();
        // With zero turbulence the sampled wind is the tabulated mean.
        let sampled = atmo.wind_at(12.0, -30.0, z, t).to_array();
        for c in 0..3 {
            assert!(
                (analytic[c] - want[c]).abs() < 1e-5,
                "analytic mean at z {z} t {t}: {analytic:?} vs {want:?}"
            );
            assert!(
                (sampled[c] - want[c]).abs() < 1e-5,
                "sampled mean at z {z} t {t}: {sampled:?} vs {want:?}"
            );
        }
    }
    // Meteorological convention: a wind FROM the west (270 deg) blows toward the east.
    let mut west = mean_cfg();
    west.direction_deg = 270.0;
    west.veer_deg_per_100m = 0.0;
    west.gust_amplitude = 0.0;
    let w = Atmosphere::new(&still_config(west))
        .expect("valid")
        .wind_at(0.0, 0.0, 10.0, 0.0);
    assert!(w.n.abs() < 1e-9 && (w.e - 5.0).abs() < 1e-9, "{w:?}");
}

#[test]
fn turbulence_is_advected_with_the_mean_wind() {
    // Uniform wind from the south (toward north) at a speed that moves the field exactly
    // `m` grid cells in `t`: the advected field must equal the stored field m cells upstream.
    let mut cfg = WindConfig {
        mean: MeanWindConfig {
            u_ref: 0.0,
            shear_exponent: 0.0,
            direction_deg: 180.0,
            veer_deg_per_100m: 0.0,
            gust_amplitude: 0.0,
            ..mean_cfg()
        },
        ..WindConfig::default()
    };
    let dx = cfg.grid.length_north / cfg.grid.nx as f64;
    let (m, t) = (7usize, 20.0);
    cfg.mean.u_ref = m as f64 * dx / t;
    let atmo = Atmosphere::new(&cfg).expect("valid");
    let g = *atmo.geometry();
    let mut worst: f64 = 0.0;
    for (i, j, k) in [
        (0usize, 0usize, 0usize),
        (3, 60, 17),
        (63, 5, 127),
        (10, 10, 64),
        (2, 40, 100),
    ] {
        let w = atmo.wind_at(g.north(i), g.east(j), g.height(k), t);
        let mean = atmo.mean_wind().at(g.height(k), t);
        let upstream = atmo.turbulence_at_node((i + g.nx - m) % g.nx, j, k);
        for (a, b) in [
            (w.n - mean.n, upstream.n),
            (w.e - mean.e, upstream.e),
            (w.d, upstream.d),
        ] {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(worst < 1e-5, "advected vs upstream node: {worst}");

    // Between nodes and with shear, veer and gust: turbulence at (x, t) is the frozen field at
    // x - the integral of the mean wind at the point's height (local advection) or at the
    // advection height (uniform: every height moves alike).
    for advection in [Advection::Local, Advection::Uniform] {
        let mut cfg = WindConfig::draw(Regime::High, 3);
        cfg.mean.gust_amplitude = 0.6;
        cfg.turbulence.advection = advection;
        let atmo = Atmosphere::new(&cfg).expect("valid");
        let carrier = cfg.turbulence.advection_height;
        for (n, e, h, t) in [
            (1.3, -7.7, 55.5, 33.0),
            (-90.0, 80.0, 640.2, 250.0),
            (40.0, 4.0, 999.0, 399.0),
        ] {
            let w = atmo.wind_at(n, e, h, t);
            let mean = atmo.mean_wind().at(h, t);
            let d = atmo.advection_displacement(h, t);
            let want = match advection {
                Advection::Local => atmo.mean_wind().displacement(h, t),
                Advection::Uniform => atmo.mean_wind().displacement(carrier, t),
            };
            assert!(
                (d[0] - want[0]).abs() < 1e-2 && (d[1] - want[1]).abs() < 1e-2,
                "{advection:?}: displacement {d:?} vs {want:?}"
            );
            let frozen = atmo.frozen_turbulence(n - d[0], e - d[1], h);
            assert!(
                (w.n - mean.n - frozen.n).abs() < 1e-4 && (w.e - mean.e - frozen.e).abs() < 1e-4
            );
            assert!((w.d - frozen.d).abs() < 1e-4);
        }
    }
}

#[test]
fn batch_sampling_equals_point_sampling_and_ned_maps_height() {
    let atmo = Atmosphere::new(&WindConfig::draw(Regime::Moderate, 9)).expect("valid");
    let points: Vec<SamplePoint> = (0..500)
        .map(|i| {
            let f = i as f64;
            SamplePoint {
                north: (f * 7.3) % 200.0 - 100.0,
                east: (f * 3.1) % 200.0 - 100.0,
                height: (f * 13.7) % 1010.0,
                t: (i / 50) as f64 * 10.0,
            }
        })
        .collect();
    let mut out = vec![WindNed::default(); points.len()];
    atmo.sample_batch(&points, &mut out);
    for (p, o) in points.iter().zip(&out) {
        assert_eq!(*o, atmo.sample(*p));
        assert_eq!(
            *o,
            atmo.wind_at_ned(&PositionNed::new(p.north, p.east, -p.height), p.t)
        );
    }
}

#[test]
fn same_seed_same_field_other_seed_other_field() {
    let a = Atmosphere::new(&WindConfig::draw(Regime::Moderate, 7)).expect("valid");
    let b = Atmosphere::new(&WindConfig::draw(Regime::Moderate, 7)).expect("valid");
    let c = Atmosphere::new(&WindConfig::draw(Regime::Moderate, 8)).expect("valid");
    assert_eq!(a.config(), b.config());
    assert_ne!(a.config().mean, c.config().mean);
    let g = *a.geometry();
    let mut differs = 0;
    for k in 0..g.nz {
        for i in 0..g.nx {
            let (pa, pb, pc) = (
                a.turbulence_at_node(i, 3, k),
                b.turbulence_at_node(i, 3, k),
                c.turbulence_at_node(i, 3, k),
            );
            assert_eq!(
                pa.to_array().map(f64::to_bits),
                pb.to_array().map(f64::to_bits)
            );
            differs += usize::from(pa != pc);
        }
    }
    assert!(
        differs > g.nz * g.nx * 9 / 10,
        "other seed changed only {differs} values"
    );
}

#[test]
fn regime_draws_stay_inside_the_design_table() {
    for regime in Regime::ALL {
        let (lo, hi) = regime.u_ref_range();
        for seed in 0..200 {
            let c = WindConfig::draw(regime, seed);
            let m = &c.mean;
            assert!((lo..hi).contains(&m.u_ref), "{regime} u_ref {}", m.u_ref);
            assert!((0.10..0.30).contains(&m.shear_exponent));
            assert!((0.0..5.0).contains(&m.veer_deg_per_100m));
            assert!((0.0..0.10).contains(&(m.gust_amplitude / m.u_ref)));
            assert!((60.0..300.0).contains(&m.gust_period));
            assert!((0.75..1.25).contains(&c.turbulence.intensity_factor));
            assert!((0.0..360.0).contains(&m.direction_deg));
            assert_eq!(c.regime, Some(regime));
        }
    }
}

fn field_of(err: AtmosphereError) -> (String, String) {
    match err {
        AtmosphereError::InvalidParameter(p) => (p.field, p.value),
        AtmosphereError::ConfigInvalid { source, .. } => field_of(*source),
        other => panic!("expected a parameter error, got {other}"),
    }
}

#[test]
fn bad_configs_are_refused_naming_field_and_value() {
    let cases: [(&str, &str, &str); 10] = [
        (
            "[turbulence]\nadvection_height = -1.0",
            "turbulence.advection_height",
            "-1",
        ),
        (
            "mission_start = \"2026-01-01\"",
            "mission_start",
            "\"2026-01-01\"",
        ),
        (
            "[turbulence]\nlength_scale = -3.0",
            "turbulence.length_scale",
            "-3",
        ),
        (
            "[turbulence]\nlength_scale = 0.0",
            "turbulence.length_scale",
            "0",
        ),
        ("[grid]\nlength_north = nan", "grid.length_north", "NaN"),
        ("[grid]\nnx = 0", "grid.nx", "0"),
        ("[grid]\nnz = 1", "grid.nz", "1"),
        (
            "[mean]\nshear_exponent = -0.1",
            "mean.shear_exponent",
            "-0.1",
        ),
        ("[mean]\ngust_period = inf", "mean.gust_period", "inf"),
        ("[mean]\nu_ref = -1.0", "mean.u_ref", "-1"),
    ];
    for (text, field, value) in cases {
        let cfg = WindConfig::from_toml_str(text).expect("parses");
        let err = Atmosphere::new(&cfg).expect_err(text);
        let message = err.to_string();
        assert_eq!(
            field_of(err),
            (field.to_string(), value.to_string()),
            "{text}"
        );
        assert!(
            message.contains(field) && message.contains(value),
            "{message}"
        );
    }
    // Unknown keys are refused by name, with the file named.
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("wind.toml");
    std::fs::write(&path, "[turbulence]\nlenght_scale = 50.0\n").expect("write");
    let err = WindConfig::from_toml_file(&path).expect_err("unknown key");
    let message = err.to_string();
    assert!(
        message.contains("lenght_scale") && message.contains("wind.toml"),
        "{message}"
    );
    // A validation failure inside a file names the file and the field.
    std::fs::write(&path, "[grid]\nheight = -5.0\n").expect("write");
    let message = WindConfig::from_toml_file(&path)
        .expect_err("negative")
        .to_string();
    assert!(
        message.contains("wind.toml") && message.contains("grid.height") && message.contains("-5"),
        "{message}"
    );
}

#[test]
fn config_round_trips_through_toml() {
    let cfg = WindConfig::draw(Regime::High, 42);
    let back = WindConfig::from_toml_str(&cfg.to_toml_string()).expect("parses");
    assert_eq!(cfg, back);
    // Every key is optional; an empty file is the documented default.
    assert_eq!(
        WindConfig::from_toml_str("").expect("empty"),
        WindConfig::default()
    );
    // The advection mode: uniform by default, local by name, anything else refused by name.
    assert_eq!(
        WindConfig::default().turbulence.advection,
        Advection::Uniform
    );
    let local = WindConfig::from_toml_str("[turbulence]\nadvection = \"local\"").expect("local");
    assert_eq!(local.turbulence.advection, Advection::Local);
    let err = WindConfig::from_toml_str("[turbulence]\nadvection = \"sheared\"").expect_err("bad");
    assert!(err.contains("sheared"), "{err}");
    let err = WindConfig::from_toml_str("[turbulence]\nadvection_hieght = 3.0").expect_err("typo");
    assert!(err.contains("advection_hieght"), "{err}");
}
