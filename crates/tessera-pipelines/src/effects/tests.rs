//! Effect sets, their names, and the pipeline keys and labels they make.

use tessera_vk::vk;

use super::*;
use crate::levels::{Domain, Spacing};

fn target() -> TargetDesc {
    TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT)
}

/// Every shading part on at once, and a tessellated, double-sided geometry.
fn everything() -> EffectSet {
    EffectSet {
        shading: Shading {
            normal_map: NormalMap::Tangent,
            albedo_texture: true,
            emissive_texture: true,
            vertex_color: true,
            uv_transform: true,
            uv1: true,
            alpha: Alpha::Blend,
            pbr: true,
            metal_rough_texture: true,
            occlusion_texture: true,
            pbr_ext: PbrExtensions {
                clearcoat: true,
                ..Default::default()
            },
            environment: true,
            specular_aa: SpecularAa::Both,
            specular: true,
            parallax: Some(Parallax {
                method: ParallaxMethod::Occlusion,
                shadows: true,
                depth: true,
                debug_uv: false,
                precomputed_lod: true,
            }),
        },
        geometry: Geometry {
            primitive: Primitive::Lines,
            tessellation: None,
            subdivision: None,
            double_sided: true,
        },
        ..Default::default()
    }
}

#[test]
fn labels_name_every_shading_part_in_a_fixed_order() {
    let mut k = everything().pipeline_keys(&target())[0];
    let ext: String = k.shading.pbr_ext.names().iter().map(|n| format!("/{n}")).collect();
    assert_eq!(
        k.label(),
        format!(
            "shaded/normal_map_tangent/albedo_texture/emissive_texture/vertex_color/texture_transform/texcoord_1\
             /alpha_blend/pbr/metallic_roughness_texture/occlusion_texture{ext}/environment/specular_aa_{}/lines\
             /specular/parallax_{}_shadows_depth_lod/static_mesh/double_sided",
            SpecularAa::Both.name(),
            ParallaxMethod::Occlusion.name()
        )
    );
    k.pass = Pass::Wire;
    k.geometry.tessellation = Some(Tessellation {
        domain: Domain::Quads,
        spacing: Spacing::Equal,
        mode: LevelMode::Adaptive,
        displace: true,
    });
    assert_eq!(
        k.label(),
        format!(
            "wire/tessellated_{}_{}_adaptive_displaced/double_sided",
            Domain::Quads.name(),
            Spacing::Equal.name()
        )
    );
}

/// An effect is one field of `Shading` or `Geometry`: the keys carry both parts whole, so a field
/// added to either reaches the shaded pass's key with no line of `pipeline_keys` naming it, and a
/// wireframe pass drops all of the shading and keeps all of the geometry.
#[test]
fn keys_carry_the_parts_whole() {
    let all = EffectSet {
        wireframe: Wireframe::Overlay,
        ..everything()
    };
    let keys = all.pipeline_keys(&target());
    assert_eq!(
        (keys.len(), keys[0].pass, keys[1].pass),
        (2, Pass::Shaded, Pass::WireOverlay)
    );
    assert_eq!(keys[0].shading, all.shading);
    assert_eq!(
        keys[1].shading,
        Shading::default(),
        "a wireframe needs no shading input"
    );
    assert!(keys.iter().all(|k| k.geometry == all.geometry && k.target == target()));
    let debug = EffectSet {
        debug_view: true,
        ..everything()
    };
    let key = debug.pipeline_keys(&target())[0];
    assert_eq!((key.pass, key.shading), (Pass::Debug, debug.shading));
}

#[test]
fn only_requested_effects_appear() {
    let plain = EffectSet {
        shading: Shading {
            albedo_texture: true,
            specular: true,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(plain.names(), vec!["phong", "albedo_texture", "specular"]);
    let keys = plain.pipeline_keys(&target());
    assert_eq!(keys.len(), 1);
    assert!(!keys[0].is_tessellated());
    assert_eq!(
        keys[0].label(),
        "shaded/vertex_normal/albedo_texture/specular/static_mesh"
    );

    let paved = EffectSet {
        shading: Shading {
            albedo_texture: true,
            normal_map: NormalMap::Tangent,
            specular: true,
            ..Default::default()
        },
        geometry: Geometry {
            tessellation: Some(Tessellation {
                domain: Domain::Quads,
                spacing: Spacing::Equal,
                mode: LevelMode::Fixed,
                displace: true,
            }),
            ..Default::default()
        },
        wireframe: Wireframe::Overlay,
        debug_view: false,
    };
    let keys = paved.pipeline_keys(&target());
    assert_eq!(keys.len(), 2);
    assert_eq!(keys[1].pass, Pass::WireOverlay);
    assert_eq!(
        keys[1].shading.normal_map,
        NormalMap::None,
        "wireframe never needs the normal map"
    );
    assert!(paved.names().contains(&"displacement".to_string()));
    assert!(paved.names().contains(&"tessellation_quads_equal_fixed".to_string()));
}

/// Compute subdivision: the leaf draw's own vertex stage, no vertex buffer, the depth as a
/// specialisation constant, in the shaded, wireframe and debug passes.
#[test]
fn subdivision_keys_describe_the_leaf_draw() {
    let subdivided = EffectSet {
        shading: Shading {
            normal_map: NormalMap::Tangent,
            specular: true,
            ..Default::default()
        },
        geometry: Geometry {
            subdivision: Some(20),
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(subdivided.names().contains(&"subdivision_cbt".to_string()));
    let key = subdivided.pipeline_keys(&target())[0];
    assert_eq!(key.label(), "shaded/normal_map_tangent/specular/subdivided_cbt_d20");
    let d = crate::describe(&key).unwrap();
    assert_eq!(d.vertex_shader(), "cbt.nm1.vert");
    assert_eq!((d.spec.cbt_depth, d.patch_control_points), (20, 0));
    assert!(
        crate::describe::vertex_input(&key, &[]).0.is_empty(),
        "no vertex buffer"
    );
    let wire = EffectSet {
        wireframe: Wireframe::Only,
        ..subdivided
    };
    let d = crate::describe(&wire.pipeline_keys(&target())[0]).unwrap();
    assert_eq!(d.vertex_shader(), "cbt.wire.vert");
    assert_eq!(d.stages.last().unwrap().1, "wire.frag");
    assert_eq!((d.polygon_mode, d.spec.cbt_depth), (vk::PolygonMode::LINE, 20));
    let debug = EffectSet {
        debug_view: true,
        ..subdivided
    };
    let d = crate::describe(&debug.pipeline_keys(&target())[0]).unwrap();
    assert_eq!(d.vertex_shader(), "cbt.dbg.vert");
    assert_eq!(d.stages.last().unwrap().1, "debug.frag");
    assert_eq!(d.spec.cbt_depth, 20);
}
