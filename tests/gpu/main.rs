//! The library's tests, one module per area, in one binary (one link of the renderer instead of
//! one per file). Most render through [`common::Gpu`] under the validation layer.

#[path = "../common/mod.rs"]
mod common;

mod brdf;
mod camera;
mod crack_sweep;
mod debug_views;
mod docs;
mod driver_pin;
mod embed;
mod environment;
mod fuzz;
mod gltf_alpha_coverage;
mod gltf_equivalence;
mod gltf_extensions;
mod gltf_uv_slots;
mod gltf_view;
mod golden;
mod hard_cases;
mod large_worlds;
mod lights;
mod mirror;
mod newcomer;
mod parallax;
mod pools;
mod render;
mod soak;
mod spirv;
mod subdivide;
mod tessellation;
mod truth;
mod watertight;
mod watertight_seams;
