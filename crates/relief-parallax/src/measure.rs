//! Scoring techniques against the ground truth: UV error in texels, the share of fragments more
//! than a texel off (skipped features), and the cost in samples per fragment.

use std::fmt::Write as _;

use glam::{DVec2, Vec2, Vec3};
use rayon::prelude::*;
use relief_field::Surface;

use crate::{Fragment, Hit, Options, ParallaxError, Technique, Tracer};

/// How far one technique lands from the exact hits over a set of fragments.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Score {
    /// Mean distance from the exact hit, in texels.
    pub mean_texels: f64,
    /// Largest distance from the exact hit, in texels.
    pub max_texels: f64,
    /// Share of fragments more than one texel off, in `[0, 1]`.
    pub share_over_one: f64,
    /// Mean texture samples per fragment.
    pub samples_per_fragment: f64,
    /// Fragments scored.
    pub fragments: usize,
}

/// The distance between two UVs in texels of a `width x height` field.
#[must_use]
pub fn texel_error(a: Vec2, b: Vec2, width: u32, height: u32) -> f64 {
    let d = (a.as_dvec2() - b.as_dvec2()) * DVec2::new(f64::from(width), f64::from(height));
    d.length()
}

/// Fragments at the centres of every `stride`-th texel (both axes) of the tracer's field, all
/// seen from `eye`.
#[must_use]
pub fn texel_fragments(tracer: &Tracer<'_>, eye: Vec3, stride: u32) -> Vec<Fragment> {
    let (w, h) = tracer.surface().field.size();
    let stride = stride.max(1) as usize;
    let mut out = Vec::new();
    for j in (0..h).step_by(stride) {
        for i in (0..w).step_by(stride) {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            out.push(Fragment::new(uv, eye));
        }
    }
    out
}

/// Scores `technique` on `fragments` against precomputed exact hits (`truth[k]` for
/// `fragments[k]`).
///
/// # Errors
/// [`ParallaxError::MissingMap`] when the technique's map is not prepared.
pub fn score_against(
    tracer: &Tracer<'_>,
    technique: Technique,
    fragments: &[Fragment],
    truth: &[Hit],
) -> Result<Score, ParallaxError> {
    let (w, h) = tracer.surface().field.size();
    let hits: Vec<Hit> = fragments
        .par_iter()
        .map(|f| tracer.try_trace(technique, *f))
        .collect::<Result<_, _>>()?;
    let n = hits.len().min(truth.len());
    if n == 0 {
        return Ok(Score::default());
    }
    let (mut sum, mut max, mut over, mut samples) = (0.0f64, 0.0f64, 0usize, 0u64);
    for (hit, exact) in hits.iter().zip(truth) {
        let e = texel_error(hit.uv, exact.uv, w, h);
        sum += e;
        max = max.max(e);
        over += usize::from(e > 1.0);
        samples += u64::from(hit.samples);
    }
    Ok(Score {
        mean_texels: sum / n as f64,
        max_texels: max,
        share_over_one: over as f64 / n as f64,
        samples_per_fragment: samples as f64 / n as f64,
        fragments: n,
    })
}

/// Scores `technique` seen from `eye` at every `stride`-th texel centre against
/// [`Tracer::exact`].
///
/// # Errors
/// [`ParallaxError::MissingMap`] when the technique's map is not prepared.
pub fn score(tracer: &Tracer<'_>, technique: Technique, eye: Vec3, stride: u32) -> Result<Score, ParallaxError> {
    let frags = texel_fragments(tracer, eye, stride);
    let truth: Vec<Hit> = frags.par_iter().map(|f| tracer.exact(*f)).collect();
    score_against(tracer, technique, &frags, &truth)
}

/// One row of a [`sweep`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The surface's name.
    pub surface: String,
    /// The technique and its parameters.
    pub technique: Technique,
    /// View angle from the normal, degrees.
    pub theta: f32,
    /// View azimuth from `+u`, degrees.
    pub phi: f32,
    /// The score.
    pub score: Score,
}

/// Scores every technique on every named surface at every view angle `theta` (degrees from the
/// normal, azimuth `phi`), at every `stride`-th texel centre, with the exact hits computed once per
/// surface and angle. Maps are baked once per surface.
///
/// # Errors
/// As [`Tracer::new`] for bad `options`.
pub fn sweep(
    surfaces: &[(&str, Surface)],
    techniques: &[Technique],
    thetas: &[f32],
    phi: f32,
    stride: u32,
    options: Options,
) -> Result<Vec<SweepRow>, ParallaxError> {
    let mut rows = Vec::new();
    for (name, surface) in surfaces {
        let mut tracer = Tracer::new(surface, options)?;
        for t in techniques {
            tracer.prepare(*t);
        }
        for &theta in thetas {
            let eye = Fragment::eye_from_angles(theta, phi);
            let frags = texel_fragments(&tracer, eye, stride);
            let truth: Vec<Hit> = frags.par_iter().map(|f| tracer.exact(*f)).collect();
            for t in techniques {
                let score = score_against(&tracer, *t, &frags, &truth)?;
                rows.push(SweepRow { surface: (*name).to_string(), technique: *t, theta, phi, score });
            }
        }
    }
    Ok(rows)
}

/// A plain-text table of sweep rows, one line each.
#[must_use]
pub fn format_table(rows: &[SweepRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<8} {:<8} {:>6} {:>10} {:>10} {:>8} {:>9}",
        "surface", "method", "theta", "mean_tx", "max_tx", ">1tx", "samples"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:<8} {:<8} {:>6.1} {:>10.4} {:>10.3} {:>7.2}% {:>9.1}",
            r.surface,
            r.technique.name(),
            r.theta,
            r.score.mean_texels,
            r.score.max_texels,
            100.0 * r.score.share_over_one,
            r.score.samples_per_fragment
        );
    }
    s
}
