//! A glTF model opened with no scene file: every primitive drawn with its own material, framed
//! by a default camera and lit by a default rig.
//!
//! [`Model::load`] reads a `.glb` or `.gltf` (embedded or external buffers and images) and
//! builds one [`ModelPart`] per placed primitive: the mesh where the file's node hierarchy puts
//! it, and the renderer's [`Material`] made from the primitive's glTF material
//! ([`relief_io::gltf::GltfMaterial`]). [`Scene::from_gltf`] gives the framing alone (camera,
//! lights, size) as a checked [`Scene`] whose mesh is the file.
//!
//! # What is drawn, and what is not yet
//! Every glTF material is drawn with glTF 2.0's metallic-roughness BRDF (its specification's
//! Appendix B; [`relief_render::Shading::Pbr`], with the scene's lights and ambient term). From
//! a glTF material and its primitive relief draws:
//! * **base colour**: `baseColorFactor` (linear RGB) times `baseColorTexture` (uploaded as an
//!   sRGB texture, so the GPU decodes it to linear before the multiply);
//! * **metallic-roughness**: `metallicFactor` and `roughnessFactor` times
//!   `metallicRoughnessTexture`'s blue and green channels (a linear texture);
//! * **normal map**: `normalTexture`, read as the OpenGL-convention (`+Y`, green up the image)
//!   map glTF defines, its `scale` applied to each texel's x and y before renormalising (glTF's
//!   `normalize((2 c - 1) * (scale, scale, 1))`), with the mip chain relief's renderer filters;
//! * **occlusion**: `occlusionTexture`'s red channel (linear) with its `strength`, as
//!   `1 + strength * (R - 1)` on the ambient term only (glTF: it applies to indirect light);
//! * **emission**: `emissiveFactor` times `emissiveTexture` (sRGB), added after lighting and
//!   unaffected by shadows (a zero factor does not read the texture);
//! * each texture with its own **texture slot** ([`relief_render::TextureSlot`]): its UV set
//!   (`texCoord`, or the `KHR_texture_transform`'s override), its `KHR_texture_transform` (stated
//!   on glTF's UVs, `v` down, and applied by the renderer to relief's, `v` up, as one affine map)
//!   and its sampler (wrapS and wrapT, the mag, min and mipmap filters; mips are made for the
//!   colour textures, 2x2 means in linear light, where the min filter asks for them or states
//!   none). The mesh carries two UV sets at most: the normal texture's (else `TEXCOORD_0`),
//!   which the tangents belong to (the file's `TANGENT`s, else MikkTSpace on it), and one other
//!   the textures use. The normal texture's transform is undone on the normals it gives
//!   ([`relief_render::UvTransform::normal_rotation`]: its rotation exactly, as the extension
//!   asks, a mirror mirrored, its scale divided out);
//! * **vertex colours** (`COLOR_0`, RGB or RGBA, float or normalised bytes or shorts),
//!   multiplying the base colour and its alpha;
//! * **alpha**: `baseColorFactor`'s alpha times the texture's times the vertex colour's;
//!   `OPAQUE` ignores it, `MASK` cuts away what is below `alphaCutoff`, `BLEND` blends over what
//!   lies behind (drawn after the opaque parts, back to front);
//! * **doubleSided**: back faces drawn, shaded with the normal and tangent frame turned over;
//!   single-sided materials cull them. A node whose transform mirrors (negative determinant)
//!   turns its front faces clockwise, as glTF says.
//!
//! A primitive without texture coordinates is drawn untextured (its factors only); triangle
//! strips and fans are drawn as the triangle lists glTF defines them to be; points and lines
//! have no surface and are not drawn, said in [`Model::notes`].
//!
//! Read but **not drawn** (each one a material uses is listed in [`Model::notes`], never faked):
//! textures on a third UV set (they read the second).
//!
//! # Default scene
//! The camera looks at the centre of the model's world-space bounding box along the diagonal
//! `(1, 0.6, 1)`, far enough for the bounding sphere to fill the vertical field of view (45°)
//! with a margin; its near and far planes hug that sphere. Two directional lights (a white key
//! light over the camera's right shoulder, a dimmer cool fill from the other side) and an
//! ambient term light it.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use relief_field::Edge;
use relief_io::Limits;
use relief_io::gltf::{GltfFile, GltfMaterial, TextureImage, TextureRef, json};
use relief_normal::NormalMap;
use relief_render::{
    AlphaMode, Camera, ColorMap, DrawMesh, Filter, Light, Lights, Material, RgbaImage, Renderer, Shading, Technique, TextureSampler, TextureSlot,
    UvTransform,
};

use crate::model_height::MaterialRelief;
use crate::render::RenderSceneError;
use crate::{MaterialSource, MeshSource, Scene, SceneError, Shadows, TechniqueParams};

/// The default scene's vertical field of view.
const FOV_Y_DEGREES: f32 = 45.0;

/// One placed primitive of a model with the material it is drawn with.
#[derive(Debug, Clone)]
pub struct ModelPart {
    /// The mesh index in the file.
    pub mesh_index: usize,
    /// The primitive index in its mesh.
    pub primitive: usize,
    /// The mesh, in its object space (its triangles' winding reversed where `transform`
    /// mirrors, so that glTF's front faces stay the renderer's).
    pub mesh: DrawMesh,
    /// Object to world (the node hierarchy's transform).
    pub transform: Mat4,
    /// The material as the file states it.
    pub gltf_material: GltfMaterial,
    /// The material relief draws it with.
    pub material: Material,
}

/// A glTF model ready to draw: its parts, a default scene, and what of its materials relief
/// reads but does not draw.
#[derive(Debug, Clone)]
pub struct Model {
    /// The default scene: camera, lights, output size, the technique (`normal` where some part
    /// has a normal map, else `none`).
    pub scene: Scene,
    /// Every placed primitive.
    pub parts: Vec<ModelPart>,
    /// The extensions the file uses that relief does not read.
    pub unsupported_extensions: Vec<String>,
    /// The files it was read from: the glTF file, its external buffers and the external images
    /// its materials use (what no output may replace).
    pub files: Vec<PathBuf>,
    /// What the materials ask for that relief does not draw yet, one line each, each once
    /// (e.g. `material 1 ("glass"): occlusionTexture is not drawn`).
    pub notes: Vec<String>,
    /// Each material's relief (where its heights come from), in the order the parts first use
    /// them ([`crate::model_height`]).
    pub reliefs: Vec<MaterialRelief>,
}

fn bad_file(path: &Path, source: impl Into<crate::Cause>) -> SceneError {
    SceneError::BadFile { file: path.to_path_buf(), source: source.into() }
}

/// Where the file's scene places one primitive: `(mesh, primitive, object-to-world transforms)`.
type Placed = (usize, usize, Vec<Mat4>);

/// The triangle-list primitives the file's scene places; the others are said in `skipped`.
fn placements(path: &Path, file: &GltfFile, skipped: &mut Vec<String>) -> Result<Vec<Placed>, SceneError> {
    let instances = file.mesh_instances().map_err(|e| bad_file(path, e))?;
    let mut out = Vec::new();
    for (m, mesh) in file.json().meshes.iter().enumerate() {
        let placed: Vec<Mat4> = instances.iter().filter(|i| i.mesh == m).map(|i| i.transform).collect();
        if placed.is_empty() {
            continue;
        }
        for (p, prim) in mesh.primitives.iter().enumerate() {
            // Points and lines have no surface to shade; strips and fans are not read yet.
            use json::mesh::Mode;
            if let json::validation::Checked::Valid(Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) = prim.mode {
                out.push((m, p, placed.clone()));
            } else {
                skipped.push(format!("mesh {m} primitive {p}: points or lines, which have no surface; not drawn"));
            }
        }
    }
    if out.is_empty() {
        return Err(bad_file(path, "the file's scene places no triangles (a list, strip or fan)"));
    }
    Ok(out)
}

/// The UV sets a material's textures use: the mesh's own (the normal texture's `texCoord`, else
/// 0: the set relief-io's loader reads, which the tangents belong to), the second one the other
/// textures use (the first of them), and any further ones (drawn with the second).
fn uv_sets(g: &GltfMaterial) -> (u32, Option<u32>, Vec<u32>) {
    let primary = g.normal_texture.as_ref().map_or(0, |t| t.tex_coord);
    let mut others: Vec<u32> = Vec::new();
    for t in textures(g).into_iter().flatten() {
        let set = t.uv_set();
        if set != primary && !others.contains(&set) {
            others.push(set);
        }
    }
    let second = others.first().copied();
    (primary, second, others.into_iter().skip(1).collect())
}

/// A material's five texture references, in relief-render's slot order.
fn textures(g: &GltfMaterial) -> [Option<&TextureRef>; 5] {
    [g.base_color_texture.as_ref(), g.normal_texture.as_ref(), g.metallic_roughness_texture.as_ref(), g.occlusion_texture.as_ref(), g.emissive_texture.as_ref()]
}

/// One primitive as the renderer draws it, from the file parsed once, with the same rules as
/// relief-render's `DrawMesh::from_gltf` (the UV set of the normal texture, flat normals where
/// `NORMAL` is missing, the file's `TANGENT`s where it has them, else MikkTSpace), and more for
/// models: a primitive without UVs is drawn untextured (UVs all 0), and the vertex colours and
/// the second UV set its material's textures use come along, split with the vertices. Returns
/// the mesh and whether it had UVs.
fn draw_mesh(path: &Path, file: &GltfFile, m: usize, p: usize, g: &GltfMaterial) -> Result<(DrawMesh, bool), SceneError> {
    let bad = |e: relief_io::gltf::GltfError| bad_file(path, e);
    let (mesh, source, has_uv) = file.primitive_mesh_or_blank_uvs(m, p).map_err(bad)?;
    let given = if has_uv { file.primitive_tangents(m, p).map_err(bad)? } else { None };
    // For each drawn vertex, the file's vertex it comes from.
    let (draw, from_file): (DrawMesh, Vec<u32>) = match given {
        Some(t) => {
            let per_vertex: Option<Vec<[f32; 4]>> = source.iter().map(|&k| t.get(k as usize).copied()).collect();
            let per_vertex = per_vertex.ok_or_else(|| bad_file(path, format!("mesh {m} primitive {p}: TANGENT is shorter than the vertices")))?;
            (DrawMesh::from_tangent_mesh_with_tangents(&mesh, &per_vertex).map_err(|e| bad_file(path, e))?, source)
        }
        None => {
            let (d, split) = DrawMesh::from_tangent_mesh_mapped(&mesh).map_err(|e| bad_file(path, e))?;
            let from_file = split.iter().map(|&k| source.get(k as usize).copied().unwrap_or(0)).collect();
            (d, from_file)
        }
    };
    let short = |what: &str| bad_file(path, format!("mesh {m} primitive {p}: {what} is shorter than the vertices"));
    let mut draw = draw;
    if let Some(colors) = file.primitive_colors(m, p).map_err(bad)? {
        let per_vertex: Option<Vec<[f32; 4]>> = from_file.iter().map(|&k| colors.get(k as usize).copied()).collect();
        draw = draw.with_colors(per_vertex.ok_or_else(|| short("COLOR_0"))?).map_err(|e| bad_file(path, e))?;
    }
    if let (Some(set), true) = (uv_sets(g).1, has_uv)
        && let Some(uvs) = file.primitive_uvs(m, p, set).map_err(bad)?
    {
        let per_vertex: Option<Vec<[f32; 2]>> = from_file.iter().map(|&k| uvs.get(k as usize).copied()).collect();
        draw = draw.with_second_uvs(per_vertex.ok_or_else(|| short("TEXCOORD"))?).map_err(|e| bad_file(path, e))?;
    }
    Ok((draw, has_uv))
}

/// Grows the bounding box `(min, max)` by the finite points of `positions` under `t`.
fn grow(b: &mut (Vec3, Vec3), positions: impl Iterator<Item = [f32; 3]>, t: &Mat4) {
    for q in positions {
        let q = t.transform_point3(Vec3::from(q));
        if q.is_finite() {
            b.0 = b.0.min(q);
            b.1 = b.1.max(q);
        }
    }
}

/// An empty box for [`grow`]; a box still empty afterwards is the origin.
const EMPTY: (Vec3, Vec3) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));

fn settled(b: (Vec3, Vec3)) -> (Vec3, Vec3) {
    if b.0.cmple(b.1).all() { b } else { (Vec3::ZERO, Vec3::ZERO) }
}

/// A glTF sampler as the renderer's: its wraps, and its filters (linear, between mip levels too,
/// where the file states none, as viewers do).
fn texture_sampler(s: &relief_io::gltf::Sampler) -> TextureSampler {
    use json::texture::{MagFilter, MinFilter};
    let mag_filter = match s.mag_filter {
        Some(MagFilter::Nearest) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min_filter, mipmap_filter) = match s.min_filter {
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) | None => (Filter::Linear, Some(Filter::Linear)),
    };
    TextureSampler { wrap_u: Some(s.wrap_s), wrap_v: Some(s.wrap_t), mag_filter, min_filter, mipmap_filter }
}

/// The renderer's slot of one texture reference: the mesh's UVs for the `primary` set, its
/// second set otherwise; its transform; its sampler.
fn texture_slot(t: &TextureRef, primary: u32) -> TextureSlot {
    TextureSlot {
        uv_set: u32::from(t.uv_set() != primary),
        transform: t.transform.map_or(UvTransform::IDENTITY, |x| UvTransform::from_khr(x.offset, x.rotation, x.scale)),
        sampler: texture_sampler(&t.sampler),
    }
}

/// A camera on the diagonal that frames the bounds, its planes from the bounding sphere.
#[must_use]
pub fn framing_camera(min: Vec3, max: Vec3) -> Camera {
    let centre = (min + max) * 0.5;
    let radius = ((max - min).length() * 0.5).max(1e-4);
    let fov = FOV_Y_DEGREES.to_radians();
    // The sphere fills the vertical field of view with a 10% margin.
    let distance = 1.1 * radius / (0.5 * fov).sin();
    let eye = centre + Vec3::new(1.0, 0.6, 1.0).normalize() * distance;
    Camera { eye, target: centre, up: Vec3::Y, fov_y: fov, near: (distance - radius) * 0.5, far: (distance + radius) * 1.5 }
}

/// The default rig: a white key light from above the camera's right, a cool fill from its left,
/// a dim ambient.
#[must_use]
pub fn model_lights() -> Lights {
    Lights {
        ambient: Vec3::splat(0.12),
        lights: vec![
            Light::Directional { towards: Vec3::new(0.8, 1.0, 0.4).normalize(), color: Vec3::splat(0.9) },
            Light::Directional { towards: Vec3::new(-1.0, 0.3, 0.6).normalize(), color: Vec3::new(0.25, 0.28, 0.35) },
        ],
    }
}

fn default_scene(path: &Path, min: Vec3, max: Vec3, technique: Technique) -> Result<Scene, SceneError> {
    let info = relief_io::gltf::probe(path).map_err(|e| bad_file(path, e))?;
    Ok(Scene {
        path: path.to_path_buf(),
        mesh: MeshSource::Gltf { path: path.to_path_buf(), info },
        material: MaterialSource::default(),
        technique,
        params: TechniqueParams::default(),
        shadows: Shadows::None,
        options: crate::RenderOptions::default(),
        lights: model_lights(),
        camera: framing_camera(min, max),
        size: crate::scene::DEFAULT_SIZE,
        model_materials: None,
    })
}

impl Scene {
    /// The default scene of a glTF file opened with no scene file: the file as the mesh, a camera
    /// framing its placed primitives' bounds, two directional lights and an ambient term,
    /// technique `none` (the file's own materials are [`Model::load`]'s).
    ///
    /// # Errors
    /// [`SceneError::BadFile`] naming the file when it cannot be read or drawn.
    pub fn from_gltf(path: &Path) -> Result<Scene, SceneError> {
        let file = GltfFile::read(path).map_err(|e| bad_file(path, e))?;
        let mut b = EMPTY;
        for (m, p, transforms) in placements(path, &file, &mut Vec::new())? {
            let (mesh, _, _) = file.primitive_mesh_or_blank_uvs(m, p).map_err(|e| bad_file(path, e))?;
            transforms.iter().for_each(|t| grow(&mut b, mesh.positions.iter().copied(), t));
        }
        let (min, max) = settled(b);
        default_scene(path, min, max, Technique::None)
    }
}

/// sRGB RGBA8 texels as the renderer's colour map.
fn color_map(img: TextureImage) -> Result<ColorMap, relief_render::RenderError> {
    ColorMap::new(img.width, img.height, img.texels)
}

/// A glTF normal texture (OpenGL convention, `+Y`: relief's own) as unit normals, x and y
/// scaled by the material's `scale` before renormalising, as glTF's sampling formula does per
/// texel.
pub(crate) fn normal_map(img: &TextureImage, scale: f32) -> Result<NormalMap, relief_normal::NormalError> {
    let n = img
        .texels
        .iter()
        .map(|t| {
            let c = |b: u8| 2.0 * f32::from(b) / 255.0 - 1.0;
            Vec3::new(c(t[0]) * scale, c(t[1]) * scale, c(t[2]))
        })
        .collect();
    NormalMap::new(img.width, img.height, n)
}

impl Model {
    /// Reads a glTF or GLB file and makes every placed primitive's material.
    ///
    /// # Errors
    /// [`SceneError::BadFile`] naming the file: it cannot be read, a primitive cannot be drawn,
    /// a texture a material uses is missing or corrupt (the message names the material and the
    /// image file), or a height map a material's extras name does not exist (naming both).
    pub fn load(path: &Path) -> Result<Model, SceneError> {
        let file = GltfFile::read(path).map_err(|e| bad_file(path, e))?;
        let base: PathBuf = path.parent().map_or_else(|| PathBuf::from("."), |p| if p.as_os_str().is_empty() { PathBuf::from(".") } else { p.to_path_buf() });
        let mut notes: Vec<String> = Vec::new();
        let mut note = |s: String| {
            if !notes.contains(&s) {
                notes.push(s);
            }
        };
        let mut parts = Vec::new();
        // Each material once, however many primitives share it (with or without UVs).
        let mut made: Vec<((Option<usize>, bool), Material)> = Vec::new();
        let mut b = EMPTY;
        let mut skipped = Vec::new();
        let placed = placements(path, &file, &mut skipped)?;
        skipped.into_iter().for_each(&mut note);
        for (m, p, transforms) in placed {
            let g = file.primitive_material(m, p).map_err(|e| bad_file(path, e))?;
            let (mesh, has_uv) = draw_mesh(path, &file, m, p, &g)?;
            if let (Some(set), true) = (uv_sets(&g).1, has_uv)
                && mesh.second_uvs().is_none()
            {
                note(format!("mesh {m} primitive {p}: has no TEXCOORD_{set}, which its material's textures use; they read (0, 0)"));
            }
            if !has_uv {
                note(format!("mesh {m} primitive {p}: has no texture coordinates; drawn without textures"));
            }
            let key = (g.index, has_uv);
            let material = match made.iter().find(|(k, _)| *k == key) {
                Some((_, mat)) => mat.clone(),
                None => {
                    let mat = Self::material(&file, &g, has_uv, &base, &mut note).map_err(|e| bad_file(path, e))?;
                    made.push((key, mat.clone()));
                    mat
                }
            };
            for transform in transforms {
                grow(&mut b, mesh.vertices().iter().map(|v| v.position), &transform);
                // glTF: a node whose transform mirrors turns its triangles' front faces clockwise.
                let mesh = if transform.determinant() < 0.0 { mesh.clone().with_winding_reversed() } else { mesh.clone() };
                parts.push(ModelPart { mesh_index: m, primitive: p, mesh, transform, gltf_material: g.clone(), material: material.clone() });
            }
        }
        let (min, max) = settled(b);
        let technique = if parts.iter().any(|p| p.material.normal_map.is_some()) { Technique::Normal } else { Technique::None };
        let scene = default_scene(path, min, max, technique)?;
        let mut files = match &scene.mesh {
            MeshSource::Gltf { info, .. } => info.files.clone(),
            MeshSource::Primitive(_) => vec![path.to_path_buf()],
        };
        for part in &parts {
            let g = &part.gltf_material;
            let textures = [&g.base_color_texture, &g.normal_texture, &g.metallic_roughness_texture, &g.occlusion_texture, &g.emissive_texture];
            for t in textures.into_iter().flatten() {
                if let Some(f) = file.image_path(t.image, Some(&base))
                    && !files.contains(&f)
                {
                    files.push(f);
                }
            }
        }
        let reliefs = crate::model_height::reliefs(path, &file, &parts, &base, &files)?;
        for r in &reliefs {
            if let crate::model_height::ModelHeight::File { path, .. } = &r.height
                && !files.contains(path)
            {
                files.push(path.clone());
            }
        }
        Ok(Model { scene, parts, unsupported_extensions: file.unsupported_extensions(), files, notes, reliefs })
    }

    /// The renderer's material for one glTF material.
    fn material(
        file: &GltfFile,
        g: &GltfMaterial,
        has_uv: bool,
        base: &Path,
        note: &mut impl FnMut(String),
    ) -> Result<Material, crate::Cause> {
        let what = g.describe();
        let defaults = MaterialSource::default();
        let [r, gr, b, a] = g.base_color_factor;
        let (primary, _, further) = uv_sets(g);
        let mut slots = relief_render::TextureSlots::default();
        for (slot, t) in [&mut slots.base_color, &mut slots.normal, &mut slots.metallic_roughness, &mut slots.occlusion, &mut slots.emissive]
            .into_iter()
            .zip(textures(g))
        {
            if let Some(t) = t {
                *slot = texture_slot(t, primary);
            }
        }
        if let Some(set) = further.first() {
            note(format!("{what}: a texture uses TEXCOORD_{set}, a third UV set; it reads the second"));
        }
        // glTF's factors are in [0, 1] by its schema; a file beyond them is clamped, not refused.
        let unit = |x: f32| if x.is_finite() { x.clamp(0.0, 1.0) } else { 1.0 };
        let mut out = Material {
            shading: Shading::Pbr,
            albedo: Vec3::new(r, gr, b),
            opacity: if a.is_finite() { a.clamp(0.0, 1.0) } else { 1.0 },
            alpha_mode: match g.alpha_mode {
                relief_io::gltf::AlphaMode::Opaque => AlphaMode::Opaque,
                relief_io::gltf::AlphaMode::Mask { cutoff } => AlphaMode::Mask { cutoff: if cutoff.is_finite() { cutoff } else { 0.5 } },
                relief_io::gltf::AlphaMode::Blend => AlphaMode::Blend,
            },
            double_sided: g.double_sided,
            slots,
            metallic: unit(g.metallic_factor),
            roughness: unit(g.roughness_factor),
            occlusion_strength: unit(g.occlusion_strength),
            emissive: Vec3::from(g.emissive_factor.map(|e| if e.is_finite() { e.max(0.0) } else { 0.0 })),
            // Not read by the PBR shading; kept so that a scene switching back draws as before.
            specular: Vec3::splat(defaults.specular),
            shininess: defaults.shininess,
            technique: Technique::None,
            ..Material::default()
        };
        let limits = Limits::default();
        // The material's own edge rule (for heights and horizons; each texture has its own
        // sampler): the base colour's, else the normal texture's wrapS.
        let edge = [&g.base_color_texture, &g.normal_texture].into_iter().flatten().map(|t| t.sampler.wrap_s).next();
        if let Some(t) = g.base_color_texture.as_ref().filter(|_| has_uv) {
            out.albedo_map = Some(color_map(file.texture_image(g, t, Some(base), &limits)?)?);
        }
        if let Some(t) = g.normal_texture.as_ref().filter(|_| has_uv) {
            let map = normal_map(&file.texture_image(g, t, Some(base), &limits)?, g.normal_scale)?;
            // Level 0 of the chain is the map itself; the renderer takes the levels below it.
            out.normal_mips = map.mip_chain().into_iter().skip(1).collect();
            out.normal_map = Some(map);
            out.technique = Technique::Normal;
        }
        // Each texture is read through its own slot (UV set, transform, sampler).
        let linear_map = |t: &TextureRef| -> Result<ColorMap, crate::Cause> {
            let img = file.texture_image(g, t, Some(base), &limits)?;
            Ok(ColorMap::linear(img.width, img.height, img.texels)?)
        };
        if let Some(t) = g.metallic_roughness_texture.as_ref().filter(|_| has_uv) {
            out.metallic_roughness_map = Some(linear_map(t)?);
        }
        if let Some(t) = g.occlusion_texture.as_ref().filter(|_| has_uv) {
            out.occlusion_map = Some(linear_map(t)?);
        }
        // The emissive texture multiplies the factor: with a zero factor it is not read.
        if let Some(t) = g.emissive_texture.as_ref().filter(|_| has_uv && out.emissive.max_element() > 0.0) {
            out.emissive_map = Some(color_map(file.texture_image(g, t, Some(base), &limits)?)?);
        }
        out.edge = edge.unwrap_or(Edge::Wrap);
        out.validate()?;
        Ok(out)
    }

    /// The same model drawn with another technique: `none` (vertex normals only), `normal`
    /// (each part with its normal map where it has one), or a parallax technique, which every
    /// part whose material has a height (named, or rebuilt from its normal map:
    /// [`crate::model_height`]) traces once [`Model::plan`]'s bakes are in
    /// ([`Model::use_bakes`]); [`Model::notes`] says which parts stay normal-mapped.
    ///
    /// # Errors
    /// [`SceneError::Conflict`] for a parallax technique when no part has a height to trace.
    pub fn with_technique(mut self, technique: Technique) -> Result<Model, SceneError> {
        if technique.is_parallax() && !self.any_traceable() {
            return Err(SceneError::Conflict {
                message: format!(
                    "{}: technique `{technique}` traces a height map, but no material of the model has one or a normal map to rebuild one from; name one with --height-map MATERIAL=FILE, or use `none` or `normal`",
                    self.scene.path.display()
                ),
            });
        }
        self.scene.technique = technique;
        for p in &mut self.parts {
            // Parallax arrives with the bakes (use_bakes); until then a part draws normal-mapped.
            p.material.technique = if technique != Technique::None && p.material.normal_map.is_some() { Technique::Normal } else { Technique::None };
        }
        if technique.is_parallax() {
            self.note_untraced(&format!("technique `{technique}`"));
        }
        Ok(self)
    }

    /// Plans, runs (with the cache) and puts in every material's bakes: [`Model::plan`], then
    /// [`crate::execute`] with `bakers`, then [`Model::use_bakes`]. Returns the plan and the run
    /// (whose outcomes say what came from the cache).
    ///
    /// # Errors
    /// As the three steps.
    pub fn bake(&mut self, cache: &crate::Cache, bakers: &dyn crate::Bakers) -> Result<(crate::Plan, crate::Baked), SceneError> {
        let plan = self.plan(cache)?;
        let run = crate::execute(&plan, cache, bakers, &mut |_, _| {})?;
        self.use_bakes(&plan, &run)?;
        Ok((plan, run))
    }

    /// Uploads every part with its material and draws a `width x height` picture from the
    /// default scene's camera and lights.
    ///
    /// # Errors
    /// [`RenderSceneError::Render`] as the renderer reports it.
    pub fn render(&self, renderer: &Renderer, width: u32, height: u32) -> Result<RgbaImage, RenderSceneError> {
        if self.scene.technique.is_parallax() && !self.parts.iter().any(|p| p.material.height.is_some()) {
            return Err(RenderSceneError::Map {
                what: format!("technique `{}`", self.scene.technique),
                source: "the model's height bakes are not in: call Model::bake (or Model::plan and Model::use_bakes) first".into(),
            });
        }
        let mut scene = relief_render::Scene::new(self.scene.camera, self.scene.lights.clone());
        // Parts of one glTF material share one upload.
        let mut uploaded: Vec<(Option<usize>, relief_render::GpuMaterial)> = Vec::new();
        for part in &self.parts {
            let key = part.gltf_material.index;
            let gpu = match uploaded.iter().find(|(k, _)| *k == key) {
                Some((_, g)) => g.clone(),
                None => {
                    let g = renderer.upload_material(&part.material)?;
                    uploaded.push((key, g.clone()));
                    g
                }
            };
            scene.add(renderer.upload_mesh(&part.mesh)?, gpu, part.transform);
        }
        Ok(renderer.render(&scene, width, height)?)
    }
}
