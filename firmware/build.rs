//! Writes OUT_DIR/memory.x from memory-template.x onto the linker search path (cortex-m-rt's
//! link.x includes it; a memory.x in the package directory would win over it, hence the other
//! name), with the RAM cut to WINDSWARM_RAM_KIB (default 32, the default model's budget; 320
//! with the `replay` feature), and
//! prepares the size-study blob: WINDSWARM_BENCH_BLOB (default: none) is copied to OUT_DIR and
//! its scratch length written to bench.rs, so `bench infer-blob` can size its scratch.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    // The replay firmware holds a received blob of up to 256 KiB in RAM (its stand-in for
    // flash), so its default RAM is 320 KiB.
    let default_kib = if env::var_os("CARGO_FEATURE_REPLAY").is_some() {
        "320"
    } else {
        "32"
    };
    let ram_kib = env::var("WINDSWARM_RAM_KIB").unwrap_or_else(|_| default_kib.into());
    assert!(
        ram_kib
            .parse::<u32>()
            .is_ok_and(|k| (1..=4096).contains(&k)),
        "WINDSWARM_RAM_KIB = {ram_kib:?}: expected 1 to 4096"
    );
    let memory = fs::read_to_string("memory-template.x").expect("read memory-template.x");
    assert!(
        memory.contains("LENGTH = 32K"),
        "memory-template.x: RAM line 'LENGTH = 32K' not found"
    );
    let memory = memory.replacen("LENGTH = 32K", &format!("LENGTH = {ram_kib}K"), 1);
    fs::write(out.join("memory.x"), memory).expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory-template.x");
    println!("cargo:rerun-if-env-changed=WINDSWARM_RAM_KIB");
    println!("cargo:rerun-if-env-changed=WINDSWARM_BENCH_BLOB");
    for f in ["golden_default.bin", "golden_frames.bin"] {
        println!("cargo:rerun-if-changed=../estimator-core/tests/data/{f}");
    }
    // Without WINDSWARM_BENCH_BLOB the bench blob is empty (no second copy of the golden
    // blob in flash; `bench infer-blob` then reports "unknown").
    let (bytes, scratch, what) = match env::var_os("WINDSWARM_BENCH_BLOB").map(PathBuf::from) {
        None => (Vec::new(), 0, "none".to_string()),
        Some(path) => {
            println!("cargo:rerun-if-changed={}", path.display());
            let bytes = fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let blob = estimator_core::Blob::new_checked(&bytes)
                .unwrap_or_else(|e| panic!("WINDSWARM_BENCH_BLOB {}: {e}", path.display()));
            let scratch = blob.arch().scratch_len();
            (bytes, scratch, path.display().to_string())
        }
    };
    fs::write(out.join("bench.bin"), &bytes).expect("write bench.bin");
    fs::write(
        out.join("bench.rs"),
        format!("/// Scratch of the size-study blob ({what}).\nconst BENCH_SCRATCH: usize = {scratch};\n"),
    )
    .expect("write bench.rs");
}
