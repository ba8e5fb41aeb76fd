//! Horizon maps for self-shadowing: exact linear-time bakes, RGBA packing and the shader's CPU twin.
#![deny(missing_docs)]
