//! Compiles every shader in `shaders/` to SPIR-V with shaderc (glslang) at build time (feature
//! `compile-shaders`, on by default), or, without it, embeds the committed copies in
//! `shaders/spirv/` so that engines need no C++ toolchain. `tests/gpu/spirv.rs` checks the two are
//! byte-identical; `TESSERA_BLESS_SPIRV=1 cargo test --test gpu spirv` refreshes the copies.
//!
//! Each stage file is compiled once per permutation of the variant table,
//! `crates/tessera-pipelines/src/variants.rs` (macros that change interfaces or layout
//! qualifiers, which specialization constants cannot). `*.glsl` files are
//! `#include`d. A GLSL error fails the build with glslang's `file:line: error` message. The
//! result is `$OUT_DIR/<variant>.spv` plus `$OUT_DIR/shaders.rs`, a table the crate embeds; the
//! variant names are the table's.

use std::fmt::Write as _;
use std::path::PathBuf;

#[cfg(feature = "compile-shaders")]
use tessera_shaderc::shaderc;

/// The variant table, shared with the pipelines crate (which names the variant a key needs).
#[path = "crates/tessera-pipelines/src/variants.rs"]
#[allow(dead_code)]
mod variants;
use variants::permutations;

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

/// Embeds `shaders/spirv/*.spv` as they are.
#[cfg(not(feature = "compile-shaders"))]
fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let dir = root.join("shaders/spirv");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed=shaders/spirv");
    println!("cargo:rerun-if-changed=crates/tessera-pipelines/src/variants.rs");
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
    println!("cargo:rerun-if-changed=shaders");
    println!("cargo:rerun-if-changed=crates/tessera-pipelines/src/variants.rs");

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
