//! Embeds the repository's example assets (`assets/scenes`, `assets/textures`, `assets/models`)
//! as `$OUT_DIR/builtin_assets.rs`, so that the installed binary needs no source tree: its
//! built-in scenes (`tessera bench accuracy`, `tessera examples`) come from this table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let assets = manifest.join("../../assets");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed={}", assets.display());
    let mut table = String::from(
        "/// Every built-in asset: `(path under assets/, bytes)`.\npub static ASSETS: &[(&str, &[u8])] = &[\n",
    );
    for sub in ["scenes", "textures", "models"] {
        for (name, path) in self_contained(&assets.join(sub), sub == "scenes") {
            writeln!(
                table,
                "    ({:?}, include_bytes!({:?})),",
                format!("{sub}/{name}"),
                path.display().to_string()
            )
            .unwrap();
        }
    }
    table.push_str("];\n");
    std::fs::write(out.join("builtin_assets.rs"), table).expect("write asset table");
}

/// The files of `dir`, sorted; for scenes only self-contained ones (a scene that reads files
/// outside `assets/`, such as the shared Khronos models, is not a built-in).
fn self_contained(dir: &Path, scenes: bool) -> Vec<(String, PathBuf)> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("readable assets/").file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    names
        .into_iter()
        .filter(|n| {
            !scenes || !String::from_utf8_lossy(&std::fs::read(dir.join(n)).unwrap_or_default()).contains("\"../../")
        })
        .map(|n| {
            let p = dir.join(&n);
            (n, p)
        })
        .collect()
}
