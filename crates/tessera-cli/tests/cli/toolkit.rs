//! The image toolkit through the binary: `height`, `normalmap` (one file and batches),
//! `height-from-normal`, `ao` and `curvature`.

use crate::common;
use crate::run::{assert_user_error, stderr, tessera, tessera_ok, write};

use std::path::Path;

/// Batches: a folder and a file in, one output folder, derived names, the same bytes as runs one
/// at a time; shards split the batch without overlap; `--compression best` is smaller and
/// decodes to the same texels.
#[test]
fn batches_match_single_runs_and_shards_split_them() {
    let d = tempfile::tempdir().unwrap();
    let src = d.path().join("heights");
    std::fs::create_dir(&src).unwrap();
    for name in ["bricks_height.png", "paving_height.png", "mountains_height.png"] {
        std::fs::copy(common::repo().join("assets/textures").join(name), src.join(name)).unwrap();
    }
    let out = d.path().join("out");
    let extra = common::repo().join("assets/textures/paving_albedo.png");
    tessera_ok(&[
        "normalmap",
        src.to_str().unwrap(),
        extra.to_str().unwrap(),
        "-o",
        &format!("{}/", out.display()),
    ]);
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "bricks_height_normal.png",
            "mountains_height_normal.png",
            "paving_albedo_normal.png",
            "paving_height_normal.png"
        ]
    );
    for name in ["bricks_height", "mountains_height"] {
        let single = d.path().join(format!("{name}.png"));
        tessera_ok(&[
            "normalmap",
            src.join(format!("{name}.png")).to_str().unwrap(),
            "-o",
            single.to_str().unwrap(),
        ]);
        assert_eq!(
            std::fs::read(&single).unwrap(),
            std::fs::read(out.join(format!("{name}_normal.png"))).unwrap(),
            "{name}"
        );
    }
    // Two shards: disjoint, and together the whole batch.
    let mut seen = Vec::new();
    for k in ["1/2", "2/2"] {
        let dir = d.path().join(format!("shard{}", &k[..1]));
        tessera_ok(&[
            "height",
            src.to_str().unwrap(),
            "-o",
            &format!("{}/", dir.display()),
            "--shard",
            k,
        ]);
        seen.extend(
            std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned()),
        );
    }
    seen.sort();
    assert_eq!(
        seen,
        [
            "bricks_height_height.png",
            "mountains_height_height.png",
            "paving_height_height.png"
        ]
    );
    // Best compression: smaller, same texels.
    let best = d.path().join("best.png");
    let fast = out.join("paving_height_normal.png");
    tessera_ok(&[
        "normalmap",
        src.join("paving_height.png").to_str().unwrap(),
        "-o",
        best.to_str().unwrap(),
        "--compression",
        "best",
    ]);
    assert!(std::fs::metadata(&best).unwrap().len() < std::fs::metadata(&fast).unwrap().len());
    assert_eq!(image::open(&best).unwrap(), image::open(&fast).unwrap());
    // A batch with a bad input writes the rest and names the failure.
    std::fs::write(src.join("broken.png"), b"not a png").unwrap();
    let again = d.path().join("again");
    let r = tessera(&[
        "normalmap",
        src.to_str().unwrap(),
        "-o",
        &format!("{}/", again.display()),
    ]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    let err = stderr(&r);
    assert!(
        err.contains("1 of 4 inputs failed") && err.contains("broken.png"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(&again).unwrap().count(),
        3,
        "the good inputs were written"
    );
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
    tessera_ok(&[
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
    let img = image::open(&n).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (512, 512));
    // Normals point out of the surface: blue stays above half.
    assert!(img.pixels().all(|p| p.0[2] >= 128));
    tessera_ok(&[
        "normalmap",
        "assets/textures/paving_height.png",
        "-o",
        n.to_str().unwrap(),
        "--y-down",
        "--bits",
        "16",
    ]);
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
fn normalmap_auto_strength_and_height_bit_depths() {
    let d = tempfile::tempdir().unwrap();
    let h = common::repo().join("assets/textures/paving_height.png");
    let auto = d.path().join("auto.png");
    let fixed = d.path().join("fixed.png");
    // A 512² map on 2 m with 0.1 m of relief: s = 0.1 / (2 / 512) = 25.6, as a scene would use.
    tessera_ok(&[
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
    tessera_ok(&[
        "normalmap",
        h.to_str().unwrap(),
        "-o",
        fixed.to_str().unwrap(),
        "--strength",
        "25.6",
    ]);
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
    tessera_ok(&["height", albedo.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(matches!(image::open(&out).unwrap(), image::DynamicImage::ImageLuma8(_)));
    tessera_ok(&[
        "height",
        albedo.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--bits",
        "16",
    ]);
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
    tessera_ok(&[
        "normalmap",
        src,
        "-o",
        n.to_str().unwrap(),
        "--strength",
        "4",
        "--bits",
        "16",
    ]);
    let r = tessera_ok(&[
        "height-from-normal",
        n.to_str().unwrap(),
        "-o",
        back.to_str().unwrap(),
        "--strength",
        "4",
    ]);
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
    tessera_ok(&[
        "ao",
        src,
        "-o",
        out.to_str().unwrap(),
        "--strength",
        "24",
        "--bits",
        "16",
    ]);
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
        tessera_ok(&["curvature", &input, "-o", &s(out), "--scale", "0.2", "--strength", "8"]);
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
