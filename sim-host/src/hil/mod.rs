//! Hardware-in-the-loop replay: a flight log's frames through the estimator core, either in
//! this process or as the framed byte stream of [`estimator_core::link`] to a separate process
//! that stands in for the firmware (over a pipe, loopback UDP or a serial device), or to the
//! Cortex-M4F firmware under qemu-system-arm.
//!
//! Every route computes with the same [`Onboard`] estimator and writes the same
//! `estimates.csv` bytes ([`write_estimates`]); only the carrier of the frames differs.

mod client;
mod onboard;
pub mod qemu;
mod rows;
pub mod standin;
mod transport;

pub use client::{ReplayError, StreamReplay};
pub use onboard::Onboard;
pub use rows::{ReplayFrames, frames_of_log, write_estimates};
pub use transport::{PipePeer, SerialPeer, Transport, UdpPeer, open_serial_raw};

use estimator_core::link::{EstimateMsg, FrameMsg};
use std::fmt;

/// How the frames reach the estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Route {
    /// The core linked into this process; no byte stream.
    InProcess,
    /// A stand-in firmware process, frames over its stdin, estimates over its stdout.
    Pipe,
    /// A stand-in firmware process on a loopback UDP port (127.0.0.1, ephemeral).
    Udp,
    /// A serial device given by the user (the firmware, or a stand-in on a pseudo-terminal).
    Serial,
    /// The Cortex-M4F replay firmware under qemu-system-arm, over its emulated UART; the
    /// weight blob goes over the link first.
    Qemu,
}

impl fmt::Display for Route {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::InProcess => "in-process",
            Self::Pipe => "pipe",
            Self::Udp => "udp",
            Self::Serial => "serial",
            Self::Qemu => "qemu",
        })
    }
}

/// Runs every frame through `onboard` in this process.
pub fn replay_in_process(onboard: &mut Onboard<'_>, frames: &[FrameMsg]) -> Vec<EstimateMsg> {
    frames.iter().map(|f| onboard.step(f)).collect()
}
