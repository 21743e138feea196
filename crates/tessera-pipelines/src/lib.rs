//! Tessera's effects and Vulkan pipelines: tangent-space and object-space normal mapping, the
//! full Phong term, and tessellated displacement with hull (control) and domain (evaluation)
//! stages. It knows effects and shaders and nothing about files.
//!
//! * [`EffectSet`] → [`PipelineKey`]s → [`Pipelines`] (each key built once, shared).
//! * [`levels`]: the spec's clamping and rounding mirrored on the CPU, triangle counts, and the
//!   per-draw invocation bound that works around lavapipe's 65,536-invocation defect.
//! * [`gpu`]: the uniform and storage structs the shaders read.
//! * [`draw::record`]: records draws into a caller's command buffer.
//!
//! ```no_run
//! use std::sync::Arc;
//! use tessera_pipelines::{EffectSet, NormalMap, Pipelines, Shading, TargetDesc};
//! use tessera_vk::{vk, Context, ContextDesc};
//!
//! # fn shaders() -> &'static [(&'static str, &'static [u8])] { &[] }
//! let ctx = Arc::new(Context::new(&ContextDesc::from_env())?);
//! let mut pipelines = Pipelines::new(&ctx, shaders())?;
//! let shading = Shading { normal_map: NormalMap::Tangent, specular: true, ..Default::default() };
//! let effects = EffectSet { shading, ..Default::default() };
//! for key in effects.pipeline_keys(&TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT)) {
//!     let _pipeline = pipelines.get(&key)?;
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod conv;
pub mod describe;
pub mod draw;
mod effects;
mod error;
pub mod gpu;
pub mod layouts;
pub mod levels;
mod pipeline;
pub mod shader_names;
pub mod variants;
pub mod vertex;

pub use conv::{map_or_equal, map_reversed, map_stencil_format};
pub use describe::{describe, PipelineDesc};
pub use effects::{
    Alpha, EffectSet, Geometry, LevelMode, NormalMap, Parallax, ParallaxMethod, Pass, PbrExtensions, PipelineKey,
    Primitive, Shading, SpecularAa, TargetDesc, Tessellation, Wireframe,
};
pub use error::{Error, Result};
pub use layouts::{Layouts, PushConstants, TextureSlot, MATERIAL_TEXTURES, PUSH_CONSTANT_BYTES};
pub use levels::{Domain, Spacing};
pub use pipeline::{viewport, Pipelines};
pub use vertex::{
    pack_colors, pack_uvs1, pack_vertices, COLOR_LOCATION, COLOR_STRIDE, UV1_LOCATION, UV1_STRIDE, VERTEX_STRIDE,
};
