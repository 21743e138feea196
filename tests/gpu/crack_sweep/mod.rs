//! Watertight displacement at the user's sizes: a generative sweep over shapes (Tessera's
//! sphere, torus, cylinder and subdivided cubes, glTF meshes with UV islands, mirrored UVs and
//! hard edges, a random closed mesh with shuffled indices, and a mesh of over 100,000 patches),
//! resolutions from the coarsest up to 256 × 128, levels 1, 3, 8, 16 and 64 under the three
//! spacings, adaptive levels, and several views.
//!
//! The crack detector works on any closed mesh, with displacement outward only (`midlevel = 0`).
//! Each view is rendered twice: once with back faces drawn unlit pure green (`back_face_color`),
//! which fills every hole and so gives the object's true silhouette, and once as usual, with back
//! faces culled, where a hole shows the background. A crack pixel is background in the second
//! image inside the first one's silhouette (not on its edge, where a pixel centre exactly on a
//! silhouette edge may go to either triangle). Green alone would also flag folds: where the
//! height map jumps between a patch's edge (sampled at its owner's UVs) and its interior (at its
//! own, as near a UV sphere's pole) steep displacement can overhang and show a back face without
//! any hole; those are counted and printed, not failed. Positive controls: a mesh with one
//! triangle removed, and meshes displaced with each patch's own UVs and normals (a glTF cube of UV islands, and the
//! noisy icosphere, whose normals split along its UV seam; a UV sphere with the tiling bricks
//! map has equal heights and normals on both sides of its seam, so it cracks nowhere even so).
//!
//! The issue's own table (a green core inside a bricks-displaced sphere, 320 × 320) is kept as
//! its own test: before the fix (records indexed by `gl_PrimitiveID`, which lavapipe restarts
//! every 1,024 control points of a draw) it read 0, 0, 39, 36, 1,610, 1,507 and 4,467.

use crate::common;

use std::path::Path;

use common::holes::{count, GREEN, MAGENTA};
use common::Gpu;
use glam::{Vec2, Vec3};
use tessera::RenderOptions;
use tessera_mesh::{generate, Mesh, Topology};

mod meshes;
use meshes::{mirrored_sphere, noisy_icosphere, subdivided_cube};

/// What one view of a probe shows.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    /// Background pixels of the culled render inside the green-backed render's silhouette.
    cracks: usize,
    /// Green pixels of the green-backed render (cracks, folds and silhouette ties).
    back_faces: usize,
}

/// Renders `object` from `view` twice and counts (see the module docs).
fn look(
    gpu: &mut Gpu,
    dir: &Path,
    object: &str,
    tess: &str,
    view: (f32, f32),
    height_scale: f32,
    opts: &RenderOptions,
) -> Seen {
    let a = gpu.render(&probe(dir, object, tess, view, height_scale, true), opts);
    let b = gpu.render(&probe(dir, object, tess, view, height_scale, false), opts);
    let (a, b) = (common::srgb(&a), common::srgb(&b));
    let (w, h) = (a.width() as i32, a.height() as i32);
    let bg = |img: &image::RgbaImage, x: i32, y: i32| {
        x < 0 || y < 0 || x >= w || y >= h || img.get_pixel(x as u32, y as u32).0[..3] == MAGENTA
    };
    let px = (w * h) as usize;
    let background = count(a, MAGENTA);
    assert!(
        background > px / 10 && background < px * 9 / 10,
        "{object} {tess} {view:?}: framed ({background} of {px})"
    );
    let mut cracks = 0;
    for y in 0..h {
        for x in 0..w {
            let inside = (-1..=1).all(|dy| (-1..=1).all(|dx| !bg(a, x + dx, y + dy)));
            if inside && bg(b, x, y) {
                cracks += 1;
            }
        }
    }
    if cracks > 0 {
        let n = std::fs::read_dir("target").map(|d| d.count()).unwrap_or(0);
        b.save(format!("target/crack-{n}.png")).ok();
    }
    Seen {
        cracks,
        back_faces: count(a, GREEN),
    }
}

fn bricks() -> String {
    common::repo()
        .join("assets/textures/bricks_height.png")
        .display()
        .to_string()
}

/// Camera (azimuth, elevation) in degrees: around the equator both ways and over each pole.
const VIEWS: [(f32, f32); 4] = [(30.0, 35.0), (150.0, -30.0), (270.0, 70.0), (90.0, -70.0)];

fn eye((az, el): (f32, f32), dist: f32) -> Vec3 {
    let (az, el) = (az.to_radians(), el.to_radians());
    Vec3::new(el.cos() * az.cos(), el.sin(), el.cos() * az.sin()) * dist
}

/// One probe scene: `object` (its mesh keys) displaced outward by the bricks height map, its
/// back faces pure green.
fn probe(
    dir: &Path,
    object: &str,
    tess: &str,
    view: (f32, f32),
    height_scale: f32,
    green_backs: bool,
) -> tessera::scene::Scene {
    let e = eye(view, 3.4);
    let text = format!(
        r#"
[render]
width = 160
height = 120
background = [1.0, 0.0, 1.0]
[camera]
position = [{}, {}, {}]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [2.0, 3.0, 2.5]
intensity = 20
[materials.bricks]
diffuse = [0.7, 0.7, 0.7]
height = "{}"
height_scale = {height_scale}
midlevel = 0.0
displace = true
{}
[[objects]]
{object}
material = "bricks"
tessellation = {tess}
"#,
        e.x,
        e.y,
        e.z,
        bricks(),
        if green_backs {
            "back_face_color = [0.0, 1.0, 0.0]"
        } else {
            ""
        }
    );
    tessera::scene::Scene::parse(&dir.join("probe.toml"), &text).unwrap()
}

fn write(dir: &Path, name: &str, mut m: Mesh) -> String {
    m.topology = Topology::Triangles;
    m.tangents.clear();
    m.submeshes.clear();
    let source = serde_json::json!({ "asset": { "version": "2.0" } });
    let glb = tessera_bake::glb::write_glb(&m, &source, &[], "tessera tests").unwrap();
    std::fs::write(dir.join(name), glb).unwrap();
    format!("mesh = \"gltf\"\npath = \"{name}\"")
}

/// (name, object keys, patches) for every shape and resolution of the sweep.
fn shapes(dir: &Path) -> Vec<(String, String, u64)> {
    let mut v = Vec::new();
    for (s, r) in [
        (3, 3),
        (4, 3),
        (7, 3),
        (16, 8),
        (18, 9),
        (20, 10),
        (24, 8),
        (24, 12),
        (33, 17),
        (64, 32),
        (128, 64),
        (256, 128),
    ] {
        v.push((
            format!("sphere {s}x{r}"),
            format!("mesh = \"sphere\"\nradius = 1.0\nsegments = {s}\nrings = {r}"),
            2 * s * r,
        ));
    }
    for (s, r) in [(3, 3), (8, 5), (16, 8), (33, 17), (64, 32), (256, 128)] {
        v.push((
            format!("torus {s}x{r}"),
            format!("mesh = \"torus\"\nradius = 0.9\nminor_radius = 0.35\nsegments = {s}\nrings = {r}"),
            2 * s * r,
        ));
    }
    for s in [3, 7, 16, 64, 256] {
        v.push((
            format!("cylinder {s}"),
            format!("mesh = \"cylinder\"\nradius = 0.8\nlength = 1.4\nsegments = {s}"),
            4 * s,
        ));
    }
    v.push(("cube".into(), "mesh = \"cube\"\nsize = [1.4, 1.4]".into(), 12));
    for n in [2, 5, 16, 64] {
        let keys = write(dir, &format!("cube{n}.glb"), subdivided_cube(n));
        v.push((
            format!("glTF cube {n}x{n} per face (islands, hard edges)"),
            keys,
            12 * n as u64 * n as u64,
        ));
    }
    for (s, r) in [(7, 4), (32, 16), (128, 64)] {
        let keys = write(dir, &format!("mirrored{s}.glb"), mirrored_sphere(s, r));
        v.push((
            format!("glTF mirrored-UV sphere {s}x{r}"),
            keys,
            2 * s as u64 * r as u64,
        ));
    }
    for (sub, seed) in [(1, 7), (3, 11), (5, 13)] {
        let keys = write(dir, &format!("noisy{sub}.glb"), noisy_icosphere(sub, seed));
        v.push((
            format!("glTF noisy icosphere, {} shuffled triangles", 20 * 4u64.pow(sub)),
            keys,
            20 * 4u64.pow(sub),
        ));
    }
    v
}

const SPACINGS: [&str; 3] = ["equal", "fractional_odd", "fractional_even"];
/// Evaluation invocations (patches × (level + 1)²) one probe render may cost; above it a level
/// is skipped for that mesh (lavapipe is a CPU).
const BUDGET: u64 = 3_000_000;

/// (label, tessellation table) for a mesh of `patches`: every level and spacing the budget
/// allows, and adaptive levels.
fn settings(patches: u64) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for level in [1u32, 3, 8, 16, 64] {
        if patches * (level as u64 + 1).pow(2) > BUDGET && level > 1 {
            continue;
        }
        for spacing in SPACINGS {
            // Level 1 is the same tessellation under every spacing but equal's odd cousin.
            out.push((
                format!("level {level} {spacing}"),
                format!("{{ mode = \"fixed\", level = {level}, spacing = \"{spacing}\" }}"),
            ));
        }
    }
    out.push((
        "adaptive 6 px fractional_odd".into(),
        "{ mode = \"adaptive\", target_px = 6, spacing = \"fractional_odd\", max_level = 16 }".into(),
    ));
    out
}

#[test]
fn displacement_is_watertight_on_every_shape_size_level_and_view() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    let shapes = shapes(dir.path());
    let mut renders = 0;
    let mut worst: (usize, String) = (0, String::new());
    let mut max_patches = 0;
    let mut failures = Vec::new();
    let mut back_faces = 0;
    for (name, object, patches) in &shapes {
        let settings = settings(*patches);
        let mut shape_green = 0;
        for (k, (label, tess)) in settings.iter().enumerate() {
            for view in [VIEWS[k % 4], VIEWS[(k + 2) % 4]] {
                let seen = look(
                    &mut gpu,
                    dir.path(),
                    object,
                    tess,
                    view,
                    0.08,
                    &RenderOptions::default(),
                );
                renders += 2;
                shape_green += seen.cracks;
                back_faces += seen.back_faces;
                if seen.cracks > 0 {
                    failures.push(format!("{name}, {label}, view {view:?}: {} crack pixels", seen.cracks));
                }
                if seen.cracks >= worst.0 {
                    worst = (seen.cracks, format!("{name}, {label}, view {view:?}"));
                }
            }
        }
        max_patches = max_patches.max(*patches);
        println!(
            "{name}: {patches} patches, {} settings × 2 views: {shape_green} crack pixels",
            settings.len()
        );
    }
    println!(
        "{renders} renders of {} meshes (up to {max_patches} patches); worst case: {} crack pixels ({}); {back_faces} back-face pixels in the green-backed renders (folds and silhouette ties; none is a hole)",
        shapes.len(),
        worst.0,
        worst.1
    );
    assert!(failures.is_empty(), "cracks:\n{}", failures.join("\n"));
    gpu.finish();
}

#[test]
fn a_mesh_of_over_100000_patches_is_watertight() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    // 320 × 160 cells, two triangles each: 102,400 patches, in ~1,600 draws' worth of
    // lavapipe's 1,024-control-point segments.
    let object = "mesh = \"sphere\"\nradius = 1.0\nsegments = 320\nrings = 160";
    let mut renders = 0;
    for (k, spacing) in SPACINGS.iter().enumerate() {
        for level in [1, 3] {
            let tess = format!("{{ mode = \"fixed\", level = {level}, spacing = \"{spacing}\" }}");
            let view = VIEWS[(k + level) % 4];
            let seen = look(
                &mut gpu,
                dir.path(),
                object,
                &tess,
                view,
                0.08,
                &RenderOptions::default(),
            );
            let green = seen.cracks;
            println!(
                "sphere 320x160 (102,400 patches), level {level} {spacing}, view {view:?}: {green} crack pixels ({} back-face pixels)",
                seen.back_faces
            );
            assert_eq!(green, 0, "level {level} {spacing}");
            renders += 1;
        }
    }
    assert_eq!(renders, 6);
    // What the watertightness data costs here, against the mesh, as `--stats` reports it.
    let f = gpu.render(
        &probe(
            dir.path(),
            object,
            "{ mode = \"fixed\", level = 1 }",
            VIEWS[0],
            0.08,
            false,
        ),
        &RenderOptions::default(),
    );
    let mesh = f.stats.prepared.vertex_bytes + f.stats.prepared.index_bytes;
    println!(
        "102,400 patches: watertight data {} bytes, mesh {mesh} bytes",
        f.stats.prepared.watertight_bytes
    );
    assert!(f.stats.prepared.watertight_bytes > 0 && f.stats.prepared.watertight_bytes < mesh / 2);
    // Nothing displaces: no watertightness data.
    let flat = probe(
        dir.path(),
        object,
        "{ mode = \"fixed\", level = 1 }",
        VIEWS[0],
        0.0,
        false,
    );
    assert_eq!(
        gpu.render(&flat, &RenderOptions::default())
            .stats
            .prepared
            .watertight_bytes,
        0
    );
    gpu.finish();
}

#[test]
fn the_detector_sees_holes_and_per_patch_data() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    // A real hole: a sphere with one triangle facing the first view removed.
    let mut m = generate::uv_sphere(1.0, 24, 12);
    let toward = eye(VIEWS[0], 1.0).normalize();
    let tris = m.indices.len() / 3;
    let hit = (0..tris)
        .max_by(|&a, &b| {
            let c = |t: usize| {
                (0..3)
                    .map(|k| m.positions[m.indices[t * 3 + k] as usize])
                    .sum::<Vec3>()
                    .dot(toward)
            };
            c(a).total_cmp(&c(b))
        })
        .unwrap();
    m.indices.drain(hit * 3..hit * 3 + 3);
    let keys = write(dir.path(), "holed.glb", m);
    let tess = "{ mode = \"fixed\", level = 3, spacing = \"equal\" }";
    let hole = look(
        &mut gpu,
        dir.path(),
        &keys,
        tess,
        VIEWS[0],
        0.0,
        &RenderOptions::default(),
    )
    .cracks;
    println!("one triangle removed: {hole} crack pixels");
    assert!(hole > 20, "the detector must see a hole ({hole})");
    // Each patch displaced by its own UVs and normals (seams and hard edges open).
    for (name, object) in [
        ("glTF cube 5x5", write(dir.path(), "cube5.glb", subdivided_cube(5))),
        (
            "noisy icosphere",
            write(dir.path(), "noisy.glb", noisy_icosphere(3, 11)),
        ),
    ] {
        let mut cracked = 0;
        for view in VIEWS {
            let tess = "{ mode = \"fixed\", level = 8, spacing = \"equal\" }";
            let own = RenderOptions {
                testing: tessera::TestKnobs {
                    own_patch_records: true,
                    ..Default::default()
                },
                ..Default::default()
            };
            cracked += look(&mut gpu, dir.path(), &object, tess, view, 0.08, &own).cracks;
            let shared = look(
                &mut gpu,
                dir.path(),
                &object,
                tess,
                view,
                0.08,
                &RenderOptions::default(),
            );
            assert_eq!(shared.cracks, 0, "{name} {view:?}");
        }
        println!("{name}: {cracked} crack pixels over 4 views with each patch's own data; 0 with shared");
        assert!(
            cracked > 0,
            "{name}: per-patch data must crack where the detector looks"
        );
    }
    gpu.finish();
}

/// The issue's scene: a sphere displaced by the bricks, with an unlit pure-green sphere at 0.93
/// inside, 320 × 320; any green pixel is a crack.
fn cored_sphere(dir: &Path, segments: u32, rings: u32, level: u32, spacing: &str) -> tessera::scene::Scene {
    let text = format!(
        r#"
[render]
width = 320
height = 320
background = [1.0, 0.0, 1.0]
[camera]
position = [-3.0, -1.8, -2.4]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [2.0, 3.0, 2.5]
intensity = 20
[materials.bricks]
diffuse = [0.7, 0.7, 0.7]
height = "{}"
height_scale = 0.08
midlevel = 0.0
displace = true
normal_map = "derive"
[materials.core]
diffuse = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
specular = [0.0, 0.0, 0.0]
emissive = [0.0, 1.0, 0.0]
[[objects]]
mesh = "sphere"
radius = 1.0
segments = {segments}
rings = {rings}
material = "bricks"
tessellation = {{ mode = "fixed", level = {level}, spacing = "{spacing}", domain = "triangles" }}
[[objects]]
mesh = "sphere"
radius = 1.0
scale = 0.93
material = "core"
"#,
        bricks()
    );
    tessera::scene::Scene::parse(&dir.join("cored.toml"), &text).unwrap()
}

#[test]
fn the_issues_sphere_table_reads_zero() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    let mut row = Vec::new();
    for (s, r) in [(16, 8), (18, 9), (20, 10), (24, 8), (24, 12), (32, 16), (64, 32)] {
        let f = gpu.render(&cored_sphere(dir.path(), s, r, 1, "equal"), &RenderOptions::default());
        let img = common::srgb(&f);
        row.push((format!("{s}x{r}"), count(img, GREEN), count(img, MAGENTA)));
    }
    // The issue's other levels, at the finest mesh.
    for (level, spacing) in [(2, "equal"), (3, "equal"), (4, "equal"), (8, "fractional_odd")] {
        let f = gpu.render(
            &cored_sphere(dir.path(), 64, 32, level, spacing),
            &RenderOptions::default(),
        );
        row.push((
            format!("64x32 level {level} {spacing}"),
            count(common::srgb(&f), GREEN),
            0,
        ));
    }
    println!("green pixels: {row:?}");
    assert!(row.iter().all(|(_, g, _)| *g == 0), "{row:?}");
    gpu.finish();
}
