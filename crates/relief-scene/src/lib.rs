//! Scenes for relief, and the planner that bakes and compiles only what a scene needs.
//!
//! A scene file (TOML) says what to show: a mesh (a built-in primitive or a glTF file), a
//! material (albedo colour or texture; heights from an image or a procedural generator;
//! amplitude, edge mode, height or depth), a technique with its step counts, self-shadowing,
//! lights, a camera and an output size. [`Scene::load`] reads and checks it: unknown keys and
//! wrong types are refused with their line and column, missing files are named, and combinations
//! that cannot be shown are explained (horizon shadows without a height map, a tangent-space
//! technique on a mesh without UVs).
//!
//! [`Plan`] turns scenes into the fewest bakes and pipeline variants that show them, for a
//! [`Purpose`] (a render or an export): a normal map only where lighting uses one and the scene
//! supplies none, a cone map only for cone techniques, a min-max pyramid only for maximum-mipmap
//! tracing, horizon maps only with horizon shadows and only the directions asked for; renders add
//! the normal map's mip chain, exports the ambient-occlusion map. Each bake has a stable
//! [`hash::Key`] over its inputs and parameters; [`execute`] takes bakes from the on-disk
//! [`Cache`] when they are there, so a second run bakes nothing and a changed parameter rebakes
//! only what depends on it. Products are typed from the stage to the renderer ([`ProductData`]:
//! relief-normal's, relief-parallax's and relief-horizon's own types); the cache stores them as
//! plain float [`Map`]s. [`export()`] writes one scene's maps as PNG/EXR files with a JSON
//! [`Manifest`] that states every file's channels, encoding, range and conventions.
//!
//! [`Model`] opens a glTF file with no scene file: a default camera that frames it, two lights,
//! and every primitive drawn with its own glTF material and glTF's metallic-roughness BRDF (base
//! colour, metallic-roughness, normal map with its scale, occlusion, emission, alpha, each texture
//! with its own UV set, transform and sampler); [`model`]'s docs list what of a glTF material is
//! read but not drawn yet.
//! [`model_height`] gives a model's materials parallax and horizon shadows: heights named in a
//! scene's `[materials.X]` tables, on the command line, in the material's `extras`
//! (`"relief": {"height_map": ..., "amplitude": ..., "depth": ...}`), or rebuilt from its
//! normal map; their bakes planned and cached like a scene's.
//!
//! Conventions (UV origin, tangent frame, height vs depth, amplitude) are relief-field's.
//!
//! # Scene file
//!
//! ```toml
//! [output]
//! size = [640, 360]               # pixels
//!
//! [camera]
//! eye = [0.0, 0.35, 1.4]
//! target = [0.0, 0.0, 0.0]
//! up = [0.0, 1.0, 0.0]            # default
//! fov = 50                        # vertical, degrees
//!
//! [mesh]
//! primitive = "plane"             # sphere | plane | cube | torus, or: gltf = "rock.glb"
//!
//! [material]
//! albedo = [0.62, 0.3, 0.22]      # linear RGB, or: albedo_texture = "bricks.png"
//! shading = "blinn-phong"         # default; with specular = 0.5, shininess = 32
//! # shading = "pbr"               # glTF's metallic-roughness BRDF (its Appendix B), with
//! # metallic = 0.0                #   metalness in [0, 1] (default 0: a dielectric) and
//! # roughness = 0.5               #   perceptual roughness in [0, 1] (default 0.5)
//! amplitude = 0.04                # height of white in UV units
//! edge = "wrap"                   # wrap | clamp | mirror
//! # height_map = "bricks_h.png"   # with depth = true for a depth map
//! # normal_map = "bricks_n.png"   # supplied: no normal map is baked; normal_y = "up" | "down"
//! # normal_filter = "sobel3"      # central | sobel3 | sobel5 | scharr | prewitt
//!
//! # [materials."Brick"]           # instead of [material], with [mesh] gltf = "...": the file's
//! # height_map = "bricks_h.png"   # own materials, heights named per material name (or
//! # amplitude = 0.02              # [materials.0] by index); an empty [materials] draws the
//! # depth = false                 # file's materials as they are (model_height's docs)
//!
//! [material.procedural]           # instead of height_map
//! size = 512
//! bricks = { columns = 4, rows = 8, mortar = 0.12, mortar_depth = 0.7, bevel = 0.15 }
//! # or noise = {..}, rocks = {..}, bumps = {..}, waves = {..}
//!
//! [technique]
//! name = "pom"    # none normal offset offset-limited steep pom relief secant cone relaxed-cone maxmip
//! min_steps = 8
//! max_steps = 32
//!
//! [shadows]
//! kind = "horizon"                # none | parallax | horizon
//! directions = 8                  # 4 | 8 | 16
//! softness = 0.05
//!
//! [[light]]
//! kind = "directional"            # or "point" with position = [x, y, z]
//! direction = [-0.5, -0.7, -0.4]  # the way the light travels
//! color = [1.0, 1.0, 1.0]
//! intensity = 1.0
//! ```
//!
//! # Example
//!
//! ```
//! use relief_scene::{Cache, Plan, Product, Purpose, Scene};
//!
//! let text = r#"
//!     [material.procedural]
//!     size = 32
//!     bumps = { columns = 4, rows = 4 }
//!     [technique]
//!     name = "normal"
//! "#;
//! let scene = Scene::from_toml(text, std::path::Path::new("bumpy.toml")).unwrap();
//! let cache = Cache::new(std::env::temp_dir().join("relief-scene-doc"));
//! let plan = Plan::new(&scene, &cache, Purpose::Export).unwrap();
//! // Normal mapping needs the heights and a normal map: no horizon, cone or pyramid.
//! let products: Vec<Product> = plan.bakes.iter().map(|b| b.product).collect();
//! assert_eq!(products, [Product::Height, Product::NormalMap]);
//! // A render also filters the normal map when it is minified: its mip chain is planned too.
//! let render = Plan::new(&scene, &cache, Purpose::Render).unwrap();
//! assert_eq!(render.bakes.last().map(|b| b.product), Some(Product::NormalMips));
//! ```
#![deny(missing_docs)]

pub mod bake;
pub mod cache;
pub mod demo;
pub mod demo_model;
mod error;
pub mod export;
pub mod hash;
pub mod mesh_bake;
pub mod model;
pub mod model_height;
pub mod plan;
pub mod product;
pub mod render;
mod scene;

pub use bake::{BakeError, Baked, Bakers, Outcome, StageBakers, execute};
pub use cache::{Cache, CacheUsage, Map, MapShapeError, SizeError, parse_size};
pub use error::{Cause, SceneError, error_chain, line_column};
pub use export::{ExportOptions, Manifest, RenderSettings, export, export_with};
pub use model::{Model, ModelPart};
pub use model_height::{HeightOverride, MaterialKey, MaterialRelief, ModelHeight};
pub use plan::{Bake, Features, Plan, Product, Purpose, Recipe, SceneMaps};
pub use product::{AmbientOcclusionMap, ProductData};
pub use scene::*;
