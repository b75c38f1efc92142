//! One inference of the committed golden model (default architecture, copied `&[f32]` weights,
//! fast activations) for counting host instructions with callgrind, without the gungraun
//! runner:
//! `valgrind --tool=callgrind target/release/examples/infer_callgrind N [BLOB]`
//! runs N inferences (default 1); instructions per inference = (Ir(N) - Ir(1)) / (N - 1). A
//! second argument names another blob (e.g. `weights/default.bin`, a trainer's blob or one
//! from examples/bench_blob.rs), 11 or 14 inputs.
//!
//! The input rows are the firmware's `bench infer-blob` rows: the golden frames, then a fixed
//! physics wind for a model that reads the physics features (its cost is its network's).
#![allow(clippy::expect_used, clippy::indexing_slicing)]

use estimator_core::{Blob, MAX_INPUTS, N_FEATURES};
use std::hint::black_box;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/");
    let path = std::env::args()
        .nth(2)
        .unwrap_or_else(|| format!("{dir}golden_default.bin"));
    let bytes = std::fs::read(&path).expect("blob");
    let raw = std::fs::read(format!("{dir}golden_frames.bin")).expect("golden frames");
    let blob = Blob::new_checked(&bytes).expect("golden blob parses");
    let mut weights = vec![0.0f32; blob.arch().param_count()];
    let model = blob.copy_into(&mut weights).expect("copy");
    let rows: Vec<[f32; MAX_INPUTS]> = raw
        .chunks_exact(4 * (N_FEATURES + 1))
        .take(usize::from(blob.arch().window))
        .map(|c| {
            let frame: [f32; N_FEATURES] = core::array::from_fn(|i| {
                f32::from_le_bytes([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]])
            });
            let mut row = [0.0f32; MAX_INPUTS];
            for (r, v) in row.iter_mut().zip(frame.iter().chain(&[-3.0, 1.5, 0.1])) {
                *r = *v;
            }
            row
        })
        .collect();
    let mut scratch = vec![0.0f32; blob.arch().scratch_len()];
    let mut sink = 0.0;
    for _ in 0..n {
        sink += model
            .infer_rows(black_box(&rows).iter(), &mut scratch)
            .expect("infer")
            .n;
    }
    let a = blob.arch();
    // The denominator of "host instructions / multiply-adds", on stderr beside the sink.
    eprintln!(
        "{path}: inputs {}, hidden {}, layers {}, window {}, head {}: {} multiply-adds, {} \
         weight bytes",
        a.inputs,
        a.hidden,
        a.layers,
        a.window,
        a.head_hidden,
        a.macs_per_inference(),
        bytes.len()
    );
    println!("{sink}");
}
