//! `relief tangents`. (Being built: see the issue for this stage.)

use crate::error::{CliError, CliResult};

/// Arguments of `relief tangents`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `relief tangents`.
pub fn run(_args: Args) -> CliResult {
    Err(CliError::failed("relief tangents is not built yet"))
}
