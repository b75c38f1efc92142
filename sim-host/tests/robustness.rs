//! The robustness study's pieces: the simulator's thrust scale and held heading, the airframe
//! that inverts a perturbed vehicle exactly, and the result table.

use estimator_core::{AirframeParams, HostEstimator};
use sim_host::atmosphere::Regime;
use sim_host::estimator_setup::estimator_params;
use sim_host::eval::replay::{replay, score};
use sim_host::flight::config::FlightConfig;
use sim_host::flight::mission::Mission;
use sim_host::flight::sensors::NoiseMode;
use sim_host::formats::flight_log::FlightLog;
use sim_host::robustness::{
    CELLS, ResultRow, fly_one, read_csv, summary_markdown, true_estimator_airframe, write_csv,
};

/// The drag inversion's RMSE against the instantaneous true wind (N, E, D) on `log` with
/// `airframe`, after the first 2 s (a vehicle whose thrust differs from its model starts out
/// of trim, with rotor speeds the inversion's motor state does not know).
fn physics_error(log: &FlightLog, airframe: AirframeParams) -> [f64; 3] {
    let params = estimator_params(
        Some(&FlightConfig {
            airframe,
            ..FlightConfig::default()
        }),
        None,
    );
    let samples = replay(log, 0.1, || Box::new(HostEstimator::physics_only(&params)));
    score(&samples, |s| s.t > 2.0)
        .physics_vs_raw_truth
        .rmse
        .to_array()
}

fn flown(cell: &str) -> (FlightConfig, FlightLog) {
    let c = CELLS.iter().find(|c| c.name == cell).unwrap();
    let config = c.config(NoiseMode::None);
    let rows = fly_one(&config, &Mission::paper(), Regime::Low, 30015).unwrap();
    (config, FlightLog { rows })
}

/// With exact states the inversion with `true_estimator_airframe` recovers the wind of a
/// vehicle whose thrust is 10 % above its model to the paper vehicle's accuracy; the paper's
/// airframe does not.
#[test]
fn a_thrust_scaled_vehicle_is_inverted_exactly_by_its_effective_airframe() {
    let (_, paper_log) = flown("paper airframe");
    let reference = physics_error(&paper_log, AirframeParams::PAPER);
    let (config, log) = flown("thrust +10 %");
    assert_eq!(config.thrust_scale, 1.1);
    let exact = physics_error(&log, true_estimator_airframe(&config));
    let paper = physics_error(&log, AirframeParams::PAPER);
    for k in 0..3 {
        assert!(
            exact[k] < 2.0 * reference[k] + 0.005,
            "{k}: {exact:?} vs {reference:?}"
        );
        assert!(
            paper[k] > 10.0 * exact[k],
            "{k}: paper {paper:?}, exact {exact:?}"
        );
    }
}

/// A vehicle holding a 90 deg heading logs it, tracks as well as at yaw 0, and the drag
/// inversion with the logged yaw is as accurate as at yaw 0.
#[test]
fn a_held_heading_is_flown_logged_and_inverted() {
    let (_, zero) = flown("paper airframe");
    let (config, turned) = flown("yaw held 90 deg");
    assert_eq!(config.controller.yaw_deg, 90.0);
    let yaw_err = turned
        .rows
        .iter()
        .skip(100)
        .map(|r| (r.euler.yaw - std::f64::consts::FRAC_PI_2).abs())
        .fold(0.0, f64::max);
    assert!(yaw_err < 0.01, "heading error {yaw_err} rad");
    let (e0, e90) = (
        physics_error(&zero, AirframeParams::PAPER),
        physics_error(&turned, AirframeParams::PAPER),
    );
    for k in 0..3 {
        assert!(
            e90[k] < 2.0 * e0[k] + 0.005,
            "{k}: yaw 90 {e90:?}, yaw 0 {e0:?}"
        );
    }
    let (_, turning) = flown("yaw turning 6 deg/s");
    let yaw_span = turning
        .rows
        .iter()
        .map(|r| r.euler.yaw)
        .fold(f64::NEG_INFINITY, f64::max)
        - turning
            .rows
            .iter()
            .map(|r| r.euler.yaw)
            .fold(f64::INFINITY, f64::min);
    assert!(
        yaw_span > 6.0,
        "a turning heading wraps through every angle: span {yaw_span}"
    );
}

/// The CSV reads back, and the table shows each cell's `true / paper / identified` means.
#[test]
fn results_round_trip_and_tabulate() {
    let row = |seed, model: &str, rmse| ResultRow {
        seed,
        cell: "drag +30 %".into(),
        noise: "none".into(),
        estimator: "physics".into(),
        model: model.into(),
        rmse,
    };
    let rows = vec![
        row(1, "true", [0.1, 0.1, 0.2]),
        row(2, "true", [0.3, 0.3, 0.4]),
        row(1, "paper", [1.0, 1.0, 0.5]),
        row(1, "identified", [0.22, 0.22, 0.33]),
    ];
    let csv = write_csv(&rows);
    assert_eq!(read_csv(&csv, "t.csv").unwrap(), rows);
    assert!(read_csv("a,b\n", "t.csv").unwrap_err().contains("t.csv"));
    let md = summary_markdown(&rows, &["drag +30 %"]);
    // Horizontal: true is the mean of 0.1 and 0.3; identified / true = 1.1.
    assert!(
        md.contains("| drag +30 % | 0.200 / 1.000 / 0.220 |"),
        "{md}"
    );
    assert!(md.contains("1.100 |"), "{md}");
}

/// A network scored beside the shipped ones (`--extra-weights`) gets its own column, right
/// after the shipped network of its noise mode.
#[test]
fn an_extra_network_gets_a_column_beside_the_shipped_one() {
    let row = |estimator: &str, noise: &str, h| ResultRow {
        seed: 1,
        cell: "mass +10 %".into(),
        noise: noise.into(),
        estimator: estimator.into(),
        model: "paper".into(),
        rmse: [h, h, 0.5],
    };
    let rows = vec![
        row("default.bin", "none", 0.7),
        row("randomised_airframe.bin", "none", 0.25),
        row("typical.bin", "typical", 0.6),
    ];
    let md = summary_markdown(&rows, &["mass +10 %"]);
    let head = md
        .lines()
        .find(|l| l.starts_with("| vehicle flown"))
        .unwrap();
    let (d, r, t) = (
        head.find("default.bin, exact").unwrap(),
        head.find("randomised_airframe.bin, exact").unwrap(),
        head.find("physics, typical noise").unwrap(),
    );
    assert!(d < r && r < t, "{head}");
    assert!(
        md.contains("NaN / 0.700 / NaN | NaN / 0.250 / NaN |"),
        "{md}"
    );
}

/// The command on one seed of the tuning set writes its four files, and summary.md carries
/// the cost table fitted over its 12 flights, between the RMSE tables and the check table.
#[test]
fn the_command_writes_the_tables_and_the_cost_of_an_identification_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args([
            "robustness",
            "--seed-set",
            "identification-tuning",
            "--seeds",
            "1",
        ])
        .arg("--out-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
    let rows = read_csv(&read("results.csv"), "results.csv").unwrap();
    assert!(rows.iter().all(|r| r.seed == 30000));
    assert_eq!(read("identification.csv").lines().count(), 1 + CELLS.len());
    let md = read("summary.md");
    let (vertical, cost, check) = (
        md.find("vertical (D)").unwrap(),
        md.find("What an identification error costs").unwrap(),
        md.find("Self-consistency").unwrap(),
    );
    assert!(vertical < cost && cost < check, "{md}");
    for line in [
        "| horizontal | drag per unit mass |",
        "| vertical | thrust scale |",
    ] {
        let row = md
            .lines()
            .find(|l| l.starts_with(line))
            .unwrap_or_else(|| panic!("{md}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[5], CELLS.len().to_string(), "{row}");
        let k: f64 = cells[3].parse().unwrap();
        assert!(k.is_finite() && k > 0.0, "{row}");
    }
}
