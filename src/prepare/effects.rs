//! The effects a part runs, from its object and material: only what they ask for, and nothing a
//! wireframe-only object cannot show ([`EffectSet`]: its shading and its geometry).

use tessera_mesh::Mesh;
use tessera_pipelines::{
    self as pipelines, EffectSet, Geometry, NormalMap, Parallax, PbrExtensions, Tessellation, Wireframe,
};

use super::materials::{MatDesc, NormalDesc};
use crate::scene::{Object, Shading};

/// Whether a material displaces (a scale of exactly 0 displaces nothing, so it is no
/// displacement work).
pub(super) fn displaces(m: &MatDesc) -> bool {
    m.displace && m.height.is_some() && m.height_scale != 0.0
}

/// The glTF shading extensions a lit PBR part runs: only the layers and maps its material has.
fn pbr_extensions(m: &MatDesc, pbr: bool, unlit: bool, has_normal: bool) -> PbrExtensions {
    if !pbr {
        return PbrExtensions::default();
    }
    let lit = !unlit;
    let coat = m.clearcoat.as_ref().filter(|c| lit && c.factor > 0.0);
    let coat_normal = coat.is_some_and(|c| c.normal_map.is_some()) && m.normal_space == NormalMap::Tangent;
    PbrExtensions {
        unlit,
        clearcoat: coat.is_some(),
        clearcoat_texture: coat.is_some_and(|c| c.map.is_some()),
        clearcoat_roughness_texture: coat.is_some_and(|c| c.roughness_map.is_some()),
        clearcoat_normal_texture: coat_normal,
        specular_texture: lit && m.specular_map.is_some(),
        specular_color_texture: lit && m.specular_color_map.is_some(),
        no_base_normal_texture: coat_normal && !has_normal,
    }
}

/// The effects a part of `obj` with material `m` runs: only what its material and object ask
/// for, and nothing a wireframe-only object cannot show.
pub(super) fn effects(obj: &Object, m: &MatDesc, mesh: &Mesh) -> EffectSet {
    let tessellation = obj.tessellation.as_ref().map(|t| Tessellation {
        domain: t.domain,
        spacing: t.spacing,
        mode: t.mode,
        displace: displaces(m),
    });
    EffectSet {
        shading: shading(obj, m, mesh, tessellation.is_some()),
        geometry: Geometry {
            primitive: tessera_pipelines::Primitive::Triangles,
            tessellation,
            subdivision: obj.subdivision.map(|s| s.max_depth as u8),
            double_sided: m.double_sided,
        },
        wireframe: obj.wireframe,
        debug_view: false,
    }
}

/// How a part of `obj` with material `m` is shaded (`tessellated`: its object is).
fn shading(obj: &Object, m: &MatDesc, mesh: &Mesh, tessellated: bool) -> pipelines::Shading {
    let wire_only = obj.wireframe == Wireframe::Only;
    let pbr = !wire_only
        && obj
            .shading
            .unwrap_or(if m.gltf { Shading::Pbr } else { Shading::Phong })
            == Shading::Pbr;
    // KHR_materials_unlit reads the base colour only.
    let unlit = pbr && m.unlit;
    let has_normal = !wire_only && !unlit && !matches!(m.normal, NormalDesc::None);
    let pbr_ext = pbr_extensions(m, pbr, unlit, has_normal);
    let lit = pbr && !unlit;
    let mut sh = pipelines::Shading {
        albedo_texture: !wire_only && m.albedo.is_some(),
        emissive_texture: !wire_only && !unlit && m.emissive_map.is_some(),
        pbr,
        // Maps only where the BRDF that reads them runs.
        metal_rough_texture: lit && m.metal_rough_map.is_some(),
        occlusion_texture: lit && m.occlusion_map.is_some(),
        pbr_ext,
        // Set by the builder where the scene has an environment.
        environment: false,
        specular_aa: match obj.specular_aa.unwrap_or(m.specular_aa) {
            // Toksvig reads the normal map's mip lengths: nothing to read without one.
            pipelines::SpecularAa::Toksvig if !has_normal => pipelines::SpecularAa::None,
            pipelines::SpecularAa::Both if !has_normal => pipelines::SpecularAa::Geometric,
            _ if wire_only || unlit => pipelines::SpecularAa::None,
            aa => aa,
        },
        uv_transform: false,
        uv1: false,
        alpha: match m.alpha_mode {
            _ if wire_only => pipelines::Alpha::Opaque,
            tessera_mesh::gltf::AlphaMode::Opaque => pipelines::Alpha::Opaque,
            tessera_mesh::gltf::AlphaMode::Mask(_) => pipelines::Alpha::Mask,
            tessera_mesh::gltf::AlphaMode::Blend => pipelines::Alpha::Blend,
        },
        // Not with parallax (parallax needs a normal map and no tessellation).
        vertex_color: !(wire_only || mesh.colors.is_empty() || has_normal && m.parallax.is_some() && !tessellated),
        normal_map: match (has_normal, pbr_ext.no_base_normal_texture) {
            (true, _) => m.normal_space,
            // The coat's normal map alone still needs the tangent frame.
            (false, true) => NormalMap::Tangent,
            (false, false) => NormalMap::None,
        },
        specular: !wire_only && m.specular.max_element() > 0.0,
        parallax: m.parallax.filter(|_| has_normal && !tessellated).map(|p| Parallax {
            method: p.method,
            shadows: p.shadows,
            depth: p.depth,
            debug_uv: p.debug_uv,
            precomputed_lod: p.precomputed_lod,
        }),
    };
    (sh.uv_transform, sh.uv1) = uv_sets(m, mesh, &sh, has_normal);
    sh
}

/// Per-slot UV sets and transforms, only where a slot that is read needs them: whether any read
/// slot is transformed, and whether any reads `TEXCOORD_1`.
fn uv_sets(m: &MatDesc, mesh: &Mesh, sh: &pipelines::Shading, has_normal: bool) -> (bool, bool) {
    let x = sh.pbr_ext;
    let read = [
        sh.albedo_texture,
        has_normal,
        sh.emissive_texture,
        sh.metal_rough_texture,
        sh.occlusion_texture,
        x.clearcoat_texture,
        x.clearcoat_roughness_texture,
        x.clearcoat_normal_texture,
        x.specular_texture,
        x.specular_color_texture,
    ];
    let slots = || m.uv.iter().zip(read).filter(|(_, r)| *r).map(|(s, _)| s);
    let uv_transform = slots().any(|s| !s.is_plain());
    let uv1 = slots().any(|s| s.set == 1) && !mesh.uvs1.is_empty() && sh.parallax.is_none();
    (uv_transform, uv1)
}
