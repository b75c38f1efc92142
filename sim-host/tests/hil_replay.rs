//! `sim-host replay` through every route: identical bytes, agreement with the library replay,
//! and a stalled or dead peer ending in an error within the timeout, never a hang.
//!
//! The qemu route joins the comparison when it can run (`support/qemu.rs`).

use sim_host::blob_choice::WeightsBlob;
use sim_host::formats::flight_log::FlightLog;
use sim_host::hil::{Onboard, frames_of_log, replay_in_process};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

#[path = "support/qemu.rs"]
mod qemu;
use qemu::qemu_firmware;

const SIM_HOST: &str = env!("CARGO_BIN_EXE_sim-host");
const STANDIN: &str = env!("CARGO_BIN_EXE_windswarm-standin");

fn golden_blob() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../estimator-core/tests/data/golden_default.bin")
}

fn run(args: &[&str]) -> Output {
    Command::new(SIM_HOST).args(args).output().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A 4-vehicle, 40 s simulated mission log.
fn mission(dir: &Path) -> PathBuf {
    let m = dir.join("short.toml");
    std::fs::write(
        &m,
        "duration_s = 40\n[pattern]\nkind = \"profile\"\nto_m = 100\nstart_s = 5\nend_s = 39\n",
    )
    .unwrap();
    let log = dir.join("mission.csv");
    let o = run(&[
        "fly",
        "--regime",
        "moderate",
        "--seed",
        "7",
        "--formation",
        "square4",
        "--mission",
        m.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    log
}

/// A stand-in on a new pseudo-terminal, and the device path it announced.
fn pty_standin(extra: &[&str]) -> (Child, String) {
    let mut child = Command::new(STANDIN)
        .arg("--pty")
        .args(extra)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let path = line.strip_prefix("PTY ").expect(&line).trim().to_string();
    (child, path)
}

fn replay(log: &Path, out: &Path, via: &str, extra: &[&str]) -> Output {
    let g = golden_blob();
    let mut a = vec![
        "replay",
        "--log",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--weights",
        g.to_str().unwrap(),
        "--via",
        via,
    ];
    a.extend_from_slice(extra);
    run(&a)
}

#[test]
fn every_route_gives_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let log = mission(dir.path());
    let mut outputs = Vec::new();
    let firmware = qemu_firmware();
    let mut routes = vec!["in-process", "pipe", "udp", "serial"];
    if firmware.is_some() {
        routes.push("qemu");
    }
    for via in routes {
        let out = dir.path().join(format!("est-{via}.csv"));
        let (mut child, device) = if via == "serial" {
            let (c, d) = pty_standin(&["--weights", golden_blob().to_str().unwrap()]);
            (Some(c), d)
        } else {
            (None, String::new())
        };
        let fw = firmware.as_deref().map(|p| p.to_str().unwrap());
        let extra: Vec<&str> = match (via, fw) {
            ("serial", _) => vec!["--device", &device],
            ("qemu", Some(fw)) => vec!["--firmware", fw],
            _ => vec![],
        };
        let o = replay(&log, &out, via, &extra);
        if let Some(c) = child.as_mut() {
            c.kill().unwrap();
            c.wait().unwrap();
        }
        assert!(o.status.success(), "{via}: {}", text(&o));
        assert!(text(&o).contains("frames/s"), "{}", text(&o));
        outputs.push((via, std::fs::read(&out).unwrap()));
    }
    let (_, first) = &outputs[0];
    let lines: Vec<&str> = std::str::from_utf8(first).unwrap().lines().collect();
    assert_eq!(
        lines[0],
        sim_host::formats::estimates::COLUMNS.join(","),
        "the estimates.csv schema"
    );
    assert_eq!(lines.len(), 1 + 4 * 401, "one row per input row");
    for (via, bytes) in &outputs[1..] {
        assert!(bytes == first, "{via} differs from in-process");
    }
}

/// The `--config` airframe reaches the estimator on every route that can take it: in
/// process and both stand-ins give the same bytes, different from the paper's airframe and
/// flagged `AIRFRAME_MISMATCH`; a device route refuses it.
#[test]
fn replay_uses_the_config_airframe_on_every_route_that_takes_one() {
    let dir = tempfile::tempdir().unwrap();
    let log = mission(dir.path());
    let config = dir.path().join("vehicle.toml");
    std::fs::write(
        &config,
        "[airframe]\nmass = 3.0\ncd_xy = 0.09\ncd_z = 0.12\nmotor_tau = 0.07\n",
    )
    .unwrap();
    let cfg = config.to_str().unwrap();
    let paper = dir.path().join("paper.csv");
    assert!(replay(&log, &paper, "in-process", &[]).status.success());
    let mut outputs = Vec::new();
    for via in ["in-process", "pipe", "udp"] {
        let out = dir.path().join(format!("cfg-{via}.csv"));
        let o = replay(&log, &out, via, &["--config", cfg]);
        assert!(o.status.success(), "{via}: {}", text(&o));
        outputs.push((via, std::fs::read(&out).unwrap()));
    }
    for (via, bytes) in &outputs[1..] {
        assert!(*bytes == outputs[0].1, "{via} differs from in-process");
    }
    let rows = sim_host::formats::estimates::Estimates::parse(
        std::str::from_utf8(&outputs[0].1).unwrap(),
        "cfg",
    )
    .unwrap()
    .rows;
    let base = sim_host::formats::estimates::Estimates::read(&paper)
        .unwrap()
        .rows;
    assert_eq!(rows.len(), base.len());
    let flag = estimator_core::Status::AIRFRAME_MISMATCH;
    assert!(rows.iter().all(|r| r.status.contains(flag)));
    assert!(base.iter().all(|r| !r.status.contains(flag)));
    // The drag inversion inverted the other vehicle: its answers differ.
    let differ = rows
        .iter()
        .zip(&base)
        .filter(|(a, b)| a.phys.n.is_finite() && a.phys.n != b.phys.n)
        .count();
    assert!(differ > rows.len() / 2, "{differ} of {} differ", rows.len());
    // The replay firmware holds no flight config: refused, saying why.
    let o = replay(&log, &dir.path().join("q.csv"), "qemu", &["--config", cfg]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("--via qemu: the device inverts"),
        "{}",
        text(&o)
    );
}

#[test]
fn in_process_route_matches_the_library_replay() {
    let dir = tempfile::tempdir().unwrap();
    let log = FlightLog::read(&mission(dir.path())).unwrap();
    let bytes = std::fs::read(golden_blob()).unwrap();
    let frames = frames_of_log(&log, 0.1);
    let w = WeightsBlob::read(&golden_blob()).unwrap();
    let mut onboard = Onboard::new(Some(&w), &estimator_core::EstimatorParams::DEFAULT).unwrap();
    let ours = replay_in_process(&mut onboard, &frames.frames);
    let blob = estimator_core::Blob::new_checked(&bytes).unwrap();
    let params = estimator_core::EstimatorParams::default();
    let theirs = sim_host::eval::replay::replay(&log, 0.1, || {
        estimator_core::WindEstimator::<64, 23480, estimator_core::LeF32<'_>>::new(
            blob.model(),
            &params,
        )
        .unwrap()
    });
    // Both go vehicle after vehicle, so the sequences line up once the raw answers are put at
    // the samples they are for, by the one alignment (`reset` marks every vehicle's start).
    assert_eq!(ours.len(), theirs.len());
    let raw: Vec<_> = ours.iter().map(|m| m.estimate()).collect();
    let resets: Vec<bool> = frames.frames.iter().map(|f| f.reset).collect();
    let aligned = sim_host::eval::align::align_vehicle(&raw, &resets);
    let mut network = 0;
    for (a, b) in aligned.iter().zip(&theirs) {
        assert_eq!(
            a.wind.to_array().map(f32::to_bits),
            b.estimate.wind.to_array().map(f32::to_bits)
        );
        assert_eq!(a.status, b.estimate.status);
        network += usize::from(a.source == estimator_core::Source::Network);
    }
    assert!(network > 1000, "the network answered {network} times");
}

fn stall_script(dir: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join("stalling-standin.sh");
    std::fs::write(
        &p,
        format!("#!/bin/sh\nexec '{STANDIN}' --stall-after 25 \"$@\"\n"),
    )
    .unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

#[test]
fn a_stalled_peer_times_out_on_every_stream_route() {
    let dir = tempfile::tempdir().unwrap();
    let log = mission(dir.path());
    let script = stall_script(dir.path());
    for via in ["pipe", "udp", "serial"] {
        let out = dir.path().join(format!("stall-{via}.csv"));
        let (mut child, device) = if via == "serial" {
            let (c, d) = pty_standin(&["--stall-after", "25"]);
            (Some(c), d)
        } else {
            (None, String::new())
        };
        let mut extra = vec![
            "--timeout-ms",
            "300",
            "--firmware",
            script.to_str().unwrap(),
        ];
        if via == "serial" {
            extra.extend(["--device", &device]);
        }
        let started = Instant::now();
        let o = replay(&log, &out, via, &extra);
        if let Some(c) = child.as_mut() {
            c.kill().unwrap();
            c.wait().unwrap();
        }
        assert!(!o.status.success(), "{via}");
        let t = text(&o);
        assert!(
            t.contains("peer stalled") && t.contains("frame 25"),
            "{via}: {t}"
        );
        assert!(started.elapsed() < Duration::from_secs(20), "{via}");
        assert!(!out.exists(), "{via}: no partial output");
    }
}

#[test]
fn a_dead_peer_or_a_missing_device_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let log = mission(dir.path());
    let out = dir.path().join("e.csv");
    let o = replay(
        &log,
        &out,
        "pipe",
        &["--firmware", "/bin/false", "--timeout-ms", "2000"],
    );
    assert!(!o.status.success());
    assert!(
        text(&o).contains("peer closed") || text(&o).contains("Broken pipe"),
        "{}",
        text(&o)
    );
    let o = replay(&log, &out, "serial", &["--device", "/nonexistent/tty"]);
    assert!(
        text(&o).contains("cannot open /nonexistent/tty"),
        "{}",
        text(&o)
    );
    let o = replay(&log, &out, "serial", &[]);
    assert!(text(&o).contains("--device"), "{}", text(&o));
}

#[test]
fn the_standin_reports_and_skips_a_corrupted_frame_and_answers_the_rest() {
    use estimator_core::link::{self, Decoder, FrameMsg, FromDevice, MAX_FRAME, ToDevice};
    use std::io::{Read, Write};
    let mut bytes = Vec::new();
    let mut ranges = Vec::new();
    for seq in 0..5u32 {
        let msg = ToDevice::Frame(FrameMsg {
            seq,
            reset: seq == 0,
            ..Default::default()
        });
        let mut wire = [0u8; MAX_FRAME];
        let n = link::encode(&msg, &mut wire).unwrap();
        ranges.push(bytes.len()..bytes.len() + n);
        bytes.extend_from_slice(&wire[..n]);
    }
    bytes[ranges[2].start + 5] ^= 0x40; // frame 2 corrupted
    let cut = ranges[3].start + 4; // frame 3 truncated by a burst loss
    bytes.drain(cut..ranges[3].end - 1);
    let mut child = Command::new(STANDIN)
        .arg("--stdio")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(&bytes).unwrap();
    let (mut out, mut err) = (Vec::new(), String::new());
    child.stdout.take().unwrap().read_to_end(&mut out).unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(child.wait().unwrap().success());
    let mut storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut storage);
    let mut seqs = Vec::new();
    for &b in &out {
        if let Some(p) = rx.push(b) {
            match link::decode::<FromDevice>(p.unwrap()).unwrap() {
                FromDevice::Estimate(e) => seqs.push(e.seq),
                other => panic!("not an estimate: {other:?}"),
            }
        }
    }
    assert_eq!(seqs, [0, 1, 4]);
    assert_eq!(err.matches("dropped a frame").count(), 2, "{err}");
    assert!(err.contains("2 corrupted frames dropped"), "{err}");
}

/// A directory holding a fake `qemu-system-arm` that runs the stand-in with `standin_args`
/// (ignoring qemu's own), for the qemu route's plumbing without an emulator.
fn fake_qemu(dir: &Path, standin_args: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let bin = dir.join("fake-qemu");
    std::fs::create_dir_all(&bin).unwrap();
    let p = bin.join(sim_host::hil::qemu::QEMU);
    std::fs::write(
        &p,
        format!("#!/bin/sh\nexec '{STANDIN}' --stdio {standin_args}\n"),
    )
    .unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    bin
}

fn replay_with_path(log: &Path, out: &Path, path: &Path, extra: &[&str]) -> Output {
    let g = golden_blob();
    Command::new(SIM_HOST)
        .env("PATH", path)
        .args(["replay", "--log", log.to_str().unwrap()])
        .args([
            "--out",
            out.to_str().unwrap(),
            "--weights",
            g.to_str().unwrap(),
        ])
        .args(["--via", "qemu"])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn the_qemu_route_sends_the_blob_first_and_times_out_on_a_stall() {
    let dir = tempfile::tempdir().unwrap();
    let log = mission(dir.path());
    // The "firmware" only has to exist: the fake emulator ignores it.
    let firmware = golden_blob();
    let fw = firmware.to_str().unwrap();
    // The stand-in takes the blob over the link as the firmware does: the same bytes as
    // in process, where the blob is given by path.
    let bin = fake_qemu(dir.path(), "");
    let out = dir.path().join("fake-qemu.csv");
    let o = replay_with_path(&log, &out, &bin, &["--firmware", fw]);
    assert!(o.status.success(), "{}", text(&o));
    let reference = dir.path().join("in-process.csv");
    assert!(replay(&log, &reference, "in-process", &[]).status.success());
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&reference).unwrap());
    // A stall after 25 estimates: an error naming the frame, within the timeout, no output.
    let bin = fake_qemu(dir.path(), "--stall-after 25");
    let out = dir.path().join("stall.csv");
    let started = Instant::now();
    let o = replay_with_path(&log, &out, &bin, &["--firmware", fw, "--timeout-ms", "300"]);
    let t = text(&o);
    assert!(!o.status.success());
    assert!(t.contains("peer stalled") && t.contains("frame 25"), "{t}");
    assert!(started.elapsed() < Duration::from_secs(20));
    assert!(!out.exists());
    // A peer silent from the start stalls the blob transfer: an error, not a hang.
    let bin = fake_qemu(dir.path(), "--stall-after 0");
    let o = replay_with_path(&log, &out, &bin, &["--firmware", fw, "--timeout-ms", "300"]);
    let t = text(&o);
    assert!(!o.status.success());
    let len = std::fs::metadata(golden_blob()).unwrap().len();
    let sending = format!("while sending the weight blob (0 of {len} bytes");
    assert!(t.contains("peer stalled") && t.contains(&sending), "{t}");
    assert!(!out.exists());
}

#[test]
fn the_qemu_route_without_emulator_or_firmware_says_how_to_get_them() {
    let dir = tempfile::tempdir().unwrap();
    let log = mission(dir.path());
    let out = dir.path().join("e.csv");
    let fw = golden_blob();
    let empty = dir.path().join("empty-path");
    std::fs::create_dir_all(&empty).unwrap();
    let o = replay_with_path(&log, &out, &empty, &["--firmware", fw.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("qemu-system-arm not found on PATH") && text(&o).contains("apt-get"),
        "{}",
        text(&o)
    );
    let bin = fake_qemu(dir.path(), "");
    let o = replay_with_path(&log, &out, &bin, &["--firmware", "/nonexistent/fw.elf"]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("/nonexistent/fw.elf not found")
            && text(&o).contains("cargo build --release --features replay"),
        "{}",
        text(&o)
    );
    assert!(!out.exists());
}

#[test]
fn a_blob_over_the_link_is_checked_and_a_bad_one_refused() {
    use sim_host::hil::{PipePeer, ReplayError, StreamReplay};
    let dir = tempfile::tempdir().unwrap();
    let log = FlightLog::read(&mission(dir.path())).unwrap();
    let frames = frames_of_log(&log, 0.1);
    let bytes = std::fs::read(golden_blob()).unwrap();
    let stream = StreamReplay::default();
    let mut peer = PipePeer::spawn(Path::new(STANDIN), &["--stdio".into()]).unwrap();
    stream.send_blob(&mut peer, &bytes).unwrap();
    let got = stream.run(&mut peer, &frames.frames).unwrap();
    let w = WeightsBlob::read(&golden_blob()).unwrap();
    let mut onboard = Onboard::new(Some(&w), &estimator_core::EstimatorParams::DEFAULT).unwrap();
    assert_eq!(got, replay_in_process(&mut onboard, &frames.frames));
    // A second blob in the same run is refused.
    let again = stream.send_blob(&mut peer, &bytes).unwrap_err();
    assert!(matches!(again, ReplayError::BlobRefused(_)), "{again}");
    // A damaged blob fails the device's own check.
    let mut bad = bytes.clone();
    bad[100] ^= 0x10;
    let mut peer = PipePeer::spawn(Path::new(STANDIN), &["--stdio".into()]).unwrap();
    let e = stream.send_blob(&mut peer, &bad).unwrap_err();
    assert!(e.to_string().contains("refused the weight blob"), "{e}");
}

#[test]
fn a_peer_that_loaded_another_blob_of_the_same_length_is_a_mismatch() {
    use sim_host::hil::{PipePeer, ReplayError, StreamReplay};
    let bytes = std::fs::read(golden_blob()).unwrap();
    let stream = StreamReplay::default();
    let args = ["--stdio".into(), "--fault-load-other-blob".into()];
    let mut peer = PipePeer::spawn(Path::new(STANDIN), &args).unwrap();
    let e = stream.send_blob(&mut peer, &bytes).unwrap_err();
    match e {
        ReplayError::BlobMismatch {
            len,
            id,
            got_len,
            got_id,
        } => {
            assert_eq!((len, got_len), (bytes.len() as u32, bytes.len() as u32));
            assert_ne!(id, got_id);
        }
        other => panic!("expected BlobMismatch, got {other}"),
    }
}

#[test]
fn the_firmware_under_qemu_checks_the_blob_itself() {
    use sim_host::hil::{ReplayError, StreamReplay, qemu::spawn_qemu};
    let Some(fw) = qemu_firmware() else {
        return;
    };
    let mut bad = std::fs::read(golden_blob()).unwrap();
    bad[100] ^= 0x10;
    let stream = StreamReplay::default();
    let mut peer = spawn_qemu(&fw).unwrap();
    let e = stream.send_blob(&mut peer, &bad).unwrap_err();
    assert!(
        matches!(
            e,
            ReplayError::BlobRefused(estimator_core::link::BlobRefusal::Invalid)
        ),
        "{e}"
    );
    // Larger than the firmware's blob storage: refused at the first chunk.
    let mut peer = spawn_qemu(&fw).unwrap();
    let e = stream
        .send_blob(&mut peer, &vec![1u8; 300 << 10])
        .unwrap_err();
    assert!(e.to_string().contains("exceeds the firmware's"), "{e}");
    // The shipped 14-input blobs bind in the firmware's estimator.
    for noise in [
        sim_host::flight::sensors::NoiseMode::None,
        sim_host::flight::sensors::NoiseMode::Typical,
    ] {
        let blob = sim_host::blob_choice::WeightsBlob::shipped(noise);
        let mut peer = spawn_qemu(&fw).unwrap();
        let r = stream.send_blob(&mut peer, blob.bytes());
        assert!(r.is_ok(), "{noise}: {:?}", r.err());
    }
}

#[test]
fn without_weights_the_log_noise_picks_the_shipped_blob() {
    let dir = tempfile::tempdir().unwrap();
    let log = mission(dir.path());
    let out = dir.path().join("est.csv");
    let base = [
        "replay",
        "--log",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    // The log does not say its noise: the shipped default needs --noise, and nothing is written.
    let o = run(&base);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("--noise none") && t.contains("--noise typical"),
        "{t}"
    );
    assert!(!out.exists());
    // --noise typical replays through weights/typical.bin; --weights physics needs no noise.
    let shipped =
        sim_host::blob_choice::WeightsBlob::shipped(sim_host::flight::sensors::NoiseMode::Typical);
    let o = run(&[&base[..], &["--noise", "typical"]].concat());
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains(&shipped.label()), "{}", text(&o));
    let with_typical = std::fs::read(&out).unwrap();
    // The same blob as a file gives the same bytes.
    let file = dir.path().join("typical.bin");
    std::fs::write(&file, shipped.bytes()).unwrap();
    let o = run(&[&base[..], &["--weights", file.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(std::fs::read(&out).unwrap(), with_typical);
    let o = run(&[&base[..], &["--weights", "physics"]].concat());
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("drag inversion alone"), "{}", text(&o));
    assert_ne!(std::fs::read(&out).unwrap(), with_typical);
}
