//! Materials: colours, baked maps and the parallax technique with its parameters.

use glam::{Vec2, Vec3};
use relief_field::{Edge, Surface};

use crate::RenderError;
use crate::technique::{ParallaxParams, Technique};

fn check_size(what: &'static str, width: u32, height: u32, len: usize) -> Result<(), RenderError> {
    if width == 0 || height == 0 {
        return Err(RenderError::invalid(what, format!("size {width}x{height} has no texels")));
    }
    let n = u64::from(width) * u64::from(height);
    if n != len as u64 {
        return Err(RenderError::invalid(what, format!("{width}x{height} needs {n} texels, got {len}")));
    }
    Ok(())
}

/// An sRGB colour texture (albedo), row 0 at `v = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorMap {
    width: u32,
    height: u32,
    texels: Vec<[u8; 4]>,
}

impl ColorMap {
    /// Wraps sRGB-encoded RGBA texels, row-major, row 0 at `v = 0` (the bottom of the picture).
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a zero size or a wrong texel count.
    pub fn new(width: u32, height: u32, texels: Vec<[u8; 4]>) -> Result<Self, RenderError> {
        check_size("color map", width, height, texels.len())?;
        Ok(Self { width, height, texels })
    }
    /// `(width, height)`.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    /// The texels.
    #[must_use]
    pub fn texels(&self) -> &[[u8; 4]] {
        &self.texels
    }
}

/// A tangent-space normal map, row 0 at `v = 0`, optionally with its mip chain.
///
/// Level 0 holds unit normals. Further levels (each half the size of the one before, at least 1)
/// hold the *unnormalised average* of the normals they cover, as relief-normal's mip chain does:
/// their shortening is the normal variance that Toksvig's factor turns into a wider highlight.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalMap {
    width: u32,
    height: u32,
    levels: Vec<Vec<Vec3>>,
}

impl NormalMap {
    /// A single-level map of tangent-space normals (`+z` out).
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a zero size, a wrong count or a non-finite normal.
    pub fn new(width: u32, height: u32, normals: Vec<Vec3>) -> Result<Self, RenderError> {
        Self::with_mips(width, height, vec![normals])
    }

    /// A map with its mip chain: `levels[k]` is `max(1, width >> k) x max(1, height >> k)`.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] when a level has the wrong size or holds a non-finite vector.
    pub fn with_mips(width: u32, height: u32, levels: Vec<Vec<Vec3>>) -> Result<Self, RenderError> {
        if levels.is_empty() {
            return Err(RenderError::invalid("normal map", "no levels"));
        }
        let max_levels = 32 - width.max(height).max(1).leading_zeros();
        if levels.len() as u32 > max_levels {
            return Err(RenderError::invalid("normal map", format!("{} levels, at most {max_levels}", levels.len())));
        }
        for (k, level) in levels.iter().enumerate() {
            let (w, h) = ((width >> k).max(1), (height >> k).max(1));
            check_size("normal map", w, h, level.len())?;
            if let Some(i) = level.iter().position(|n| !n.is_finite()) {
                return Err(RenderError::invalid("normal map", format!("level {k} texel {i} is not finite")));
            }
        }
        Ok(Self { width, height, levels })
    }

    /// Decodes an 8-bit-style RGB encoding (`n = 2 c - 1`, `c` in `[0, 1]`), as stored in
    /// normal-map images, into unit normals. Zero vectors become `+z`.
    ///
    /// # Errors
    /// As [`NormalMap::new`].
    pub fn from_encoded(width: u32, height: u32, rgb: &[[f32; 3]]) -> Result<Self, RenderError> {
        let n = rgb
            .iter()
            .map(|c| (Vec3::from_array(*c) * 2.0 - Vec3::ONE).try_normalize().unwrap_or(Vec3::Z))
            .collect();
        Self::new(width, height, n)
    }

    /// `(width, height)` of level 0.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    /// The levels, finest first.
    #[must_use]
    pub fn levels(&self) -> &[Vec<Vec3>] {
        &self.levels
    }
}

/// An exact cone map for cone step mapping: per *cell entry* of the bilinear surface (the cell
/// layout of relief-parallax: `Wrap` `w x h` entries, `Mirror` `2w x 2h`, `Clamp`
/// `(w + 1) x (h + 1)`) the cone ratio (UV distance per unit height) and the cell's top height.
#[derive(Debug, Clone, PartialEq)]
pub struct ConeMap {
    width: u32,
    height: u32,
    data: Vec<[f32; 2]>,
}

impl ConeMap {
    /// Wraps `(ratio, top)` per entry, row-major, row 0 at `v = 0`.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a zero size, a wrong count, or a negative or non-finite value.
    pub fn new(width: u32, height: u32, data: Vec<[f32; 2]>) -> Result<Self, RenderError> {
        check_size("cone map", width, height, data.len())?;
        if let Some(i) = data.iter().position(|[r, t]| !(r.is_finite() && *r >= 0.0 && t.is_finite())) {
            return Err(RenderError::invalid("cone map", format!("entry {i} is {:?}", data[i])));
        }
        Ok(Self { width, height, data })
    }
    /// `(width, height)` in entries.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    /// `(ratio, top)` per entry.
    #[must_use]
    pub fn data(&self) -> &[[f32; 2]] {
        &self.data
    }
}

/// A relaxed cone map: one cone ratio per texel (apex at the texel centre), as relief-parallax
/// bakes it.
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxedConeMap {
    width: u32,
    height: u32,
    ratios: Vec<f32>,
}

impl RelaxedConeMap {
    /// Wraps per-texel ratios, row-major, row 0 at `v = 0`.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a zero size, a wrong count, or a negative or non-finite ratio.
    pub fn new(width: u32, height: u32, ratios: Vec<f32>) -> Result<Self, RenderError> {
        check_size("relaxed cone map", width, height, ratios.len())?;
        if let Some(i) = ratios.iter().position(|r| !(r.is_finite() && *r >= 0.0)) {
            return Err(RenderError::invalid("relaxed cone map", format!("texel {i} has ratio {}", ratios[i])));
        }
        Ok(Self { width, height, ratios })
    }
    /// `(width, height)`.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    /// The ratios.
    #[must_use]
    pub fn ratios(&self) -> &[f32] {
        &self.ratios
    }
}

/// A min-max pyramid of the height field, as relief-parallax builds it: level 0 holds, per cell
/// entry (the cone map's layout), the (min, max) of the cell's four corners; each level above has
/// `ceil(n / 2)` entries per axis combining its children, up to `1 x 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct MinMaxPyramid {
    levels: Vec<(u32, u32, Vec<Vec2>)>,
}

impl MinMaxPyramid {
    /// Wraps pyramid levels `(width, height, (min, max) per entry)`, finest first; level `k + 1`
    /// is `ceil(w_k / 2) x ceil(h_k / 2)` (at most 16 levels).
    ///
    /// # Errors
    /// [`RenderError::Invalid`] on an inconsistent size or a non-finite value.
    pub fn new(levels: Vec<(u32, u32, Vec<Vec2>)>) -> Result<Self, RenderError> {
        let Some(&(w0, h0, _)) = levels.first() else {
            return Err(RenderError::invalid("min-max pyramid", "no levels"));
        };
        if levels.len() > 16 {
            return Err(RenderError::invalid("min-max pyramid", format!("{} levels, at most 16", levels.len())));
        }
        let (mut ew, mut eh) = (w0, h0);
        for (k, (w, h, texels)) in levels.iter().enumerate() {
            if k > 0 {
                (ew, eh) = (ew.div_ceil(2), eh.div_ceil(2));
            }
            if (*w, *h) != (ew, eh) {
                return Err(RenderError::invalid("min-max pyramid", format!("level {k} is {w}x{h}")));
            }
            check_size("min-max pyramid", *w, *h, texels.len())?;
            if texels.iter().any(|t| !t.is_finite()) {
                return Err(RenderError::invalid("min-max pyramid", format!("level {k} has a non-finite value")));
            }
        }
        Ok(Self { levels })
    }
    /// The levels, finest first.
    #[must_use]
    pub fn levels(&self) -> &[(u32, u32, Vec<Vec2>)] {
        &self.levels
    }
}

/// Horizon maps: per texel and per azimuth the horizon angle's elevation, stored as in
/// relief-horizon (see its docs for the exact quantity and the azimuth order).
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonMaps {
    width: u32,
    height: u32,
    azimuths: u32,
    /// `data[(j * width + i) * azimuths + a]`.
    data: Vec<f32>,
}

impl HorizonMaps {
    /// Wraps `azimuths` values per texel, interleaved, row 0 at `v = 0`.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a zero size or azimuth count, a wrong length, or non-finite data.
    pub fn new(width: u32, height: u32, azimuths: u32, data: Vec<f32>) -> Result<Self, RenderError> {
        if azimuths == 0 || azimuths > 256 {
            return Err(RenderError::invalid("horizon maps", format!("{azimuths} azimuths, need 1..=256")));
        }
        check_size("horizon maps", width, height, data.len() / azimuths as usize)?;
        if data.len() % azimuths as usize != 0 || data.iter().any(|v| !v.is_finite()) {
            return Err(RenderError::invalid("horizon maps", "length or values are wrong"));
        }
        Ok(Self { width, height, azimuths, data })
    }
    /// `(width, height)`.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    /// The number of azimuths.
    #[must_use]
    pub fn azimuths(&self) -> u32 {
        self.azimuths
    }
    /// The data, interleaved per texel.
    #[must_use]
    pub fn data(&self) -> &[f32] {
        &self.data
    }
}

/// Everything a surface looks like: Blinn-Phong colours plus optional baked maps.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Linear albedo colour, multiplied with the albedo map when there is one.
    pub albedo: Vec3,
    /// An sRGB albedo texture.
    pub albedo_map: Option<ColorMap>,
    /// Linear specular colour.
    pub specular: Vec3,
    /// Blinn-Phong specular exponent.
    pub shininess: f32,
    /// Tangent-space normal map (with mips for Toksvig); [`Technique::None`] leaves it out.
    pub normal_map: Option<NormalMap>,
    /// Widen the highlight by the normal map's mip variance (Toksvig) when it has mips.
    pub toksvig: bool,
    /// The height field with its amplitude (UV units) and edge rule, for parallax.
    pub height: Option<Surface>,
    /// The exact cone map, for [`Technique::Cone`].
    pub cone_map: Option<ConeMap>,
    /// The relaxed cone map, for [`Technique::RelaxedCone`].
    pub relaxed_cone_map: Option<RelaxedConeMap>,
    /// The min-max pyramid, for [`Technique::MaxMip`].
    pub min_max_pyramid: Option<MinMaxPyramid>,
    /// Horizon maps, for horizon-mapped self-shadowing.
    pub horizon_maps: Option<HorizonMaps>,
    /// Horizon shadow softness: the half-width of the penumbra band in units of `sin(elevation)`
    /// (relief-horizon's `softness`); 0 is a hard shadow.
    pub horizon_softness: f32,
    /// How the view ray finds the relief.
    pub technique: Technique,
    /// Parameters of the parallax family.
    pub parallax: ParallaxParams,
    /// How UVs outside `[0, 1]` read every map (when there is no height field; otherwise the
    /// surface's own edge rule is used).
    pub edge: Edge,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            albedo: Vec3::splat(0.8),
            albedo_map: None,
            specular: Vec3::splat(0.5),
            shininess: 64.0,
            normal_map: None,
            toksvig: true,
            height: None,
            cone_map: None,
            relaxed_cone_map: None,
            min_max_pyramid: None,
            horizon_maps: None,
            horizon_softness: 0.05,
            technique: Technique::Normal,
            parallax: ParallaxParams::default(),
            edge: Edge::Wrap,
        }
    }
}

impl Material {
    /// The edge rule in force: the height surface's, else [`Material::edge`].
    #[must_use]
    pub fn effective_edge(&self) -> Edge {
        self.height.as_ref().map_or(self.edge, |s| s.edge)
    }

    /// Checks that the maps the technique needs are present and the numbers are sane.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] naming what is missing or wrong.
    pub fn validate(&self) -> Result<(), RenderError> {
        if !self.albedo.is_finite() || !self.specular.is_finite() {
            return Err(RenderError::invalid("material", "colours must be finite"));
        }
        if !self.shininess.is_finite() || self.shininess < 0.0 {
            return Err(RenderError::invalid("material", format!("shininess {} must be >= 0", self.shininess)));
        }
        if !self.horizon_softness.is_finite() || self.horizon_softness < 0.0 {
            return Err(RenderError::invalid("material", "horizon softness must be finite and >= 0"));
        }
        let t = self.technique;
        if t.is_parallax() && self.height.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{}` needs a height field", t.name())));
        }
        if t == Technique::Cone && self.cone_map.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{t}` needs an exact cone map")));
        }
        if t == Technique::RelaxedCone && self.relaxed_cone_map.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{t}` needs a relaxed cone map")));
        }
        if t.needs_min_max() && self.min_max_pyramid.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{t}` needs a min-max pyramid")));
        }
        let p = &self.parallax;
        if p.max_steps == 0 || p.min_steps == 0 || p.max_steps > 4096 || p.min_steps > 4096 {
            return Err(RenderError::invalid("material", "parallax steps must be in 1..=4096"));
        }
        if p.refine_steps > 64 || p.budget > 65536 {
            return Err(RenderError::invalid("material", "refine steps <= 64 and budget <= 65536"));
        }
        if p.shadow_min_steps == 0 || p.shadow_max_steps > 4096 || !(p.shadow_hardness.is_finite() && p.shadow_hardness >= 0.0) {
            return Err(RenderError::invalid("material", "shadow steps in 1..=4096, hardness finite and >= 0"));
        }
        Ok(())
    }
}
