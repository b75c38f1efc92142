//! Whether the qemu route can run here: qemu-system-arm on PATH and the replay firmware built
//! (`WINDSWARM_QEMU_FIRMWARE`, default `firmware/target/...`, see `sim_host::hil::qemu`).
//! With `WINDSWARM_REQUIRE_QEMU=1` (CI) their absence fails the test instead of skipping.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The replay firmware ELF for the qemu route, if it and qemu-system-arm are there.
pub fn qemu_firmware() -> Option<PathBuf> {
    let fw = std::env::var_os("WINDSWARM_QEMU_FIRMWARE")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join(sim_host::hil::qemu::DEFAULT_FIRMWARE)
        });
    let qemu = Command::new(sim_host::hil::qemu::QEMU)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let found = (qemu && fw.is_file()).then_some(fw.clone());
    if found.is_none() {
        assert!(
            std::env::var("WINDSWARM_REQUIRE_QEMU").as_deref() != Ok("1"),
            "WINDSWARM_REQUIRE_QEMU=1 but qemu-system-arm ({qemu}) or the replay firmware {} \
             ({}) is missing; build it with `{}`",
            fw.display(),
            fw.is_file(),
            sim_host::hil::qemu::BUILD_FIRMWARE
        );
        eprintln!(
            "note: qemu route skipped (qemu-system-arm: {qemu}, firmware {}: {})",
            fw.display(),
            fw.is_file()
        );
    }
    found
}
