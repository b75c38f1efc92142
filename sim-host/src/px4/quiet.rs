//! A ULog byte stream made safe for `yule_log`: message by message, so that the parser never
//! prints and a log cut off mid-message (a vehicle powered off while logging) still reads.
//!
//! `yule_log` 0.4 prints `Heartbeat <format>` to stdout for every format whose name contains
//! `heartbeat` (PX4 logs `telemetry_heartbeat`). The import never reads that topic, so the
//! name is renamed, in format and subscription messages alike (same length, so every size
//! stays right), before the parser sees it.

use std::io::{self, Read};

/// The name `yule_log` prints, and what it becomes.
const PRINTED: &[u8] = b"heartbeat";
const RENAMED: &[u8] = b"hEARTBEAT";

/// ULog file header: magic, version, timestamp.
const HEADER_LEN: usize = 16;

/// Passes a ULog through, renaming [`PRINTED`] in `F` and `A` messages and dropping a
/// truncated last message.
pub struct QuietULog<R> {
    inner: R,
    buf: Vec<u8>,
    pos: usize,
    header_done: bool,
    /// True once a message was cut off by the end of the file.
    pub truncated: bool,
}

impl<R: Read> QuietULog<R> {
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            buf: Vec::new(),
            pos: 0,
            header_done: false,
            truncated: false,
        }
    }

    /// Reads up to `n` bytes (fewer only at the end of the stream).
    fn read_up_to(&mut self, n: usize) -> io::Result<Vec<u8>> {
        let mut v = Vec::with_capacity(n);
        (&mut self.inner).take(n as u64).read_to_end(&mut v)?;
        Ok(v)
    }

    /// Loads the next header or message into `buf`; false at the end.
    fn refill(&mut self) -> io::Result<bool> {
        self.pos = 0;
        if !self.header_done {
            self.header_done = true;
            self.buf = self.read_up_to(HEADER_LEN)?;
            return Ok(!self.buf.is_empty());
        }
        let head = self.read_up_to(3)?;
        if head.len() < 3 {
            self.truncated |= !head.is_empty();
            self.buf.clear();
            return Ok(false);
        }
        let size = usize::from(u16::from_le_bytes([head[0], head[1]]));
        let mut body = self.read_up_to(size)?;
        if body.len() < size {
            self.truncated = true;
            self.buf.clear();
            return Ok(false);
        }
        if matches!(head[2], b'F' | b'A') {
            rename(&mut body);
        }
        self.buf = head;
        self.buf.extend_from_slice(&body);
        Ok(true)
    }
}

fn rename(body: &mut [u8]) {
    let mut i = 0;
    while i + PRINTED.len() <= body.len() {
        if &body[i..i + PRINTED.len()] == PRINTED {
            body[i..i + PRINTED.len()].copy_from_slice(RENAMED);
            i += PRINTED.len();
        } else {
            i += 1;
        }
    }
}

impl<R: Read> Read for QuietULog<R> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        if self.pos == self.buf.len() && !self.refill()? {
            return Ok(0);
        }
        let n = out.len().min(self.buf.len() - self.pos);
        out[..n].copy_from_slice(&self.buf[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renames_only_in_formats_and_subscriptions_and_drops_a_cut_message() {
        let mut log = vec![0u8; HEADER_LEN];
        for (kind, body) in [
            (b'F', &b"telemetry_heartbeat:uint64_t timestamp;"[..]),
            (b'I', &b"heartbeat"[..]),
            (b'A', &b"\x00\x01\x00telemetry_heartbeat"[..]),
        ] {
            log.extend_from_slice(&(body.len() as u16).to_le_bytes());
            log.push(kind);
            log.extend_from_slice(body);
        }
        let whole = log.len();
        log.extend_from_slice(&[9, 0, b'D', 1, 2]); // 9 bytes announced, 2 present
        let mut q = QuietULog::new(&log[..]);
        let mut out = Vec::new();
        q.read_to_end(&mut out).unwrap();
        assert!(q.truncated);
        assert_eq!(out.len(), whole);
        let text = String::from_utf8_lossy(&out);
        assert_eq!(text.matches("telemetry_hEARTBEAT").count(), 2, "{text}");
        assert_eq!(text.matches("heartbeat").count(), 1, "{text}");
    }
}
