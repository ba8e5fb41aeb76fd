//! The inverse: integrate a normal map's slopes back into heights.

use glam::Vec3;
use rayon::prelude::*;
use relief_field::{Edge, HeightField};

use crate::{NormalError, NormalMap, Threads};

/// Options of [`height_from_normals`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseOptions {
    /// Boundary condition. [`Edge::Wrap`]: the map tiles, so the last column is joined to the first
    /// (periodic). [`Edge::Clamp`] and [`Edge::Mirror`]: nothing is assumed beyond the border
    /// (the natural, Neumann, condition of least squares: no slope constraint crosses it).
    pub edge: Edge,
    /// Stop when the residual of the normal equations falls below this fraction of their
    /// right-hand side.
    pub tolerance: f32,
    /// Most conjugate-gradient iterations on the finest grid (coarser grids take as many).
    pub max_iterations: usize,
    /// Single thread or all.
    pub threads: Threads,
}

impl Default for InverseOptions {
    fn default() -> Self {
        Self { edge: Edge::Clamp, tolerance: 1e-5, max_iterations: 2000, threads: Threads::All }
    }
}

/// Heights integrated from a normal map, in the physical units of relief's surface model.
#[derive(Debug, Clone, PartialEq)]
pub struct Integrated {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The surface height `z` of every texel in UV units (1 = the texture's width), lowest 0.
    pub z: Vec<f32>,
    /// Conjugate-gradient iterations run on the finest grid.
    pub iterations: usize,
    /// Final residual relative to the right-hand side.
    pub residual: f32,
}

impl Integrated {
    /// The height of the tallest texel, in UV units: the amplitude at which a `[0, 1]` height field
    /// reproduces the normals.
    #[must_use]
    pub fn relief(&self) -> f32 {
        self.z.iter().copied().fold(0.0, f32::max)
    }

    /// The heights as a field, with the amplitude that goes with it.
    ///
    /// With `amplitude = None` the field spans `[0, 1]` and the amplitude returned is
    /// [`Integrated::relief`] (a flat map gives a zero field and amplitude 0). With `Some(a)`,
    /// heights are `z / a`.
    ///
    /// # Errors
    /// [`NormalError::BadOption`] for an amplitude that is not finite and positive, or one too
    /// small to hold the relief (a height above 1).
    pub fn to_field(&self, amplitude: Option<f32>) -> Result<(HeightField, f32), NormalError> {
        let relief = self.relief();
        let a = match amplitude {
            None => relief,
            Some(a) if a.is_finite() && a > 0.0 => {
                if relief > a * (1.0 + 1e-6) {
                    return Err(NormalError::BadOption(format!(
                        "the relief is {relief} UV units tall; amplitude {a} cannot hold it (use at least {relief})"
                    )));
                }
                a
            }
            Some(a) => return Err(NormalError::BadOption(format!("amplitude must be finite and > 0, got {a}"))),
        };
        let data = if a > 0.0 { self.z.iter().map(|z| (z / a).clamp(0.0, 1.0)).collect() } else { vec![0.0; self.z.len()] };
        Ok((HeightField::new(self.width, self.height, data)?, a))
    }
}

/// The steepest slope taken from a normal: normals with `z` below `1 / SLOPE_CAP` (grazing or
/// pointing into the surface) are read as this steep.
const SLOPE_CAP: f32 = 1e4;

/// Integrates the slopes of `map` into heights: the least-squares surface whose differences
/// between neighbouring texels best match the map's slopes `dz/du = -n.x / n.z`,
/// `dz/dv = -n.y / n.z` (averaged over each pair of neighbours).
///
/// Works on any size (no power of two needed). The normal equations, a discrete Poisson equation
/// with the boundary condition of `opts.edge`, are solved by conjugate gradients, started from
/// the solution on a grid of half the size (recursively), so the iterations needed stay low. The
/// result is defined up to a constant; it is shifted so its lowest texel is 0.
///
/// # Errors
/// [`NormalError::BadOption`] for a tolerance that is not finite and positive.
pub fn height_from_normals(map: &NormalMap, opts: &InverseOptions) -> Result<Integrated, NormalError> {
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
        return Err(NormalError::BadOption(format!("tolerance must be finite and > 0, got {}", opts.tolerance)));
    }
    let (w, h) = (map.width as usize, map.height as usize);
    let slope = |n: Vec3, c: f32| -c / n.z.max(1.0 / SLOPE_CAP);
    // Height change per texel step: dz/du times the texel's width in UV units.
    let gx: Vec<f32> = map.normals.iter().map(|&n| slope(n, n.x) / w as f32).collect();
    let gy: Vec<f32> = map.normals.iter().map(|&n| slope(n, n.y) / h as f32).collect();
    let grid = Grid { w, h, wrap: opts.edge == Edge::Wrap, threads: opts.threads };
    let (mut z, iterations, residual) = solve(&grid, &gx, &gy, opts);
    let lo = z.iter().copied().fold(f32::INFINITY, f32::min);
    z.iter_mut().for_each(|v| *v = (*v - lo).max(0.0));
    Ok(Integrated { width: map.width, height: map.height, z, iterations, residual })
}

#[derive(Clone, Copy)]
struct Grid {
    w: usize,
    h: usize,
    wrap: bool,
    threads: Threads,
}

impl Grid {
    /// The neighbour to the right of column `i` (`None` past the border unless wrapping).
    fn right(&self, i: usize) -> Option<usize> {
        if i + 1 < self.w { Some(i + 1) } else if self.wrap && self.w > 1 { Some(0) } else { None }
    }
    fn up(&self, j: usize) -> Option<usize> {
        if j + 1 < self.h { Some(j + 1) } else if self.wrap && self.h > 1 { Some(0) } else { None }
    }
    fn left(&self, i: usize) -> Option<usize> {
        if i > 0 { Some(i - 1) } else if self.wrap && self.w > 1 { Some(self.w - 1) } else { None }
    }
    fn down(&self, j: usize) -> Option<usize> {
        if j > 0 { Some(j - 1) } else if self.wrap && self.h > 1 { Some(self.h - 1) } else { None }
    }

    /// The right-hand side of the normal equations: the divergence of the pair targets.
    fn rhs(&self, gx: &[f32], gy: &[f32]) -> Vec<f64> {
        let (w, h) = (self.w, self.h);
        let mut b = vec![0.0f64; w * h];
        for j in 0..h {
            for i in 0..w {
                let a = j * w + i;
                if let Some(r) = self.right(i) {
                    let t = 0.5 * (f64::from(gx[a]) + f64::from(gx[j * w + r]));
                    b[a] -= t;
                    b[j * w + r] += t;
                }
                if let Some(u) = self.up(j) {
                    let t = 0.5 * (f64::from(gy[a]) + f64::from(gy[u * w + i]));
                    b[a] -= t;
                    b[u * w + i] += t;
                }
            }
        }
        b
    }

    /// `out = L x`, the graph Laplacian of the grid's neighbour pairs.
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let w = self.w;
        let row = |j: usize, o: &mut [f64]| {
            let (dn, up) = (self.down(j), self.up(j));
            for (i, oi) in o.iter_mut().enumerate() {
                let c = x[j * w + i];
                let mut s = 0.0;
                if let Some(l) = self.left(i) {
                    s += c - x[j * w + l];
                }
                if let Some(r) = self.right(i) {
                    s += c - x[j * w + r];
                }
                if let Some(d) = dn {
                    s += c - x[d * w + i];
                }
                if let Some(u) = up {
                    s += c - x[u * w + i];
                }
                *oi = s;
            }
        };
        match self.threads {
            Threads::Single => out.chunks_mut(w).enumerate().for_each(|(j, o)| row(j, o)),
            Threads::All => out.par_chunks_mut(w).enumerate().for_each(|(j, o)| row(j, o)),
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn remove_mean(v: &mut [f64]) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter_mut().for_each(|x| *x -= m);
}

/// Solves on `grid`, starting from the half-size solution. Returns heights, iterations, residual.
fn solve(grid: &Grid, gx: &[f32], gy: &[f32], opts: &InverseOptions) -> (Vec<f32>, usize, f32) {
    let (w, h) = (grid.w, grid.h);
    let mut x = vec![0.0f64; w * h];
    if w * h > 1024 {
        let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
        let (fx, fy) = (w as f32 / cw as f32, h as f32 / ch as f32);
        let mut cgx = vec![0.0f32; cw * ch];
        let mut cgy = vec![0.0f32; cw * ch];
        let mut count = vec![0.0f32; cw * ch];
        for j in 0..h {
            for i in 0..w {
                let c = (j * ch / h) * cw + i * cw / w;
                cgx[c] += gx[j * w + i];
                cgy[c] += gy[j * w + i];
                count[c] += 1.0;
            }
        }
        for c in 0..cw * ch {
            cgx[c] *= fx / count[c];
            cgy[c] *= fy / count[c];
        }
        let coarse = Grid { w: cw, h: ch, ..*grid };
        let (cz, _, _) = solve(&coarse, &cgx, &cgy, opts);
        for j in 0..h {
            for i in 0..w {
                x[j * w + i] = f64::from(cz[(j * ch / h) * cw + i * cw / w]);
            }
        }
    }
    let mut b = grid.rhs(gx, gy);
    remove_mean(&mut b);
    let bnorm = dot(&b, &b).sqrt();
    if bnorm == 0.0 {
        return (vec![0.0; w * h], 0, 0.0);
    }
    let mut r = vec![0.0f64; w * h];
    grid.apply(&x, &mut r);
    r.iter_mut().zip(&b).for_each(|(ri, bi)| *ri = bi - *ri);
    remove_mean(&mut r);
    let mut p = r.clone();
    let mut ap = vec![0.0f64; w * h];
    let mut rr = dot(&r, &r);
    let tol = f64::from(opts.tolerance) * bnorm;
    let mut it = 0;
    while it < opts.max_iterations && rr.sqrt() > tol {
        grid.apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if !(pap > 0.0) {
            break;
        }
        let alpha = rr / pap;
        x.iter_mut().zip(&p).for_each(|(xi, pi)| *xi += alpha * pi);
        r.iter_mut().zip(&ap).for_each(|(ri, api)| *ri -= alpha * api);
        remove_mean(&mut r);
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        rr = rr_new;
        p.iter_mut().zip(&r).for_each(|(pi, ri)| *pi = ri + beta * *pi);
        it += 1;
    }
    let z = x.iter().map(|&v| if v.is_finite() { v as f32 } else { 0.0 }).collect();
    (z, it, (rr.sqrt() / bnorm) as f32)
}
