//! Parallax on curved surfaces: each technique's UV error on a bumpy sphere and torus (relief-truth's
//! `curved` ground truth: the displaced mesh ray-traced with obvhs), beside its error on the plane
//! at the same view angle, and how often the true view leaves the relief (a silhouette that a
//! per-pixel technique, which assumes a flat surface, cannot show).

use relief_field::procedural::SplitMix64;
use relief_field::{Edge, Surface};
use relief_parallax::{CurvedRelief, Fragment, Options, Quadric, Technique, Tracer};
use relief_truth::curved::{Curved, CurvedSample, CurvedTruth, wrapped_texel_error};
use relief_truth::{SphereMapping, TorusMapping};

use crate::Config;
use crate::parallax::{AMPLITUDE, ParallaxStudy, Rule, settings, surfaces};
use crate::report::{Markdown, sig};

/// The view angles of the curved study, degrees.
pub const THETAS: [f32; 3] = [45.0, 70.0, 85.0];

/// One cell: a setting on one base surface at one angle, averaged over the study's fields.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvedRow {
    /// `"sphere"` or `"torus"`.
    pub base: &'static str,
    /// Index into [`CurvedStudy::settings`].
    pub setting: usize,
    /// View angle from the normal, degrees.
    pub theta: f32,
    /// Mean UV error against the ray-traced hit, texels, over samples whose ray meets the relief.
    pub mean_texels: f64,
    /// Share of those samples more than a texel off.
    pub over_one: f64,
    /// Share of all visible samples where the technique's verdict (drawn or discarded) is the
    /// truth's (the ray meets the relief or leaves it).
    pub silhouette_agreement: f64,
}

/// How a setting traces: a plane technique given the fragment's eye, or curved relief mapping
/// given the eye and the surface's quadric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// A technique of the plane study, blind to curvature.
    Flat(Technique),
    /// [`Tracer::trace_curved`] with the quadric of the drawn shell at the fragment.
    Curved(CurvedRelief),
}

/// One measured setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The label (the plane study's, for flat techniques, so the plane's figure can be looked up).
    pub label: String,
    /// How it traces.
    pub method: Method,
}

/// The curved study.
#[derive(Debug, Clone)]
pub struct CurvedStudy {
    /// The settings measured: the exact flat trace, the plane study's fixed ones, curved relief.
    pub settings: Vec<Entry>,
    /// Field size (square).
    pub size: u32,
    /// Fields averaged over.
    pub surfaces: Vec<String>,
    /// Samples asked for per field, base and angle (hidden ones are skipped).
    pub samples: usize,
    /// Rows.
    pub rows: Vec<CurvedRow>,
    /// Per base and angle: the share of visible samples whose ray leaves the relief unmet.
    pub silhouettes: Vec<(&'static str, f32, f64)>,
}

/// The bases: the unit-equator sphere (samples within 45 degrees of its equator, where the UV
/// stretch is under 30%) and the unit-outer-equator torus (everywhere: its inner side is a saddle).
fn bases() -> [(Curved, (f32, f32)); 2] {
    [
        (Curved::Sphere(SphereMapping::UNIT_EQUATOR), (0.25, 0.75)),
        (Curved::Torus(TorusMapping::UNIT_OUTER_EQUATOR), (0.0, 1.0)),
    ]
}

/// The settings: the exact trace of the flat field (so the table shows what curvature alone
/// costs), every fixed setting of the plane study, and curved relief mapping with the plane
/// study's relief settings.
fn curved_settings(quick: bool) -> Vec<Entry> {
    let mut out = vec![Entry { label: "exact (flat)".into(), method: Method::Flat(Technique::Exact) }];
    let mut curved = Vec::new();
    for s in settings(quick) {
        let Rule::Fixed(t) = s.rule else { continue };
        if let Technique::Relief { min_layers, max_layers, binary_steps } = t {
            curved.push(Entry {
                label: format!("curved {}", s.label),
                method: Method::Curved(CurvedRelief { min_layers, max_layers, binary_steps }),
            });
        }
        out.push(Entry { label: s.label, method: Method::Flat(t) });
    }
    out.extend(curved);
    out
}

/// Runs the curved study.
#[must_use]
pub fn measure(cfg: &Config) -> CurvedStudy {
    let settings = curved_settings(cfg.quick);
    let size = cfg.parallax_size;
    let samples = cfg.horizon_samples;
    let mut names = Vec::new();
    // Per cell: error sum, over-one count, scored samples, agreeing verdicts, visible samples.
    let mut sums: Vec<(f64, f64, usize, usize, usize)> = vec![(0.0, 0.0, 0, 0, 0); 2 * THETAS.len() * settings.len()];
    let mut sil: Vec<(usize, usize)> = vec![(0, 0); 2 * THETAS.len()];
    for (name, field) in surfaces(size) {
        let Ok(surface) = Surface::new(field, AMPLITUDE, Edge::Wrap) else { continue };
        let Ok(mut tracer) = Tracer::new(&surface, Options::default()) else { continue };
        tracer.prepare_all();
        names.push(name.to_string());
        for (b, (base, band)) in bases().into_iter().enumerate() {
            let Ok(truth) = CurvedTruth::new(&surface, base) else { continue };
            for (a, &theta) in THETAS.iter().enumerate() {
                let mut rng = SplitMix64::new(cfg.seed ^ (b as u64 * 7919 + a as u64 * 104_729));
                let views = truth.samples(theta, samples, band, &mut rng);
                let cell = b * THETAS.len() + a;
                sil[cell].0 += views.iter().filter(|s| s.truth.is_none()).count();
                sil[cell].1 += views.len();
                for (k, s) in settings.iter().enumerate() {
                    let sum = &mut sums[cell * settings.len() + k];
                    for v in &views {
                        let Some((drawn, e)) = trace(&tracer, s.method, v, size) else { continue };
                        sum.4 += 1;
                        sum.3 += usize::from(drawn == v.truth.is_some());
                        if let Some(e) = e {
                            sum.0 += e;
                            sum.1 += f64::from(u8::from(e > 1.0));
                            sum.2 += 1;
                        }
                    }
                }
            }
        }
    }
    let mut rows = Vec::new();
    for (b, (base, _)) in bases().into_iter().enumerate() {
        for (a, &theta) in THETAS.iter().enumerate() {
            for k in 0..settings.len() {
                let (e, over, n, agree, all) = sums[(b * THETAS.len() + a) * settings.len() + k];
                if n > 0 {
                    rows.push(CurvedRow {
                        base: base.name(),
                        setting: k,
                        theta,
                        mean_texels: e / n as f64,
                        over_one: over / n as f64,
                        silhouette_agreement: agree as f64 / all.max(1) as f64,
                    });
                }
            }
        }
    }
    let silhouettes = bases()
        .into_iter()
        .enumerate()
        .flat_map(|(b, (base, _))| {
            THETAS.iter().enumerate().map(move |(a, &theta)| (b, a, base.name(), theta))
        })
        .map(|(b, a, name, theta)| {
            let (miss, all) = sil[b * THETAS.len() + a];
            (name, theta, if all > 0 { miss as f64 / all as f64 } else { 0.0 })
        })
        .collect();
    CurvedStudy { settings, size, surfaces: names, samples, rows, silhouettes }
}

/// Traces view `v` with `method`: whether the fragment is drawn (not discarded) and, when it is
/// and the ray truly meets the relief, the texels between the two hits; `None` when the technique
/// cannot run.
pub fn trace(tracer: &Tracer<'_>, method: Method, v: &CurvedSample, size: u32) -> Option<(bool, Option<f64>)> {
    let uv = glam::Vec2::new(v.uv.x.rem_euclid(1.0), v.uv.y.rem_euclid(1.0));
    let frag = Fragment::new(uv, v.eye);
    let hit = match method {
        Method::Flat(t) => tracer.try_trace(t, frag).ok()?,
        Method::Curved(p) => tracer.trace_curved(frag, Quadric::from_curvature(v.curvature, v.stretch), p),
    };
    // Back to the sample's UV period, so the comparison is the shortest way round.
    let err = match (hit.discarded, v.truth) {
        (false, Some(truth)) => Some(wrapped_texel_error(hit.uv, truth, size, size)),
        _ => None,
    };
    Some((!hit.discarded, err))
}

/// Writes the curved section, beside the plane study's figures.
pub fn write(md: &mut Markdown, study: &CurvedStudy, plane: &ParallaxStudy) {
    md.section("Parallax on curved surfaces");
    md.para(&format!(
        "The plane study's fields ({}), {}^2 texels, amplitude {AMPLITUDE} UV, wrapped around a sphere (radius 1/π, the field \
         twice around: one UV unit is one unit of length at the equator; samples within 45° of the equator) and a torus (tube \
         circumference 1, ring 4 at the outer equator; everywhere, its inner side a saddle). The drawn surface is the base \
         lifted by the amplitude, the relief carved into it (relief's top reference plane). Ground truth: relief-truth's \
         `curved`, the displaced mesh in an obvhs BVH; each sample is a random fragment seen from `θ` off its normal at a \
         random azimuth, and the truth is the UV where that ray first meets the relief. Each technique is given the eye \
         vector a renderer computes at the fragment (the tangent frame, each axis scaled by the UV stretch) and traces the \
         field as if it were flat. {} samples per field, base and angle; cells are means over the fields, in texels; *plane* \
         is the plane study at the same angle (its fragments, same fields). *exact (flat)* is the exact trace of the flat \
         field: what the flat assumption alone costs. *curved relief* is relief mapping against the drawn shell's local \
         quadric (Oliveira & Policarpo 2005, relief-parallax's `trace_curved`), which discards fragments whose ray leaves \
         the relief; its error is over the samples it draws.",
        study.surfaces.join(", "),
        study.size,
        study.samples
    ));
    let mut header = vec!["setting".to_string()];
    for th in THETAS {
        header.push(format!("plane {th}°"));
        header.push(format!("sphere {th}°"));
        header.push(format!("torus {th}°"));
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut rows = Vec::new();
    for (k, s) in study.settings.iter().enumerate() {
        let mut row = vec![s.label.clone()];
        for th in THETAS {
            let on_plane = plane
                .at_angle(th)
                .into_iter()
                .find(|a| plane.settings[a.setting].label == s.label && (plane.nearest_theta(th) - th).abs() < 0.5)
                .map_or_else(|| "-".to_string(), |a| sig(a.mean_texels, 3));
            row.push(on_plane);
            for base in ["sphere", "torus"] {
                let cell = study.rows.iter().find(|r| r.setting == k && r.theta == th && r.base == base);
                row.push(cell.map_or_else(|| "-".to_string(), |r| sig(r.mean_texels, 3)));
            }
        }
        rows.push(row);
    }
    md.table(&header, &rows);
    md.para(
        "Silhouette verdicts: the share of visible samples where a setting draws the fragment exactly when the true ray \
         meets the relief (a flat technique draws every fragment, so it agrees only where the ray meets the relief).",
    );
    let mut header = vec!["setting".to_string()];
    for th in THETAS {
        header.push(format!("sphere {th}°"));
        header.push(format!("torus {th}°"));
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let rows: Vec<Vec<String>> = study
        .settings
        .iter()
        .enumerate()
        .filter(|(_, s)| s.label == "exact (flat)" || matches!(s.method, Method::Curved(_)))
        .map(|(k, s)| {
            let mut row = vec![s.label.clone()];
            for th in THETAS {
                for base in ["sphere", "torus"] {
                    let cell = study.rows.iter().find(|r| r.setting == k && r.theta == th && r.base == base);
                    row.push(cell.map_or_else(|| "-".to_string(), |r| format!("{:.1}%", 100.0 * r.silhouette_agreement)));
                }
            }
            row
        })
        .collect();
    md.table(&header, &rows);
    let sil: Vec<String> = study
        .silhouettes
        .iter()
        .map(|(b, th, share)| format!("{b} at {th}°: {:.1}%", 100.0 * share))
        .collect();
    md.para(&format!(
        "Silhouettes: the share of visible samples whose ray leaves the relief without meeting it (the background shows \
         there; a per-pixel technique draws relief instead): {}.",
        sil.join(", ")
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flat assumption costs nothing on the plane and something on the sphere, more at
    /// grazing angles; the offset methods stay worse than exact tracing there too.
    #[test]
    fn curvature_costs_the_flat_trace_more_at_grazing_angles() {
        let cfg = Config { parallax_size: 32, horizon_samples: 150, ..Config::tiny() };
        let study = measure(&cfg);
        let get = |base: &str, label: &str, th: f32| {
            let k = study.settings.iter().position(|s| s.label == label).expect(label);
            study.rows.iter().find(|r| r.base == base && r.setting == k && r.theta == th).expect("row").mean_texels
        };
        for base in ["sphere", "torus"] {
            eprintln!(
                "{base}: exact (flat) {:.3} / {:.3} / {:.3} texels at 45/70/85; offset {:.3} / {:.3}",
                get(base, "exact (flat)", 45.0),
                get(base, "exact (flat)", 70.0),
                get(base, "exact (flat)", 85.0),
                get(base, "offset", 45.0),
                get(base, "offset", 70.0)
            );
            assert!(get(base, "exact (flat)", 45.0) > 0.005, "{base}: curvature must show");
            assert!(get(base, "exact (flat)", 85.0) > get(base, "exact (flat)", 45.0), "{base}");
            assert!(get(base, "offset", 70.0) > get(base, "exact (flat)", 70.0), "{base}");
        }
        assert!(study.rows.iter().all(|r| r.mean_texels.is_finite() && (0.0..=1.0).contains(&r.over_one)));
        // Curved relief mapping knows the curvature: closer to the truth than its flat twin on the
        // sphere at 70 degrees, and right about far more silhouettes at 85.
        let agree = |base: &str, label: &str, th: f32| {
            let k = study.settings.iter().position(|s| s.label == label).expect(label);
            study.rows.iter().find(|r| r.base == base && r.setting == k && r.theta == th).expect("row").silhouette_agreement
        };
        let flat = study.settings.iter().find(|s| s.label.starts_with("relief ")).expect("a relief setting").label.clone();
        let curved = format!("curved {flat}");
        eprintln!(
            "sphere 70: {flat} {:.3}, {curved} {:.3}; agreement at 85: {:.3} vs {:.3}",
            get("sphere", &flat, 70.0),
            get("sphere", &curved, 70.0),
            agree("sphere", &flat, 85.0),
            agree("sphere", &curved, 85.0)
        );
        assert!(get("sphere", &curved, 70.0) < get("sphere", &flat, 70.0));
        assert!(agree("sphere", &curved, 85.0) > agree("sphere", &flat, 85.0) + 0.3);
        let sil = |b: &str, th: f32| study.silhouettes.iter().find(|s| s.0 == b && s.1 == th).unwrap().2;
        eprintln!("silhouettes: {:?}", study.silhouettes);
        assert!(sil("sphere", 85.0) > sil("sphere", 45.0));
    }
}
