//! `pinn reconstruct` as a user runs it: the estimator it uses for `core` observations
//! (named blob, physics, or the shipped blob for the stated `--noise`), and `truth`
//! observations that need none.

use std::path::Path;
use std::process::{Command, Output};

use pinn::case_run::CaseRun;
use pinn::data::ObservationSource;
use pinn::study::case::{BoxKind, CaseFlight, MissionKind};
use sim_host::atmosphere::{Atmosphere, Regime};
use sim_host::blob_choice::WeightsBlob;
use sim_host::flight::mission::FormationPreset;
use sim_host::flight::sensors::NoiseMode;
use sim_host::formats::mast::MastParams;

const PINN: &str = env!("CARGO_BIN_EXE_pinn");

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Flies cross5 on `mission` for `duration_s` (typical noise, seed 7) into `dir`/flight.csv,
/// with `mast` recording into `dir`/mast.csv.
fn fly(dir: &Path, mission: MissionKind, duration_s: f64, mast: Option<MastParams>) {
    let atmo = Atmosphere::new(&BoxKind::Paper.wind(Regime::Moderate, 7)).unwrap();
    let flight = CaseFlight {
        preset: FormationPreset::Cross5,
        mission,
        noise: NoiseMode::Typical,
        seed: 7,
        duration_s: Some(duration_s),
        config: None,
    };
    let plan = flight.plan();
    let run = CaseRun {
        atmo: &atmo,
        area: BoxKind::Paper.scored_area(&atmo),
        plan: &plan,
        seed: 7,
        dir,
        observations: ObservationSource::Core,
        weights: None,
        mast,
    };
    run.fly().unwrap();
}

/// Reconstructs the 60 s log (a few steps on a small network) with `extra` options.
fn reconstruct(log: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(PINN)
        .args(["reconstruct", "--mission", log.to_str().unwrap()])
        .args(["--out", out.to_str().unwrap(), "--seed", "7", "--quiet"])
        .args([
            "--steps", "3", "--width", "8", "--depth", "1", "--batch", "128",
        ])
        .args(["--stride", "16", "--t-step", "30"])
        // Both methods, the PINN first: its options are what most of these checks are about.
        .args(["--method", "pinn,oi"])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn reconstruct_names_its_estimator_and_needs_noise_only_for_the_shipped_default() {
    let dir = tempfile::tempdir().unwrap();
    fly(dir.path(), MissionKind::Profile, 60.0, None);
    let log = dir.path().join("flight.csv");
    let out = dir.path().join("recon.nc");
    let report = || -> serde_json::Value {
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.with_extension("json")).unwrap()).unwrap();
        v["reconstruction"].clone()
    };

    let o = reconstruct(&log, &out, &[]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("--noise none") && t.contains("--noise typical"),
        "{t}"
    );
    assert!(
        !out.exists(),
        "nothing is written before the estimator is known"
    );

    let o = reconstruct(&log, &out, &["--noise", "typical"]);
    assert!(o.status.success(), "{}", text(&o));
    let typical = WeightsBlob::shipped(NoiseMode::Typical);
    assert_eq!(report()["weights"], typical.label());
    assert!(std::fs::read(&out).unwrap().starts_with(b"CDF"));

    let o = reconstruct(&log, &out, &["--weights", "physics"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(report()["weights"].is_null());

    let o = reconstruct(&log, &out, &["--observations", "truth"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(report()["observations"], "truth");
    assert!(report()["weights"].is_null());
    // Every field the report scores, the plane-mean reference and the fit of the (default
    // cubic) mean branch alone among them, has its three metrics.
    for field in [
        "pinn",
        "profile_of_estimates",
        "profile_of_true_wind",
        "plane_mean_of_truth",
        "mean_fit_of_estimates",
    ] {
        for m in ["a_at_samples", "b_full_truth", "c_mean_truth"] {
            let v = &report()[field][m]["rms_over_components"];
            assert!(v.as_f64().is_some_and(f64::is_finite), "{field}.{m}: {v}");
        }
    }
    assert_eq!(report()["default"], "pinn");
    // Every method's block has the same scores; only the interpolation has a calibration
    // and a mean part.
    for method in ["pinn", "oi"] {
        for m in [
            "a_at_samples",
            "b_full_truth",
            "b_near_tracks",
            "b_far_tracks",
            "c_mean_truth",
        ] {
            let v = &report()[method][m]["rms_over_components"];
            assert!(v.as_f64().is_some_and(f64::is_finite), "{method}.{m}: {v}");
        }
    }
    assert!(report()["pinn"]["calibration"].is_null());
    for k in 0..3 {
        for part in ["grid", "near_tracks", "far_tracks"] {
            let v = &report()["oi"]["calibration"][part][k];
            assert!(
                v.as_f64().is_some_and(|r| r > 0.0),
                "oi.calibration.{part}: {v}"
            );
        }
    }
    let v = &report()["oi"]["mean_part"]["b_full_truth"]["rms_over_components"];
    assert!(v.as_f64().is_some_and(f64::is_finite), "oi.mean_part: {v}");
    assert_eq!(
        report()["oi"]["c_mean_part"],
        report()["oi"]["mean_part"]["c_mean_truth"]
    );

    // The turbulence prior (on by default) needs the mean branch it holds the field to: a
    // cubic in height by default, or the MLP branch.
    assert_eq!(report()["config"]["model"]["mean"]["Legendre"]["degree"], 3);
    assert_eq!(report()["config"]["loss"]["lambda_turbulence"], 10.0);
    std::fs::remove_file(&out).unwrap();
    let o = reconstruct(
        &log,
        &out,
        &["--weights", "physics", "--mean-branch", "none"],
    );
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("--mean-branch") && t.contains("lambda_turbulence"),
        "{t}"
    );
    assert!(
        !out.exists(),
        "nothing is written for a refused configuration"
    );
    let o = reconstruct(
        &log,
        &out,
        &[
            "--weights",
            "physics",
            "--lambda-turbulence",
            "1",
            "--mean-branch",
            "mlp:8",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let mlp = &report()["config"]["model"]["mean"]["Mlp"];
    assert_eq!((&mlp["width"], &mlp["depth"]), (&8.into(), &2.into()));
    assert!(report()["final_loss"]["turbulence"].as_f64().unwrap() > 0.0);
    // An MLP branch has no least-squares fit to report.
    assert!(report()["mean_fit_of_estimates"].is_null());

    // The power-law branch: recorded in the config, its fit alone reported beside the PINN.
    let o = reconstruct(
        &log,
        &out,
        &["--weights", "physics", "--mean-branch", "power-law"],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(report()["config"]["model"]["mean"], "PowerLaw");
    let c = &report()["mean_fit_of_estimates"]["c_mean_truth"]["rms_over_components"];
    assert!(c.as_f64().is_some_and(f64::is_finite), "{c}");
    assert_eq!(report()["oi"]["vertical_mean"], "constant");
    assert_eq!(report()["oi"]["gust"], false);
    assert_eq!(report()["oi"]["vehicle_bias"], true);
    assert_eq!(report()["oi"]["estimated"]["params"]["gust_sigma"], 0.0);
    // The layers held for the mission by default, Matern 3/2 in height.
    assert_eq!(
        report()["oi"]["estimated"]["params"]["layer_time_scale"],
        1e6
    );
    assert_eq!(
        report()["oi"]["estimated"]["params"]["layer_shape"],
        "matern32"
    );

    // The interpolation's options reach its prior: U_D's mean zero (the mean part's (c) on
    // U_D is then exactly the truth's mean vertical wind, zero here), the gust estimated
    // (the likelihood may put it at zero on a joint climb; `oi::hyper`'s test finds one), the
    // layers' time scale given.
    let o = reconstruct(
        &log,
        &out,
        &[
            "--weights",
            "physics",
            "--oi-vertical-mean",
            "zero",
            "--oi-gust",
            "--oi-layer-time-scale",
            "90",
            "--oi-layer-shape",
            "exponential",
            "--oi-vehicle-bias",
            "none",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        report()["oi"]["estimated"]["params"]["layer_time_scale"],
        90.0
    );
    assert_eq!(report()["oi"]["vertical_mean"], "zero");
    assert_eq!(
        report()["oi"]["estimated"]["params"]["layer_shape"],
        "exponential"
    );
    assert_eq!(report()["oi"]["gust"], true);
    assert_eq!(report()["oi"]["vehicle_bias"], false);
    assert_eq!(report()["oi"]["estimated"]["params"]["vehicle_bias"], 0.0);
    let g = &report()["oi"]["estimated"]["params"]["gust_sigma"];
    assert!(g.as_f64().is_some_and(|g| (0.0..=1.0).contains(&g)), "{g}");
    let d = &report()["oi"]["c_mean_part"]["rmse"][2];
    assert!(d.as_f64().is_some_and(|d| d < 1e-9), "{d}");
}

#[test]
fn a_mast_enters_the_interpolation_and_a_flight_that_never_came_near_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    fly(
        dir.path(),
        MissionKind::Calibrated,
        90.0,
        MissionKind::Calibrated.mast(),
    );
    let (log, mast) = (dir.path().join("flight.csv"), dir.path().join("mast.csv"));
    let out = dir.path().join("recon.nc");
    let mast_arg = ["--noise", "typical", "--mast", mast.to_str().unwrap()];
    let o = reconstruct(&log, &out, &mast_arg);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.with_extension("json")).unwrap()).unwrap();
    let m = &v["reconstruction"]["mast"];
    let vehicles = m["vehicles"].as_array().unwrap();
    assert_eq!(vehicles.len(), 5, "{m}");
    for c in vehicles {
        assert!(c["samples"].as_u64().unwrap() >= 200, "{c}");
        let d = c["mean_difference"][0].as_f64().unwrap();
        assert!(d.abs() < 1.0, "{c}");
    }
    // The hover (5-65 s) and the spreading out, at 10 Hz.
    assert!(m["mast_rows"].as_u64().unwrap() > 600, "{m}");

    // The paper's profile leaves the mast's height within seconds: refused, naming who.
    let far = tempfile::tempdir().unwrap();
    fly(
        far.path(),
        MissionKind::Profile,
        90.0,
        MissionKind::Calibrated.mast(),
    );
    let mast = far.path().join("mast.csv");
    let out = far.path().join("recon.nc");
    let o = reconstruct(
        &far.path().join("flight.csv"),
        &out,
        &["--noise", "typical", "--mast", mast.to_str().unwrap()],
    );
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("uas 0 has") && t.contains("calibrated_profile.toml"),
        "{t}"
    );
    assert!(!out.exists());
}

/// A refused input prints `Error:` and its causes, never a stack trace, even where
/// `RUST_BACKTRACE=1` is set: `sim_host::cli_error`.
#[test]
fn a_refused_input_prints_its_message_without_a_backtrace() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(PINN)
        .args(["reconstruct", "--weights", "physics", "--mission"])
        .arg(dir.path().join("missing.csv"))
        .arg("--out")
        .arg(dir.path().join("recon.nc"))
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.starts_with("Error: ") && e.contains("missing.csv"), "{e}");
    assert!(!e.contains("backtrace"), "{e}");
}
