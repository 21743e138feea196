//! The fuzz targets of `fuzz/` (scene TOML, glTF and GLB import, image → height → normal map,
//! tangents on arbitrary buffers, simplify and bake) as bounded proptests, so `make test` runs
//! them on stable Rust: random bytes, and random mutations of valid inputs (bytes overwritten,
//! inserted and cut; 32-bit fields such as GLB chunk lengths replaced). Nothing may panic and
//! every rejection is one line.

#[path = "../../fuzz/targets.rs"]
mod targets;

use proptest::prelude::*;

/// Cases per byte-level target: 1,000 in `make test`; `TESSERA_FUZZ_CASES` runs longer.
fn cases(default: u32) -> u32 {
    std::env::var("TESSERA_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A fixed seed, so `make test` is the same run everywhere; `TESSERA_FUZZ_SEED` explores others.
fn seed() -> proptest::test_runner::RngSeed {
    proptest::test_runner::RngSeed::Fixed(
        std::env::var("TESSERA_FUZZ_SEED")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0x07e5_5e7a),
    )
}

fn repo() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Valid scenes to mutate: every built-in one.
fn scene_seeds() -> Vec<Vec<u8>> {
    let mut v: Vec<Vec<u8>> = std::fs::read_dir(repo().join("assets/scenes"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| std::fs::read(e.path()).unwrap())
        .collect();
    v.sort();
    v
}

/// Valid and broken glTF files to mutate: a cube as GLB, and the bad-input corpus's.
fn gltf_seeds() -> Vec<Vec<u8>> {
    let mut cube = tessera_mesh::generate::cube(1.0);
    cube.tangents.clear();
    let mut v = vec![tessera_bake::glb::write_glb(&cube, &serde_json::json!({}), &[], "fuzz").unwrap()];
    for e in std::fs::read_dir(repo().join("tests/bad_inputs"))
        .unwrap()
        .filter_map(|e| e.ok())
    {
        let p = e.path();
        if matches!(p.extension().and_then(|x| x.to_str()), Some("gltf" | "glb")) {
            v.push(std::fs::read(p).unwrap());
        }
    }
    v.sort();
    v
}

/// Valid images to mutate, generated: 8- and 16-bit grey, 8-bit RGB.
fn valid_image_seeds() -> Vec<Vec<u8>> {
    let enc = |img: image::DynamicImage| {
        let mut c = std::io::Cursor::new(Vec::new());
        img.write_to(&mut c, image::ImageFormat::Png).unwrap();
        c.into_inner()
    };
    let g8 = image::GrayImage::from_fn(24, 16, |x, y| image::Luma([((x * 13 + y * 7) % 256) as u8]));
    let g16 =
        image::ImageBuffer::<image::Luma<u16>, _>::from_fn(16, 24, |x, y| image::Luma([(x * 3000 + y * 977) as u16]));
    let rgb = image::RgbImage::from_fn(8, 8, |x, y| image::Rgb([x as u8 * 30, y as u8 * 30, 90]));
    vec![
        enc(image::DynamicImage::ImageLuma8(g8)),
        enc(image::DynamicImage::ImageLuma16(g16)),
        enc(image::DynamicImage::ImageRgb8(rgb)),
    ]
}

/// The valid images, and the corpus's broken ones.
fn image_seeds() -> Vec<Vec<u8>> {
    let mut v = valid_image_seeds();
    // The corpus's images: truncated, mislabelled, 0×0, and the 16384² decompression bomb.
    let mut corpus: Vec<_> = std::fs::read_dir(repo().join("tests/bad_inputs"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("png"))
        .collect();
    corpus.sort();
    v.extend(corpus.iter().map(|p| std::fs::read(p).unwrap()));
    v
}

/// Edits applied to a seed: (position fraction, kind, value).
fn mutate(seed: &[u8], edits: &[(f64, u8, u32)]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for &(at, kind, value) in edits {
        if v.is_empty() {
            v.push(value as u8);
            continue;
        }
        let i = ((at * v.len() as f64) as usize).min(v.len() - 1);
        match kind % 5 {
            0 => v[i] = value as u8,
            1 => v.insert(i, value as u8),
            2 => {
                v.truncate(i);
            }
            3 => {
                // A 32-bit field (a chunk length, a count, an offset) replaced.
                let b = value.to_le_bytes();
                for (k, byte) in b.iter().enumerate() {
                    if i + k < v.len() {
                        v[i + k] = *byte;
                    }
                }
            }
            _ => {
                let end = (i + (value as usize % 16)).min(v.len());
                v.drain(i..end);
            }
        }
    }
    v
}

fn edits() -> impl Strategy<Value = Vec<(f64, u8, u32)>> {
    prop::collection::vec(
        (
            0.0f64..1.0,
            any::<u8>(),
            prop_oneof![any::<u32>(), 0u32..64, Just(u32::MAX)],
        ),
        1..6,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(1000), rng_seed: seed(), ..ProptestConfig::default() })]

    #[test]
    fn scene_toml(seed in 0usize..64, e in edits(), random in prop::collection::vec(any::<u8>(), 0..512), raw in any::<bool>()) {
        let dir = tempfile::tempdir().unwrap();
        let seeds = scene_seeds();
        let data = if raw { random } else { mutate(&seeds[seed % seeds.len()], &e) };
        targets::scene_toml(&data, dir.path());
    }

    #[test]
    fn gltf_import(seed in 0usize..64, e in edits(), random in prop::collection::vec(any::<u8>(), 0..512), raw in any::<bool>()) {
        let dir = tempfile::tempdir().unwrap();
        let seeds = gltf_seeds();
        let data = if raw { random } else { mutate(&seeds[seed % seeds.len()], &e) };
        targets::gltf_import(&data, dir.path());
    }

    #[test]
    fn height_to_normal(seed in 0usize..3, e in edits(), random in prop::collection::vec(any::<u8>(), 0..256), raw in any::<bool>()) {
        let seeds = image_seeds();
        let data = if raw { random } else { mutate(&seeds[seed], &e) };
        targets::height_to_normal(&data);
    }

    #[test]
    fn tangents(data in prop::collection::vec(any::<u8>(), 0..4096)) {
        targets::tangents(&data);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(1000) / 4, rng_seed: seed(), ..ProptestConfig::default() })]

    #[test]
    fn simplify_and_bake(data in prop::collection::vec(any::<u8>(), 0..4096)) {
        targets::simplify_and_bake(&data);
    }
}

#[test]
fn the_seeds_are_accepted_where_valid() {
    // The mutation tests start from real inputs: the valid seeds really load.
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("cube.glb");
    std::fs::write(
        &glb,
        gltf_seeds()
            .into_iter()
            .find(|s| s.starts_with(b"glTF") && s.len() > 1000)
            .unwrap(),
    )
    .unwrap();
    assert!(tessera_mesh::gltf::load(&glb, Default::default()).is_ok());
    for s in valid_image_seeds() {
        assert!(image::load_from_memory(&s).is_ok());
    }
}
