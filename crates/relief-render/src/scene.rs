//! Camera, lights and the list of things to draw.

use glam::{Mat4, Vec3};

use crate::upload::{GpuMaterial, GpuMesh};

/// A perspective camera (right-handed, wgpu's `0..1` depth range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// The point looked at.
    pub target: Vec3,
    /// Up direction (need not be exactly perpendicular to the view).
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Near plane distance (> 0).
    pub near: f32,
    /// Far plane distance (> near).
    pub far: f32,
}

impl Camera {
    /// A camera at `eye` looking at `target`, `+y` up, 45° field of view.
    #[must_use]
    pub fn looking_at(eye: Vec3, target: Vec3) -> Self {
        Self { eye, target, up: Vec3::Y, fov_y: 45f32.to_radians(), near: 0.01, far: 100.0 }
    }

    /// The view matrix. A degenerate camera (eye on target, up along the view) is repaired so
    /// that the matrix stays finite.
    #[must_use]
    pub fn view(&self) -> Mat4 {
        let dir = (self.target - self.eye).try_normalize().unwrap_or(Vec3::NEG_Z);
        let up = if self.up.cross(dir).length_squared() < 1e-12 { dir.any_orthonormal_vector() } else { self.up };
        // Right-handed look-to (glam 0.34 moved its camera helpers into modules; this is the
        // classic matrix).
        let s = dir.cross(up).normalize();
        let u = s.cross(dir);
        Mat4::from_cols(
            glam::Vec4::new(s.x, u.x, -dir.x, 0.0),
            glam::Vec4::new(s.y, u.y, -dir.y, 0.0),
            glam::Vec4::new(s.z, u.z, -dir.z, 0.0),
            glam::Vec4::new(-self.eye.dot(s), -self.eye.dot(u), self.eye.dot(dir), 1.0),
        )
    }

    /// The projection for an image of `width x height` pixels.
    #[must_use]
    pub fn projection(&self, width: u32, height: u32) -> Mat4 {
        let aspect = width.max(1) as f32 / height.max(1) as f32;
        let fov = if self.fov_y.is_finite() { self.fov_y.clamp(1e-3, 3.1) } else { 0.8 };
        let near = if self.near.is_finite() && self.near > 0.0 { self.near } else { 0.01 };
        let far = if self.far.is_finite() && self.far > near { self.far } else { near * 1e4 };
        // Right-handed, y up, depth 0..1 (wgpu's clip space).
        let f = 1.0 / (0.5 * fov).tan();
        let r = far / (near - far);
        Mat4::from_cols(
            glam::Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            glam::Vec4::new(0.0, f, 0.0, 0.0),
            glam::Vec4::new(0.0, 0.0, r, -1.0),
            glam::Vec4::new(0.0, 0.0, r * near, 0.0),
        )
    }

    /// `projection * view`.
    #[must_use]
    pub fn view_projection(&self, width: u32, height: u32) -> Mat4 {
        self.projection(width, height) * self.view()
    }

    /// The world-space ray (origin, unit direction) through the centre of pixel `(x, y)` of a
    /// `width x height` image, `y = 0` at the top. Used by the CPU twins to see what a pixel sees.
    #[must_use]
    pub fn pixel_ray(&self, x: u32, y: u32, width: u32, height: u32) -> (Vec3, Vec3) {
        let inv = self.view_projection(width, height).inverse();
        let ndc_x = (x as f32 + 0.5) / width as f32 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f32 + 0.5) / height as f32 * 2.0;
        let near = inv.project_point3(Vec3::new(ndc_x, ndc_y, 0.0));
        let far = inv.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
        (self.eye, (far - near).normalize_or(Vec3::NEG_Z))
    }
}

/// One light of the Blinn-Phong model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// Light from infinitely far away.
    Directional {
        /// Direction *towards* the light (normalised on use).
        towards: Vec3,
        /// Linear RGB intensity.
        color: Vec3,
    },
    /// A point light, falling off with the inverse square of the distance.
    Point {
        /// World position.
        position: Vec3,
        /// Linear RGB intensity at distance 1.
        color: Vec3,
    },
}

/// The scene's lighting: an ambient term and up to [`Lights::MAX`] lights.
#[derive(Debug, Clone, PartialEq)]
pub struct Lights {
    /// Linear RGB ambient light (multiplied with the albedo).
    pub ambient: Vec3,
    /// The lights; those beyond [`Lights::MAX`] are ignored.
    pub lights: Vec<Light>,
}

impl Lights {
    /// How many lights a draw uses at most.
    pub const MAX: usize = 8;

    /// One white directional light from `towards` and a dim ambient.
    #[must_use]
    pub fn directional(towards: Vec3) -> Self {
        Self { ambient: Vec3::splat(0.08), lights: vec![Light::Directional { towards, color: Vec3::ONE }] }
    }
}

impl Default for Lights {
    fn default() -> Self {
        Self::directional(Vec3::new(-1.0, 1.0, 1.5))
    }
}

/// One mesh with its material and object-to-world transform.
#[derive(Debug, Clone)]
pub(crate) struct Object {
    pub mesh: GpuMesh,
    pub material: GpuMaterial,
    pub transform: Mat4,
}

/// What to draw: a camera, lights, a background colour and objects.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// The lights.
    pub lights: Lights,
    /// Linear RGB background.
    pub background: Vec3,
    pub(crate) objects: Vec<Object>,
}

impl Scene {
    /// An empty scene on a dark background.
    #[must_use]
    pub fn new(camera: Camera, lights: Lights) -> Self {
        Self { camera, lights, background: Vec3::splat(0.02), objects: Vec::new() }
    }

    /// Adds an uploaded mesh with an uploaded material and its object-to-world transform.
    pub fn add(&mut self, mesh: GpuMesh, material: GpuMaterial, transform: Mat4) {
        self.objects.push(Object { mesh, material, transform });
    }

    /// How many objects the scene holds.
    #[must_use]
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// Whether the scene holds no object.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }
}
