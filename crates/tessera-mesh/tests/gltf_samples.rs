//! The Khronos sample models in `../shared/assets/gltf/` load with what each is there to test:
//! quantized attributes, instancing, vertex colours, emissive strength, sampler wrap modes,
//! alpha modes and texture transforms. Absent shared assets skip with a notice
//! (`TESSERA_REQUIRE_SHARED=1` makes that a failure).

use std::path::PathBuf;

use tessera_mesh::gltf::{load, AlphaMode, Model, Wrap};

fn model(rel: &str) -> Option<Model> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/gltf")
        .join(rel);
    if !p.exists() {
        assert!(
            std::env::var("TESSERA_REQUIRE_SHARED").map_or(true, |v| v != "1"),
            "TESSERA_REQUIRE_SHARED=1 but {} is missing",
            p.display()
        );
        eprintln!("skipping: shared asset {} is absent", p.display());
        return None;
    }
    Some(load(&p, Default::default()).unwrap_or_else(|e| panic!("{e}")))
}

#[test]
fn quantized_avocado_loads_at_its_real_size_with_uvs_in_its_texture() {
    let Some(s) = model("Avocado/glTF-Quantized/Avocado.gltf") else {
        return;
    };
    let (lo, hi) = s.mesh.bounds().unwrap();
    let size = hi - lo;
    // The float model is 6.3 cm tall; u16 positions × the node's 3.84e-6 scale give the same.
    assert!((size.y - 0.063).abs() < 0.002, "{size}");
    // u16 UVs through the base colour's KHR_texture_transform land inside the texture (the
    // importer keeps UVs as stored; the renderer applies each slot's transform).
    let t = s.materials[0].base_color_texture.expect("a base colour texture");
    let xf = t.transform.expect("the quantized model's UV transform");
    assert!(
        s.mesh.uvs.iter().any(|uv| uv.x > 1.5 || uv.y > 1.5),
        "UVs are stored quantized"
    );
    assert!(s
        .mesh
        .uvs
        .iter()
        .map(|&uv| xf.apply(uv))
        .all(|uv| (-0.01..=1.01).contains(&uv.x) && (-0.01..=1.01).contains(&uv.y)));
    // i8 normalised normals come out unit length.
    assert!(s.mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-3));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn instanced_cubes_are_flattened_one_per_instance() {
    let Some(s) = model("SimpleInstancing/glTF/SimpleInstancing.gltf") else {
        return;
    };
    // 125 instances of a 24-vertex cube.
    assert_eq!(s.mesh.positions.len(), 125 * 24);
    let (lo, hi) = s.mesh.bounds().unwrap();
    assert!((hi - lo).min_element() > 5.0, "the instances spread out: {lo} .. {hi}");
}

#[test]
fn vertex_colours_are_read() {
    let Some(s) = model("BoxVertexColors/glTF/BoxVertexColors.gltf") else {
        return;
    };
    assert_eq!(s.mesh.colors.len(), s.mesh.positions.len());
    let distinct: std::collections::HashSet<[u32; 4]> =
        s.mesh.colors.iter().map(|c| c.to_array().map(f32::to_bits)).collect();
    assert!(distinct.len() > 4, "{} colours", distinct.len());
}

#[test]
fn materials_carry_what_the_test_models_test() {
    if let Some(s) = model("EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf") {
        let strengths: Vec<f32> = s.materials.iter().map(|m| m.emissive_strength).collect();
        assert!(strengths.iter().any(|&v| v > 1.0), "{strengths:?}");
    }
    if let Some(s) = model("TextureSettingsTest/glTF/TextureSettingsTest.gltf") {
        let wraps: Vec<[Wrap; 2]> = s
            .materials
            .iter()
            .filter_map(|m| m.base_color_texture)
            .map(|t| t.wrap)
            .collect();
        assert!(wraps.iter().any(|w| w.contains(&Wrap::Clamp)), "{wraps:?}");
        assert!(wraps.iter().any(|w| w.contains(&Wrap::MirroredRepeat)), "{wraps:?}");
        assert!(s.materials.iter().any(|m| m.double_sided));
    }
    if let Some(s) = model("AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf") {
        let modes: Vec<AlphaMode> = s.materials.iter().map(|m| m.alpha_mode).collect();
        assert!(modes.contains(&AlphaMode::Blend), "{modes:?}");
        assert!(
            modes.iter().any(|m| matches!(m, AlphaMode::Mask(c) if *c != 0.5)),
            "{modes:?}"
        );
    }
    if let Some(s) = model("TextureTransformTest/glTF/TextureTransformTest.gltf") {
        let rotated = s
            .materials
            .iter()
            .filter_map(|m| m.base_color_texture.and_then(|t| t.transform))
            .any(|t| (t.rotation - std::f32::consts::FRAC_PI_8).abs() < 1e-5);
        assert!(rotated);
    }
}
