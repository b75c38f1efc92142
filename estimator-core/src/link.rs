//! The framed byte stream between a host and the estimator firmware: postcard messages, each
//! with a CRC-32, COBS-framed and ended by a zero byte.
//!
//! On the wire one frame is `COBS(postcard(message) ++ crc32_le(postcard(message))) ++ 0x00`.
//! COBS removes every zero byte from the frame body, so the zero delimiter can only end a frame:
//! a receiver that lost bytes, or started mid-stream, is back in step at the next zero. A frame
//! whose COBS blocks, CRC or postcard body do not check is reported by [`Decoder::push`] and
//! dropped; the frames after it are unaffected.
//!
//! Host to firmware goes [`ToDevice`] (frames, and first the weight blob in [`BlobChunk`]s),
//! firmware to host [`FromDevice`] (estimates, and whether the blob was taken).
//!
//! No allocation and no panic: [`encode`] writes into the caller's buffer, [`Decoder`] collects
//! into the caller's buffer (at least [`MAX_FRAME`] bytes for the messages defined here).
//!
//! ```
//! use estimator_core::link::{self, Decoder, FrameMsg, ToDevice, MAX_FRAME};
//! let msg = FrameMsg { seq: 7, reset: true, yaw: 0.0, frame: Default::default() };
//! let mut wire = [0u8; MAX_FRAME];
//! let n = link::encode(&ToDevice::Frame(msg), &mut wire)?;
//! let mut storage = [0u8; MAX_FRAME];
//! let mut rx = Decoder::new(&mut storage);
//! let mut got = None;
//! for &b in &wire[..n] {
//!     if let Some(payload) = rx.push(b) {
//!         // A ToDevice borrows the decoder's buffer (blob chunks); a frame is copied out.
//!         if let ToDevice::Frame(f) = link::decode::<ToDevice>(payload?)? {
//!             got = Some(f);
//!         }
//!     }
//! }
//! assert_eq!(got, Some(msg));
//! # Ok::<(), estimator_core::link::LinkError>(())
//! ```

use crate::crc::crc32;
use crate::frame::{FeatureFrame, WindNed};
use crate::status::{Estimate, Source};

/// Ends every frame; never appears inside one.
pub const DELIMITER: u8 = 0;
/// Largest postcard message body this module encodes, bytes.
pub const MAX_MESSAGE: usize = 64;
/// CRC-32 trailer of every frame body, bytes.
const CRC_LEN: usize = 4;
/// Largest frame on the wire for a [`MAX_MESSAGE`] body: COBS adds one byte per started 254,
/// then the delimiter.
pub const MAX_FRAME: usize = max_frame_len(MAX_MESSAGE);

/// Bytes on the wire for a `message_len`-byte postcard body (CRC, COBS overhead, delimiter).
pub const fn max_frame_len(message_len: usize) -> usize {
    let body = message_len + CRC_LEN;
    body + body / 254 + 1 + 1
}

/// Host to firmware: one 10 Hz frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameMsg {
    /// Sequence number, echoed in the answer (wraps at `u32::MAX`).
    pub seq: u32,
    /// Forget all history before this frame (a new vehicle or a gap in the log).
    pub reset: bool,
    /// Logged yaw, rad (3-2-1 in NED); for the physics side, the network does not see it.
    pub yaw: f32,
    /// The paper's 11 features.
    pub frame: FeatureFrame,
}

/// Firmware to host: the estimate for one [`FrameMsg`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EstimateMsg {
    /// The frame's sequence number.
    pub seq: u32,
    /// [`crate::Status::bits`] (a postcard varint: one byte for bits 0-6, as when it was a u8).
    pub status: u16,
    /// [`Source`] as 0 network, 1 physics, 2 held (see [`source_code`]).
    pub source: u8,
    /// The estimator's wind, m/s NED.
    pub wind: WindNed,
    /// The drag-inversion wind on the same frame, m/s NED (NaN when it had none).
    pub physics: WindNed,
    /// 1-sigma uncertainty of `physics` per component, m/s (infinite when it had none).
    pub physics_sigma: WindNed,
}

impl EstimateMsg {
    /// The message for `estimate` of frame `seq`.
    pub fn new(seq: u32, estimate: &Estimate) -> Self {
        Self {
            seq,
            status: estimate.status.bits(),
            source: source_code(estimate.source),
            wind: estimate.wind,
            physics: estimate.physics,
            physics_sigma: estimate.physics_sigma,
        }
    }

    /// The estimate this message carries (the inverse of [`EstimateMsg::new`]); an unknown
    /// source code reads as held.
    pub fn estimate(&self) -> Estimate {
        Estimate {
            wind: self.wind,
            status: crate::status::Status::from_bits_truncate(self.status),
            source: match self.source {
                0 => Source::Network,
                1 => Source::Physics,
                _ => Source::Held,
            },
            physics: self.physics,
            physics_sigma: self.physics_sigma,
        }
    }
}

/// Bytes of the weight blob per [`BlobChunk`] (a chunk message stays within [`MAX_MESSAGE`]).
pub const BLOB_CHUNK: usize = 48;

/// Host to firmware: part of a weight blob, sent in order before the first frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BlobChunk<'a> {
    /// Byte offset of `bytes` in the blob.
    pub offset: u32,
    /// Length of the whole blob, bytes (the same in every chunk).
    pub total: u32,
    /// At most [`BLOB_CHUNK`] bytes of the blob.
    pub bytes: &'a [u8],
}

/// Everything the host sends to the firmware.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ToDevice<'a> {
    /// One 10 Hz frame, answered by [`FromDevice::Estimate`].
    Frame(FrameMsg),
    /// Part of the weight blob, answered by [`FromDevice::BlobChunkTaken`], or for the last
    /// one [`FromDevice::BlobLoaded`], or by [`FromDevice::BlobRefused`].
    Blob(#[serde(borrow)] BlobChunk<'a>),
}

/// Everything the firmware sends to the host.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FromDevice {
    /// The estimate for one frame.
    Estimate(EstimateMsg),
    /// A blob chunk was stored (the host may send more: it keeps a bounded number in flight).
    BlobChunkTaken {
        /// Bytes of the blob received so far.
        received: u32,
    },
    /// The blob arrived whole, passed `Blob::new_checked` and now drives the estimator.
    BlobLoaded {
        /// Its length, bytes.
        len: u32,
        /// Identity of what the firmware received (`blob::identity`, the CRC the blob
        /// stores), for the host to compare with what it sent.
        id: u32,
    },
    /// The blob was not taken; the estimator carries on as before.
    BlobRefused(BlobRefusal),
}

/// Why the firmware did not take a weight blob.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum BlobRefusal {
    /// The blob is longer than the firmware's blob storage.
    TooLarge {
        /// Bytes announced.
        total: u32,
        /// Bytes the firmware holds.
        capacity: u32,
    },
    /// A chunk did not start where the previous one ended, or disagreed on the total.
    OutOfOrder {
        /// Offset expected.
        expected: u32,
        /// Offset received.
        got: u32,
    },
    /// A blob was already received (the firmware takes one per run).
    AlreadyReceived,
    /// `Blob::new_checked` refused the bytes (the host's own check says why).
    Invalid,
    /// The model is larger than the firmware's estimator (window or scratch).
    DoesNotFit,
}

impl core::fmt::Display for BlobRefusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::TooLarge { total, capacity } => write!(
                f,
                "blob of {total} bytes exceeds the firmware's {capacity}-byte blob storage"
            ),
            Self::OutOfOrder { expected, got } => write!(
                f,
                "blob chunk at offset {got}, expected {expected} (chunks go in order)"
            ),
            Self::AlreadyReceived => {
                write!(
                    f,
                    "a blob was already received (the firmware takes one per run)"
                )
            }
            Self::Invalid => write!(f, "the firmware's Blob::new_checked refused the blob"),
            Self::DoesNotFit => write!(f, "the model does not fit the firmware's estimator"),
        }
    }
}

/// The chunks that carry `blob`, in order (none for an empty blob).
pub fn blob_chunks(blob: &[u8]) -> impl Iterator<Item = BlobChunk<'_>> {
    let total = u32::try_from(blob.len()).unwrap_or(u32::MAX);
    blob.chunks(BLOB_CHUNK)
        .enumerate()
        .map(move |(k, bytes)| BlobChunk {
            offset: u32::try_from(k * BLOB_CHUNK).unwrap_or(u32::MAX),
            total,
            bytes,
        })
}

/// Collects [`BlobChunk`]s into the caller's storage (the firmware's flash, or RAM standing in
/// for it), in order; consumed by [`BlobAssembler::into_blob`] once complete, so a blob the
/// estimator borrows is never written again.
#[derive(Debug)]
pub struct BlobAssembler<'b> {
    buf: &'b mut [u8],
    received: usize,
    total: Option<usize>,
}

impl<'b> BlobAssembler<'b> {
    /// An assembler writing into `buf` (its length is the largest blob taken).
    pub fn new(buf: &'b mut [u8]) -> Self {
        Self {
            buf,
            received: 0,
            total: None,
        }
    }

    /// Takes the next chunk. `Ok(true)` when the blob is complete.
    pub fn push(&mut self, chunk: &BlobChunk<'_>) -> Result<bool, BlobRefusal> {
        let capacity = u32::try_from(self.buf.len()).unwrap_or(u32::MAX);
        let total = chunk.total as usize;
        let expected = u32::try_from(self.received).unwrap_or(u32::MAX);
        if chunk.total > capacity {
            return Err(BlobRefusal::TooLarge {
                total: chunk.total,
                capacity,
            });
        }
        let end = self.received + chunk.bytes.len();
        if chunk.offset != expected || self.total.is_some_and(|t| t != total) || end > total {
            return Err(BlobRefusal::OutOfOrder {
                expected,
                got: chunk.offset,
            });
        }
        self.buf
            .get_mut(self.received..end)
            .ok_or(BlobRefusal::TooLarge {
                total: chunk.total,
                capacity,
            })?
            .copy_from_slice(chunk.bytes);
        self.received = end;
        self.total = Some(total);
        Ok(end == total)
    }

    /// Bytes received so far.
    pub fn received(&self) -> usize {
        self.received
    }

    /// Starts over (after a refusal): the next chunk must be at offset 0.
    pub fn restart(&mut self) {
        self.received = 0;
        self.total = None;
    }

    /// The complete blob, `None` while chunks are missing.
    pub fn into_blob(self) -> Option<&'b [u8]> {
        let total = self.total.filter(|&t| t == self.received)?;
        let buf: &'b [u8] = self.buf;
        buf.get(..total)
    }
}

/// The wire code of a [`Source`]: 0 network, 1 physics, 2 held (as the firmware prints it).
pub const fn source_code(source: Source) -> u8 {
    match source {
        Source::Network => 0,
        Source::Physics => 1,
        Source::Held => 2,
    }
}

/// Why a frame could not be encoded or was dropped on receipt.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LinkError {
    /// The message's postcard body exceeds [`MAX_MESSAGE`] bytes.
    MessageTooLarge,
    /// The caller's output buffer is too short.
    OutputTooSmall {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
    /// More bytes than the receive buffer holds arrived without a delimiter; they were dropped.
    Overflow {
        /// Receive buffer size, bytes.
        capacity: usize,
    },
    /// A COBS block runs past the end of the frame.
    BadCobs,
    /// The decoded frame is shorter than its CRC.
    Truncated {
        /// Decoded bytes.
        len: usize,
    },
    /// The CRC over the body does not match the trailer.
    BadCrc {
        /// CRC in the frame.
        stored: u32,
        /// CRC computed over the body.
        computed: u32,
    },
    /// The body is not a postcard encoding of the expected message.
    Malformed,
}

impl core::fmt::Display for LinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::MessageTooLarge => write!(f, "message exceeds {MAX_MESSAGE} bytes"),
            Self::OutputTooSmall { needed, got } => {
                write!(f, "output buffer holds {got} bytes, frame needs {needed}")
            }
            Self::Overflow { capacity } => write!(
                f,
                "no frame delimiter within {capacity} bytes: bytes dropped up to the next one"
            ),
            Self::BadCobs => write!(f, "COBS block runs past the end of the frame"),
            Self::Truncated { len } => {
                write!(f, "frame of {len} bytes is shorter than its 4-byte CRC")
            }
            Self::BadCrc { stored, computed } => write!(
                f,
                "frame CRC mismatch: stored {stored:#010x}, computed {computed:#010x}"
            ),
            Self::Malformed => write!(f, "frame body is not the expected message"),
        }
    }
}

impl core::error::Error for LinkError {}

/// Encodes `msg` as one frame (delimiter included) into `out`; returns the bytes written.
pub fn encode<T: serde::Serialize>(msg: &T, out: &mut [u8]) -> Result<usize, LinkError> {
    let mut body = [0u8; MAX_MESSAGE + CRC_LEN];
    let (message, _) = body.split_at_mut(MAX_MESSAGE);
    let n = postcard::to_slice(msg, message)
        .map_err(|_| LinkError::MessageTooLarge)?
        .len();
    let crc = crc32(body.get(..n).unwrap_or(&[]));
    body.get_mut(n..n + CRC_LEN)
        .ok_or(LinkError::MessageTooLarge)?
        .copy_from_slice(&crc.to_le_bytes());
    frame_bytes(body.get(..n + CRC_LEN).unwrap_or(&[]), out)
}

/// Decodes the payload [`Decoder::push`] returned as a `T`.
pub fn decode<'de, T: serde::Deserialize<'de>>(payload: &'de [u8]) -> Result<T, LinkError> {
    match postcard::take_from_bytes(payload) {
        Ok((msg, [])) => Ok(msg),
        _ => Err(LinkError::Malformed),
    }
}

/// COBS-encodes `body` into `out` and appends the delimiter.
fn frame_bytes(body: &[u8], out: &mut [u8]) -> Result<usize, LinkError> {
    let needed = body.len() + body.len() / 254 + 2;
    if out.len() < needed {
        return Err(LinkError::OutputTooSmall {
            needed,
            got: out.len(),
        });
    }
    let mut put = |i: usize, b: u8| {
        if let Some(slot) = out.get_mut(i) {
            *slot = b;
        }
    };
    let (mut code_at, mut w, mut code) = (0usize, 1usize, 1u8);
    for &b in body {
        if b == 0 {
            put(code_at, code);
            (code_at, w, code) = (w, w + 1, 1);
        } else {
            put(w, b);
            w += 1;
            code += 1;
            if code == 0xFF {
                put(code_at, code);
                (code_at, w, code) = (w, w + 1, 1);
            }
        }
    }
    put(code_at, code);
    put(w, DELIMITER);
    Ok(w + 1)
}

/// Undoes COBS in place; returns the decoded length. Decoding never writes ahead of reading,
/// so one buffer serves both.
fn unstuff(buf: &mut [u8]) -> Result<usize, LinkError> {
    let (mut r, mut w) = (0usize, 0usize);
    while let Some(&code) = buf.get(r) {
        let run = usize::from(code).saturating_sub(1);
        let start = r + 1;
        if code == 0 || start + run > buf.len() {
            return Err(LinkError::BadCobs);
        }
        buf.copy_within(start..start + run, w);
        w += run;
        r = start + run;
        if code != 0xFF && r < buf.len() {
            if let Some(slot) = buf.get_mut(w) {
                *slot = 0;
            }
            w += 1;
        }
    }
    Ok(w)
}

/// Checks one delimited frame (COBS bytes, delimiter removed) and returns its message body.
fn unframe(buf: &mut [u8]) -> Result<&[u8], LinkError> {
    let len = unstuff(buf)?;
    let body_len = len
        .checked_sub(CRC_LEN)
        .ok_or(LinkError::Truncated { len })?;
    let (body, rest) = buf.split_at(body_len);
    let mut trailer = [0u8; CRC_LEN];
    trailer.copy_from_slice(rest.get(..CRC_LEN).ok_or(LinkError::Truncated { len })?);
    let stored = u32::from_le_bytes(trailer);
    let computed = crc32(body);
    if stored != computed {
        return Err(LinkError::BadCrc { stored, computed });
    }
    Ok(body)
}

/// Collects stream bytes into the caller's buffer and yields each delimited frame's body.
#[derive(Debug)]
pub struct Decoder<'b> {
    buf: &'b mut [u8],
    len: usize,
    overflowed: bool,
}

impl<'b> Decoder<'b> {
    /// A decoder collecting into `buf` (frames longer than `buf` are dropped as
    /// [`LinkError::Overflow`]).
    pub fn new(buf: &'b mut [u8]) -> Self {
        Self {
            buf,
            len: 0,
            overflowed: false,
        }
    }

    /// Takes one stream byte. At a delimiter that ends a non-empty frame, returns its checked
    /// message body (for [`decode`]) or why it was dropped; otherwise `None`.
    pub fn push(&mut self, byte: u8) -> Option<Result<&[u8], LinkError>> {
        if byte != DELIMITER {
            match self.buf.get_mut(self.len) {
                Some(slot) => {
                    *slot = byte;
                    self.len += 1;
                }
                None => self.overflowed = true,
            }
            return None;
        }
        let len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.overflowed) {
            return Some(Err(LinkError::Overflow {
                capacity: self.buf.len(),
            }));
        }
        if len == 0 {
            return None;
        }
        let frame = self.buf.get_mut(..len)?;
        Some(unframe(frame))
    }

    /// Bytes of an unfinished frame held (a stream that ends here ends in a truncated frame).
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Drops any unfinished frame.
    pub fn clear(&mut self) {
        self.len = 0;
        self.overflowed = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body_round_trip(body: &[u8]) {
        let mut wire = [0u8; 1200];
        let n = frame_bytes(body, &mut wire).unwrap();
        assert!(!wire[..n - 1].contains(&0), "zero inside a frame");
        assert_eq!(wire[n - 1], 0);
        let mut buf = wire;
        let len = unstuff(&mut buf[..n - 1]).unwrap();
        assert_eq!(&buf[..len], body);
    }

    #[test]
    fn cobs_round_trips_zeros_and_long_runs() {
        body_round_trip(&[]);
        body_round_trip(&[0]);
        body_round_trip(&[0, 0, 1, 0]);
        body_round_trip(&[1u8; 253]);
        body_round_trip(&[1u8; 254]);
        body_round_trip(&[1u8; 255]);
        let mixed: [u8; 1000] = core::array::from_fn(|i| (i % 7) as u8);
        body_round_trip(&mixed);
    }

    #[test]
    fn every_message_fits() {
        let mut wire = [0u8; MAX_FRAME];
        let frame = ToDevice::Frame(FrameMsg {
            seq: u32::MAX,
            ..Default::default()
        });
        assert!(encode(&frame, &mut wire).unwrap() <= MAX_FRAME);
        let chunk = ToDevice::Blob(BlobChunk {
            offset: u32::MAX,
            total: u32::MAX,
            bytes: &[0xff; BLOB_CHUNK],
        });
        assert!(encode(&chunk, &mut wire).unwrap() <= MAX_FRAME);
        let refusal = FromDevice::BlobRefused(BlobRefusal::TooLarge {
            total: u32::MAX,
            capacity: u32::MAX,
        });
        assert!(encode(&refusal, &mut wire).unwrap() <= MAX_FRAME);
        let msg = FromDevice::Estimate(EstimateMsg {
            seq: u32::MAX,
            ..Default::default()
        });
        let mut wire = [0u8; MAX_FRAME];
        let n = encode(&msg, &mut wire).unwrap();
        assert!(n <= MAX_FRAME);
        let mut small = [0u8; 8];
        assert!(matches!(
            encode(&msg, &mut small),
            Err(LinkError::OutputTooSmall { .. })
        ));
    }

    #[test]
    fn a_blob_goes_over_in_chunks_and_back_whole() {
        let blob: [u8; 1000] = core::array::from_fn(|i| (i * 31 % 251) as u8);
        let mut storage = [0u8; 1024];
        let mut asm = BlobAssembler::new(&mut storage);
        let chunks: std::vec::Vec<_> = blob_chunks(&blob).collect();
        assert_eq!(chunks.len(), 1000usize.div_ceil(BLOB_CHUNK));
        for (k, c) in chunks.iter().enumerate() {
            // Each chunk crosses the wire and back.
            let mut wire = [0u8; MAX_FRAME];
            let n = encode(&ToDevice::Blob(*c), &mut wire).unwrap();
            let mut rx_buf = [0u8; MAX_FRAME];
            let mut rx = Decoder::new(&mut rx_buf);
            let (last, rest) = wire[..n].split_last().unwrap();
            assert!(rest.iter().all(|&b| rx.push(b).is_none()));
            let body = rx.push(*last).unwrap().unwrap();
            let ToDevice::Blob(got) = decode::<ToDevice>(body).unwrap() else {
                panic!("not a blob chunk")
            };
            assert_eq!(asm.push(&got), Ok(k + 1 == chunks.len()));
        }
        assert_eq!(asm.into_blob(), Some(&blob[..]));
    }

    #[test]
    fn a_blob_out_of_order_too_large_or_incomplete_is_refused() {
        let blob = [7u8; 200];
        let chunks: std::vec::Vec<_> = blob_chunks(&blob).collect();
        let mut storage = [0u8; 256];
        let mut asm = BlobAssembler::new(&mut storage);
        assert_eq!(asm.push(&chunks[0]), Ok(false));
        assert_eq!(
            asm.push(&chunks[2]),
            Err(BlobRefusal::OutOfOrder {
                expected: BLOB_CHUNK as u32,
                got: 2 * BLOB_CHUNK as u32
            })
        );
        let wrong_total = BlobChunk {
            total: 150,
            ..chunks[1]
        };
        assert!(matches!(
            asm.push(&wrong_total),
            Err(BlobRefusal::OutOfOrder { .. })
        ));
        asm.restart();
        assert_eq!(asm.push(&chunks[0]), Ok(false));
        assert_eq!(asm.into_blob(), None, "incomplete");
        let mut small = [0u8; 100];
        let mut asm = BlobAssembler::new(&mut small);
        assert_eq!(
            asm.push(&chunks[0]),
            Err(BlobRefusal::TooLarge {
                total: 200,
                capacity: 100
            })
        );
    }
}
