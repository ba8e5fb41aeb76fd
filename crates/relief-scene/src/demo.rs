//! The scenes of `relief demo` (the lecture's story with no input files) as scene-file text: the
//! bumpy sphere and the brick wall of the workspace's `scenes/demo/`, each without a
//! `[technique]`, which a demo tile adds. One copy serves the demo, `relief view`'s default scene
//! and the viewer's test, which needs the same brick wall.
//!
//! ```
//! use relief_scene::{Scene, demo};
//!
//! let text = demo::bricks("pom", "min_steps = 8\nmax_steps = 32\n");
//! let scene = Scene::from_toml(&text, "(demo bricks)".as_ref()).unwrap();
//! assert_eq!(scene.technique.name(), "pom");
//! ```

/// The bumpy sphere: a Blinn-Phong sphere with procedural bumps, seen head on, with its light.
/// No `[technique]`.
pub const SPHERE: &str = include_str!("../scenes/demo/sphere.toml");

/// The brick wall: procedural bricks tiled on a plane seen about 17 degrees above its surface,
/// where parallax shows most. No `[technique]` and no light.
pub const BRICKS: &str = include_str!("../scenes/demo/bricks.toml");

/// The brick wall's usual light: travelling down from the upper left, behind the eye.
pub const OVERHEAD_LIGHT: &str = r#"
[[light]]
kind = "directional"
direction = [-0.5, -0.7, -0.4]
"#;

/// `base` drawn with the technique `name` (a scene-file name, e.g. `"pom"`) and the
/// `[technique]` table's other `keys` (TOML lines, e.g. `"max_steps = 32\n"`), then `rest` (more
/// tables: shadows, lights).
#[must_use]
pub fn with_technique(base: &str, name: &str, keys: &str, rest: &str) -> String {
    format!("{base}[technique]\nname = \"{name}\"\n{keys}{rest}")
}

/// The brick wall under [`OVERHEAD_LIGHT`] with the technique `name` and its `keys`.
#[must_use]
pub fn bricks(name: &str, keys: &str) -> String {
    with_technique(BRICKS, name, keys, OVERHEAD_LIGHT)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MeshSource, Primitive, Scene};

    #[test]
    fn the_demo_scenes_read() {
        let path = std::path::Path::new("(demo)");
        let sphere = Scene::from_toml(&with_technique(SPHERE, "normal", "", ""), path).unwrap();
        assert_eq!(sphere.mesh, MeshSource::Primitive(Primitive::Sphere));
        assert_eq!(sphere.lights.lights.len(), 1);
        let wall = Scene::from_toml(&bricks("relief", "refine_steps = 6\n"), path).unwrap();
        assert_eq!(wall.mesh, MeshSource::Primitive(Primitive::Plane));
        assert_eq!((wall.technique.name(), wall.material.edge), ("relief", relief_field::Edge::Wrap));
        assert_eq!(wall.lights.lights.len(), 1);
        // A technique's keys land in its table: an unknown one is an error, not ignored.
        assert!(Scene::from_toml(&bricks("pom", "no_such_key = 1\n"), path).is_err());
    }
}
