//! The built-in sweeps that need scenes of their own: parallax against tessellated displacement,
//! and baked normal maps against the mesh they were baked from.

use std::path::Path;

use tessera::scene::Scene;
use tessera_bake::{BakeDesc, HighMesh};

use super::Sweep;
use crate::{user, Failure};

/// A built-in asset (embedded in the binary; see `builtin`).
fn repo(rel: &str) -> std::path::PathBuf {
    crate::builtin::path(rel)
}

fn parse(path: &Path, text: &str) -> Result<Scene, Failure> {
    Scene::parse(path, text).map_err(|e| Failure::from(tessera::Error::from(e)))
}

/// The paved ground with parallax mapping (`midlevel = 1`, so it describes the displaced
/// surface): methods and layers, against tessellated displacement at level 64.
pub fn parallax(quick: bool) -> Result<Sweep, Failure> {
    let path = repo("assets/scenes/paved_ground_parallax.toml");
    let base = std::fs::read_to_string(&path).map_err(|e| user(format!("{}: {e}", path.display())))?;
    let variant = |material: &str, object: &str| {
        base.replace("parallax = \"occlusion\"\nparallax_layers = [8, 32]", material)
            .replace("material = \"paving\"", &format!("material = \"paving\"\n{object}"))
    };
    let mut rows: Vec<(&str, String)> = vec![
        ("normal mapping only", variant("", "")),
        ("parallax basic", variant("parallax = \"basic\"", "")),
        ("parallax steep, 8–32 layers", variant("parallax = \"steep\"", "")),
        (
            "parallax occlusion, 8 layers",
            variant("parallax = \"occlusion\"\nparallax_layers = [8, 8]", ""),
        ),
        (
            "parallax occlusion, 32 layers",
            variant("parallax = \"occlusion\"\nparallax_layers = [32, 32]", ""),
        ),
        (
            "parallax relief, 8–32 layers + 5 steps",
            variant("parallax = \"relief\"", ""),
        ),
    ];
    if !quick {
        rows.insert(
            5,
            (
                "parallax occlusion, 64 layers",
                variant("parallax = \"occlusion\"\nparallax_layers = [64, 64]", ""),
            ),
        );
        rows.push((
            "tessellated, level 19",
            variant("displace = true", "tessellation = { mode = \"fixed\", level = 19 }"),
        ));
    }
    rows.push((
        "tessellated, adaptive 8 px",
        variant(
            "displace = true",
            "tessellation = { mode = \"adaptive\", target_px = 8, spacing = \"fractional_odd\" }",
        ),
    ));
    let mut configs = Vec::new();
    for (label, text) in rows {
        configs.push((label.to_string(), parse(&path, &text)?));
    }
    let reference = parse(
        &path,
        &variant("displace = true", "tessellation = { mode = \"fixed\", level = 64 }"),
    )?;
    Ok(Sweep {
        name: "parallax",
        scene_name: "paved_ground_parallax".into(),
        reference: reference.clone(),
        reference_label: "tessellated, level 64".into(),
        truth: Some(reference),
        configs,
    })
}

/// The bake figure's torus: the 690-triangle mesh without a map and with maps baked at
/// 256…2048 (into `dir`), against the 6,912-triangle original.
pub fn bake(quick: bool, dir: &Path) -> Result<Sweep, Failure> {
    let err = |e: tessera_bake::Error| user(e.to_string());
    let high = tessera_mesh::gltf::load(&repo("assets/models/bumpy_torus.glb"), Default::default())
        .map_err(|e| Failure::from(tessera::Error::from(e)))?;
    let low = tessera_mesh::gltf::load(&repo("assets/models/bumpy_torus_low.glb"), Default::default())
        .map_err(|e| Failure::from(tessera::Error::from(e)))?;
    let high = HighMesh::new(high.mesh, Vec::new()).map_err(err)?;
    let low_path = repo("assets/scenes/bake_low.toml");
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| user(format!("{}: {e}", p.display())));
    let low_text = read(&low_path)?;
    let baked_text = read(&repo("assets/scenes/bake_low_baked.toml"))?;
    let mut configs = vec![("low mesh, no map".to_string(), parse(&low_path, &low_text)?)];
    let sizes: &[u32] = if quick { &[256, 1024] } else { &[256, 512, 1024, 2048] };
    for &size in sizes {
        let b = tessera_bake::bake(
            &high,
            &low.mesh,
            &BakeDesc {
                size,
                ..Default::default()
            },
            &|_| {},
        )
        .map_err(err)?;
        let p = dir.join(format!("bumpy_torus_normal_{size}.png"));
        crate::output::write_png(&p, &tessera_bake::encode_normals(&b, 8))?;
        // The scene names the map by an absolute path: a relative `--out` is relative to the
        // working folder, the scene's paths to the scene's.
        let p = std::path::absolute(&p).map_err(|e| user(format!("{}: {e}", p.display())))?;
        let text = baked_text.replace(
            "\"../textures/bumpy_torus_normal.png\"",
            &format!("{:?}", p.to_string_lossy()),
        );
        configs.push((format!("low mesh + baked {size}²"), parse(&low_path, &text)?));
    }
    let high_path = repo("assets/scenes/bake_high.toml");
    let high_scene = parse(&high_path, &read(&high_path)?)?;
    configs.push(("high mesh, 6,912 triangles".into(), high_scene.clone()));
    Ok(Sweep {
        name: "bake",
        scene_name: "bake_*".into(),
        reference: high_scene.clone(),
        reference_label: "high mesh".into(),
        truth: Some(high_scene),
        configs,
    })
}

/// The terrain's subdivision depth. At 24, the depth these rows had until the truth came, a
/// leaf's legs stop at 200 m / 2¹² = 4.9 cm, four of the map's 1.2 cm texels: under the camera
/// the 4, 2 and 1 px targets all hit that floor, and their FLIP against the truth stopped at
/// 0.065 while the far field's geometry kept improving. At 26 the legs reach 2.4 cm.
const TERRAIN_DEPTH: u32 = 26;

/// The terrain drawn the three other ways, for the terrain sweep's one plot beside its
/// tessellation rows: plain normal mapping of the flat grid, parallax occlusion (the grid
/// raised to the relief's top, `midlevel = 1`, so it describes the same surface), and compute
/// subdivision by target edge length, 64 to 2 px (32 and 8 in `--quick`, whose 4 px row took
/// 14 s of its minute; on lavapipe 1 px at depth 26 is tens of seconds a frame, ten frames a
/// row).
pub fn terrain_methods(quick: bool) -> Result<Vec<(String, Scene)>, Failure> {
    let path = repo("assets/scenes/terrain.toml");
    let base = std::fs::read_to_string(&path).map_err(|e| user(format!("{}: {e}", path.display())))?;
    let tess = "tessellation = { mode = \"fixed\", level = 16, spacing = \"fractional_odd\" }";
    if !base.contains(tess) || !base.contains("displace = true") {
        return Err(user(format!(
            "{}: the terrain sweep expects its displaced material and tessellation line",
            path.display()
        )));
    }
    let mut rows = vec![
        (
            "normal mapping only".to_string(),
            base.replace("displace = true\n", "").replace(tess, ""),
        ),
        (
            "parallax occlusion, 32 layers".to_string(),
            base.replace(
                "displace = true",
                "midlevel = 1.0\nparallax = \"occlusion\"\nparallax_layers = [32, 32]",
            )
            .replace(tess, "translation = [0.0, 1.2, 0.0]"),
        ),
    ];
    let targets: &[f32] = if quick {
        &[32.0, 8.0]
    } else {
        &[64.0, 32.0, 16.0, 8.0, 4.0, 2.0]
    };
    for &px in targets {
        rows.push((
            format!("subdivision {px} px"),
            base.replace(
                tess,
                &format!("subdivision = {{ mode = \"cbt\", target_px = {px}, max_depth = {TERRAIN_DEPTH} }}"),
            ),
        ));
    }
    rows.into_iter()
        .map(|(label, text)| Ok((label, parse(&path, &text)?)))
        .collect()
}

/// What hardware tessellation cannot do cheaply: the 4 km mountains of `terrain_4km.toml`,
/// adaptive tessellation at 1 px on grids of 16² to 128² patches and at 0.5 px on 64² and 128²
/// (the level stops at 64 per edge, so only more patches bring finer triangles under the
/// camera) against compute subdivision of one grid at 8 to 1 px, depth 28. The reference is
/// the traced height field; tessellation at 1 px on 256² patches at twice the size, the
/// reference before there was a truth, is a row. The geometric error is against the same field.
pub fn terrain_4km(quick: bool) -> Result<Sweep, Failure> {
    let path = repo("assets/scenes/terrain_4km.toml");
    let base = std::fs::read_to_string(&path).map_err(|e| user(format!("{}: {e}", path.display())))?;
    let cells = "cells = [128, 128]\n";
    let tess = "tessellation = { mode = \"adaptive\", target_px = 1, spacing = \"fractional_odd\" }";
    if !base.contains(cells) || !base.contains(tess) {
        return Err(user(format!(
            "{}: the terrain-4km sweep expects its cells and tessellation lines",
            path.display()
        )));
    }
    let grid = |n: u32, px: f32| {
        base.replace(cells, &format!("cells = [{n}, {n}]\n"))
            .replace("target_px = 1,", &format!("target_px = {px},"))
    };
    // (patches per side, target px): the level cap makes the coarse grids' triangles under the
    // camera larger than the target; half a pixel matches subdivision's density at 1 px.
    let tess_rows: &[(u32, f32)] = if quick {
        &[(16, 1.0), (64, 1.0)]
    } else {
        &[(16, 1.0), (32, 1.0), (64, 1.0), (128, 1.0), (64, 0.5), (128, 0.5)]
    };
    // Settling a subdivided 4 km scene costs seconds a row on lavapipe: `--quick` keeps one.
    let targets: &[f32] = if quick { &[4.0] } else { &[8.0, 4.0, 2.0, 1.0] };
    let mut rows: Vec<(String, String)> = tess_rows
        .iter()
        .map(|&(n, px)| (format!("tessellation {px} px, {n}² patches"), grid(n, px)))
        .collect();
    for &px in targets {
        rows.push((
            format!("subdivision {px} px"),
            base.replace(cells, "").replace(
                tess,
                &format!("subdivision = {{ mode = \"cbt\", target_px = {px}, max_depth = 28 }}"),
            ),
        ));
    }
    let configs = rows
        .into_iter()
        .map(|(label, text)| Ok((label, parse(&path, &text)?)))
        .collect::<Result<Vec<_>, Failure>>()?;
    Ok(Sweep {
        name: "terrain-4km",
        scene_name: "terrain_4km".into(),
        reference: parse(&path, &grid(if quick { 128 } else { 256 }, 1.0))?,
        reference_label: format!("tessellation 1 px, {}² patches", if quick { 128 } else { 256 }),
        truth: Some(parse(&path, &base)?),
        configs,
    })
}
