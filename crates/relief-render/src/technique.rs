//! The technique kind: how the view ray finds the relief, with the one table that names each
//! technique in scene files and on the command line, gives its shader constant, and its CPU twin
//! in relief-parallax; and the parameters of the parallax family.

/// How a surface is drawn: plain lighting, normal mapping, or a parallax technique (which also
/// normal-maps). The workspace's one technique kind: scene files, the command line and the shader
/// name it through [`Technique::name`] and [`Technique::shader_constant`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum Technique {
    /// Blinn-Phong with the mesh's own normals: a normal map in the material is ignored.
    None,
    /// Normal (bump) mapping, or plain Blinn-Phong when the material has no normal map.
    #[default]
    Normal,
    /// Kaneko's parallax offset mapping: the lecture's full equation with the normal fixed at `+z`
    /// (one height sample, divided by `V.z`).
    Offset,
    /// Welsh's offset limiting: the lecture's practical equation with the normal fixed at `+z`
    /// (no division by `V.z`).
    OffsetLimited,
    /// McGuire's steep parallax mapping (a linear march over equal layers).
    Steep,
    /// Parallax occlusion mapping (linear march and a line intersection).
    Occlusion,
    /// Relief mapping (linear march and a binary search).
    Relief,
    /// Linear march and secant refinement.
    Secant,
    /// Dummer's cone step mapping with exact cones (needs a cone map).
    Cone,
    /// Policarpo's relaxed cone stepping (needs a relaxed cone map).
    RelaxedCone,
    /// Tevs' maximum mipmaps (needs the min-max pyramid).
    MaxMip,
    /// Parallax mapping with slope information (Premecz 2006): the lecture's
    /// `p = o + (n_z h / (n . v)) v` with `n` read from the material's normal map at `o` (`+z`
    /// without one, which is [`Technique::Offset`]).
    Slope,
    /// The lecture's practical `p_xy = n_z h v_xy` with `n` from the normal map at `o`.
    SlopeLimited,
    /// Premecz's iterated form of [`Technique::Slope`]: `refine_steps` plane steps.
    SlopeIterated,
    /// Curved relief mapping (Oliveira & Policarpo 2005): relief mapping against the mesh's
    /// per-vertex quadric, fragments whose ray leaves the relief discarded (silhouettes).
    CurvedRelief,
}

/// One row of the technique table.
struct Row {
    technique: Technique,
    /// The scene file's and the command line's name.
    name: &'static str,
    /// The WGSL constant the `TECHNIQUE` override takes, and its value.
    shader: (&'static str, u32),
}

/// The table: every technique in [`Technique::ALL`]'s order. `None` draws with the normal-mapping
/// shader, its material's normal map left out.
const TABLE: [Row; 15] = [
    Row { technique: Technique::None, name: "none", shader: ("TECHNIQUE_NORMAL", 0) },
    Row { technique: Technique::Normal, name: "normal", shader: ("TECHNIQUE_NORMAL", 0) },
    Row { technique: Technique::Offset, name: "offset", shader: ("TECHNIQUE_OFFSET", 1) },
    Row { technique: Technique::OffsetLimited, name: "offset-limited", shader: ("TECHNIQUE_OFFSET_LIMITED", 2) },
    Row { technique: Technique::Steep, name: "steep", shader: ("TECHNIQUE_STEEP", 3) },
    Row { technique: Technique::Occlusion, name: "pom", shader: ("TECHNIQUE_OCCLUSION", 4) },
    Row { technique: Technique::Relief, name: "relief", shader: ("TECHNIQUE_RELIEF", 5) },
    Row { technique: Technique::Secant, name: "secant", shader: ("TECHNIQUE_SECANT", 6) },
    Row { technique: Technique::Cone, name: "cone", shader: ("TECHNIQUE_CONE", 7) },
    Row { technique: Technique::RelaxedCone, name: "relaxed-cone", shader: ("TECHNIQUE_RELAXED_CONE", 8) },
    Row { technique: Technique::MaxMip, name: "maxmip", shader: ("TECHNIQUE_MAX_MIP", 9) },
    Row { technique: Technique::Slope, name: "slope", shader: ("TECHNIQUE_SLOPE", 10) },
    Row { technique: Technique::SlopeLimited, name: "slope-limited", shader: ("TECHNIQUE_SLOPE_LIMITED", 11) },
    Row { technique: Technique::SlopeIterated, name: "slope-iterated", shader: ("TECHNIQUE_SLOPE_ITERATED", 12) },
    Row { technique: Technique::CurvedRelief, name: "curved-relief", shader: ("TECHNIQUE_CURVED_RELIEF", 13) },
];

impl Technique {
    /// Every technique, in the lecture's order.
    pub const ALL: [Technique; 15] = {
        let mut all = [Technique::None; 15];
        let mut k = 0;
        while k < TABLE.len() {
            all[k] = TABLE[k].technique;
            k += 1;
        }
        all
    };

    fn row(self) -> &'static Row {
        // The table lists the variants in declaration order (a test holds it so).
        &TABLE[self as usize]
    }

    /// The name a scene file and the command line use, e.g. `pom`.
    #[must_use]
    pub fn name(self) -> &'static str {
        self.row().name
    }

    /// The technique of that name ([`Technique::name`]); `None` for a name that is none of them.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Technique> {
        TABLE.iter().find(|r| r.name == name).map(|r| r.technique)
    }

    /// The value of the shader's `TECHNIQUE` override for this technique: the WGSL constant
    /// [`Technique::shader_constant_name`] (`None` shares normal mapping's).
    #[must_use]
    pub fn shader_constant(self) -> u32 {
        self.row().shader.1
    }

    /// The name of the WGSL constant (`const TECHNIQUE_...` in `shaders/relief.wgsl`) whose value is
    /// [`Technique::shader_constant`].
    #[must_use]
    pub fn shader_constant_name(self) -> &'static str {
        self.row().shader.0
    }

    /// Whether lighting reads the material's normal map (every technique but `None`).
    #[must_use]
    pub fn uses_normal_map(self) -> bool {
        self != Technique::None
    }

    /// Whether the technique shifts texture coordinates by the view (and so traces a height
    /// field): everything but `None` and `Normal`.
    #[must_use]
    pub fn is_parallax(self) -> bool {
        !matches!(self, Technique::None | Technique::Normal)
    }

    /// Whether the technique needs a per-vertex tangent frame (anything that reads a tangent-space
    /// map).
    #[must_use]
    pub fn is_tangent_space(self) -> bool {
        self != Technique::None
    }

    /// Whether it needs a cone map: the exact one for `Cone`, the relaxed one for `RelaxedCone`.
    #[must_use]
    pub fn needs_cone_map(self) -> bool {
        matches!(self, Technique::Cone | Technique::RelaxedCone)
    }

    /// Whether it needs a min-max pyramid (`MaxMip`).
    #[must_use]
    pub fn needs_min_max(self) -> bool {
        self == Technique::MaxMip
    }

    /// Which of the scene file's step parameters (`steps`, `min_steps`, `max_steps`,
    /// `refine_steps`) the technique reads.
    #[must_use]
    pub fn params(self) -> &'static [&'static str] {
        match self {
            Technique::None | Technique::Normal | Technique::Offset | Technique::OffsetLimited | Technique::Slope | Technique::SlopeLimited => &[],
            Technique::SlopeIterated => &["refine_steps"],
            Technique::Steep | Technique::Cone | Technique::MaxMip => &["steps"],
            Technique::Occlusion => &["min_steps", "max_steps"],
            Technique::Relief | Technique::Secant | Technique::CurvedRelief => &["min_steps", "max_steps", "refine_steps"],
            Technique::RelaxedCone => &["steps", "refine_steps"],
        }
    }

    /// The CPU twin of what the shader runs for this technique with `p`: relief-parallax's
    /// technique with the same step counts; `None` for the techniques that trace nothing.
    #[must_use]
    pub fn cpu(self, p: &ParallaxParams) -> Option<relief_parallax::Technique> {
        Some(match self {
            Technique::None | Technique::Normal => return None,
            Technique::Offset => relief_parallax::Technique::Offset,
            Technique::OffsetLimited => relief_parallax::Technique::OffsetLimited,
            Technique::Steep => relief_parallax::Technique::Steep { layers: p.max_steps },
            Technique::Occlusion => relief_parallax::Technique::Occlusion { min_layers: p.min_steps, max_layers: p.max_steps },
            Technique::Relief => relief_parallax::Technique::Relief { min_layers: p.min_steps, max_layers: p.max_steps, binary_steps: p.refine_steps },
            Technique::Secant => relief_parallax::Technique::Secant { min_layers: p.min_steps, max_layers: p.max_steps, secant_steps: p.refine_steps },
            Technique::Cone => relief_parallax::Technique::Cone { max_steps: p.budget },
            Technique::RelaxedCone => relief_parallax::Technique::RelaxedCone { cone_steps: p.max_steps, binary_steps: p.refine_steps },
            Technique::MaxMip => relief_parallax::Technique::MaxMip { max_steps: p.budget },
            Technique::Slope => relief_parallax::Technique::Slope,
            Technique::SlopeLimited => relief_parallax::Technique::SlopeLimited,
            Technique::SlopeIterated => relief_parallax::Technique::SlopeIterated { steps: p.refine_steps },
            Technique::CurvedRelief => relief_parallax::Technique::CurvedRelief {
                min_layers: p.min_steps,
                max_layers: p.max_steps,
                binary_steps: p.refine_steps,
            },
        })
    }
}

impl std::fmt::Display for Technique {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Step counts and switches of the parallax family, in relief-parallax's terms:
///
/// | technique | uses |
/// |---|---|
/// | steep | `max_steps` layers |
/// | occlusion, relief, secant | `min_steps..=max_steps` layers by view angle, `refine_steps` bisections / secant steps |
/// | relaxed cone | `max_steps` cone steps, `refine_steps` bisections |
/// | slope iterated | `refine_steps` plane steps |
/// | cone, maximum mipmap | `budget` iterations |
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallaxParams {
    /// Layers of the linear march when looking straight down.
    pub min_steps: u32,
    /// Layers of the linear march at grazing angles (steep: always; relaxed cone: cone steps).
    pub max_steps: u32,
    /// Binary-search or secant iterations after the march; the plane steps of slope-iterated.
    pub refine_steps: u32,
    /// Iteration budget of cone stepping and maximum-mipmap tracing.
    pub budget: u32,
    /// Self-shadowing: march from the hit towards each light.
    pub self_shadow: bool,
    /// Layers of the shadow march with the light overhead.
    pub shadow_min_steps: u32,
    /// Layers of the shadow march with the light at the horizon.
    pub shadow_max_steps: u32,
    /// Gain on the deepest blocker: higher is harder and darker.
    pub shadow_hardness: f32,
    /// Write the depth of the hit to the depth buffer.
    pub depth_offset: bool,
    /// Discard fragments whose hit leaves the unit UV square (for materials that do not tile).
    pub silhouette: bool,
    /// Fade the parallax shift out with the distance to the eye (world units): full nearer than
    /// `start`, none (and no samples) beyond `end` (relief-parallax's `Options::fade`).
    pub fade: Option<relief_parallax::Fade>,
    /// Halve the layer count per mip level of the height map at the pixel, chosen before the
    /// march (relief-parallax's `Options::mip_steps`).
    pub mip_steps: bool,
}

impl Default for ParallaxParams {
    fn default() -> Self {
        Self {
            min_steps: 8,
            max_steps: 32,
            refine_steps: 6,
            budget: 256,
            self_shadow: false,
            shadow_min_steps: 8,
            shadow_max_steps: 32,
            shadow_hardness: 8.0,
            depth_offset: false,
            silhouette: false,
            fade: None,
            mip_steps: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::{ParallaxParams, TABLE, Technique};

    /// The shader's `const TECHNIQUE_*: u32` values.
    fn shader_constants() -> BTreeMap<String, u32> {
        let module = naga::front::wgsl::parse_str(crate::SHADER_SOURCE).expect("the shader parses");
        module
            .constants
            .iter()
            .filter_map(|(_, c)| {
                let name = c.name.clone()?;
                let naga::Expression::Literal(naga::Literal::U32(v)) = module.global_expressions[c.init] else { return None };
                name.starts_with("TECHNIQUE_").then_some((name, v))
            })
            .collect()
    }

    #[test]
    fn the_table_covers_every_variant_in_order() {
        for (k, row) in TABLE.iter().enumerate() {
            assert_eq!(row.technique as usize, k, "row {k} is {:?}", row.technique);
            assert_eq!(Technique::ALL[k], row.technique);
        }
        // A new variant does not compile here until it is listed: the reminder that the table
        // needs its row.
        for t in Technique::ALL {
            match t {
                Technique::None
                | Technique::Normal
                | Technique::Offset
                | Technique::OffsetLimited
                | Technique::Steep
                | Technique::Occlusion
                | Technique::Relief
                | Technique::Secant
                | Technique::Cone
                | Technique::RelaxedCone
                | Technique::MaxMip
                | Technique::Slope
                | Technique::SlopeLimited
                | Technique::SlopeIterated
                | Technique::CurvedRelief => {}
            }
        }
    }

    #[test]
    fn names_round_trip_and_are_distinct() {
        for t in Technique::ALL {
            assert_eq!(Technique::from_name(t.name()), Some(t), "{t:?}");
            assert_eq!(t.to_string(), t.name());
        }
        let names: std::collections::BTreeSet<_> = Technique::ALL.iter().map(|t| t.name()).collect();
        assert_eq!(names.len(), Technique::ALL.len());
        assert_eq!(Technique::from_name("maximum-mipmap"), None);
        assert_eq!(Technique::from_name("POM"), None);
    }

    #[test]
    fn shader_constants_are_the_wgsl_ones_and_distinct() {
        let wgsl = shader_constants();
        assert!(wgsl.len() >= 10, "{wgsl:?}");
        for t in Technique::ALL {
            assert_eq!(wgsl.get(t.shader_constant_name()), Some(&t.shader_constant()), "{t:?}");
        }
        // Every constant the shader declares belongs to a technique.
        for name in wgsl.keys() {
            assert!(Technique::ALL.iter().any(|t| t.shader_constant_name() == name), "{name} is no technique's");
        }
        // Distinct, but for `None`, which draws with normal mapping's shader.
        let mut values: Vec<u32> = Technique::ALL.iter().filter(|t| **t != Technique::None).map(|t| t.shader_constant()).collect();
        values.sort_unstable();
        values.dedup();
        assert_eq!(values.len(), Technique::ALL.len() - 1);
        assert_eq!(Technique::None.shader_constant(), Technique::Normal.shader_constant());
    }

    #[test]
    fn every_parallax_technique_has_a_cpu_twin() {
        let p = ParallaxParams { min_steps: 3, max_steps: 17, refine_steps: 5, budget: 99, ..ParallaxParams::default() };
        for t in Technique::ALL {
            let cpu = t.cpu(&p);
            assert_eq!(cpu.is_some(), t.is_parallax(), "{t:?}");
            if let Some(c) = cpu {
                // The same technique of relief-parallax, not just any.
                let same = match (t, c) {
                    (Technique::Offset, relief_parallax::Technique::Offset)
                    | (Technique::OffsetLimited, relief_parallax::Technique::OffsetLimited) => true,
                    (Technique::Steep, relief_parallax::Technique::Steep { layers }) => layers == 17,
                    (Technique::Occlusion, relief_parallax::Technique::Occlusion { min_layers, max_layers }) => (min_layers, max_layers) == (3, 17),
                    (Technique::Relief, relief_parallax::Technique::Relief { min_layers, max_layers, binary_steps }) => (min_layers, max_layers, binary_steps) == (3, 17, 5),
                    (Technique::Secant, relief_parallax::Technique::Secant { min_layers, max_layers, secant_steps }) => (min_layers, max_layers, secant_steps) == (3, 17, 5),
                    (Technique::Cone, relief_parallax::Technique::Cone { max_steps }) | (Technique::MaxMip, relief_parallax::Technique::MaxMip { max_steps }) => max_steps == 99,
                    (Technique::RelaxedCone, relief_parallax::Technique::RelaxedCone { cone_steps, binary_steps }) => (cone_steps, binary_steps) == (17, 5),
                    (Technique::Slope, relief_parallax::Technique::Slope) | (Technique::SlopeLimited, relief_parallax::Technique::SlopeLimited) => true,
                    (Technique::SlopeIterated, relief_parallax::Technique::SlopeIterated { steps }) => steps == 5,
                    (Technique::CurvedRelief, relief_parallax::Technique::CurvedRelief { min_layers, max_layers, binary_steps }) => {
                        (min_layers, max_layers, binary_steps) == (3, 17, 5)
                    }
                    _ => false,
                };
                assert!(same, "{t:?} -> {c:?}");
            }
        }
    }

    #[test]
    fn the_predicates_keep_the_scene_files_meaning() {
        use Technique as T;
        let set = |f: fn(T) -> bool| T::ALL.into_iter().filter(|t| f(*t)).collect::<Vec<_>>();
        assert_eq!(set(T::uses_normal_map), T::ALL[1..]);
        assert_eq!(set(T::is_tangent_space), T::ALL[1..]);
        assert_eq!(set(T::is_parallax), T::ALL[2..]);
        assert_eq!(set(T::needs_cone_map), [T::Cone, T::RelaxedCone]);
        assert_eq!(set(T::needs_min_max), [T::MaxMip]);
        assert_eq!(T::RelaxedCone.params(), ["steps", "refine_steps"]);
        assert!(T::Offset.params().is_empty());
    }
}
