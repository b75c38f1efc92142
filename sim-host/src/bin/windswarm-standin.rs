//! `windswarm-standin`: a stand-in for the estimator firmware. It links the same core and
//! answers the framed stream of `estimator_core::link`, one estimate per frame, over
//! stdin/stdout, a loopback UDP port or a new pseudo-terminal.

use clap::Parser;
use sim_host::blob_choice::WeightsBlob;
use sim_host::estimator_setup::{AirframeArgs, estimator_params};
use sim_host::hil::Onboard;
use sim_host::hil::standin::{Server, open_pty};
use std::io::Write;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "windswarm-standin",
    version,
    about = "Estimator firmware stand-in for `sim-host replay`"
)]
struct Args {
    /// Weight blob; without it the drag inversion answers alone.
    #[arg(long)]
    weights: Option<PathBuf>,
    /// Frames on stdin, estimates on stdout.
    #[arg(long, conflicts_with_all = ["udp", "pty"])]
    stdio: bool,
    /// Bind 127.0.0.1 on an ephemeral port, announce `UDP 127.0.0.1:PORT` on stdout, serve.
    #[arg(long, conflicts_with = "pty")]
    udp: bool,
    /// Open a pseudo-terminal, announce `PTY /dev/pts/N` on stdout, serve on its master.
    #[arg(long)]
    pty: bool,
    /// Stop answering after this many estimates (keeps reading): a stalled peer, for tests.
    #[arg(long)]
    stall_after: Option<u64>,
    /// Fault injection: load a blob sent over the link with one weight changed (still valid,
    /// as long), as a device holding other weights would. For tests.
    #[arg(long)]
    fault_load_other_blob: bool,
    #[command(flatten)]
    airframe: AirframeArgs,
}

fn main() -> std::process::ExitCode {
    sim_host::cli_error::exit_code(try_main())
}

fn try_main() -> anyhow::Result<()> {
    let args = Args::parse();
    let blob = args.weights.as_deref().map(WeightsBlob::read).transpose()?;
    let config = args.airframe.load()?;
    let params = estimator_params(config.as_ref(), blob.as_ref());
    let onboard = Onboard::new(blob.as_ref(), &params)?;
    let mut server = Server::new(onboard, args.stall_after).with_config(config);
    if args.fault_load_other_blob {
        server = server.load_other_blob();
    }
    if args.udp {
        let socket = std::net::UdpSocket::bind("127.0.0.1:0")?;
        println!("UDP {}", socket.local_addr()?);
        std::io::stdout().flush()?;
        server.serve_udp(&socket)?;
    } else if args.pty {
        let (master, _slave, path) = open_pty()?;
        println!("PTY {}", path.display());
        std::io::stdout().flush()?;
        server.serve_stream(master.try_clone()?, master)?;
    } else if args.stdio {
        server.serve_stream(std::io::stdin().lock(), std::io::stdout().lock())?;
    } else {
        anyhow::bail!("choose one of --stdio, --udp, --pty");
    }
    if server.dropped() > 0 {
        eprintln!(
            "windswarm-standin: {} corrupted frames dropped",
            server.dropped()
        );
    }
    Ok(())
}
