//! A headless wgpu renderer for relief: the lecture's Blinn-Phong sphere, made rough by normal
//! mapping, parallax mapping and horizon mapping, drawn offscreen and read back as an image; or,
//! for glTF assets, glTF 2.0's metallic-roughness BRDF ([`Shading::Pbr`]) with its
//! metallic-roughness, occlusion and emissive maps, under the same parallax and shadows.
//!
//! The renderer *bakes nothing*. It takes the algorithm crates' baked products as they are
//! (`relief_normal::NormalMap` with its `MipLevel`s, the height field's `relief_field::Surface`,
//! `relief_parallax::{ConeMap, RelaxedConeMap, MinMaxPyramid}`, `relief_horizon::HorizonMap`) and
//! draws them; producing them is the job of those crates. Every shader function
//! has a CPU twin in those crates, and this crate's tests hold the two equal pixel by pixel.
//!
//! # Quick start
//!
//! ```no_run
//! use relief_render::{Camera, DrawMesh, Lights, Material, Renderer, RendererOptions, Scene};
//! use glam::Vec3;
//!
//! let renderer = Renderer::new(&RendererOptions::default())?;
//! println!("rendering on {}", renderer.adapter_info().summary());
//! let mesh = renderer.upload_mesh(&DrawMesh::uv_sphere(64, 32))?;
//! let material = renderer.upload_material(&Material::default())?;
//! let mut scene = Scene::new(Camera::looking_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO), Lights::default());
//! scene.add(mesh, material, glam::Mat4::IDENTITY);
//! let image = renderer.render(&scene, 256, 256)?;
//! assert_eq!(image.width(), 256);
//! # Ok::<(), relief_render::RenderError>(())
//! ```
//!
//! # Conventions
//!
//! All of relief's conventions are stated once in `relief-field`; this crate follows them:
//!
//! * Maps arrive in relief's row convention: row 0 is `v = 0`, the *bottom* of the picture. They
//!   are uploaded as they are, row 0 as texture row 0, and sampled with the mesh's `v` directly,
//!   so nothing is flipped on upload: texture row `j` has its centre at `v = (j + 0.5) / height`,
//!   exactly relief-field's texel centre.
//! * Rendered images ([`RgbaImage`]) are pictures: their first row is the *top* of the picture, as
//!   on screen and in image files.
//! * Tangent space is `+x = +u`, `+y = +v`, `+z` out. The bitangent is `cross(N, T) * w` with the
//!   tangent's `w = ±1` from MikkTSpace, so mirrored UVs keep their normal maps unflipped.
//!   The fragment stage follows mikktspace.h's pixel-shader recipe: the interpolated normal and
//!   tangent unnormalised, the bitangent rebuilt per pixel, so a map baked with the matching
//!   sampler (relief-bake) is undone exactly ([`twin::pixel_frame`] is its CPU twin).
//! * Heights are sampled as relief-field's bilinear surface, with the material's
//!   [`relief_field::Edge`] rule, by the shader itself (four texel loads, not the texture unit), so
//!   that the GPU and the CPU twin see the very same continuous surface on every adapter.
//!
//! # Adapters
//!
//! [`Renderer::new`] honours `WGPU_BACKEND` (`vulkan`, `gl`, `metal`, `dx12`, comma separated) and
//! `WGPU_ADAPTER_NAME` (a case-insensitive substring of the adapter's name). Without a GPU it runs
//! on Mesa's software rasterisers: lavapipe (Vulkan, Debian package `mesa-vulkan-drivers`) or
//! llvmpipe through EGL (`WGPU_BACKEND=gl`).
//!
//! # Paying only for what a scene uses
//!
//! One WGSL module (`shaders/relief.wgsl`) holds every technique behind WGSL `override`
//! constants. Each draw's pipeline is specialised for its [`FeatureSet`], so a normal-mapped mesh
//! neither compiles nor runs parallax or horizon code. [`variants`] lists every specialisation,
//! and [`SHADER_SOURCE`] is the source, so tools can validate all of them offline. A mesh's
//! vertex colours and second UV set ([`DrawMesh::with_colors`], [`DrawMesh::with_second_uvs`])
//! travel in a second vertex buffer that only meshes with them have; the others read one
//! default element (white, `(0, 0)`) per instance, so they grow by nothing.
//!
//! # glTF's material model, mesh side
//!
//! Each texture of a [`Material`] has a [`TextureSlot`] ([`Material::slots`]): the UV set it
//! reads, a [`UvTransform`] (`KHR_texture_transform` through [`UvTransform::from_khr`], its
//! `v`-down convention folded in) and a [`TextureSampler`]. The parallax hit moves the mesh's
//! UVs; the second set follows by the screen-space Jacobian between the sets, and each slot
//! applies its transform to the result. [`AlphaMode`] is glTF's: `Mask` discards below the
//! cutoff, `Blend` is premultiplied and drawn after every opaque object, back to front by the
//! world-space bounds' centre, depth tested but not written. [`Material::double_sided`] turns
//! culling off and shades back faces with their frame turned over. The output image keeps alpha
//! 1 over the background.
//!
//! # Modules
//!
//! Each module has one job. An arrow is a dependency: an import, or a call of a method that the
//! other module adds to [`Renderer`]. There is no circle: every arrow points down the list
//! (`tests/modules.rs` checks the imports).
//!
//! ```text
//! frame     ─▶ draw, timing, resources, pipeline, scene, gpu   (render_to_view, time_frames)
//! readback  ─▶ draw, resources, pipeline, image, scene, gpu    (render, render_probe, render_frame)
//! draw      ─▶ timing, uniforms, upload, scene, resources, pipeline, material, mesh, gpu
//! timing    ─▶ gpu                       (FrameTime, the GPU timestamp queries)
//! scene     ─▶ upload                    (Camera, Light, Lights, Scene)
//! upload    ─▶ gpu, resources, pipeline, material, technique, texels, mesh, twin   (GpuMesh, GpuMaterial)
//! gpu       ─▶ resources, pipeline       (Renderer: adapter, device, error scopes, waits)
//! resources ─▶ uniforms, pipeline, mesh  (formats, bind layout, shader module, textures)
//! uniforms  ─▶ material                  (the uniform block's layout)
//! pipeline  ─▶ material, technique       (FeatureSet, variants, SHADER_SOURCE)
//! twin      ─▶ material, texels          (CPU twins of the shading and the horizon texture)
//! material  ─▶ technique, texels         (Material, the maps it carries, HorizonFormat)
//! texels                                 (half floats, the horizon map's mip chain)
//! technique                              (Technique's table, ParallaxParams)
//! mesh, image                            (the other inputs and outputs)
//! error                                  (RenderError, used by all)
//! ```
#![deny(missing_docs)]

mod draw;
mod error;
mod frame;
pub mod font;
mod gpu;
mod image;
mod material;
mod mesh;
mod pipeline;
mod readback;
mod resources;
mod scene;
mod technique;
mod texels;
mod timing;
pub mod twin;
mod uniforms;
mod upload;

pub use error::RenderError;
pub use gpu::{AdapterSummary, GPU_WAIT, Renderer, RendererOptions};
pub use image::{FrameImage, FrameTexel, ProbeImage, ProbeTexel, RgbaImage};
pub use material::{AlphaMode, ColorMap, Filter, HorizonFormat, Material, Shading, TextureSampler, TextureSlot, TextureSlots, UvTransform};
pub use mesh::{DrawMesh, Vertex};
pub use pipeline::{FeatureSet, SHADER_SOURCE, Variant, variants};
pub use timing::FrameTime;
pub use upload::{GpuMaterial, GpuMesh};
pub use scene::{Camera, Light, Lights, Scene};
pub use technique::{ParallaxParams, Technique};

pub use relief_field::Edge;
pub use wgpu;
