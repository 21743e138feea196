//! Keys that would do nothing where they stand are errors that say why, so that a scene never
//! silently ignores what its author wrote.

use super::file::{FileMaterial, FileObject};
use super::SceneError;
use super::Validator;

/// The shape keys each mesh reads.
pub fn map_mesh_keys(mesh: &str) -> &'static [&'static str] {
    match mesh {
        "grid" => &["size", "cells", "uv_repeat"],
        "quad" => &["size", "uv_repeat"],
        "heightfield" => &["size", "cells", "uv_repeat", "normals"],
        "cube" => &["size"],
        "sphere" => &["radius", "segments", "rings"],
        "torus" => &["radius", "minor_radius", "segments", "rings"],
        "cylinder" => &["radius", "length", "segments"],
        "gltf" => &["path"],
        _ => &[],
    }
}

impl Validator<'_> {
    pub(super) fn unused_object_keys(&self, i: usize, o: &FileObject) -> Result<(), SceneError> {
        let takes = map_mesh_keys(&o.mesh);
        if takes.is_empty() {
            return Ok(()); // an unknown mesh is reported by the caller
        }
        for (key, set) in [
            ("size", o.size.is_some()),
            ("cells", o.cells.is_some()),
            ("uv_repeat", o.uv_repeat.is_some()),
            ("radius", o.radius.is_some()),
            ("minor_radius", o.minor_radius.is_some()),
            ("length", o.length.is_some()),
            ("segments", o.segments.is_some()),
            ("rings", o.rings.is_some()),
        ] {
            if set && !takes.contains(&key) {
                return Err(self.err(
                    format!("objects[{i}].{key}"),
                    format!(
                        "has no effect on mesh = {:?}, which takes {}; remove it",
                        o.mesh,
                        takes.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    pub(super) fn unused_material_keys(
        &self,
        name: &str,
        m: &FileMaterial,
        normal_from_file: bool,
    ) -> Result<(), SceneError> {
        if !normal_from_file {
            return Ok(());
        }
        for (key, set) in [
            ("normal_kernel", m.normal_kernel.is_some()),
            ("normal_strength", m.normal_strength.is_some()),
            ("normal_map_size", m.normal_map_size.is_some()),
        ] {
            if set {
                return Err(self.err(
                    format!("materials.{name}.{key}"),
                    "has no effect on a normal map read from a file (it shapes derived maps only); remove it, or use normal_map = \"derive\"",
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mesh_names_the_keys_it_reads() {
        assert!(map_mesh_keys("quad").contains(&"size") && !map_mesh_keys("quad").contains(&"cells"));
        assert!(!map_mesh_keys("sphere").contains(&"size"));
        assert!(map_mesh_keys("nonsense").is_empty());
    }
}
