//! What a material on an object asks the GPU to simulate, and the pipelines that follows from.
//!
//! An [`EffectSet`] holds only what is switched on. A material without a normal map has
//! `normal_map = None` and gets a shader variant without the texture fetch, the tangent-space
//! varyings or the tangent attribute; an object without tessellation gets no hull or domain
//! stage. Each distinct [`PipelineKey`] is built once and shared by every object that needs it.

use tessera_vk::vk;

use crate::levels::{Domain, Spacing};

/// Where the shading normal comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NormalMap {
    /// The interpolated vertex normal.
    #[default]
    None,
    /// A tangent-space map: light and view are rotated into the per-vertex tangent space in the
    /// geometry stage (the lecture's choice).
    Tangent,
    /// An object-space map: the fetched normal is rotated to world space by the normal matrix.
    Object,
}

impl NormalMap {
    pub fn index(self) -> u32 {
        match self {
            NormalMap::None => 0,
            NormalMap::Tangent => 1,
            NormalMap::Object => 2,
        }
    }
}

/// Per-pixel ray marching in the height map (parallax mapping), the competitor to tessellated
/// displacement. Only static meshes with a tangent-space normal map use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParallaxMethod {
    /// One offset along the view vector, limited (no division by the view's z) and biased so
    /// the polygon sits at the top of the relief.
    Basic,
    /// March layers of depth until below the height field; take that layer.
    Steep,
    /// Steep, then interpolate linearly between the last two layers (parallax occlusion mapping).
    Occlusion,
    /// Steep, then a binary search between the last two layers.
    Relief,
}

impl ParallaxMethod {
    /// The specialization constant value (`PARALLAX_METHOD` in `shade.frag`).
    pub fn index(self) -> u32 {
        match self {
            ParallaxMethod::Basic => 1,
            ParallaxMethod::Steep => 2,
            ParallaxMethod::Occlusion => 3,
            ParallaxMethod::Relief => 4,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ParallaxMethod::Basic => "basic",
            ParallaxMethod::Steep => "steep",
            ParallaxMethod::Occlusion => "occlusion",
            ParallaxMethod::Relief => "relief",
        }
    }
}

/// Parallax mapping of one material.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Parallax {
    pub method: ParallaxMethod,
    /// Soft self-shadowing, marched towards each light.
    pub shadows: bool,
    /// Write the depth of the hit point (`gl_FragDepth`), so other geometry meets the bumps.
    pub depth: bool,
    /// Write the UV the march arrived at as the colour (for tests).
    pub debug_uv: bool,
    /// Sample the height map at the LOD of the pixel's own footprint, computed once before the
    /// march (the map then has mips); `false`: always mip 0.
    pub precomputed_lod: bool,
}

/// How the hull stage picks levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LevelMode {
    /// Inner and outer levels from the scene.
    Fixed,
    /// Each edge's level is its on-screen length divided by a target length in pixels.
    Adaptive,
}

/// Wireframe drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Wireframe {
    #[default]
    Off,
    /// Lines only.
    Only,
    /// Shaded, with lines drawn on top.
    Overlay,
}

/// Tessellation of an object's patches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Tessellation {
    pub domain: Domain,
    pub spacing: Spacing,
    pub mode: LevelMode,
    /// Whether the domain stage displaces by the height map.
    pub displace: bool,
}

/// How a material's alpha is used (glTF `alphaMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Alpha {
    #[default]
    Opaque,
    /// Fragments below the material's cutoff are discarded.
    Mask,
    /// Blended over what is behind, after every opaque object, back to front, without depth writes.
    Blend,
}

impl Alpha {
    /// The specialization constant value (`ALPHA_MODE` in `shade.frag`).
    pub fn index(self) -> u32 {
        match self {
            Alpha::Opaque => 0,
            Alpha::Mask => 1,
            Alpha::Blend => 2,
        }
    }
}

/// The glTF shading extensions a material uses; all off is the core metallic-roughness BRDF
/// (`KHR_materials_ior` and `KHR_materials_specular`'s factors are uniforms and need no
/// variant; only their textures do).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct PbrExtensions {
    /// `KHR_materials_unlit`: the base colour as it is.
    pub unlit: bool,
    /// `KHR_materials_clearcoat`'s layer, and which of its three textures it reads.
    pub clearcoat: bool,
    pub clearcoat_texture: bool,
    pub clearcoat_roughness_texture: bool,
    pub clearcoat_normal_texture: bool,
    /// `KHR_materials_specular`'s textures.
    pub specular_texture: bool,
    pub specular_color_texture: bool,
    /// The tangent-space variant was chosen for the clearcoat's normal map alone: the base
    /// surface reads no normal map (its normal is the frame's +z).
    pub no_base_normal_texture: bool,
}

impl PbrExtensions {
    /// The specialization constant (`PBR_EXT` in `shade.frag`): one bit per flag, in field order.
    pub fn bits(&self) -> u32 {
        [
            self.unlit,
            self.clearcoat,
            self.clearcoat_texture,
            self.clearcoat_roughness_texture,
            self.clearcoat_normal_texture,
            self.specular_texture,
            self.specular_color_texture,
            self.no_base_normal_texture,
        ]
        .iter()
        .enumerate()
        .map(|(i, &b)| (b as u32) << i)
        .sum()
    }

    /// Short names of what is on (`--stats`, pipeline labels).
    pub fn names(&self) -> Vec<&'static str> {
        [
            (self.unlit, "unlit"),
            (self.clearcoat, "clearcoat"),
            (self.clearcoat_texture, "clearcoat_texture"),
            (self.clearcoat_roughness_texture, "clearcoat_roughness_texture"),
            (self.clearcoat_normal_texture, "clearcoat_normal_texture"),
            (self.specular_texture, "specular_texture"),
            (self.specular_color_texture, "specular_color_texture"),
            (self.no_base_normal_texture, "no_base_normal_texture"),
        ]
        .into_iter()
        .filter_map(|(on, n)| on.then_some(n))
        .collect()
    }
}

/// Filtering the normal map's detail into the specular lobe against specular aliasing
/// (`specular_aa`): Toksvig's factor from the mips' averaged-normal length, screen-space
/// geometric widening from the normal's derivatives, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SpecularAa {
    #[default]
    None,
    Toksvig,
    Geometric,
    Both,
}

impl SpecularAa {
    /// The specialization constant (`SPECULAR_AA` in `shade.frag`): bit 0 Toksvig, bit 1 geometric.
    pub fn bits(self) -> u32 {
        match self {
            SpecularAa::None => 0,
            SpecularAa::Toksvig => 1,
            SpecularAa::Geometric => 2,
            SpecularAa::Both => 3,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SpecularAa::None => "none",
            SpecularAa::Toksvig => "toksvig",
            SpecularAa::Geometric => "geometric",
            SpecularAa::Both => "both",
        }
    }
}

/// What a draw's indices list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Primitive {
    #[default]
    Triangles,
    /// Line segments, one pixel wide (glTF LINES, LINE_STRIP and LINE_LOOP).
    Lines,
    /// Points, one pixel across (glTF POINTS).
    Points,
}

/// The effects one object needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct EffectSet {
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
    /// Triangles, or a glTF file's points or lines (drawn unlit: base colour × COLOR_0).
    pub primitive: Primitive,
    pub normal_map: NormalMap,
    pub tessellation: Option<Tessellation>,
    pub wireframe: Wireframe,
    pub specular: bool,
    pub double_sided: bool,
    /// Only with `normal_map = Tangent` and no tessellation.
    pub parallax: Option<Parallax>,
    /// A debug view replaces shading (`[render] debug_view`); which one is a uniform.
    pub debug_view: bool,
    /// Compute subdivision (`tessera-subdivide`) instead of a mesh: the leaves of a tree of this
    /// depth, drawn by `cbt.vert`. Never with tessellation, parallax or wireframes.
    pub subdivision: Option<u8>,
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
            self.shading_names(&mut v);
        }
        if let Some(t) = self.tessellation {
            let mode = match t.mode {
                LevelMode::Fixed => "fixed",
                LevelMode::Adaptive => "adaptive",
            };
            v.push(format!("tessellation_{}_{}_{mode}", t.domain.name(), t.spacing.name()));
            if t.displace {
                v.push("displacement".into());
            }
        }
        flag(&mut v, self.subdivision.is_some(), "subdivision_cbt");
        flag(&mut v, self.debug_view, "debug_view");
        match self.wireframe {
            Wireframe::Off => {}
            Wireframe::Only => v.push("wireframe".into()),
            Wireframe::Overlay => v.push("wireframe_overlay".into()),
        }
        v
    }

    /// The shading effects' part of [`EffectSet::names`], in their fixed order.
    fn shading_names(&self, v: &mut Vec<String>) {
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
        flag(v, self.primitive == Primitive::Lines, "lines");
        flag(v, self.primitive == Primitive::Points, "points");
        flag(v, self.normal_map == NormalMap::Tangent, "normal_map_tangent");
        flag(v, self.normal_map == NormalMap::Object, "normal_map_object");
        flag(v, self.specular, "specular");
        if let Some(p) = self.parallax {
            v.push(format!("parallax_{}", p.method.name()));
            flag(v, p.shadows, "parallax_shadows");
            flag(v, p.depth, "parallax_depth");
        }
    }

    /// The pipelines drawing this object into `target` needs, in drawing order.
    pub fn pipeline_keys(&self, target: &TargetDesc) -> Vec<PipelineKey> {
        let tess = self.tessellation.map(|t| TessKey {
            domain: t.domain,
            spacing: t.spacing,
            adaptive: t.mode == LevelMode::Adaptive,
            displace: t.displace,
        });
        let shaded = PipelineKey {
            pass: if self.debug_view { Pass::Debug } else { Pass::Shaded },
            normal_map: self.normal_map,
            albedo_texture: self.albedo_texture,
            emissive_texture: self.emissive_texture,
            vertex_color: self.vertex_color,
            uv_transform: self.uv_transform,
            uv1: self.uv1,
            alpha: self.alpha,
            pbr: self.pbr,
            metal_rough_texture: self.metal_rough_texture,
            occlusion_texture: self.occlusion_texture,
            pbr_ext: self.pbr_ext,
            environment: self.environment,
            specular_aa: self.specular_aa,
            primitive: self.primitive,
            specular: self.specular,
            tessellation: tess,
            subdivision: self.subdivision,
            double_sided: self.double_sided,
            parallax: self.parallax,
            target: *target,
        };
        let wire = |pass| PipelineKey {
            pass,
            normal_map: NormalMap::None,
            albedo_texture: false,
            emissive_texture: false,
            vertex_color: false,
            uv_transform: false,
            uv1: false,
            alpha: Alpha::Opaque,
            pbr: false,
            metal_rough_texture: false,
            occlusion_texture: false,
            pbr_ext: PbrExtensions::default(),
            environment: false,
            specular_aa: SpecularAa::None,
            specular: false,
            parallax: None,
            ..shaded
        };
        match self.wireframe {
            Wireframe::Off => vec![shaded],
            Wireframe::Only => vec![wire(Pass::Wire)],
            Wireframe::Overlay => vec![shaded, wire(Pass::WireOverlay)],
        }
    }
}

/// Which pass a pipeline draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pass {
    Shaded,
    /// Lines only, depth-tested normally.
    Wire,
    /// Lines over an already shaded surface: depth test `LESS_OR_EQUAL` with a depth bias.
    WireOverlay,
    /// A debug view instead of shading (`[render] debug_view`): `debug.frag`.
    Debug,
}

impl Pass {
    /// Whether this pass draws lines.
    pub fn is_wire(self) -> bool {
        matches!(self, Pass::Wire | Pass::WireOverlay)
    }
}

/// The tessellation part of a pipeline key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TessKey {
    pub domain: Domain,
    pub spacing: Spacing,
    pub adaptive: bool,
    pub displace: bool,
}

/// Everything that makes two pipelines differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    pub pass: Pass,
    pub normal_map: NormalMap,
    pub albedo_texture: bool,
    pub emissive_texture: bool,
    pub vertex_color: bool,
    pub uv_transform: bool,
    pub uv1: bool,
    pub alpha: Alpha,
    pub pbr: bool,
    pub metal_rough_texture: bool,
    pub occlusion_texture: bool,
    pub pbr_ext: PbrExtensions,
    /// The fragment stage reads set 3 (the environment).
    pub environment: bool,
    pub specular_aa: SpecularAa,
    pub primitive: Primitive,
    pub specular: bool,
    pub tessellation: Option<TessKey>,
    /// The depth of the tree whose leaves `cbt.vert` draws (no vertex buffers).
    pub subdivision: Option<u8>,
    pub double_sided: bool,
    pub parallax: Option<Parallax>,
    pub target: TargetDesc,
}

/// The attachments a pipeline draws into, as the caller's rendering pass has them.
///
/// `depth_compare` is `LESS` for the usual depth (cleared to 1) or `GREATER` for reversed-Z
/// (cleared to 0, with a projection that maps near to 1). A depth format with stencil
/// (`D32_SFLOAT_S8_UINT`, …) also sets the pipeline's stencil format; Tessera never tests or
/// writes stencil.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TargetDesc {
    pub color_format: vk::Format,
    pub depth_format: vk::Format,
    pub samples: vk::SampleCountFlags,
    pub depth_compare: vk::CompareOp,
}

impl TargetDesc {
    /// One sample, `LESS` depth.
    pub fn new(color_format: vk::Format, depth_format: vk::Format) -> Self {
        TargetDesc {
            color_format,
            depth_format,
            samples: vk::SampleCountFlags::TYPE_1,
            depth_compare: vk::CompareOp::LESS,
        }
    }

    /// Whether nearer means greater depth.
    pub fn reversed_z(&self) -> bool {
        crate::conv::map_reversed(self.depth_compare)
    }

    /// The depth value that clears this target to "nothing drawn".
    pub fn far_depth(&self) -> f32 {
        if self.reversed_z() {
            0.0
        } else {
            1.0
        }
    }
}

impl PipelineKey {
    /// A readable one-line description, used as the pipeline's debug name and in `--stats`.
    pub fn label(&self) -> String {
        let mut s = match self.pass {
            Pass::Shaded => "shaded".to_string(),
            Pass::Wire => "wire".to_string(),
            Pass::WireOverlay => "wire_overlay".to_string(),
            Pass::Debug => "debug".to_string(),
        };
        if matches!(self.pass, Pass::Shaded | Pass::Debug) {
            s += match self.normal_map {
                NormalMap::None => "/vertex_normal",
                NormalMap::Tangent => "/normal_map_tangent",
                NormalMap::Object => "/normal_map_object",
            };
        }
        if self.pass == Pass::Shaded {
            self.push_shading(&mut s);
        }
        self.push_geometry(&mut s);
        if self.double_sided {
            s += "/double_sided";
        }
        s
    }

    /// The shaded pass's parts of [`PipelineKey::label`], in their fixed order.
    fn push_shading(&self, s: &mut String) {
        let flag = |s: &mut String, on: bool, name: &str| {
            if on {
                s.push_str(name);
            }
        };
        flag(s, self.albedo_texture, "/albedo_texture");
        flag(s, self.emissive_texture, "/emissive_texture");
        flag(s, self.vertex_color, "/vertex_color");
        flag(s, self.uv_transform, "/texture_transform");
        flag(s, self.uv1, "/texcoord_1");
        match self.alpha {
            Alpha::Opaque => {}
            Alpha::Mask if self.alpha_to_coverage() => s.push_str("/alpha_mask/alpha_to_coverage"),
            Alpha::Mask => s.push_str("/alpha_mask"),
            Alpha::Blend => s.push_str("/alpha_blend"),
        }
        flag(s, self.pbr, "/pbr");
        flag(s, self.metal_rough_texture, "/metallic_roughness_texture");
        flag(s, self.occlusion_texture, "/occlusion_texture");
        for n in self.pbr_ext.names() {
            s.push('/');
            s.push_str(n);
        }
        flag(s, self.environment, "/environment");
        if self.specular_aa != SpecularAa::None {
            s.push_str("/specular_aa_");
            s.push_str(self.specular_aa.name());
        }
        match self.primitive {
            Primitive::Triangles => {}
            Primitive::Lines => s.push_str("/lines"),
            Primitive::Points => s.push_str("/points"),
        }
        flag(s, self.specular, "/specular");
        if let Some(p) = self.parallax {
            s.push_str("/parallax_");
            s.push_str(p.method.name());
            flag(s, p.shadows, "_shadows");
            flag(s, p.depth, "_depth");
            flag(s, p.debug_uv, "_debug_uv");
            flag(s, p.precomputed_lod, "_lod");
        }
    }

    /// How the geometry is made: static, tessellated (domain, spacing, adaptivity,
    /// displacement) or subdivided by the tree.
    fn push_geometry(&self, s: &mut String) {
        match self.tessellation {
            None if self.subdivision.is_some() => {
                s.push_str(&format!("/subdivided_cbt_d{}", self.subdivision.unwrap_or_default()))
            }
            None => s.push_str("/static_mesh"),
            Some(t) => {
                s.push_str(&format!(
                    "/tessellated_{}_{}_{}",
                    t.domain.name(),
                    t.spacing.name(),
                    if t.adaptive { "adaptive" } else { "fixed" }
                ));
                if t.displace {
                    s.push_str("_displaced");
                }
            }
        }
    }

    /// Whether this pipeline has hull and domain stages.
    pub fn is_tessellated(&self) -> bool {
        self.tessellation.is_some()
    }

    /// Whether MASK uses alpha-to-coverage: a shaded pass on a multisampled target.
    pub fn alpha_to_coverage(&self) -> bool {
        self.alpha == Alpha::Mask && self.pass == Pass::Shaded && self.target.samples != vk::SampleCountFlags::TYPE_1
    }

    /// Whether the patch stages carry COLOR_0 and TEXCOORD_1 (a shaded, tessellated pass that
    /// reads either; the one the mesh lacks is bound as a constant).
    pub fn patch_extras(&self) -> bool {
        self.pass == Pass::Shaded && self.tessellation.is_some() && (self.vertex_color || self.uv1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_name_every_shading_part_in_a_fixed_order() {
        let plain = EffectSet {
            specular: true,
            ..Default::default()
        };
        let mut k = plain.pipeline_keys(&TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT))[0];
        k.normal_map = NormalMap::Tangent;
        (
            k.albedo_texture,
            k.emissive_texture,
            k.vertex_color,
            k.uv_transform,
            k.uv1,
        ) = (true, true, true, true, true);
        k.alpha = Alpha::Blend;
        (k.pbr, k.metal_rough_texture, k.occlusion_texture, k.environment) = (true, true, true, true);
        k.pbr_ext.clearcoat = true;
        k.specular_aa = SpecularAa::Both;
        k.primitive = Primitive::Lines;
        k.parallax = Some(Parallax {
            method: ParallaxMethod::Occlusion,
            shadows: true,
            depth: true,
            debug_uv: false,
            precomputed_lod: true,
        });
        k.double_sided = true;
        let ext: String = k.pbr_ext.names().iter().map(|n| format!("/{n}")).collect();
        assert_eq!(
            k.label(),
            format!(
                "shaded/normal_map_tangent/albedo_texture/emissive_texture/vertex_color/texture_transform/texcoord_1\
                 /alpha_blend/pbr/metallic_roughness_texture/occlusion_texture{ext}/environment/specular_aa_{}/lines\
                 /specular/parallax_{}_shadows_depth_lod/static_mesh/double_sided",
                SpecularAa::Both.name(),
                ParallaxMethod::Occlusion.name()
            )
        );
        k.pass = Pass::Wire;
        k.tessellation = Some(TessKey {
            domain: Domain::Quads,
            spacing: Spacing::Equal,
            adaptive: true,
            displace: true,
        });
        assert_eq!(
            k.label(),
            format!(
                "wire/tessellated_{}_{}_adaptive_displaced/double_sided",
                Domain::Quads.name(),
                Spacing::Equal.name()
            )
        );
    }

    #[test]
    fn only_requested_effects_appear() {
        let plain = EffectSet {
            albedo_texture: true,
            specular: true,
            ..Default::default()
        };
        assert_eq!(plain.names(), vec!["phong", "albedo_texture", "specular"]);
        let keys = plain.pipeline_keys(&TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT));
        assert_eq!(keys.len(), 1);
        assert!(!keys[0].is_tessellated());
        assert_eq!(
            keys[0].label(),
            "shaded/vertex_normal/albedo_texture/specular/static_mesh"
        );

        let paved = EffectSet {
            albedo_texture: true,
            normal_map: NormalMap::Tangent,
            tessellation: Some(Tessellation {
                domain: Domain::Quads,
                spacing: Spacing::Equal,
                mode: LevelMode::Fixed,
                displace: true,
            }),
            wireframe: Wireframe::Overlay,
            specular: true,
            double_sided: false,
            parallax: None,
            emissive_texture: false,
            vertex_color: false,
            uv_transform: false,
            uv1: false,
            alpha: Alpha::Opaque,
            pbr: false,
            metal_rough_texture: false,
            occlusion_texture: false,
            pbr_ext: PbrExtensions::default(),
            environment: false,
            specular_aa: SpecularAa::None,
            primitive: Primitive::Triangles,
            debug_view: false,
            subdivision: None,
        };
        let keys = paved.pipeline_keys(&TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT));
        assert_eq!(keys.len(), 2);
        assert_eq!(keys[1].pass, Pass::WireOverlay);
        assert_eq!(
            keys[1].normal_map,
            NormalMap::None,
            "wireframe never needs the normal map"
        );
        assert!(paved.names().contains(&"displacement".to_string()));
        assert!(paved.names().contains(&"tessellation_quads_equal_fixed".to_string()));

        // Compute subdivision: the leaf draw's own vertex stage, no vertex buffer, the depth as
        // a specialisation constant.
        let subdivided = EffectSet {
            normal_map: NormalMap::Tangent,
            specular: true,
            subdivision: Some(20),
            ..Default::default()
        };
        assert!(subdivided.names().contains(&"subdivision_cbt".to_string()));
        let key = subdivided.pipeline_keys(&TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT))[0];
        assert_eq!(key.label(), "shaded/normal_map_tangent/specular/subdivided_cbt_d20");
        let d = crate::describe(&key).unwrap();
        assert_eq!(d.vertex_shader(), "cbt.nm1.vert");
        assert_eq!((d.spec.cbt_depth, d.patch_control_points), (20, 0));
        assert!(
            crate::describe::vertex_input(&key, &[]).0.is_empty(),
            "no vertex buffer"
        );
        let wire = EffectSet {
            wireframe: Wireframe::Only,
            ..subdivided
        };
        let wire_key = wire.pipeline_keys(&TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT))[0];
        let d = crate::describe(&wire_key).unwrap();
        assert_eq!(d.vertex_shader(), "cbt.wire.vert");
        assert_eq!(d.stages.last().unwrap().1, "wire.frag");
        assert_eq!((d.polygon_mode, d.spec.cbt_depth), (vk::PolygonMode::LINE, 20));
        let debug = EffectSet {
            debug_view: true,
            ..subdivided
        };
        let debug_key = debug.pipeline_keys(&TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT))[0];
        let d = crate::describe(&debug_key).unwrap();
        assert_eq!(d.vertex_shader(), "cbt.dbg.vert");
        assert_eq!(d.stages.last().unwrap().1, "debug.frag");
        assert_eq!(d.spec.cbt_depth, 20);
    }
}
