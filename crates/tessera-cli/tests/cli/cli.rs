//! The `tessera` binary: it works, and bad input gets one clear line, exit code 2, no panic and
//! no (half-)written output.

use crate::common;
use crate::run::{assert_user_error, stderr, tessera, tessera_ok, tessera_with, write};

use std::process::Command;

#[test]
fn render_writes_the_image_and_stats() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out.png");
    let stats = d.path().join("stats.json");
    let o = tessera_ok(&[
        "render",
        "assets/scenes/paved_ground.toml",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "320",
        "--height",
        "180",
        "--stats",
        stats.to_str().unwrap(),
        "--frames",
        "2",
    ]);
    assert!(!stderr(&o).contains("vulkan:"), "validation messages: {}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(out.to_str().unwrap()),
        "prints where the image went"
    );
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (320, 180));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let ps = &j["pipeline_statistics"];
    for k in [
        "input_assembly_vertices",
        "input_assembly_primitives",
        "vertex_shader_invocations",
        "tessellation_control_shader_patches",
        "tessellation_evaluation_shader_invocations",
        "clipping_invocations",
        "clipping_primitives",
        "fragment_shader_invocations",
    ] {
        assert!(ps[k].is_u64(), "missing {k}: {ps}");
    }
    assert_eq!(ps["clipping_invocations"], 11552);
    assert_eq!(j["gpu_ms"]["frames"].as_array().unwrap().len(), 2);
    assert!(j["effects"].as_array().unwrap().iter().any(|e| e == "displacement"));
    assert!(j["pipelines_built"].as_array().unwrap().len() == 1);
    // The process's peak memory: at least the 320×180 target and a Vulkan device, well under 4 GB.
    let rss = j["peak_rss_bytes"].as_u64().expect("peak_rss_bytes on Linux");
    assert!((10 << 20..4 << 30).contains(&rss), "peak_rss_bytes {rss}");
    let ph = &j["phases_ms"];
    let mut parts = 0.0;
    for k in [
        "parse",
        "load",
        "derive",
        "upload",
        "pipelines",
        "record",
        "gpu",
        "readback",
    ] {
        let v = ph[k].as_f64().unwrap_or_else(|| panic!("phases_ms.{k} missing: {ph}"));
        assert!(v >= 0.0, "{k}: {v}");
        parts += v;
    }
    let total = ph["total"].as_f64().unwrap();
    assert!(
        ph["gpu"].as_f64().unwrap() > 0.0 && ph["load"].as_f64().unwrap() > 0.0,
        "{ph}"
    );
    assert!(
        parts <= total * 1.05 + 1.0,
        "phases ({parts} ms) fit in the total ({total} ms): {ph}"
    );
}

#[test]
fn the_pipeline_cache_is_written_to_the_cache_folder_and_read_back() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out.png");
    let cache = d.path().join("cache");
    let env = [("TESSERA_PIPELINE_CACHE", cache.to_str().unwrap())];
    let args = [
        "render",
        "assets/scenes/quad_paving_texture.toml",
        "-o",
        out.to_str().unwrap(),
    ];
    let o = tessera_with(&args, &env);
    assert!(o.status.success(), "{}", stderr(&o));
    let files: Vec<_> = std::fs::read_dir(&cache).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(files.len(), 1, "{files:?}");
    assert!(std::fs::metadata(&files[0]).unwrap().len() > 0);
    // A second run reads it; a corrupt file is only an empty cache.
    let o = tessera_with(&args, &env);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(&files[0], b"not a pipeline cache").unwrap();
    let o = tessera_with(&args, &env);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("vulkan:"), "{}", stderr(&o));
}

#[test]
fn compare_reports_flip_and_fails_over_its_limits() {
    let d = tempfile::tempdir().unwrap();
    let golden = common::repo().join("tests/golden/quad_paving_texture.png");
    let g = golden.to_str().unwrap();
    let o = tessera_ok(&["compare", g, g]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("FLIP mean 0.00000"));
    let other = common::repo().join("tests/golden/quad_paving_normalmap.png");
    let diff = d.path().join("diff.png");
    let o = tessera(&[
        "compare",
        g,
        other.to_str().unwrap(),
        "--max-mean",
        "0.001",
        "--diff",
        diff.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("over the limit"), "{}", stderr(&o));
    assert!(image::open(&diff).is_ok(), "the difference image is written");
    let o = tessera(&[
        "compare",
        g,
        other.to_str().unwrap(),
        "--max-mean",
        "1",
        "--max-p99",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let small = common::repo().join("tests/golden/compare_lowres.png");
    assert_user_error(&tessera(&["compare", g, small.to_str().unwrap()]), &["same size"]);
    assert_user_error(&tessera(&["compare", g, "no/such.png"]), &["no/such.png"]);
}

#[test]
fn info_prints_the_device_and_tessellation_limits() {
    let o = tessera_ok(&["info"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("maxTessellationGenerationLevel") && s.contains("device:") && s.contains("api:"),
        "{s}"
    );
}

#[test]
fn bad_scenes_are_one_line_errors_and_never_clobber_output() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("keep.png");
    std::fs::write(&out, b"precious").unwrap();
    let o = out.to_str().unwrap();
    let good = std::fs::read_to_string(common::repo().join("assets/scenes/quad_paving_texture.toml")).unwrap();
    let good = good.replace(
        "../textures/",
        &format!("{}/", common::repo().join("assets/textures").display()),
    );

    // Type errors in the file speak the scene format, not serde's struct names.
    let f = write(
        d.path(),
        "type.toml",
        &good.replace("[camera]", "[camera]\nfov_y_deg = \"wide\""),
    );
    assert_user_error(&tessera(&["render", &f, "-o", o]), &["type.toml:"]);
    let f = write(
        d.path(),
        "table.toml",
        &format!("{good}\n[[objects]]\nmesh = \"grid\"\nmaterial = \"paving\"\ntessellation = 3\n"),
    );
    assert_user_error(&tessera(&["render", &f, "-o", o]), &["tessellation", "a table"]);
    let f = write(
        d.path(),
        "strength.toml",
        &good.replace("shininess = 24", "shininess = 24\nnormal_strength = [1, 2]"),
    );
    assert_user_error(&tessera(&["render", &f, "-o", o]), &["normal_strength"]);
    assert_user_error(
        &tessera(&["render", &f, "-o", "/no/such/dir/x.png"]),
        &["normal_strength"],
    );
    let r = tessera(&["render", "no/such/scene.toml", "-o", o]);
    assert_user_error(&r, &["no/such/scene.toml", "cannot read"]);

    let f = write(d.path(), "syntax.toml", &good.replace("[camera]", "[camera"));
    assert_user_error(&tessera(&["render", &f, "-o", o]), &["syntax.toml:"]);

    let f = write(
        d.path(),
        "unknown.toml",
        &good.replace("shininess = 24", "shininess = 24\nglossiness = 3"),
    );
    let r = tessera(&["render", &f, "-o", o]);
    assert_user_error(&r, &["unknown.toml:", "glossiness"]);

    let f = write(
        d.path(),
        "type.toml",
        &good.replace("shininess = 24", "shininess = \"high\""),
    );
    assert_user_error(
        &tessera(&["render", &f, "-o", o]),
        &["type.toml:", "materials.paving.shininess"],
    );

    let f = write(
        d.path(),
        "texture.toml",
        &good.replace("paving_albedo.png", "nothing_here.png"),
    );
    assert_user_error(
        &tessera(&["render", &f, "-o", o]),
        &["texture.toml:", "materials.paving.albedo", "nothing_here.png"],
    );

    let f = write(d.path(), "ok.toml", &good);
    let r = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["render", &f, "-o", o])
        .env("TESSERA_DEVICE", "no-such-gpu")
        .output()
        .unwrap();
    assert_user_error(&r, &["TESSERA_DEVICE", "no-such-gpu"]);

    assert_user_error(
        &tessera(&["render", &f, "-o", "/no/such/dir/out.png"]),
        &["/no/such/dir/out.png"],
    );
    assert_user_error(&tessera(&["render", &f, "-o", o, "--width", "0"]), &["--width"]);

    assert_eq!(
        std::fs::read(&out).unwrap(),
        b"precious",
        "a failed run must not touch the output"
    );
    let leftovers: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn tangents_command_reports_and_compares() {
    let Some(model) = common::shared_asset("NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf") else {
        return;
    };
    let r = tessera(&[
        "tangents",
        model.to_str().unwrap(),
        "--method",
        "mikktspace",
        "--compare-supplied",
        "--json",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let j: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(j["triangles"], 5240);
    assert!(j["compare_supplied"]["p99_deg"].as_f64().unwrap() <= 1.0, "{j}");
    assert!(j["compare_supplied"]["w_agreement"].as_f64().unwrap() >= 0.999, "{j}");
    let r = tessera(&[
        "tangents",
        model.to_str().unwrap(),
        "--method",
        "lecture",
        "--compare-supplied",
    ]);
    assert!(r.status.success());
    let s = String::from_utf8_lossy(&r.stdout);
    assert!(s.contains("split vertices") && s.contains("vs supplied"), "{s}");

    let d = tempfile::tempdir().unwrap();
    let bad = write(
        d.path(),
        "bad.gltf",
        r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{}}]}]}"#,
    );
    assert_user_error(&tessera(&["tangents", &bad]), &["bad.gltf"]);
    assert_user_error(&tessera(&["tangents", "no_such.glb"]), &["no_such.glb"]);
}

#[test]
fn size_flags_keep_the_aspect_and_obey_the_scene_limit() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("w.png");
    // The paved ground is 960×540: --width 320 alone gives 320×180.
    let o = tessera_ok(&[
        "render",
        "assets/scenes/paved_ground.toml",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "320",
    ]);
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (320, 180));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("first-use shader compilation included"),
        "a one-frame time says what it includes"
    );
    tessera_ok(&[
        "render",
        "assets/scenes/paved_ground.toml",
        "-o",
        out.to_str().unwrap(),
        "--height",
        "90",
    ]);
    assert_eq!(image::open(&out).unwrap().width(), 160);
    let big = d.path().join("big.png");
    assert_user_error(
        &tessera(&[
            "render",
            "assets/scenes/paved_ground.toml",
            "-o",
            big.to_str().unwrap(),
            "--width",
            "10000",
        ]),
        &["--width 10000", "1..=8192"],
    );
    assert!(!big.exists());
}
