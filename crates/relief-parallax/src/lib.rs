//! The parallax mapping family on the CPU, from offset mapping to exact tracing of the bilinear
//! height surface, with the means to score every technique against the exact answer.
//!
//! A flat polygon pretends to carry a relief. For a fragment at UV `o` seen from the tangent-space
//! direction `e` (toward the eye), parallax mapping asks where the view ray really meets the
//! relief, and shades that point instead of `o`. This crate implements the whole family the
//! lecture's two equations grew into, each as a plain `f32` loop over
//! [`HeightField::sample_bilinear`] (or texel fetches of a baked map), written so that a shader can
//! do exactly the same operations in the same order:
//!
//! | [`Technique`] | source | samples |
//! |---|---|---|
//! | [`Offset`](Technique::Offset) | Kaneko 2001: the lecture's `p = o + (n_z h / n.v) v` with `n = +z` | 1 |
//! | [`OffsetLimited`](Technique::OffsetLimited) | Welsh 2004: the lecture's `p_xy = n_z h v_xy` with `n = +z` | 1 |
//! | [`Slope`](Technique::Slope) | the lecture's `p = o + (n_z h / n.v) v`, `n` from the normal map at `o` (Premecz 2006) | 2 |
//! | [`SlopeLimited`](Technique::SlopeLimited) | the lecture's practical `p_xy = n_z h v_xy`, `n` from the normal map | 2 |
//! | [`SlopeIterated`](Technique::SlopeIterated) | Premecz 2006: the slope step repeated from the point found | 2 S |
//! | [`Steep`](Technique::Steep) | McGuire & McGuire 2005: N equal layers | <= N + 1 |
//! | [`Occlusion`](Technique::Occlusion) | Tatarchuk 2006: layers by view angle + segment intersection | <= N + 1 |
//! | [`Relief`](Technique::Relief) | Policarpo, Oliveira & Comba 2005: layers + binary search | <= N + 1 + B |
//! | [`Secant`](Technique::Secant) | Risser 2007: layers + secant (regula falsi) steps | <= N + 1 + S |
//! | [`Cone`](Technique::Cone) | Dummer 2006, exact cones ([`ConeMap`]) | varies |
//! | [`RelaxedCone`](Technique::RelaxedCone) | Policarpo & Oliveira 2007 ([`RelaxedConeMap`]) | varies |
//! | [`MaxMip`](Technique::MaxMip) | Tevs, Ihrke & Seidel 2008 ([`MinMaxPyramid`]) | varies |
//! | [`CurvedRelief`](Technique::CurvedRelief) | Oliveira & Policarpo 2005: relief mapping against the local quadric ([`curved`]) | <= N + 1 + B |
//! | [`Exact`](Technique::Exact) | ground truth: cell-by-cell exact ray/bilinear-patch solve | — |
//!
//! On curved surfaces, [`Tracer::trace_curved`] ([`curved`]) is relief mapping against the
//! surface's local [`Quadric`] (Oliveira & Policarpo 2005), discarding fragments whose ray leaves
//! the relief: silhouettes.
//!
//! # Geometry
//!
//! All conventions (UV space, tangent space, heights, the bilinear surface) are those of
//! `relief-field`. On top of them:
//!
//! * The polygon lies at the **top** of the relief, `z = amplitude`; the surface is
//!   `z = amplitude * h(uv) <= amplitude` ([`ReferencePlane::Top`], the default). With
//!   [`ReferencePlane::Bottom`] the polygon lies at `z = 0` instead and the relief stands on it,
//!   up to `z = amplitude`: the view ray through `o` then enters the relief's slab at
//!   `o + amplitude * e_xy / e_z`, earlier along the ray, and the hit lies in front of the polygon
//!   (negative [`Hit::depth`]).
//! * `e` is normalised; a zero or non-finite `e` is read as `(0, 0, 1)`. Grazing and backfacing
//!   views are defined by clamping `e_z` from below, as engines do (HDRP's `ClampNdotV`):
//!   every technique uses `e_z' = max(e_z, min_view_z)` ([`Options::min_view_z`], default
//!   [`DEFAULT_MIN_VIEW_Z`]) and keeps `e_xy`. So the UV shift is never larger than
//!   `amplitude * |e_xy| / min_view_z`.
//! * The ray is parametrised by `t` in `[0, 1]`, the normalised depth below the top of the relief:
//!   `uv(t) = start - t * delta`, ray height `1 - t` (in units of the amplitude), where
//!   `delta = amplitude * e_xy / e_z'` and `start` is `o` (top plane) or `o + delta` (bottom plane).
//!   A technique "hits" at the first `t` where `h(uv(t)) >= 1 - t`. At `t = 1` the ray is at the
//!   bottom of the relief, so every march ends there at the latest.
//!
//! # Example
//!
//! ```
//! use glam::{Vec2, Vec3};
//! use relief_field::{Edge, HeightField, Surface};
//! use relief_parallax::{Fragment, Options, Technique, Tracer};
//!
//! let field = HeightField::from_fn(32, 32, |i, j| ((i + j) % 8) as f32 / 7.0).unwrap();
//! let surface = Surface::new(field, 0.05, Edge::Wrap).unwrap();
//! let mut tracer = Tracer::new(&surface, Options::default()).unwrap();
//! tracer.prepare(Technique::MaxMip { max_steps: 512 });
//! let eye = Vec3::new(0.6, 0.0, 0.8);
//! let frag = Fragment::new(Vec2::new(0.3, 0.4), eye);
//! let pom = tracer.trace(Technique::OCCLUSION, frag).unwrap();
//! let exact = tracer.exact(frag);
//! let maxmip = tracer.trace(Technique::MaxMip { max_steps: 512 }, frag).unwrap();
//! assert!((maxmip.uv - exact.uv).length() * 32.0 < 1e-3);
//! assert!(pom.uv.is_finite() && pom.samples > 1);
//! ```
#![deny(missing_docs)]

mod cells;
pub mod cone;
pub mod curved;
pub mod measure;
pub mod pyramid;
pub mod shadow;
pub mod slope;
mod techniques;
pub mod test_surfaces;
mod truth;

use glam::{Vec2, Vec3};
use relief_field::{Edge, HeightField, Surface};

pub use cone::{ConeMap, RelaxedConeMap};
pub use curved::{CurvedRelief, Quadric};
pub use measure::{Score, SweepRow, score, sweep, format_table};
pub use pyramid::MinMaxPyramid;
pub use shadow::{Shadow, ShadowParams};
pub use slope::SlopeMap;

/// The default lower bound on the view direction's `z` (see [`Options::min_view_z`]).
pub const DEFAULT_MIN_VIEW_Z: f32 = 1e-3;

/// The most layers any layered technique takes, whatever its parameters say: a bound on cost.
pub const MAX_LAYERS: u32 = 4096;

/// Why a tracer could not be built or could not run a technique.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParallaxError {
    /// [`Options::min_view_z`] must be finite and in `(0, 1]`.
    #[error("min_view_z must be finite and in (0, 1], got {0}")]
    BadMinViewZ(f32),
    /// A fade range must be finite with `0 <= start < end`.
    #[error("fade range must be finite with 0 <= start < end, got {start}..{end}")]
    BadFade {
        /// Where the fade starts.
        start: f32,
        /// Where it ends.
        end: f32,
    },
    /// The technique needs a baked map that [`Tracer::prepare`] has not built.
    #[error("{0} needs its map: call Tracer::prepare first")]
    MissingMap(&'static str),
    /// Parts handed to a map's `from_parts` (or the pyramid's `from_levels`) do not make one.
    #[error("not a {map}: {reason}")]
    BadMap {
        /// Which map.
        map: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// What the texels of the field mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MapKind {
    /// White is high (relief's convention).
    #[default]
    Height,
    /// White is deep: every sample `d` is read as the height `1 - d` (Bevy's convention).
    Depth,
}

/// Where the polygon lies relative to the relief.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ReferencePlane {
    /// The polygon is the top of the relief (`z = amplitude`); the relief is carved into it.
    #[default]
    Top,
    /// The polygon is the bottom of the relief (`z = 0`); the relief stands on it.
    Bottom,
}

/// Fading to plain normal mapping with distance: full parallax nearer than `start`, none beyond
/// `end`, the UV shift scaled by `1 - (distance - start) / (end - start)` in between (as HDRP fades
/// by mip level). Beyond `end` no sample is taken at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fade {
    /// Distance where fading starts.
    pub start: f32,
    /// Distance where parallax is gone.
    pub end: f32,
}

/// Options shared by every technique. The edge rule (tile or clamp) is the [`Surface`]'s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Height or depth map.
    pub map: MapKind,
    /// Polygon at the top or the bottom of the relief.
    pub reference: ReferencePlane,
    /// Mark fragments whose hit UV leaves `[0, 1]^2` as discarded ([`Hit::discarded`]): the
    /// silhouettes of a non-tiling material.
    pub discard_outside: bool,
    /// Fade to plain normal mapping with [`Fragment::distance`].
    pub fade: Option<Fade>,
    /// Lower bound on the view direction's `z`, in `(0, 1]`: grazing (`e_z` near 0) and backfacing
    /// (`e_z <= 0`) views are traced as if `e_z` were this.
    pub min_view_z: f32,
    /// Choose the layer count from the height map's mip level before the march (as PlayCanvas
    /// and HDRP do, so far surfaces cost little): the layered techniques take
    /// [`mip_layers`]`(n, floor(lod))` layers for a fragment at [`Fragment::lod`].
    pub mip_steps: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            map: MapKind::Height,
            reference: ReferencePlane::Top,
            discard_outside: false,
            fade: None,
            min_view_z: DEFAULT_MIN_VIEW_Z,
            mip_steps: false,
        }
    }
}

impl Options {
    /// Checks the options.
    ///
    /// # Errors
    /// [`ParallaxError::BadMinViewZ`] or [`ParallaxError::BadFade`].
    pub fn validate(&self) -> Result<(), ParallaxError> {
        if !(self.min_view_z.is_finite() && self.min_view_z > 0.0 && self.min_view_z <= 1.0) {
            return Err(ParallaxError::BadMinViewZ(self.min_view_z));
        }
        if let Some(f) = self.fade {
            if !(f.start.is_finite() && f.end.is_finite() && f.start >= 0.0 && f.start < f.end) {
                return Err(ParallaxError::BadFade { start: f.start, end: f.end });
            }
        }
        Ok(())
    }
}

/// One fragment to trace: where it lies on the polygon and where the eye is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fragment {
    /// The fragment's UV on the polygon.
    pub uv: Vec2,
    /// Direction toward the eye in tangent space (`x = +u`, `y = +v`, `z` out). Need not be unit.
    pub eye: Vec3,
    /// Distance to the eye, used only by [`Options::fade`].
    pub distance: f32,
    /// The height map's mip level at the fragment (`log2` of the texels one pixel spans), used
    /// only by [`Options::mip_steps`].
    pub lod: f32,
}

impl Fragment {
    /// A fragment at `uv` seen from direction `eye`, at distance 0.
    #[must_use]
    pub fn new(uv: Vec2, eye: Vec3) -> Self {
        Self { uv, eye, distance: 0.0, lod: 0.0 }
    }

    /// The tangent-space direction toward the eye for polar angle `theta` from the normal and
    /// azimuth `phi` from `+u`, both in degrees: `(sin t cos p, sin t sin p, cos t)`.
    #[must_use]
    pub fn eye_from_angles(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }
}

/// Where a technique says the view ray meets the relief.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Hit {
    /// UV of the hit, not wrapped back into `[0, 1]`: `o` plus the parallax shift.
    pub uv: Vec2,
    /// Height of the hit in `[0, 1]` (units of the amplitude): the ray's height there, or for the
    /// offset techniques the height they assumed.
    pub height: f32,
    /// Depth of the hit below the polygon, in UV units (`amplitude * (1 - height)` for the top
    /// plane, `-amplitude * height` for the bottom plane), for writing fragment depth.
    pub depth: f32,
    /// Distance from the polygon point to the hit along the view ray, in UV units
    /// (`depth / e_z'`); negative in front of the polygon.
    pub distance: f32,
    /// Texture samples (bilinear samples or texel fetches) taken.
    pub samples: u32,
    /// The hit UV left `[0, 1]^2` and [`Options::discard_outside`] is on.
    pub discarded: bool,
    /// An iterative technique ran out of steps before it converged (the hit is its last safe point).
    pub exhausted: bool,
}

/// A technique with its parameters. Every field is `Copy`; every technique's doc states its loop
/// exactly (see the per-variant docs and the crate docs' geometry).
///
/// Layered techniques pick their layer count by view angle, cos-linear as in Tatarchuk's sample:
/// `n = floor(max + (min - max) * e_z' + 0.5)`, clamped into `[min, max]` after
/// `min, max` are sorted, raised to at least 1 and capped at [`MAX_LAYERS`] (then, with
/// [`Options::mip_steps`], halved per mip level: [`mip_layers`]; steep's fixed count too). Layer `i` (0..=n) is
/// at `t_i = i / n` (computed as `f32(i) / f32(n)`, never accumulated). The linear search samples
/// `h_i = h(start - delta * t_i)` for `i = 0, 1, ...` and stops at the first `i` with
/// `g_i = (1 - t_i) - h_i <= 0` (ray at or under the surface); it always stops by `i = n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Technique {
    /// Kaneko 2001, one sample: `h0 = h(o)`, then `uv = start - delta * (1 - h0)` (top plane:
    /// `o - delta (1 - h0)`; bottom plane: `o + delta h0`: the lecture's full equation with the
    /// normal fixed at `+z`; [`Technique::Slope`] reads it from the normal map).
    Offset,
    /// Welsh 2004, one sample, no division by `e_z`: `h0 = h(o)`, then top plane
    /// `uv = o - amplitude (1 - h0) e_xy`, bottom plane `uv = o + amplitude h0 e_xy` (the
    /// lecture's `p_xy = n_z h v_xy` with `n = +z`; [`Technique::SlopeLimited`] reads `n`).
    /// Height reported: `h0`.
    OffsetLimited,
    /// Parallax mapping with slope information (Premecz 2006, in Szirmay-Kalos and Umenhoffer's
    /// 2008 survey): the lecture's `p = o + (n_z h / (n . v)) v`, the view ray cut with the
    /// tangent plane at `(o, h(o))` whose normal `n` is read from the [`SlopeMap`] at `o`. In the
    /// ray parameter: `t = t0 + g0 w`, `w = n_z e_z' / max(n . e', min_view_z)`, `g0 = (1 - t0) -
    /// h(o)`, `t0` = 0 (top plane) or 1 (bottom plane); see [`slope`](crate::slope). With a flat
    /// map it is [`Technique::Offset`]. Two samples (height, normal).
    Slope,
    /// The lecture's practical form `p_xy = n_z h v_xy` with `n` read from the [`SlopeMap`] at
    /// `o`: top plane `uv = o - amplitude (1 - h0) n_z e_xy`, bottom plane
    /// `uv = o + amplitude h0 n_z e_xy`. With a flat map it is [`Technique::OffsetLimited`].
    /// Height reported: `h0`. Two samples.
    SlopeLimited,
    /// Premecz's iterative parallax mapping with slope information: [`Technique::Slope`]'s plane
    /// step taken `steps` times (1..=64), each from the ray point the last one found,
    /// `t <- clamp(t + g w, 0, 1)` with `h` and `n` read there. Two samples a step.
    SlopeIterated {
        /// Plane steps (at least 1).
        steps: u32,
    },
    /// Oliveira & Policarpo 2005, curved relief mapping: relief mapping against the surface's
    /// local [`Quadric`] ([`Tracer::trace_curved`], see [`curved`]), fragments whose ray leaves
    /// the relief discarded. Traced as a technique, with no quadric, the surface is a plane and
    /// this is exactly [`Technique::Relief`].
    CurvedRelief {
        /// Layers at normal incidence.
        min_layers: u32,
        /// Layers at grazing incidence.
        max_layers: u32,
        /// Bisection steps (one sample each).
        binary_steps: u32,
    },
    /// McGuire & McGuire 2005: the linear search with exactly `layers` layers (no angle
    /// dependence); the hit is the first layer point at or under the surface, `t = t_i`.
    Steep {
        /// Number of layers (at least 1).
        layers: u32,
    },
    /// Tatarchuk 2006: the linear search with the layer count by view angle, then the
    /// intersection of the ray with the segment between the last two samples:
    /// `t = t_{i-1} + (t_i - t_{i-1}) g_{i-1} / (g_{i-1} - g_i)`; no extra sample. If `i = 0`,
    /// `t = 0`.
    Occlusion {
        /// Layers at normal incidence.
        min_layers: u32,
        /// Layers at grazing incidence.
        max_layers: u32,
    },
    /// Policarpo et al. 2005: the linear search with the layer count by view angle, then
    /// `binary_steps` bisections of `[lo, hi] = [t_{i-1}, t_i]`: `m = 0.5 (lo + hi)`, one sample
    /// at `m`, `hi = m` if `(1 - m) - h(m) <= 0` else `lo = m`. The hit is `t = 0.5 (lo + hi)`.
    /// If `i = 0`, `t = 0` and no refinement.
    Relief {
        /// Layers at normal incidence.
        min_layers: u32,
        /// Layers at grazing incidence.
        max_layers: u32,
        /// Bisection steps (one sample each).
        binary_steps: u32,
    },
    /// Risser 2007 (HDRP's default): the linear search with the layer count by view angle, then
    /// `secant_steps` regula-falsi steps on the bracket `(t0, g0) = (t_{i-1}, g_{i-1})`,
    /// `(t1, g1) = (t_i, g_i)`: `m = t0 + (t1 - t0) g0 / (g0 - g1)`, one sample, `gm = (1 - m) -
    /// h(m)`, then `(t0, g0) = (m, gm)` if `gm > 0` else `(t1, g1) = (m, gm)`. The hit is
    /// `t0 + (t1 - t0) g0 / (g0 - g1)` of the final bracket (so 0 steps is [`Technique::Occlusion`]).
    /// If `i = 0`, `t = 0`.
    Secant {
        /// Layers at normal incidence.
        min_layers: u32,
        /// Layers at grazing incidence.
        max_layers: u32,
        /// Regula-falsi steps (one sample each).
        secant_steps: u32,
    },
    /// Cone step mapping (Dummer 2006) with exact cones ([`ConeMap`]): never misses. See
    /// [`cone`](crate::cone) for the loop.
    Cone {
        /// Iteration budget (each iteration: one cone-map fetch, or four texel fetches for an
        /// exact cell test).
        max_steps: u32,
    },
    /// Relaxed cone stepping (Policarpo & Oliveira, GPU Gems 3 ch. 18) with a [`RelaxedConeMap`]:
    /// cone steps that may enter the surface once, then bisection. Approximate; can miss. See
    /// [`cone`](crate::cone) for the loop.
    RelaxedCone {
        /// Cone steps (two fetches each: height and cone).
        cone_steps: u32,
        /// Bisection steps (one sample each).
        binary_steps: u32,
    },
    /// Maximum-mipmap tracing (Tevs et al. 2008) over a [`MinMaxPyramid`]: never misses. See
    /// [`pyramid`](crate::pyramid) for the loop.
    MaxMip {
        /// Iteration budget (each iteration: one pyramid fetch, or four texel fetches for an
        /// exact cell test).
        max_steps: u32,
    },
    /// The ground truth: the exact first intersection with the bilinear surface, cell by cell, in
    /// `f64`. Independent of every other technique; not meant for a shader. It walks at most
    /// [`EXACT_MAX_CELLS`] cells: a ray whose footprint is longer (an amplitude of hundreds of
    /// thousands of texels) ends at its last safe point with [`Hit::exhausted`] set.
    Exact,
}

/// The most cells [`Technique::Exact`] walks along one ray (a bound on its time for absurd
/// amplitudes; every footprint up to 4 million texels long is traced exactly).
pub const EXACT_MAX_CELLS: u64 = 1 << 22;

impl Technique {
    /// Tatarchuk's DirectX sample defaults (8 to 50 layers).
    pub const OCCLUSION: Self = Self::Occlusion { min_layers: 8, max_layers: 50 };
    /// 8 to 32 layers and 6 bisections.
    pub const RELIEF: Self = Self::Relief { min_layers: 8, max_layers: 32, binary_steps: 6 };
    /// 8 to 32 layers and 3 secant steps (HDRP's count).
    pub const SECANT: Self = Self::Secant { min_layers: 8, max_layers: 32, secant_steps: 3 };
    /// 16 layers.
    pub const STEEP: Self = Self::Steep { layers: 16 };
    /// A 256-iteration cone budget.
    pub const CONE: Self = Self::Cone { max_steps: 256 };
    /// 24 relaxed cone steps and 8 bisections.
    pub const RELAXED_CONE: Self = Self::RelaxedCone { cone_steps: 24, binary_steps: 8 };
    /// A 256-iteration max-mip budget.
    pub const MAX_MIP: Self = Self::MaxMip { max_steps: 256 };
    /// Four slope steps (Premecz's figures show the iteration settled by then).
    pub const SLOPE_ITERATED: Self = Self::SlopeIterated { steps: 4 };
    /// Relief mapping's 8 to 32 layers and 6 bisections, on the curved surface.
    pub const CURVED_RELIEF: Self = Self::CurvedRelief { min_layers: 8, max_layers: 32, binary_steps: 6 };

    /// The name used by `relief parallax --technique`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Offset => "offset",
            Self::OffsetLimited => "limit",
            Self::Slope => "slope",
            Self::SlopeLimited => "slope-limit",
            Self::SlopeIterated { .. } => "slope-iter",
            Self::Steep { .. } => "steep",
            Self::Occlusion { .. } => "pom",
            Self::Relief { .. } => "relief",
            Self::Secant { .. } => "secant",
            Self::Cone { .. } => "cone",
            Self::RelaxedCone { .. } => "relaxed",
            Self::MaxMip { .. } => "maxmip",
            Self::CurvedRelief { .. } => "curved-relief",
            Self::Exact => "exact",
        }
    }

    /// Every technique name, in the order of the table in the crate docs.
    pub const NAMES: [&'static str; 14] = [
        "offset", "limit", "slope", "slope-limit", "slope-iter", "steep", "pom", "relief", "secant", "cone", "relaxed", "maxmip",
        "curved-relief", "exact",
    ];

    /// Every technique with its default parameters (the constants above), in the order of
    /// [`NAMES`](Self::NAMES): what a table over all of them (the benchmark, the fuzz target, the
    /// extreme-case tests) starts from.
    pub const ALL: [Self; 14] = [
        Self::Offset,
        Self::OffsetLimited,
        Self::Slope,
        Self::SlopeLimited,
        Self::SLOPE_ITERATED,
        Self::STEEP,
        Self::OCCLUSION,
        Self::RELIEF,
        Self::SECANT,
        Self::CONE,
        Self::RELAXED_CONE,
        Self::MAX_MIP,
        Self::CURVED_RELIEF,
        Self::Exact,
    ];

    /// The technique called `name` with its main step count set to `steps` (layers for steep;
    /// maximum layers for pom, relief and secant, whose minimum becomes `max(steps / 4, 1)`; the
    /// budget for cone and maxmip; cone steps for relaxed; plane steps for slope-iter), or its
    /// defaults when `steps` is `None`.
    /// `None` for an unknown name.
    #[must_use]
    pub fn from_name(name: &str, steps: Option<u32>) -> Option<Self> {
        let min_of = |n: u32| (n / 4).max(1);
        Some(match (name, steps) {
            ("offset", _) => Self::Offset,
            ("limit", _) => Self::OffsetLimited,
            ("slope", _) => Self::Slope,
            ("slope-limit", _) => Self::SlopeLimited,
            ("slope-iter", None) => Self::SLOPE_ITERATED,
            ("slope-iter", Some(n)) => Self::SlopeIterated { steps: n },
            ("steep", None) => Self::STEEP,
            ("steep", Some(n)) => Self::Steep { layers: n },
            ("pom", None) => Self::OCCLUSION,
            ("pom", Some(n)) => Self::Occlusion { min_layers: min_of(n), max_layers: n },
            ("relief", None) => Self::RELIEF,
            ("relief", Some(n)) => Self::Relief { min_layers: min_of(n), max_layers: n, binary_steps: 6 },
            ("secant", None) => Self::SECANT,
            ("secant", Some(n)) => Self::Secant { min_layers: min_of(n), max_layers: n, secant_steps: 3 },
            ("cone", None) => Self::CONE,
            ("cone", Some(n)) => Self::Cone { max_steps: n },
            ("relaxed", None) => Self::RELAXED_CONE,
            ("relaxed", Some(n)) => Self::RelaxedCone { cone_steps: n, binary_steps: 8 },
            ("maxmip", None) => Self::MAX_MIP,
            ("maxmip", Some(n)) => Self::MaxMip { max_steps: n },
            ("curved-relief", None) => Self::CURVED_RELIEF,
            ("curved-relief", Some(n)) => Self::CurvedRelief { min_layers: min_of(n), max_layers: n, binary_steps: 6 },
            ("exact", _) => Self::Exact,
            _ => return None,
        })
    }

    /// True for the techniques that find the first intersection exactly when their budget
    /// suffices: [`Technique::Cone`], [`Technique::MaxMip`] and [`Technique::Exact`].
    #[must_use]
    pub fn is_exact(&self) -> bool {
        matches!(self, Self::Cone { .. } | Self::MaxMip { .. } | Self::Exact)
    }
}

/// The layer count of the layered techniques for a clamped view `z` (see [`Technique`]).
#[must_use]
pub fn layer_count(min_layers: u32, max_layers: u32, view_z: f32) -> u32 {
    let lo = min_layers.min(max_layers).clamp(1, MAX_LAYERS);
    let hi = min_layers.max(max_layers).clamp(1, MAX_LAYERS);
    let ez = if view_z.is_finite() { view_z.clamp(0.0, 1.0) } else { 1.0 };
    let n = (hi as f32 + (lo as f32 - hi as f32) * ez + 0.5).floor();
    (n as u32).clamp(lo, hi)
}

/// The most mip levels [`mip_layers`] halves by.
pub const MAX_LAYER_SHIFT: u32 = 12;

/// The layer count at a mip level: `max(n >> shift, 1)`, the count halved per level the
/// fragment's footprint spans (`shift = floor(lod)` clamped into `0..=`[`MAX_LAYER_SHIFT`]).
#[must_use]
pub fn mip_layers(n: u32, shift: u32) -> u32 {
    (n >> shift.min(MAX_LAYER_SHIFT)).max(1)
}

/// The ray of one fragment, as every technique sees it (see the crate docs' geometry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RaySetup {
    /// The fragment's UV on the polygon.
    pub origin: Vec2,
    /// The normalised eye direction with `z` clamped to `min_view_z` (`x, y` as normalised).
    pub eye: Vec3,
    /// Where the ray enters the relief's slab (`t = 0`).
    pub start: Vec2,
    /// UV shift from `t = 0` to `t = 1`: `amplitude * e_xy / e_z'`.
    pub delta: Vec2,
    /// The amplitude.
    pub amplitude: f32,
    /// Mip levels the layer counts are halved by ([`mip_layers`]): `floor(lod)` clamped into
    /// `0..=`[`MAX_LAYER_SHIFT`] with [`Options::mip_steps`], else 0.
    pub layer_shift: u32,
}

impl RaySetup {
    /// Sets up the ray of `frag` over a relief of `amplitude` (see the crate docs).
    #[must_use]
    pub fn new(frag: Fragment, amplitude: f32, options: &Options) -> Self {
        let e = frag.eye;
        let len = e.length();
        let e = if e.is_finite() && len > 0.0 && len.is_finite() { e / len } else { Vec3::Z };
        let min_z = if options.min_view_z.is_finite() && options.min_view_z > 0.0 {
            options.min_view_z.min(1.0)
        } else {
            DEFAULT_MIN_VIEW_Z
        };
        let ez = e.z.max(min_z);
        let eye = Vec3::new(e.x, e.y, ez);
        let amplitude = if amplitude.is_finite() { amplitude.max(0.0) } else { 0.0 };
        let origin = if frag.uv.is_finite() { frag.uv } else { Vec2::ZERO };
        let delta = Vec2::new(e.x, e.y) * (amplitude / ez);
        let start = match options.reference {
            ReferencePlane::Top => origin,
            ReferencePlane::Bottom => origin + delta,
        };
        let layer_shift = if options.mip_steps && frag.lod.is_finite() {
            frag.lod.floor().clamp(0.0, MAX_LAYER_SHIFT as f32) as u32
        } else {
            0
        };
        Self { origin, eye, start, delta, amplitude, layer_shift }
    }

    /// The ray's UV at `t`.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f32) -> Vec2 {
        self.start - self.delta * t
    }
}

/// Reads the field as heights: the shader's `h = sample` or `h = 1 - sample`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sampler<'a> {
    pub field: &'a HeightField,
    pub edge: Edge,
    pub depth_map: bool,
}

impl Sampler<'_> {
    #[inline]
    pub fn h(&self, uv: Vec2) -> f32 {
        let s = self.field.sample_bilinear(uv, self.edge);
        if self.depth_map { 1.0 - s } else { s }
    }
    #[inline]
    pub fn texel(&self, i: i64, j: i64) -> f32 {
        let s = self.field.texel(i, j, self.edge);
        if self.depth_map { 1.0 - s } else { s }
    }
}

/// Traces fragments over one [`Surface`] with one set of [`Options`], holding the baked maps the
/// cone and max-mip techniques need.
#[derive(Debug, Clone)]
pub struct Tracer<'a> {
    surface: &'a Surface,
    options: Options,
    pyramid: Option<MinMaxPyramid>,
    cones: Option<ConeMap>,
    relaxed: Option<RelaxedConeMap>,
    slopes: Option<SlopeMap>,
    /// The highest height of the field as read (for the ground truth's start).
    field_max: f32,
}

impl<'a> Tracer<'a> {
    /// A tracer over `surface` with `options`; bakes nothing yet.
    ///
    /// # Errors
    /// As [`Options::validate`].
    pub fn new(surface: &'a Surface, options: Options) -> Result<Self, ParallaxError> {
        options.validate()?;
        let (lo, hi) = surface.field.min_max();
        let field_max = if options.map == MapKind::Depth { 1.0 - lo } else { hi };
        Ok(Self { surface, options, pyramid: None, cones: None, relaxed: None, slopes: None, field_max })
    }

    /// Bakes whatever map `technique` needs (idempotent).
    pub fn prepare(&mut self, technique: Technique) {
        match technique {
            Technique::MaxMip { .. } if self.pyramid.is_none() => {
                self.pyramid = Some(MinMaxPyramid::new(&self.surface.field, self.surface.edge, self.map_kind()));
            }
            Technique::Cone { .. } if self.cones.is_none() => {
                let p = self.pyramid.clone().unwrap_or_else(|| {
                    MinMaxPyramid::new(&self.surface.field, self.surface.edge, self.map_kind())
                });
                self.cones = Some(ConeMap::bake_with(&p, &self.surface.field, self.map_kind()));
                self.pyramid.get_or_insert(p);
            }
            Technique::RelaxedCone { .. } if self.relaxed.is_none() => {
                self.relaxed = Some(RelaxedConeMap::bake(&self.surface.field, self.surface.edge, self.map_kind()));
            }
            Technique::Slope | Technique::SlopeLimited | Technique::SlopeIterated { .. } if self.slopes.is_none() => {
                self.slopes = Some(SlopeMap::from_surface(self.surface, self.map_kind()));
            }
            _ => {}
        }
    }

    /// Bakes the maps of every technique.
    pub fn prepare_all(&mut self) {
        self.prepare(Technique::MAX_MIP);
        self.prepare(Technique::CONE);
        self.prepare(Technique::RELAXED_CONE);
        self.prepare(Technique::Slope);
    }

    /// Uses `map` as the normal map the slope techniques read (a renderer's own normal map, say),
    /// in place of the one [`Tracer::prepare`] bakes ([`SlopeMap::from_surface`]).
    pub fn set_slope_map(&mut self, map: SlopeMap) {
        self.slopes = Some(map);
    }

    fn slope_map_or_err(&self) -> Result<&SlopeMap, ParallaxError> {
        self.slopes.as_ref().ok_or(ParallaxError::MissingMap("parallax with slope information"))
    }

    /// The slope techniques' normal map, once prepared or set.
    #[must_use]
    pub fn slope_map(&self) -> Option<&SlopeMap> {
        self.slopes.as_ref()
    }

    /// The surface traced.
    #[must_use]
    pub fn surface(&self) -> &Surface {
        self.surface
    }

    /// The options.
    #[must_use]
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// The min-max pyramid, once prepared.
    #[must_use]
    pub fn pyramid(&self) -> Option<&MinMaxPyramid> {
        self.pyramid.as_ref()
    }

    /// The exact cone map, once prepared.
    #[must_use]
    pub fn cone_map(&self) -> Option<&ConeMap> {
        self.cones.as_ref()
    }

    /// The relaxed cone map, once prepared.
    #[must_use]
    pub fn relaxed_cone_map(&self) -> Option<&RelaxedConeMap> {
        self.relaxed.as_ref()
    }

    fn map_kind(&self) -> MapKind {
        self.options.map
    }

    pub(crate) fn sampler(&self) -> Sampler<'_> {
        Sampler {
            field: &self.surface.field,
            edge: self.surface.edge,
            depth_map: self.options.map == MapKind::Depth,
        }
    }

    /// Traces `frag` with `technique`.
    ///
    /// # Errors
    /// [`ParallaxError::MissingMap`] when the technique's map has not been prepared.
    pub fn try_trace(&self, technique: Technique, frag: Fragment) -> Result<Hit, ParallaxError> {
        let ray = RaySetup::new(frag, self.surface.amplitude(), &self.options);
        let fade = self.fade_weight(frag.distance);
        if fade >= 1.0 {
            return Ok(self.finish(&ray, Estimate::at_polygon(&self.options), 0.0));
        }
        let s = self.sampler();
        let est = match technique {
            Technique::Offset => techniques::offset(&s, &ray, &self.options),
            Technique::OffsetLimited => techniques::offset_limited(&s, &ray, &self.options),
            Technique::Slope => slope::slope(&s, Some(self.slope_map_or_err()?), &ray, &self.options),
            Technique::SlopeLimited => slope::slope_limited(&s, Some(self.slope_map_or_err()?), &ray, &self.options),
            Technique::SlopeIterated { steps } => slope::iterated(&s, Some(self.slope_map_or_err()?), &ray, &self.options, steps),
            Technique::Steep { layers } => techniques::steep(&s, &ray, layers),
            Technique::Occlusion { min_layers, max_layers } => {
                techniques::occlusion(&s, &ray, min_layers, max_layers)
            }
            Technique::Relief { min_layers, max_layers, binary_steps } => {
                techniques::relief(&s, &ray, min_layers, max_layers, binary_steps)
            }
            Technique::Secant { min_layers, max_layers, secant_steps } => {
                techniques::secant(&s, &ray, min_layers, max_layers, secant_steps)
            }
            Technique::Cone { max_steps } => {
                let map = self.cones.as_ref().ok_or(ParallaxError::MissingMap("cone stepping"))?;
                map.trace(&s, &ray, max_steps)
            }
            Technique::RelaxedCone { cone_steps, binary_steps } => {
                let map = self.relaxed.as_ref().ok_or(ParallaxError::MissingMap("relaxed cone stepping"))?;
                map.trace(&s, &ray, cone_steps, binary_steps)
            }
            Technique::MaxMip { max_steps } => {
                let p = self.pyramid.as_ref().ok_or(ParallaxError::MissingMap("maximum-mipmap tracing"))?;
                p.trace(&s, &ray, max_steps)
            }
            Technique::CurvedRelief { min_layers, max_layers, binary_steps } => {
                curved::curved(&s, &ray, Quadric::FLAT, CurvedRelief { min_layers, max_layers, binary_steps }).0
            }
            Technique::Exact => truth::exact(&s, &ray, self.field_max),
        };
        Ok(self.finish(&ray, est, fade))
    }

    /// Traces `frag` with `technique`, baking nothing: a technique whose map is missing falls back
    /// to the ground truth ([`Tracer::exact`]), which needs none.
    #[must_use]
    pub fn trace_or_exact(&self, technique: Technique, frag: Fragment) -> Hit {
        self.try_trace(technique, frag).unwrap_or_else(|_| self.exact(frag))
    }

    /// Traces `frag` with `technique` (the same as [`Tracer::try_trace`]).
    ///
    /// # Errors
    /// [`ParallaxError::MissingMap`] when the technique's map has not been prepared.
    pub fn trace(&self, technique: Technique, frag: Fragment) -> Result<Hit, ParallaxError> {
        self.try_trace(technique, frag)
    }

    /// The ground truth for `frag`: the exact first intersection of its view ray with the
    /// bilinear surface (options applied as for every technique).
    #[must_use]
    pub fn exact(&self, frag: Fragment) -> Hit {
        // Exact needs no map, so this cannot fail.
        self.try_trace(Technique::Exact, frag).unwrap_or_default()
    }

    /// Soft self-shadowing toward `light` from a hit (see [`shadow`](crate::shadow)).
    #[must_use]
    pub fn shadow(&self, hit: &Hit, light: Vec3, params: ShadowParams) -> Shadow {
        shadow::soft_shadow(&self.sampler(), self.surface.amplitude(), &self.options, hit.uv, hit.height, light, params)
    }

    fn fade_weight(&self, distance: f32) -> f32 {
        match self.options.fade {
            None => 0.0,
            Some(f) => {
                let d = if distance.is_finite() { distance } else { f.end };
                ((d - f.start) / (f.end - f.start)).clamp(0.0, 1.0)
            }
        }
    }

    fn finish(&self, ray: &RaySetup, est: Estimate, fade: f32) -> Hit {
        let est = est.sanitized(ray);
        let a = ray.amplitude;
        let mut uv = est.uv;
        let mut height = est.height;
        let polygon = Estimate::at_polygon(&self.options);
        if fade > 0.0 {
            uv = uv + (ray.origin - uv) * fade;
            height = height + (polygon.height - height) * fade;
        }
        let depth = match self.options.reference {
            ReferencePlane::Top => a * (1.0 - height),
            ReferencePlane::Bottom => -a * height,
        };
        let uv = if fade >= 1.0 { ray.origin } else { uv };
        let discarded = self.options.discard_outside && !(0.0..=1.0).contains(&uv.x)
            || self.options.discard_outside && !(0.0..=1.0).contains(&uv.y);
        Hit {
            uv,
            height,
            depth,
            distance: depth / ray.eye.z,
            samples: est.samples,
            discarded,
            exhausted: est.exhausted,
        }
    }
}

/// What a technique found, before the options turn it into a [`Hit`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Estimate {
    pub uv: Vec2,
    pub height: f32,
    pub samples: u32,
    pub exhausted: bool,
}

impl Estimate {
    /// A hit at ray parameter `t`.
    pub fn at_t(ray: &RaySetup, t: f32, samples: u32) -> Self {
        let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
        Self { uv: ray.at(t), height: 1.0 - t, samples, exhausted: false }
    }

    /// The polygon point itself (no parallax): with `uv` filled in by the caller's origin.
    fn at_polygon(options: &Options) -> Self {
        let height = match options.reference {
            ReferencePlane::Top => 1.0,
            ReferencePlane::Bottom => 0.0,
        };
        Self { uv: Vec2::NAN, height, samples: 0, exhausted: false }
    }

    /// Keeps every number finite and in range whatever happened upstream.
    fn sanitized(self, ray: &RaySetup) -> Self {
        let uv = if self.uv.is_finite() { self.uv } else { ray.origin };
        let height = if self.height.is_finite() { self.height.clamp(0.0, 1.0) } else { 1.0 };
        Self { uv, height, ..self }
    }
}
