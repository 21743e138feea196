//! The committed SPIR-V in `shaders/spirv/` (what an engine building without the
//! `compile-shaders` feature embeds) is byte-identical to what `build.rs` compiles from
//! `shaders/`. `TESSERA_BLESS_SPIRV=1 cargo test --test gpu spirv` refreshes it after a shader change.
#![cfg(feature = "compile-shaders")]

use crate::common;

use std::collections::BTreeMap;

#[test]
fn committed_spirv_matches_the_compiled_shaders() {
    let dir = common::repo().join("shaders/spirv");
    let compiled: BTreeMap<&str, &[u8]> = tessera::shaders::SHADERS.iter().copied().collect();
    if std::env::var("TESSERA_BLESS_SPIRV").is_ok_and(|v| v == "1") {
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for (name, bytes) in &compiled {
            std::fs::write(dir.join(format!("{name}.spv")), bytes).unwrap();
        }
        println!("wrote {} variants to {}", compiled.len(), dir.display());
        return;
    }
    let mut committed = BTreeMap::new();
    for e in std::fs::read_dir(&dir).expect("shaders/spirv/ is committed") {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        committed.insert(name, std::fs::read(&p).unwrap());
    }
    let names: Vec<&str> = committed.keys().map(String::as_str).collect();
    let expected: Vec<&str> = compiled.keys().copied().collect();
    assert_eq!(
        names, expected,
        "shaders/spirv/ lists other variants than build.rs compiles; run TESSERA_BLESS_SPIRV=1 cargo test --test gpu spirv"
    );
    for (name, bytes) in &compiled {
        assert!(
            committed[*name] == *bytes,
            "shaders/spirv/{name}.spv differs from the compiled shader; run TESSERA_BLESS_SPIRV=1 cargo test --test gpu spirv"
        );
    }
    assert!(compiled.len() >= 38, "{} variants", compiled.len());
}
