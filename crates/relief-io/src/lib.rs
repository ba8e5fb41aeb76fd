//! Files in and out for relief: height and normal images (PNG, JPEG, EXR), glTF meshes, atomic writes.
#![deny(missing_docs)]
