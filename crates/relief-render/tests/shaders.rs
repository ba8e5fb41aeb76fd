//! Every pipeline variant of the embedded WGSL, specialised with naga exactly as wgpu does and
//! validated; every WGSL function's CPU twin named and listed. Needs no GPU.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::twin::PAIRS;
use naga::valid::{Capabilities, ValidationFlags, Validator};

#[test]
fn every_pipeline_variant_validates() {
    let src = relief_render::SHADER_SOURCE;
    let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    let info = Validator::new(ValidationFlags::all(), Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    let variants = relief_render::variants();
    assert!(variants.len() > 100, "expected the full cross product, got {}", variants.len());
    let mut names = std::collections::HashSet::new();
    for v in &variants {
        assert!(names.insert(v.name.clone()), "variant {} listed twice", v.name);
        let mut constants = naga::back::PipelineConstants::default();
        for (k, x) in &v.constants {
            constants.insert((*k).to_string(), *x);
        }
        for (stage, entry) in [(naga::ShaderStage::Vertex, v.vertex_entry), (naga::ShaderStage::Fragment, v.fragment_entry)] {
            naga::back::pipeline_constants::process_overrides(&module, &info, Some((stage, entry)), &constants)
                .unwrap_or_else(|e| panic!("variant {} ({entry}): {e}", v.name));
        }
    }
}

#[test]
fn every_override_is_set_by_every_variant() {
    // A variant that left an override at its default would silently share code with another.
    let src = relief_render::SHADER_SOURCE;
    let module = naga::front::wgsl::parse_str(src).unwrap();
    let declared: std::collections::BTreeSet<String> =
        module.overrides.iter().filter_map(|(_, o)| o.name.clone()).collect();
    for v in relief_render::variants() {
        let set: std::collections::BTreeSet<String> = v.constants.iter().map(|(k, _)| (*k).to_string()).collect();
        assert_eq!(set, declared, "variant {}", v.name);
    }
}

#[test]
fn the_shader_is_the_top_level_file() {
    // The crate embeds shaders/ through its `shaders` link; make sure it is the same text.
    let top = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders/relief.wgsl");
    if let Ok(text) = std::fs::read_to_string(&top) {
        assert_eq!(text, relief_render::SHADER_SOURCE);
    }
}

/// The WGSL functions with no CPU twin, and why.
const NO_TWIN: &[(&str, &str)] = &[
    ("safe_normalize", "plumbing: a zero-length guard; every twin is handed unit vectors"),
    ("vs_main", "entry point: the interpolated UV and tangent frame, held to the camera's own ray by the twin test's plumbing check"),
    ("rem_e", "plumbing: Rust's i64::rem_euclid, which the twins call"),
    ("height_lod", "plumbing: the pixel's mip level from dpdx/dpdy, which a twin takes as Fragment::lod"),
    ("fs_main", "entry point: shade's colour, held by the shaded-image comparison"),
    ("fs_depth", "entry point: shade's colour and the hit's depth (the golden images)"),
    ("fs_probe", "entry point: writes shade's answers as bits for the twin tests"),
    ("fs_frame", "entry point: writes the pixel frame's inputs and synced normal as bits for the frame twin test"),
    ("unit", "plumbing: a normalisation that cannot overflow, inside pixel_frame's and synced_normal's twins"),
    ("curved_uv", "plumbing: the `at` closure of trace_curved's twin, relief_parallax::curved::curved"),
    ("curved_gap", "plumbing: the `gap` closure of trace_curved's twin, relief_parallax::curved::curved"),
];

/// Every `fn` of the shader with the twins named in the comment lines right above it (between
/// it and the previous code line, attributes such as `@fragment` included).
fn shader_functions() -> BTreeMap<String, Vec<String>> {
    let lines: Vec<&str> = relief_render::SHADER_SOURCE.lines().collect();
    let mut out = BTreeMap::new();
    for (k, line) in lines.iter().enumerate() {
        let Some(rest) = line.strip_prefix("fn ") else { continue };
        let name: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        let mut twins = Vec::new();
        for above in lines[..k].iter().rev().map(|l| l.trim()) {
            if let Some(path) = above.strip_prefix("// twin:") {
                twins.push(path.trim().to_string());
            } else if !(above.starts_with("//") || above.starts_with('@')) {
                break;
            }
        }
        assert!(out.insert(name.clone(), twins).is_none(), "fn {name} twice");
    }
    out
}

/// Whether the CPU twin `path` (`crate::module::Type::function`) is defined where it says, in the
/// workspace's sources.
fn cpu_item_exists(path: &str) -> Result<(), String> {
    let mut segments = path.split("::");
    let krate = segments.next().unwrap_or_default();
    let mut dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(krate.replace('_', "-")).join("src");
    let mut file = dir.join("lib.rs");
    let rest: Vec<&str> = segments.collect();
    let mut items = &rest[..];
    while let [module, tail @ ..] = items {
        let (flat, nested) = (dir.join(format!("{module}.rs")), dir.join(module).join("mod.rs"));
        let found = if flat.is_file() { flat } else if nested.is_file() { nested } else { break };
        dir = dir.join(module);
        file = found;
        items = tail;
    }
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let word = |line: &str, w: &str| {
        line.match_indices(w).any(|(at, _)| {
            let before = line[..at].chars().next_back().is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
            let after = line[at + w.len()..].chars().next().is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
            before && after
        })
    };
    let has_fn = |f: &str| text.lines().any(|l| l.contains(&format!("fn {f}(")) || l.contains(&format!("fn {f}<")));
    match items {
        [function] if has_fn(function) => Ok(()),
        [ty, function] => {
            let declared = text.lines().any(|l| word(l, &format!("struct {ty}")) || word(l, &format!("enum {ty}")));
            let implemented = text.lines().any(|l| l.trim_start().starts_with("impl") && word(l, ty));
            if declared && implemented && has_fn(function) {
                Ok(())
            } else {
                Err(format!("no {ty} with fn {function} in {}", file.display()))
            }
        }
        _ => Err(format!("`{path}` is not crate::module::[Type::]function defined in {}", file.display())),
    }
}

#[test]
fn every_wgsl_function_names_its_cpu_twin_or_why_it_has_none() {
    let functions = shader_functions();
    assert!(functions.len() > 40, "found {} functions", functions.len());
    let no_twin: BTreeMap<&str, &str> = NO_TWIN.iter().copied().collect();
    for (name, twins) in &functions {
        match (twins.as_slice(), no_twin.get(name.as_str())) {
            ([], None) => panic!("fn {name} names no CPU twin (`// twin: <path>` above it) and is not in NO_TWIN"),
            ([_, ..], Some(why)) => panic!("fn {name} names a twin but NO_TWIN says it has none ({why})"),
            ([_, _, ..], None) => panic!("fn {name} names {} twins: {twins:?}", twins.len()),
            ([twin], None) => assert!(
                PAIRS.iter().any(|p| p.wgsl == name && p.cpu == twin),
                "fn {name} names twin {twin}, which is not among the twin tests' pairs (tests/common/twin.rs)"
            ),
            ([], Some(_)) => {}
        }
    }
    for (name, _) in NO_TWIN {
        assert!(functions.contains_key(*name), "NO_TWIN lists {name}, which the shader does not define");
    }
    for p in PAIRS {
        assert_eq!(functions.get(p.wgsl), Some(&vec![p.cpu.to_string()]), "the pair {} ~ {} is not named in the shader", p.wgsl, p.cpu);
        cpu_item_exists(p.cpu).unwrap_or_else(|e| panic!("{} ~ {}: {e}", p.wgsl, p.cpu));
    }
}

#[test]
fn the_twin_path_check_can_fail() {
    assert!(cpu_item_exists("relief_parallax::cells::solve_cell").is_ok());
    assert!(cpu_item_exists("relief_parallax::cells::no_such_function").is_err());
    assert!(cpu_item_exists("relief_parallax::cone::NoSuchMap::trace").is_err());
    assert!(cpu_item_exists("relief_horizon::HorizonMap::sample_bilinear").is_ok());
}
