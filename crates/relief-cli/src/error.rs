//! The program's one error type: a single line for the user and an exit status.

use std::fmt;
use std::path::Path;

/// What went wrong, as one line, and which exit status it earns.
#[derive(Debug)]
pub struct CliError {
    message: String,
    code: u8,
}

impl CliError {
    /// A bad input file or a failed stage: exit status 1. The message names the file.
    pub fn file(path: &Path, cause: impl fmt::Display) -> Self {
        Self { message: format!("{}: {}", path.display(), one_line(&cause.to_string())), code: 1 }
    }

    /// A failure not tied to one file: exit status 1.
    pub fn failed(cause: impl fmt::Display) -> Self {
        Self { message: one_line(&cause.to_string()), code: 1 }
    }

    /// Arguments that parse but make no sense (an angle out of range): exit status 2.
    pub fn usage(cause: impl fmt::Display) -> Self {
        Self { message: one_line(&cause.to_string()), code: 2 }
    }

    /// The exit status.
    pub fn code(&self) -> u8 {
        self.code
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Error chains from libraries sometimes span lines; the program promises one.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The result of a subcommand.
pub type CliResult = Result<(), CliError>;
