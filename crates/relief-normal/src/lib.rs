//! Height maps to normal maps: the lecture's slopes and cross product, the usual filters, encodings, mip chains and the inverse.
#![deny(missing_docs)]
