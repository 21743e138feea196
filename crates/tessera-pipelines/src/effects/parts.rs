//! The parts an effect set is made of: each effect's own small type (where the normal comes
//! from, parallax, tessellation, alpha, the glTF extensions, specular anti-aliasing, the primitive).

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

impl Tessellation {
    /// Whether the hull stage picks levels from edges' lengths on screen.
    pub fn adaptive(&self) -> bool {
        self.mode == LevelMode::Adaptive
    }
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
