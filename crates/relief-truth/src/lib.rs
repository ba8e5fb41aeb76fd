//! Ground truth by ray tracing with obvhs: displaced height-field meshes, shadow rays and hits.
#![deny(missing_docs)]
