//! Argument types more than one subcommand takes.

use relief_field::Edge;

/// `--edge`: the rule for reads past the border.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EdgeArg {
    /// The border repeats outward (`GL_CLAMP_TO_EDGE`).
    Clamp,
    /// The map tiles (`GL_REPEAT`).
    Wrap,
    /// The map tiles mirrored (`GL_MIRRORED_REPEAT`).
    Mirror,
}

impl From<EdgeArg> for Edge {
    fn from(e: EdgeArg) -> Self {
        match e {
            EdgeArg::Clamp => Edge::Clamp,
            EdgeArg::Wrap => Edge::Wrap,
            EdgeArg::Mirror => Edge::Mirror,
        }
    }
}
