//! `relief`: the command-line program. Thin glue over the library crates: every subcommand parses
//! its arguments, calls one stage, and reports one line.
//!
//! Exit status: 0 on success, 1 when an input is bad or a stage fails (one line naming the file and
//! the cause, nothing written), 2 for usage errors.

mod cmd;
mod error;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Make flat surfaces look rough: bake normal, parallax and horizon maps, generate tangents.
#[derive(Debug, Parser)]
#[command(name = "relief", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Turn a height (or depth) map into a normal map.
    Normal(cmd::normal::Args),
    /// Turn a normal map back into a height map (integrate its slopes).
    Height(cmd::height::Args),
    /// Add MikkTSpace tangents to a glTF or GLB file.
    Tangents(cmd::tangents::Args),
    /// Trace every texel of a height map with one parallax technique and score it against the exact hit.
    Parallax(cmd::parallax::Args),
    /// Bake horizon maps (self-shadowing) from a height map.
    Horizon(cmd::horizon::Args),
    /// Print what rendering a scene would bake (and what is cached) and which pipeline variants it needs.
    Plan(cmd::plan::Args),
    /// Bake a high-poly model's normals into a low-poly model's UV layout and MikkTSpace frame.
    BakeNormals(cmd::bake_normals::Args),
    /// Bake exactly the maps a technique needs, as PNG/EXR with a JSON manifest, for engines.
    Bake(cmd::bake::Args),
    /// Render a scene to a PNG: plan it, bake what the cache lacks, draw it on the GPU.
    Render(cmd::render::Args),
    /// Render the lecture's story with no input files, plus a labelled contact sheet (into relief-demo/ by default).
    Demo(cmd::demo::Args),
    /// Show the bake cache's size and limit, trim it to a size, or clear it.
    Cache(cmd::cache::Args),
    /// Open a scene in a window: orbit, move the light, switch techniques live, see the frame time.
    View(cmd::view::Args),
}

fn main() -> ExitCode {
    // A panic is a bug in relief, but the user still gets one line, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        eprintln!("relief: internal error (please report): {msg}");
    }));
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Normal(args) => cmd::normal::run(args),
        Command::Height(args) => cmd::height::run(args),
        Command::Tangents(args) => cmd::tangents::run(args),
        Command::Parallax(args) => cmd::parallax::run(args),
        Command::Horizon(args) => cmd::horizon::run(args),
        Command::Plan(args) => cmd::plan::run(args),
        Command::Bake(args) => cmd::bake::run(args),
        Command::BakeNormals(args) => cmd::bake_normals::run(args),
        Command::Render(args) => cmd::render::run(args),
        Command::Demo(args) => cmd::demo::run(args),
        Command::Cache(args) => cmd::cache::run(args),
        Command::View(args) => cmd::view::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("relief: {e}");
            ExitCode::from(e.code())
        }
    }
}
