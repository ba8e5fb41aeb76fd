//! Where the file's scene places its meshes.

use super::{GltfError, GltfFile};

/// One placement of a mesh by the file's scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshInstance {
    /// Index of the mesh in the file.
    pub mesh: usize,
    /// Object to world: the node matrices (or translation * rotation * scale) from the scene's
    /// root down to the node holding the mesh, in glTF's axes (+y up, metres).
    pub transform: glam::Mat4,
}

impl GltfFile {
    /// Where the file's scene places its meshes: one instance per node that holds a mesh, under
    /// the root nodes of the default scene (`scene`, else the first of `scenes`). A file without
    /// scenes places every mesh once at the identity, as viewers do.
    ///
    /// # Errors
    /// [`GltfError::Malformed`] for a node reached twice (a cycle, or two parents), a node index
    /// past the node list, or a transform that is not finite.
    pub fn mesh_instances(&self) -> Result<Vec<MeshInstance>, GltfError> {
        let root = &self.root;
        let scene = root.scene.map(|s| s.value()).or(if root.scenes.is_empty() { None } else { Some(0) });
        let Some(scene) = scene.and_then(|s| root.scenes.get(s)) else {
            return Ok((0..root.meshes.len()).map(|mesh| MeshInstance { mesh, transform: glam::Mat4::IDENTITY }).collect());
        };
        let bad = |node: usize, cause: &str| GltfError::Malformed { prim: format!("node {node}"), cause: cause.into() };
        let mut out = Vec::new();
        // Depth first with an explicit stack. glTF gives a node at most one parent, so a node
        // reached twice (a cycle, or a shared child that could blow up exponentially) is refused.
        let mut stack: Vec<(usize, glam::Mat4)> = scene.nodes.iter().rev().map(|n| (n.value(), glam::Mat4::IDENTITY)).collect();
        let mut seen = vec![false; root.nodes.len()];
        while let Some((n, parent)) = stack.pop() {
            match seen.get_mut(n) {
                None => return Err(bad(n, "does not exist")),
                Some(true) => return Err(bad(n, "is reached twice (a node has at most one parent)")),
                Some(s) => *s = true,
            }
            let node = &root.nodes[n];
            let local = match node.matrix {
                Some(m) => glam::Mat4::from_cols_array(&m),
                None => glam::Mat4::from_scale_rotation_translation(
                    glam::Vec3::from_array(node.scale.unwrap_or([1.0; 3])),
                    glam::Quat::from_array(node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |r| r.0)).normalize(),
                    glam::Vec3::from_array(node.translation.unwrap_or([0.0; 3])),
                ),
            };
            let world = parent * local;
            if !world.is_finite() {
                return Err(bad(n, "has a transform that is not finite"));
            }
            if let Some(mesh) = node.mesh {
                out.push(MeshInstance { mesh: mesh.value(), transform: world });
            }
            for c in node.children.iter().flatten().rev() {
                stack.push((c.value(), world));
            }
        }
        Ok(out)
    }
}
