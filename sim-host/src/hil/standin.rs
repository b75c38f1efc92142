//! The firmware stand-in's side of the stream: frames in, one estimate frame out per frame,
//! computed by the same [`Onboard`] estimator as the in-process route; a weight blob sent
//! over the link is taken as the replay firmware takes it.

use super::onboard::Onboard;
use crate::blob_choice::WeightsBlob;
use crate::estimator_setup::estimator_params;
use crate::flight::config::FlightConfig;
use estimator_core::blob::identity;
use estimator_core::link::{
    self, BlobAssembler, BlobChunk, BlobRefusal, Decoder, FromDevice, MAX_FRAME, ToDevice,
};
use std::io::{Read, Write};
use std::net::UdpSocket;

/// Answers frames with estimates; optionally goes silent (a stalled peer, for tests).
pub struct Server<'a> {
    onboard: Onboard<'a>,
    answered: u64,
    stall_after: Option<u64>,
    dropped: u64,
    blob: LinkBlob,
    load_other_blob: bool,
    config: Option<FlightConfig>,
}

/// A weight blob sent over the link: none yet, arriving, or received (one per run).
enum LinkBlob {
    None,
    Receiving(BlobAssembler<'static>),
    Received,
}

/// Largest blob the stand-in takes over the link, bytes.
const MAX_LINK_BLOB: u32 = 64 << 20;

impl<'a> Server<'a> {
    /// Answers with `onboard`; after `stall_after` answers, reads on but answers nothing.
    pub fn new(onboard: Onboard<'a>, stall_after: Option<u64>) -> Self {
        Self {
            onboard,
            answered: 0,
            stall_after,
            dropped: 0,
            blob: LinkBlob::None,
            load_other_blob: false,
            config: None,
        }
    }

    /// The flight config whose airframe a blob received over the link is run with (as the
    /// host's in-process route does); without it, the blob's own trained-for airframe.
    pub fn with_config(mut self, config: Option<FlightConfig>) -> Self {
        self.config = config;
        self
    }

    /// Fault injection: a blob received over the link is changed in one weight (its CRC
    /// rewritten, so it stays valid and as long) before it is loaded, as a device holding other
    /// weights than the host sent would. For tests of the host's identity check.
    pub fn load_other_blob(mut self) -> Self {
        self.load_other_blob = true;
        self
    }

    /// Frames dropped as corrupted so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Feeds `bytes` through `rx` and appends the estimate frames to `out`. A corrupted or
    /// truncated frame is reported on stderr and skipped.
    pub fn answer(&mut self, rx: &mut Decoder<'_>, bytes: &[u8], out: &mut Vec<u8>) {
        let mut wire = [0u8; MAX_FRAME];
        for &b in bytes {
            let answer = match rx.push(b).map(|p| p.and_then(link::decode::<ToDevice>)) {
                None => None,
                Some(Err(e)) => {
                    self.dropped += 1;
                    eprintln!("windswarm-standin: dropped a frame: {e}");
                    None
                }
                Some(Ok(_)) if self.stall_after.is_some_and(|n| self.answered >= n) => None,
                Some(Ok(ToDevice::Frame(frame))) => {
                    self.answered += 1;
                    Some(FromDevice::Estimate(self.onboard.step(&frame)))
                }
                Some(Ok(ToDevice::Blob(chunk))) => self.take_chunk(&chunk),
            };
            if let Some(a) = answer {
                // Every FromDevice fits MAX_FRAME (tested in estimator-core).
                let n = link::encode(&a, &mut wire).unwrap_or(0);
                out.extend_from_slice(&wire[..n]);
            }
        }
    }

    /// Takes one blob chunk as the replay firmware does (`firmware/src/bin/replay.rs`): the
    /// answer to send, if any. The storage is sized by the first chunk and lives as long as
    /// the process, like the firmware's static.
    fn take_chunk(&mut self, chunk: &BlobChunk<'_>) -> Option<FromDevice> {
        let refused = |r| Some(FromDevice::BlobRefused(r));
        let assembler = match &mut self.blob {
            LinkBlob::Received => return refused(BlobRefusal::AlreadyReceived),
            LinkBlob::Receiving(a) => a,
            none @ LinkBlob::None => {
                let size = chunk.total.min(MAX_LINK_BLOB) as usize;
                let storage = Box::leak(vec![0u8; size].into_boxed_slice());
                *none = LinkBlob::Receiving(BlobAssembler::new(storage));
                let LinkBlob::Receiving(a) = none else {
                    return None;
                };
                a
            }
        };
        match assembler.push(chunk) {
            Err(r) => {
                assembler.restart();
                refused(r)
            }
            Ok(false) => Some(FromDevice::BlobChunkTaken {
                received: assembler.received() as u32,
            }),
            Ok(true) => {
                let LinkBlob::Receiving(done) =
                    std::mem::replace(&mut self.blob, LinkBlob::Received)
                else {
                    return None;
                };
                let mut bytes = done.into_blob()?;
                if self.load_other_blob {
                    bytes = other_valid_blob(bytes);
                }
                // Kept for the process, like the firmware's flash copy.
                let onboard = WeightsBlob::from_bytes("the blob sent over the link", bytes.into())
                    .map_err(anyhow::Error::from)
                    .and_then(|w| {
                        let w: &'static WeightsBlob = Box::leak(Box::new(w));
                        Onboard::new(Some(w), &estimator_params(self.config.as_ref(), Some(w)))
                    });
                match onboard {
                    Ok(onboard) => {
                        self.onboard = onboard;
                        Some(FromDevice::BlobLoaded {
                            len: bytes.len() as u32,
                            id: identity(bytes),
                        })
                    }
                    Err(e) => {
                        eprintln!("windswarm-standin: weight blob refused: {e}");
                        refused(BlobRefusal::Invalid)
                    }
                }
            }
        }
    }

    /// Serves a byte stream (stdin/stdout, a pseudo-terminal) until end of input.
    pub fn serve_stream(
        &mut self,
        mut input: impl Read,
        mut output: impl Write,
    ) -> std::io::Result<()> {
        let mut storage = [0u8; MAX_FRAME];
        let mut rx = Decoder::new(&mut storage);
        let mut buf = vec![0u8; 1 << 16];
        let mut out = Vec::with_capacity(1 << 16);
        loop {
            let n = match input.read(&mut buf) {
                Ok(0) => return Ok(()),
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            out.clear();
            self.answer(&mut rx, &buf[..n], &mut out);
            if !out.is_empty() {
                output.write_all(&out)?;
                output.flush()?;
            }
        }
    }

    /// Serves datagrams on `socket`, answering each sender with one datagram.
    pub fn serve_udp(&mut self, socket: &UdpSocket) -> std::io::Result<()> {
        let mut storage = [0u8; MAX_FRAME];
        let mut rx = Decoder::new(&mut storage);
        let mut buf = vec![0u8; 1 << 16];
        let mut out = Vec::with_capacity(1 << 16);
        loop {
            let (n, from) = socket.recv_from(&mut buf)?;
            out.clear();
            self.answer(&mut rx, &buf[..n], &mut out);
            if !out.is_empty() {
                socket.send_to(&out, from)?;
            }
        }
    }
}

/// A new pseudo-terminal pair in raw mode: the master (the stand-in's end), the slave kept
/// open so the master never reads end-of-file while no client is attached, and the slave's
/// path (the "serial device" a client opens).
pub fn open_pty() -> std::io::Result<(std::fs::File, std::fs::File, std::path::PathBuf)> {
    use rustix::pty::{OpenptFlags, grantpt, openpt, ptsname, unlockpt};
    let master = openpt(OpenptFlags::RDWR | OpenptFlags::NOCTTY)?;
    grantpt(&master)?;
    unlockpt(&master)?;
    let name = ptsname(&master, Vec::new())?;
    let path = std::path::PathBuf::from(name.to_string_lossy().into_owned());
    let slave = super::transport::open_serial_raw(&path)?;
    Ok((std::fs::File::from(master), slave, path))
}

/// `bytes` with the lowest bit of its last weight flipped and its CRC rewritten: another valid
/// blob of the same length (the fault [`Server::load_other_blob`] injects).
fn other_valid_blob(bytes: &[u8]) -> &'static [u8] {
    let mut other = bytes.to_vec();
    let n = other.len();
    if n >= 8 {
        other[n - 8] ^= 1;
        let crc = estimator_core::crc::crc32(&other[..n - 4]);
        other[n - 4..].copy_from_slice(&crc.to_le_bytes());
    }
    Box::leak(other.into_boxed_slice())
}
