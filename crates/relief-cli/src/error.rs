//! The program's one error type: a single line for the user and an exit status.

use std::fmt;
use std::path::Path;

/// What went wrong, as one line, and which exit status it earns.
#[derive(Debug)]
pub struct CliError {
    message: String,
    code: u8,
}

/// What a [`CliError`] is made from: a message, or a library's error with its chain of causes.
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// The cause and its sources as one line, each text once (libraries keep a cause as their
/// `source()` rather than repeating it; a message that quotes its source anyway is not doubled).
fn describe(cause: Cause) -> String {
    one_line(&relief_scene::error_chain(cause.as_ref()))
}

impl CliError {
    /// A bad input file or a failed stage: exit status 1. The message names the file.
    pub fn file(path: &Path, cause: impl Into<Cause>) -> Self {
        Self { message: format!("{}: {}", path.display(), describe(cause.into())), code: 1 }
    }

    /// A failure not tied to one file: exit status 1.
    pub fn failed(cause: impl Into<Cause>) -> Self {
        Self { message: describe(cause.into()), code: 1 }
    }

    /// Arguments that parse but make no sense (an angle out of range): exit status 2.
    pub fn usage(cause: impl Into<Cause>) -> Self {
        Self { message: describe(cause.into()), code: 2 }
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
