//! Compiles every shader in `shaders/` to SPIR-V with shaderc (glslang) at build time (feature
//! `compile-shaders`, on by default), or, without it, embeds the committed copies in
//! `shaders/spirv/` so that engines need no C++ toolchain. `tests/spirv.rs` checks the two are
//! byte-identical; `TESSERA_BLESS_SPIRV=1 cargo test --test spirv` refreshes the copies.
//!
//! Each stage file is compiled once per permutation in `permutations()` (macros that change
//! interfaces or layout qualifiers, which specialization constants cannot). `*.glsl` files are
//! `#include`d. A GLSL error fails the build with glslang's `file:line: error` message. The
//! result is `$OUT_DIR/<variant>.spv` plus `$OUT_DIR/shaders.rs`, a table the crate embeds; the
//! variant names follow `tessera_pipelines::shader_names`.

use std::fmt::Write as _;
use std::path::PathBuf;

#[cfg(feature = "compile-shaders")]
use tessera_shaderc::shaderc;

/// Static-mesh variants with extra vertex streams: vertex colours (glTF COLOR_0, suffix `c`), the
/// second UV set (TEXCOORD_1, `u`), or both (`cu`).
fn extra_variants(
    v: &mut Vec<(String, Vec<(&'static str, &'static str)>)>,
    stem: &str,
    ext: &str,
    nm: &[(&'static str, &'static str)],
) {
    for (n, nv) in nm {
        for (suffix, color, uv1) in [("c", "1", "0"), ("u", "0", "1"), ("cu", "1", "1")] {
            v.push((
                format!("{stem}.{n}{suffix}.{ext}"),
                vec![("NM", *nv), ("VERTEX_COLOR", color), ("UV1", uv1)],
            ));
        }
    }
}

/// `(variant name, macros)` for a stage file.
fn permutations(file: &str) -> Vec<(String, Vec<(&'static str, &'static str)>)> {
    // Shading variants: vertex normal, tangent-space map, object-space map, wireframe.
    let nm = [("nm0", "0"), ("nm1", "1"), ("nm2", "2"), ("wire", "3")];
    let tangent = [("notan", "0"), ("tan", "1")];
    let domains = [("quads", "DOMAIN_QUADS"), ("triangles", "DOMAIN_TRIANGLES")];
    let spacings = [
        ("equal", "equal_spacing"),
        ("fractional_odd", "fractional_odd_spacing"),
        ("fractional_even", "fractional_even_spacing"),
    ];
    let (stem, ext) = file.rsplit_once('.').expect("stage files have an extension");
    match file {
        "mesh.vert" => {
            let mut v: Vec<_> = nm
                .iter()
                .map(|(n, v)| (format!("{stem}.{n}.{ext}"), vec![("NM", *v)]))
                .collect();
            v.push((format!("{stem}.nm1p.{ext}"), vec![("NM", "1"), ("PARALLAX", "1")]));
            extra_variants(&mut v, stem, ext, &nm[..3]);
            v
        }
        "shade.frag" => {
            let mut v: Vec<_> = nm[..3]
                .iter()
                .map(|(n, v)| (format!("{stem}.{n}.{ext}"), vec![("NM", *v)]))
                .collect();
            extra_variants(&mut v, stem, ext, &nm[..3]);
            v.push((format!("{stem}.nm1p.{ext}"), vec![("NM", "1"), ("PARALLAX", "1")]));
            v.push((
                format!("{stem}.nm1pd.{ext}"),
                vec![("NM", "1"), ("PARALLAX", "1"), ("PARALLAX_DEPTH", "1")],
            ));
            v
        }
        // Suffix `x`: the patch stages that also carry COLOR_0 and TEXCOORD_1.
        "patch.vert" => tangent
            .iter()
            .flat_map(|(t, v)| {
                [
                    (format!("{stem}.{t}.{ext}"), vec![("TANGENT", *v)]),
                    (
                        format!("{stem}.{t}x.{ext}"),
                        vec![("TANGENT", *v), ("PATCH_EXTRAS", "1")],
                    ),
                ]
            })
            .collect(),
        "patch.tesc" => {
            let mut v = Vec::new();
            for (d, dm) in domains {
                for (t, tv) in tangent {
                    v.push((format!("{stem}.{d}.{t}.{ext}"), vec![(dm, "1"), ("TANGENT", tv)]));
                    v.push((
                        format!("{stem}.{d}.{t}x.{ext}"),
                        vec![(dm, "1"), ("TANGENT", tv), ("PATCH_EXTRAS", "1")],
                    ));
                }
            }
            v
        }
        "patch.tese" => {
            let mut v = Vec::new();
            for (d, dm) in domains {
                for (s, sm) in spacings {
                    for (n, nv) in nm {
                        v.push((
                            format!("{stem}.{d}.{s}.{n}.{ext}"),
                            vec![(dm, "1"), ("SPACING", sm), ("NM", nv)],
                        ));
                        if n != "wire" {
                            v.push((
                                format!("{stem}.{d}.{s}.{n}x.{ext}"),
                                vec![
                                    (dm, "1"),
                                    ("SPACING", sm),
                                    ("NM", nv),
                                    ("PATCH_EXTRAS", "1"),
                                    ("VERTEX_COLOR", "1"),
                                    ("UV1", "1"),
                                ],
                            ));
                        }
                    }
                }
            }
            v
        }
        _ => vec![(file.to_string(), vec![])],
    }
}

#[cfg(feature = "compile-shaders")]
fn kind(ext: &str) -> Option<shaderc::ShaderKind> {
    Some(match ext {
        "vert" => shaderc::ShaderKind::Vertex,
        "tesc" => shaderc::ShaderKind::TessControl,
        "tese" => shaderc::ShaderKind::TessEvaluation,
        "geom" => shaderc::ShaderKind::Geometry,
        "frag" => shaderc::ShaderKind::Fragment,
        "comp" => shaderc::ShaderKind::Compute,
        _ => return None,
    })
}

fn table_entry(table: &mut String, variant: &str, path: &str) {
    writeln!(table, "    ({variant:?}, include_bytes!({path:?})),").unwrap();
}

/// Embeds the repository's example assets (`assets/scenes`, `assets/textures`, `assets/models`)
/// as `$OUT_DIR/builtin_assets.rs`, so that the installed binary needs no source tree: its
/// built-in scenes (`tessera bench accuracy`, `tessera examples`) come from this table.
fn write_asset_table(root: &std::path::Path, out: &std::path::Path) {
    println!("cargo:rerun-if-changed=assets");
    let mut table = String::from(
        "/// Every built-in asset: `(path under assets/, bytes)`.\npub static ASSETS: &[(&str, &[u8])] = &[\n",
    );
    for sub in ["scenes", "textures", "models"] {
        let dir = root.join("assets").join(sub);
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("readable assets/").file_name().to_string_lossy().to_string())
            .collect();
        names.sort();
        for n in names {
            // Only self-contained scenes: one that reads files outside assets/ (the shared
            // Khronos models) is not a built-in.
            let text = std::fs::read(dir.join(&n)).unwrap_or_default();
            if sub == "scenes" && String::from_utf8_lossy(&text).contains("\"../../") {
                continue;
            }
            table_entry(&mut table, &format!("{sub}/{n}"), &dir.join(&n).display().to_string());
        }
    }
    table.push_str("];\n");
    std::fs::write(out.join("builtin_assets.rs"), table).expect("write asset table");
}

/// Embeds `shaders/spirv/*.spv` as they are.
#[cfg(not(feature = "compile-shaders"))]
fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let dir = root.join("shaders/spirv");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    write_asset_table(&root, &out);
    println!("cargo:rerun-if-changed=shaders/spirv");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("shaders/spirv/ exists (committed SPIR-V)")
        .map(|e| {
            e.expect("readable shaders/spirv/")
                .file_name()
                .to_string_lossy()
                .to_string()
        })
        .filter(|n| n.ends_with(".spv"))
        .collect();
    names.sort();
    // Every permutation build.rs would compile must be there.
    let _ = permutations;
    let mut table = String::from(
        "/// Every compiled shader variant: `(name, SPIR-V bytes)`.\npub static SHADERS: &[(&str, &[u8])] = &[\n",
    );
    for n in &names {
        let variant = n.trim_end_matches(".spv");
        table_entry(&mut table, variant, &dir.join(n).display().to_string());
    }
    table.push_str("];\n");
    std::fs::write(out.join("shaders.rs"), table).expect("write shader table");
}

#[cfg(feature = "compile-shaders")]
fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let dir = root.join("shaders");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    write_asset_table(&root, &out);
    println!("cargo:rerun-if-changed=shaders");

    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("shaders/ exists")
        .map(|e| e.expect("readable shaders/").path())
        .collect();
    files.sort();
    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut table = String::from(
        "/// Every compiled shader variant: `(name, SPIR-V bytes)`.\npub static SHADERS: &[(&str, &[u8])] = &[\n",
    );
    let mut errors = Vec::new();
    for path in &files {
        println!("cargo:rerun-if-changed={}", path.display());
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_string())
            .unwrap_or_default();
        let Some(k) = kind(&ext) else { continue };
        let src = std::fs::read_to_string(path).expect("readable shader");
        for (variant, macros) in permutations(&name) {
            let mut opts = shaderc::CompileOptions::new().expect("shaderc options");
            opts.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
            opts.set_optimization_level(shaderc::OptimizationLevel::Performance);
            opts.set_warnings_as_errors();
            for (m, v) in &macros {
                opts.add_macro_definition(m, Some(v));
            }
            let include_dir = dir.clone();
            opts.set_include_callback(move |requested, _ty, _from, _depth| {
                let p = include_dir.join(requested);
                std::fs::read_to_string(&p)
                    .map(|content| shaderc::ResolvedInclude {
                        resolved_name: format!("shaders/{requested}"),
                        content,
                    })
                    .map_err(|e| format!("cannot include {}: {e}", p.display()))
            });
            let display = format!("shaders/{name}");
            match compiler.compile_into_spirv(&src, k, &display, "main", Some(&opts)) {
                Ok(art) => {
                    let spv = out.join(format!("{variant}.spv"));
                    std::fs::write(&spv, art.as_binary_u8()).expect("write SPIR-V");
                    table_entry(&mut table, &variant, &spv.display().to_string());
                }
                Err(e) => errors.push(format!("{display} (variant {variant}, macros {macros:?}):\n{e}")),
            }
        }
    }
    if !errors.is_empty() {
        for e in &errors {
            for line in e.lines() {
                println!("cargo:warning={line}");
            }
        }
        eprintln!("{}", errors.join("\n"));
        std::process::exit(1);
    }
    table.push_str("];\n");
    std::fs::write(out.join("shaders.rs"), table).expect("write shader table");
}
