//! The cameras a glTF file places on its nodes, in the file's world space (the node transforms
//! applied), so that `tessera view --camera N` can look through the author's own camera.

use std::path::Path;

use glam::Vec3;

use super::document::read_document;
use super::walk::for_each_node;
use crate::error::Result;

/// A camera's projection, as glTF gives it (angles in radians, distances in metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// `zfar = None`: an infinite far plane.
    Perspective { yfov: f32, znear: f32, zfar: Option<f32> },
    /// `ymag`: half the view's height.
    Orthographic { ymag: f32, znear: f32, zfar: f32 },
}

/// One camera placed in the default scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedCamera {
    pub position: Vec3,
    /// The node's −Z, unit length: where the camera looks.
    pub forward: Vec3,
    /// The node's +Y, unit length: up on screen.
    pub up: Vec3,
    pub projection: Projection,
    /// The `cameras` entry it instantiates.
    pub index: usize,
}

/// The cameras on the nodes of `path`'s default scene, in node order (reading the JSON only).
pub fn cameras(path: &Path, max_file_bytes: u64) -> Result<Vec<PlacedCamera>> {
    let doc = read_document(path, max_file_bytes)?;
    let mut out = Vec::new();
    for_each_node(&doc, |node, world| {
        if let Some(c) = node.camera() {
            let projection = match c.projection() {
                gltf::camera::Projection::Perspective(p) => Projection::Perspective {
                    yfov: p.yfov(),
                    znear: p.znear(),
                    zfar: p.zfar(),
                },
                gltf::camera::Projection::Orthographic(o) => Projection::Orthographic {
                    ymag: o.ymag(),
                    znear: o.znear(),
                    zfar: o.zfar(),
                },
            };
            out.push(PlacedCamera {
                position: world.transform_point3(Vec3::ZERO),
                forward: world.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z),
                up: world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y),
                projection,
                index: c.index(),
            });
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cameras_come_with_their_node_transforms() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("cameras.gltf");
        std::fs::write(
            &p,
            r#"{"asset":{"version":"2.0"},
            "cameras":[{"type":"perspective","perspective":{"yfov":0.7,"znear":0.01,"zfar":100}},
                       {"type":"orthographic","orthographic":{"xmag":2,"ymag":1.5,"znear":0.1,"zfar":50}}],
            "scenes":[{"nodes":[0,1]}],"scene":0,
            "nodes":[{"translation":[0.5,0.5,3],"camera":0},
                     {"translation":[0,4,0],"children":[2]},
                     {"rotation":[-0.7071068,0,0,0.7071068],"camera":1}]}"#,
        )
        .unwrap();
        let c = cameras(&p, 1 << 20).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].position, Vec3::new(0.5, 0.5, 3.0));
        assert!((c[0].forward - Vec3::NEG_Z).length() < 1e-6 && (c[0].up - Vec3::Y).length() < 1e-6);
        assert_eq!(
            c[0].projection,
            Projection::Perspective {
                yfov: 0.7,
                znear: 0.01,
                zfar: Some(100.0)
            }
        );
        // The child of a node 4 m up, turned −90° about X: it looks straight down, up is −Z.
        assert!((c[1].position - Vec3::new(0.0, 4.0, 0.0)).length() < 1e-6);
        assert!((c[1].forward - Vec3::NEG_Y).length() < 1e-5, "{}", c[1].forward);
        assert!((c[1].up - Vec3::NEG_Z).length() < 1e-5, "{}", c[1].up);
        assert!(matches!(c[1].projection, Projection::Orthographic { ymag, .. } if ymag == 1.5));
        assert_eq!(c[1].index, 1);
    }
}
