//! Pipeline variants: which override constants and entry point a draw's features select.

use crate::material::{AlphaMode, Material, Shading};
use crate::technique::Technique;

/// The WGSL source of every pipeline (`shaders/relief.wgsl`, embedded through the crate's
/// `shaders` link so that it survives `cargo package`).
pub const SHADER_SOURCE: &str = include_str!("../shaders/relief.wgsl");

/// What one draw uses. Each distinct set is one specialised pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct FeatureSet {
    /// The parallax technique (or plain normal mapping).
    pub technique: Technique,
    /// An albedo texture is sampled.
    pub albedo_map: bool,
    /// A normal map is sampled.
    pub normal_map: bool,
    /// The normal map's mip variance widens the highlight.
    pub toksvig: bool,
    /// Parallax self-shadowing.
    pub self_shadow: bool,
    /// Horizon-map shadows.
    pub horizon: bool,
    /// The hit's depth is written to the depth buffer.
    pub depth_offset: bool,
    /// Fragments whose hit leaves the UV square are discarded.
    pub silhouette: bool,
    /// Fragments whose alpha is below the material's cutoff are discarded ([`AlphaMode::Mask`]).
    pub alpha_mask: bool,
    /// The colour is blended over what lies behind it ([`AlphaMode::Blend`]).
    pub alpha_blend: bool,
    /// How the surface reflects light.
    pub shading: Shading,
    /// glTF's metallic-roughness map is sampled ([`Shading::Pbr`] only).
    pub metallic_roughness_map: bool,
    /// An occlusion map scales the ambient term.
    pub occlusion_map: bool,
    /// An emissive map multiplies the emission.
    pub emissive_map: bool,
}

impl FeatureSet {
    /// The features a material uses.
    #[must_use]
    pub fn of(m: &Material) -> Self {
        let parallax = m.technique.is_parallax();
        let normal_map = m.technique.uses_normal_map() && m.normal_map.is_some();
        Self {
            technique: m.technique,
            albedo_map: m.albedo_map.is_some(),
            normal_map,
            // Toksvig widens the Blinn-Phong lobe; the PBR shading has none to widen.
            toksvig: normal_map && m.toksvig && !m.normal_mips.is_empty() && m.shading == Shading::BlinnPhong,
            self_shadow: parallax && m.parallax.self_shadow,
            horizon: m.horizon_map.is_some(),
            depth_offset: parallax && m.parallax.depth_offset,
            silhouette: parallax && m.parallax.silhouette,
            alpha_mask: matches!(m.alpha_mode, AlphaMode::Mask { .. }),
            alpha_blend: m.alpha_mode == AlphaMode::Blend,
            shading: m.shading,
            metallic_roughness_map: m.shading == Shading::Pbr && m.metallic_roughness_map.is_some(),
            occlusion_map: m.occlusion_map.is_some(),
            emissive_map: m.emissive_map.is_some(),
        }
    }

    /// The override constants of this set, as wgpu's `PipelineCompilationOptions::constants` and
    /// naga's `process_overrides` take them.
    #[must_use]
    pub fn constants(&self) -> Vec<(&'static str, f64)> {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        vec![
            ("TECHNIQUE", f64::from(self.technique.shader_constant())),
            ("HAS_ALBEDO_MAP", b(self.albedo_map)),
            ("HAS_NORMAL_MAP", b(self.normal_map)),
            ("TOKSVIG", b(self.toksvig)),
            ("SELF_SHADOW", b(self.self_shadow)),
            ("HORIZON", b(self.horizon)),
            ("SILHOUETTE", b(self.silhouette)),
            ("ALPHA_MODE", if self.alpha_blend { 2.0 } else { b(self.alpha_mask) }),
            ("SHADING", f64::from(self.shading.shader_constant())),
            ("HAS_METALLIC_ROUGHNESS_MAP", b(self.metallic_roughness_map)),
            ("HAS_OCCLUSION_MAP", b(self.occlusion_map)),
            ("HAS_EMISSIVE_MAP", b(self.emissive_map)),
        ]
    }

    /// A readable name, e.g. `pom+normal+shadow+depth` (`+pbr` and its maps where they apply).
    #[must_use]
    pub fn name(&self) -> String {
        let mut s = self.technique.name().to_string();
        for (on, tag) in [
            (self.albedo_map, "albedo"),
            (self.normal_map, "normalmap"),
            (self.toksvig, "toksvig"),
            (self.self_shadow, "shadow"),
            (self.horizon, "horizon"),
            (self.depth_offset, "depth"),
            (self.silhouette, "silhouette"),
            (self.alpha_mask, "mask"),
            (self.alpha_blend, "blend"),
            (self.shading == Shading::Pbr, "pbr"),
            (self.metallic_roughness_map, "metalrough"),
            (self.occlusion_map, "occlusion"),
            (self.emissive_map, "emissive"),
        ] {
            if on {
                s.push('+');
                s.push_str(tag);
            }
        }
        s
    }

    /// The fragment entry point for a colour pass.
    #[must_use]
    pub fn fragment_entry(&self) -> &'static str {
        if self.depth_offset { "fs_depth" } else { "fs_main" }
    }
}

/// What a pass renders into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Pass {
    /// The shaded colour image.
    Color,
    /// The CPU-twin probe targets.
    Probe,
    /// The tangent frame's probe targets (`fs_frame`).
    Frame,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct PipelineKey {
    pub features: FeatureSet,
    pub pass: Pass,
    /// The mesh has its own vertex colours or second UVs (per vertex), else it reads the one
    /// default element (per instance).
    pub extra_per_vertex: bool,
    /// Back faces are drawn (a double-sided material).
    pub double_sided: bool,
}

/// One pipeline variant: a name, the fragment entry point and the override constants.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// A readable name.
    pub name: String,
    /// The vertex entry point (`vs_main`).
    pub vertex_entry: &'static str,
    /// The fragment entry point (`fs_main`, `fs_depth`, `fs_probe` or `fs_frame`).
    pub fragment_entry: &'static str,
    /// The override constants.
    pub constants: Vec<(&'static str, f64)>,
}

/// The pipeline variants, for offline validation of [`SHADER_SOURCE`] (e.g. with
/// `naga::back::pipeline_constants::process_overrides`), for the colour pass and the two probe
/// passes: every technique with every combination of the switches that apply to it, under both
/// shadings; and the glTF maps' switches (metallic-roughness, occlusion, emissive) and the alpha
/// modes (mask, blend), which only feed the shading's inputs and output after the trace, in
/// every combination on every technique with its own switches off and on, under both shadings
/// (the full product would be 24 times as many variants, minutes of validation, for code paths
/// that do not meet).
#[must_use]
pub fn variants() -> Vec<Variant> {
    let mut out = Vec::new();
    for technique in Technique::ALL {
        let parallax = technique.is_parallax();
        // Bits 0..8: the technique's switches and the shading, in full; bits 8..11: the glTF
        // maps and bits 11..13: the alpha mode (mask, blend), with the technique's switches all
        // off (0) or all on, under both shadings.
        let normal = if technique.uses_normal_map() { 2 } else { 0 };
        let on = 1 | normal | 8 | if parallax { 16 | 32 | 64 } else { 0 };
        // Toksvig (4) applies to Blinn-Phong (bit 7 clear) only.
        let lows = [0, on | if normal != 0 { 4 } else { 0 }, 128, 128 | on];
        let extras = (0u32..8).flat_map(|maps| [0u32, 1, 2].map(move |alpha| maps << 8 | alpha << 11)).filter(|&e| e != 0);
        let all: Vec<u32> = (0u32..256).chain(extras.flat_map(|e| lows.map(|low| low | e))).collect();
        for bits in all {
            let bit = |k: u32| bits & (1 << k) != 0;
            let f = FeatureSet {
                technique,
                albedo_map: bit(0),
                normal_map: bit(1),
                toksvig: bit(2),
                horizon: bit(3),
                self_shadow: bit(4),
                depth_offset: bit(5),
                silhouette: bit(6),
                shading: if bit(7) { Shading::Pbr } else { Shading::BlinnPhong },
                metallic_roughness_map: bit(8),
                occlusion_map: bit(9),
                emissive_map: bit(10),
                alpha_mask: bit(11),
                alpha_blend: bit(12),
            };
            if (f.toksvig && !f.normal_map)
                || (f.metallic_roughness_map && f.shading != Shading::Pbr)
                || (f.toksvig && f.shading == Shading::Pbr)
                || (!parallax && (f.self_shadow || f.depth_offset || f.silhouette))
                || (!technique.uses_normal_map() && f.normal_map)
            {
                continue;
            }
            out.push(Variant {
                name: f.name(),
                vertex_entry: "vs_main",
                fragment_entry: f.fragment_entry(),
                constants: f.constants(),
            });
            if !f.depth_offset {
                for (tag, entry) in [("probe", "fs_probe"), ("frame", "fs_frame")] {
                    out.push(Variant {
                        name: format!("{}+{tag}", f.name()),
                        vertex_entry: "vs_main",
                        fragment_entry: entry,
                        constants: f.constants(),
                    });
                }
            }
        }
    }
    out
}
