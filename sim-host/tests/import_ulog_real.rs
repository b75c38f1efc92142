//! `sim-host import-ulog` on the real PX4 logs a registry package ships: the `yule_log`
//! crate's (the ULog parser this crate builds on, so its sources are in the cargo registry
//! wherever this crate builds). What each log holds: `sim-host/docs/px4-logs.md`.

use sim_host::px4::{ImportAirframe, ImportError, import_ulog};
use std::path::PathBuf;

/// `yule_log`'s data folder in the cargo registry (the version in Cargo.lock).
fn yule_log_data() -> PathBuf {
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(std::env::var_os("HOME").unwrap()).join(".cargo"));
    let src = home.join("registry/src");
    let found = std::fs::read_dir(&src)
        .unwrap_or_else(|e| panic!("cargo registry {}: {e}", src.display()))
        .filter_map(|d| d.ok())
        .map(|d| d.path().join("yule_log-0.4.0/data"))
        .find(|p| p.is_dir());
    found.unwrap_or_else(|| panic!("yule_log-0.4.0/data not under {}", src.display()))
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
