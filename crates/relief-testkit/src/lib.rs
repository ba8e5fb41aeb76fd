//! What relief's tests, benchmarks and trade study share, written once: FLIP image comparison
//! ([`Flip`]), the height-coloured albedo ([`height_colors`]), the model tests' glTF assets
//! ([`gltf`], feature `gltf`) and the switch that makes a skipped
//! GPU or display test a failure ([`skip`], [`REQUIRE_GPU`]). Not published.
//!
//! The renderer's and the viewer's tests skip, with a printed line, on a machine with no graphics
//! adapter or no Xvfb, so that a developer without them can still run the suite. CI must not be
//! able to pass that way (a broken Mesa install would turn the GPU half of the suite green), so
//! `.ci/run` sets `RELIEF_REQUIRE_GPU=1`, and every such skip goes through [`skip`], which then
//! fails with the same message.
//!
//! The `images` feature (on by default) holds the image helpers; without it the crate is the skip
//! switch alone and depends on nothing, which is how xtask takes it.
#![deny(missing_docs)]

#[cfg(feature = "images")]
mod images;

#[cfg(feature = "images")]
pub use images::{Flip, SizeMismatch, height_color, height_colors, renderer};

/// The glTF assets the model tests build (feature `gltf`).
#[cfg(feature = "gltf")]
pub mod gltf;

/// The environment variable that, set to `1`, turns every skip for a missing GPU adapter or Xvfb
/// into a failure. `.ci/run` sets it.
pub const REQUIRE_GPU: &str = "RELIEF_REQUIRE_GPU";

/// Whether [`REQUIRE_GPU`] is `1` in this process's environment.
#[must_use]
pub fn gpu_required() -> bool {
    std::env::var_os(REQUIRE_GPU).is_some_and(|v| v == "1")
}

/// Skips a test for want of a GPU adapter or a display: prints `message` to stderr and returns,
/// so the caller returns too. Under `RELIEF_REQUIRE_GPU=1` it panics with the same message
/// instead, failing the test.
///
/// # Panics
/// When [`gpu_required`].
#[track_caller]
pub fn skip(message: &str) {
    if gpu_required() {
        panic!("{message} [{REQUIRE_GPU}=1: a skip is a failure]");
    }
    eprintln!("{message}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skip_fails_only_when_required() {
        // One test reads and writes the variable, so no other test in this binary races it.
        let before = std::env::var_os(REQUIRE_GPU);
        // SAFETY: no other thread of this test binary reads or writes the environment.
        unsafe { std::env::set_var(REQUIRE_GPU, "0") };
        assert!(!gpu_required());
        skip("SKIPPED skip_fails_only_when_required: a printed line");
        unsafe { std::env::set_var(REQUIRE_GPU, "1") };
        assert!(gpu_required());
        let failed = std::panic::catch_unwind(|| skip("SKIPPED no adapter")).expect_err("a failure under =1");
        let text = failed.downcast_ref::<String>().expect("a formatted message");
        assert!(text.starts_with("SKIPPED no adapter ") && text.contains("RELIEF_REQUIRE_GPU=1"), "{text}");
        match before {
            Some(v) => unsafe { std::env::set_var(REQUIRE_GPU, v) },
            None => unsafe { std::env::remove_var(REQUIRE_GPU) },
        }
    }
}
