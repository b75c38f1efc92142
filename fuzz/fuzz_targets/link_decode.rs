//! Arbitrary bytes into the framed-stream decoder of `estimator_core::link`, read as both ends
//! read them (`ToDevice` on the firmware, `FromDevice` on the host): never a panic; a message
//! that decodes encodes back to a frame that decodes and encodes to the same bytes; blob
//! chunks go into an assembler that never takes more than its storage.
#![no_main]

use estimator_core::link::{self, BlobAssembler, Decoder, FromDevice, MAX_FRAME, ToDevice};
use libfuzzer_sys::fuzz_target;

/// The frame `encode` writes for `msg`, then the frame written for what that decodes to.
fn twice<T>(msg: &T) -> (Vec<u8>, Vec<u8>)
where
    T: serde::Serialize + for<'de> serde::Deserialize<'de>,
{
    let mut wire = [0u8; MAX_FRAME];
    let n = link::encode(msg, &mut wire).expect("a decoded message fits a frame");
    let first = wire[..n].to_vec();
    let mut storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut storage);
    let (last, rest) = first.split_last().expect("a frame ends in a delimiter");
    assert!(
        rest.iter().all(|&b| rx.push(b).is_none()),
        "delimiter inside a frame"
    );
    let body = rx
        .push(*last)
        .expect("a frame")
        .expect("our own frame checks");
    let back: T = link::decode(body).expect("our own frame decodes");
    let n = link::encode(&back, &mut wire).expect("fits");
    (first, wire[..n].to_vec())
}

fuzz_target!(|data: &[u8]| {
    let mut storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut storage);
    let mut blob = [0u8; 256];
    let mut assembler = BlobAssembler::new(&mut blob);
    for &b in data {
        let Some(Ok(body)) = rx.push(b) else {
            continue;
        };
        if let Ok(msg) = link::decode::<ToDevice<'_>>(body) {
            let mut wire = [0u8; MAX_FRAME];
            let n = link::encode(&msg, &mut wire).expect("a decoded message fits a frame");
            // ToDevice borrows its chunk bytes, so the round trip goes through the frame bytes.
            let mut again = [0u8; MAX_FRAME];
            let mut rx2 = Decoder::new(&mut again);
            let body2 = wire[..n]
                .iter()
                .find_map(|&b| rx2.push(b).map(|p| p.map(<[u8]>::to_vec)))
                .expect("a frame")
                .expect("our own frame checks");
            let back = link::decode::<ToDevice<'_>>(&body2).expect("our own frame decodes");
            let mut wire2 = [0u8; MAX_FRAME];
            let n2 = link::encode(&back, &mut wire2).expect("fits");
            assert_eq!(&wire[..n], &wire2[..n2]);
            if let ToDevice::Blob(chunk) = msg {
                if assembler.push(&chunk).is_err() {
                    assembler.restart();
                }
                assert!(assembler.received() <= 256);
            }
        }
        if let Ok(msg) = link::decode::<FromDevice>(body) {
            let (first, second) = twice(&msg);
            assert_eq!(first, second);
        }
    }
});
