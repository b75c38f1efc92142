//! `sim-host import-ulog` on ULogs written here byte by byte (PX4's published format:
//! header, flag bits, formats, subscriptions, data), then replayed like a simulated log
//! (through the qemu route too when it can run: `support/qemu.rs`).

use estimator_core::{DragInversion, FeatureFrame, PhysicsParams};
use sim_host::formats::flight_log::FlightLog;
use sim_host::px4::{ImportAirframe, ImportError, import_ulog};
use std::path::Path;
use std::process::Command;

#[path = "support/qemu.rs"]
mod qemu;

/// A minimal ULog writer (file format version 1).
struct ULog {
    bytes: Vec<u8>,
    next_id: u16,
}

impl ULog {
    fn new() -> Self {
        let mut bytes = b"ULog\x01\x12\x35".to_vec();
        bytes.push(1);
        bytes.extend_from_slice(&0u64.to_le_bytes());
        let mut u = Self { bytes, next_id: 0 };
        u.message(b'B', &[0u8; 40]); // flag bits: no flags, no appended data
        u
    }
    fn message(&mut self, kind: u8, body: &[u8]) {
        self.bytes
            .extend_from_slice(&(body.len() as u16).to_le_bytes());
        self.bytes.push(kind);
        self.bytes.extend_from_slice(body);
    }
    /// Declares `name` with `fields` after the timestamp (the definitions section).
    fn format(&mut self, name: &str, fields: &str) {
        self.message(
            b'F',
            format!("{name}:uint64_t timestamp;{fields}").as_bytes(),
        );
    }
    /// Subscribes to instance 0 of `name` (the data section).
    fn subscribe(&mut self, name: &str) -> u16 {
        let id = self.next_id;
        self.next_id += 1;
        let mut body = vec![0u8];
        body.extend_from_slice(&id.to_le_bytes());
        body.extend_from_slice(name.as_bytes());
        self.message(b'A', &body);
        id
    }
    fn data(&mut self, id: u16, t_us: u64, values: &[f32]) {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.data_bytes(id, t_us, &bytes);
    }
    fn data_bytes(&mut self, id: u16, t_us: u64, bytes: &[u8]) {
        let mut body = id.to_le_bytes().to_vec();
        body.extend_from_slice(&t_us.to_le_bytes());
        body.extend_from_slice(bytes);
        self.message(b'D', &body);
    }
}

const ROLL: f64 = 0.1;
const PITCH: f64 = -0.05;
const YAW_RATE: f64 = 0.3;

fn quaternion(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

struct Flight {
    attitude: bool,
    trajectory: bool,
    /// The thrust as the older firmware logs it: `vehicle_attitude_setpoint.thrust`.
    scalar_thrust: bool,
    /// Landed before this time and after `landed_from`, s (a land detector is logged).
    landed_until: Option<f64>,
    landed_from: Option<f64>,
    /// Local positions left out in this span of seconds (a log dropout).
    dropout: Option<(f64, f64)>,
    /// `vehicle_local_position` has `ax ay az` (PX4 >= 1.8). Without them (older firmware)
    /// the velocity accelerates: `vx = 0.5 + 0.005 t^2`, `vz = -0.1 - 0.01 t^2`, so dv/dt is
    /// the same `0.01 t`, `-0.02 t` the newer log states.
    accel_logged: bool,
}

/// 20 s of a yawing vehicle: states linear in time (so linear interpolation is exact),
/// local position and thrust at 50 Hz, attitude at 100 Hz, setpoints stepping at 1 Hz.
fn write_flight(path: &Path, f: &Flight) {
    let mut u = ULog::new();
    u.format(
        "vehicle_local_position",
        if f.accel_logged {
            "float x;float y;float z;float vx;float vy;float vz;float ax;float ay;float az;"
        } else {
            "float x;float y;float z;float vx;float vy;float vz;"
        },
    );
    u.format("vehicle_attitude", "float[4] q;");
    u.format("vehicle_thrust_setpoint", "float[3] xyz;");
    u.format("vehicle_attitude_setpoint", "float roll_body;float thrust;");
    u.format("trajectory_setpoint", "float[3] position;");
    u.format("vehicle_land_detected", "bool landed;");
    u.format("telemetry_heartbeat", "uint8_t state;");
    let lp = u.subscribe("vehicle_local_position");
    let att = f.attitude.then(|| u.subscribe("vehicle_attitude"));
    let th = u.subscribe(if f.scalar_thrust {
        "vehicle_attitude_setpoint"
    } else {
        "vehicle_thrust_setpoint"
    });
    let tr = f.trajectory.then(|| u.subscribe("trajectory_setpoint"));
    let land = f.landed_until.map(|_| u.subscribe("vehicle_land_detected"));
    let heartbeat = u.subscribe("telemetry_heartbeat");
    for i in 0..=2000u64 {
        let t_us = 1_000_000 + i * 10_000;
        let t = t_us as f64 * 1e-6;
        if i % 2 == 0 && !f.dropout.is_some_and(|(a, b)| t > a && t < b) {
            let v = [
                2.0 + 0.5 * t,
                -1.0 + 0.25 * t,
                -10.0 - 0.1 * t,
                0.5,
                0.25,
                -0.1,
                0.01 * t,
                0.0,
                -0.02 * t,
            ];
            if f.accel_logged {
                u.data(lp, t_us, &v.map(|x| x as f32));
            } else {
                let (vx, vz) = (0.5 + 0.005 * t * t, -0.1 - 0.01 * t * t);
                let old = [v[0], v[1], v[2], vx, v[4], vz];
                u.data(lp, t_us, &old.map(|x| x as f32));
            }
        }
        if let Some(att) = att {
            let q = quaternion(ROLL, PITCH, YAW_RATE * (t + 0.005 - 1.0));
            u.data(att, t_us + 5_000, &q.map(|x| x as f32));
        }
        let thrust = (0.4 + 0.001 * t) as f32;
        if i % 2 == 1 && f.scalar_thrust {
            u.data(th, t_us, &[0.0, thrust]);
        } else if i % 2 == 1 {
            u.data(th, t_us, &[0.0, 0.0, -thrust]);
        }
        if let Some(land) = land.filter(|_| i % 50 == 0) {
            let landed = t < f.landed_until.unwrap() || f.landed_from.is_some_and(|x| t >= x);
            u.data_bytes(land, t_us, &[u8::from(landed)]);
        }
        if i % 100 == 0 {
            u.data_bytes(heartbeat, t_us, &[1]);
        }
        if let Some(tr) = tr.filter(|_| i % 100 == 0) {
            u.data(tr, t_us, &[t.floor() as f32, 0.5, -10.0]);
        }
    }
    std::fs::write(path, &u.bytes).unwrap();
}

const FULL: Flight = Flight {
    attitude: true,
    trajectory: true,
    scalar_thrust: false,
    landed_until: None,
    landed_from: None,
    dropout: None,
    accel_logged: true,
};

#[test]
fn a_yawing_flight_imports_at_10_hz_with_its_euler_attitude() {
    let dir = tempfile::tempdir().unwrap();
    let ulg = dir.path().join("flight.ulg");
    write_flight(&ulg, &FULL);
    let air = ImportAirframe { max_thrust_n: 50.0 };
    let import = import_ulog(&ulg, &air, 3).unwrap();
    assert_eq!(import.summary.without_reference, 0);
    let rows = import.rows;
    // Topics overlap from 1.01 s (the first thrust sample) to 20.99 s: 200 samples.
    assert_eq!(rows.len(), 200);
    let mut phys_tilt = DragInversion::new(&PhysicsParams::DEFAULT);
    let mut phys_logged = DragInversion::new(&PhysicsParams::DEFAULT);
    for (k, r) in rows.iter().enumerate() {
        let at = 1.01 + k as f64 * 0.1;
        assert_eq!(r.t, k as f64 / 10.0);
        assert_eq!(r.uas, 3);
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() < 2e-5 * (1.0 + b.abs()),
                "{what} at {at}: {a} vs {b}"
            )
        };
        close(r.pos[0], 2.0 + 0.5 * at, "n");
        close(r.pos[2], -10.0 - 0.1 * at, "d");
        close(r.vel[1], 0.25, "ve");
        close(r.acc[0], 0.01 * at, "an");
        close(r.acc[2], -0.02 * at, "ad");
        close(r.thrust_cmd, (0.4 + 0.001 * at) * 50.0, "thrust_cmd");
        // The setpoint holds the last 1 Hz step.
        assert_eq!(
            r.pos_ref,
            sim_host::ned::PositionNed::new((at - 1e-9).floor().max(1.0), 0.5, -10.0),
            "ref at {at}"
        );
        let yaw = YAW_RATE * (at - 1.0);
        close(r.euler.yaw, yaw.sin().atan2(yaw.cos()), "yaw");
        // The logged attitude, as 3-2-1 Euler angles.
        close(r.euler.roll, ROLL, "roll");
        close(r.euler.pitch, PITCH, "pitch");
        // The drag inversion with the logged yaw sees the vehicle the network sees at yaw 0.
        let mut frame =
            FeatureFrame::from_array([0.5, 0.25, -0.1, 0.01, 0.0, -0.02, 25.0, 0.0, 0.0, 0.0, 0.0]);
        frame.roll = r.euler.roll as f32;
        frame.pitch = r.euler.pitch as f32;
        let w_logged = phys_logged.update(&frame, r.euler.yaw as f32).unwrap().wind;
        let w_tilt = phys_tilt
            .update(&frame.yaw_free(r.euler.yaw as f32), 0.0)
            .unwrap()
            .wind;
        for (x, y) in w_tilt.to_array().into_iter().zip(w_logged.to_array()) {
            assert!((x - y).abs() < 1e-3, "physics at {at}: {x} vs {y}");
        }
    }
    let e = sim_host::ned::Euler321::from_quaternion(quaternion(ROLL, PITCH, 0.3));
    assert!(
        (e.roll - ROLL).abs() < 1e-12
            && (e.pitch - PITCH).abs() < 1e-12
            && (e.yaw - 0.3).abs() < 1e-12
    );
}

#[test]
fn a_dropout_leaves_a_gap_instead_of_invented_samples() {
    let dir = tempfile::tempdir().unwrap();
    let ulg = dir.path().join("dropout.ulg");
    write_flight(
        &ulg,
        &Flight {
            dropout: Some((10.0, 11.0)),
            ..FULL
        },
    );
    let rows = import_ulog(&ulg, &ImportAirframe::paper(), 0).unwrap().rows;
    let gap: Vec<f64> = rows
        .windows(2)
        .map(|w| w[1].t - w[0].t)
        .filter(|d| *d > 0.15)
        .collect();
    assert_eq!(gap.len(), 1, "{gap:?}");
    assert!(rows.len() < 200 && rows.len() > 180);
}

#[test]
fn missing_topics_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let ulg = dir.path().join("bad.ulg");
    write_flight(
        &ulg,
        &Flight {
            attitude: false,
            ..FULL
        },
    );
    let e = import_ulog(&ulg, &ImportAirframe::paper(), 0).unwrap_err();
    assert!(
        matches!(&e, ImportError::MissingTopic { topic, .. } if topic == "vehicle_attitude"),
        "{e}"
    );
    write_flight(
        &ulg,
        &Flight {
            trajectory: false,
            ..FULL
        },
    );
    std::fs::write(&ulg, b"not a ulog at all").unwrap();
    let e = import_ulog(&ulg, &ImportAirframe::paper(), 0).unwrap_err();
    assert!(matches!(e, ImportError::Parse { .. }), "{e}");
}

/// Older firmware's scalar thrust, no setpoint topic, and take-off and landing by the land
/// detector: the import keeps the airborne part, scales the scalar thrust, and writes the
/// logged position as reference where no setpoint exists.
#[test]
fn old_thrust_field_land_detector_and_no_setpoint() {
    let dir = tempfile::tempdir().unwrap();
    let ulg = dir.path().join("old.ulg");
    write_flight(
        &ulg,
        &Flight {
            scalar_thrust: true,
            trajectory: false,
            landed_until: Some(5.0),
            landed_from: Some(15.0),
            ..FULL
        },
    );
    let import = import_ulog(&ulg, &ImportAirframe { max_thrust_n: 50.0 }, 0).unwrap();
    let s = &import.summary;
    assert_eq!(s.thrust_source, sim_host::px4::ThrustSource::ScalarThrust);
    assert_eq!(s.without_reference, import.rows.len());
    // Land detector at 1 Hz: airborne from its 5 s message to its 15 s one.
    assert_eq!(import.rows.len(), 100, "{s:?}");
    assert_eq!(s.on_ground, s.instants - 100);
    for r in &import.rows {
        let at = 1.01 + r.t;
        assert!((5.0..15.0).contains(&at), "{at}");
        assert!((r.thrust_cmd - (0.4 + 0.001 * at) * 50.0).abs() < 1e-4);
        assert_eq!(r.pos_ref, r.pos);
    }
}

/// PX4 <= 1.7 logs `vehicle_local_position` without `ax ay az`: the import differentiates
/// the logged velocity (centred between neighbouring samples), says so, and gets the
/// acceleration the newer field would state.
#[test]
fn an_old_log_without_accelerations_gets_them_from_the_velocity() {
    let dir = tempfile::tempdir().unwrap();
    let ulg = dir.path().join("old.ulg");
    write_flight(
        &ulg,
        &Flight {
            accel_logged: false,
            ..FULL
        },
    );
    let import = import_ulog(&ulg, &ImportAirframe::paper(), 0).unwrap();
    assert_eq!(
        import.summary.accel_source,
        sim_host::px4::AccelSource::VelocityDifference
    );
    assert_eq!(import.rows.len(), 200);
    // The first row interpolates towards the one-sided difference at the log's first sample.
    for r in &import.rows[1..] {
        let at = 1.01 + r.t;
        assert!(
            (r.acc[0] - 0.01 * at).abs() < 5e-5,
            "an at {at}: {}",
            r.acc[0]
        );
        assert!(r.acc[1].abs() < 5e-5, "ae at {at}: {}", r.acc[1]);
        assert!(
            (r.acc[2] + 0.02 * at).abs() < 5e-5,
            "ad at {at}: {}",
            r.acc[2]
        );
        assert!(
            (r.vel[0] - (0.5 + 0.005 * at * at)).abs() < 1e-4,
            "vn at {at}"
        );
    }
    let full = dir.path().join("new.ulg");
    write_flight(&full, &FULL);
    let s = import_ulog(&full, &ImportAirframe::paper(), 0)
        .unwrap()
        .summary;
    assert_eq!(s.accel_source, sim_host::px4::AccelSource::Logged);
}

/// The parser's format line (`Heartbeat ...` for a `telemetry_heartbeat` topic) stays off
/// the terminal: the CLI prints one line.
#[test]
fn the_cli_prints_only_its_own_line() {
    let dir = tempfile::tempdir().unwrap();
    let ulg = dir.path().join("flight.ulg");
    write_flight(&ulg, &FULL);
    let csv = dir.path().join("flight.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(["import-ulog", "--ulog"])
        .arg(&ulg)
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(out.starts_with("imported 200 airborne samples"), "{out}");
}

#[test]
fn an_imported_flight_replays_through_the_routes_with_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let ulg = dir.path().join("flight.ulg");
    write_flight(&ulg, &FULL);
    let air = dir.path().join("airframe.toml");
    std::fs::write(&air, "max_thrust_n = 50.0\n").unwrap();
    let csv = dir.path().join("flight.csv");
    let sim_host = env!("CARGO_BIN_EXE_sim-host");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let o = Command::new(sim_host)
        .args([
            "import-ulog",
            "--ulog",
            &s(&ulg),
            "--out",
            &s(&csv),
            "--airframe",
            &s(&air),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("wind_n, wind_e, wind_d are written as 0"));
    assert_eq!(FlightLog::read(&csv).unwrap().rows.len(), 200);
    let golden = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../estimator-core/tests/data/golden_default.bin");
    let mut outs = Vec::new();
    let firmware = qemu::qemu_firmware();
    let mut routes = vec!["in-process", "pipe", "udp"];
    if firmware.is_some() {
        routes.push("qemu");
    }
    for via in routes {
        let out = dir.path().join(format!("e-{via}.csv"));
        let fw = firmware.as_deref().map(s).unwrap_or_default();
        let extra: &[&str] = if via == "qemu" {
            &["--firmware", &fw]
        } else {
            &[]
        };
        let o = Command::new(sim_host)
            .args([
                "replay",
                "--log",
                &s(&csv),
                "--out",
                &s(&out),
                "--weights",
                &s(&golden),
                "--via",
                via,
            ])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{via}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        outs.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(String::from_utf8_lossy(&outs[0]).lines().count(), 201);
    assert!(outs[1..].iter().all(|o| *o == outs[0]));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "max_thrust_n = -1\n").unwrap();
    let o = Command::new(sim_host)
        .args([
            "import-ulog",
            "--ulog",
            &s(&ulg),
            "--out",
            &s(&csv),
            "--airframe",
            &s(&bad),
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("max_thrust_n = -1"));
}
