//! Debian 12's `libshaderc_combined.a` does not contain glslang or SPIRV-Tools, and the dynamic
//! `libshaderc.so` fails to link under rust-lld with undefined glslang symbols. So shaderc-sys links
//! the combined archive (feature `prefer-static-linking`) and this script adds the archives it left out.
//! These directives reach every binary that depends on this crate, including the top-level build.rs.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if target_os != "linux" {
        return;
    }
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_else(|_| "x86_64".into());
    let dir = std::env::var("SHADERC_LIB_DIR").unwrap_or_else(|_| format!("/usr/lib/{arch}-linux-gnu"));
    println!("cargo:rustc-link-search=native={dir}");
    // Order matters for static archives: dependants before their dependencies.
    for lib in [
        "glslang",
        "MachineIndependent",
        "GenericCodeGen",
        "OSDependent",
        "OGLCompiler",
        "SPIRV",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
    ] {
        println!("cargo:rustc-link-lib=static={lib}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}
