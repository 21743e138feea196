//! Pre-computed normals: `tessera simplify` and `tessera bake` reproduce the committed figure,
//! the baked map brings the low mesh closer to the high one, the two routes of the lecture
//! agree, a UV seam does not show, real data (DamagedHelmet) bakes, and bad input is one line.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{golden, srgb, Gpu, GOLDEN};
use glam::{Vec2, Vec3};
use tessera::RenderOptions;
use tessera_mesh::{generate, Mesh};

fn tessera(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(args)
        .env("TESSERA_VALIDATION", "1")
        .env("TESSERA_PIPELINE_CACHE", "off")
        .current_dir(common::repo())
        .output()
        .expect("run tessera")
}

fn ok(o: &Output) -> String {
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "stdout: {out}\nstderr: {err}");
    format!("{out}{err}")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Writes `mesh` as a `.glb` with one plain material.
fn write_glb(dir: &Path, name: &str, mesh: &Mesh) -> PathBuf {
    let mut m = mesh.clone();
    m.tangents.clear();
    m.submeshes = vec![tessera_mesh::Submesh {
        first_index: 0,
        index_count: m.indices.len() as u32,
        material: Some(0),
    }];
    let json = serde_json::json!({"materials": [{"name": "plain"}]});
    let bytes = tessera_bake::glb::write_glb(&m, &json, &[], "test").unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn the_commands_regenerate_the_committed_figure_assets() {
    let dir = tempfile::tempdir().unwrap();
    let (tex, models) = (dir.path().join("textures"), dir.path().join("models"));
    std::fs::create_dir_all(&tex).unwrap();
    std::fs::create_dir_all(&models).unwrap();
    ok(&tessera(&["generate-assets", "--out", s(&tex), "--models", s(&models)]));
    let repo = common::repo();
    let high = models.join("bumpy_torus.glb");
    assert_eq!(
        std::fs::read(&high).unwrap(),
        std::fs::read(repo.join("assets/models/bumpy_torus.glb")).unwrap(),
        "assets/models/bumpy_torus.glb is stale: run `tessera generate-assets`"
    );
    let low = dir.path().join("low.glb");
    let out = ok(&tessera(&["simplify", s(&high), "-o", s(&low), "--ratio", "0.1"]));
    println!("{out}");
    assert!(out.contains("triangles:        6912 → 690"), "{out}");
    assert!(out.contains("hausdorff:"), "{out}");
    assert_eq!(
        std::fs::read(&low).unwrap(),
        std::fs::read(repo.join("assets/models/bumpy_torus_low.glb")).unwrap(),
        "assets/models/bumpy_torus_low.glb differs from `tessera simplify --ratio 0.1`"
    );
    let map = dir.path().join("normal.png");
    let out = ok(&tessera(&["bake", s(&high), s(&low), "-o", s(&map), "--size", "1024"]));
    println!("{out}");
    assert!(out.contains("0 missed"), "{out}");
    let a = image::open(&map).unwrap().to_rgb8();
    let b = image::open(repo.join("assets/textures/bumpy_torus_normal.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(a.dimensions(), b.dimensions());
    // Bit-exact on this machine; one code value of slack for another CPU's float rounding.
    let worst = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap();
    assert!(
        worst <= 1,
        "the committed normal map differs by {worst} from a fresh bake"
    );
}

#[test]
fn the_bake_figure_and_what_the_map_buys() {
    let mut gpu = Gpu::new();
    let mut shots = Vec::new();
    for name in [
        "bake_high",
        "bake_high_wire",
        "bake_low",
        "bake_low_wire",
        "bake_low_baked",
    ] {
        let f = gpu.render_file(&format!("assets/scenes/{name}.toml"));
        golden(name, srgb(&f), GOLDEN);
        shots.push(srgb(&f).clone());
    }
    let (high, low, baked) = (&shots[0], &shots[2], &shots[4]);
    let (e_low, e_baked) = (
        tessera::accuracy::flip_mean(high, low),
        tessera::accuracy::flip_mean(high, baked),
    );
    println!("FLIP mean against the high mesh: low {e_low:.4}, low + baked map {e_baked:.4}");
    // Measured on lavapipe (Mesa 22.3.6): 0.0833 and 0.0531. The map must remove at least 30%
    // of the error; what is left is mostly the low mesh's faceted silhouette.
    assert!(e_baked < 0.7 * e_low, "baked {e_baked:.4} vs low {e_low:.4}");
    gpu.finish();
}

/// Angles (degrees) between two unit-vector lists: (mean, p99, max).
fn angle_stats(a: &[Vec3], b: &[Vec3]) -> (f32, f32, f32) {
    let mut d: Vec<f32> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.normalize().dot(y.normalize()).clamp(-1.0, 1.0).acos().to_degrees())
        .collect();
    d.sort_by(f32::total_cmp);
    let mean = d.iter().sum::<f32>() / d.len() as f32;
    (mean, d[(d.len() * 99 / 100).min(d.len() - 1)], d[d.len() - 1])
}

#[test]
fn baking_displaced_geometry_agrees_with_deriving_from_the_height_map() {
    // The lecture's two routes to one normal map. High: the paving height map as real geometry,
    // one vertex at each texel centre of a 2 m square, 6 cm of relief. Low: the flat square.
    // Route 1 bakes the high onto the low; route 2 is `tessera normalmap` (central differences)
    // at the matching strength, height_scale / texel size.
    let n = 256u32;
    let g = tessera::assets::paving(n);
    let h = |x: u32, y: u32| g.height.get_pixel(x % n, y % n).0[0] as f32 / 65535.0;
    let (size, scale) = (2.0f32, 0.06f32);
    let mut high = Mesh::default();
    for y in 0..n {
        for x in 0..n {
            let uv = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) / n as f32;
            high.positions
                .push(Vec3::new((uv.x - 0.5) * size, scale * h(x, y), (uv.y - 0.5) * size));
            high.normals.push(Vec3::Y);
            high.uvs.push(uv);
        }
    }
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let (a, b, c, d) = (y * n + x, y * n + x + 1, (y + 1) * n + x + 1, (y + 1) * n + x);
            high.indices.extend([a, d, c, a, c, b]);
        }
    }
    generate::recompute_normals(&mut high);
    let high = tessera_bake::HighMesh::new(high, Vec::new()).unwrap();
    let low = generate::grid(Vec2::splat(size), [1, 1], Vec2::ONE);
    let desc = tessera_bake::BakeDesc {
        size: n,
        rays: Some(tessera_bake::Rays::Distances { front: 0.2, back: 0.2 }),
        padding: 0,
        ..Default::default()
    };
    let baked = tessera_bake::bake(&high, &low, &desc, &|_| {}).unwrap();
    let hm = tessera_normalmap::HeightMap::from_fn(n, n, h);
    let opts = tessera_normalmap::NormalOptions {
        kernel: tessera_normalmap::Kernel::Central,
        strength: [scale / (size / n as f32); 2],
        edge: tessera_normalmap::Edge::Wrap,
        y_down: false,
    };
    let derived = tessera_normalmap::normal_map_f32(&hm, &opts).unwrap();
    // Interior texels only: the outermost ring lies outside the high grid's vertices.
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for y in 1..n - 1 {
        for x in 1..n - 1 {
            let i = (y * n + x) as usize;
            a.push(baked.normals[i]);
            b.push(Vec3::from_array(derived[i]));
        }
    }
    let (mean, p99, max) = angle_stats(&a, &b);
    println!(
        "bake vs normalmap (central, strength {:.2}): mean {mean:.3}°, p99 {p99:.3}°, max {max:.3}°",
        opts.strength[0]
    );
    // The stated bound (docs/measurements.md). The two differ only in how the vertex normal weights the six
    // triangles around a texel (area-weighted) against the kernel's two neighbours per axis.
    assert!(mean < 1.0 && p99 < 5.0, "mean {mean:.3}°, p99 {p99:.3}°");
}

#[test]
fn a_baked_uv_seam_does_not_show_in_the_render() {
    // A bumpy sphere (high) and a 24 × 12 sphere with its baked map (low), seen head-on at the
    // u = 0 ≡ 1 seam (+X), which runs down the middle of the image.
    let dir = tempfile::tempdir().unwrap();
    let mut high = generate::uv_sphere(1.0, 192, 96);
    let tau = std::f32::consts::TAU;
    let h = |uv: Vec2| 0.5 + 0.5 * (6.0 * tau * uv.x).sin() * (3.0 * std::f32::consts::PI * uv.y).sin();
    generate::displace_along_normals(&mut high, h, 0.05, 0.5);
    let low = generate::uv_sphere(1.0, 24, 12);
    let hp = write_glb(dir.path(), "high.glb", &high);
    let lp = write_glb(dir.path(), "low.glb", &low);
    let map = dir.path().join("low_normal.png");
    ok(&tessera(&[
        "bake",
        s(&hp),
        s(&lp),
        "-o",
        s(&map),
        "--size",
        "512",
        "--max-front",
        "0.05",
        "--max-back",
        "0.05",
    ]));
    let scene = |mesh: &Path, normal: Option<&Path>| {
        let nm = normal.map(|p| format!("normal_map = {:?}", s(p))).unwrap_or_default();
        let text = format!(
            "[render]\nwidth = 256\nheight = 256\n[camera]\nposition = [3.2, 0.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_deg = 40\n\
             [[lights]]\nposition = [2.0, 2.5, 2.0]\nintensity = 5.0\n[materials.m]\ndiffuse = [0.8, 0.8, 0.8]\n{nm}\n\
             [[objects]]\nmesh = \"gltf\"\npath = {:?}\nmaterial = \"m\"\n",
            s(mesh)
        );
        tessera::scene::Scene::parse(&dir.path().join("s.toml"), &text).unwrap_or_else(|e| panic!("{e}"))
    };
    // Positive control: the same map with a 4-texel band each side of the seam flattened to
    // (0, 0, 1), a seam a broken bake would leave. The metric must see it.
    let broken = dir.path().join("broken.png");
    let mut img = image::open(&map).unwrap().to_rgb8();
    for y in 0..512 {
        for x in (0..4).chain(508..512) {
            img.put_pixel(x, y, image::Rgb([128, 128, 255]));
        }
    }
    img.save(&broken).unwrap();
    let mut gpu = Gpu::new();
    let a = gpu.render(&scene(&hp, None), &RenderOptions::default());
    let a = srgb(&a).clone();
    let mut seam_vs_rest = |normal: &Path| {
        let b = gpu.render(&scene(&lp, Some(normal)), &RenderOptions::default());
        let err = tessera::testing::flip_map(&a, srgb(&b)).to_vec();
        // The seam's columns (the image centre ± 3 px) against the rest of the sphere's disc.
        let (mut seam, mut ns, mut rest, mut nr) = (0.0f32, 0, 0.0f32, 0);
        for y in 40..216u32 {
            for x in 40..216u32 {
                let e = err[(y * 256 + x) as usize];
                if (x as i32 - 128).abs() <= 3 {
                    seam += e;
                    ns += 1;
                } else {
                    rest += e;
                    nr += 1;
                }
            }
        }
        (seam / ns as f32, rest / nr as f32)
    };
    let (seam, rest) = seam_vs_rest(&map);
    let (bad_seam, bad_rest) = seam_vs_rest(&broken);
    println!("FLIP at the seam {seam:.4}, elsewhere {rest:.4}; with a broken seam {bad_seam:.4} and {bad_rest:.4}");
    assert!(
        seam < 1.5 * rest + 0.01,
        "the seam shows: FLIP {seam:.4} there vs {rest:.4} elsewhere"
    );
    assert!(
        bad_seam > 1.5 * bad_rest + 0.01,
        "the check is blind: {bad_seam:.4} vs {bad_rest:.4}"
    );
    gpu.finish();
}

/// Exit 2, one `error:` line containing every needle, no panic, and `keep` untouched.
fn assert_refused(o: &Output, needles: &[&str], keep: &Path) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(!e.contains("panicked"), "{e}");
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(lines.len(), 1, "one error line expected: {e}");
    for n in needles {
        assert!(lines[0].contains(n), "{:?} lacks {n:?}", lines[0]);
    }
    assert_eq!(std::fs::read(keep).unwrap(), b"keep", "{} was touched", keep.display());
    let dir = keep.parent().unwrap();
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

/// A `.gltf` with one triangle and no TEXCOORD_0 (positions in a data URI).
fn gltf_without_uvs(dir: &Path) -> PathBuf {
    use base64::Engine as _;
    let pos: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&pos)
    );
    let json = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": 36, "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
            "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}]
    });
    let p = dir.join("no_uvs.gltf");
    std::fs::write(&p, serde_json::to_vec(&json).unwrap()).unwrap();
    p
}

#[test]
fn bad_bake_and_simplify_input_is_one_line_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let keep_png = d.join("out.png");
    let keep_glb = d.join("out.glb");
    std::fs::write(&keep_png, b"keep").unwrap();
    std::fs::write(&keep_glb, b"keep").unwrap();
    let (kp, kg) = (s(&keep_png), s(&keep_glb));
    let sphere = write_glb(d, "sphere.glb", &generate::uv_sphere(1.0, 32, 16));
    let sp = s(&sphere);

    // A low mesh without UVs.
    let no_uvs = gltf_without_uvs(d);
    assert_refused(
        &tessera(&["bake", sp, s(&no_uvs), "-o", kp]),
        &["no UV layout", "unwrap"],
        &keep_png,
    );
    // Empty meshes, either side.
    let empty = d.join("empty.gltf");
    std::fs::write(&empty, br#"{"asset": {"version": "2.0"}}"#).unwrap();
    assert_refused(
        &tessera(&["bake", sp, s(&empty), "-o", kp]),
        &["empty.gltf", "no triangle primitives"],
        &keep_png,
    );
    assert_refused(
        &tessera(&["bake", s(&empty), sp, "-o", kp]),
        &["empty.gltf", "no triangle primitives"],
        &keep_png,
    );
    assert_refused(
        &tessera(&["simplify", s(&empty), "-o", kg, "--ratio", "0.5"]),
        &["no triangle primitives"],
        &keep_glb,
    );
    // A non-manifold low mesh: a fin on a quad's diagonal.
    let mut fin = generate::grid(Vec2::ONE, [1, 1], Vec2::ONE);
    let (a, c, n) = (fin.indices[0], fin.indices[2], fin.positions.len() as u32);
    fin.positions.push(Vec3::new(0.0, 0.5, 0.0));
    fin.normals.push(Vec3::Z);
    fin.uvs.push(Vec2::new(0.9, 0.1));
    fin.indices.extend([a, c, n]);
    let fin = write_glb(d, "fin.glb", &fin);
    assert_refused(
        &tessera(&["bake", sp, s(&fin), "-o", kp]),
        &["1 non-manifold edges of 7", "--allow-non-manifold"],
        &keep_png,
    );
    // Sizes.
    for size in ["0", "9000"] {
        assert_refused(
            &tessera(&["bake", sp, sp, "-o", kp, "--size", size]),
            &["--size", "1..=8192"],
            &keep_png,
        );
    }
    assert_refused(
        &tessera(&["bake", sp, sp, "-o", kp, "--bits", "12"]),
        &["--bits 12", "8 or 16"],
        &keep_png,
    );
    assert_refused(
        &tessera(&["bake", sp, sp, "-o", kp, "--max-front", "-1"]),
        &["--max-front", "≥ 0"],
        &keep_png,
    );
    assert_refused(&tessera(&["bake", sp, sp, "-o", kg]), &["must be a .png"], &keep_glb);
    // Meshes too far apart: a hint with the miss ratio.
    let mut far = generate::uv_sphere(1.0, 16, 8);
    far.transform(glam::Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    let far = write_glb(d, "far.glb", &far);
    assert_refused(
        &tessera(&["bake", sp, s(&far), "-o", kp, "--size", "64"]),
        &["100.0% of the covered texels", "--max-front/--max-back"],
        &keep_png,
    );
    // Missing files, and simplify's own flags.
    assert_refused(&tessera(&["bake", "nope.glb", sp, "-o", kp]), &["nope.glb"], &keep_png);
    assert_refused(
        &tessera(&["simplify", sp, "-o", kg, "--ratio", "0"]),
        &["--ratio 0", "(0, 1]"],
        &keep_glb,
    );
    assert_refused(
        &tessera(&["simplify", sp, "-o", kg, "--triangles", "0"]),
        &["--triangles 0"],
        &keep_glb,
    );
    assert_refused(
        &tessera(&["simplify", sp, "-o", kp, "--ratio", "0.5"]),
        &["must be a .glb"],
        &keep_png,
    );
}

#[test]
fn overlapping_uvs_are_a_warning_with_a_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Two quads stacked in UV space: every texel is covered twice.
    let mut m = generate::grid(Vec2::new(2.0, 1.0), [2, 1], Vec2::ONE);
    for (p, uv) in m.positions.iter().zip(&mut m.uvs) {
        uv.x = p.x.abs();
    }
    let low = write_glb(d, "mirrored.glb", &m);
    let out = d.join("n.png");
    let o = tessera(&["bake", s(&low), s(&low), "-o", s(&out), "--size", "32"]);
    let text = ok(&o);
    assert!(
        text.contains("warning: 1024 texels are covered by more than one low triangle"),
        "{text}"
    );
    assert!(out.exists());
}

/// A helmet scene: albedo from the model, and `normal` (or none) as the normal map.
fn helmet_scene(dir: &Path, folder: &Path, model: &Path, normal: Option<&Path>) -> tessera::scene::Scene {
    let nm = normal.map(|p| format!("normal_map = {:?}", s(p))).unwrap_or_default();
    let text = format!(
        "[render]\nwidth = 384\nheight = 384\n[camera]\nposition = [2.2, 0.4, 2.2]\ntarget = [0.0, 0.0, 0.0]\nfov_y_deg = 40\n\
         [[lights]]\nposition = [-2.0, 2.0, 3.0]\nintensity = 17.0\n[materials.helmet]\nalbedo = {:?}\n\
         specular = [0.3, 0.3, 0.3]\nshininess = 32\n{nm}\n[[objects]]\nmesh = \"gltf\"\npath = {:?}\nmaterial = \"helmet\"\n",
        s(&folder.join("Default_albedo.jpg")),
        s(model)
    );
    tessera::scene::Scene::parse(&dir.join("helmet.toml"), &text).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn damaged_helmet_simplifies_and_rebakes_into_its_own_uv_layout() {
    let Some(high) = common::shared_asset("gltf/DamagedHelmet/glTF/DamagedHelmet.gltf") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let low = d.join("low.glb");
    let out = ok(&tessera(&["simplify", s(&high), "-o", s(&low), "--ratio", "0.1"]));
    println!("{out}");
    // UV seams stop meshoptimizer at 21.6% on this model (see docs/cli.md).
    assert!(out.contains("15452 → 3337"), "{out}");
    let map = d.join("baked.png");
    let out = ok(&tessera(&[
        "bake",
        s(&high),
        s(&low),
        "-o",
        s(&map),
        "--size",
        "1024",
        "--max-front",
        "0.1",
        "--max-back",
        "0.1",
    ]));
    println!("{out}");
    // The helmet's left and right halves share (mirror) one UV layout.
    assert!(out.contains("overlapping"), "{out}");
    let folder = high.parent().unwrap();
    let original = folder.join("Default_normal.jpg");
    let mut gpu = Gpu::new();
    let r_high = gpu.render(
        &helmet_scene(d, folder, &high, Some(&original)),
        &RenderOptions::default(),
    );
    let r_low = gpu.render(&helmet_scene(d, folder, &low, None), &RenderOptions::default());
    let r_baked = gpu.render(&helmet_scene(d, folder, &low, Some(&map)), &RenderOptions::default());
    golden("bake_helmet_high", srgb(&r_high), GOLDEN);
    golden("bake_helmet_low_baked", srgb(&r_baked), GOLDEN);
    let (e_low, e_baked) = (
        tessera::accuracy::flip_mean(srgb(&r_high), srgb(&r_low)),
        tessera::accuracy::flip_mean(srgb(&r_high), srgb(&r_baked)),
    );
    println!("DamagedHelmet, FLIP mean against the original: low {e_low:.4}, low + rebaked map {e_baked:.4}");
    assert!(
        e_baked < e_low,
        "the rebaked map made it worse: {e_baked:.4} vs {e_low:.4}"
    );
    gpu.finish();
}
