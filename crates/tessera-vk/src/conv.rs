//! Pure conversions between Tessera's plain types and Vulkan's. No function here touches a device,
//! so all of them are unit-tested without a GPU.

use ash::vk;

/// Offscreen colour-target formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    /// 8-bit sRGB: the shader writes linear values and the hardware encodes them.
    Rgba8Srgb,
    Rgba8Unorm,
    Rgba16Float,
    /// Used by the finiteness tests: every pixel is read back exactly as the shader wrote it.
    Rgba32Float,
}

/// Sampled texture formats. Height and normal maps are linear data and never sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TextureFormat {
    R8Unorm,
    R16Unorm,
    Rgba8Unorm,
    Rgba8Srgb,
    Rgba16Unorm,
    /// Half floats (HDR: environment maps).
    Rgba16Float,
    /// Single floats (tables).
    Rgba32Float,
}

pub fn map_color_format(f: ColorFormat) -> vk::Format {
    match f {
        ColorFormat::Rgba8Srgb => vk::Format::R8G8B8A8_SRGB,
        ColorFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
        ColorFormat::Rgba16Float => vk::Format::R16G16B16A16_SFLOAT,
        ColorFormat::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
    }
}

/// How a sampler filters: the normal-map filtering knob.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Filter {
    /// One texel, one mip level (blocky up close, aliased far away).
    Nearest,
    /// Four texels of the nearest mip level.
    Bilinear,
    /// Bilinear in the two nearest mip levels, blended.
    Trilinear,
    /// Trilinear plus up to `n` samples along the pixel's footprint (clamped to the device's
    /// `maxSamplerAnisotropy`; trilinear where `samplerAnisotropy` is off).
    Anisotropic(u8),
    /// A glTF sampler's own choice: linear or nearest magnification and minification, and
    /// linear, nearest or no mip mapping (`None`: level 0 only).
    Custom {
        mag_linear: bool,
        min_linear: bool,
        mip_linear: Option<bool>,
    },
}

/// The Vulkan sampler state for a [`Filter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterState {
    pub mag: vk::Filter,
    pub min: vk::Filter,
    pub mipmap: vk::SamplerMipmapMode,
    /// 1 when anisotropic filtering is off.
    pub max_anisotropy: f32,
    /// The highest mip level read (`vk::LOD_CLAMP_NONE`: all of them).
    pub max_lod: f32,
}

pub fn map_filter(f: Filter, anisotropy_enabled: bool, device_max: f32) -> FilterState {
    let (l, n) = (vk::Filter::LINEAR, vk::Filter::NEAREST);
    let (ml, mn) = (vk::SamplerMipmapMode::LINEAR, vk::SamplerMipmapMode::NEAREST);
    let (mag, min, mipmap, aniso) = match f {
        Filter::Nearest => (n, n, mn, 1.0),
        Filter::Bilinear => (l, l, mn, 1.0),
        Filter::Trilinear => (l, l, ml, 1.0),
        Filter::Anisotropic(k) if anisotropy_enabled => (l, l, ml, (k as f32).clamp(1.0, device_max.max(1.0))),
        Filter::Anisotropic(_) => (l, l, ml, 1.0),
        Filter::Custom {
            mag_linear,
            min_linear,
            mip_linear,
        } => {
            let pick = |lin: bool| if lin { l } else { n };
            return FilterState {
                mag: pick(mag_linear),
                min: pick(min_linear),
                mipmap: if mip_linear == Some(true) { ml } else { mn },
                max_anisotropy: 1.0,
                // No mip mapping is level 0 only (the Vulkan spec's recipe for GL's NEAREST/LINEAR).
                max_lod: if mip_linear.is_none() { 0.25 } else { vk::LOD_CLAMP_NONE },
            };
        }
    };
    FilterState {
        mag,
        min,
        mipmap,
        max_anisotropy: aniso,
        max_lod: vk::LOD_CLAMP_NONE,
    }
}

/// MSAA samples per pixel as Vulkan's flag; `None` for a count Vulkan has no flag for.
pub fn map_sample_count(n: u32) -> Option<vk::SampleCountFlags> {
    Some(match n {
        1 => vk::SampleCountFlags::TYPE_1,
        2 => vk::SampleCountFlags::TYPE_2,
        4 => vk::SampleCountFlags::TYPE_4,
        8 => vk::SampleCountFlags::TYPE_8,
        16 => vk::SampleCountFlags::TYPE_16,
        32 => vk::SampleCountFlags::TYPE_32,
        64 => vk::SampleCountFlags::TYPE_64,
        _ => return None,
    })
}

/// The sample counts in `flags`, ascending (for messages: "1, 4").
pub fn map_sample_counts_list(flags: vk::SampleCountFlags) -> Vec<u32> {
    [1, 2, 4, 8, 16, 32, 64]
        .into_iter()
        .filter(|&n| map_sample_count(n).is_some_and(|f| flags.contains(f)))
        .collect()
}

pub fn map_texture_format(f: TextureFormat) -> vk::Format {
    match f {
        TextureFormat::R8Unorm => vk::Format::R8_UNORM,
        TextureFormat::R16Unorm => vk::Format::R16_UNORM,
        TextureFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
        TextureFormat::Rgba8Srgb => vk::Format::R8G8B8A8_SRGB,
        TextureFormat::Rgba16Unorm => vk::Format::R16G16B16A16_UNORM,
        TextureFormat::Rgba16Float => vk::Format::R16G16B16A16_SFLOAT,
        TextureFormat::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
    }
}

/// Bytes per texel of the formats this crate creates, `None` for anything else.
pub fn format_texel_size(f: vk::Format) -> Option<u32> {
    Some(match f {
        vk::Format::R8_UNORM => 1,
        vk::Format::R16_UNORM => 2,
        vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB | vk::Format::D32_SFLOAT => 4,
        vk::Format::R16G16B16A16_UNORM | vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R32G32B32A32_SFLOAT => 16,
        _ => return None,
    })
}

/// Preference among device types when `TESSERA_DEVICE` does not choose: lower is better.
pub fn map_device_type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

pub fn map_device_type_name(t: vk::PhysicalDeviceType) -> &'static str {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
        vk::PhysicalDeviceType::CPU => "CPU",
        _ => "other",
    }
}

/// `"1.3.230"` from a packed Vulkan API version.
pub fn map_api_version(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

/// Converts a timestamp-query tick delta to nanoseconds.
pub fn map_ticks_to_ns(ticks: u64, period_ns: f32) -> f64 {
    ticks as f64 * period_ns as f64
}

/// Masks a raw timestamp to the queue's valid bits (the upper bits are undefined).
pub fn map_timestamp_bits(raw: u64, valid_bits: u32) -> u64 {
    if valid_bits >= 64 {
        raw
    } else {
        raw & ((1u64 << valid_bits) - 1)
    }
}

/// Vulkan's pipeline-statistics counters, named as Vulkan names them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PipelineStatistics {
    pub input_assembly_vertices: u64,
    pub input_assembly_primitives: u64,
    pub vertex_shader_invocations: u64,
    pub geometry_shader_invocations: u64,
    pub geometry_shader_primitives: u64,
    pub clipping_invocations: u64,
    pub clipping_primitives: u64,
    pub fragment_shader_invocations: u64,
    pub tessellation_control_shader_patches: u64,
    pub tessellation_evaluation_shader_invocations: u64,
    pub compute_shader_invocations: u64,
}

/// The counters in the order of their `VkQueryPipelineStatisticFlagBits`, which is also the order
/// in which a query writes its results.
pub const PIPELINE_STATISTIC_BITS: [(vk::QueryPipelineStatisticFlags, &str); 11] = [
    (
        vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_VERTICES,
        "input_assembly_vertices",
    ),
    (
        vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_PRIMITIVES,
        "input_assembly_primitives",
    ),
    (
        vk::QueryPipelineStatisticFlags::VERTEX_SHADER_INVOCATIONS,
        "vertex_shader_invocations",
    ),
    (
        vk::QueryPipelineStatisticFlags::GEOMETRY_SHADER_INVOCATIONS,
        "geometry_shader_invocations",
    ),
    (
        vk::QueryPipelineStatisticFlags::GEOMETRY_SHADER_PRIMITIVES,
        "geometry_shader_primitives",
    ),
    (
        vk::QueryPipelineStatisticFlags::CLIPPING_INVOCATIONS,
        "clipping_invocations",
    ),
    (
        vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES,
        "clipping_primitives",
    ),
    (
        vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS,
        "fragment_shader_invocations",
    ),
    (
        vk::QueryPipelineStatisticFlags::TESSELLATION_CONTROL_SHADER_PATCHES,
        "tessellation_control_shader_patches",
    ),
    (
        vk::QueryPipelineStatisticFlags::TESSELLATION_EVALUATION_SHADER_INVOCATIONS,
        "tessellation_evaluation_shader_invocations",
    ),
    (
        vk::QueryPipelineStatisticFlags::COMPUTE_SHADER_INVOCATIONS,
        "compute_shader_invocations",
    ),
];

impl PipelineStatistics {
    /// `(vulkan_name, value)` pairs for every counter, in Vulkan's bit order.
    pub fn fields(&self) -> [(&'static str, u64); 11] {
        let v = [
            self.input_assembly_vertices,
            self.input_assembly_primitives,
            self.vertex_shader_invocations,
            self.geometry_shader_invocations,
            self.geometry_shader_primitives,
            self.clipping_invocations,
            self.clipping_primitives,
            self.fragment_shader_invocations,
            self.tessellation_control_shader_patches,
            self.tessellation_evaluation_shader_invocations,
            self.compute_shader_invocations,
        ];
        std::array::from_fn(|i| (PIPELINE_STATISTIC_BITS[i].1, v[i]))
    }

    fn slot(&mut self, i: usize) -> &mut u64 {
        match i {
            0 => &mut self.input_assembly_vertices,
            1 => &mut self.input_assembly_primitives,
            2 => &mut self.vertex_shader_invocations,
            3 => &mut self.geometry_shader_invocations,
            4 => &mut self.geometry_shader_primitives,
            5 => &mut self.clipping_invocations,
            6 => &mut self.clipping_primitives,
            7 => &mut self.fragment_shader_invocations,
            8 => &mut self.tessellation_control_shader_patches,
            9 => &mut self.tessellation_evaluation_shader_invocations,
            _ => &mut self.compute_shader_invocations,
        }
    }

    /// Adds another set of counters (several queries in one frame).
    pub fn accumulate(&mut self, other: &PipelineStatistics) {
        for (i, (_, v)) in other.fields().iter().enumerate() {
            *self.slot(i) += v;
        }
    }
}

/// Spreads the packed results of a query with `flags` over the named counters. Counters the query
/// did not ask for stay zero. `None` when `values` is shorter than the number of flags set.
pub fn map_pipeline_statistics(flags: vk::QueryPipelineStatisticFlags, values: &[u64]) -> Option<PipelineStatistics> {
    let mut out = PipelineStatistics::default();
    let mut next = values.iter();
    for (i, (bit, _)) in PIPELINE_STATISTIC_BITS.iter().enumerate() {
        if flags.contains(*bit) {
            *out.slot(i) = *next.next()?;
        }
    }
    Some(out)
}

/// The aspect a format's views and barriers use.
pub fn map_format_aspect(f: vk::Format) -> vk::ImageAspectFlags {
    match f {
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::X8_D24_UNORM_PACK32 => vk::ImageAspectFlags::DEPTH,
        vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Number of levels in a full mip chain for a `width × height` image.
pub fn mip_level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_map_to_sampler_state() {
        let n = map_filter(Filter::Nearest, true, 16.0);
        assert_eq!(
            (n.mag, n.mipmap, n.max_anisotropy),
            (vk::Filter::NEAREST, vk::SamplerMipmapMode::NEAREST, 1.0)
        );
        let b = map_filter(Filter::Bilinear, true, 16.0);
        assert_eq!((b.min, b.mipmap), (vk::Filter::LINEAR, vk::SamplerMipmapMode::NEAREST));
        assert_eq!(
            map_filter(Filter::Trilinear, true, 16.0).mipmap,
            vk::SamplerMipmapMode::LINEAR
        );
        assert_eq!(map_filter(Filter::Anisotropic(16), true, 8.0).max_anisotropy, 8.0);
        assert_eq!(map_filter(Filter::Anisotropic(4), true, 16.0).max_anisotropy, 4.0);
        assert_eq!(map_filter(Filter::Anisotropic(16), false, 16.0).max_anisotropy, 1.0);
        // glTF: NEAREST magnification, LINEAR minification without mips reads level 0 only.
        let g = map_filter(
            Filter::Custom {
                mag_linear: false,
                min_linear: true,
                mip_linear: None,
            },
            true,
            16.0,
        );
        assert_eq!(
            (g.mag, g.min, g.max_lod),
            (vk::Filter::NEAREST, vk::Filter::LINEAR, 0.25)
        );
        let g = map_filter(
            Filter::Custom {
                mag_linear: true,
                min_linear: false,
                mip_linear: Some(false),
            },
            true,
            16.0,
        );
        assert_eq!(
            (g.mipmap, g.max_lod),
            (vk::SamplerMipmapMode::NEAREST, vk::LOD_CLAMP_NONE)
        );
    }

    #[test]
    fn sample_counts_map_both_ways() {
        assert_eq!(map_sample_count(4), Some(vk::SampleCountFlags::TYPE_4));
        assert_eq!(map_sample_count(3), None);
        assert_eq!(map_sample_count(0), None);
        let lavapipe = vk::SampleCountFlags::TYPE_1 | vk::SampleCountFlags::TYPE_4;
        assert_eq!(map_sample_counts_list(lavapipe), vec![1, 4]);
        assert!(map_sample_counts_list(vk::SampleCountFlags::empty()).is_empty());
    }

    #[test]
    fn statistics_follow_bit_order_and_skip_unrequested() {
        let flags = vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_VERTICES
            | vk::QueryPipelineStatisticFlags::CLIPPING_INVOCATIONS
            | vk::QueryPipelineStatisticFlags::TESSELLATION_EVALUATION_SHADER_INVOCATIONS;
        let s = map_pipeline_statistics(flags, &[10, 20, 30]).unwrap();
        assert_eq!(s.input_assembly_vertices, 10);
        assert_eq!(s.clipping_invocations, 20);
        assert_eq!(s.tessellation_evaluation_shader_invocations, 30);
        assert_eq!(s.vertex_shader_invocations, 0);
        assert!(map_pipeline_statistics(flags, &[1, 2]).is_none());
        let names: Vec<_> = s.fields().iter().map(|f| f.0).collect();
        assert_eq!(names[5], "clipping_invocations");
        assert_eq!(names[9], "tessellation_evaluation_shader_invocations");
    }

    #[test]
    fn accumulate_adds_every_counter() {
        let all = PIPELINE_STATISTIC_BITS
            .iter()
            .fold(vk::QueryPipelineStatisticFlags::empty(), |a, b| a | b.0);
        let a = map_pipeline_statistics(all, &[1; 11]).unwrap();
        let mut b = map_pipeline_statistics(all, &[2; 11]).unwrap();
        b.accumulate(&a);
        assert!(b.fields().iter().all(|f| f.1 == 3));
    }

    #[test]
    fn device_rank_prefers_discrete_then_integrated_then_cpu() {
        let r = map_device_type_rank;
        assert!(r(vk::PhysicalDeviceType::DISCRETE_GPU) < r(vk::PhysicalDeviceType::INTEGRATED_GPU));
        assert!(r(vk::PhysicalDeviceType::INTEGRATED_GPU) < r(vk::PhysicalDeviceType::CPU));
    }

    #[test]
    fn formats_and_sizes() {
        assert_eq!(map_color_format(ColorFormat::Rgba8Srgb), vk::Format::R8G8B8A8_SRGB);
        assert_eq!(map_texture_format(TextureFormat::R16Unorm), vk::Format::R16_UNORM);
        // Height and normal maps are data: none of their formats may be sRGB.
        for f in [
            TextureFormat::R8Unorm,
            TextureFormat::R16Unorm,
            TextureFormat::Rgba8Unorm,
            TextureFormat::Rgba16Unorm,
        ] {
            assert!(!format!("{:?}", map_texture_format(f)).contains("SRGB"));
        }
        assert_eq!(format_texel_size(vk::Format::R32G32B32A32_SFLOAT), Some(16));
        assert_eq!(format_texel_size(vk::Format::BC1_RGB_UNORM_BLOCK), None);
        assert_eq!(map_format_aspect(vk::Format::D32_SFLOAT), vk::ImageAspectFlags::DEPTH);
    }

    #[test]
    fn mips_and_versions_and_time() {
        assert_eq!(mip_level_count(1, 1), 1);
        assert_eq!(mip_level_count(256, 256), 9);
        assert_eq!(mip_level_count(300, 5), 9);
        assert_eq!(map_api_version(vk::make_api_version(0, 1, 3, 230)), "1.3.230");
        assert_eq!(map_ticks_to_ns(1000, 1.0), 1000.0);
        assert_eq!(map_timestamp_bits(u64::MAX, 36), (1 << 36) - 1);
        assert_eq!(map_timestamp_bits(5, 64), 5);
    }
}
