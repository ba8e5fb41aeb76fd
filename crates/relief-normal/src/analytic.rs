//! Analytic height fields with known normals, to measure how well each [`Filter`](crate::Filter)
//! estimates them.

use glam::{Vec2, Vec3};
use relief_field::{Edge, HeightField, Surface};

use crate::NormalMap;

/// A height field given by a formula over UV space, with its exact gradient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Analytic {
    /// `h = 0.5 + 0.5 sin(2π f u) sin(2π f v)`: `f` whole periods across the map, so it tiles.
    SinSin {
        /// Periods across the map.
        frequency: f32,
    },
    /// `h = exp(-r² / (2 σ²))` around the centre, `r` in UV units.
    Gaussian {
        /// Width of the bump in UV units.
        sigma: f32,
    },
    /// `h = max(0, 1 - r / radius)` around the centre: creases at the apex and the rim.
    Cone {
        /// Radius of the base in UV units.
        radius: f32,
    },
    /// `h = u`.
    Ramp,
}

impl Analytic {
    /// The edge rule under which the field is continuous across its border: `Wrap` for the
    /// tiling sine waves, `Clamp` for the rest.
    #[must_use]
    pub fn edge(self) -> Edge {
        if matches!(self, Analytic::SinSin { .. }) { Edge::Wrap } else { Edge::Clamp }
    }

    /// A short name for tables.
    #[must_use]
    pub fn name(self) -> String {
        match self {
            Analytic::SinSin { frequency } => format!("sin*sin f={frequency}"),
            Analytic::Gaussian { sigma } => format!("gaussian σ={sigma}"),
            Analytic::Cone { radius } => format!("cone r={radius}"),
            Analytic::Ramp => "ramp".into(),
        }
    }

    /// The height at `uv`.
    #[must_use]
    pub fn height(self, uv: Vec2) -> f32 {
        let tau = std::f32::consts::TAU;
        let r = (uv - Vec2::splat(0.5)).length();
        match self {
            Analytic::SinSin { frequency: f } => 0.5 + 0.5 * (tau * f * uv.x).sin() * (tau * f * uv.y).sin(),
            Analytic::Gaussian { sigma } => (-(r * r) / (2.0 * sigma * sigma)).exp(),
            Analytic::Cone { radius } => (1.0 - r / radius).max(0.0),
            Analytic::Ramp => uv.x.clamp(0.0, 1.0),
        }
    }

    /// The exact gradient `(dh/du, dh/dv)` at `uv` (one-sided where the field has a crease).
    #[must_use]
    pub fn gradient(self, uv: Vec2) -> Vec2 {
        let tau = std::f32::consts::TAU;
        let d = uv - Vec2::splat(0.5);
        let r = d.length();
        match self {
            Analytic::SinSin { frequency: f } => {
                let (su, cu) = (tau * f * uv.x).sin_cos();
                let (sv, cv) = (tau * f * uv.y).sin_cos();
                Vec2::new(0.5 * tau * f * cu * sv, 0.5 * tau * f * su * cv)
            }
            Analytic::Gaussian { sigma } => d * (-(self.height(uv)) / (sigma * sigma)),
            Analytic::Cone { radius } => {
                if r < radius && r > 0.0 { -d / (r * radius) } else { Vec2::ZERO }
            }
            Analytic::Ramp => Vec2::X,
        }
    }

    /// The field sampled at the texel centres of a `width x height` map.
    ///
    /// # Panics
    /// If a size is zero.
    #[must_use]
    pub fn field(self, width: u32, height: u32) -> HeightField {
        HeightField::from_fn(width, height, |i, j| self.height(centre(i, j, width, height)))
            .expect("analytic fields are finite and sizes nonzero")
    }

    /// The exact unit normal at `uv` of the surface `z = amplitude * h`.
    #[must_use]
    pub fn normal(self, uv: Vec2, amplitude: f32) -> Vec3 {
        let g = self.gradient(uv) * amplitude;
        crate::normal_from_slopes(g.x, g.y)
    }

    /// `(rms, max)` angle in degrees between `map` and the exact normals of this field on
    /// `surface`'s amplitude, over the texels at least `margin` texels from the border.
    #[must_use]
    pub fn angle_error(self, surface: &Surface, map: &NormalMap, margin: u32) -> (f64, f64) {
        let (w, h) = (map.width(), map.height());
        let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0u64);
        for j in margin..h.saturating_sub(margin) {
            for i in margin..w.saturating_sub(margin) {
                let exact = self.normal(centre(i, j, w, h), surface.amplitude());
                let got = map.normal(i, j);
                let a = f64::from(exact.dot(got).clamp(-1.0, 1.0)).acos().to_degrees();
                // acos is ill-conditioned near 1; the cross product is not.
                let a = if a < 1.0 { f64::from(exact.cross(got).length()).asin().to_degrees() } else { a };
                sum += a * a;
                max = max.max(a);
                n += 1;
            }
        }
        ((sum / n.max(1) as f64).sqrt(), max)
    }
}

fn centre(i: u32, j: u32, w: u32, h: u32) -> Vec2 {
    Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32)
}

/// The fields the accuracy table reports on.
#[must_use]
pub fn table_fields() -> Vec<Analytic> {
    vec![
        Analytic::SinSin { frequency: 1.0 },
        Analytic::SinSin { frequency: 4.0 },
        Analytic::SinSin { frequency: 16.0 },
        Analytic::Gaussian { sigma: 0.1 },
        Analytic::Cone { radius: 0.4 },
        Analytic::Ramp,
    ]
}
