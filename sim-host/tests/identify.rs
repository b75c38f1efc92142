//! `sim-host identify` on simulated identification flights: vehicles perturbed at random
//! (seeded) are identified within the targets in moderate wind with typical sensor noise;
//! in still air with exact states they are identified exactly (the fit's model is the
//! simulator's, so the errors above come from the turbulence); a hover is refused, naming
//! what is missing; several flights, each in its own wind, identify one airframe together;
//! the written file loads as a flight config.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sim_host::atmosphere::{Regime, WindConfig};
use sim_host::flight::config::FlightConfig;
use sim_host::flight::sensors::NoiseMode;
use sim_host::identify::{FlightRows, IdentifyError, IdentifyOptions, identify, identify_flights};
use sim_host::robustness::{IDENTIFY_MISSION, fly_one, fly_through, mission};
use std::process::Command;

/// A seed of the `identification-tuning` set (seeds.toml): this test is development.
const SEED: u64 = 30012;

/// Uniform in [lo, hi) from the top 53 bits (stable across rand versions).
fn uniform(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// Drag coefficients +-30 % (each), mass +-10 %, thrust scale +-10 %, motor lag 0.1 or 0.2 s.
fn perturbed(rng: &mut Xoshiro256PlusPlus) -> FlightConfig {
    let mut c = FlightConfig {
        noise_mode: NoiseMode::Typical,
        ..FlightConfig::default()
    };
    c.airframe.cd_xy *= uniform(rng, 0.7, 1.3);
    c.airframe.cd_z *= uniform(rng, 0.7, 1.3);
    c.airframe.mass *= uniform(rng, 0.9, 1.1);
    c.airframe.motor_tau = if uniform(rng, 0.0, 1.0) < 0.5 {
        0.1
    } else {
        0.2
    };
    c.thrust_scale = uniform(rng, 0.9, 1.1);
    c
}

/// Drag per unit mass within 5 %, thrust scale within 3 % (issue 20's targets), for three
/// vehicles drawn at random, each from one identification flight.
#[test]
fn perturbed_airframes_are_identified_within_the_targets() {
    let m = mission(IDENTIFY_MISSION, "identify.toml").unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(SEED);
    let paper = FlightConfig::default();
    for k in 0..3 {
        let truth = perturbed(&mut rng);
        let rows = fly_one(&truth, &m, Regime::Moderate, SEED + k).unwrap();
        let id = identify(&rows, &paper, &IdentifyOptions::default(), "flight").unwrap();
        let r = &id.identification;
        let a = truth.airframe;
        let per_mass = |cd: f64| 0.5 * a.air_density * cd / a.mass;
        let thrust = truth.thrust_scale * paper.airframe.mass / a.mass;
        let err = |x: f64, y: f64| (x / y - 1.0).abs();
        let e = [
            err(r.thrust_scale, thrust),
            err(r.drag_xy_per_mass, per_mass(a.cd_xy)),
            err(r.drag_z_per_mass, per_mass(a.cd_z)),
        ];
        assert!(
            e[0] < 0.03 && e[1] < 0.05 && e[2] < 0.05,
            "vehicle {k}: errors {e:?}, {r:?}, truth {truth:?}"
        );
        // The written airframe inverts the same ratios.
        let b = id.airframe;
        assert!((b.mass - paper.airframe.mass / r.thrust_scale).abs() < 1e-12);
        assert!((0.5 * b.air_density * b.cd_xy / b.mass - r.drag_xy_per_mass).abs() < 1e-12);
        if r.motor_tau_resolved {
            assert!(
                err(r.motor_tau, a.motor_tau) < 0.25,
                "vehicle {k}: lag {} vs {}",
                r.motor_tau,
                a.motor_tau
            );
        }
    }
}

/// The reported 1-sigmas say how far off the constants are: over ten realisations of the
/// identification flight (the paper's airframe, moderate wind, typical noise) the RMS of
/// error / 1-sigma is 0.5-1.5 for each constant (measured 0.78 / 0.96 / 0.92 for the thrust
/// scale and the drag horizontally and vertically). The normal equations' sigmas alone
/// (before the block jackknife) gave 2.03 on the horizontal drag, and without the
/// accelerometer bias's term the thrust scale's gave 2.28.
#[test]
fn the_one_sigmas_cover_the_scatter_between_flights() {
    let m = mission(IDENTIFY_MISSION, "identify.toml").unwrap();
    let config = FlightConfig {
        noise_mode: NoiseMode::Typical,
        ..FlightConfig::default()
    };
    let a = config.airframe;
    let truth = [
        1.0,
        0.5 * a.air_density * a.cd_xy / a.mass,
        0.5 * a.air_density * a.cd_z / a.mass,
    ];
    let mut z2 = [0.0; 3];
    let n = 10;
    for k in 0..n {
        let rows = fly_one(&config, &m, Regime::Moderate, SEED - 12 + k).unwrap();
        let id = identify(&rows, &config, &IdentifyOptions::default(), "flight").unwrap();
        let r = &id.identification;
        assert!(r.jackknife_blocks >= 30, "{r:?}");
        let value = [r.thrust_scale, r.drag_xy_per_mass, r.drag_z_per_mass];
        let sigma = [
            r.thrust_scale_sigma,
            r.drag_xy_per_mass_sigma,
            r.drag_z_per_mass_sigma,
        ];
        for c in 0..3 {
            z2[c] += ((value[c] - truth[c]) / sigma[c]).powi(2) / n as f64;
        }
    }
    let z = z2.map(f64::sqrt);
    assert!(
        z.iter().all(|z| (0.5..=1.5).contains(z)),
        "RMS error / 1-sigma {z:?}"
    );
}

/// With the turbulence and the gust off and exact states, only the mean wind (sheared and
/// veering) is left for the slowly varying wind to follow: every constant comes out within
/// 0.1 % (measured 0.005-0.05 % on the paper's airframe; 0.15-1.7 % in moderate turbulence on
/// seed 30000), so the identification's own model adds no bias. A motor lag mis-modelled by
/// 30 % fails it (0.7 % on the vertical drag).
#[test]
fn in_still_air_the_constants_are_identified_exactly() {
    let m = mission(IDENTIFY_MISSION, "identify.toml").unwrap();
    let mut wind = WindConfig::draw(Regime::Moderate, SEED);
    wind.turbulence.intensity_factor = 0.0;
    wind.mean.gust_amplitude = 0.0;
    let paper = FlightConfig::default();
    let rows = fly_through(&paper, &m, &wind, SEED).unwrap();
    let id = identify(&rows, &paper, &IdentifyOptions::default(), "flight").unwrap();
    let r = &id.identification;
    let a = paper.airframe;
    let per_mass = |cd: f64| 0.5 * a.air_density * cd / a.mass;
    let err = |x: f64, y: f64| (x / y - 1.0).abs();
    let e = [
        err(r.thrust_scale, 1.0),
        err(r.drag_xy_per_mass, per_mass(a.cd_xy)),
        err(r.drag_z_per_mass, per_mass(a.cd_z)),
    ];
    assert!(e.iter().all(|e| *e < 1e-3), "errors {e:?}, {r:?}");
}

/// Two still-air flights on different days (different mean winds, shears and veers),
/// identified together, give the airframe exactly: each flight has its own wind, the
/// constants are shared.
#[test]
fn two_flights_in_their_own_winds_identify_one_airframe_exactly() {
    let m = mission(IDENTIFY_MISSION, "identify.toml").unwrap();
    let paper = FlightConfig::default();
    let still = |seed: u64| {
        let mut wind = WindConfig::draw(Regime::Moderate, seed);
        wind.turbulence.intensity_factor = 0.0;
        wind.mean.gust_amplitude = 0.0;
        fly_through(&paper, &m, &wind, seed).unwrap()
    };
    let (a, b) = (still(SEED), still(SEED + 7));
    let flights = [
        FlightRows {
            rows: &a,
            name: "monday.csv",
        },
        FlightRows {
            rows: &b,
            name: "tuesday.csv",
        },
    ];
    let id = identify_flights(&flights, &paper, &IdentifyOptions::default()).unwrap();
    let r = &id.identification;
    assert_eq!((r.flights, r.log.as_str()), (2, "monday.csv + tuesday.csv"));
    assert!(r.samples > 2 * 7000, "{r:?}");
    let air = paper.airframe;
    let per_mass = |cd: f64| 0.5 * air.air_density * cd / air.mass;
    let err = |x: f64, y: f64| (x / y - 1.0).abs();
    let e = [
        err(r.thrust_scale, 1.0),
        err(r.drag_xy_per_mass, per_mass(air.cd_xy)),
        err(r.drag_z_per_mass, per_mass(air.cd_z)),
    ];
    assert!(e.iter().all(|e| *e < 1e-3), "errors {e:?}, {r:?}");
}

/// A hover in wind cannot separate drag from wind: refused, saying so.
#[test]
fn a_hover_is_refused_naming_the_missing_motion() {
    let hover = mission(
        "duration_s = 120\n[pattern]\nkind = \"hold\"\nh_m = 60\n",
        "hover.toml",
    )
    .unwrap();
    let config = FlightConfig {
        noise_mode: NoiseMode::Typical,
        ..FlightConfig::default()
    };
    let rows = fly_one(&config, &hover, Regime::Moderate, SEED).unwrap();
    let e = identify(&rows, &config, &IdentifyOptions::default(), "hover.csv").unwrap_err();
    assert!(matches!(e, IdentifyError::NoExcitation { .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("hover.csv")
            && text.contains("ground speed")
            && text.contains("identify.toml"),
        "{text}"
    );
}

/// The CLI writes a file that `--config` loads (the `[identification]` table set aside) and
/// refuses a hover with the reason.
#[test]
fn the_cli_writes_a_loadable_flight_config() {
    let dir = tempfile::tempdir().unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let csv = dir.path().join("id.csv");
    let exe = env!("CARGO_BIN_EXE_sim-host");
    let o = Command::new(exe)
        .args([
            "fly",
            "--regime",
            "moderate",
            "--seed",
            "30013",
            "--noise",
            "typical",
            "--formation",
        ])
        .arg(root.join("examples/formations/single.toml"))
        .arg("--mission")
        .arg(root.join("examples/missions/identify.toml"))
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("airframe.toml");
    let o = Command::new(exe)
        .arg("identify")
        .arg("--log")
        .arg(&csv)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let config = FlightConfig::from_toml_file(&out).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let ident = table["identification"].as_table().unwrap();
    let s = ident["thrust_scale"].as_float().unwrap();
    assert!((config.airframe.mass - 2.59 / s).abs() < 1e-9, "{text}");
    assert!(ident["samples"].as_integer().unwrap() > 7000);
    assert_eq!(ident["flights"].as_integer(), Some(1));
    // A misspelt key in [identification] is refused, naming it.
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text.replace("residual_rms", "residual_rsm")).unwrap();
    let e = FlightConfig::from_toml_file(&bad).unwrap_err().to_string();
    assert!(
        e.contains("identification") && e.contains("residual_rsm"),
        "{e}"
    );
    // Two flights together: one airframe, both logs named.
    let second = dir.path().join("id2.csv");
    let o = Command::new(exe)
        .args([
            "fly", "--regime", "moderate", "--seed", "30014", "--noise", "typical",
        ])
        .arg("--formation")
        .arg(root.join("examples/formations/single.toml"))
        .arg("--mission")
        .arg(root.join("examples/missions/identify.toml"))
        .arg("--out")
        .arg(&second)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let both = dir.path().join("both.toml");
    let o = Command::new(exe)
        .arg("identify")
        .arg("--log")
        .arg(&csv)
        .arg("--log")
        .arg(&second)
        .arg("--out")
        .arg(&both)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    FlightConfig::from_toml_file(&both).unwrap();
    let table: toml::Table = toml::from_str(&std::fs::read_to_string(&both).unwrap()).unwrap();
    let ident = table["identification"].as_table().unwrap();
    assert_eq!(ident["flights"].as_integer(), Some(2));
    assert!(ident["samples"].as_integer().unwrap() > 14000);
    let log = ident["log"].as_str().unwrap();
    assert!(
        log.contains("id.csv + ") && log.ends_with("id2.csv"),
        "{log}"
    );
}

/// A file `identify` wrote before the block jackknife (no `jackknife_blocks`, no
/// `accel_bias_sigma`) still loads as a flight config; an unknown key in the table does not.
#[test]
fn a_record_from_before_the_jackknife_still_loads() {
    let old = "[airframe]\nmass = 2.6\n\n[identification]\nlog = \"id.csv\"\nflights = 1\nsamples = 7236\nstart_mass = 2.59\nthrust_scale = 1.0\nthrust_scale_sigma = 0.001\ndrag_xy_per_mass = 0.017\ndrag_xy_per_mass_sigma = 0.0002\ndrag_z_per_mass = 0.024\ndrag_z_per_mass_sigma = 0.0004\nmotor_tau_resolved = true\nmotor_tau = 0.1\nmotor_tau_sigma = 0.003\nresidual_rms = [0.1, 0.1, 0.08]\nvariance_inflation = 17.7\nwind_knot_s = 20.0\nmean_wind = [0.7, -7.0, -0.2]\n";
    let c = FlightConfig::from_toml_str(old, "old.toml").unwrap();
    assert_eq!(c.airframe.mass, 2.6);
    let e = FlightConfig::from_toml_str(&old.replace("flights = 1", "flight = 1"), "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.toml") && e.contains("flight"), "{e}");
}
