//! A pipeline's key: the pass, the object's shading and geometry, and the target it draws into;
//! and the key's readable label.

use tessera_vk::vk;

use super::parts::{Alpha, NormalMap, Primitive, SpecularAa};
use super::{Geometry, Shading};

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

/// Everything that makes two pipelines differ: the pass, the object's shading and geometry as
/// its [`crate::EffectSet`] has them (a wireframe pass with `Shading::default()`), and the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    pub pass: Pass,
    pub shading: Shading,
    pub geometry: Geometry,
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
            s += match self.shading.normal_map {
                NormalMap::None => "/vertex_normal",
                NormalMap::Tangent => "/normal_map_tangent",
                NormalMap::Object => "/normal_map_object",
            };
        }
        if self.pass == Pass::Shaded {
            self.push_shading(&mut s);
        }
        self.push_geometry(&mut s);
        if self.geometry.double_sided {
            s += "/double_sided";
        }
        s
    }

    /// The shaded pass's parts of [`PipelineKey::label`], in their fixed order.
    fn push_shading(&self, s: &mut String) {
        let sh = &self.shading;
        let flag = |s: &mut String, on: bool, name: &str| {
            if on {
                s.push_str(name);
            }
        };
        flag(s, sh.albedo_texture, "/albedo_texture");
        flag(s, sh.emissive_texture, "/emissive_texture");
        flag(s, sh.vertex_color, "/vertex_color");
        flag(s, sh.uv_transform, "/texture_transform");
        flag(s, sh.uv1, "/texcoord_1");
        match sh.alpha {
            Alpha::Opaque => {}
            Alpha::Mask if self.alpha_to_coverage() => s.push_str("/alpha_mask/alpha_to_coverage"),
            Alpha::Mask => s.push_str("/alpha_mask"),
            Alpha::Blend => s.push_str("/alpha_blend"),
        }
        flag(s, sh.pbr, "/pbr");
        flag(s, sh.metal_rough_texture, "/metallic_roughness_texture");
        flag(s, sh.occlusion_texture, "/occlusion_texture");
        for n in sh.pbr_ext.names() {
            s.push('/');
            s.push_str(n);
        }
        flag(s, sh.environment, "/environment");
        if sh.specular_aa != SpecularAa::None {
            s.push_str("/specular_aa_");
            s.push_str(sh.specular_aa.name());
        }
        match self.geometry.primitive {
            Primitive::Triangles => {}
            Primitive::Lines => s.push_str("/lines"),
            Primitive::Points => s.push_str("/points"),
        }
        flag(s, sh.specular, "/specular");
        if let Some(p) = sh.parallax {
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
        match self.geometry.tessellation {
            None if self.geometry.subdivision.is_some() => s.push_str(&format!(
                "/subdivided_cbt_d{}",
                self.geometry.subdivision.unwrap_or_default()
            )),
            None => s.push_str("/static_mesh"),
            Some(t) => {
                s.push_str(&format!(
                    "/tessellated_{}_{}_{}",
                    t.domain.name(),
                    t.spacing.name(),
                    if t.adaptive() { "adaptive" } else { "fixed" }
                ));
                if t.displace {
                    s.push_str("_displaced");
                }
            }
        }
    }

    /// Whether this pipeline has hull and domain stages.
    pub fn is_tessellated(&self) -> bool {
        self.geometry.tessellation.is_some()
    }

    /// Whether MASK uses alpha-to-coverage: a shaded pass on a multisampled target.
    pub fn alpha_to_coverage(&self) -> bool {
        self.shading.alpha == Alpha::Mask
            && self.pass == Pass::Shaded
            && self.target.samples != vk::SampleCountFlags::TYPE_1
    }

    /// Whether the patch stages carry COLOR_0 and TEXCOORD_1 (a shaded, tessellated pass that
    /// reads either; the one the mesh lacks is bound as a constant).
    pub fn patch_extras(&self) -> bool {
        self.pass == Pass::Shaded
            && self.geometry.tessellation.is_some()
            && (self.shading.vertex_color || self.shading.uv1)
    }
}
