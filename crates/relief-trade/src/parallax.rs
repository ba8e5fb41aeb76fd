//! Parallax: every technique and step count, at view angles from 0 to 89 degrees, on analytic and
//! procedural surfaces, against the exact intersection; the engines' presets as settings of
//! relief's own techniques.

use glam::Vec3;
use relief_field::procedural::{Bricks, Rocks};
use relief_field::{Edge, HeightField, Surface};
use relief_parallax::measure::{score_against, texel_fragments};
use relief_parallax::{Fragment, Hit, Options, Score, SlopeMap, Technique, Tracer, test_surfaces};
use rayon::prelude::*;

use crate::chart::{Chart, Point};
use crate::report::{Markdown, sig};
use crate::Config;

/// The amplitude of every test surface, in UV units (Bevy's default depth scale is 0.1).
pub const AMPLITUDE: f32 = 0.05;

/// How a setting turns into a technique at one view angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// The same technique at every angle.
    Fixed(Technique),
    /// Godot 4's deep parallax: layers `mix(max, min, |e_z|)` and a UV step **not** divided by
    /// `e_z`, which is relief's occlusion technique on the surface with its amplitude scaled by
    /// `e_z` (scored against the real surface).
    Godot {
        /// Layers when seen head on.
        min_layers: u32,
        /// Layers at grazing angles.
        max_layers: u32,
    },
    /// Unity HDRP: layers angle-linear, `lerp(min, max, acos(e_z) / (pi / 2))`, rounded, then
    /// secant steps: relief's secant technique with that layer count fixed for the angle.
    Hdrp {
        /// Layers when seen head on.
        min_layers: u32,
        /// Layers at grazing angles.
        max_layers: u32,
        /// Secant steps.
        secant_steps: u32,
    },
    /// Iterative parallax mapping without slope information: relief's slope-iter with every
    /// normal `+z` (each step `t <- t + g`), the baseline of the iterated slope form.
    FlatIterated {
        /// Plane steps.
        steps: u32,
    },
}

/// One point on the parallax charts.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// Label, e.g. `pom 8-32` or `Bevy default`.
    pub label: String,
    /// The technique's family (chart series): relief's name, or `preset`.
    pub family: String,
    /// How it is traced.
    pub rule: Rule,
}

impl Setting {
    fn fixed(t: Technique) -> Self {
        let label = match t {
            Technique::Offset | Technique::OffsetLimited | Technique::Slope | Technique::SlopeLimited | Technique::Exact => {
                t.name().to_string()
            }
            Technique::SlopeIterated { steps } => format!("slope-iter {steps}"),
            Technique::Steep { layers } => format!("steep {layers}"),
            Technique::Occlusion { min_layers, max_layers } => format!("pom {min_layers}-{max_layers}"),
            Technique::CurvedRelief { min_layers, max_layers, binary_steps } => {
                format!("curved relief {min_layers}-{max_layers}+{binary_steps}b")
            }
            Technique::Relief { min_layers, max_layers, binary_steps } => {
                format!("relief {min_layers}-{max_layers}+{binary_steps}b")
            }
            Technique::Secant { min_layers, max_layers, secant_steps } => {
                format!("secant {min_layers}-{max_layers}+{secant_steps}s")
            }
            Technique::Cone { max_steps } => format!("cone {max_steps}"),
            Technique::RelaxedCone { cone_steps, binary_steps } => format!("relaxed {cone_steps}+{binary_steps}b"),
            Technique::MaxMip { max_steps } => format!("maxmip {max_steps}"),
        };
        Self { label, family: t.name().into(), rule: Rule::Fixed(t) }
    }

    /// The technique to trace at view `z` (clamped as the tracer clamps it), and the factor on
    /// the amplitude of the surface it is traced on.
    #[must_use]
    pub fn at(&self, view_z: f32) -> (Technique, f32) {
        let z = view_z.clamp(relief_parallax::DEFAULT_MIN_VIEW_Z, 1.0);
        match self.rule {
            Rule::Fixed(t) => (t, 1.0),
            Rule::Godot { min_layers, max_layers } => (Technique::Occlusion { min_layers, max_layers }, z),
            Rule::Hdrp { min_layers, max_layers, secant_steps } => {
                let f = z.acos() / std::f32::consts::FRAC_PI_2;
                let n = (min_layers as f32 + (max_layers as f32 - min_layers as f32) * f).round().max(1.0) as u32;
                (Technique::Secant { min_layers: n, max_layers: n, secant_steps }, 1.0)
            }
            Rule::FlatIterated { steps } => (Technique::SlopeIterated { steps }, 1.0),
        }
    }
}

/// The engines' presets, from their published descriptions (see the report's text).
#[must_use]
pub fn presets() -> Vec<Setting> {
    vec![
        Setting {
            label: "Bevy default".into(),
            family: "preset".into(),
            rule: Rule::Fixed(Technique::Relief { min_layers: 1, max_layers: 16, binary_steps: 5 }),
        },
        Setting { label: "Godot deep 8-32".into(), family: "preset".into(), rule: Rule::Godot { min_layers: 8, max_layers: 32 } },
        Setting {
            label: "LearnOpenGL POM 8-32".into(),
            family: "preset".into(),
            rule: Rule::Fixed(Technique::Occlusion { min_layers: 8, max_layers: 32 }),
        },
        Setting {
            label: "HDRP POM 5-15+3s".into(),
            family: "preset".into(),
            rule: Rule::Hdrp { min_layers: 5, max_layers: 15, secant_steps: 3 },
        },
    ]
}

/// The plane steps of the iterated slope technique in the sweep.
pub const SLOPE_STEPS: [u32; 3] = [2, 4, 8];

/// The view angles at which the slope forms are compared with the plain forms.
pub const SLOPE_ANGLES: [f32; 3] = [45.0, 70.0, 85.0];

/// The pairs compared: each slope form, and the plain form it reduces to with `n = +z`.
pub const SLOPE_PAIRS: [(&str, &str); 5] = [
    ("slope", "offset"),
    ("slope-limit", "limit"),
    ("slope-iter 2", "iter 2"),
    ("slope-iter 4", "iter 4"),
    ("slope-iter 8", "iter 8"),
];

/// One row of the slope comparison: a slope form against its plain form at one angle, on one
/// surface (or `mean` over them).
#[derive(Debug, Clone, PartialEq)]
pub struct SlopeRow {
    /// The surface, or `mean`.
    pub surface: String,
    /// The view angle, degrees.
    pub theta: f32,
    /// The slope form's label.
    pub slope: String,
    /// The plain form's label.
    pub plain: String,
    /// Mean UV error of the slope form, texels.
    pub slope_texels: f64,
    /// Mean UV error of the plain form, texels.
    pub plain_texels: f64,
}

impl SlopeRow {
    /// `slope / plain`: below 1 the slope helps.
    #[must_use]
    pub fn ratio(&self) -> f64 {
        if self.plain_texels > 0.0 { self.slope_texels / self.plain_texels } else { f64::NAN }
    }
}

impl ParallaxStudy {
    /// The slope forms against the plain forms at [`SLOPE_ANGLES`] (the nearest angles
    /// measured), per surface and as the mean over surfaces.
    #[must_use]
    pub fn slope_rows(&self) -> Vec<SlopeRow> {
        let index = |label: &str| self.settings.iter().position(|s| s.label == label);
        let mut out = Vec::new();
        let mut thetas: Vec<f32> = SLOPE_ANGLES.iter().map(|&t| self.nearest_theta(t)).collect();
        thetas.dedup();
        for theta in thetas {
            for (slope, plain) in SLOPE_PAIRS {
                let (Some(a), Some(b)) = (index(slope), index(plain)) else { continue };
                let mut sums = (0.0, 0.0, 0usize);
                for surface in &self.surfaces {
                    let find = |k: usize| self.rows.iter().find(|r| r.setting == k && r.theta == theta && &r.surface == surface);
                    let (Some(ra), Some(rb)) = (find(a), find(b)) else { continue };
                    sums = (sums.0 + ra.score.mean_texels, sums.1 + rb.score.mean_texels, sums.2 + 1);
                    out.push(SlopeRow {
                        surface: surface.clone(),
                        theta,
                        slope: slope.into(),
                        plain: plain.into(),
                        slope_texels: ra.score.mean_texels,
                        plain_texels: rb.score.mean_texels,
                    });
                }
                if sums.2 > 0 {
                    let n = sums.2 as f64;
                    out.push(SlopeRow { surface: "mean".into(), theta, slope: slope.into(), plain: plain.into(), slope_texels: sums.0 / n, plain_texels: sums.1 / n });
                }
            }
        }
        out
    }
}

/// relief's own techniques at the step counts of the sweep.
#[must_use]
pub fn settings(quick: bool) -> Vec<Setting> {
    let layered: &[u32] = if quick { &[8, 32] } else { &[8, 16, 32, 64, 128] };
    let budgets: &[u32] = if quick { &[32, 128] } else { &[16, 32, 64, 128, 256] };
    let relaxed: &[u32] = if quick { &[16] } else { &[4, 8, 16, 32] };
    let mut out = vec![Setting::fixed(Technique::Offset), Setting::fixed(Technique::OffsetLimited)];
    // The lecture's equations with the normal read at the fragment (the tracer's slope map: the
    // central-difference normal map of the surface), beside the n = +z forms above.
    out.push(Setting::fixed(Technique::Slope));
    out.push(Setting::fixed(Technique::SlopeLimited));
    for n in SLOPE_STEPS {
        out.push(Setting::fixed(Technique::SlopeIterated { steps: n }));
        out.push(Setting { label: format!("iter {n}"), family: "iter".into(), rule: Rule::FlatIterated { steps: n } });
    }
    for &n in layered {
        out.push(Setting::fixed(Technique::Steep { layers: n }));
    }
    for name in ["pom", "relief", "secant"] {
        for &n in layered {
            if let Some(t) = Technique::from_name(name, Some(n)) {
                out.push(Setting::fixed(t));
            }
        }
    }
    for &n in budgets {
        out.push(Setting::fixed(Technique::Cone { max_steps: n }));
        out.push(Setting::fixed(Technique::MaxMip { max_steps: n }));
    }
    for &n in relaxed {
        out.push(Setting::fixed(Technique::RelaxedCone { cone_steps: n, binary_steps: 8 }));
    }
    out.extend(presets());
    out
}

/// The test surfaces at size `n`: one analytic, two procedural; all tile.
#[must_use]
pub fn surfaces(n: u32) -> Vec<(&'static str, HeightField)> {
    let mut v = vec![("waves", test_surfaces::waves(n))];
    if let Ok(f) = Bricks::default().generate(n, n) {
        v.push(("bricks", f));
    }
    if let Ok(f) = Rocks::default().generate(n, n) {
        v.push(("rocks", f));
    }
    v
}

/// One measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallaxRow {
    /// The surface.
    pub surface: String,
    /// Index into the settings list.
    pub setting: usize,
    /// View angle from the normal, degrees.
    pub theta: f32,
    /// The score against the exact hits.
    pub score: Score,
    /// Nanoseconds per fragment on one thread (median of runs).
    pub ns_per_fragment: f64,
}

/// The whole sweep.
#[derive(Debug, Clone)]
pub struct ParallaxStudy {
    /// The settings, in chart order.
    pub settings: Vec<Setting>,
    /// View angles, degrees.
    pub thetas: Vec<f32>,
    /// Surfaces measured.
    pub surfaces: Vec<String>,
    /// Field size.
    pub size: u32,
    /// Fragments per surface and angle.
    pub fragments: usize,
    /// Every `stride`-th texel centre is a fragment.
    pub stride: u32,
    /// Every measurement.
    pub rows: Vec<ParallaxRow>,
}

fn time_per_fragment(tracer: &Tracer<'_>, t: Technique, frags: &[Fragment], cfg: &Config) -> f64 {
    // A tenth of the batch time: there are many (setting, angle, surface) cells to time.
    let secs = crate::report::median_per_call(cfg.reps, cfg.batch_secs / 10.0, || {
        for f in frags {
            std::hint::black_box(tracer.trace_or_exact(t, std::hint::black_box(*f)));
        }
    });
    secs * 1e9 / frags.len().max(1) as f64
}

/// Runs the sweep.
#[must_use]
pub fn measure(cfg: &Config) -> ParallaxStudy {
    let settings = settings(cfg.quick);
    let mut rows = Vec::new();
    let mut names = Vec::new();
    let mut fragments = 0;
    let options = Options::default();
    for (name, field) in surfaces(cfg.parallax_size) {
        let Ok(surface) = Surface::new(field, AMPLITUDE, Edge::Wrap) else { continue };
        let Ok(mut tracer) = Tracer::new(&surface, options) else { continue };
        tracer.prepare_all();
        let mut flat = tracer.clone();
        if let Ok(map) = SlopeMap::new(1, 1, vec![Vec3::Z]) {
            flat.set_slope_map(map);
        }
        names.push(name.to_string());
        for &theta in &cfg.thetas {
            // Azimuth 30 degrees: not along a grid axis, so no technique gets a lucky alignment.
            let eye: Vec3 = Fragment::eye_from_angles(theta, 30.0);
            let frags = texel_fragments(&tracer, eye, cfg.parallax_stride);
            fragments = frags.len();
            let truth: Vec<Hit> = frags.par_iter().map(|f| tracer.exact(*f)).collect();
            for (k, s) in settings.iter().enumerate() {
                let (t, scale) = s.at(eye.z);
                let scaled;
                let scaled_tracer;
                let tr = if matches!(s.rule, Rule::FlatIterated { .. }) {
                    &flat
                } else if scale == 1.0 {
                    &tracer
                } else {
                    scaled = Surface::new(surface.field.clone(), AMPLITUDE * scale, Edge::Wrap)
                        .expect("a smaller positive amplitude is valid");
                    scaled_tracer = Tracer::new(&scaled, options).expect("default options are valid");
                    &scaled_tracer
                };
                let Ok(score) = score_against(tr, t, &frags, &truth) else { continue };
                let ns = time_per_fragment(tr, t, &frags, cfg);
                rows.push(ParallaxRow { surface: name.into(), setting: k, theta, score, ns_per_fragment: ns });
            }
        }
    }
    ParallaxStudy { settings, thetas: cfg.thetas.clone(), surfaces: names, size: cfg.parallax_size, fragments, stride: cfg.parallax_stride, rows }
}

/// Averages over surfaces at one angle, per setting.
#[derive(Debug, Clone, PartialEq)]
pub struct AtAngle {
    /// Index into the settings.
    pub setting: usize,
    /// Mean over surfaces of the mean UV error, texels.
    pub mean_texels: f64,
    /// Worst surface's mean UV error, texels.
    pub worst_mean_texels: f64,
    /// Largest error anywhere, texels.
    pub max_texels: f64,
    /// Mean share of fragments more than a texel off (skipped features).
    pub skipped: f64,
    /// Mean samples per fragment.
    pub samples: f64,
    /// Mean nanoseconds per fragment.
    pub ns: f64,
}

impl ParallaxStudy {
    /// The angle of the sweep nearest to `theta`.
    #[must_use]
    pub fn nearest_theta(&self, theta: f32) -> f32 {
        self.thetas.iter().copied().min_by(|a, b| (a - theta).abs().total_cmp(&(b - theta).abs())).unwrap_or(theta)
    }

    /// Every setting averaged over the surfaces at the sweep's angle nearest to `theta`.
    #[must_use]
    pub fn at_angle(&self, theta: f32) -> Vec<AtAngle> {
        let th = self.nearest_theta(theta);
        (0..self.settings.len())
            .filter_map(|k| {
                let r: Vec<&ParallaxRow> = self.rows.iter().filter(|r| r.setting == k && r.theta == th).collect();
                if r.is_empty() {
                    return None;
                }
                let n = r.len() as f64;
                Some(AtAngle {
                    setting: k,
                    mean_texels: r.iter().map(|r| r.score.mean_texels).sum::<f64>() / n,
                    worst_mean_texels: r.iter().map(|r| r.score.mean_texels).fold(0.0, f64::max),
                    max_texels: r.iter().map(|r| r.score.max_texels).fold(0.0, f64::max),
                    skipped: r.iter().map(|r| r.score.share_over_one).sum::<f64>() / n,
                    samples: r.iter().map(|r| r.score.samples_per_fragment).sum::<f64>() / n,
                    ns: r.iter().map(|r| r.ns_per_fragment).sum::<f64>() / n,
                })
            })
            .collect()
    }
}

fn pareto_chart(study: &ParallaxStudy, theta: f32, time: bool) -> Chart {
    let th = study.nearest_theta(theta);
    Chart {
        file: format!("parallax_{}_{}.png", if time { "time" } else { "samples" }, th as u32),
        title: format!(
            "Parallax at {th}°: mean UV error vs {} ({} surfaces, {}^2)",
            if time { "time" } else { "samples" },
            study.surfaces.len(),
            study.size
        ),
        x_label: if time { "ns per fragment, one CPU thread".into() } else { "texture samples per fragment".into() },
        y_label: "mean UV error vs exact hit (texels; below 1e-5 drawn at 1e-5)".into(),
        log_x: true,
        log_y: true,
        points: study
            .at_angle(th)
            .iter()
            .map(|a| {
                let s = &study.settings[a.setting];
                Point { series: s.family.clone(), label: s.label.clone(), x: if time { a.ns } else { a.samples }, y: a.mean_texels }
            })
            .collect(),
        pareto: true,
        lines: false,
    }
}

fn angle_chart(study: &ParallaxStudy, labels: &[&str]) -> Chart {
    let mut points = Vec::new();
    for (k, s) in study.settings.iter().enumerate() {
        if !labels.contains(&s.label.as_str()) {
            continue;
        }
        for &th in &study.thetas {
            let a = study.at_angle(th);
            if let Some(a) = a.iter().find(|a| a.setting == k) {
                points.push(Point { series: s.label.clone(), label: String::new(), x: f64::from(th), y: a.mean_texels });
            }
        }
    }
    Chart {
        file: "parallax_angle.png".into(),
        title: "Parallax: mean UV error by view angle".into(),
        x_label: "view angle from the normal (degrees)".into(),
        y_label: "mean UV error vs exact hit (texels; below 1e-5 drawn at 1e-5)".into(),
        log_x: false,
        log_y: true,
        points,
        pareto: false,
        lines: true,
    }
}

/// The charts of the section.
#[must_use]
pub fn charts(study: &ParallaxStudy) -> Vec<Chart> {
    let lines = ["offset", "steep 32", "pom 8-32", "relief 8-32+6b", "secant 8-32+3s", "cone 128", "maxmip 128", "relaxed 16+8b", "Bevy default", "Godot deep 8-32", "HDRP POM 5-15+3s"];
    vec![pareto_chart(study, 70.0, false), pareto_chart(study, 70.0, true), angle_chart(study, &lines)]
}

/// Writes the section.
pub fn write(md: &mut Markdown, study: &ParallaxStudy, charts: &[Chart]) {
    md.section("Parallax");
    md.para(&format!(
        "Surfaces: {} (`waves` is the analytic test surface of relief-parallax, `bricks` and `rocks` are relief-field's \
         procedural generators with their default parameters), {}^2 texels, amplitude {AMPLITUDE} UV, tiled. View azimuth 30°, \
         view angles {:?}° from the normal; {} fragments (every {}-th texel centre) per surface and angle. UV error is the distance \
         from the exact first intersection with the bilinear surface (relief-parallax's f64 cell-by-cell solve), in texels. \
         *Skipped* is the share of fragments more than one texel off (a feature stepped over). Samples are texture samples \
         (bilinear samples or texel fetches) per fragment as the technique counts them; time is one CPU thread, the median of \
         repeated runs over all fragments.",
        study.surfaces.join(", "),
        study.size,
        study.thetas,
        study.fragments,
        study.stride,
    ));
    md.para(
        "Presets, re-implemented from the engines' published descriptions as settings of relief's own techniques: \
         **Bevy default** = relief mapping, layers `mix(16, 1, |e_z|)` (our relief with 1 to 16 layers), 5 bisection steps \
         (`DEFAULT_RELIEF_MAPPING`, `max_parallax_layer_count = 16`). **Godot deep 8-32** = Godot 4's deep parallax with \
         min/max layers 8 and 32 (its defaults): layers `mix(max, min, |e_z|)`, POM interpolation, and a UV step that is *not* \
         divided by `e_z` — traced as our POM on the surface with its amplitude scaled by `e_z`, scored against the real surface. \
         **LearnOpenGL POM 8-32** = the tutorial's 8 to 32 layers by `|e_z|`, with the division by `e_z`: exactly our POM 8-32. \
         **HDRP POM 5-15+3s** = HDRP's pixel displacement: layers angle-linear `lerp(min, max, acos(e_z) / (π/2))` with the Lit \
         material's minimum and maximum steps 5 and 15 (the defaults of its `_PPDMinSamples` and `_PPDMaxSamples` properties; rounded to the nearest count), then 3 secant steps (HDRP's early exit at \
         |Δ| <= 0.01 is not reproduced, so the count is an upper bound).",
    );
    let th = study.nearest_theta(70.0);
    for c in charts {
        md.image(&c.title, &c.file);
    }
    md.subsection(&format!("At {th}°, averaged over the surfaces"));
    let mut rows: Vec<AtAngle> = study.at_angle(th);
    rows.sort_by(|a, b| a.samples.total_cmp(&b.samples));
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|a| {
            vec![
                study.settings[a.setting].label.clone(),
                sig(a.mean_texels, 3),
                sig(a.worst_mean_texels, 3),
                sig(a.max_texels, 3),
                format!("{:.2}%", 100.0 * a.skipped),
                sig(a.samples, 3),
                sig(a.ns, 3),
            ]
        })
        .collect();
    md.table(
        &["setting", "mean UV error (texels)", "worst surface mean", "max (texels)", "skipped", "samples/fragment", "ns/fragment"],
        &table,
    );
    md.subsection("Slope information: the lecture's normal against n = +z");
    md.para(
        "The lecture's `p = o + (n_z h / (n . v)) v` and `p_xy = n_z h v_xy` read the normal `n` at `o`; with `n = +z` they \
         are Kaneko's offset mapping and Welsh's offset limiting (`offset`, `limit`). `slope` and `slope-limit` read `n` from the \
         surface's central-difference normal map (Premecz 2006, \"parallax mapping with slope information\" in Szirmay-Kalos \
         and Umenhoffer's 2008 survey); `slope-iter N` repeats the plane step N times from the point found, and `iter N` is the \
         same iteration with `n = +z` (plain iterative parallax mapping, `t <- t + g`). Mean UV error in texels; the ratio is \
         slope over plain (below 1: the slope helps).",
    );
    let slope: Vec<Vec<String>> = study
        .slope_rows()
        .iter()
        .map(|r| vec![format!("{}", r.theta), r.surface.clone(), format!("{} vs {}", r.slope, r.plain), sig(r.slope_texels, 3), sig(r.plain_texels, 3), sig(r.ratio(), 3)])
        .collect();
    md.table(&["theta", "surface", "pair", "slope form (texels)", "plain form (texels)", "ratio"], &slope);
    let raw: Vec<Vec<String>> = study
        .rows
        .iter()
        .map(|r| {
            vec![
                r.surface.clone(),
                study.settings[r.setting].label.clone(),
                format!("{}", r.theta),
                sig(r.score.mean_texels, 3),
                sig(r.score.max_texels, 3),
                format!("{:.2}%", 100.0 * r.score.share_over_one),
                sig(r.score.samples_per_fragment, 3),
                sig(r.ns_per_fragment, 3),
            ]
        })
        .collect();
    md.folded_table(
        "Every surface, setting and angle",
        &["surface", "setting", "theta", "mean (texels)", "max (texels)", "skipped", "samples/fragment", "ns/fragment"],
        &raw,
    );
}
