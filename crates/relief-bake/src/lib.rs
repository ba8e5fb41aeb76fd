//! Bakes over a mesh, not only over a plane.
//!
//! Every stage crate (relief-normal, relief-parallax, relief-horizon) bakes a height field on the
//! flat unit square of UV space. A model people bring is curved and its UV layout is stretched,
//! cut into islands and sometimes overlapping; a bake that is exact on the plane is then only
//! approximate. This crate bakes *on the mesh*:
//!
//! * [`atlas`]: the texel atlas of a mesh's UV layout. Every texel centre covered by a triangle
//!   gets that triangle, its barycentrics and the surface point and tangent frame interpolated as
//!   the renderer interpolates them; texels outside every island get a gutter (dilation) so
//!   bilinear filtering and mips never read background. Overlapping islands and zero-area UV
//!   triangles are reported.
//! * [`displaced`]: the mesh displaced along its normals by the height field, built at texel
//!   resolution island by island, and the horizon search on it (a climb of any-hit rays on
//!   relief-truth's watertight `Scene`).
//! * [`horizon`]: mesh-exact horizon maps in relief-horizon's `HorizonMap` (the renderer reads
//!   them unchanged) and ambient occlusion from the same queries; optionally the stored values
//!   fitted to several horizons per interval between azimuths (`azimuth_samples`), for layouts
//!   stretched enough that the horizon turns faster than the stored azimuths follow.
//! * [`normals`]: normal maps baked from a detailed mesh onto a low-poly one's atlas, in the low
//!   mesh's MikkTSpace frame with the exact inverse of the renderer's transform.
//!
//! The crate sits in layer 3, beside relief-render: it depends on the stage crates for their
//! product types and on relief-truth for its watertight ray-query `Scene` (infrastructure tested
//! on its own), but builds its own displaced geometry and its own searches, so relief-truth stays
//! the independent ground truth that scores these bakes.
//!
//! UVs are in relief's convention (relief-field's crate docs): texel `(i, j)` has its centre at
//! `((i + 0.5) / width, (j + 0.5) / height)`, row 0 at `v = 0`.
#![deny(missing_docs)]

pub mod atlas;
pub mod displaced;
pub mod horizon;
pub mod normals;

pub use displaced::{BakeError, DisplacedMesh, WorldScale};
