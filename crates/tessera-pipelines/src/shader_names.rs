//! The shader variant a pipeline key needs, named through the variant table
//! ([`crate::variants`], which `build.rs` compiles from). `None` as the normal map means the
//! wireframe variant, whose geometry stages compute and pass on nothing but position.

use crate::effects::NormalMap;
use crate::levels::{Domain, Spacing};
use crate::variants as v;

pub use crate::variants::{shade_parallax_frag, CBT_DEBUG_VERT, DEBUG_FRAG, DEBUG_VERT, MESH_PARALLAX_VERT, WIRE_FRAG};

/// The [`v::NORMAL_MAPS`] name of a shading variant.
fn nm_name(nm: Option<NormalMap>) -> &'static str {
    match nm {
        Some(n) => v::NORMAL_MAPS[n.index() as usize].0,
        None => "wire",
    }
}

/// The [`v::TANGENTS`] name: patches carry a tangent for tangent-space maps only.
fn tan(nm: Option<NormalMap>) -> &'static str {
    v::TANGENTS[(nm == Some(NormalMap::Tangent)) as usize].0
}

/// The leaf draw's vertex stage.
pub fn cbt_vert(nm: Option<NormalMap>) -> String {
    v::cbt_vert(nm_name(nm))
}
pub fn mesh_vert(nm: Option<NormalMap>) -> String {
    v::mesh_vert(nm_name(nm))
}
/// The static-mesh vertex stage that also reads and hands on `COLOR_0` (`color`) and
/// `TEXCOORD_1` (`uv1`); at least one of them.
pub fn mesh_extra_vert(nm: NormalMap, color: bool, uv1: bool) -> String {
    v::mesh_extra_vert(nm_name(Some(nm)), color, uv1)
}
/// The fragment stage that multiplies base colour by the vertex colour and/or reads the
/// second UV set.
pub fn shade_extra_frag(nm: NormalMap, color: bool, uv1: bool) -> String {
    v::shade_extra_frag(nm_name(Some(nm)), color, uv1)
}
/// The fragment stage that lights PBR materials by an environment (set 3), with or without
/// vertex colours and the second UV set.
pub fn shade_env_frag(nm: NormalMap, color: bool, uv1: bool) -> String {
    v::shade_env_frag(nm_name(Some(nm)), color, uv1)
}
/// The patch stages; `extra`: they also carry COLOR_0 and TEXCOORD_1 (shaded passes only).
pub fn patch_vert(nm: Option<NormalMap>, extra: bool) -> String {
    v::patch_vert(tan(nm), extra)
}
pub fn patch_tesc(d: Domain, nm: Option<NormalMap>, extra: bool) -> String {
    v::patch_tesc(d.name(), tan(nm), extra)
}
pub fn patch_tese(d: Domain, s: Spacing, nm: Option<NormalMap>, extra: bool) -> String {
    v::patch_tese(d.name(), s.name(), nm_name(nm), extra)
}
pub fn shade_frag(nm: NormalMap) -> String {
    v::shade_frag(nm_name(Some(nm)))
}
/// The debug views' evaluation stage.
pub fn debug_tese(d: Domain, s: Spacing) -> String {
    v::debug_tese(d.name(), s.name())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every name a key can ask for is a permutation the build compiles.
    #[test]
    fn every_variant_a_key_names_is_in_the_table() {
        let table: std::collections::HashSet<String> = [
            "mesh.vert",
            "cbt.vert",
            "shade.frag",
            "patch.vert",
            "patch.tesc",
            "patch.tese",
            "wire.frag",
            "debug.frag",
        ]
        .iter()
        .flat_map(|f| v::permutations(f).into_iter().map(|(n, _)| n))
        .collect();
        let maps = [NormalMap::None, NormalMap::Tangent, NormalMap::Object];
        let mut names = vec![
            MESH_PARALLAX_VERT.to_string(),
            WIRE_FRAG.to_string(),
            DEBUG_VERT.to_string(),
            CBT_DEBUG_VERT.to_string(),
            DEBUG_FRAG.to_string(),
            cbt_vert(None),
        ];
        for d in [Domain::Quads, Domain::Triangles] {
            for s in [Spacing::Equal, Spacing::FractionalOdd, Spacing::FractionalEven] {
                names.push(debug_tese(d, s));
            }
        }
        names.extend([false, true].map(shade_parallax_frag));
        for nm in maps.map(Some).into_iter().chain([None]) {
            names.push(mesh_vert(nm));
            for extra in [false, true] {
                if nm.is_none() && extra {
                    continue; // wireframes carry nothing extra
                }
                names.push(patch_vert(nm, extra));
                for d in [Domain::Quads, Domain::Triangles] {
                    names.push(patch_tesc(d, nm, extra));
                    for s in [Spacing::Equal, Spacing::FractionalOdd, Spacing::FractionalEven] {
                        names.push(patch_tese(d, s, nm, extra));
                    }
                }
            }
        }
        for nm in maps {
            names.push(shade_frag(nm));
            names.push(cbt_vert(Some(nm)));
            for (c, u) in [(true, false), (false, true), (true, true)] {
                names.push(mesh_extra_vert(nm, c, u));
                names.push(shade_extra_frag(nm, c, u));
            }
            for (c, u) in [(false, false), (true, false), (false, true), (true, true)] {
                names.push(shade_env_frag(nm, c, u));
            }
        }
        for n in &names {
            assert!(table.contains(n), "{n} is not in the variant table");
        }
        assert!(names.len() > 60, "{} names", names.len());
    }
}
