//! Tangents: the fast method against MikkTSpace, with bevy_mikktspace as the peer.

use glam::DVec3;
use relief_tangent::{Faces, Method, Mesh, generate, shapes};

use crate::chart::{Chart, Point};
use crate::report::{Markdown, median_per_call, sig};
use crate::Config;

struct Peer<'a> {
    mesh: &'a Mesh,
    out: Vec<[f32; 4]>,
}

impl Peer<'_> {
    fn corner(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face * 4 + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Peer<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 4
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        4
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.corner(face, vert)]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.corner(face, vert)]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.corner(face, vert)]
    }
    fn set_tangent(&mut self, ts: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        self.out[face * 4 + vert] = ts.unwrap_or_default().tangent_encoded();
    }
}

/// bevy_mikktspace's tangents per corner of a quad mesh (`None` for other layouts or a failure).
fn peer(mesh: &Mesh) -> Option<Vec<[f32; 4]>> {
    if mesh.faces != Faces::Quads {
        return None;
    }
    let mut p = Peer { mesh, out: vec![[0.0; 4]; mesh.indices.len()] };
    bevy_mikktspace::generate_tangents(&mut p).ok()?;
    Some(p.out)
}

fn angle_deg(a: [f32; 4], b: [f32; 4]) -> f64 {
    let a = DVec3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
    let b = DVec3::new(f64::from(b[0]), f64::from(b[1]), f64::from(b[2]));
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// One generator's cost and its difference from the peer.
#[derive(Debug, Clone, PartialEq)]
pub struct TangentRow {
    /// `bevy_mikktspace`, `relief MikkTSpace` or `relief fast`.
    pub method: String,
    /// Milliseconds per 100k triangles (median of runs).
    pub ms_per_100k: f64,
    /// Mean angle between its tangents and bevy_mikktspace's, per corner, degrees.
    pub mean_deg: f64,
    /// Largest angle, degrees.
    pub max_deg: f64,
    /// Corners whose handedness `w` differs from the peer's.
    pub w_differs: usize,
    /// Corners compared.
    pub corners: usize,
}

/// The fast method against MikkTSpace on one test shape.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeRow {
    /// The shape.
    pub shape: String,
    /// Mean angle, degrees.
    pub mean_deg: f64,
    /// 99th percentile, degrees.
    pub p99_deg: f64,
    /// Largest, degrees.
    pub max_deg: f64,
}

/// What the section measured.
#[derive(Debug, Clone)]
pub struct TangentStudy {
    /// Triangles of the timed torus.
    pub triangles: usize,
    /// The three generators.
    pub rows: Vec<TangentRow>,
    /// Fast vs MikkTSpace on the shapes.
    pub shapes: Vec<ShapeRow>,
}

/// Measures the tangent generators.
#[must_use]
pub fn measure(cfg: &Config) -> TangentStudy {
    let (s, r) = cfg.tangent_torus;
    let mesh = shapes::torus(s, r, true);
    let triangles = mesh.indices.len() / 2;
    let per_100k = |secs: f64| secs * 1e3 * 100_000.0 / triangles.max(1) as f64;
    let reference = peer(&mesh).unwrap_or_default();
    let mut rows = Vec::new();
    let bevy = median_per_call(cfg.reps, cfg.batch_secs, || {
        std::hint::black_box(peer(&mesh));
    });
    rows.push(TangentRow {
        method: "bevy_mikktspace".into(),
        ms_per_100k: per_100k(bevy),
        mean_deg: 0.0,
        max_deg: 0.0,
        w_differs: 0,
        corners: reference.len(),
    });
    for (name, method) in [("relief MikkTSpace", Method::MikkTSpace), ("relief fast", Method::Fast)] {
        let Ok(t) = generate(&mesh, method) else { continue };
        let secs = median_per_call(cfg.reps, cfg.batch_secs, || {
            std::hint::black_box(generate(&mesh, method).ok());
        });
        let d: Vec<f64> = t.corners.iter().zip(&reference).map(|(a, b)| angle_deg(*a, *b)).collect();
        rows.push(TangentRow {
            method: name.into(),
            ms_per_100k: per_100k(secs),
            mean_deg: d.iter().sum::<f64>() / d.len().max(1) as f64,
            max_deg: d.iter().copied().fold(0.0, f64::max),
            w_differs: t.corners.iter().zip(&reference).filter(|(a, b)| a[3] != b[3]).count(),
            corners: d.len(),
        });
    }
    let mut shape_rows = Vec::new();
    for (name, m) in [
        ("uv sphere 32x16", shapes::uv_sphere(32, 16)),
        ("cube", shapes::cube()),
        ("cylinder 24x4", shapes::cylinder(24, 4)),
        ("torus 32x16", shapes::torus(32, 16, false)),
        ("torus mirrored 32x16", shapes::torus(32, 16, true)),
    ] {
        let (Ok(a), Ok(b)) = (generate(&m, Method::Fast), generate(&m, Method::MikkTSpace)) else { continue };
        let mut d: Vec<f64> = a.corners.iter().zip(&b.corners).map(|(a, b)| angle_deg(*a, *b)).collect();
        if d.is_empty() {
            continue;
        }
        d.sort_by(f64::total_cmp);
        shape_rows.push(ShapeRow {
            shape: name.into(),
            mean_deg: d.iter().sum::<f64>() / d.len() as f64,
            p99_deg: d[(d.len() * 99 / 100).min(d.len() - 1)],
            max_deg: d[d.len() - 1],
        });
    }
    TangentStudy { triangles, rows, shapes: shape_rows }
}

/// The chart: time per 100k triangles against the mean angle from the peer.
#[must_use]
pub fn chart(study: &TangentStudy) -> Chart {
    Chart {
        file: "tangent.png".into(),
        title: format!("Tangents on a mirrored torus ({} triangles)", study.triangles),
        x_label: "ms per 100k triangles (log)".into(),
        y_label: "mean angle from bevy_mikktspace (degrees)".into(),
        log_x: true,
        log_y: false,
        points: study
            .rows
            .iter()
            .map(|r| Point { series: r.method.clone(), label: r.method.clone(), x: r.ms_per_100k, y: r.mean_deg })
            .collect(),
        pareto: false,
        lines: false,
    }
}

/// Writes the section.
pub fn write(md: &mut Markdown, study: &TangentStudy) {
    md.section("Tangents");
    md.para(&format!(
        "A torus with mirrored UVs (relief-tangent's `shapes::torus(.., true)`, {} triangles as quads). Time is the median of \
         repeated runs, scaled to 100k triangles; every generator runs on one thread (bevy_mikktspace 1 is the peer). \
         The angle is per face corner, against bevy_mikktspace's tangent.",
        study.triangles
    ));
    md.image("tangent chart", "tangent.png");
    let rows: Vec<Vec<String>> = study
        .rows
        .iter()
        .map(|r| {
            vec![
                r.method.clone(),
                sig(r.ms_per_100k, 3),
                sig(r.mean_deg, 3),
                sig(r.max_deg, 3),
                format!("{} of {}", r.w_differs, r.corners),
            ]
        })
        .collect();
    md.table(&["method", "ms per 100k triangles", "mean angle (deg)", "max angle (deg)", "w differs"], &rows);
    md.para("The fast method (per-vertex accumulation, Gram-Schmidt, no splitting) against relief's MikkTSpace on the test shapes:");
    let rows: Vec<Vec<String>> = study
        .shapes
        .iter()
        .map(|r| vec![r.shape.clone(), sig(r.mean_deg, 3), sig(r.p99_deg, 3), sig(r.max_deg, 3)])
        .collect();
    md.table(&["shape", "mean angle (deg)", "p99 (deg)", "max (deg)"], &rows);
}
