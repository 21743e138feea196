//! Pre-computed normals, the lecture's central idea: simplify a high-resolution mesh and bake
//! its normals into a normal map in the low mesh's UV layout. Pure CPU, no Vulkan.
//!
//! * [`simplify()`]: meshoptimizer's attribute-aware simplifier, per submesh, with UV and
//!   normal weights so that UV seams, borders and creases survive.
//! * [`hausdorff()`]: the two-sided Hausdorff distance between two meshes, sampled on
//!   vertices and area-uniform surface points as Metro/MeshLab do.
//! * [`bake()`]: for each texel the low mesh covers, rays along the interpolated low normal
//!   (front and back, by default as far as [`measure_reach`] finds the high surface from the
//!   low, or from a cage) hit the high mesh through its own BVH; the high
//!   shading normal (perturbed by the high mesh's own normal map, if any) is expressed in the
//!   low mesh's tangent frame, exactly the frame the renderer shades with. Misses keep
//!   (0, 0, 1); [`dilate`] pads the islands; ambient occlusion comes from the same BVH.
//! * [`glb`]: writes a simplified mesh as a self-contained `.glb` with the source's materials.
//!
//! ```no_run
//! use tessera_bake::{bake, simplify, BakeDesc, HighMesh, SimplifyDesc, Target};
//! let high = tessera_mesh::gltf::load("high.glb".as_ref(), Default::default())?;
//! let low = simplify(&high.mesh, &SimplifyDesc { target: Target::Ratio(0.1), ..Default::default() })?;
//! let high = HighMesh::new(high.mesh, Vec::new())?;
//! let baked = bake(&high, &low.mesh, &BakeDesc::default(), &|_| {})?;
//! println!("{} of {} texels missed", baked.report.missed, baked.report.covered);
//! # Ok::<(), tessera_bake::Error>(())
//! ```
#![forbid(unsafe_code)]

mod bake;
mod bvh;
pub mod dilate;
mod error;
pub mod glb;
mod hausdorff;
pub mod raster;
pub mod rays;
mod reach;
mod simplify;
mod topology;

pub use bake::{
    bake, encode_missed, encode_normals, encode_occlusion, BakeDesc, BakeReport, Baked, HighMesh, NormalTexture, Rays,
    DEFAULT_RELATIVE_DISTANCE, MAX_SIZE,
};
pub use error::{Error, Result};
pub use hausdorff::{hausdorff, Directed, Hausdorff};
pub use reach::{measure_reach, Reach, MAX_RELATIVE_REACH, MIN_RELATIVE_REACH, REACH_MARGIN};
pub use simplify::{simplify, Simplified, SimplifyDesc, Target};
pub use topology::{non_manifold_edges, to_parry, NonManifold};
