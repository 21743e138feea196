//! `tessera simplify` and `tessera bake`: the lecture's pre-computed normals as commands.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use clap::{Args, ValueEnum};
use tessera_bake::{BakeDesc, HighMesh, NormalTexture, Rays, SimplifyDesc, Target};
use tessera_mesh::gltf::{ImageSource, Model};

use super::{user, Failure};

#[derive(Args)]
pub struct SimplifyArgs {
    /// The high-resolution model (.gltf or .glb).
    pub high: PathBuf,
    /// The simplified model (.glb, self-contained, same materials).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Keep this fraction of the triangles (e.g. 0.1).
    #[arg(long, conflicts_with = "triangles", required_unless_present = "triangles")]
    pub ratio: Option<f32>,
    /// Keep about this many triangles.
    #[arg(long)]
    pub triangles: Option<usize>,
    /// Stop early once the error would exceed this, relative to the model's extent (0.01 = 1%).
    #[arg(long, default_value_t = 1.0)]
    pub target_error: f32,
    /// Keep open borders exactly where they are.
    #[arg(long)]
    pub lock_border: bool,
    /// Also collapse across UV seams (weighed by the UV error). Models cut into many UV islands
    /// stop well above the target without it; the output says when that happened.
    #[arg(long)]
    pub permissive: bool,
    /// Surface samples per direction for the Hausdorff distance (on top of the vertices).
    #[arg(long, default_value_t = 200_000)]
    pub samples: usize,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum TangentsArg {
    Mikktspace,
    Lecture,
}

/// A ray distance flag: `auto` (measured from the meshes) or a fraction of the diagonal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distance {
    Auto,
    Relative(f32),
}

impl Distance {
    /// Parses a `--max-front`/`--max-back` value; `flag` names it in the one-line error.
    pub fn parse(flag: &str, s: &str) -> Result<Self, Failure> {
        if s.eq_ignore_ascii_case("auto") {
            return Ok(Distance::Auto);
        }
        match s.parse::<f32>() {
            Ok(v) if v.is_finite() && v >= 0.0 => Ok(Distance::Relative(v)),
            _ => Err(user(format!(
                "{flag} {s}: use auto (measured from the meshes) or a fraction of the bounding-box diagonal ≥ 0 (e.g. 0.02)"
            ))),
        }
    }
}

/// Missed texels above this share of the covered ones are a warning with a mask.
pub const MISS_WARN_RATIO: f32 = 0.001;
/// Above this share, the bake fails.
pub const MISS_ERROR_RATIO: f32 = 0.5;

#[derive(Args)]
pub struct BakeArgs {
    /// The high-resolution model whose normals are baked (.gltf or .glb).
    pub high: PathBuf,
    /// The low model whose UV layout receives them.
    pub low: PathBuf,
    /// The tangent-space normal map (.png).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Texels per side (typical: 512 to 2048).
    #[arg(long, default_value_t = 1024)]
    pub size: u32,
    /// How far above the low surface rays start, as a fraction of the low model's
    /// bounding-box diagonal (as Substance Painter's "max frontal distance"), or `auto`: the
    /// highest the high surface rises over the low one, measured, plus 10%.
    #[arg(long, default_value = "auto", allow_negative_numbers = true)]
    pub max_front: String,
    /// How far below the low surface rays reach, as a fraction of the diagonal, or `auto`: the
    /// deepest the high surface dips below the low one, measured, plus 10%.
    #[arg(long, default_value = "auto", allow_negative_numbers = true)]
    pub max_back: String,
    /// A cage (the low model pushed outward, same triangles): rays start on it.
    #[arg(long)]
    pub cage: Option<PathBuf>,
    /// Edge padding in texels.
    #[arg(long, default_value_t = 16)]
    pub padding: u32,
    /// The tangent frame; must match the renderer's (scene objects' `tangents`, MikkTSpace by
    /// default), or seams appear.
    #[arg(long, value_enum, default_value_t = TangentsArg::Mikktspace)]
    pub tangents: TangentsArg,
    /// Bits per channel: 8 or 16.
    #[arg(long, default_value_t = 8)]
    pub bits: u8,
    /// Also write ambient occlusion from the same BVH (.png).
    #[arg(long)]
    pub ao: Option<PathBuf>,
    /// Occlusion rays per texel.
    #[arg(long, default_value_t = 64)]
    pub ao_rays: u32,
    /// Bake a low model even when more than 1% of its edges are non-manifold (fewer only warn).
    #[arg(long)]
    pub allow_non_manifold: bool,
}

fn bake_err(e: tessera_bake::Error) -> Failure {
    user(e.to_string())
}

fn mesh_err(e: tessera_mesh::Error) -> Failure {
    Failure::from(tessera::Error::from(e))
}

fn check_ext(flag: &str, p: &Path, ext: &str) -> Result<(), Failure> {
    if p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
        != Some(ext)
    {
        return Err(user(format!(
            "{flag} {}: the output must be a .{ext} file",
            p.display()
        )));
    }
    Ok(())
}

pub fn simplify(a: SimplifyArgs) -> Result<(), Failure> {
    check_ext("-o", &a.output, "glb")?;
    let start = Instant::now();
    let high = tessera_mesh::gltf::load(&a.high, Default::default()).map_err(mesh_err)?;
    let target = match (a.ratio, a.triangles) {
        (Some(r), _) => Target::Ratio(r),
        (None, Some(n)) => Target::Triangles(n),
        (None, None) => return Err(user("give --ratio (e.g. 0.1) or --triangles N")),
    };
    let desc = SimplifyDesc {
        target,
        target_error: a.target_error,
        lock_border: a.lock_border,
        permissive: a.permissive,
        ..Default::default()
    };
    let s = tessera_bake::simplify(&high.mesh, &desc).map_err(bake_err)?;
    let json = tessera_bake::glb::source_json(&a.high).map_err(bake_err)?;
    let bytes = tessera_bake::glb::write_glb(&s.mesh, &json, &high.images, "tessera simplify").map_err(bake_err)?;
    let h = tessera_bake::hausdorff(&high.mesh, &s.mesh, a.samples).map_err(bake_err)?;
    crate::output::write_atomic(&a.output, &bytes)?;
    let (lo, hi) = high.mesh.bounds().unwrap_or_default();
    let diag = (hi - lo).length().max(f32::MIN_POSITIVE);
    println!("wrote {}", a.output.display());
    println!(
        "triangles:        {} → {} ({:.1}%)",
        s.triangles_before,
        s.triangles_after,
        100.0 * s.triangles_after as f64 / s.triangles_before as f64
    );
    println!(
        "simplifier error: {:.5} of the extent, {:.6} in world units",
        s.error_relative, s.error_world
    );
    println!(
        "hausdorff:        mean {:.6}, max {:.6} (world units; {:.4}% and {:.4}% of the diagonal {:.4})",
        h.mean(),
        h.max(),
        100.0 * h.mean() / diag,
        100.0 * h.max() / diag,
        diag
    );
    println!(
        "  high → low:     mean {:.6}, rms {:.6}, max {:.6} over {} samples",
        h.a_to_b.mean, h.a_to_b.rms, h.a_to_b.max, h.a_to_b.samples
    );
    println!(
        "  low → high:     mean {:.6}, rms {:.6}, max {:.6} over {} samples",
        h.b_to_a.mean, h.b_to_a.rms, h.b_to_a.max, h.b_to_a.samples
    );
    let wanted = match target {
        Target::Ratio(r) => (s.triangles_before as f64 * r as f64).round() as usize,
        Target::Triangles(n) => n,
    };
    if !a.permissive && s.triangles_after as f64 > 1.5 * wanted as f64 {
        println!(
            "note:             stopped at {} triangles for a target of {wanted}: UV seams limit the collapses; --permissive lets them cross seams",
            s.triangles_after
        );
    }
    println!("elapsed:          {:.0} ms", crate::ms_since(start));
    Ok(())
}

/// Each submesh's normal map, decoded once per image.
fn normal_maps(path: &Path, g: &Model) -> Result<Vec<Option<Arc<NormalTexture>>>, Failure> {
    let mut cache: std::collections::HashMap<usize, Arc<NormalTexture>> = Default::default();
    let mut out = Vec::new();
    for s in &g.mesh.submeshes {
        let m = s.material.and_then(|i| g.materials.get(i));
        let Some((t, scale, mat)) = m.and_then(|m| m.normal_texture.map(|t| (t, m.normal_scale, m))) else {
            out.push(None);
            continue;
        };
        if let Some(tex) = cache.get(&t.image) {
            out.push(Some(tex.clone()));
            continue;
        }
        let name = mat
            .name
            .clone()
            .unwrap_or_else(|| format!("#{}", s.material.unwrap_or(0)));
        let tex = match g.images.get(t.image) {
            Some(ImageSource::File(p)) => NormalTexture::open(p, scale).map_err(|e| {
                user(format!(
                    "{}: material {name:?}: normal texture {}: {e}",
                    path.display(),
                    p.display()
                ))
            })?,
            Some(ImageSource::Bytes { data, .. }) => {
                let img = image::load_from_memory(data).map_err(|e| {
                    user(format!(
                        "{}: material {name:?}: embedded normal texture (image {}): {e}",
                        path.display(),
                        t.image
                    ))
                })?;
                NormalTexture::from_image(&img, scale)
            }
            None => {
                return Err(user(format!(
                    "{}: material {name:?}: normal texture image {} does not exist",
                    path.display(),
                    t.image
                )))
            }
        };
        let tex = Arc::new(tex);
        cache.insert(t.image, tex.clone());
        out.push(Some(tex));
    }
    Ok(out)
}

/// The rays the flags ask for: both `auto` measures the reach inside the bake; an explicit
/// fraction overrides its side of a measured reach.
fn rays(
    a: &BakeArgs,
    (front, back): (Distance, Distance),
    high: &HighMesh,
    low: &tessera_mesh::Mesh,
) -> Result<Option<Rays>, Failure> {
    let (lo, hi) = low.bounds().unwrap_or_default();
    let diag = (hi - lo).length();
    let measured = match (front, back, &a.cage) {
        (Distance::Auto, Distance::Auto, None) => return Ok(None),
        (_, Distance::Relative(_), Some(_)) | (Distance::Relative(_), Distance::Relative(_), None) => None,
        _ => Some(tessera_bake::measure_reach(high.mesh(), low).map_err(bake_err)?),
    };
    let pick = |d: Distance, auto: fn(&tessera_bake::Reach) -> f32| match d {
        Distance::Relative(v) => v * diag,
        Distance::Auto => measured.as_ref().map(auto).unwrap_or(0.0),
    };
    let back_d = pick(back, |r| r.back);
    Ok(Some(match &a.cage {
        Some(c) => Rays::Cage {
            cage: tessera_mesh::gltf::load(c, Default::default()).map_err(mesh_err)?.mesh,
            back: back_d,
        },
        None => Rays::Distances {
            front: pick(front, |r| r.front),
            back: back_d,
        },
    }))
}

pub fn bake(a: BakeArgs) -> Result<(), Failure> {
    check_bake_args(&a)?;
    let distances = (
        Distance::parse("--max-front", &a.max_front)?,
        Distance::parse("--max-back", &a.max_back)?,
    );
    let start = Instant::now();
    let low = tessera_mesh::gltf::load(&a.low, Default::default()).map_err(mesh_err)?;
    check_manifold(&a, &low.mesh)?;
    let high_scene = tessera_mesh::gltf::load(&a.high, Default::default()).map_err(mesh_err)?;
    let maps = normal_maps(&a.high, &high_scene)?;
    let high_has_maps = maps.iter().any(Option::is_some);
    let high = HighMesh::new(high_scene.mesh, maps).map_err(bake_err)?;
    let rays = rays(&a, distances, &high, &low.mesh)?;
    let desc = bake_desc(&a, &low, rays);
    let baked = bake_with_progress(&high, &low.mesh, &desc, a.size)?;
    let r = &baked.report;
    if r.covered == 0 {
        return Err(user(format!(
            "{}: no texel lies inside the low mesh's UV triangles (every UV triangle is degenerate): unwrap the mesh first",
            a.low.display()
        )));
    }
    report_misses(&a, &baked)?;
    write_outputs(&a, &baked)?;
    print_report(&a, r, high_has_maps, start);
    Ok(())
}

/// The flags that need no file read.
fn check_bake_args(a: &BakeArgs) -> Result<(), Failure> {
    check_ext("-o", &a.output, "png")?;
    if let Some(p) = &a.ao {
        check_ext("--ao", p, "png")?;
    }
    crate::map_args::check_bits(a.bits)?;
    if a.size == 0 || a.size > tessera_bake::MAX_SIZE {
        return Err(user(format!(
            "--size {}: use 1..={} texels per side (e.g. 1024)",
            a.size,
            tessera_bake::MAX_SIZE
        )));
    }
    Ok(())
}

/// A few non-manifold edges are common in real assets (DamagedHelmet has 7) and only make the
/// texels along them ambiguous; a mesh made of them is refused.
fn check_manifold(a: &BakeArgs, low: &tessera_mesh::Mesh) -> Result<(), Failure> {
    let nm = tessera_bake::non_manifold_edges(low);
    if nm.count > 0 {
        let (p, q) = nm.example.unwrap_or_default();
        let what = format!(
            "{}: the low mesh has {} non-manifold edges of {} (shared by more than two triangles, e.g. {:?}–{:?})",
            a.low.display(),
            nm.count,
            nm.edges,
            p.to_array(),
            q.to_array()
        );
        if nm.count * 100 > nm.edges && !a.allow_non_manifold {
            return Err(user(format!(
                "{what}: more than 1%, so ray directions are ambiguous across much of it; split or remove the extra faces, or pass --allow-non-manifold"
            )));
        }
        eprintln!("warning: {what}; texels along them may be ambiguous");
    }
    Ok(())
}

/// What to bake: size, rays, padding, tangents (the low file's own where it has them), AO.
fn bake_desc(a: &BakeArgs, low: &Model, rays: Option<Rays>) -> BakeDesc {
    let method = match a.tangents {
        TangentsArg::Mikktspace => tessera_mesh::tangents::Method::Mikktspace,
        TangentsArg::Lecture => tessera_mesh::tangents::Method::Lecture,
    };
    if low.tangents_supplied && matches!(a.tangents, TangentsArg::Lecture) {
        log::warn!(
            "{}: the file supplies TANGENT, which the renderer uses as well; --tangents lecture is ignored",
            a.low.display()
        );
    }
    BakeDesc {
        size: a.size,
        rays,
        padding: a.padding,
        tangents: method,
        ao_rays: if a.ao.is_some() { a.ao_rays } else { 0 },
        ao_distance: None,
    }
}

/// Bakes with a progress bar (hidden when stderr is not a terminal).
fn bake_with_progress(
    high: &HighMesh,
    low: &tessera_mesh::Mesh,
    desc: &BakeDesc,
    size: u32,
) -> Result<tessera_bake::Baked, Failure> {
    let bar = indicatif::ProgressBar::new(size as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("baking {bar:40} {pos}/{len} rows {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let baked = tessera_bake::bake(high, low, desc, &|rows| bar.set_position(rows as u64)).map_err(bake_err)?;
    bar.finish_and_clear();
    Ok(baked)
}

/// Texels that found no high surface: an error past [`MISS_ERROR_RATIO`], a warning and a mask
/// (`OUT.missed.png`) past [`MISS_WARN_RATIO`]; overlapping and straddling texels are warned.
fn report_misses(a: &BakeArgs, baked: &tessera_bake::Baked) -> Result<(), Failure> {
    let r = &baked.report;
    let ratio = r.miss_ratio();
    let mask_path = a.output.with_extension("missed.png");
    let hint = format!(
        "{:.1}% of the covered texels ({} of {}) found no high surface within {:.4} in front and {:.4} behind (--max-front {}, --max-back {}; diagonal {:.4}); they keep the flat normal",
        100.0 * ratio,
        r.missed,
        r.covered,
        r.front,
        r.back,
        a.max_front,
        a.max_back,
        r.diagonal
    );
    if ratio > MISS_ERROR_RATIO {
        return Err(user(format!(
            "{hint}: the meshes may be apart; align them, or raise --max-front/--max-back"
        )));
    } else if ratio > MISS_WARN_RATIO {
        crate::output::write_png(&mask_path, &tessera_bake::encode_missed(baked))?;
        eprintln!(
            "warning: {hint}; white in {} marks them: raise --max-front (high surface above the low) or --max-back (below) until it is black",
            mask_path.display()
        );
    } else if mask_path.exists() {
        // A mask from an earlier bake of the same output no longer describes it.
        let _ = std::fs::remove_file(&mask_path);
    }
    if r.overlapping > 0 {
        eprintln!(
            "warning: {} texels are covered by more than one low triangle (overlapping or mirrored UVs); the first triangle in index order wins there",
            r.overlapping
        );
    }
    if r.outside_triangles > 0 {
        eprintln!(
            "warning: {} low triangles straddle a UV tile edge (0..1, 1..2, …); their parts outside their tile are not baked",
            r.outside_triangles
        );
    }
    Ok(())
}

/// The normal map and, when asked, the occlusion map, each written atomically.
fn write_outputs(a: &BakeArgs, baked: &tessera_bake::Baked) -> Result<(), Failure> {
    let normal_png = crate::output::encode_png(&tessera_bake::encode_normals(baked, a.bits))?;
    let ao_png = match (&a.ao, tessera_bake::encode_occlusion(baked)) {
        (Some(_), Some(img)) => Some(crate::output::encode_png(&img)?),
        _ => None,
    };
    crate::output::write_atomic(&a.output, &normal_png)?;
    if let (Some(p), Some(bytes)) = (&a.ao, ao_png) {
        crate::output::write_atomic(p, &bytes)?;
    }
    Ok(())
}

/// What was baked, how, and how long it took.
fn print_report(a: &BakeArgs, r: &tessera_bake::BakeReport, high_has_maps: bool, start: Instant) {
    let ratio = r.miss_ratio();
    let mtex = (a.size as f64).powi(2) / 1e6;
    let secs = r.elapsed.as_secs_f64();
    println!("wrote {} ({1}x{1}, {2}-bit)", a.output.display(), a.size, a.bits);
    println!(
        "texels:    {} covered, {} missed ({:.2}%), {} overlapping",
        r.covered,
        r.missed,
        100.0 * ratio,
        r.overlapping
    );
    println!(
        "rays:      front {:.5}, back {:.5} (world units{}){}",
        r.front,
        r.back,
        match &r.reach {
            Some(m) => format!(
                "; auto: the high surface rises {:.5} above the low and dips {:.5} below it, +10%{}",
                m.measured_front,
                m.measured_back,
                if m.capped {
                    ", capped at 25% of the diagonal"
                } else {
                    ""
                }
            ),
            None => String::new(),
        },
        if high_has_maps {
            "; the high mesh's normal maps are applied"
        } else {
            ""
        }
    );
    println!(
        "tangents:  {}",
        if r.tangents_supplied {
            "the low file's own (TANGENT or generated on load), as the renderer uses them".to_string()
        } else {
            format!(
                "{} (generated)",
                match a.tangents {
                    TangentsArg::Mikktspace => "MikkTSpace",
                    TangentsArg::Lecture => "lecture",
                }
            )
        }
    );
    println!(
        "bake:      {:.0} ms on {} threads ({:.2} s per megatexel); total {:.0} ms",
        secs * 1e3,
        r.threads,
        secs / mtex,
        crate::ms_since(start)
    );
}

/// The bake figure's high mesh as a `.glb` (one plain material).
pub fn bumpy_torus_glb() -> Result<Vec<u8>, Failure> {
    let mut m = tessera::assets::bumpy_torus();
    m.submeshes.iter_mut().for_each(|s| s.material = Some(0));
    let material = serde_json::json!({"materials": [{
        "name": "stone",
        "pbrMetallicRoughness": {"baseColorFactor": [0.78, 0.74, 0.68, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.6}
    }]});
    tessera_bake::glb::write_glb(&m, &material, &[], "tessera generate-assets").map_err(bake_err)
}
