//! `sim-host replay`: a flight log's frames through the estimator core, in process or over a
//! framed byte stream to a firmware stand-in, a serial device or the Cortex-M4F firmware under
//! qemu-system-arm, into `estimates.csv`.

use anyhow::Context;
use sim_host::blob_choice::LogWeightsArgs;
use sim_host::estimator_setup::{AirframeArgs, estimator_params};
use sim_host::formats::flight_log::FlightLog;
use sim_host::hil::qemu::{DEFAULT_FIRMWARE, spawn_qemu};
use sim_host::hil::{
    Onboard, PipePeer, Route, SerialPeer, StreamReplay, Transport, UdpPeer, frames_of_log,
    replay_in_process, write_estimates,
};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// Flight log (CSV, DESIGN.md schema), simulated or imported.
    #[arg(long)]
    log: PathBuf,
    /// Output: one row per log row, `t,uas,est_n,est_e,est_d,status,phys_n,phys_e,phys_d`.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    weights: LogWeightsArgs,
    #[command(flatten)]
    airframe: AirframeArgs,
    /// Carrier of the frames.
    #[arg(long, value_enum, default_value = "in-process")]
    via: Route,
    /// Serial device for `--via serial` (e.g. /dev/ttyACM0, or a stand-in's pseudo-terminal).
    #[arg(long, required_if_eq("via", "serial"))]
    device: Option<PathBuf>,
    /// Give up when the peer sends nothing for this long, ms.
    #[arg(long, default_value_t = 5000)]
    timeout_ms: u64,
    /// Stand-in program for `pipe` and `udp` (default: `windswarm-standin` beside this
    /// binary); for `qemu` the replay firmware ELF (default:
    /// firmware/target/thumbv7em-none-eabihf/release/windswarm-replay, what
    /// `cd firmware && cargo build --release --features replay --bin windswarm-replay` builds).
    #[arg(long)]
    firmware: Option<PathBuf>,
    /// Log sample period, s (gaps reset the estimator); default: the period of --config's
    /// log rate, else the one the blob was trained for (0.1 s for the shipped blobs).
    #[arg(long)]
    sample_period: Option<f64>,
}

fn standin(args: &ReplayArgs) -> anyhow::Result<PathBuf> {
    if let Some(p) = &args.firmware {
        return Ok(p.clone());
    }
    let exe = std::env::current_exe().context("locating sim-host")?;
    Ok(exe.with_file_name("windswarm-standin"))
}

/// The stand-in's arguments: its mode, and the same flight config.
fn standin_args(args: &ReplayArgs, mode: &str) -> Vec<String> {
    let mut v = vec![mode.to_string()];
    if let Some(c) = &args.airframe.config {
        v.extend(["--config".to_string(), c.display().to_string()]);
    }
    v
}

pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    let weights = args.weights.resolve()?;
    let config = args.airframe.load()?;
    let params = estimator_params(config.as_ref(), weights.as_ref());
    // A device holds no flight config: it inverts the airframe its blob was trained for.
    let device_params = estimator_params(None, weights.as_ref());
    if matches!(args.via, Route::Qemu | Route::Serial) && params != device_params {
        anyhow::bail!(
            "--via {}: the device inverts the airframe its blob was trained for (the paper's at \
             10 Hz without a blob), not the one --config names; replay --via in-process, pipe or \
             udp to use --config's airframe",
            args.via
        );
    }
    let log = FlightLog::read(&args.log)?;
    let sample_period = args
        .sample_period
        .unwrap_or(f64::from(params.physics.sample_period));
    let frames = frames_of_log(&log, sample_period);
    let blob = weights.as_ref().map(|w| w.bytes());
    let stream = StreamReplay {
        timeout: Duration::from_millis(args.timeout_ms),
        ..StreamReplay::default()
    };
    let started = Instant::now();
    // The stand-ins and the replay firmware take the blob over the link before the first
    // frame, and report its identity back (checked by `send_blob`).
    let over = |link: &mut dyn Transport| -> anyhow::Result<_> {
        if let Some(b) = blob {
            stream.send_blob(link, b)?;
        }
        Ok(stream.run(link, &frames.frames)?)
    };
    let estimates = match args.via {
        Route::InProcess => {
            let mut onboard = Onboard::new(weights.as_ref(), &params)?;
            if let Some(m) = onboard.airframe_mismatch() {
                eprintln!(
                    "replay: {} is {} in --config, the blob was trained for {}: every estimate \
                     is flagged AIRFRAME_MISMATCH",
                    m.field, m.used, m.trained
                );
            }
            replay_in_process(&mut onboard, &frames.frames)
        }
        Route::Pipe => over(&mut PipePeer::spawn(
            &standin(&args)?,
            &standin_args(&args, "--stdio"),
        )?)?,
        Route::Udp => over(&mut UdpPeer::spawn(
            &standin(&args)?,
            &standin_args(&args, "--udp"),
            stream.timeout,
        )?)?,
        Route::Qemu => {
            let firmware = args
                .firmware
                .as_deref()
                .unwrap_or(Path::new(DEFAULT_FIRMWARE));
            over(&mut spawn_qemu(firmware)?)?
        }
        Route::Serial => {
            // A device on a serial line holds its own weights: only frames go to it.
            let device = args.device.as_deref().unwrap_or(Path::new(""));
            stream.run(&mut SerialPeer::open(device)?, &frames.frames)?
        }
    };
    let seconds = started.elapsed().as_secs_f64();
    write_estimates(&args.out, &frames, &estimates)?;
    let estimator = weights
        .as_ref()
        .map_or("the drag inversion alone".into(), |w| {
            format!("weights {}", w.label())
        });
    eprintln!(
        "replay via {} ({estimator}): {} frames in {:.3} s ({:.0} frames/s) -> {}",
        args.via,
        estimates.len(),
        seconds,
        estimates.len() as f64 / seconds.max(1e-9),
        args.out.display()
    );
    Ok(())
}
