//! MikkTSpace-exact tangent frames for indexed triangle meshes, written from the algorithm.
#![deny(missing_docs)]
