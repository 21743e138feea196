//! The device features Tessera uses: what a device offers, what was enabled, what a scene needs.

use ash::vk;

/// Device features Tessera can use. As [`crate::DeviceCaps::enabled`] it is what the device was
/// created with; as a requirement (see [`EnabledFeatures::missing_from`]) it is what one scene needs.
///
/// Only `dynamic_rendering` and `synchronization2` are needed by every scene. Tessellation is
/// needed only by scenes that tessellate, `fill_mode_non_solid` only by wireframes; the others
/// are used when present.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EnabledFeatures {
    pub tessellation_shader: bool,
    pub fill_mode_non_solid: bool,
    pub dynamic_rendering: bool,
    pub synchronization2: bool,
    pub pipeline_statistics_query: bool,
    pub sampler_anisotropy: bool,
}

impl EnabledFeatures {
    /// What every context needs, whatever it draws.
    pub const BASE: EnabledFeatures = EnabledFeatures {
        tessellation_shader: false,
        fill_mode_non_solid: false,
        dynamic_rendering: true,
        synchronization2: true,
        pipeline_statistics_query: false,
        sampler_anisotropy: false,
    };

    /// Vulkan's names of the features set in `self`, in a fixed order.
    pub fn names(&self) -> Vec<&'static str> {
        let mut m = Vec::new();
        for (on, name) in [
            (self.tessellation_shader, "tessellationShader"),
            (self.fill_mode_non_solid, "fillModeNonSolid"),
            (self.dynamic_rendering, "dynamicRendering"),
            (self.synchronization2, "synchronization2"),
            (self.pipeline_statistics_query, "pipelineStatisticsQuery"),
            (self.sampler_anisotropy, "samplerAnisotropy"),
        ] {
            if on {
                m.push(name);
            }
        }
        m
    }

    /// The features set in `self` that `have` lacks, by their Vulkan names.
    pub fn missing_from(&self, have: &EnabledFeatures) -> Vec<&'static str> {
        let lacking = EnabledFeatures {
            tessellation_shader: self.tessellation_shader && !have.tessellation_shader,
            fill_mode_non_solid: self.fill_mode_non_solid && !have.fill_mode_non_solid,
            dynamic_rendering: self.dynamic_rendering && !have.dynamic_rendering,
            synchronization2: self.synchronization2 && !have.synchronization2,
            pipeline_statistics_query: self.pipeline_statistics_query && !have.pipeline_statistics_query,
            sampler_anisotropy: self.sampler_anisotropy && !have.sampler_anisotropy,
        };
        lacking.names()
    }

    /// Every feature either set has.
    pub fn union(&self, o: &EnabledFeatures) -> EnabledFeatures {
        EnabledFeatures {
            tessellation_shader: self.tessellation_shader || o.tessellation_shader,
            fill_mode_non_solid: self.fill_mode_non_solid || o.fill_mode_non_solid,
            dynamic_rendering: self.dynamic_rendering || o.dynamic_rendering,
            synchronization2: self.synchronization2 || o.synchronization2,
            pipeline_statistics_query: self.pipeline_statistics_query || o.pipeline_statistics_query,
            sampler_anisotropy: self.sampler_anisotropy || o.sampler_anisotropy,
        }
    }

    /// The features set in Vulkan's structs: what a device supports (as
    /// `vkGetPhysicalDeviceFeatures2` fills them), or what an engine enabled (as it passed them to
    /// `vkCreateDevice`).
    pub fn from_vk(core: &vk::PhysicalDeviceFeatures, v13: &vk::PhysicalDeviceVulkan13Features<'_>) -> Self {
        EnabledFeatures {
            tessellation_shader: core.tessellation_shader == vk::TRUE,
            fill_mode_non_solid: core.fill_mode_non_solid == vk::TRUE,
            dynamic_rendering: v13.dynamic_rendering == vk::TRUE,
            synchronization2: v13.synchronization2 == vk::TRUE,
            pipeline_statistics_query: core.pipeline_statistics_query == vk::TRUE,
            sampler_anisotropy: core.sampler_anisotropy == vk::TRUE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_features_are_named() {
        let need = EnabledFeatures {
            tessellation_shader: true,
            ..EnabledFeatures::BASE
        };
        let have = EnabledFeatures {
            dynamic_rendering: true,
            synchronization2: true,
            fill_mode_non_solid: true,
            ..Default::default()
        };
        assert_eq!(need.missing_from(&have), vec!["tessellationShader"]);
        assert!(EnabledFeatures::BASE.missing_from(&have).is_empty());
        assert_eq!(need.union(&have).names().len(), 4);
    }

    #[test]
    fn supported_features_map_from_vulkan_structs() {
        let core = vk::PhysicalDeviceFeatures::default().tessellation_shader(true);
        let v13 = vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true);
        let f = EnabledFeatures::from_vk(&core, &v13);
        assert_eq!(f.names(), vec!["tessellationShader", "dynamicRendering"]);
    }
}
