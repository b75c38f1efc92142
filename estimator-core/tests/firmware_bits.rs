//! The Cortex-M4F firmware (run under QEMU) gives bit-identical estimates to the host core.
//!
//! `estimator-core/ci.sh` builds `firmware/`, runs it under `qemu-system-arm -machine
//! mps2-an386`, and points `WINDSWARM_FIRMWARE_OUT` at its semihosting output. Without that
//! variable the test is skipped locally, and fails when `CI` is set.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

mod common;

use common::golden::{self, Line};

#[test]
fn firmware_output_bits_equal_host_bits() {
    let Some(path) = std::env::var_os("WINDSWARM_FIRMWARE_OUT") else {
        if std::env::var_os("CI").is_some() {
            panic!(
                "CI is set but WINDSWARM_FIRMWARE_OUT is not: run estimator-core/ci.sh, which \
                 builds the firmware and runs it under qemu-system-arm"
            );
        }
        eprintln!(
            "skipped: set WINDSWARM_FIRMWARE_OUT to the QEMU output (see estimator-core/ci.sh)"
        );
        return;
    };
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", std::path::Path::new(&path).display()));
    assert!(
        !text.contains("FAIL"),
        "firmware reported a failure:\n{text}"
    );
    assert!(
        text.lines().any(|l| l == "DONE"),
        "firmware output incomplete (no DONE line)"
    );
    let fw: Vec<Line> = text
        .lines()
        .filter(|l| l.starts_with("G "))
        .map(|l| Line::parse(l).unwrap_or_else(|| panic!("malformed firmware line {l:?}")))
        .collect();
    let host = golden::host_lines();
    assert_eq!(
        fw.len(),
        host.len(),
        "firmware printed {} lines, host has {}",
        fw.len(),
        host.len()
    );
    let mismatches: Vec<String> = fw
        .iter()
        .zip(&host)
        .filter(|(a, b)| a != b)
        .map(|(a, b)| format!("firmware {}\nhost     {}", a.format(), b.format()))
        .collect();
    assert!(
        mismatches.is_empty(),
        "{} of {} lines differ:\n{}",
        mismatches.len(),
        host.len(),
        mismatches.join("\n")
    );
    println!(
        "firmware and host agree bit for bit on {} estimates",
        host.len()
    );
}
