//! One module per subcommand. Each has an `Args` (clap) and a `run`; `args` holds the argument
//! types several share.

pub mod args;
pub mod bake;
pub mod bake_normals;
pub mod cache;
pub mod demo;
pub mod height;
pub mod horizon;
pub mod mesh_horizon;
pub mod model;
pub mod normal;
pub mod parallax;
pub mod plan;
pub mod render;
pub mod render_flags;
pub mod tangents;
pub mod view;
