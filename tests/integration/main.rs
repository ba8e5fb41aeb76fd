//! relief's cross-crate integration tests, one binary (as ripgrep does) for fast linking.

// The layering invariants of ARCHITECTURE.md, checked from `cargo metadata`.
mod architecture;

// The parallax stage: its bench, tests and place in the program.
mod parallax;

// The bad-input corpus (tests/corpus.rs) through the libraries: typed errors, nothing written.
mod bad_input;

// Heights integrated from a normal map, against the true field: parallax hits and horizons.
mod height_from_normals;
