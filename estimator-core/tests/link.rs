//! The framed stream under damage: corruption at seeded random offsets loses exactly the frames
//! it touches, a truncated frame loses only itself, and the stream resynchronises.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use estimator_core::FeatureFrame;
use estimator_core::link::{self, Decoder, FrameMsg, LinkError, MAX_FRAME};
use std::collections::BTreeSet;

/// SplitMix64: a seeded generator with no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn message(seq: u32, rng: &mut Rng) -> FrameMsg {
    // Values with zero bytes in their encoding (0.0, small integers) exercise COBS.
    let a: [f32; 11] = std::array::from_fn(|i| match rng.below(3) {
        0 => 0.0,
        1 => i as f32,
        _ => (rng.next() as f32 / u64::MAX as f32 - 0.5) * 20.0,
    });
    FrameMsg {
        seq,
        reset: seq.is_multiple_of(50),
        yaw: if seq.is_multiple_of(3) { 0.0 } else { 0.25 },
        frame: FeatureFrame::from_array(a),
    }
}

/// The stream and, per frame, the range of its bytes (delimiter included).
fn stream(n: u32, seed: u64) -> (Vec<u8>, Vec<FrameMsg>, Vec<std::ops::Range<usize>>) {
    let mut rng = Rng(seed);
    let (mut bytes, mut msgs, mut ranges) = (Vec::new(), Vec::new(), Vec::new());
    let mut buf = [0u8; MAX_FRAME];
    for seq in 0..n {
        let m = message(seq, &mut rng);
        let k = link::encode(&m, &mut buf).unwrap();
        ranges.push(bytes.len()..bytes.len() + k);
        bytes.extend_from_slice(&buf[..k]);
        msgs.push(m);
    }
    (bytes, msgs, ranges)
}

/// Every frame that decodes, and how many errors were reported.
fn receive(bytes: &[u8]) -> (Vec<FrameMsg>, usize) {
    let mut storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut storage);
    let (mut got, mut errors) = (Vec::new(), 0);
    for &b in bytes {
        match rx.push(b).map(|p| p.and_then(link::decode::<FrameMsg>)) {
            Some(Ok(m)) => got.push(m),
            Some(Err(_)) => errors += 1,
            None => {}
        }
    }
    (got, errors)
}

#[test]
fn clean_stream_round_trips() {
    let (bytes, msgs, _) = stream(500, 1);
    let (got, errors) = receive(&bytes);
    assert_eq!(errors, 0);
    assert_eq!(got, msgs);
}

#[test]
fn corruption_at_random_offsets_loses_exactly_the_touched_frames() {
    for seed in [11u64, 12, 13, 14, 15] {
        let (mut bytes, msgs, ranges) = stream(2000, seed);
        let mut rng = Rng(seed ^ 0xC0FF_EE00);
        let mut expected_lost = BTreeSet::new();
        for _ in 0..60 {
            let at = rng.below(bytes.len());
            // A non-zero xor always changes the byte.
            bytes[at] ^= 1 + rng.below(255) as u8;
            let k = ranges.iter().position(|r| r.contains(&at)).unwrap();
            expected_lost.insert(k);
            // A damaged delimiter merges this frame with the next: both are lost.
            if at == ranges[k].end - 1 && bytes[at] != 0 && k + 1 < msgs.len() {
                expected_lost.insert(k + 1);
            }
        }
        let (got, errors) = receive(&bytes);
        let got_seqs: BTreeSet<usize> = got.iter().map(|m| m.seq as usize).collect();
        let lost: BTreeSet<usize> = (0..msgs.len()).filter(|k| !got_seqs.contains(k)).collect();
        assert_eq!(lost, expected_lost, "seed {seed}");
        assert!(
            errors >= 1 && errors >= lost.len() / 2,
            "seed {seed}: {errors} errors"
        );
        // What survives is bit-exact and in order.
        for m in &got {
            assert_eq!(*m, msgs[m.seq as usize]);
        }
        assert_eq!(got.len(), msgs.len() - expected_lost.len());
    }
}

#[test]
fn truncated_frame_loses_only_itself() {
    let (bytes, msgs, ranges) = stream(100, 3);
    // Frame 40 loses its second half (a dropped burst of bytes on a UART).
    let r = ranges[40].clone();
    let mut cut = bytes[..r.start + (r.end - r.start) / 2].to_vec();
    cut.extend_from_slice(&bytes[r.end - 1..]);
    let (got, errors) = receive(&cut);
    assert_eq!(errors, 1);
    assert_eq!(got.len(), 99);
    assert!(
        got.iter()
            .all(|m| m.seq != 40 && *m == msgs[m.seq as usize])
    );
}

#[test]
fn joining_mid_stream_resynchronises_at_the_next_delimiter() {
    let (bytes, msgs, ranges) = stream(20, 4);
    let start = ranges[5].start + 3;
    let (got, errors) = receive(&bytes[start..]);
    assert_eq!(errors, 1, "the partial frame is reported");
    assert_eq!(got, msgs[6..].to_vec());
}

#[test]
fn overlong_garbage_is_reported_as_overflow_then_frames_resume() {
    let (bytes, msgs, _) = stream(3, 5);
    let mut s = vec![0x55u8; 3 * MAX_FRAME];
    s.push(0);
    s.extend_from_slice(&bytes);
    let mut storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut storage);
    let mut results = Vec::new();
    for &b in &s {
        if let Some(r) = rx.push(b) {
            results.push(r.and_then(link::decode::<FrameMsg>));
        }
    }
    assert_eq!(
        results[0],
        Err(LinkError::Overflow {
            capacity: MAX_FRAME
        })
    );
    assert_eq!(
        results[1..].to_vec(),
        msgs.into_iter().map(Ok).collect::<Vec<_>>()
    );
}

#[test]
fn a_valid_frame_of_the_wrong_message_is_malformed() {
    let mut buf = [0u8; MAX_FRAME];
    let n = link::encode(&(1u8, 2u8), &mut buf).unwrap();
    let mut storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut storage);
    let r = buf[..n]
        .iter()
        .find_map(|&b| rx.push(b).map(|p| p.and_then(link::decode::<FrameMsg>)));
    assert_eq!(r, Some(Err(LinkError::Malformed)));
}

#[test]
fn random_bytes_never_panic_and_never_pass_as_frames_by_accident() {
    let mut rng = Rng(99);
    let mut storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut storage);
    let (mut frames, mut errors) = (0usize, 0usize);
    for _ in 0..1_000_000 {
        // About one delimiter in 40 bytes: frames of every length, up to overflow.
        let b = if rng.below(40) == 0 {
            0
        } else {
            rng.next() as u8
        };
        match rx.push(b).map(|p| p.and_then(link::decode::<FrameMsg>)) {
            Some(Ok(_)) => frames += 1,
            Some(Err(_)) => errors += 1,
            None => {}
        }
    }
    assert!(errors > 20_000, "{errors}");
    // A random body passes the CRC-32 with probability 2^-32.
    assert_eq!(frames, 0);
}
