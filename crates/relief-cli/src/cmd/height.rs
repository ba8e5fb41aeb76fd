//! `relief height`. (Being built: see the issue for this stage.)

use crate::error::{CliError, CliResult};

/// Arguments of `relief height`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `relief height`.
pub fn run(_args: Args) -> CliResult {
    Err(CliError::failed("relief height is not built yet"))
}
