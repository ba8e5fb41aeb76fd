//! Height to normal: every filter against the analytic normal, against speed.

use relief_field::Surface;
use relief_normal::analytic::Analytic;
use relief_normal::{Filter, NormalOptions, normal_map};

use crate::chart::{Chart, Point};
use crate::report::{Markdown, median_per_call, sig};
use crate::Config;

/// One filter on one field at one size.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalRow {
    /// The analytic field.
    pub field: String,
    /// Width = height.
    pub size: u32,
    /// The filter.
    pub filter: Filter,
    /// RMS angle from the analytic normal, degrees.
    pub rms_deg: f64,
    /// Largest angle, degrees.
    pub max_deg: f64,
    /// Millions of texels per second, one thread (median of batches).
    pub mpix_per_s: f64,
}

/// The amplitude of the fields: slopes up to about 0.6 on the 4-period waves.
pub const AMPLITUDE: f32 = 0.05;

/// Measures every filter on the analytic fields at the configured sizes.
#[must_use]
pub fn measure(cfg: &Config) -> Vec<NormalRow> {
    let fields = [Analytic::SinSin { frequency: 4.0 }, Analytic::Gaussian { sigma: 0.1 }];
    let mut rows = Vec::new();
    for &size in &cfg.normal_sizes {
        for field in fields {
            let Ok(surface) = Surface::new(field.field(size, size), AMPLITUDE, field.edge()) else { continue };
            for filter in Filter::ALL {
                let opts = NormalOptions { filter, ..NormalOptions::default() };
                let map = normal_map(&surface, &opts);
                // Clamped fields: skip the border, where a wide filter reads extruded texels.
                let margin = if matches!(field.edge(), relief_field::Edge::Wrap) { 0 } else { filter.radius() as u32 + 1 };
                let (rms, max) = field.angle_error(&surface, &map, margin);
                let secs = median_per_call(cfg.reps, cfg.batch_secs, || {
                    std::hint::black_box(normal_map(&surface, &opts));
                });
                rows.push(NormalRow {
                    field: field.name(),
                    size,
                    filter,
                    rms_deg: rms,
                    max_deg: max,
                    mpix_per_s: f64::from(size) * f64::from(size) / secs / 1e6,
                });
            }
        }
    }
    rows
}

/// The Pareto chart: speed on x, RMS error on y, one series per field and size.
#[must_use]
pub fn chart(rows: &[NormalRow]) -> Chart {
    Chart {
        file: "normal_pareto.png".into(),
        title: "Height to normal: RMS angular error vs speed".into(),
        x_label: "MPixel/s (one thread, higher is cheaper)".into(),
        y_label: "RMS angle from analytic normal (degrees)".into(),
        log_x: true,
        log_y: true,
        points: rows
            .iter()
            .map(|r| Point {
                series: format!("{} {}^2", r.field, r.size),
                label: r.filter.name().into(),
                // Cost grows to the left: plot time per pixel so that cheaper is left, as elsewhere.
                x: r.mpix_per_s,
                y: r.rms_deg,
            })
            .collect(),
        pareto: false,
        lines: false,
    }
}

/// Writes the section.
pub fn write(md: &mut Markdown, rows: &[NormalRow]) {
    md.section("Height to normal");
    md.para(&format!(
        "Each filter of relief-normal turns the analytic fields (sampled at texel centres, amplitude {AMPLITUDE} UV) into a \
         normal map; the error is the angle to the exact normal of the formula at every texel centre (clamped fields skip a \
         border of the filter's radius + 1). Speed is `normal_map` on one thread, the median of repeated batches."
    ));
    md.image("normal Pareto chart", "normal_pareto.png");
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.field.clone(),
                format!("{}^2", r.size),
                r.filter.name().into(),
                sig(r.rms_deg, 3),
                sig(r.max_deg, 3),
                sig(r.mpix_per_s, 3),
            ]
        })
        .collect();
    md.table(&["field", "size", "filter", "RMS error (deg)", "max error (deg)", "MPixel/s"], &table);
}
