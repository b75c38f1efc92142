//! How a command's error reaches the terminal: the message and each cause on its own line.
//!
//! `fn main() -> anyhow::Result<()>` prints the error's `Debug` form, which under
//! `RUST_BACKTRACE=1` (common on developers' machines) appends a stack trace to every refused
//! input. A refused file is the user's to fix, not a bug to trace, so the binaries print the
//! chain alone; panics, which are bugs, keep their backtraces.

use std::io::Write;
use std::process::ExitCode;

/// The exit code of a command's result, its error written to stderr first.
pub fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            let mut stderr = std::io::stderr().lock();
            // Nothing is left to report a failed write of the report to.
            let _ = stderr.write_all(render(&error).as_bytes());
            ExitCode::FAILURE
        }
    }
}

/// `Error: message`, then `  caused by: cause` for each cause in order.
fn render(error: &anyhow::Error) -> String {
    let mut text = format!("Error: {error}\n");
    for cause in error.chain().skip(1) {
        text.push_str(&format!("  caused by: {cause}\n"));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn the_message_and_every_cause_without_a_backtrace() {
        let inner: anyhow::Result<()> = Err(anyhow::anyhow!("header has no column `t`"));
        let error = inner.context("cannot read flight.csv").unwrap_err();
        assert_eq!(
            render(&error),
            "Error: cannot read flight.csv\n  caused by: header has no column `t`\n"
        );
    }
}
