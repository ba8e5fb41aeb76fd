//! `relief normal`. (Being built: see the issue for this stage.)

use crate::error::{CliError, CliResult};

/// Arguments of `relief normal`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `relief normal`.
pub fn run(_args: Args) -> CliResult {
    Err(CliError::failed("relief normal is not built yet"))
}
