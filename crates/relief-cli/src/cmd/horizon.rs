//! `relief horizon`. (Being built: see the issue for this stage.)

use crate::error::{CliError, CliResult};

/// Arguments of `relief horizon`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `relief horizon`.
pub fn run(_args: Args) -> CliResult {
    Err(CliError::failed("relief horizon is not built yet"))
}
