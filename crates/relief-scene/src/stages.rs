//! Calls into relief's stage crates, kept in one place so that [`crate::bake::StageBakers`] stays
//! a thin table.

use std::path::PathBuf;

use relief_field::Surface;
use relief_parallax::{ConeMap, MapKind, MinMaxPyramid, RelaxedConeMap};

use crate::NormalFilter;
use crate::cache::Map;

fn map(w: u32, h: u32, c: u32, data: Vec<f32>) -> Result<Map, String> {
    Map::new(w, h, c, data).map_err(|e| e.to_string())
}

pub fn normal_map(surface: &Surface, filter: NormalFilter) -> Result<Map, String> {
    use relief_normal::{Filter, NormalOptions};
    let filter = match filter {
        NormalFilter::Central => Filter::Central,
        NormalFilter::Sobel3 => Filter::Sobel3,
        NormalFilter::Sobel5 => Filter::Sobel5,
        NormalFilter::Scharr => Filter::Scharr3,
        NormalFilter::Prewitt => Filter::Prewitt3,
    };
    // Heights were already turned from depth on reading, so the stage sees heights.
    let n = relief_normal::normal_map(surface, &NormalOptions { filter, ..Default::default() });
    map(n.width(), n.height(), 3, n.as_slice().iter().flat_map(|v| v.to_array()).collect())
}

pub fn cone_map(surface: &Surface, relaxed: bool) -> Result<Map, String> {
    if relaxed {
        let c = RelaxedConeMap::bake(&surface.field, surface.edge, MapKind::Height);
        let (w, h) = c.size();
        map(w, h, 1, c.as_slice().to_vec())
    } else {
        let c = ConeMap::bake(&surface.field, surface.edge, MapKind::Height);
        let (w, h) = c.size();
        map(w, h, 2, c.as_slice().iter().flatten().copied().collect())
    }
}

pub fn min_max(surface: &Surface) -> Result<Vec<Map>, String> {
    let p = MinMaxPyramid::new(&surface.field, surface.edge, MapKind::Height);
    p.levels()
        .iter()
        .map(|l| map(l.width, l.height, 2, l.min.iter().zip(&l.max).flat_map(|(a, b)| [*a, *b]).collect()))
        .collect()
}

pub fn tangents(files: &[PathBuf]) -> Result<Vec<Map>, String> {
    let name = files.first().map(|f| f.display().to_string()).unwrap_or_default();
    Err(format!("{name}: reading glTF meshes for tangents needs relief-io's glTF reader, not there yet"))
}
