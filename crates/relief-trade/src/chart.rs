//! Scatter charts with labelled points and a Pareto front, drawn with plotters into PNGs.
//!
//! Log axes are drawn by plotting `log10` of the values on linear axes and labelling the ticks
//! with the values themselves: one code path for linear and log charts.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// One point of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The series (colour) it belongs to.
    pub series: String,
    /// Its label, drawn next to it (empty: none).
    pub label: String,
    /// Cost.
    pub x: f64,
    /// Error.
    pub y: f64,
}

/// A chart to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// File name of the PNG, relative to the output folder.
    pub file: String,
    /// Title above the plot.
    pub title: String,
    /// Caption of the x axis.
    pub x_label: String,
    /// Caption of the y axis.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The points.
    pub points: Vec<Point>,
    /// Draw the Pareto front (lowest y for any x up to there) of all points.
    pub pareto: bool,
    /// Join the points of each series with lines, in the order given.
    pub lines: bool,
}

/// The smallest value a log axis shows; values at or below it are drawn at it (exact results).
pub const LOG_FLOOR: f64 = 1e-5;

const FONT: &str = "relief-sans";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans is a valid TrueType font; an error here would only cost the chart its text.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// The points on the Pareto front: sorted by x, each with a lower y than every cheaper point.
#[must_use]
pub fn pareto_front(points: &[Point]) -> Vec<Point> {
    let mut p: Vec<Point> = points.iter().filter(|p| p.x.is_finite() && p.y.is_finite()).cloned().collect();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let mut out: Vec<Point> = Vec::new();
    for q in p {
        if out.last().is_none_or(|l| q.y < l.y) {
            out.push(q);
        }
    }
    out
}

const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(120, 60, 0),
];

fn tx(v: f64, log: bool) -> f64 {
    if log { v.max(LOG_FLOOR).log10() } else { v }
}

fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        let t = tx(v, log);
        lo = lo.min(t);
        hi = hi.max(t);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if log {
        (lo.floor(), if hi.ceil() > lo.floor() { hi.ceil() } else { lo.floor() + 1.0 })
    } else {
        let pad = ((hi - lo) * 0.08).max(1e-9);
        ((lo - pad).min(0.0_f64.max(lo - pad)), hi + pad)
    }
}

fn tick(v: f64, log: bool) -> String {
    if log {
        let x = 10f64.powf(v);
        crate::report::sig(x, 2)
    } else {
        crate::report::sig(v, 3)
    }
}

/// Draws `chart` into `dir/chart.file` (1200x800 PNG).
///
/// # Errors
/// The drawing backend's error, as text.
pub fn draw(chart: &Chart, dir: &Path) -> Result<(), String> {
    register_font();
    let path = dir.join(&chart.file);
    let root = BitMapBackend::new(&path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (x0, x1) = range(chart.points.iter().map(|p| p.x), chart.log_x);
    let (y0, y1) = range(chart.points.iter().map(|p| p.y), chart.log_y);
    let mut ctx = ChartBuilder::on(&root)
        .caption(&chart.title, (FONT, 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let (lx, ly) = (chart.log_x, chart.log_y);
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|v| tick(*v, lx))
        .y_label_formatter(&|v| tick(*v, ly))
        .draw()
        .map_err(|e| e.to_string())?;

    let mut series: Vec<&str> = Vec::new();
    for p in &chart.points {
        if !series.contains(&p.series.as_str()) {
            series.push(&p.series);
        }
    }
    if chart.pareto {
        let front: Vec<(f64, f64)> =
            pareto_front(&chart.points).iter().map(|p| (tx(p.x, lx), tx(p.y, ly))).collect();
        ctx.draw_series(LineSeries::new(front, ShapeStyle::from(&RGBColor(200, 200, 200)).stroke_width(6)))
            .map_err(|e| e.to_string())?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(200, 200, 200).stroke_width(6)));
    }
    for (k, s) in series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let pts: Vec<&Point> = chart.points.iter().filter(|p| p.series == *s).collect();
        let xy: Vec<(f64, f64)> = pts.iter().map(|p| (tx(p.x, lx), tx(p.y, ly))).collect();
        if chart.lines {
            ctx.draw_series(LineSeries::new(xy.clone(), colour.stroke_width(2))).map_err(|e| e.to_string())?;
        }
        ctx.draw_series(xy.iter().map(|&(x, y)| Circle::new((x, y), 5, colour.filled())))
            .map_err(|e| e.to_string())?
            .label(*s)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
        ctx.draw_series(pts.iter().zip(&xy).filter(|(p, _)| !p.label.is_empty()).map(|(p, &(x, y))| {
            // Offset a few pixels right of and above the dot, so the dot stays visible.
            EmptyElement::at((x, y)) + Text::new(p.label.clone(), (7, -14), (FONT, 12).into_font().color(&colour))
        }))
        .map_err(|e| e.to_string())?;
    }
    ctx.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point {
        Point { series: "s".into(), label: format!("{x}"), x, y }
    }

    #[test]
    fn pareto_keeps_only_improvements() {
        let f = pareto_front(&[p(3.0, 1.0), p(1.0, 5.0), p(2.0, 6.0), p(4.0, 0.5), p(5.0, 0.7)]);
        let xs: Vec<f64> = f.iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![1.0, 3.0, 4.0]);
    }
}
