//! `sim-host fly` and `sim-host dataset` end to end, through the real atmosphere.

use sim_host::formats::flight_log::FlightLog;
use std::path::Path;
use std::process::{Command, Output};

fn sim_host(args: &[&str], threads: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sim-host"));
    c.args(args).env("RUST_BACKTRACE", "0");
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t);
    }
    c.output().unwrap()
}

fn ok(out: &Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    text
}

fn err(out: &Output) -> String {
    assert!(
        !out.status.success(),
        "expected failure: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn short_mission(dir: &Path) -> String {
    let p = dir.join("short.toml");
    std::fs::write(
        &p,
        "duration_s = 40\n[pattern]\nkind = \"profile\"\nto_m = 100\nstart_s = 5\nend_s = 39\n",
    )
    .unwrap();
    p.to_str().unwrap().to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn dataset_realization_is_the_fly_of_its_seed_and_threads_do_not_matter() {
    let dir = tempfile::tempdir().unwrap();
    let mission = short_mission(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let args = |out: &Path| {
        vec![
            "dataset",
            "--regimes",
            "low,high",
            "--realizations",
            "4",
            "--formation",
            "cross5",
            "--seed",
            "1000",
            "--noise",
            "typical",
            "--mission",
            &mission,
            "--out",
            s(out),
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let run = |out: &Path, t| {
        let a = args(out);
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        ok(&sim_host(&refs, Some(t)))
    };
    run(&a, "1");
    run(&b, "2");
    for name in [
        "flight_000.csv",
        "flight_001.csv",
        "flight_002.csv",
        "flight_003.csv",
        "manifest.json",
        "wind_histogram.png",
    ] {
        let x = std::fs::read(a.join(name)).unwrap();
        let y = std::fs::read(b.join(name)).unwrap();
        assert!(x == y, "{name} differs between RAYON_NUM_THREADS=1 and 2");
    }
    // Realization 3: seed 1003, regime regimes[3 % 2] = high.
    let single = dir.path().join("single.csv");
    let fly = [
        "fly",
        "--regime",
        "high",
        "--seed",
        "1003",
        "--formation",
        "cross5",
        "--noise",
        "typical",
        "--mission",
        &mission,
        "--out",
        s(&single),
    ];
    ok(&sim_host(&fly, None));
    assert_eq!(
        std::fs::read(&single).unwrap(),
        std::fs::read(a.join("flight_003.csv")).unwrap()
    );
    let log = FlightLog::read(&single).unwrap();
    assert_eq!(log.rows.len(), 5 * 401);
    assert!(log.rows.iter().all(|r| r.is_finite()));
}

#[test]
fn fly_writes_log_and_truth_and_noise_changes_only_navigation_columns() {
    let dir = tempfile::tempdir().unwrap();
    let mission = short_mission(dir.path());
    let (clean, noisy, truth) = (
        dir.path().join("c.csv"),
        dir.path().join("n.csv"),
        dir.path().join("t.nc"),
    );
    let base = [
        "fly",
        "--regime",
        "moderate",
        "--seed",
        "7",
        "--formation",
        "square4",
        "--mission",
        &mission,
    ];
    let mut a: Vec<&str> = base.to_vec();
    a.extend([
        "--out",
        s(&clean),
        "--truth-out",
        s(&truth),
        "--truth-t-step",
        "20",
        "--truth-stride",
        "4",
    ]);
    let text = ok(&sim_host(&a, None));
    assert!(text.contains("flew 4 x 40 s"), "{text}");
    assert_eq!(&std::fs::read(&truth).unwrap()[..3], b"CDF");
    let mut b: Vec<&str> = base.to_vec();
    b.extend(["--noise", "typical", "--out", s(&noisy)]);
    ok(&sim_host(&b, None));
    let (c, n) = (
        FlightLog::read(&clean).unwrap(),
        FlightLog::read(&noisy).unwrap(),
    );
    assert_eq!(c.rows.len(), n.rows.len());
    for (x, y) in c.rows.iter().zip(&n.rows) {
        assert_eq!(
            (x.t, x.uas, x.thrust_cmd, x.pos_ref, x.wind),
            (y.t, y.uas, y.thrust_cmd, y.pos_ref, y.wind)
        );
        assert_ne!(x.vel, y.vel);
        assert!((x.euler.roll - y.euler.roll).abs() < 0.05);
    }
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let fly = |extra: &[&str]| {
        let mut a = vec!["fly", "--out", s(&out)];
        a.extend_from_slice(extra);
        err(&sim_host(&a, None))
    };
    let e = fly(&["--formation", "grid9x9"]);
    assert!(
        e.contains("unknown formation `grid9x9`") && e.contains("grid4x4"),
        "{e}"
    );
    let e = fly(&["--regime", "stormy"]);
    assert!(e.contains("stormy"), "{e}");
    let e = fly(&["--noise", "loud"]);
    assert!(e.contains("loud") && e.contains("typical"), "{e}");

    let mission = dir.path().join("bad_mission.toml");
    std::fs::write(
        &mission,
        "[pattern]\nkind = \"up_down\"\ntop_m = 2000\nrate_m_s = 3\ncycles = 1\n",
    )
    .unwrap();
    let e = fly(&["--mission", s(&mission)]);
    assert!(
        e.contains("outside the wind domain") && e.contains("2000"),
        "{e}"
    );
    std::fs::write(&mission, "[pattern]\nkind = \"profile\"\nto_m = \"high\"\n").unwrap();
    let e = fly(&["--mission", s(&mission)]);
    assert!(
        e.contains("bad_mission.toml") && e.contains("`to_m`") && e.contains("high"),
        "{e}"
    );

    let formation = dir.path().join("wide.toml");
    std::fs::write(
        &formation,
        "slots = [{ n = 0, e = 0 }, { n = 0, e = 140 }]\n",
    )
    .unwrap();
    let e = fly(&["--formation", s(&formation)]);
    assert!(
        e.contains("uas 1") && e.contains("outside the wind domain"),
        "{e}"
    );

    let config = dir.path().join("cfg.toml");
    std::fs::write(&config, "[controller]\nkp_att = [1.3, 1.3]\n").unwrap();
    let e = fly(&["--config", s(&config)]);
    assert!(e.contains("cfg.toml") && e.contains("kp_att"), "{e}");
    assert!(!out.exists(), "no partial output after a failure");

    let e = err(&sim_host(
        &[
            "dataset",
            "--seed",
            "1",
            "--realizations",
            "0",
            "--out",
            s(&dir.path().join("d")),
        ],
        None,
    ));
    assert!(e.contains("realizations"), "{e}");
}

/// `sim-host fly` and `windswarm run` share one set of defaults (cross5, seed 7): the flight
/// with no options is the end-to-end job's.
#[test]
fn fly_defaults_are_the_pipelines() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, explicit) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    let text = ok(&sim_host(&["fly", "--out", s(&plain)], None));
    assert!(
        text.contains("flew 5 x 400 s") && text.contains("(seed 7)"),
        "{text}"
    );
    let args = [
        "fly",
        "--formation",
        "cross5",
        "--seed",
        "7",
        "--regime",
        "moderate",
    ];
    let mut b = args.to_vec();
    b.extend(["--out", s(&explicit)]);
    ok(&sim_host(&b, None));
    assert!(std::fs::read(&plain).unwrap() == std::fs::read(&explicit).unwrap());
}

/// A refused input prints `Error:` and its causes, never a stack trace, even where
/// `RUST_BACKTRACE=1` is set (developers' shells): `sim_host::cli_error`.
#[test]
fn a_refused_input_prints_its_message_without_a_backtrace() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(["identify", "--log", s(&missing), "--out"])
        .arg(dir.path().join("a.toml"))
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let e = err(&out);
    assert!(
        e.starts_with("Error: cannot read ") && e.contains("missing.csv"),
        "{e}"
    );
    assert!(!e.contains("backtrace"), "{e}");
}
