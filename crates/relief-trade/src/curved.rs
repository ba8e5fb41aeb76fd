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
    /// Pictures of the sphere's limb: ray-traced, curved relief, flat relief.
    pub pictures: Option<Pictures>,
}

/// A grazing view of the bumpy sphere's limb, coloured by the height each pixel's ray lands on:
/// the ray-traced truth, curved relief mapping and plain relief mapping (the same setting), with
/// FLIP against the truth.
#[derive(Debug, Clone)]
pub struct Pictures {
    /// The setting both techniques use.
    pub label: String,
    /// Ray-traced through the displaced mesh.
    pub truth: relief_render::RgbaImage,
    /// Curved relief mapping (discarded pixels show the background).
    pub curved: relief_render::RgbaImage,
    /// Relief mapping as if the surface were flat.
    pub flat: relief_render::RgbaImage,
    /// FLIP mean of `curved` and of `flat` against `truth`.
    pub flip: (f32, f32),
    /// Share of shell pixels whose true ray shows the background: truth, curved, flat.
    pub background: (f64, f64, f64),
}

impl Pictures {
    /// The file names the report refers to, with their pictures.
    #[must_use]
    pub fn files(&self) -> [(&'static str, &relief_render::RgbaImage); 3] {
        [("curved_truth.png", &self.truth), ("curved_relief.png", &self.curved), ("curved_flat.png", &self.flat)]
    }
}

const BACKGROUND: [u8; 4] = [20, 20, 30, 255];

/// The relief's colour at `uv`: relief-testkit's height ramp.
fn color_at(surface: &Surface, uv: glam::Vec2) -> [u8; 4] {
    let h = surface.field.sample_bilinear(glam::Vec2::new(uv.x.rem_euclid(1.0), uv.y.rem_euclid(1.0)), surface.edge);
    relief_testkit::height_color(h)
}

/// The limb pictures of `surface` on the unit-equator sphere, `size` pixels square.
fn pictures(surface: &Surface, tracer: &Tracer<'_>, setting: &Entry, size: u32) -> Option<Pictures> {
    let Method::Curved(params) = setting.method else { return None };
    let truth = CurvedTruth::new(surface, Curved::Sphere(SphereMapping::UNIT_EQUATOR)).ok()?;
    // An eye 1.5 from the centre, looking past the sphere's right limb along the equator: the
    // limb's fragments are seen at up to 90 degrees.
    let eye = glam::Vec3::new(0.0, -1.5, 0.05);
    let target = glam::Vec3::new(0.33, 0.0, 0.0);
    let forward = (target - eye).normalize();
    let right = forward.cross(glam::Vec3::Z).normalize();
    let up = right.cross(forward);
    let half = (12.0f32).to_radians().tan();
    let flat = Technique::Relief { min_layers: params.min_layers, max_layers: params.max_layers, binary_steps: params.binary_steps };
    let (mut t_img, mut c_img, mut f_img) = (Vec::new(), Vec::new(), Vec::new());
    let (mut shell, mut bg) = (0usize, [0usize; 3]);
    for y in 0..size {
        for x in 0..size {
            let sx = (2.0 * (x as f32 + 0.5) / size as f32 - 1.0) * half;
            let sy = (1.0 - 2.0 * (y as f32 + 0.5) / size as f32) * half;
            let d = forward + right * sx + up * sy;
            let Some(v) = truth.pixel(eye, d) else {
                for img in [&mut t_img, &mut c_img, &mut f_img] {
                    img.extend_from_slice(&BACKGROUND);
                }
                continue;
            };
            shell += 1;
            let uv = glam::Vec2::new(v.uv.x.rem_euclid(1.0), v.uv.y.rem_euclid(1.0));
            let frag = Fragment::new(uv, v.eye);
            let t = v.truth.map_or(BACKGROUND, |h| color_at(surface, h));
            let c = tracer.trace_curved(frag, Quadric::from_curvature(v.curvature, v.stretch), params);
            let c = if c.discarded { BACKGROUND } else { color_at(surface, c.uv) };
            let f = tracer.try_trace(flat, frag).map_or(BACKGROUND, |h| color_at(surface, h.uv));
            for (k, (img, px)) in [(&mut t_img, t), (&mut c_img, c), (&mut f_img, f)].into_iter().enumerate() {
                bg[k] += usize::from(px == BACKGROUND);
                img.extend_from_slice(&px);
            }
        }
    }
    let image = |p: Vec<u8>| relief_render::RgbaImage::new(size, size, p).ok();
    let (truth_img, curved_img, flat_img) = (image(t_img)?, image(c_img)?, image(f_img)?);
    let flip = |a: &relief_render::RgbaImage| relief_testkit::Flip::compare(&truth_img, a).map(|f| f.mean()).unwrap_or(f32::NAN);
    let share = |n: usize| n as f64 / shell.max(1) as f64;
    Some(Pictures {
        label: setting.label.clone(),
        flip: (flip(&curved_img), flip(&flat_img)),
        background: (share(bg[0]), share(bg[1]), share(bg[2])),
        truth: truth_img,
        curved: curved_img,
        flat: flat_img,
    })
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
    let mut pics = None;
    // Per cell: error sum, over-one count, scored samples, agreeing verdicts, visible samples.
    let mut sums: Vec<(f64, f64, usize, usize, usize)> = vec![(0.0, 0.0, 0, 0, 0); 2 * THETAS.len() * settings.len()];
    let mut sil: Vec<(usize, usize)> = vec![(0, 0); 2 * THETAS.len()];
    for (name, field) in surfaces(size) {
        let Ok(surface) = Surface::new(field, AMPLITUDE, Edge::Wrap) else { continue };
        let Ok(mut tracer) = Tracer::new(&surface, Options::default()) else { continue };
        tracer.prepare_all();
        names.push(name.to_string());
        if name == "rocks" {
            let best = settings.iter().rev().find(|s| matches!(s.method, Method::Curved(_)) && !s.label.contains("Bevy"));
            pics = best.and_then(|s| pictures(&surface, &tracer, s, (if cfg.quick { 128 } else { 256 }).min(cfg.parallax_size * 4)));
        }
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
    CurvedStudy { settings, size, surfaces: names, samples, rows, silhouettes, pictures: pics }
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
    if let Some(p) = &study.pictures {
        md.para(&format!(
            "A grazing view of the rocks sphere's limb, each pixel coloured by the height its ray lands on: ray-traced \
             (`curved_truth.png`), {0} (`curved_relief.png`) and the same relief mapping as if the surface were flat \
             (`curved_flat.png`). FLIP mean against the truth: curved {1:.4}, flat {2:.4}. Pixels of the drawn shell \
             that show the background: {3:.1}% ray-traced, {4:.1}% curved, {5:.1}% flat.",
            p.label,
            p.flip.0,
            p.flip.1,
            100.0 * p.background.0,
            100.0 * p.background.1,
            100.0 * p.background.2
        ));
        md.image("ray-traced limb", "curved_truth.png");
        md.image("curved relief limb", "curved_relief.png");
        md.image("flat relief limb", "curved_flat.png");
    }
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
        let p = study.pictures.as_ref().expect("the limb pictures");
        eprintln!("pictures: FLIP curved {:.4} flat {:.4}; background {:?}", p.flip.0, p.flip.1, p.background);
        assert!(p.flip.0 < p.flip.1, "curved relief must look more like the ray-traced limb");
        assert!(p.background.0 > 0.0 && p.background.1 > 0.0 && p.background.2 == 0.0, "{:?}", p.background);
        let sil = |b: &str, th: f32| study.silhouettes.iter().find(|s| s.0 == b && s.1 == th).unwrap().2;
        eprintln!("silhouettes: {:?}", study.silhouettes);
        assert!(sil("sphere", 85.0) > sil("sphere", 45.0));
    }
}
