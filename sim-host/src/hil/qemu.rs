//! The qemu route: the Cortex-M4F replay firmware (`firmware/src/bin/replay.rs`) under
//! qemu-system-arm on mps2-an386, its CMSDK UART0 on qemu's stdin/stdout, one process for the
//! whole log.

use super::transport::PipePeer;
use std::path::{Path, PathBuf};

/// The emulator, looked up on `PATH`.
pub const QEMU: &str = "qemu-system-arm";

/// Where the replay firmware's build puts its ELF, relative to the repository root (the
/// default of `sim-host replay --firmware` for `--via qemu`).
pub const DEFAULT_FIRMWARE: &str = "firmware/target/thumbv7em-none-eabihf/release/windswarm-replay";

/// How to build the firmware at [`DEFAULT_FIRMWARE`].
pub const BUILD_FIRMWARE: &str =
    "cd firmware && cargo build --release --features replay --bin windswarm-replay";

/// `name` in a directory of `PATH`, if it is there.
fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|p| p.is_file())
}

/// qemu-system-arm's arguments: the M4F board, UART0 on stdio, semihosting (the firmware's
/// stderr, for dropped-frame reports), no display and no monitor.
pub fn qemu_args(firmware: &Path) -> Vec<String> {
    let mut a: Vec<String> = [
        "-machine",
        "mps2-an386",
        "-cpu",
        "cortex-m4",
        "-display",
        "none",
        "-monitor",
        "none",
        "-serial",
        "stdio",
        "-semihosting-config",
        "enable=on,target=native",
        "-kernel",
    ]
    .map(String::from)
    .to_vec();
    a.push(firmware.display().to_string());
    a
}

/// Starts the replay firmware `firmware` under qemu-system-arm. A missing emulator or
/// firmware is an error that says how to install or build it.
pub fn spawn_qemu(firmware: &Path) -> anyhow::Result<PipePeer> {
    let qemu = on_path(QEMU).ok_or_else(|| {
        anyhow::anyhow!(
            "{QEMU} not found on PATH: install it (Debian/Ubuntu: apt-get install qemu-system-arm)"
        )
    })?;
    if !firmware.is_file() {
        anyhow::bail!(
            "replay firmware {} not found: build it with `{BUILD_FIRMWARE}` \
             (needs `rustup target add thumbv7em-none-eabihf`), or name it with --firmware",
            firmware.display()
        );
    }
    Ok(PipePeer::spawn(&qemu, &qemu_args(firmware))?)
}
