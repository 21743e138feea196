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
//! variant names are the table's. The embedding example's own shaders (`examples/embed/`) go
//! into a table of their own, `$OUT_DIR/example_shaders.rs`, which only the example includes.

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

/// Where a table's shaders come from and where it goes.
struct Table {
    /// GLSL folder, relative to the crate root (compiled with `compile-shaders`).
    #[cfg_attr(not(feature = "compile-shaders"), allow(dead_code))]
    glsl: &'static str,
    /// The committed SPIR-V of that folder (embedded without `compile-shaders`).
    #[cfg_attr(feature = "compile-shaders", allow(dead_code))]
    spirv: &'static str,
    /// `$OUT_DIR/<file>` and the Rust static it defines.
    file: &'static str,
    name: &'static str,
}

/// The library's shaders, and the embedding example's own.
const TABLES: [Table; 2] = [
    Table {
        glsl: "shaders",
        spirv: "shaders/spirv",
        file: "shaders.rs",
        name: "SHADERS",
    },
    Table {
        glsl: "examples/embed",
        spirv: "examples/embed/spirv",
        file: "example_shaders.rs",
        name: "EXAMPLE_SHADERS",
    },
];

fn table_header(name: &str) -> String {
    format!("/// Every compiled shader variant: `(name, SPIR-V bytes)`.\npub static {name}: &[(&str, &[u8])] = &[\n")
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed=crates/tessera-pipelines/src/variants.rs");
    for t in &TABLES {
        let table = build_table(&root, &out, t);
        std::fs::write(out.join(t.file), table).expect("write shader table");
    }
}

/// Embeds the committed `*.spv` of `t` as they are.
#[cfg(not(feature = "compile-shaders"))]
fn build_table(root: &std::path::Path, _out: &std::path::Path, t: &Table) -> String {
    let dir = root.join(t.spirv);
    println!("cargo:rerun-if-changed={}", t.spirv);
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{} exists (committed SPIR-V): {e}", t.spirv))
        .map(|e| {
            e.expect("readable SPIR-V folder")
                .file_name()
                .to_string_lossy()
                .to_string()
        })
        .filter(|n| n.ends_with(".spv"))
        .collect();
    names.sort();
    // The names are the variant table's (see tests/gpu/spirv.rs, which compares the two builds).
    let _ = permutations;
    let mut table = table_header(t.name);
    for n in &names {
        table_entry(
            &mut table,
            n.trim_end_matches(".spv"),
            &dir.join(n).display().to_string(),
        );
    }
    table.push_str("];\n");
    table
}

/// Compiles every stage file of `t` once per permutation; a GLSL error fails the build.
#[cfg(feature = "compile-shaders")]
fn build_table(root: &std::path::Path, out: &std::path::Path, t: &Table) -> String {
    let dir = root.join(t.glsl);
    println!("cargo:rerun-if-changed={}", t.glsl);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{} exists: {e}", t.glsl))
        .map(|e| e.expect("readable shader folder").path())
        .collect();
    files.sort();
    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut table = table_header(t.name);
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
            let display = format!("{}/{name}", t.glsl);
            match compile(&compiler, &dir, t.glsl, (&src, k, &display), &macros) {
                Ok(bytes) => {
                    let spv = out.join(format!("{variant}.spv"));
                    std::fs::write(&spv, bytes).expect("write SPIR-V");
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
    table
}

/// One permutation of one stage file, `#include`s resolved in its folder.
#[cfg(feature = "compile-shaders")]
fn compile(
    compiler: &shaderc::Compiler,
    dir: &std::path::Path,
    shown_dir: &'static str,
    (src, kind, display): (&str, shaderc::ShaderKind, &str),
    macros: &[(&str, &str)],
) -> Result<Vec<u8>, String> {
    let mut opts = shaderc::CompileOptions::new().expect("shaderc options");
    // Compute stages target Vulkan 1.2 (SPIR-V 1.5): for 1.3, glslang writes the workgroup size
    // as LocalSizeId, which needs the maintenance4 feature that an engine may not enable.
    let env = match kind {
        shaderc::ShaderKind::Compute => shaderc::EnvVersion::Vulkan1_2,
        _ => shaderc::EnvVersion::Vulkan1_3,
    };
    opts.set_target_env(shaderc::TargetEnv::Vulkan, env as u32);
    opts.set_optimization_level(shaderc::OptimizationLevel::Performance);
    opts.set_warnings_as_errors();
    for (m, v) in macros {
        opts.add_macro_definition(m, Some(v));
    }
    let include_dir = dir.to_path_buf();
    opts.set_include_callback(move |requested, _ty, _from, _depth| {
        let p = include_dir.join(requested);
        std::fs::read_to_string(&p)
            .map(|content| shaderc::ResolvedInclude {
                resolved_name: format!("{shown_dir}/{requested}"),
                content,
            })
            .map_err(|e| format!("cannot include {}: {e}", p.display()))
    });
    compiler
        .compile_into_spirv(src, kind, display, "main", Some(&opts))
        .map(|art| art.as_binary_u8().to_vec())
        .map_err(|e| e.to_string())
}
