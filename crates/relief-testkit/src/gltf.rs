//! Two unit quads side by side, each with its own material: the smallest asset on which a test
//! can tell one primitive's material from the other's (left of x = 0 and right of it).

use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_tangent::{Mesh, shapes};

/// A unit quad in the XY plane facing +Z, centred at `(dx, 0)`.
#[must_use]
pub fn quad(dx: f32) -> Mesh {
    let mut m = shapes::plane(1, 1);
    m.positions.iter_mut().for_each(|p| p[0] += dx);
    m
}

/// Two unit quads facing +Z, centred at x = -0.6 and x = +0.6, drawn with `left` and `right`;
/// `textures` are added first, so a material names them by their order (0, 1, ...). No normal
/// texture is generated.
///
/// # Panics
/// If a texture cannot be added (a test's own bad input).
#[must_use]
pub fn two_quads(left: json::Material, right: json::Material, textures: Vec<ImageSource>) -> GltfFile {
    let (a, b) = (quad(-0.6), quad(0.6));
    let spec = |m| PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(m) };
    let mut f = GltfFile::from_primitives(&[spec(&a), spec(&b)]);
    for t in textures {
        f.add_texture(t, None).expect("the test's texture");
    }
    let (l, r) = (f.add_material(left), f.add_material(right));
    f.set_material(0, 0, Some(l));
    f.set_material(0, 1, Some(r));
    f
}
