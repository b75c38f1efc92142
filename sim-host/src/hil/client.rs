//! The host side of a framed replay: the weight blob first where the peer takes it over the
//! link, then frames out with a bounded number in flight, estimates back, each answer matched
//! to its frame by sequence number.

use super::transport::Transport;
use estimator_core::blob::identity;
use estimator_core::link::{
    self, BlobRefusal, Decoder, EstimateMsg, FrameMsg, FromDevice, MAX_FRAME, ToDevice,
};
use std::time::Duration;

/// Why a framed replay stopped.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// Nothing arrived for `timeout_ms` while answers were outstanding.
    #[error(
        "peer stalled: no bytes for {timeout_ms} ms while waiting for the estimate of frame {seq} ({received} of {total} received)"
    )]
    Stalled {
        /// First frame without an answer.
        seq: u32,
        /// Answers received.
        received: usize,
        /// Frames in the replay.
        total: usize,
        /// The timeout, ms.
        timeout_ms: u128,
    },
    /// The stream failed or the peer closed it.
    #[error("link to the peer failed after {received} of {total} estimates: {error}")]
    Io {
        /// Answers received.
        received: usize,
        /// Frames in the replay.
        total: usize,
        /// The I/O error.
        error: std::io::Error,
    },
    /// An answer for a frame that was not sent, or a second answer for one.
    #[error("peer answered frame {seq}, which is not outstanding")]
    UnexpectedSeq {
        /// The sequence number in the answer.
        seq: u32,
    },
    /// A blob answer while frames were being answered, or an estimate while the blob was.
    #[error("peer sent {got} while {expected} was expected")]
    UnexpectedMessage {
        /// What arrived.
        got: &'static str,
        /// What was awaited.
        expected: &'static str,
    },
    /// Nothing arrived for `timeout_ms` while blob chunks were unacknowledged.
    #[error(
        "peer stalled: no bytes for {timeout_ms} ms while sending the weight blob ({received} of {total} bytes taken)"
    )]
    BlobStalled {
        /// Blob bytes the peer acknowledged.
        received: u32,
        /// Blob bytes.
        total: usize,
        /// The timeout, ms.
        timeout_ms: u128,
    },
    /// The stream failed or the peer closed it while the blob was sent.
    #[error("link to the peer failed while sending the weight blob: {0}")]
    BlobIo(std::io::Error),
    /// The peer did not take the weight blob.
    #[error("the firmware refused the weight blob: {0}")]
    BlobRefused(BlobRefusal),
    /// The peer took a blob other than the one sent (length or CRC-32 differ).
    #[error(
        "the firmware loaded {got_len} bytes of blob {got_id:08x}, sent {len} bytes of blob {id:08x}"
    )]
    BlobMismatch {
        /// Bytes sent.
        len: u32,
        /// Identity of the blob sent (`estimator_core::blob::identity`).
        id: u32,
        /// Bytes the peer reports.
        got_len: u32,
        /// Identity the peer reports.
        got_id: u32,
    },
}

/// What an answer is, for [`ReplayError::UnexpectedMessage`].
fn kind(msg: &FromDevice) -> &'static str {
    match msg {
        FromDevice::Estimate(_) => "an estimate",
        FromDevice::BlobChunkTaken { .. }
        | FromDevice::BlobLoaded { .. }
        | FromDevice::BlobRefused(_) => "a blob answer",
    }
}

/// Settings of a framed replay.
#[derive(Clone, Copy, Debug)]
pub struct StreamReplay {
    /// How long to wait for any bytes while answers are outstanding. Default 5 s.
    pub timeout: Duration,
    /// Frames sent ahead of their answers. Default 32 (2.3 KiB of frames: within a UART
    /// driver's buffer and a single UDP datagram).
    pub window: usize,
}

impl Default for StreamReplay {
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(5),
            window: 32,
        }
    }
}

impl StreamReplay {
    /// Sends the weight blob over `link` in chunks, at most `window` of them ahead of the
    /// peer's acknowledgements, and waits for the peer to report it loaded (the length and
    /// CRC-32 it received must be what was sent).
    pub fn send_blob(&self, link: &mut dyn Transport, blob: &[u8]) -> Result<(), ReplayError> {
        let chunks: Vec<_> = link::blob_chunks(blob).collect();
        let (mut sent, mut taken, mut received) = (0usize, 0usize, 0u32);
        let mut batch = Vec::with_capacity(self.window.max(1) * MAX_FRAME);
        let mut wire = [0u8; MAX_FRAME];
        let mut storage = [0u8; MAX_FRAME];
        let mut rx = Decoder::new(&mut storage);
        loop {
            batch.clear();
            while sent < chunks.len() && sent < taken + self.window.max(1) {
                // A chunk always fits MAX_FRAME (tested in estimator-core).
                let n = link::encode(&ToDevice::Blob(chunks[sent]), &mut wire).unwrap_or(0);
                batch.extend_from_slice(&wire[..n]);
                sent += 1;
            }
            if !batch.is_empty() {
                link.send(&batch).map_err(ReplayError::BlobIo)?;
            }
            let Some(bytes) = link.recv(self.timeout).map_err(ReplayError::BlobIo)? else {
                return Err(ReplayError::BlobStalled {
                    received,
                    total: blob.len(),
                    timeout_ms: self.timeout.as_millis(),
                });
            };
            for &b in &bytes {
                match rx.push(b).map(|p| p.and_then(link::decode::<FromDevice>)) {
                    None => {}
                    Some(Err(e)) => eprintln!("warning: dropped a corrupted answer frame: {e}"),
                    Some(Ok(FromDevice::BlobChunkTaken { received: r })) => {
                        taken += 1;
                        received = r;
                    }
                    Some(Ok(FromDevice::BlobRefused(r))) => {
                        return Err(ReplayError::BlobRefused(r));
                    }
                    Some(Ok(FromDevice::BlobLoaded { len, id })) => {
                        let (sent_len, sent_id) = (blob.len() as u32, identity(blob));
                        return if (len, id) == (sent_len, sent_id) {
                            Ok(())
                        } else {
                            Err(ReplayError::BlobMismatch {
                                len: sent_len,
                                id: sent_id,
                                got_len: len,
                                got_id: id,
                            })
                        };
                    }
                    Some(Ok(other)) => {
                        return Err(ReplayError::UnexpectedMessage {
                            got: kind(&other),
                            expected: "a blob answer",
                        });
                    }
                }
            }
        }
    }

    /// Sends every frame over `link` and returns the estimates in frame order. A corrupted
    /// answer is reported on stderr and dropped (its frame then stalls the replay: the
    /// estimator state cannot be replayed, so there is no retry).
    pub fn run(
        &self,
        link: &mut dyn Transport,
        frames: &[FrameMsg],
    ) -> Result<Vec<EstimateMsg>, ReplayError> {
        let total = frames.len();
        let mut answers: Vec<Option<EstimateMsg>> = vec![None; total];
        let (mut sent, mut received, mut next_missing) = (0usize, 0usize, 0usize);
        let mut storage = [0u8; MAX_FRAME];
        let mut rx = Decoder::new(&mut storage);
        let mut batch = Vec::with_capacity(self.window.max(1) * MAX_FRAME);
        let mut wire = [0u8; MAX_FRAME];
        let io = |received, error| ReplayError::Io {
            received,
            total,
            error,
        };
        while received < total {
            batch.clear();
            while sent < total && sent < received + self.window.max(1) {
                // A FrameMsg always fits MAX_FRAME (tested in estimator-core).
                let n = link::encode(&ToDevice::Frame(frames[sent]), &mut wire).unwrap_or(0);
                batch.extend_from_slice(&wire[..n]);
                sent += 1;
            }
            if !batch.is_empty() {
                link.send(&batch).map_err(|e| io(received, e))?;
            }
            let Some(bytes) = link.recv(self.timeout).map_err(|e| io(received, e))? else {
                while answers.get(next_missing).is_some_and(Option::is_some) {
                    next_missing += 1;
                }
                return Err(ReplayError::Stalled {
                    seq: next_missing as u32,
                    received,
                    total,
                    timeout_ms: self.timeout.as_millis(),
                });
            };
            for &b in &bytes {
                match rx.push(b).map(|p| p.and_then(link::decode::<FromDevice>)) {
                    None => {}
                    Some(Err(e)) => eprintln!("warning: dropped a corrupted estimate frame: {e}"),
                    Some(Ok(FromDevice::Estimate(msg))) => {
                        let slot = answers
                            .get_mut(msg.seq as usize)
                            .filter(|s| s.is_none() && (msg.seq as usize) < sent)
                            .ok_or(ReplayError::UnexpectedSeq { seq: msg.seq })?;
                        *slot = Some(msg);
                        received += 1;
                    }
                    Some(Ok(other)) => {
                        return Err(ReplayError::UnexpectedMessage {
                            got: kind(&other),
                            expected: "an estimate",
                        });
                    }
                }
            }
        }
        Ok(answers.into_iter().flatten().collect())
    }
}
