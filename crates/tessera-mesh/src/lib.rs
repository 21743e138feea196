//! Meshes and tangent frames. Pure CPU, no Vulkan.
//!
//! * [`Mesh`]: positions, normals, UVs, tangents (`w = ±1` handedness, glTF's TANGENT), `u32`
//!   indices and submeshes with material slots, as triangles or as tessellation patches.
//! * [`generate`]: a grid (as triangles, quad patches or triangle patches), cube, UV sphere,
//!   torus and cylinder, all with analytic normals and tangents.
//! * [`tangents`]: the lecture's ΔU/ΔV-inverse method and MikkTSpace, with vertex splitting
//!   where UVs are mirrored and finite frames for every input.
//! * [`gltf`](mod@gltf): glTF 2.0 import (`.gltf`, `.glb`; embedded, data-URI and external buffers).
//! * [`watertight`]: dominant edges and corners, the per-patch data that keeps displacement
//!   watertight across hard edges and UV seams.
//!
//! Conventions (`CONVENTIONS.md`): glTF UVs (v grows downward), `T = ∂P/∂u`, the shading
//! bitangent points to the top of the image, `B = −∂P/∂v = w · cross(N, T)`.
//!
//! ```no_run
//! use tessera_mesh::{generate, tangents::{self, Method}};
//!
//! let mut mesh = generate::uv_sphere(1.0, 32, 16);
//! let report = tangents::generate(&mut mesh, Method::Lecture);
//! assert_eq!(report.fallback_frames, 0);
//! # let _ = report;
//! ```
#![forbid(unsafe_code)]

mod error;
pub mod generate;
pub mod gltf;
pub mod tangents;
pub mod watertight;
pub mod watertight_gpu;

use glam::{Vec2, Vec3, Vec4};

pub use error::{Error, Result};

/// The largest position coordinate accepted (metres): beyond it, f32 positions lose all
/// precision and transforms overflow. Scenes and imported models share it.
pub const MAX_COORDINATE: f32 = 1e12;

/// How `indices` are to be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Topology {
    /// Three indices per triangle, counter-clockwise from the front.
    #[default]
    Triangles,
    /// Four indices per patch: control points at patch `(u, v)` = (0,0), (1,0), (1,1), (0,1),
    /// counter-clockwise from the front.
    QuadPatches,
    /// Three indices per patch, counter-clockwise from the front.
    TrianglePatches,
    /// Two indices per line segment (glTF LINES; LINE_STRIP and LINE_LOOP expanded).
    Lines,
    /// One index per point (glTF POINTS).
    Points,
}

impl Topology {
    pub fn vertices_per_primitive(self) -> usize {
        match self {
            Topology::Triangles | Topology::TrianglePatches => 3,
            Topology::QuadPatches => 4,
            Topology::Lines => 2,
            Topology::Points => 1,
        }
    }

    /// Whether primitives have faces (winding, normals, tangents).
    pub fn has_faces(self) -> bool {
        !matches!(self, Topology::Lines | Topology::Points)
    }
}

/// A contiguous index range drawn with one material.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Submesh {
    pub first_index: u32,
    pub index_count: u32,
    /// Index into the importer's material list; `None` for procedural meshes.
    pub material: Option<usize>,
}

/// An indexed mesh. All attribute vectors have one entry per vertex, except `tangents`, which
/// is empty until generated or imported.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    /// A second UV set (glTF `TEXCOORD_1`), empty unless a material's texture reads it.
    pub uvs1: Vec<Vec2>,
    /// xyz = T, w = ±1 handedness with `B = w · cross(N, T)`.
    pub tangents: Vec<Vec4>,
    /// Linear RGBA vertex colours (glTF `COLOR_0`), empty when the mesh has none.
    pub colors: Vec<Vec4>,
    pub indices: Vec<u32>,
    pub topology: Topology,
    pub submeshes: Vec<Submesh>,
}

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Triangles (or patches) in the index buffer.
    pub fn primitive_count(&self) -> usize {
        self.indices.len() / self.topology.vertices_per_primitive()
    }

    /// Checks that the attribute vectors agree and every index is in range.
    pub fn validate(&self) -> Result<()> {
        let n = self.positions.len();
        let bad = |what: &str, len: usize| Error::Invalid(format!("{what} has {len} entries for {n} vertices"));
        if self.normals.len() != n {
            return Err(bad("normals", self.normals.len()));
        }
        if self.uvs.len() != n {
            return Err(bad("uvs", self.uvs.len()));
        }
        if !self.uvs1.is_empty() && self.uvs1.len() != n {
            return Err(bad("uvs1", self.uvs1.len()));
        }
        if !self.tangents.is_empty() && self.tangents.len() != n {
            return Err(bad("tangents", self.tangents.len()));
        }
        if !self.colors.is_empty() && self.colors.len() != n {
            return Err(bad("colors", self.colors.len()));
        }
        if self.indices.len() % self.topology.vertices_per_primitive() != 0 {
            return Err(Error::Invalid(format!(
                "{} indices is not a whole number of {:?}",
                self.indices.len(),
                self.topology
            )));
        }
        if let Some((i, &v)) = self.indices.iter().enumerate().find(|(_, &v)| v as usize >= n) {
            return Err(Error::Invalid(format!("index {i} is {v}, but there are {n} vertices")));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::Invalid(format!("position {i} is not finite")));
        }
        if let Some(i) = self
            .positions
            .iter()
            .position(|p| p.abs().max_element() > gltf::MAX_COORDINATE)
        {
            return Err(Error::Invalid(format!(
                "position {i} lies beyond ±{:e} m; rescale the mesh",
                gltf::MAX_COORDINATE
            )));
        }
        Ok(())
    }

    /// Applies an affine transform: positions by `m`, normals by its inverse transpose, tangent
    /// directions by `m`, and handedness flipped when `m` mirrors (negative determinant), as glTF
    /// requires.
    pub fn transform(&mut self, m: glam::Mat4) {
        let m3 = glam::Mat3::from_mat4(m);
        let det = m3.determinant();
        let nm = if det.abs() > f32::MIN_POSITIVE {
            m3.inverse().transpose()
        } else {
            m3
        };
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        for n in &mut self.normals {
            *n = (nm * *n).normalize_or(*n);
        }
        let flip = if det < 0.0 { -1.0 } else { 1.0 };
        for t in &mut self.tangents {
            let d = (m3 * t.truncate()).normalize_or(t.truncate());
            *t = d.extend(t.w * flip);
        }
        if !self.topology.has_faces() {
            // Lines and points have no winding to keep.
        } else if det < 0.0 && self.topology != Topology::QuadPatches {
            // A mirror reverses winding; swap two corners to keep front faces counter-clockwise.
            for tri in self.indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        } else if det < 0.0 {
            for q in self.indices.chunks_exact_mut(4) {
                q.swap(1, 3);
            }
        }
    }

    /// Axis-aligned bounds `(min, max)`; `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
        )
    }

    /// World length per unit of UV, `sqrt(Σ area / Σ uv-area)` over non-degenerate triangles:
    /// what one texture repeat spans on the surface. `None` without UV area.
    pub fn world_per_uv(&self) -> Option<f32> {
        let (mut a, mut uv) = (0.0f64, 0.0f64);
        for t in self.triangles() {
            let [p0, p1, p2] = t.map(|i| self.positions[i as usize]);
            let [t0, t1, t2] = t.map(|i| self.uvs[i as usize]);
            a += (p1 - p0).cross(p2 - p0).length() as f64 * 0.5;
            uv += ((t1 - t0).perp_dot(t2 - t0)).abs() as f64 * 0.5;
        }
        (uv > 1e-12).then(|| (a / uv).sqrt() as f32)
    }

    /// The triangles of the index buffer; quad patches are split along their 0–2 diagonal.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        match self.topology {
            Topology::Triangles | Topology::TrianglePatches => {
                self.indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
            }
            Topology::QuadPatches => self
                .indices
                .chunks_exact(4)
                .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
                .collect(),
            Topology::Lines | Topology::Points => Vec::new(),
        }
    }
}
