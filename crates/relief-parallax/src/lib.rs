//! The parallax mapping family on the CPU, from offset mapping to exact tracing of the bilinear height surface.
#![deny(missing_docs)]
