//! The end-to-end job, as a user runs it: files, formats, scores, and a weight blob.

use std::path::Path;
use std::process::Command;

use estimator_core::blob::{encode, encoded_len};
use estimator_core::{Arch, ModelMeta, NormStats};
use sim_host::atmosphere::read_truth;
use sim_host::blob_choice::WeightsChoice;
use sim_host::flight::options::FlightOptions;
use sim_host::flight::sensors::NoiseMode;
use sim_host::formats::estimates::{self, Estimates};
use sim_host::formats::flight_log::FlightLog;
use windswarm::pipeline::{PipelineConfig, run};
use windswarm::reconstruction::PinnStageOptions;

/// The paper's mission on a coarse truth export, the drag inversion alone, and a PINN stage of
/// a few small steps: every stage runs, cheaply.
fn config(dir: &Path) -> PipelineConfig {
    PipelineConfig {
        flight: FlightOptions {
            truth_stride: 4,
            truth_t_step: 100.0,
            ..FlightOptions::default()
        },
        weights: WeightsChoice::Physics,
        pinn: PinnStageOptions {
            steps: Some(5),
            batch: Some(256),
            quiet: true,
            ..PinnStageOptions::default()
        },
        out_dir: dir.to_path_buf(),
    }
}

#[test]
fn default_job_writes_every_file_and_scores_the_physics_estimator() {
    let dir = tempfile::tempdir().expect("tempdir");
    let report = run(&config(dir.path())).expect("pipeline");
    for f in &report.files {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    let log = FlightLog::read(&dir.path().join("flight.csv")).expect("flight log reads back");
    assert_eq!(log.vehicles().len(), 5, "cross5 flies five vehicles");
    // The drag inversion alone answers every sample from its own frame.
    assert_eq!(report.score.vs_raw_truth.samples, log.rows.len());
    // With exact states the drag inversion recovers the instantaneous wind closely: a sign or
    // frame error anywhere between the simulator and the core would show here.
    let raw = report.score.vs_raw_truth.rmse;
    assert!(
        raw.n < 0.01 && raw.e < 0.01 && raw.d < 0.05,
        "physics RMSE vs raw truth {raw:?}"
    );
    // Against the filtered labels it cannot do better than the sub-2 s gusts it still sees.
    let filtered = report.score.vs_filtered_truth.rmse;
    assert!(
        filtered
            .to_array()
            .iter()
            .zip(&raw.to_array())
            .all(|(f, r)| f > r),
        "{filtered:?} vs {raw:?}"
    );
    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("metrics.json")).expect("metrics"),
    )
    .expect("json");
    assert_eq!(metrics["formation"], "cross5");
    assert!(
        metrics["score"]["vs_raw_truth"]["rmse"][0]
            .as_f64()
            .is_some()
    );
    let text = std::fs::read_to_string(dir.path().join("estimates.csv")).expect("estimates");
    assert!(text.starts_with(&(estimates::COLUMNS.join(",") + "\n")));
    let est = Estimates::read(&dir.path().join("estimates.csv")).expect("estimates read back");
    assert_eq!(est.rows.len(), log.rows.len(), "one estimate per log row");
    // The paper's row beside the scores is the run's own regime's.
    assert_eq!(metrics["paper_bilstm"]["regime"], metrics["wind"]["regime"]);
}

/// A flight flown with another airframe is estimated with that airframe: the drag inversion of
/// the paper's vehicle applied to a heavier, draggier one would misread thrust and drag as wind.
#[test]
fn airframe_override_reaches_the_estimator() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mission, airframe) = (dir.path().join("m.toml"), dir.path().join("a.toml"));
    std::fs::write(
        &mission,
        "duration_s = 60\n[pattern]\nkind = \"profile\"\nto_m = 200\nstart_s = 5\nend_s = 55\n",
    )
    .expect("mission");
    std::fs::write(
        &airframe,
        "[airframe]\nmass = 3.2\ncd_xy = 0.11\ncd_z = 0.2\n",
    )
    .expect("cfg");
    let mut cfg = config(dir.path());
    cfg.flight.plan.mission = Some(mission);
    cfg.flight.plan.config = Some(airframe);
    let report = run(&cfg).expect("pipeline with an airframe override");
    let raw = report.score.vs_raw_truth.rmse;
    assert!(
        raw.n < 0.01 && raw.e < 0.01 && raw.d < 0.05,
        "physics RMSE vs raw truth with the flown airframe {raw:?}"
    );
}

#[test]
fn same_seed_same_outputs() {
    let (a, b) = (
        tempfile::tempdir().expect("a"),
        tempfile::tempdir().expect("b"),
    );
    // As two separate runs of the command: burn seeds its weight initialisation through one
    // process-wide generator, which the other tests of this binary share while they train.
    // The short profile runs every stage, the interpolation on a quarter of the observations.
    let mission =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/missions/short_profile.toml");
    let windswarm = |dir: &Path| {
        let out = Command::new(env!("CARGO_BIN_EXE_windswarm"))
            .args(["run", "--weights", "physics", "--truth-stride", "4"])
            .arg("--mission")
            .arg(&mission)
            .args([
                "--truth-t-step",
                "100",
                "--pinn-steps",
                "5",
                "--pinn-batch",
                "256",
            ])
            .args(["--quiet", "--out-dir"])
            .arg(dir)
            .output()
            .expect("run windswarm");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    windswarm(a.path());
    windswarm(b.path());
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.path().join("metrics.json")).expect("m"))
            .expect("json");
    let files: Vec<String> = metrics["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(|f| f.as_str().map(String::from))
        .collect();
    assert!(files.len() > 10, "{files:?}");
    for f in &files {
        if f.ends_with(".json") {
            // Everything but the wall times.
            let (x, y) = (untimed(&a.path().join(f)), untimed(&b.path().join(f)));
            assert!(x == y, "{f} differs between two runs with the same seed");
            continue;
        }
        let (x, y) = (
            std::fs::read(a.path().join(f)).expect("x"),
            std::fs::read(b.path().join(f)).expect("y"),
        );
        assert!(x == y, "{f} differs between two runs with the same seed");
    }
}

/// A JSON file without its wall times (the stage times and pinn's training and run times).
fn untimed(path: &Path) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| {
                    !["stages", "train_s", "wall_s", "fit_s", "predict_s"].contains(&k.as_str())
                });
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v =
        serde_json::from_str(&std::fs::read_to_string(path).expect("json")).expect("parses");
    strip(&mut v);
    v
}

/// A model of the default architecture with small seeded weights: not trained, but it runs
/// through the same blob, checks and core as trained weights will.
fn untrained_blob(path: &Path) {
    let arch = Arch::DEFAULT;
    let mut s = 1u32;
    let tensors: Vec<f32> = (0..arch.param_count())
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 24) as f32 * 0.2 - 0.1
        })
        .collect();
    let norm = NormStats::IDENTITY;
    let meta = ModelMeta::paper(arch.window);
    let mut bytes = vec![0u8; encoded_len(&arch, &meta, &norm).expect("len")];
    encode(&arch, &meta, &norm, &tensors, &mut bytes).expect("encode");
    std::fs::write(path, bytes).expect("write blob");
}

#[test]
fn weights_blob_runs_the_network_after_warm_up() {
    let dir = tempfile::tempdir().expect("tempdir");
    let blob = dir.path().join("weights.bin");
    untrained_blob(&blob);
    let mut cfg = PipelineConfig {
        weights: WeightsChoice::File(blob),
        ..config(dir.path())
    };
    // What this test checks ends at the estimates: the five PINN steps keep the reconstruction
    // stage running without the interpolation's likelihood fit (about 20 s), which the default
    // job's test above scores.
    cfg.pinn.methods = vec![pinn::method::Method::Pinn];
    let report = run(&cfg).expect("pipeline with weights");
    let window = Arch::DEFAULT.window as usize;
    // Each of the five vehicles warms up for window - 1 frames, then the network answers; its
    // answer after frame k is for sample k + 1, so the first `window` samples have none.
    assert_eq!(report.score.warming_up, 5 * window);
    assert_eq!(report.score.held, 0);
    assert!(report.score.from_network > 19_000, "{:?}", report.score);
    assert!(report.estimator.contains("Bi-LSTM"));
    // estimates.csv row j holds the network's answer after frame j - 1 (it is for sample j),
    // beside frame j's own drag inversion: checked against the core run here, frame by frame.
    let log = FlightLog::read(&dir.path().join("flight.csv")).expect("flight log");
    let est = Estimates::read(&dir.path().join("estimates.csv")).expect("estimates");
    let bytes = std::fs::read(dir.path().join("weights.bin")).expect("blob");
    let blob = estimator_core::Blob::new_checked(&bytes).expect("blob");
    let params = sim_host::estimator_setup::estimator_params(
        Some(&cfg.flight.plan.plan().unwrap().config),
        None,
    );
    let mut core = Box::new(estimator_core::HostEstimator::new(blob.model(), &params).unwrap());
    let rows: Vec<_> = log.vehicle(0).collect();
    let ours: Vec<_> = est.rows.iter().filter(|r| r.uas == 0).collect();
    let answers: Vec<_> = rows
        .iter()
        .map(|r| core.push(&r.features(), r.euler.yaw as f32))
        .collect();
    let mut compared = 0;
    for j in window..rows.len() {
        assert_eq!(ours[j].t, rows[j].t);
        assert_eq!(ours[j].phys, answers[j].physics, "t = {}", rows[j].t);
        if answers[j - 1].source == estimator_core::Source::Network {
            assert_eq!(ours[j].est, answers[j - 1].wind, "t = {}", rows[j].t);
            compared += 1;
        }
    }
    assert!(compared > 3000, "{compared} network samples compared");
}

#[test]
fn cli_refuses_bad_weights_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("garbage.bin");
    std::fs::write(&bad, b"not a weight blob").expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_windswarm"))
        .args(["run", "--weights", bad.to_str().expect("utf8"), "--out-dir"])
        .arg(dir.path().join("out"))
        // A developer's shell: the refusal still prints no stack trace (sim_host::cli_error).
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run windswarm");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("garbage.bin"), "{stderr}");
    assert!(
        stderr.starts_with("Error: ") && !stderr.contains("backtrace"),
        "{stderr}"
    );
    assert!(
        !dir.path().join("out").join("flight.csv").exists(),
        "nothing should be flown on a bad blob"
    );
}

#[test]
fn a_blob_beyond_the_host_capacity_is_an_error_naming_the_limit() {
    // Before: format v1 accepted window 256 and the pipeline ran such a blob as the physics
    // estimator without a word. Patch a valid blob's window (the header varint at byte 12)
    // to 65, one past the host capacity, and fix its CRC.
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("long.bin");
    untrained_blob(&path);
    let mut bytes = std::fs::read(&path).expect("blob");
    assert_eq!(bytes[12], Arch::DEFAULT.window as u8);
    bytes[12] = 65;
    let n = bytes.len() - 4;
    let crc = estimator_core::crc::crc32(&bytes[..n]).to_le_bytes();
    bytes[n..].copy_from_slice(&crc);
    std::fs::write(&path, bytes).expect("write");
    let cfg = PipelineConfig {
        weights: WeightsChoice::File(path),
        ..config(dir.path())
    };
    let err = run(&cfg).expect_err("refused").to_string();
    assert!(
        err.contains("long.bin") && err.contains("arch.window needs 65, capacity is 64"),
        "{err}"
    );
}

/// The figures every run draws, besides pinn's loss curve.
const FIGURES: [&str; 12] = [
    "slice_xy.png",
    "slice_yz.png",
    "slice_xz.png",
    "slice_xy_un.png",
    "slice_xz_ud.png",
    "series_ue.png",
    "profile_speed.png",
    "profile_direction.png",
    "estimates_un.png",
    "estimates_ue.png",
    "estimates_ud.png",
    "recon.loss.png",
];

/// The main job as a user starts it, on a reduced setting (coarse truth, the short mission
/// under examples/, a few PINN steps, the committed development blob): every output exists and
/// opens, the wind files through sim-host's reader and (under WINDSWARM_REQUIRE_XARRAY, as CI
/// runs it) through xarray, the figures as PNG, metrics.json with every score labelled.
#[test]
fn main_job_cli_writes_every_output_and_each_opens() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().expect("tempdir");
    let out_dir = dir.path().join("out");
    let mission = root.join("examples/missions/short_profile.toml");
    let blob = root.join("weights/bilstm_h16_exact_partial.bin");
    // A stale temporary from an interrupted run is removed, never mistaken for output.
    std::fs::create_dir_all(&out_dir).expect("out");
    std::fs::write(out_dir.join("recon.nc.partial"), b"half").expect("stale");
    let out = Command::new(env!("CARGO_BIN_EXE_windswarm"))
        .args([
            "run",
            "--seed",
            "3",
            "--truth-stride",
            "4",
            "--truth-t-step",
            "50",
        ])
        .args(["--pinn-steps", "8", "--pinn-batch", "256", "--quiet"])
        .arg("--mission")
        .arg(&mission)
        .arg("--weights")
        .arg(&blob)
        .arg("--out-dir")
        .arg(&out_dir)
        .output()
        .expect("run windswarm");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One line per stage with its time, then the summary beside the paper's numbers.
    for stage in [
        "truth:",
        "flight:",
        "estimation:",
        "reconstruction:",
        "figures:",
    ] {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with('[') && l.contains(stage)),
            "no stage line {stage}:\n{stdout}"
        );
    }
    for row in [
        "estimator vs labels",
        "physics alone vs raw truth",
        "paper Bi-LSTM, moderate",
        "PINN, (c) vs mean truth",
        "profile of true wind, (b) vs full truth",
        "paper Table 1, 5 UAS (compare to (c))",
    ] {
        assert!(stdout.contains(row), "summary lacks {row:?}:\n{stdout}");
    }

    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("metrics.json")).expect("metrics.json"),
    )
    .expect("metrics.json parses");
    let files: Vec<&str> = metrics["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(|f| f.as_str())
        .collect();
    for f in FIGURES
        .iter()
        .chain(&["truth.nc", "recon.nc", "flight.csv", "estimates.csv"])
    {
        assert!(files.contains(f), "{f} not listed in metrics.json");
    }
    let listed: Vec<String> = std::fs::read_dir(&out_dir)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    for f in &listed {
        assert!(files.contains(&f.as_str()), "{f} written but not listed");
    }
    for f in &files {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
    for f in FIGURES {
        let bytes = std::fs::read(out_dir.join(f)).expect("png");
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000,
            "{f}: not a drawn PNG ({} bytes)",
            bytes.len()
        );
    }
    let finite = |v: &serde_json::Value| v.as_f64().is_some_and(f64::is_finite);
    for field in [
        "pinn",
        "profile_of_estimates",
        "profile_of_true_wind",
        "plane_mean_of_truth",
        "mean_fit_of_estimates",
    ] {
        for m in ["a_at_samples", "b_full_truth", "c_mean_truth"] {
            let s = &metrics["reconstruction"][field][m];
            assert!(
                (0..3).all(|k| finite(&s["rmse"][k])) && finite(&s["rms_over_components"]),
                "reconstruction.{field}.{m}: {s}"
            );
        }
    }
    for m in [
        "vs_raw_truth",
        "vs_filtered_truth",
        "physics_vs_raw_truth",
        "physics_vs_filtered_truth",
    ] {
        assert!(
            (0..3).all(|k| finite(&metrics["score"][m]["rmse"][k])),
            "score.{m}"
        );
    }
    assert!(metrics["score"]["from_network"].as_u64().unwrap_or(0) > 1000);
    // The default method (the interpolation) is named, and its block has every score and its
    // calibration, in the shape the PINN's has.
    assert_eq!(metrics["reconstruction"]["default"], "oi");
    for m in [
        "a_at_samples",
        "b_full_truth",
        "b_near_tracks",
        "b_far_tracks",
        "c_mean_truth",
        "c_mean_part",
    ] {
        let s = &metrics["reconstruction"]["oi"][m];
        assert!(
            (0..3).all(|k| finite(&s["rmse"][k])),
            "reconstruction.oi.{m}: {s}"
        );
    }
    assert!(
        (0..3).all(|k| finite(&metrics["reconstruction"]["oi"]["calibration"]["near_tracks"][k]))
    );
    assert!(metrics["reconstruction"]["pinn"]["calibration"].is_null());
    assert_eq!(metrics["reconstruction"]["paper_table1"]["vehicles"], 5);
    assert_eq!(
        metrics["reconstruction"]["paper_compares_to"],
        "c_mean_truth"
    );
    assert_eq!(metrics["paper_bilstm"]["regime"], metrics["wind"]["regime"]);
    assert!(finite(&metrics["stages"]["total_s"]));

    // The reconstruction lies on the truth's grid: same coordinates, records up to the last
    // observation.
    let truth = read_truth(&out_dir.join("truth.nc")).expect("truth.nc reads");
    let recon = read_truth(&out_dir.join("recon.nc")).expect("recon.nc reads");
    let (tc, rc) = (&truth.coords, &recon.coords);
    assert_eq!((&rc.x, &rc.y, &rc.z), (&tc.x, &tc.y, &tc.z));
    assert!(!rc.t.is_empty() && rc.t.iter().zip(&tc.t).all(|(a, b)| a == b));
    assert!(recon.wind.iter().flatten().all(|v| v.is_finite()));
    xarray_opens(&out_dir.join("recon.nc"));
}

/// Opens a wind file with xarray, as a user would. Required when WINDSWARM_REQUIRE_XARRAY is
/// set (CI installs xarray); otherwise skipped when python3 or xarray is missing.
fn xarray_opens(path: &Path) {
    let script = r#"
import sys, xarray as xr, numpy as np
ds = xr.open_dataset(sys.argv[1])
assert ds.U_N.dims == ("t", "z", "y", "x"), ds.U_N.dims
assert np.isfinite(ds.U_E.values).all()
print("xarray ok", dict(ds.sizes))
"#;
    let required = std::env::var_os("WINDSWARM_REQUIRE_XARRAY").is_some();
    match Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
    {
        Ok(out) if out.status.success() => {}
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(
                !required && stderr.contains("No module named"),
                "xarray could not open {}:\n{stderr}",
                path.display()
            );
            eprintln!("skipped: xarray is not installed");
        }
        Err(e) => {
            assert!(!required, "python3 not runnable: {e}");
            eprintln!("skipped: python3 not found");
        }
    }
}

/// With no --weights the shipped blob of the noise mode is used; where it is missing the run
/// stops before flying, naming the path (never a silent physics-only run).
#[test]
fn default_weights_follow_the_noise_mode() {
    for noise in [NoiseMode::None, NoiseMode::Typical] {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = tempfile::tempdir().expect("tempdir");
        let out = Command::new(env!("CARGO_BIN_EXE_windswarm"))
            .args(["run", "--noise", &noise.to_string(), "--truth-stride", "8"])
            .args(["--pinn-steps", "2", "--pinn-batch", "64", "--quiet"])
            .arg("--mission")
            .arg(root.join("examples/missions/short_profile.toml"))
            .arg("--out-dir")
            .arg(dir.path())
            .output()
            .expect("run windswarm");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let metrics: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("metrics.json")).expect("metrics"),
        )
        .expect("json");
        let shipped = sim_host::blob_choice::WeightsBlob::shipped(noise);
        assert_eq!(metrics["weights"], shipped.label(), "--noise {noise}");
    }
}

/// Ctrl-C while the PINN trains: the files of the finished stages are complete, the later ones
/// absent (no half-written file under a final name), and the next run clears the temporaries.
#[test]
fn an_interrupted_run_leaves_only_complete_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().expect("tempdir");
    let out_dir = dir.path().join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_windswarm"))
        .args(["run", "--weights", "physics", "--truth-stride", "8"])
        .args(["--pinn-steps", "100000", "--pinn-batch", "64", "--quiet"])
        .arg("--mission")
        .arg(root.join("examples/missions/short_profile.toml"))
        .arg("--out-dir")
        .arg(&out_dir)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("start windswarm");
    let started = std::time::Instant::now();
    while !out_dir.join("estimates.csv").exists() {
        assert!(
            started.elapsed().as_secs() < 120,
            "no estimates.csv after 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    // SIGTERM, not SIGINT: a test runner started in the background by a non-interactive shell
    // passes SIGINT on as ignored, and the run would then finish. Either signal ends the
    // process at once (no handler is installed), which is what Ctrl-C does in a terminal.
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(kill.success());
    let status = child.wait().expect("wait");
    assert!(!status.success(), "the run was interrupted, not finished");
    for f in ["recon.nc", "metrics.json", "slice_xy.png"] {
        assert!(
            !out_dir.join(f).exists(),
            "{f} written by an interrupted run"
        );
    }
    FlightLog::read(&out_dir.join("flight.csv")).expect("flight.csv complete");
    Estimates::read(&out_dir.join("estimates.csv")).expect("estimates.csv complete");
    read_truth(&out_dir.join("truth.nc")).expect("truth.nc complete");
    // A temporary left like an interrupted writer's goes with the next run's start.
    std::fs::write(out_dir.join("recon.nc.partial"), b"half").expect("partial");
    let out = Command::new(env!("CARGO_BIN_EXE_windswarm"))
        .args(["run", "--weights", "physics", "--truth-stride", "8"])
        .args(["--pinn-steps", "2", "--pinn-batch", "64", "--quiet"])
        .arg("--mission")
        .arg(root.join("examples/missions/short_profile.toml"))
        .arg("--out-dir")
        .arg(&out_dir)
        .output()
        .expect("rerun");
    assert!(out.status.success());
    let partials = std::fs::read_dir(&out_dir)
        .expect("list")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "partial"))
        })
        .count();
    assert_eq!(partials, 0);
}

/// The shipped blobs are built into the binary: a `windswarm` copied out of the clone (as
/// `cargo install` leaves it) runs the main job with weights/default.bin, named by its path
/// in the repository and its identity, from a working directory with no weights/ in sight.
#[test]
fn a_binary_copied_out_of_the_tree_runs_with_the_shipped_weights() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().expect("tempdir");
    let exe = dir.path().join("windswarm");
    std::fs::copy(env!("CARGO_BIN_EXE_windswarm"), &exe).expect("copy the binary");
    let mission = dir.path().join("short.toml");
    std::fs::copy(root.join("examples/missions/short_profile.toml"), &mission).expect("mission");
    let out = Command::new(&exe)
        .current_dir(dir.path())
        .args([
            "run",
            "--seed",
            "3",
            "--truth-stride",
            "4",
            "--truth-t-step",
            "50",
        ])
        .args(["--pinn-steps", "2", "--pinn-batch", "64", "--quiet"])
        .args(["--mission", "short.toml", "--out-dir", "out"])
        .output()
        .expect("run the copied windswarm");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let shipped =
        sim_host::blob_choice::WeightsBlob::shipped(sim_host::flight::sensors::NoiseMode::None);
    assert!(stdout.contains(&shipped.label()), "{stdout}");
    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/metrics.json")).expect("metrics.json"),
    )
    .expect("metrics.json parses");
    assert_eq!(metrics["weights"], shipped.label());
    assert!(metrics["score"]["from_network"].as_u64().unwrap_or(0) > 0);
}
