//! What a device is and can do ([`DeviceCaps`]), read once when a context is made.

use ash::vk;

use crate::features::EnabledFeatures;

/// What a device can do, read once at creation.
#[derive(Debug, Clone)]
pub struct DeviceCaps {
    pub device_name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub vendor_id: u32,
    pub driver_name: String,
    pub driver_info: String,
    pub api_version: u32,
    pub enabled: EnabledFeatures,
    pub max_tessellation_generation_level: u32,
    pub max_tessellation_patch_size: u32,
    pub max_sampler_anisotropy: f32,
    pub max_push_constants_size: u32,
    pub max_image_dimension_2d: u32,
    /// Sample counts both colour and depth attachments support (MSAA).
    pub framebuffer_sample_counts: vk::SampleCountFlags,
    pub timestamp_period_ns: f32,
    /// 0 when the graphics queue cannot write timestamps.
    pub timestamp_valid_bits: u32,
}

impl DeviceCaps {
    pub fn is_cpu(&self) -> bool {
        self.device_type == vk::PhysicalDeviceType::CPU
    }
}

pub(crate) fn device_name(props: &vk::PhysicalDeviceProperties) -> String {
    props
        .device_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_else(|_| "<unnamed>".into())
}

/// What the device is and can do, with the features enabled on it.
pub(crate) fn device_caps(
    instance: &ash::Instance,
    physical_device: vk::PhysicalDevice,
    queue_family_index: u32,
    enabled: EnabledFeatures,
) -> DeviceCaps {
    // SAFETY: physical_device is valid for the instance.
    let props = unsafe { instance.get_physical_device_properties(physical_device) };
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: props2's chain points to a live local.
    unsafe { instance.get_physical_device_properties2(physical_device, &mut props2) };
    // SAFETY: physical_device is valid for the instance.
    let families = unsafe { instance.get_physical_device_queue_family_properties(physical_device) };
    let timestamp_valid_bits = families
        .get(queue_family_index as usize)
        .map(|f| f.timestamp_valid_bits)
        .unwrap_or(0);
    DeviceCaps {
        device_name: device_name(&props),
        device_type: props.device_type,
        vendor_id: props.vendor_id,
        driver_name: driver
            .driver_name_as_c_str()
            .map(|c| c.to_string_lossy().into_owned())
            .unwrap_or_default(),
        driver_info: driver
            .driver_info_as_c_str()
            .map(|c| c.to_string_lossy().into_owned())
            .unwrap_or_default(),
        api_version: props.api_version,
        enabled,
        max_tessellation_generation_level: props.limits.max_tessellation_generation_level,
        max_tessellation_patch_size: props.limits.max_tessellation_patch_size,
        max_sampler_anisotropy: props.limits.max_sampler_anisotropy,
        max_push_constants_size: props.limits.max_push_constants_size,
        max_image_dimension_2d: props.limits.max_image_dimension2_d,
        framebuffer_sample_counts: props.limits.framebuffer_color_sample_counts
            & props.limits.framebuffer_depth_sample_counts,
        timestamp_period_ns: props.limits.timestamp_period,
        timestamp_valid_bits,
    }
}
