//! The `tessera` binary: it works, and bad input gets one clear line, exit code 2, no panic and
//! no (half-)written output.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

fn tessera(args: &[&str]) -> Output {
    tessera_with(args, &[("TESSERA_PIPELINE_CACHE", "off")])
}

fn tessera_with(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(args)
        .envs(env.iter().copied())
        .env("TESSERA_VALIDATION", "1")
        .current_dir(common::repo())
        .output()
        .expect("run tessera")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2, a single `error:` line naming `needles`, no panic.
fn assert_user_error(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(!e.contains("panicked"), "{e}");
    // Error paths that got as far as creating a Vulkan context leave no validation messages.
    assert!(!e.contains("vulkan:"), "validation messages on an error path: {e}");
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(lines.len(), 1, "one error line expected: {e}");
    for n in needles {
        assert!(lines[0].contains(n), "{:?} lacks {n:?}", lines[0]);
    }
    assert_clean_message(lines[0]);
}

/// A user-facing message has no Rust type names, no `Debug` renderings of vectors and no
/// clause said twice.
fn assert_clean_message(line: &str) {
    for bad in [
        "struct ",
        "enum ",
        "Vec2(",
        "Vec3(",
        "Vec4(",
        "Some(",
        "None",
        "Error {",
        "os error 2): No such",
    ] {
        assert!(!line.contains(bad), "internal wording {bad:?} in {line:?}");
    }
    assert!(
        !line
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .any(|w| w.len() > 4 && w.starts_with("File") && w[4..].starts_with(|c: char| c.is_ascii_uppercase())),
        "an internal type name in {line:?}"
    );
    let clauses: Vec<&str> = line
        .split([':', ';'])
        .map(str::trim)
        .filter(|c| c.len() >= 12)
        .collect();
    for (i, c) in clauses.iter().enumerate() {
        assert!(!clauses[i + 1..].contains(c), "{c:?} is said twice in {line:?}");
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn render_writes_the_image_and_stats() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out.png");
    let stats = d.path().join("stats.json");
    let o = tessera(&[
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
    assert!(o.status.success(), "{}", stderr(&o));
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
    let o = tessera(&["compare", g, g]);
    assert!(o.status.success(), "{}", stderr(&o));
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
    let o = tessera(&["info"]);
    assert!(o.status.success(), "{}", stderr(&o));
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
fn height_and_normalmap_commands() {
    let d = tempfile::tempdir().unwrap();
    let h = d.path().join("h.png");
    let n = d.path().join("n.png");
    let r = tessera(&[
        "height",
        "assets/textures/paving_albedo.png",
        "-o",
        h.to_str().unwrap(),
        "--bits",
        "16",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(image::open(&h).unwrap().color(), image::ColorType::L16);
    let r = tessera(&[
        "normalmap",
        h.to_str().unwrap(),
        "-o",
        n.to_str().unwrap(),
        "--kernel",
        "scharr",
        "--strength",
        "4",
        "--clamp",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let img = image::open(&n).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (512, 512));
    // Normals point out of the surface: blue stays above half.
    assert!(img.pixels().all(|p| p.0[2] >= 128));
    let r = tessera(&[
        "normalmap",
        "assets/textures/paving_height.png",
        "-o",
        n.to_str().unwrap(),
        "--y-down",
        "--bits",
        "16",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(image::open(&n).unwrap().color(), image::ColorType::Rgb16);

    let out = d.path().join("never.png");
    let o = out.to_str().unwrap();
    let corrupt = write(d.path(), "corrupt.png", "\u{89}PNG\r\n\u{1a}\nthis is not a png");
    assert_user_error(&tessera(&["normalmap", &corrupt, "-o", o]), &["corrupt.png"]);
    let text = write(d.path(), "text.png", "hello");
    assert_user_error(&tessera(&["height", &text, "-o", o]), &["text.png"]);
    assert_user_error(&tessera(&["normalmap", "no_such.png", "-o", o]), &["no_such.png"]);
    assert_user_error(
        &tessera(&[
            "normalmap",
            "assets/textures/paving_height.png",
            "-o",
            o,
            "--max-size",
            "100",
        ]),
        &["paving_height.png", "limit"],
    );
    assert_user_error(
        &tessera(&[
            "normalmap",
            "assets/textures/paving_height.png",
            "-o",
            o,
            "--strength",
            "-1",
        ]),
        &["--strength"],
    );
    assert_user_error(
        &tessera(&[
            "normalmap",
            "assets/textures/paving_height.png",
            "-o",
            o,
            "--strength",
            "NaN",
        ]),
        &["--strength"],
    );
    assert_user_error(
        &tessera(&[
            "normalmap",
            "assets/textures/paving_height.png",
            "-o",
            o,
            "--kernel",
            "laplace",
        ]),
        &["--kernel", "laplace"],
    );
    assert_user_error(
        &tessera(&["height", "assets/textures/paving_albedo.png", "-o", o, "--channel", "a"]),
        &["alpha"],
    );
    // A zero-sized image: a PNG header claiming 0 × 0.
    let mut zero =
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR\x00\x00\x00\x00\x00\x00\x00\x00\x08\x00\x00\x00\x00".to_vec();
    zero.extend([0u8; 4]);
    let z = d.path().join("zero.png");
    std::fs::write(&z, zero).unwrap();
    assert_user_error(&tessera(&["normalmap", z.to_str().unwrap(), "-o", o]), &["zero.png"]);
    assert!(!out.exists(), "no output file after a failure");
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
    let o = tessera(&[
        "render",
        "assets/scenes/paved_ground.toml",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "320",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (320, 180));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("first-use shader compilation included"),
        "a one-frame time says what it includes"
    );
    let o = tessera(&[
        "render",
        "assets/scenes/paved_ground.toml",
        "-o",
        out.to_str().unwrap(),
        "--height",
        "90",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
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

#[test]
fn normalmap_auto_strength_and_height_bit_depths() {
    let d = tempfile::tempdir().unwrap();
    let h = common::repo().join("assets/textures/paving_height.png");
    let auto = d.path().join("auto.png");
    let fixed = d.path().join("fixed.png");
    // A 512² map on 2 m with 0.1 m of relief: s = 0.1 / (2 / 512) = 25.6, as a scene would use.
    let a = tessera(&[
        "normalmap",
        h.to_str().unwrap(),
        "-o",
        auto.to_str().unwrap(),
        "--strength",
        "auto",
        "--texel-size",
        "0.00390625",
        "--height-scale",
        "0.1",
    ]);
    assert!(a.status.success(), "{}", stderr(&a));
    let f = tessera(&[
        "normalmap",
        h.to_str().unwrap(),
        "-o",
        fixed.to_str().unwrap(),
        "--strength",
        "25.6",
    ]);
    assert!(f.status.success(), "{}", stderr(&f));
    assert_eq!(std::fs::read(&auto).unwrap(), std::fs::read(&fixed).unwrap());
    assert_user_error(
        &tessera(&[
            "normalmap",
            h.to_str().unwrap(),
            "-o",
            auto.to_str().unwrap(),
            "--strength",
            "auto",
        ]),
        &["--texel-size"],
    );
    assert_user_error(
        &tessera(&[
            "normalmap",
            h.to_str().unwrap(),
            "-o",
            auto.to_str().unwrap(),
            "--texel-size",
            "0.1",
        ]),
        &["--texel-size", "--strength auto"],
    );
    // An 8-bit colour image gives an 8-bit height map unless --bits 16 asks.
    let albedo = common::repo().join("assets/textures/paving_albedo.png");
    let out = d.path().join("h.png");
    let o = tessera(&["height", albedo.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(matches!(image::open(&out).unwrap(), image::DynamicImage::ImageLuma8(_)));
    let o = tessera(&[
        "height",
        albedo.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--bits",
        "16",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(matches!(
        image::open(&out).unwrap(),
        image::DynamicImage::ImageLuma16(_)
    ));
    // --help says how to get bricks the right way up.
    let help = tessera(&["height", "--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("--invert"));
}

/// `height-from-normal` inverts `normalmap`: the paving height map (16-bit, tileable) through a
/// Sobel normal map at strength 4 and back comes out within a stated RMS of the original (both
/// spans set to 0..1), tiles, and leaves the source's span in the message. Bad flags are one
/// line each.
#[test]
fn height_from_normal_inverts_normalmap() {
    let d = tempfile::tempdir().unwrap();
    let (n, back) = (d.path().join("n.png"), d.path().join("back.png"));
    let src = "assets/textures/paving_height.png";
    let r = tessera(&[
        "normalmap",
        src,
        "-o",
        n.to_str().unwrap(),
        "--strength",
        "4",
        "--bits",
        "16",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let r = tessera(&[
        "height-from-normal",
        n.to_str().unwrap(),
        "-o",
        back.to_str().unwrap(),
        "--strength",
        "4",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let said = String::from_utf8_lossy(&r.stdout).into_owned();
    assert!(
        said.contains("16-bit, tileable") && said.contains("height units at strength 4"),
        "{said}"
    );
    let load = |p: &Path| {
        let img = image::open(p).unwrap().to_luma16();
        let v: Vec<f64> = img.pixels().map(|p| p.0[0] as f64).collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        (
            img.width(),
            v.into_iter().map(|x| (x - lo) / (hi - lo)).collect::<Vec<f64>>(),
        )
    };
    let ((w, a), (_, b)) = (load(&common::repo().join(src)), load(&back));
    assert_eq!(a.len(), b.len());
    let rms = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    eprintln!(
        "paving 512²: height → normal → height, RMS {:.3}% of the range",
        100.0 * rms
    );
    // Measured: 0.124% of the range (CPU only, the same on every machine).
    assert!(rms < 0.005, "RMS {rms}");
    // Tileable: the step across the wrap is like the steps inside.
    let w = w as usize;
    let step = |x0: usize, x1: usize| (0..w).map(|y| (b[y * w + x0] - b[y * w + x1]).abs()).sum::<f64>() / w as f64;
    let (seam, inside) = (step(w - 1, 0), step(w / 2, w / 2 + 1));
    assert!(seam < 3.0 * inside, "seam {seam} vs inside {inside}");
    let nn = n.to_str().unwrap();
    let out = back.to_str().unwrap();
    for (args, needle) in [
        (vec!["--strength", "0"], "--strength 0"),
        (vec!["--strength", "nan"], "--strength NaN"),
        (vec!["--bits", "12"], "--bits 12"),
    ] {
        let mut all = vec!["height-from-normal", nn, "-o", out];
        all.extend(args);
        assert_user_error(&tessera(&all), &[needle]);
    }
    assert_user_error(
        &tessera(&["height-from-normal", nn, "-o", d.path().join("x.jpg").to_str().unwrap()]),
        &["x.jpg", ".png"],
    );
    assert_user_error(
        &tessera(&["height-from-normal", "missing.png", "-o", out]),
        &["missing.png"],
    );
}

/// `ao` from the paving height map: mortar (low) darker than stone tops (high), a tileable map's
/// occlusion tiles, and bad flags are one line each.
#[test]
fn ao_darkens_the_mortar_and_tiles() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("ao.png");
    let src = "assets/textures/paving_height.png";
    let r = tessera(&[
        "ao",
        src,
        "-o",
        out.to_str().unwrap(),
        "--strength",
        "24",
        "--bits",
        "16",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let h = image::open(common::repo().join(src)).unwrap().to_luma16();
    let ao = image::open(&out).unwrap().to_luma16();
    assert_eq!(h.dimensions(), ao.dimensions());
    // Mean occlusion of the lowest and the highest tenth of the heights.
    let mut pairs: Vec<(u16, f64)> = h
        .pixels()
        .zip(ao.pixels())
        .map(|(a, b)| (a.0[0], b.0[0] as f64 / 65535.0))
        .collect();
    pairs.sort_by_key(|p| p.0);
    let tenth = pairs.len() / 10;
    let mean = |s: &[(u16, f64)]| s.iter().map(|p| p.1).sum::<f64>() / s.len() as f64;
    let (low, high) = (mean(&pairs[..tenth]), mean(&pairs[pairs.len() - tenth..]));
    eprintln!("paving ao: lowest tenth {low:.3}, highest tenth {high:.3}");
    assert!(low < high - 0.1, "low {low} high {high}");
    let w = ao.width();
    let v = |x: u32, y: u32| ao.get_pixel(x % w, y % w).0[0] as f64 / 65535.0;
    let step = |x0: u32| (0..w).map(|y| (v(x0, y) - v(x0 + 1, y)).abs()).sum::<f64>() / w as f64;
    assert!(
        step(w - 1) < 3.0 * step(w / 2) + 1e-3,
        "seam {} inside {}",
        step(w - 1),
        step(w / 2)
    );
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--strength", "0"], "--strength 0"),
        (vec!["--radius", "0"], "--radius 0"),
        (vec!["--directions", "999"], "--directions 999"),
        (vec!["--bits", "4"], "--bits 4"),
    ] {
        let mut all = vec!["ao", src, "-o", o];
        all.extend(args);
        assert_user_error(&tessera(&all), &[needle]);
    }
    assert_user_error(&tessera(&["ao", "missing.png", "-o", o]), &["missing.png"]);
}

/// `curvature` from the paving height map and from its normal map: stone edges convex (bright)
/// and mortar concave (dark) against mid-grey, both inputs agreeing; bad flags are one line each.
#[test]
fn curvature_from_height_and_from_normals() {
    let d = tempfile::tempdir().unwrap();
    let (n, from_h, from_n) = (d.path().join("n.png"), d.path().join("ch.png"), d.path().join("cn.png"));
    let src = "assets/textures/paving_height.png";
    let s = |p: &Path| p.to_str().unwrap().to_string();
    assert!(
        tessera(&["normalmap", src, "-o", &s(&n), "--strength", "8", "--bits", "16"])
            .status
            .success()
    );
    for (input, out) in [(src.to_string(), &from_h), (s(&n), &from_n)] {
        let r = tessera(&["curvature", &input, "-o", &s(out), "--scale", "0.2", "--strength", "8"]);
        assert!(r.status.success(), "{}", stderr(&r));
    }
    let grey = |p: &Path| image::open(p).unwrap().to_luma8();
    let (a, b) = (grey(&from_h), grey(&from_n));
    let differ = a
        .pixels()
        .zip(b.pixels())
        .filter(|(x, y)| x.0[0].abs_diff(y.0[0]) > 2)
        .count();
    assert!(
        differ < a.pixels().len() / 100,
        "{differ} pixels differ between height and normal input"
    );
    let h = image::open(common::repo().join(src)).unwrap().to_luma16();
    let mut pairs: Vec<(u16, f64)> = h
        .pixels()
        .zip(a.pixels())
        .map(|(x, y)| (x.0[0], y.0[0] as f64))
        .collect();
    pairs.sort_by_key(|p| p.0);
    let tenth = pairs.len() / 10;
    let mean = |v: &[(u16, f64)]| v.iter().map(|p| p.1).sum::<f64>() / v.len() as f64;
    let (low, high) = (mean(&pairs[..tenth]), mean(&pairs[pairs.len() - tenth..]));
    eprintln!("paving curvature: lowest tenth of heights {low:.1}, highest {high:.1} (128 flat)");
    // Measured: 105.5 and 138.2. Mortar, the grooves' bottoms, is concave (dark); the stones'
    // crowns are convex (bright).
    assert!(low < 118.0 && high > 132.0, "low {low} high {high}");
    let o = s(&from_h);
    for (args, needle) in [
        (vec!["--scale", "0"], "--scale 0"),
        (vec!["--from", "albedo"], "--from albedo"),
        (vec!["--bits", "3"], "--bits 3"),
    ] {
        let mut all = vec!["curvature", src, "-o", &o];
        all.extend(args);
        assert_user_error(&tessera(&all), &[needle]);
    }
}
