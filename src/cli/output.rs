//! Standard output: lines and JSON documents, with a closed pipe (`gasvdb presets | head
//! -n 1`) ending the command quietly rather than in an error.

use std::io::Write;

use super::CliError;

/// A closed pipe ends the command with status 0 and no message; other errors are failures.
fn stdout_error(e: std::io::Error) -> CliError {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CliError {
            code: 0,
            message: String::new(),
        }
    } else {
        CliError::failure(format!("writing to standard output: {e}"))
    }
}

/// Writes `text` and a newline to standard output.
pub fn line(text: impl AsRef<str>) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{}", text.as_ref())
        .and_then(|_| out.flush())
        .map_err(stdout_error)
}

/// Writes `value` as pretty JSON to standard output.
pub fn json(value: &serde_json::Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::failure(format!("writing JSON: {e}")))?;
    line(text)
}

/// Prints warnings from the library on standard error.
pub fn warnings(list: &[String]) {
    for w in list {
        eprintln!("gasvdb: warning: {w}");
    }
}
