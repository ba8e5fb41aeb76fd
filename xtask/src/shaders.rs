//! naga validation of every WGSL file under `shaders/`, with readable errors.

use std::path::{Path, PathBuf};

fn wgsl_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            wgsl_files(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "wgsl") {
            out.push(path);
        }
    }
    Ok(())
}

/// Parses and validates each file on its own. Returns how many were checked.
pub fn validate_all(root: &Path) -> Result<usize, String> {
    let mut files = Vec::new();
    wgsl_files(&root.join("shaders"), &mut files).map_err(|e| format!("reading shaders/: {e}"))?;
    files.sort();
    let mut errors = Vec::new();
    for path in &files {
        let src = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        if let Err(e) = validate(&src, path) {
            errors.push(e);
        }
    }
    if errors.is_empty() { Ok(files.len()) } else { Err(errors.join("\n")) }
}

/// Parses and validates one WGSL source.
pub fn validate(src: &str, path: &Path) -> Result<naga::valid::ModuleInfo, String> {
    let name = path.display().to_string();
    let module = naga::front::wgsl::parse_str(src).map_err(|e| e.emit_to_string_with_path(src, &name))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .map_err(|e| e.emit_to_string_with_path(src, &name))
}
