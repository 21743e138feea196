//! The committed SPIR-V in `shaders/spirv/` (what an engine building without the
//! `compile-shaders` feature embeds) is byte-identical to what `build.rs` compiles from
//! `shaders/`, and likewise the embedding example's (`examples/embed/spirv/`).
//! `TESSERA_BLESS_SPIRV=1 cargo test --test gpu spirv` refreshes them after a shader change.
#![cfg(feature = "compile-shaders")]

use crate::common;

use std::collections::BTreeMap;

mod example {
    include!(concat!(env!("OUT_DIR"), "/example_shaders.rs"));
}

/// Compares (or with `TESSERA_BLESS_SPIRV=1` rewrites) one committed folder with its table.
fn check(rel: &str, table: &[(&'static str, &'static [u8])]) -> usize {
    let dir = common::repo().join(rel);
    let compiled: BTreeMap<&str, &[u8]> = table.iter().copied().collect();
    if std::env::var("TESSERA_BLESS_SPIRV").is_ok_and(|v| v == "1") {
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for (name, bytes) in &compiled {
            std::fs::write(dir.join(format!("{name}.spv")), bytes).unwrap();
        }
        println!("wrote {} variants to {}", compiled.len(), dir.display());
        return compiled.len();
    }
    let mut committed = BTreeMap::new();
    for e in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{rel} is committed: {e}")) {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        committed.insert(name, std::fs::read(&p).unwrap());
    }
    let names: Vec<&str> = committed.keys().map(String::as_str).collect();
    let expected: Vec<&str> = compiled.keys().copied().collect();
    assert_eq!(
        names, expected,
        "{rel} lists other variants than build.rs compiles; run TESSERA_BLESS_SPIRV=1 cargo test --test gpu spirv"
    );
    for (name, bytes) in &compiled {
        assert!(
            committed[*name] == *bytes,
            "{rel}/{name}.spv differs from the compiled shader; run TESSERA_BLESS_SPIRV=1 cargo test --test gpu spirv"
        );
    }
    compiled.len()
}

#[test]
fn committed_spirv_matches_the_compiled_shaders() {
    let library = check("shaders/spirv", tessera::shaders::SHADERS);
    assert!(library >= 38, "{library} variants");
    assert_eq!(check("examples/embed/spirv", example::EXAMPLE_SHADERS), 2);
    assert!(
        tessera::shaders::SHADERS
            .iter()
            .all(|(n, _)| !n.starts_with("engine_box")),
        "the example's shaders are not the library's"
    );
}
