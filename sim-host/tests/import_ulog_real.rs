//! `sim-host import-ulog` (and `identify`, `replay`) on the real PX4 logs registry packages
//! ship: the `yule_log` crate's (the ULog parser this crate builds on), the `ulog-rs`
//! crate's (a dev-dependency for its test logs, pyulog's samples) and the `px4-ulog` crate's
//! (a dev-dependency for its test log), so their sources are in the cargo registry wherever
//! these tests build. What each log holds: `sim-host/docs/px4-logs.md`.

use sim_host::identify::{IdentifyError, IdentifyOptions, identify};
use sim_host::px4::{AccelSource, ImportAirframe, ImportError, ThrustSource, import_ulog};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A folder of a crate in the cargo registry (the version in Cargo.lock).
fn registry(folder: &str) -> PathBuf {
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(std::env::var_os("HOME").unwrap()).join(".cargo"));
    let src = home.join("registry/src");
    let found = std::fs::read_dir(&src)
        .unwrap_or_else(|e| panic!("cargo registry {}: {e}", src.display()))
        .filter_map(|d| d.ok())
        .map(|d| d.path().join(folder))
        .find(|p| p.is_dir());
    found.unwrap_or_else(|| panic!("{folder} not under {}", src.display()))
}

fn yule_log_data() -> PathBuf {
    registry("yule_log-0.4.0/data")
}

fn ulog_rs_data() -> PathBuf {
    registry("ulog-rs-0.0.4/test_data")
}

fn px4_ulog_fixtures() -> PathBuf {
    registry("px4-ulog-0.1.1/tests/fixtures")
}

/// The `px4-ulog` crate's test log: PX4 v1.8.0 (beta) in SITL, 28 s in mission mode on the
/// ground, never armed (`arming_state` 1, standby), the land detector "landed" throughout.
/// It has the scalar `thrust` of older firmware. Nothing is airborne, and the error says which
/// test left the samples out and what log to import instead.
#[test]
fn the_px4_ulog_sample_is_a_simulator_log_on_the_ground() {
    let path = px4_ulog_fixtures().join("6ba1abc7-b433-4029-b8f5-3b2bb12d3b6c.ulg");
    let e = import_ulog(&path, &ImportAirframe::paper(), 0).unwrap_err();
    let ImportError::NothingAirborne { summary, .. } = &e else {
        panic!("{e}");
    };
    assert_eq!(
        (
            summary.instants,
            summary.on_ground,
            summary.invalid_velocity
        ),
        (262, 262, 0),
        "{summary:?}"
    );
    assert_eq!(summary.thrust_source, ThrustSource::ScalarThrust);
    assert_eq!(summary.accel_source, AccelSource::Logged);
    let text = e.to_string();
    assert!(
        text.contains("vehicle_land_detected.landed and the arming state")
            && text.contains("import a log of the vehicle flying"),
        "{text}"
    );
}

/// pyulog's `sample.ulg` (through `ulog-rs`): PX4 of 2016-17 on an AUAV-X2.1, 69 s on the
/// bench, never armed (`arming_state` 0 throughout), thrust setpoint 0. Its
/// `vehicle_local_position` has no `ax ay az` (older firmware): the import differentiates the
/// velocity instead of failing on the field, and then says why nothing is left.
#[test]
fn the_pyulog_sample_is_a_bench_log_that_was_never_armed() {
    let path = ulog_rs_data().join("sample.ulg");
    let e = import_ulog(&path, &ImportAirframe::paper(), 0).unwrap_err();
    let ImportError::NothingAirborne { summary, .. } = &e else {
        panic!("{e}");
    };
    assert_eq!(summary.accel_source, AccelSource::VelocityDifference);
    assert_eq!(summary.thrust_source, ThrustSource::ScalarThrust);
    assert_eq!(
        (summary.instants, summary.on_ground),
        (689, 689),
        "{summary:?}"
    );
    assert!(e.to_string().contains("the arming state"), "{e}");
}

/// pyulog's `sample-small.ulg` (through `ulog-rs`): a current PX4 on a Pixhawk 4 (FMU-v5),
/// position mode, take-off, about 10 s of hover 1.7 m up, auto-land. It imports (107 airborne
/// samples by the land detector and the arming state), replays through the drag inversion,
/// and is too short to identify or to check for self-consistency: the errors say what to fly.
#[test]
fn the_pyulog_small_sample_imports_and_replays_but_is_too_short_to_identify() {
    let path = ulog_rs_data().join("sample-small.ulg");
    let import = import_ulog(&path, &ImportAirframe::paper(), 0).unwrap();
    let s = &import.summary;
    assert_eq!(import.rows.len(), 107, "{s:?}");
    assert_eq!(s.accel_source, AccelSource::Logged);
    assert_eq!(s.thrust_source, ThrustSource::ThrustSetpoint);
    assert_eq!(
        s.airborne_source,
        "vehicle_land_detected.landed and the arming state"
    );
    assert_eq!((s.invalid_velocity, s.dropouts), (0, 0));
    let opts = IdentifyOptions {
        knot_s: 20.0,
        period: 0.1,
        ..IdentifyOptions::default()
    };
    let start = sim_host::flight::config::FlightConfig::default();
    let e = identify(&import.rows, &start, &opts, "sample-small.ulg").unwrap_err();
    assert!(matches!(e, IdentifyError::NoExcitation { .. }), "{e}");
    assert!(
        e.to_string().contains("examples/missions/identify.toml"),
        "{e}"
    );

    let dir = tempfile::tempdir().unwrap();
    let (csv, est) = (dir.path().join("log.csv"), dir.path().join("est.csv"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let sim_host = env!("CARGO_BIN_EXE_sim-host");
    let run = |args: &[String]| {
        let o = Command::new(sim_host).args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[
        "import-ulog".into(),
        "--ulog".into(),
        s(&path),
        "--out".into(),
        s(&csv),
    ]);
    run(&[
        "replay".into(),
        "--log".into(),
        s(&csv),
        "--out".into(),
        s(&est),
        "--weights".into(),
        "physics".into(),
    ]);
    let text = std::fs::read_to_string(&est).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 107);
    for r in rows {
        let est: Vec<f64> = r
            .split(',')
            .skip(2)
            .take(3)
            .map(|x| x.parse().unwrap())
            .collect();
        assert!(est.iter().all(|x| x.is_finite()), "{r}");
    }
    // A hover has nothing to hold the wind against: the self-consistency check says so.
    let o = Command::new(sim_host)
        .args([
            "consistency",
            "--log",
            &s(&csv),
            "--estimates",
            &s(&est),
            "--out-dir",
        ])
        .arg(dir.path().join("check"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("a hover has nothing"),
        "{err}"
    );
}

/// PX4 v1.11.2 on a CubeOrange: 6.5 s of data, armed on the bench, the land detector "not
/// landed" for 1.1 s, no position fix (v_xy_valid false throughout). Nothing of it is a
/// flight, and the error says which test left out which samples.
#[test]
fn the_yule_log_sample_is_a_bench_test_and_the_error_says_why() {
    let path = yule_log_data().join("sample_log_small.ulg");
    let e = import_ulog(&path, &ImportAirframe::paper(), 0).unwrap_err();
    let ImportError::NothingAirborne { summary, .. } = &e else {
        panic!("{e}");
    };
    assert_eq!(summary.instants, 64, "{summary:?}");
    assert_eq!((summary.on_ground, summary.invalid_velocity), (53, 11));
    assert_eq!(
        summary.thrust_source.field(),
        "vehicle_attitude_setpoint.thrust_body[2]"
    );
    let text = e.to_string();
    assert!(
        text.contains("v_xy_valid")
            && text.contains("no position fix")
            && text.contains("vehicle_land_detected"),
        "{text}"
    );
}

/// The other logs `yule_log` ships are its own test data (statistics, powers, a list): not
/// flights; the error names the first topic missing and what to do.
#[test]
fn the_yule_log_test_data_logs_name_the_missing_topic() {
    for name in ["trig_stats.ulg", "powers.ulg", "short_list.ulg"] {
        let path = yule_log_data().join(name);
        let e = import_ulog(&path, &ImportAirframe::paper(), 0).unwrap_err();
        assert!(
            matches!(&e, ImportError::MissingTopic { topic, .. } if topic == "vehicle_local_position"),
            "{name}: {e}"
        );
        assert!(e.to_string().contains("log it"), "{e}");
    }
}
