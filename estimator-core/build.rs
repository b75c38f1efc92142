//! Sets `cfg(mprofile_fpu)` on the Cortex-M hard-float targets whose FPU has the 32 single
//! registers s0-s31 and which assemble Thumb-2: the matrix kernel of `weights/mprofile.rs`
//! is written for them. Every other target (the host, soft-float Cortex-M, R-profile in ARM
//! mode) builds the portable code. `target_feature` cfgs for ARM are not stable, hence the
//! target name.
use std::env;

/// The targets the kernel is for (Cortex-M4F/M7, Cortex-M33/M55 with FPU).
const MPROFILE_FPU: [&str; 2] = ["thumbv7em-none-eabihf", "thumbv8m.main-none-eabihf"];

fn main() {
    println!("cargo::rustc-check-cfg=cfg(mprofile_fpu)");
    println!("cargo::rerun-if-changed=build.rs");
    let target = env::var("TARGET").unwrap_or_default();
    if MPROFILE_FPU.contains(&target.as_str()) {
        println!("cargo::rustc-cfg=mprofile_fpu");
    }
}
