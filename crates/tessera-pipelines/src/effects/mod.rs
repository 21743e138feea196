//! What a material on an object asks the GPU to simulate, and the pipelines that follows from.
//!
//! An [`EffectSet`] holds only what is switched on. A material without a normal map has
//! `normal_map = None` and gets a shader variant without the texture fetch, the tangent-space
//! varyings or the tangent attribute; an object without tessellation gets no hull or domain
//! stage. Each distinct [`PipelineKey`] is built once and shared by every object that needs it.
//!
//! An effect set and a pipeline key are made of the same two parts, [`Shading`] (how a surface
//! is shaded: the fragment stage's variant) and [`Geometry`] (how its triangles are made), so an
//! effect is one field in one of them: [`EffectSet::pipeline_keys`] carries both whole into the
//! shaded pass, and a wireframe pass takes the geometry with `Shading::default()`.

mod key;
mod parts;

pub use key::{Pass, PipelineKey, TargetDesc};
pub use parts::{
    Alpha, LevelMode, NormalMap, Parallax, ParallaxMethod, PbrExtensions, Primitive, SpecularAa, Tessellation,
    Wireframe,
};

/// How a surface is shaded: what the fragment stage reads and computes. All off (the default)
/// is what a wireframe pass draws with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Shading {
    pub normal_map: NormalMap,
    pub albedo_texture: bool,
    /// An emissive texture (glTF `emissiveTexture`) times the emissive factor.
    pub emissive_texture: bool,
    /// Base colour times the mesh's `COLOR_0` (static meshes without parallax).
    pub vertex_color: bool,
    /// Per-texture UV sets and transforms (glTF `texCoord`, `KHR_texture_transform`): each
    /// texture slot reads its own set through its own 2×3 matrix from the material block.
    pub uv_transform: bool,
    /// The mesh's second UV set (`TEXCOORD_1`) is read (static meshes without parallax).
    pub uv1: bool,
    pub alpha: Alpha,
    /// The glTF metallic-roughness BRDF instead of the lecture's Phong term.
    pub pbr: bool,
    pub metal_rough_texture: bool,
    pub occlusion_texture: bool,
    /// glTF shading extensions (with `pbr` only).
    pub pbr_ext: PbrExtensions,
    /// Image-based lighting (`[render] environment`): lit PBR parts without parallax read the
    /// prefiltered cube, the irradiance and the BRDF table (set 3) instead of `ambient`.
    pub environment: bool,
    /// Specular anti-aliasing (Toksvig only where a normal map is read).
    pub specular_aa: SpecularAa,
    pub specular: bool,
    /// Only with `normal_map = Tangent` and no tessellation.
    pub parallax: Option<Parallax>,
}

/// How an object's triangles (or lines, or points) are made; every pass of the object shares it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Geometry {
    /// Triangles, or a glTF file's points or lines (drawn unlit: base colour × COLOR_0).
    pub primitive: Primitive,
    pub tessellation: Option<Tessellation>,
    /// Compute subdivision (`tessera-subdivide`) instead of a mesh: the leaves of a tree of this
    /// depth, drawn by `cbt.vert` (no vertex buffers). Never with tessellation, parallax or
    /// wireframes.
    pub subdivision: Option<u8>,
    pub double_sided: bool,
}

/// The effects one object needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct EffectSet {
    pub shading: Shading,
    pub geometry: Geometry,
    pub wireframe: Wireframe,
    /// A debug view replaces shading (`[render] debug_view`); which one is a uniform.
    pub debug_view: bool,
}

/// Pushes `name` where `on`.
fn flag(v: &mut Vec<String>, on: bool, name: &str) {
    if on {
        v.push(name.into());
    }
}

impl EffectSet {
    /// Short names of what is on, for `--stats` and logs.
    pub fn names(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.wireframe != Wireframe::Only {
            self.shading.names(self.geometry.primitive, &mut v);
        }
        if let Some(t) = self.geometry.tessellation {
            let mode = if t.adaptive() { "adaptive" } else { "fixed" };
            v.push(format!("tessellation_{}_{}_{mode}", t.domain.name(), t.spacing.name()));
            if t.displace {
                v.push("displacement".into());
            }
        }
        flag(&mut v, self.geometry.subdivision.is_some(), "subdivision_cbt");
        flag(&mut v, self.debug_view, "debug_view");
        match self.wireframe {
            Wireframe::Off => {}
            Wireframe::Only => v.push("wireframe".into()),
            Wireframe::Overlay => v.push("wireframe_overlay".into()),
        }
        v
    }

    /// The pipelines drawing this object into `target` needs, in drawing order.
    pub fn pipeline_keys(&self, target: &TargetDesc) -> Vec<PipelineKey> {
        let shaded = PipelineKey {
            pass: if self.debug_view { Pass::Debug } else { Pass::Shaded },
            shading: self.shading,
            geometry: self.geometry,
            target: *target,
        };
        let wire = |pass| PipelineKey {
            pass,
            shading: Shading::default(),
            ..shaded
        };
        match self.wireframe {
            Wireframe::Off => vec![shaded],
            Wireframe::Only => vec![wire(Pass::Wire)],
            Wireframe::Overlay => vec![shaded, wire(Pass::WireOverlay)],
        }
    }
}

impl Shading {
    /// The shading effects' part of [`EffectSet::names`], in their fixed order.
    fn names(&self, primitive: Primitive, v: &mut Vec<String>) {
        v.push(if self.pbr { "pbr" } else { "phong" }.to_string());
        flag(v, self.albedo_texture, "albedo_texture");
        flag(v, self.emissive_texture, "emissive_texture");
        flag(v, self.vertex_color, "vertex_color");
        flag(v, self.uv_transform, "texture_transform");
        flag(v, self.uv1, "texcoord_1");
        flag(v, self.alpha == Alpha::Mask, "alpha_mask");
        flag(v, self.alpha == Alpha::Blend, "alpha_blend");
        flag(v, self.metal_rough_texture, "metallic_roughness_texture");
        flag(v, self.occlusion_texture, "occlusion_texture");
        v.extend(self.pbr_ext.names().into_iter().map(String::from));
        flag(v, self.environment, "environment");
        if self.specular_aa != SpecularAa::None {
            v.push(format!("specular_aa_{}", self.specular_aa.name()));
        }
        flag(v, primitive == Primitive::Lines, "lines");
        flag(v, primitive == Primitive::Points, "points");
        flag(v, self.normal_map == NormalMap::Tangent, "normal_map_tangent");
        flag(v, self.normal_map == NormalMap::Object, "normal_map_object");
        flag(v, self.specular, "specular");
        if let Some(p) = self.parallax {
            v.push(format!("parallax_{}", p.method.name()));
            flag(v, p.shadows, "parallax_shadows");
            flag(v, p.depth, "parallax_depth");
        }
    }
}

#[cfg(test)]
mod tests;
