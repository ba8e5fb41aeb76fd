//! `relief bake`'s output: the maps one scene shows, as files engines load, and a JSON manifest
//! that says what every file holds, so that an engine's shader can use them without reading
//! relief's code; with [`ExportOptions::gltf`], also a `.glb` of the mesh and a glTF material
//! showing the maps ([`glb`]'s docs say what it holds).

use std::path::{Path, PathBuf};

use relief_field::Edge;
use relief_io::{Encoding, Raster};
use serde::{Deserialize, Serialize};

use relief_horizon::{HorizonMap, TextureRange};

use crate::bake::Baked;
use crate::plan::{Plan, Purpose};
use crate::product::ProductData;
use crate::{Scene, SceneError};

pub mod glb;

pub use glb::{GLB, check_gltf, roughness_from_shininess};

/// The manifest's file name inside the output folder.
pub const MANIFEST: &str = "manifest.json";

/// Conventions shared by every file of a bake.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Conventions {
    /// Where `v = 0` is in the image files.
    pub rows: String,
    /// The tangent frame the vectors are in.
    pub tangent_space: String,
    /// Whether the normal map's green channel points up (`"Y+"`, OpenGL, glTF) or down (`"Y-"`).
    pub normal_y: String,
    /// `"height"` (white = high) or `"depth"` for height-like channels.
    pub height_or_depth: String,
    /// Displacement of a height of 1, in UV units (1 = the texture's width).
    pub amplitude: f32,
    /// The lecture's scale factor `s = amplitude * width`, the slope gain per texel.
    pub scale_factor: f32,
    /// How the texture should be addressed: `"repeat"`, `"clamp-to-edge"` or `"mirrored-repeat"`.
    pub address_mode: String,
    /// Whether any value is sRGB-encoded (never: every map is linear data).
    pub srgb: bool,
}

/// One file of a bake.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileEntry {
    /// The file name, relative to the manifest.
    pub file: String,
    /// What it is: `height`, `normal`, `cone`, `relaxed-cone`, `minmax`, `horizon`, `ao`.
    pub map: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// What each channel holds, in file order (R, G, B, A; gray files have one).
    pub channels: Vec<String>,
    /// How values are stored: `png-unorm8`, `png-unorm16` or `exr-f32`.
    pub encoding: String,
    /// How to turn a sampled value (in `[0, 1]` for PNG) into the quantity.
    pub decode: String,
    /// The range of the decoded quantity, `[min, max]`.
    pub value_range: [f32; 2],
    /// For horizon maps: the azimuth, in degrees from `+u` toward `+v`, of each channel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub azimuths_degrees: Option<Vec<f32>>,
    /// For pyramid levels and multi-file maps: the index of this file within its map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level: Option<u32>,
}

/// The render settings of the scene the maps were baked for ([`crate::RenderOptions`] and the
/// shadows), so that an engine can draw them as relief does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RenderSettings {
    /// `none`, `parallax`, `horizon` or `horizon+parallax` (both multiplied).
    pub shadows: String,
    /// The parallax hit's depth is written (pixel depth offset).
    pub depth_offset: bool,
    /// Fragments whose hit leaves the unit UV square are discarded.
    pub silhouette: bool,
    /// The parallax shift fades out between these distances from the eye (world units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fade: Option<[f32; 2]>,
    /// The layer count halves per mip level of the height map.
    pub mip_steps: bool,
    /// relief's GPU storage of the horizon map (`rgba8`, `rgba16`, `float`); the files themselves
    /// are as their entries state.
    pub horizon_format: String,
}

/// What `relief bake` writes next to the maps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The program and version that wrote it.
    pub generator: String,
    /// The technique the maps serve.
    pub technique: String,
    /// The scene's render settings (absent in manifests written before they were recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderSettings>,
    /// Conventions of every file.
    pub conventions: Conventions,
    /// The files.
    pub files: Vec<FileEntry>,
    /// The `.glb` written beside the maps ([`GLB`]), when the export wrote one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf: Option<String>,
}

impl Manifest {
    /// Reads a manifest back.
    ///
    /// # Errors
    /// [`SceneError::BadFile`] when it cannot be read or parsed.
    pub fn read(path: &Path) -> Result<Manifest, SceneError> {
        let bad = |source: crate::error::Cause| SceneError::BadFile { file: path.to_path_buf(), source };
        let text = std::fs::read_to_string(path).map_err(|e| bad(e.into()))?;
        serde_json::from_str(&text).map_err(|e| bad(e.into()))
    }
}

fn address(edge: Edge) -> &'static str {
    match edge {
        Edge::Clamp => "clamp-to-edge",
        Edge::Wrap => "repeat",
        Edge::Mirror => "mirrored-repeat",
    }
}

struct Out<'a> {
    dir: &'a Path,
    files: Vec<FileEntry>,
    written: Vec<PathBuf>,
}

impl Out<'_> {
    #[allow(clippy::too_many_arguments)]
    fn write(
        &mut self,
        name: String,
        map: &str,
        raster: Raster,
        encoding: Encoding,
        channels: &[&str],
        decode: &str,
        value_range: [f32; 2],
        azimuths: Option<Vec<f32>>,
        level: Option<u32>,
    ) -> Result<(), SceneError> {
        let path = self.dir.join(&name);
        relief_io::write_raster(&path, &raster, encoding)
            .map_err(|e| SceneError::Write { path: path.clone(), source: e.into() })?;
        self.written.push(path);
        self.files.push(FileEntry {
            file: name,
            map: map.into(),
            width: raster.width,
            height: raster.height,
            channels: channels.iter().map(|c| c.to_string()).collect(),
            encoding: match encoding {
                Encoding::U8 => "png-unorm8",
                Encoding::U16 => "png-unorm16",
                Encoding::F32 => "exr-f32",
            }
            .into(),
            decode: decode.into(),
            value_range,
            azimuths_degrees: azimuths,
            level,
        });
        Ok(())
    }
}

/// A raster of `channels` values per texel; `path` is where it goes (for the message).
fn raster(path: &Path, (width, height): (u32, u32), channels: u8, data: Vec<f32>) -> Result<Raster, SceneError> {
    Raster::from_data(width, height, channels, data).map_err(|e| SceneError::Write { path: path.to_path_buf(), source: e.into() })
}

/// What an export writes besides the maps and the manifest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExportOptions {
    /// Write the normal map DirectX-style (`Y-`: green negated) instead of OpenGL/glTF's `Y+`.
    pub y_down: bool,
    /// Also write [`GLB`]: the mesh with its tangents and a glTF material showing the maps
    /// ([`glb`]). Needs a baked normal map.
    pub gltf: bool,
}

/// Writes the maps scene `index` of `plan` (an [`Purpose::Export`] plan) shows, not the inputs
/// baked only to make them, into `dir`, with a [`MANIFEST`]. Returns the manifest. As
/// [`export_with`] with only [`ExportOptions::y_down`] set.
///
/// # Errors
/// As [`export_with`].
pub fn export(
    scene: &Scene,
    plan: &Plan,
    index: usize,
    baked: &Baked,
    dir: &Path,
    y_down: bool,
) -> Result<Manifest, SceneError> {
    export_with(scene, plan, index, baked, dir, ExportOptions { y_down, gltf: false })
}

/// Writes the maps scene `index` of `plan` (an [`Purpose::Export`] plan) shows, not the inputs
/// baked only to make them, into `dir`, then the [`GLB`] when `options.gltf`, then the
/// [`MANIFEST`] last (so a folder with a manifest is complete). Returns the manifest.
///
/// Files: `height.png` (16-bit) for parallax techniques; `normal.png` (8-bit RGB, Y+, or Y- with
/// `y_down` for DirectX-style engines: green negated);
/// `cone.exr` / `relaxed-cone.exr` (float ratios); `minmax_<level>.exr` (min, max per level);
/// `horizon_<i>.png` (16-bit RGBA of `max(sin(alpha), 0)`, four azimuths each); `ao.png` (8-bit).
/// Mesh tangents are not maps: `relief tangents` writes them into the glTF (and the `.glb` has
/// them).
///
/// # Errors
/// [`SceneError::Write`] when a file cannot be written (files already written stay, each whole),
/// or when `plan` was made for rendering; with `options.gltf`, [`SceneError::Conflict`] when the
/// plan bakes no normal map and [`SceneError::Write`] naming the `.glb` when the scene's mesh or
/// albedo cannot be read, both before anything is written.
pub fn export_with(
    scene: &Scene,
    plan: &Plan,
    index: usize,
    baked: &Baked,
    dir: &Path,
    options: ExportOptions,
) -> Result<Manifest, SceneError> {
    let y_down = options.y_down;
    if plan.purpose != Purpose::Export {
        return Err(SceneError::Write { path: dir.to_path_buf(), source: "the plan was made for rendering, not for an export".into() });
    }
    let m = &scene.material;
    let maps = plan.scenes.get(index).copied().unwrap_or_default();
    let glb = if options.gltf { Some(glb::Glb::gather(scene, &maps, baked, &dir.join(GLB))?) } else { None };
    std::fs::create_dir_all(dir).map_err(|e| SceneError::Write { path: dir.to_path_buf(), source: e.into() })?;
    let mut out = Out { dir, files: vec![], written: vec![] };
    let get = |i: Option<usize>| i.and_then(|i| baked.get(i));
    let at = |name: &str| dir.join(name);

    let mut width = 1;
    if let Some(ProductData::Height(h)) = get(maps.height) {
        width = h.width();
        let r = raster(&at("height.png"), h.size(), 1, h.as_slice().to_vec())?;
        out.write("height.png".into(), "height", r, Encoding::U16, &["height"],
            "h = value (white = high); surface z = amplitude * h", [0.0, 1.0], None, None)?;
    }
    if let Some(ProductData::NormalMap(n)) = get(maps.normal) {
        if maps.height.is_none() {
            width = n.width();
        }
        let sign = if y_down { -1.0 } else { 1.0 };
        let data = n.as_slice().iter().flat_map(|v| [v.x * 0.5 + 0.5, sign * v.y * 0.5 + 0.5, v.z * 0.5 + 0.5]).collect();
        let r = raster(&at("normal.png"), (n.width(), n.height()), 3, data)?;
        out.write("normal.png".into(), "normal", r, Encoding::U8,
            if y_down { &["x (+u)", "y (-v)", "z (out)"] } else { &["x (+u)", "y (+v)", "z (out)"] }, "n = normalize(2 * value - 1)", [-1.0, 1.0], None, None)?;
    }
    match get(maps.cone) {
        Some(ProductData::RelaxedConeMap(c)) => {
            let r = raster(&at("relaxed-cone.exr"), c.size(), 1, c.as_slice().to_vec())?;
            out.write("relaxed-cone.exr".into(), "relaxed-cone", r, Encoding::F32, &["cone ratio"],
                "ratio = value: UV distance per unit of normalised height, one per texel", [0.0, relief_parallax::cone::CONE_CAP], None, None)?;
        }
        Some(ProductData::ConeMap(c)) => {
            let r = raster(&at("cone.exr"), c.size(), 2, c.as_slice().iter().flatten().copied().collect())?;
            out.write("cone.exr".into(), "cone", r, Encoding::F32, &["cone ratio", "apex height"],
                "per cell entry of the bilinear surface (clamp: (w+1)x(h+1), wrap: w x h); ratio = UV distance per unit of normalised height, apex = normalised height",
                [0.0, relief_parallax::cone::CONE_CAP], None, None)?;
        }
        _ => {}
    }
    if let Some(ProductData::MinMaxPyramid(p)) = get(maps.min_max) {
        for (k, l) in p.levels().iter().enumerate() {
            let name = format!("minmax_{k}.exr");
            let r = raster(&at(&name), (l.width, l.height), 2, l.min.iter().zip(&l.max).flat_map(|(a, b)| [*a, *b]).collect())?;
            out.write(name, "minmax", r, Encoding::F32, &["min height", "max height"],
                "normalised heights; level 0 has one entry per cell of the bilinear surface, each level halves it", [0.0, 1.0], None, Some(k as u32))?;
        }
    }
    if let Some(ProductData::HorizonMap(hz)) = get(maps.horizon) {
        let d = hz.directions();
        for i in 0..d.textures() {
            let az: Vec<f32> = (0..4).map(|c| HorizonMap::channel_azimuth_degrees(d, i, c)).collect();
            let names: Vec<String> = az.iter().map(|a| format!("sin(horizon elevation) at azimuth {a} deg")).collect();
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            let name = format!("horizon_{i}.png");
            let data = hz.texture(i, TextureRange::Unorm).map_err(|e| SceneError::Write { path: at(&name), source: e.into() })?;
            let r = raster(&at(&name), (hz.width(), hz.height()), 4, data)?;
            out.write(name, "horizon", r, Encoding::U16, &refs,
                "sin(alpha) = value, clamped at 0 (a horizon below the tangent plane stores 0); lit where light.z > sin(alpha), \
                 interpolating the two stored azimuths nearest the light's",
                [0.0, 1.0], Some(az), Some(i as u32))?;
        }
    }
    if let Some(ProductData::AmbientOcclusion(a)) = get(maps.ambient_occlusion) {
        let r = raster(&at("ao.png"), (a.width, a.height), 1, a.visibility.clone())?;
        out.write("ao.png".into(), "ao", r, Encoding::U8, &["ambient visibility"],
            "visibility = value (1 = open sky), cosine-weighted over the horizon", [0.0, 1.0], None, None)?;
    }

    let mut manifest = Manifest {
        generator: format!("relief {}", env!("CARGO_PKG_VERSION")),
        technique: scene.technique.name().into(),
        render: Some(RenderSettings {
            shadows: match scene.shadows {
                crate::Shadows::None => "none",
                crate::Shadows::Parallax { .. } => "parallax",
                crate::Shadows::Horizon { .. } if scene.options.parallax_shadows => "horizon+parallax",
                crate::Shadows::Horizon { .. } => "horizon",
            }
            .into(),
            depth_offset: scene.options.depth_offset,
            silhouette: scene.options.silhouette,
            fade: scene.options.fade.map(|(a, b)| [a, b]),
            mip_steps: scene.options.mip_steps,
            horizon_format: scene.options.horizon_format.name().into(),
        }),
        conventions: Conventions {
            rows: "the first row of each image file is v = 1 (the top); v = 0 is the bottom row (OpenGL style)".into(),
            tangent_space: "+x = +u, +y = +v, +z out of the surface, right-handed".into(),
            normal_y: if y_down { "Y-" } else { "Y+" }.into(),
            height_or_depth: "height".into(),
            amplitude: m.amplitude,
            scale_factor: m.amplitude * width as f32,
            address_mode: address(m.edge).into(),
            srgb: false,
        },
        files: out.files,
        gltf: None,
    };
    if let Some(glb) = glb {
        let Some(ProductData::NormalMap(normal)) = get(maps.normal) else {
            return Err(SceneError::Write { path: dir.join(GLB), source: "the run holds no normal map for it".into() });
        };
        glb.write(&manifest, normal, &dir.join(GLB))?;
        manifest.gltf = Some(GLB.into());
    }
    let path = dir.join(MANIFEST);
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| SceneError::Write { path: path.clone(), source: e.into() })?;
    relief_io::write_atomic(&path, |f| std::io::Write::write_all(f, text.as_bytes()))
        .map_err(|e| SceneError::Write { path, source: e.into() })?;
    Ok(manifest)
}
