//! The work budget (`[limits]` in a scene, `--limit KEY=N` on the command line): how much an
//! input may make Tessera do. A small file can ask for a lot (nodes × instances × triangles, a
//! PNG that decodes to gigabytes), so every count is checked against its limit before the work
//! is done, and the error names the limit, the count asked for and the key that raises it.

/// Limits on what one scene may ask for. The defaults fit every Khronos sample model in
/// `../shared/assets/gltf` and every shipped scene (`assets/scenes`) with room to spare; the
/// largest of them are listed beside each field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// `[[objects]]` in the scene (shipped scenes: one each).
    pub max_objects: u64,
    /// Mesh instances of one glTF file after `EXT_mesh_gpu_instancing` (SimpleInstancing: 125).
    pub max_instances: u64,
    /// Triangles of one glTF file after instancing (ClearCoatTest: 37,116), or of one
    /// generated mesh (a 4096 × 4096 sphere or grid, the most `segments`, `rings` and `cells`
    /// allow, is 33,554,432).
    pub max_triangles: u64,
    /// Texels of one decoded image (DamagedHelmet: 2048² = 4,194,304 per texture).
    pub max_texels: u64,
    /// Tessellation patches of the whole scene (shipped scenes: at most 1,024; the crack sweep's
    /// finest mesh: over 100,000).
    pub max_patches: u64,
}

impl Default for Budget {
    fn default() -> Self {
        Budget {
            max_objects: 4096,
            max_instances: 1 << 20,
            max_triangles: 1 << 24,
            max_texels: 1 << 26,
            max_patches: 1 << 22,
        }
    }
}

/// The budget's key names, as written in `[limits]` and `--limit`.
pub const BUDGET_KEYS: [&str; 5] = [
    "max_objects",
    "max_instances",
    "max_triangles",
    "max_texels",
    "max_patches",
];

impl Budget {
    /// Sets one limit by its key name; a message naming the accepted keys otherwise.
    pub fn set(&mut self, key: &str, value: u64) -> Result<(), String> {
        if value == 0 {
            return Err(format!("{key} = 0 would refuse everything; use a count ≥ 1"));
        }
        *match key {
            "max_objects" => &mut self.max_objects,
            "max_instances" => &mut self.max_instances,
            "max_triangles" => &mut self.max_triangles,
            "max_texels" => &mut self.max_texels,
            "max_patches" => &mut self.max_patches,
            _ => return Err(format!("{key:?} is not a limit; use one of {}", BUDGET_KEYS.join(", "))),
        } = value;
        Ok(())
    }

    /// Parses one `--limit KEY=N` value.
    pub fn parse_override(s: &str) -> Result<(String, u64), String> {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| format!("--limit {s:?}: write KEY=N, e.g. --limit max_texels=268435456"))?;
        let n = v
            .trim()
            .replace('_', "")
            .parse::<u64>()
            .map_err(|_| format!("--limit {s:?}: {v:?} is not a whole number"))?;
        let mut probe = Budget::default();
        probe.set(k.trim(), n).map_err(|m| format!("--limit {s:?}: {m}"))?;
        Ok((k.trim().to_string(), n))
    }

    /// The limits that differ from the default, as `--limit` overrides.
    pub fn overrides(&self) -> Vec<(String, u64)> {
        let d = Budget::default();
        let pairs = |b: &Budget| {
            [
                b.max_objects,
                b.max_instances,
                b.max_triangles,
                b.max_texels,
                b.max_patches,
            ]
        };
        BUDGET_KEYS
            .iter()
            .zip(pairs(self).into_iter().zip(pairs(&d)))
            .filter(|(_, (v, dv))| v != dv)
            .map(|(k, (v, _))| (k.to_string(), v))
            .collect()
    }

    /// The glTF importer's limits under this budget.
    pub fn gltf(&self) -> tessera_mesh::gltf::Limits {
        tessera_mesh::gltf::Limits {
            max_instances: self.max_instances,
            max_triangles: self.max_triangles,
            ..Default::default()
        }
    }

    /// The image decoder's limits under this budget.
    pub fn images(&self) -> tessera_normalmap::Limits {
        tessera_normalmap::Limits {
            max_texels: self.max_texels,
            ..Default::default()
        }
    }

    /// The error for `what` asking for `got` of the limit `key`.
    pub fn over(key: &str, what: &str, got: u64, limit: u64) -> String {
        format!(
            "{what} is {got}, over the budget of {limit}; if the input is trusted, raise it with `[limits] {key} = N` in the scene or `--limit {key}=N`"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_name_their_key_or_refuse() {
        assert_eq!(
            Budget::parse_override("max_texels=1_000"),
            Ok(("max_texels".to_string(), 1000))
        );
        assert!(Budget::parse_override("max_texel=4")
            .unwrap_err()
            .contains("use one of max_objects"));
        assert!(Budget::parse_override("max_texels").unwrap_err().contains("KEY=N"));
        assert!(Budget::parse_override("max_texels=-1")
            .unwrap_err()
            .contains("not a whole number"));
        assert!(Budget::parse_override("max_patches=0").unwrap_err().contains("≥ 1"));
    }

    #[test]
    fn every_key_sets_its_field() {
        for (i, k) in BUDGET_KEYS.iter().enumerate() {
            let mut b = Budget::default();
            b.set(k, 7 + i as u64).unwrap();
            let fields = [
                b.max_objects,
                b.max_instances,
                b.max_triangles,
                b.max_texels,
                b.max_patches,
            ];
            assert_eq!(fields.iter().filter(|&&v| v == 7 + i as u64).count(), 1, "{k}");
            assert_eq!(fields[i], 7 + i as u64, "{k}");
        }
    }
}
