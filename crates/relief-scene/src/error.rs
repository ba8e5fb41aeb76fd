//! Errors of scene loading, planning and baking.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::bake::BakeError;
use crate::plan::Product;

/// A cause from another crate (an image decoder, the file system, a glTF reader), kept whole so
/// that a caller can print or inspect the chain.
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Why a scene could not be loaded, planned or baked. Every variant that comes from the scene
/// file names it, with the 1-based line and column of the offending text.
///
/// A variant with a cause keeps it as its [`source`](std::error::Error::source) and does not
/// repeat its text: print the chain (`relief` does) to see both.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file could not be read.
    #[error("{}: cannot read the scene", path.display())]
    Read {
        /// The scene file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key or a value of the wrong type.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Syntax {
        /// The scene file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What is wrong (the TOML parser's words).
        message: String,
    },
    /// A value that parses but makes no sense, or a combination relief cannot show.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Invalid {
        /// The scene file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A file the scene names does not exist.
    #[error("{}:{line}:{column}: {key} names {}, which does not exist", path.display(), file.display())]
    MissingFile {
        /// The scene file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// The key that names the file.
        key: String,
        /// The missing file, resolved against the scene's folder.
        file: PathBuf,
    },
    /// A combination that cannot be shown, found outside a scene file (a command-line override).
    #[error("{message}")]
    Conflict {
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A file the scene names exists but cannot be used (an unreadable glTF, a broken image).
    #[error("{}", file.display())]
    BadFile {
        /// The file.
        file: PathBuf,
        /// The cause.
        #[source]
        source: Cause,
    },
    /// A glTF file the scene names cannot be used.
    #[error(transparent)]
    Gltf(#[from] relief_io::gltf::GltfError),
    /// The bake cache could not be written.
    #[error("bake cache {}", path.display())]
    Cache {
        /// The cache file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: Cause,
    },
    /// A baking stage failed.
    #[error("baking the {product}")]
    Bake {
        /// What was being baked.
        product: Product,
        /// The cause.
        #[source]
        source: BakeError,
    },
    /// Exported maps could not be written.
    #[error("{}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: Cause,
    },
}

/// An error and its causes as one line, `error: cause: cause's cause`, each text once: a cause
/// whose text the line already holds (a message that quotes its own source) is not repeated.
#[must_use]
pub fn error_chain(error: &(dyn std::error::Error + 'static)) -> String {
    let mut line = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !text.is_empty() && !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line
}

/// 1-based line and column (in characters) of byte `offset` in `source`.
#[must_use]
pub fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    // Step back to a char boundary so slicing cannot panic on a span inside a character.
    let mut at = offset;
    while !source.is_char_boundary(at) {
        at -= 1;
    }
    let before = &source[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Where in the scene file a value was written; turns spans into errors.
#[derive(Debug, Clone)]
pub(crate) struct Source<'a> {
    pub path: &'a Path,
    pub text: &'a str,
}

impl Source<'_> {
    pub fn invalid(&self, span: &Range<usize>, message: impl Into<String>) -> SceneError {
        let (line, column) = line_column(self.text, span.start);
        SceneError::Invalid { path: self.path.to_path_buf(), line, column, message: message.into() }
    }

    pub fn missing(&self, span: &Range<usize>, key: &str, file: PathBuf) -> SceneError {
        let (line, column) = line_column(self.text, span.start);
        SceneError::MissingFile { path: self.path.to_path_buf(), line, column, key: key.into(), file }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_chain_prints_each_cause_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = SceneError::Read { path: "a.toml".into(), source: io };
        assert_eq!(error_chain(&e), "a.toml: cannot read the scene: no such file");
        // A message that already quotes its cause does not get it twice.
        #[derive(Debug, thiserror::Error)]
        #[error("outer: {0}")]
        struct Quoting(#[source] std::io::Error);
        let q = Quoting(std::io::Error::other("inner"));
        assert_eq!(error_chain(&q), "outer: inner");
    }

    #[test]
    fn line_and_column_count_characters() {
        let s = "a = 1\nbé = 2\n";
        assert_eq!(line_column(s, 0), (1, 1));
        assert_eq!(line_column(s, 6), (2, 1));
        // 'é' is two bytes (7 and 8); the '=' at byte 10 is the fourth character.
        assert_eq!(line_column(s, 10), (2, 4));
        assert_eq!(line_column(s, 9), (2, 3));
        assert_eq!(line_column(s, 8), (2, 2)); // inside 'é': its start
        assert_eq!(line_column(s, 999), (3, 1));
    }
}
