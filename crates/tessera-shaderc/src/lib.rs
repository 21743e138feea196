//! A one-job crate: it re-exports [`shaderc`] and, in its build script, emits the link directives that
//! make Debian 12's static glslang/SPIRV-Tools archives link. Tessera's top-level `build.rs` takes it
//! as a build-dependency so that shaders are compiled at build time and never at run time.
//!
//! ```no_run
//! let compiler = tessera_shaderc::shaderc::Compiler::new().unwrap();
//! let art = compiler
//!     .compile_into_spirv("#version 450\nvoid main(){}", tessera_shaderc::shaderc::ShaderKind::Vertex, "a.vert", "main", None)
//!     .unwrap();
//! assert!(!art.as_binary().is_empty());
//! ```
#![forbid(unsafe_code)]

pub use shaderc;
