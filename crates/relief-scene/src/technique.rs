//! The technique a scene is drawn with.

/// How a surface is drawn: plain lighting, normal mapping, or a parallax technique (which also
/// normal-maps).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Technique {
    /// Blinn-Phong with the mesh's own normals: no map at all.
    None,
    /// Normal (bump) mapping.
    Normal,
    /// Offset mapping, the lecture's full equation.
    Offset,
    /// Offset limiting, the lecture's practical equation.
    OffsetLimited,
    /// Steep parallax mapping: equal layers.
    Steep,
    /// Parallax occlusion mapping.
    Pom,
    /// Relief mapping: linear then binary search.
    Relief,
    /// Linear search then secant refinement.
    Secant,
    /// Cone step mapping.
    Cone,
    /// Relaxed cone step mapping.
    RelaxedCone,
    /// Maximum-mipmap (min-max pyramid) tracing.
    MaxMip,
}

impl Technique {
    /// Every technique, in the lecture's order.
    pub const ALL: [Technique; 11] = [
        Technique::None,
        Technique::Normal,
        Technique::Offset,
        Technique::OffsetLimited,
        Technique::Steep,
        Technique::Pom,
        Technique::Relief,
        Technique::Secant,
        Technique::Cone,
        Technique::RelaxedCone,
        Technique::MaxMip,
    ];

    /// The name a scene file and the command line use.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Technique::None => "none",
            Technique::Normal => "normal",
            Technique::Offset => "offset",
            Technique::OffsetLimited => "offset-limited",
            Technique::Steep => "steep",
            Technique::Pom => "pom",
            Technique::Relief => "relief",
            Technique::Secant => "secant",
            Technique::Cone => "cone",
            Technique::RelaxedCone => "relaxed-cone",
            Technique::MaxMip => "maxmip",
        }
    }

    /// The technique of that name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Technique> {
        Technique::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Whether lighting uses a normal map (every technique but `none`).
    #[must_use]
    pub fn uses_normal_map(self) -> bool {
        self != Technique::None
    }

    /// Whether the technique shifts texture coordinates by the view (and so traces a height map).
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

    /// Whether it needs a cone map.
    #[must_use]
    pub fn needs_cone_map(self) -> bool {
        matches!(self, Technique::Cone | Technique::RelaxedCone)
    }

    /// Whether it needs a min-max pyramid.
    #[must_use]
    pub fn needs_min_max(self) -> bool {
        self == Technique::MaxMip
    }

    /// Which of [`TechniqueParams`]' fields the technique reads.
    #[must_use]
    pub fn params(self) -> &'static [&'static str] {
        match self {
            Technique::None | Technique::Normal | Technique::Offset | Technique::OffsetLimited => &[],
            Technique::Steep | Technique::Cone | Technique::MaxMip => &["steps"],
            Technique::Pom => &["min_steps", "max_steps"],
            Technique::Relief | Technique::Secant => &["min_steps", "max_steps", "refine_steps"],
            Technique::RelaxedCone => &["steps", "refine_steps"],
        }
    }
}

impl std::fmt::Display for Technique {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
