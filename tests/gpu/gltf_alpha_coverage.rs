//! glTF `alphaMode = MASK` on a multisampled target uses alpha-to-coverage (issue "Real glTF
//! assets"): the edge the cutoff draws through a texture is antialiased like a geometric one,
//! where one sample per pixel cuts it hard. The image's alpha stays opaque either way.

use crate::common;

use common::gltf_build::{bytes, gltf, F32, U16};
use common::Gpu;
use tessera::RenderOptions;

/// A 40 m quad whose texture is red with alpha rising from 0 to 1 across u, cut at 0.5: the
/// cut runs down the middle of the view, far from any geometric edge.
fn masked_quad() -> String {
    let pos = [
        -20.0f32, 0.0, 20.0, 20.0, 0.0, 20.0, 20.0, 0.0, -20.0, -20.0, 0.0, -20.0,
    ];
    let nrm = [0.0f32, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let uv = [0.0f32, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
    let idx = [0u16, 1, 2, 0, 2, 3];
    gltf(
        &[
            (bytes(&pos, F32), None),
            (bytes(&nrm, F32), None),
            (bytes(&idx, U16), None),
            (bytes(&uv, F32), None),
        ],
        r#""accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-20,0,-20],"max":[20,0,20]},
        {"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"},
        {"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"},
        {"bufferView":3,"componentType":5126,"count":4,"type":"VEC2"}],
        "images":[{"uri":"ramp.png"}],"textures":[{"source":0}],
        "materials":[{"alphaMode":"MASK","alphaCutoff":0.5,"pbrMetallicRoughness":{"metallicFactor":0,"roughnessFactor":1,"baseColorTexture":{"index":0}}}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1,"TEXCOORD_0":3},"indices":2,"material":0}]}],
        "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0"#,
    )
}

/// Per row, the pixels strictly between the background (left end) and the quad (right end) in
/// red, with a margin of 20 levels on either side.
fn intermediate_pixels(img: &image::RgbaImage) -> (u32, u32) {
    let (mut total, mut rows) = (0, 0);
    for y in 0..img.height() {
        let bg = img.get_pixel(0, y).0[0] as i32;
        let fg = img.get_pixel(img.width() - 1, y).0[0] as i32;
        if fg - bg < 60 {
            continue;
        }
        rows += 1;
        total += (0..img.width())
            .filter(|&x| {
                let r = img.get_pixel(x, y).0[0] as i32;
                r > bg + 20 && r < fg - 20
            })
            .count() as u32;
    }
    (total, rows)
}

#[test]
fn masked_edges_are_antialiased_by_coverage_with_msaa() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    image::RgbaImage::from_fn(64, 64, |x, _| image::Rgba([230, 20, 20, (x * 4) as u8]))
        .save(d.join("ramp.png"))
        .unwrap();
    std::fs::write(d.join("quad.gltf"), masked_quad()).unwrap();
    let mut gpu = Gpu::new();
    let mut render = |samples: u32| {
        let text = format!(
            "[render]\nwidth = 160\nheight = 120\nsamples = {samples}\nbackground = [0.05, 0.05, 0.3]\nambient = [0.3, 0.3, 0.3]\n[camera]\nposition = [0.0, 4.0, 3.0]\ntarget = [0, 0, 0]\n[[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nintensity = 2\n[[objects]]\nmesh = \"gltf\"\npath = \"quad.gltf\"\n"
        );
        let s = tessera::scene::Scene::parse(&d.join("s.toml"), &text).unwrap();
        let frame = gpu.render(&s, &RenderOptions::default());
        (common::srgb(&frame).clone(), common::pipelines_used(&frame))
    };
    let (hard, used1) = render(1);
    let (soft, used4) = render(4);
    assert!(used1.iter().all(|l| !l.contains("alpha_to_coverage")), "{used1:?}");
    assert!(
        used4.iter().any(|l| l.contains("alpha_mask/alpha_to_coverage")),
        "{used4:?}"
    );
    let (h, rows_h) = intermediate_pixels(&hard);
    let (s, rows_s) = intermediate_pixels(&soft);
    println!("intermediate pixels along the cut: 1 sample {h} over {rows_h} rows, 4 samples {s} over {rows_s} rows");
    assert!(
        rows_h >= 100 && rows_s >= 100,
        "the cut crosses the view: {rows_h}, {rows_s} rows"
    );
    // One sample: discard cuts whole pixels. Four: the sharpened alpha covers some samples of the
    // pixels the cut crosses, about one per row.
    assert!(h <= rows_h / 20, "1 sample: {h} intermediate pixels");
    assert!(
        s >= rows_s / 2,
        "4 samples: only {s} intermediate pixels over {rows_s} rows"
    );
    for img in [&hard, &soft] {
        assert!(img.pixels().all(|p| p.0[3] == 255), "the image stays opaque");
    }
    gpu.finish();
}
