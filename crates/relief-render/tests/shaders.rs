//! Every pipeline variant of the embedded WGSL, specialised with naga exactly as wgpu does and
//! validated. Needs no GPU.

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
