//! `KHR_lights_punctual`: the point, spot and directional lights a glTF file places on its
//! nodes, in the file's world space (the node transforms applied).

use std::path::Path;

use glam::Vec3;

use super::document::read_document;
use super::walk::for_each_node;
use crate::error::Result;

/// What kind of light, with glTF's cone half-angles (radians) for spots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PunctualKind {
    Point,
    Directional,
    Spot { inner: f32, outer: f32 },
}

/// One light of a glTF file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PunctualLight {
    pub kind: PunctualKind,
    pub position: Vec3,
    /// Where the light points: the node's −Z, unit length.
    pub direction: Vec3,
    pub color: [f32; 3],
    /// Candela for point and spot lights, lux for directional ones.
    pub intensity: f32,
    pub range: Option<f32>,
}

/// The lights on the nodes of `path`'s default scene (reading the JSON only, no buffers).
pub fn lights(path: &Path, max_file_bytes: u64) -> Result<Vec<PunctualLight>> {
    let doc = read_document(path, max_file_bytes)?;
    let mut out = Vec::new();
    for_each_node(&doc, |node, world| {
        if let Some(l) = node.light() {
            let kind = match l.kind() {
                gltf::khr_lights_punctual::Kind::Point => PunctualKind::Point,
                gltf::khr_lights_punctual::Kind::Directional => PunctualKind::Directional,
                gltf::khr_lights_punctual::Kind::Spot {
                    inner_cone_angle,
                    outer_cone_angle,
                } => PunctualKind::Spot {
                    inner: inner_cone_angle,
                    outer: outer_cone_angle,
                },
            };
            out.push(PunctualLight {
                kind,
                position: world.transform_point3(Vec3::ZERO),
                direction: world.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z),
                color: l.color(),
                intensity: l.intensity(),
                range: l.range(),
            });
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lights_come_with_their_node_transforms() {
        let dir = std::env::temp_dir().join(format!("tessera-lights-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("lights.gltf");
        std::fs::write(
            &p,
            r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],
            "extensions":{"KHR_lights_punctual":{"lights":[
              {"type":"point","color":[1,0.5,0.25],"intensity":3,"range":4},
              {"type":"spot","spot":{"innerConeAngle":0.1,"outerConeAngle":0.5}}]}},
            "scenes":[{"nodes":[0,1]}],"scene":0,
            "nodes":[{"translation":[1,2,3],"extensions":{"KHR_lights_punctual":{"light":0}}},
                     {"rotation":[-0.7071068,0,0,0.7071068],"extensions":{"KHR_lights_punctual":{"light":1}}}]}"#,
        )
        .unwrap();
        let l = lights(&p, 1 << 20).unwrap();
        assert_eq!(l.len(), 2);
        assert_eq!(l[0].kind, PunctualKind::Point);
        assert_eq!(l[0].position, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(
            (l[0].intensity, l[0].range, l[0].color),
            (3.0, Some(4.0), [1.0, 0.5, 0.25])
        );
        // Rotated −90° about X, the spot's −Z points down.
        assert!((l[1].direction - Vec3::NEG_Y).length() < 1e-5, "{:?}", l[1].direction);
        assert!(matches!(l[1].kind, PunctualKind::Spot { inner, outer } if inner == 0.1 && outer == 0.5));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
