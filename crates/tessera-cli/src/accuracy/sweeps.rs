//! The sweeps of `tessera bench accuracy`: each knob's settings as scenes, from the built-in
//! scenes or the user's.

use std::path::Path;

use tessera::scene::{MeshSpec, NormalSource, Scene};
use tessera_pipelines::{LevelMode, Spacing};
use tessera_vk::conv::Filter;

use super::Sweep;
use crate::Failure;

fn tess_mut(s: &mut Scene, f: impl Fn(&mut tessera::scene::TessellationSpec)) {
    for o in &mut s.objects {
        if let Some(t) = &mut o.tessellation {
            f(t);
        }
    }
}

fn fixed(mut s: Scene, level: f64, spacing: Spacing) -> Scene {
    tess_mut(&mut s, |t| {
        t.mode = LevelMode::Fixed;
        t.outer.iter_mut().for_each(|v| *v = level);
        t.inner.iter_mut().for_each(|v| *v = level);
        t.spacing = spacing;
    });
    s
}

fn adaptive(mut s: Scene, px: f32) -> Scene {
    tess_mut(&mut s, |t| {
        t.mode = LevelMode::Adaptive;
        t.target_px = px;
        t.min_level = 1.0;
        t.max_level = 64.0;
        t.spacing = Spacing::FractionalOdd;
    });
    s
}

fn materials_mut(s: &mut Scene, f: impl Fn(&mut tessera::scene::Material)) {
    for m in s.materials.values_mut() {
        f(m);
    }
}

fn spacing_name(s: Spacing) -> &'static str {
    match s {
        Spacing::Equal => "equal",
        Spacing::FractionalOdd => "fractional_odd",
        Spacing::FractionalEven => "fractional_even",
    }
}

fn load(rel: &str) -> Result<Scene, Failure> {
    // A built-in scene, from the binary's own copy (see `builtin`).
    let p = crate::builtin::path(rel);
    Scene::load(&p).map_err(|e| Failure::from(tessera::Error::from(e)))
}

fn has_tess(s: &Scene) -> bool {
    s.objects.iter().any(|o| o.tessellation.is_some())
}

fn has_derived_normals(s: &Scene) -> bool {
    s.materials.values().any(|m| m.normal == NormalSource::Derive)
}

fn has_normals(s: &Scene) -> bool {
    s.materials.values().any(|m| m.normal != NormalSource::None)
}

/// The sweeps to run, built from the built-in scenes or `user`.
pub fn sweeps(
    user_scene: Option<&Scene>,
    names: &[String],
    quick: bool,
    bake_dir: &Path,
) -> Result<Vec<Sweep>, Failure> {
    let want = |n: &str| names.iter().any(|x| x == n);
    let builtin = user_scene.is_none();
    let or_builtin = |rel: &str| -> Result<Scene, Failure> {
        match user_scene {
            Some(s) => Ok(s.clone()),
            None => load(rel),
        }
    };
    let mut out = Vec::new();
    let ground = or_builtin("assets/scenes/paved_ground.toml")?;
    let tess = has_tess(&ground);
    if tess && want("level") {
        out.push(level(&ground, quick));
    }
    if tess && want("spacing") {
        out.push(spacing(&ground, quick));
    }
    if tess && want("adaptive") {
        out.push(adaptive_sweep(&ground, quick));
    }
    if want("aa") {
        out.push(aa(&ground, tess));
    }
    let quad = or_builtin("assets/scenes/compare_normalmap.toml")?;
    let geometry_ref = match user_scene {
        Some(s) => s.clone(),
        None => heightfield(load("assets/scenes/compare_highres.toml")?, 512),
    };
    if has_derived_normals(&quad) && (want("kernel") || want("resolution")) {
        let label = if builtin {
            "geometry 512×512 cells"
        } else {
            "the scene's own settings"
        };
        out.push(kernel(&quad, (&geometry_ref, label), quick));
    }
    let far_ground = match user_scene {
        Some(s) => s.clone(),
        None => far_ground()?,
    };
    if has_normals(&far_ground) && want("filter") {
        out.push(filter(&far_ground));
    }
    if builtin && want("normalmap-vs-geometry") {
        out.push(normalmap_vs_geometry(&quad, &geometry_ref, quick));
    }
    if builtin && want("parallax") {
        out.push(super::scenes::parallax(quick)?);
    }
    if builtin && want("specular-aa") {
        out.push(specular_aa(load("assets/scenes/glossy_receding.toml")?));
    }
    if builtin && want("bake") {
        out.push(super::scenes::bake(quick, bake_dir)?);
    }
    if builtin && want("terrain") {
        let mut t = terrain(load("assets/scenes/terrain.toml")?, quick);
        t.configs.extend(super::scenes::terrain_methods(quick)?);
        out.push(t);
    }
    if builtin && want("terrain-4km") {
        out.push(super::scenes::terrain_4km(quick)?);
    }
    Ok(out)
}

fn name_of(s: &Scene) -> String {
    s.file
        .file_stem()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// `g` with its first object a heightfield of `cells`² cells over 2 m.
fn heightfield(mut g: Scene, cells: u32) -> Scene {
    g.objects[0].mesh = MeshSpec::Heightfield {
        size: glam::Vec2::splat(2.0),
        cells: [cells, cells],
        uv_repeat: glam::Vec2::ONE,
        base_normals: false,
    };
    g
}

/// Fixed levels 1 to 64, equal (and fractional odd) spacing.
fn level(ground: &Scene, quick: bool) -> Sweep {
    let levels: &[f64] = if quick {
        &[1.0, 4.0, 16.0, 64.0]
    } else {
        &[1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]
    };
    let spacings: &[Spacing] = if quick {
        &[Spacing::Equal]
    } else {
        &[Spacing::Equal, Spacing::FractionalOdd]
    };
    let mut configs = Vec::new();
    for &sp in spacings {
        for &l in levels {
            configs.push((format!("level {l}, {}", spacing_name(sp)), fixed(ground.clone(), l, sp)));
        }
    }
    Sweep {
        name: "level",
        scene_name: name_of(ground),
        reference: fixed(ground.clone(), 64.0, Spacing::Equal),
        reference_label: "level 64, equal".into(),
        truth: Some(ground.clone()),
        configs,
    }
}

/// Fractional levels under each spacing.
fn spacing(ground: &Scene, quick: bool) -> Sweep {
    let fractional: &[f64] = if quick {
        &[3.5, 7.5]
    } else {
        &[2.5, 3.5, 5.5, 7.5, 11.5, 15.5]
    };
    let mut configs = Vec::new();
    for sp in [Spacing::Equal, Spacing::FractionalOdd, Spacing::FractionalEven] {
        for &l in fractional {
            configs.push((format!("level {l}, {}", spacing_name(sp)), fixed(ground.clone(), l, sp)));
        }
    }
    Sweep {
        name: "spacing",
        scene_name: name_of(ground),
        reference: fixed(ground.clone(), 64.0, Spacing::Equal),
        reference_label: "level 64, equal".into(),
        truth: Some(ground.clone()),
        configs,
    }
}

/// Adaptive levels by target edge length in pixels.
fn adaptive_sweep(ground: &Scene, quick: bool) -> Sweep {
    let targets: &[f32] = if quick {
        &[32.0, 8.0, 2.0]
    } else {
        &[64.0, 32.0, 16.0, 8.0, 4.0, 2.0, 1.0]
    };
    Sweep {
        name: "adaptive",
        scene_name: name_of(ground),
        reference: fixed(ground.clone(), 64.0, Spacing::Equal),
        reference_label: "level 64, equal".into(),
        truth: Some(ground.clone()),
        configs: targets
            .iter()
            .map(|&px| (format!("target {px} px"), adaptive(ground.clone(), px)))
            .collect(),
    }
}

/// MSAA sample counts.
fn aa(ground: &Scene, tess: bool) -> Sweep {
    let configs = [1u32, 2, 4, 8]
        .iter()
        .map(|&n| {
            let mut s = ground.clone();
            s.samples = n;
            (format!("{n}× MSAA"), s)
        })
        .collect();
    Sweep {
        name: "aa",
        scene_name: name_of(ground),
        reference: if tess {
            fixed(ground.clone(), 64.0, Spacing::Equal)
        } else {
            ground.clone()
        },
        reference_label: if tess { "level 64" } else { "the scene's own settings" }.into(),
        truth: None,
        configs,
    }
}

/// Derivative kernel × normal-map size, against real geometry.
fn kernel(quad: &Scene, (geometry_ref, label): (&Scene, &str), quick: bool) -> Sweep {
    let kernels: Vec<tessera_normalmap::Kernel> = if quick {
        vec![tessera_normalmap::Kernel::Central, tessera_normalmap::Kernel::Sobel]
    } else {
        tessera_normalmap::Kernel::ALL.to_vec()
    };
    let sizes: &[u32] = if quick { &[128, 512] } else { &[64, 128, 256, 512] };
    let mut configs = Vec::new();
    for &k in &kernels {
        for &n in sizes {
            let mut s = quad.clone();
            materials_mut(&mut s, |m| {
                m.normal_kernel = k;
                m.normal_map_size = Some(n);
            });
            configs.push((format!("{} {n}²", k.name()), s));
        }
    }
    Sweep {
        name: "kernel",
        scene_name: name_of(quad),
        reference: geometry_ref.clone(),
        reference_label: label.into(),
        truth: Some(geometry_ref.clone()),
        configs,
    }
}

/// The paved ground from far and low, without parallax: where normal-map filtering shows.
fn far_ground() -> Result<Scene, Failure> {
    let mut s = load("assets/scenes/paved_ground_parallax.toml")?;
    materials_mut(&mut s, |m| m.parallax = None);
    s.camera.position = glam::DVec3::new(0.0, 1.25, 7.0);
    s.camera.target = glam::DVec3::ZERO;
    Ok(s)
}

/// Normal-map filters, nearest to anisotropic ×16.
fn filter(far_ground: &Scene) -> Sweep {
    let filters = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Anisotropic(4),
        Filter::Anisotropic(16),
    ];
    Sweep {
        name: "filter",
        scene_name: name_of(far_ground),
        reference: far_ground.clone(),
        reference_label: "anisotropic ×16".into(),
        truth: None,
        configs: filters
            .iter()
            .map(|&f| {
                let mut s = far_ground.clone();
                materials_mut(&mut s, |m| m.normal_filter = f);
                (tessera::scene::filter_name(f).to_string(), s)
            })
            .collect(),
    }
}

/// Specular anti-aliasing on a glossy, normal-mapped floor receding to the horizon: every
/// setting at one sample per pixel, against the same floor with none, shaded 16 times per pixel
/// (`run::SHADING_SUPERSAMPLED`).
fn specular_aa(floor: Scene) -> Sweep {
    use tessera_pipelines::SpecularAa;
    Sweep {
        name: "specular-aa",
        scene_name: name_of(&floor),
        reference: floor.clone(),
        reference_label: "none, shaded 4×4 per pixel".into(),
        truth: None,
        configs: [
            SpecularAa::None,
            SpecularAa::Toksvig,
            SpecularAa::Geometric,
            SpecularAa::Both,
        ]
        .iter()
        .map(|&aa| {
            let mut s = floor.clone();
            materials_mut(&mut s, |m| m.specular_aa = aa);
            (aa.name().to_string(), s)
        })
        .collect(),
    }
}

/// A normal-mapped quad against heightfields of growing cell counts.
fn normalmap_vs_geometry(quad: &Scene, geometry_ref: &Scene, quick: bool) -> Sweep {
    let cells: &[u32] = if quick {
        &[32, 128, 512]
    } else {
        &[32, 64, 128, 256, 512]
    };
    let mut configs = vec![("normal map 512², 2 triangles".to_string(), quad.clone())];
    for &c in cells {
        configs.push((format!("geometry {c}×{c} cells"), heightfield(geometry_ref.clone(), c)));
    }
    Sweep {
        name: "normalmap-vs-geometry",
        scene_name: "compare_*".into(),
        reference: geometry_ref.clone(),
        reference_label: "geometry 512×512 cells".into(),
        truth: Some(geometry_ref.clone()),
        configs,
    }
}

/// Uniform against adaptive levels on the terrain.
fn terrain(t: Scene, quick: bool) -> Sweep {
    // On lavapipe a uniform level costs about 9 µs per triangle here (level 16: 4.3 s a
    // frame), so the uniform rows stop at 16; the finest setting that exists, adaptive at
    // 1 px (every patch as fine as its edges' pixels, capped at 64), is the GPU's best row.
    let uniform: &[f64] = if quick { &[4.0, 8.0] } else { &[4.0, 8.0, 16.0] };
    let targets: &[f32] = if quick { &[16.0, 4.0] } else { &[16.0, 8.0, 4.0, 2.0] };
    let mut configs: Vec<(String, Scene)> = uniform
        .iter()
        .map(|&l| {
            (
                format!("uniform level {l}"),
                fixed(t.clone(), l, Spacing::FractionalOdd),
            )
        })
        .collect();
    configs.extend(
        targets
            .iter()
            .map(|&px| (format!("adaptive {px} px"), adaptive(t.clone(), px))),
    );
    Sweep {
        name: "terrain",
        scene_name: "terrain".into(),
        reference: adaptive(t.clone(), 1.0),
        reference_label: "adaptive 1 px".into(),
        truth: Some(t),
        configs,
    }
}
