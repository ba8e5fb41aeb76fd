//! `relief parallax`. (Being built: see the issue for this stage.)

use crate::error::{CliError, CliResult};

/// Arguments of `relief parallax`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `relief parallax`.
pub fn run(_args: Args) -> CliResult {
    Err(CliError::failed("relief parallax is not built yet"))
}
