//! Making a context of Tessera's own: the instance (with validation and its messenger where
//! asked), the physical device picked by the description, the features to enable, the device.

use std::ffi::{c_void, CStr, CString};
use std::sync::Arc;

use ash::vk;

use super::{Context, ContextDesc, DebugUtils, Validation, VALIDATION_LAYER};
use crate::caps::device_name;
use crate::conv;
use crate::error::{Error, Result, VkResultExt};
use crate::features::EnabledFeatures;
use crate::messages::{debug_callback, MessageLog};

struct Candidate {
    pd: vk::PhysicalDevice,
    props: vk::PhysicalDeviceProperties,
    name: String,
    queue_family: Option<u32>,
}

impl Context {
    /// Creates an instance and a device of our own.
    pub fn new(desc: &ContextDesc) -> Result<Self> {
        // SAFETY: loading the system Vulkan loader; no Vulkan calls are in flight.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
        let validation = desc.validation == Validation::On;
        let has_debug_utils = Self::instance_support(&entry, validation)?;
        Self::check_instance_extensions(&entry, &desc.instance_extensions)?;
        let log = Arc::new(MessageLog::default());
        let instance = Self::create_instance(&entry, desc, validation, has_debug_utils, &log)?;
        let (debug_instance, messenger) = Self::create_messenger(&entry, &instance, has_debug_utils, validation, &log)?;
        let (physical_device, device, queue_family_index, enabled) = match Self::create_device(&entry, &instance, desc)
        {
            Ok(v) => v,
            Err(e) => {
                if let Some(f) = &debug_instance {
                    if messenger != vk::DebugUtilsMessengerEXT::null() {
                        // SAFETY: the messenger was created from this instance and is unused now.
                        unsafe { f.destroy_debug_utils_messenger(messenger, None) };
                    }
                }
                // SAFETY: no child objects of the instance remain.
                unsafe { instance.destroy_instance(None) };
                return Err(e);
            }
        };
        let debug = debug_instance.map(|instance_fn| DebugUtils {
            device_fn: ash::ext::debug_utils::Device::new(&instance, &device),
            instance_fn,
            messenger,
        });
        Self::finish(
            entry,
            instance,
            physical_device,
            device,
            queue_family_index,
            None,
            enabled,
            debug,
            log,
            true,
            validation,
            None,
            None,
        )
    }

    /// Whether the validation layer is there when asked for, and whether `VK_EXT_debug_utils` is.
    fn instance_support(entry: &ash::Entry, validation: bool) -> Result<bool> {
        // SAFETY: plain enumeration query on a loaded entry.
        let layers =
            unsafe { entry.enumerate_instance_layer_properties() }.call("vkEnumerateInstanceLayerProperties")?;
        let has_validation = layers
            .iter()
            .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
        if validation && !has_validation {
            return Err(Error::ValidationLayerMissing);
        }
        // SAFETY: plain enumeration query on a loaded entry.
        let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .call("vkEnumerateInstanceExtensionProperties")?;
        Ok(exts
            .iter()
            .any(|e| e.extension_name_as_c_str().ok() == Some(ash::ext::debug_utils::NAME)))
    }

    /// Fails naming every one of `wanted` the loader does not offer.
    fn check_instance_extensions(entry: &ash::Entry, wanted: &[&'static CStr]) -> Result<()> {
        if wanted.is_empty() {
            return Ok(());
        }
        // SAFETY: plain enumeration query on a loaded entry.
        let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .call("vkEnumerateInstanceExtensionProperties")?;
        let names: Vec<&CStr> = exts.iter().filter_map(|e| e.extension_name_as_c_str().ok()).collect();
        missing_extensions("the Vulkan instance", wanted, &names)
    }

    /// Warnings and errors of every kind, into `log`.
    fn messenger_info(log: &Arc<MessageLog>) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
        vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(debug_callback))
            .user_data(Arc::as_ptr(log) as *mut c_void)
    }

    /// A Vulkan 1.3 instance, with the validation layer (and synchronization validation) when
    /// asked for and debug utils where present.
    fn create_instance(
        entry: &ash::Entry,
        desc: &ContextDesc,
        validation: bool,
        has_debug_utils: bool,
        log: &Arc<MessageLog>,
    ) -> Result<ash::Instance> {
        let app_name = CString::new(desc.app_name.clone()).unwrap_or_else(|_| c"tessera".into());
        let app = vk::ApplicationInfo::default()
            .application_name(&app_name)
            .application_version(1)
            .engine_name(c"tessera")
            .api_version(vk::API_VERSION_1_3);
        let layer_ptrs: Vec<*const i8> = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            vec![]
        };
        let mut ext_ptrs: Vec<*const i8> = desc.instance_extensions.iter().map(|e| e.as_ptr()).collect();
        if has_debug_utils {
            ext_ptrs.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let mut messenger_info = Self::messenger_info(log);
        let mut instance_info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_ptrs)
            .enabled_extension_names(&ext_ptrs);
        if has_debug_utils && validation {
            // Chained so that messages from vkCreateInstance/vkDestroyInstance are caught too.
            instance_info = instance_info.push_next(&mut messenger_info);
        }
        // Synchronization validation (hazards between commands and submissions) on top of the
        // layer's default checks, through VK_EXT_validation_features, which the layer provides.
        let sync = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&sync);
        if validation {
            instance_info = instance_info.push_next(&mut features);
        }
        // SAFETY: every pointer in instance_info refers to locals that outlive this call.
        unsafe { entry.create_instance(&instance_info, None) }.call("vkCreateInstance")
    }

    /// Debug utils' instance functions where present, and a messenger into `log` when
    /// validating; on failure the instance is destroyed.
    fn create_messenger(
        entry: &ash::Entry,
        instance: &ash::Instance,
        has_debug_utils: bool,
        validation: bool,
        log: &Arc<MessageLog>,
    ) -> Result<(Option<ash::ext::debug_utils::Instance>, vk::DebugUtilsMessengerEXT)> {
        if !has_debug_utils {
            return Ok((None, vk::DebugUtilsMessengerEXT::null()));
        }
        let f = ash::ext::debug_utils::Instance::new(entry, instance);
        if !validation {
            return Ok((Some(f), vk::DebugUtilsMessengerEXT::null()));
        }
        // SAFETY: the instance is live and the callback's user data (the log) outlives the messenger.
        match unsafe { f.create_debug_utils_messenger(&Self::messenger_info(log), None) } {
            Ok(m) => Ok((Some(f), m)),
            Err(e) => {
                // SAFETY: nothing else was created from this instance yet.
                unsafe { instance.destroy_instance(None) };
                Err(Error::Vk {
                    call: "vkCreateDebugUtilsMessengerEXT",
                    result: e,
                })
            }
        }
    }

    /// Picks a device (see [`Context::pick_device`]) and creates it with what Tessera can use.
    fn create_device(
        entry: &ash::Entry,
        instance: &ash::Instance,
        desc: &ContextDesc,
    ) -> Result<(vk::PhysicalDevice, ash::Device, u32, EnabledFeatures)> {
        let _ = entry;
        let chosen = Self::pick_device(instance, desc)?;
        let pd = chosen.pd;
        let qf = chosen.queue_family.unwrap_or(0);
        // SAFETY: pd comes from this instance.
        let exts = unsafe { instance.enumerate_device_extension_properties(pd) }
            .call("vkEnumerateDeviceExtensionProperties")?;
        let names: Vec<&CStr> = exts.iter().filter_map(|e| e.extension_name_as_c_str().ok()).collect();
        missing_extensions(&format!("device {:?}", chosen.name), &desc.device_extensions, &names)?;
        let ext_ptrs: Vec<*const i8> = desc.device_extensions.iter().map(|e| e.as_ptr()).collect();
        let available = Self::features_to_enable(instance, &chosen, desc)?;
        let enable_core = vk::PhysicalDeviceFeatures::default()
            .tessellation_shader(available.tessellation_shader)
            .fill_mode_non_solid(available.fill_mode_non_solid)
            .pipeline_statistics_query(available.pipeline_statistics_query)
            .sampler_anisotropy(available.sampler_anisotropy);
        let mut enable13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true);
        let priorities = [1.0f32];
        let queue_infos = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(qf)
            .queue_priorities(&priorities)];
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_infos)
            .enabled_extension_names(&ext_ptrs)
            .enabled_features(&enable_core)
            .push_next(&mut enable13);
        // SAFETY: pd is valid; device_info's pointers refer to live locals.
        let device = unsafe { instance.create_device(pd, &device_info, None) }.call("vkCreateDevice")?;
        Ok((pd, device, qf, available))
    }

    /// The device `desc.device_filter` names, else the best by type (discrete first), among
    /// Vulkan 1.3 devices with a graphics queue.
    fn pick_device(instance: &ash::Instance, desc: &ContextDesc) -> Result<Candidate> {
        // SAFETY: the instance is live.
        let pds = unsafe { instance.enumerate_physical_devices() }.call("vkEnumeratePhysicalDevices")?;
        let mut candidates: Vec<Candidate> = pds
            .iter()
            .map(|&pd| {
                // SAFETY: pd comes from this instance.
                let props = unsafe { instance.get_physical_device_properties(pd) };
                // SAFETY: pd comes from this instance.
                let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
                let queue_family = families
                    .iter()
                    .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
                    .map(|i| i as u32);
                Candidate {
                    pd,
                    name: device_name(&props),
                    props,
                    queue_family,
                }
            })
            .collect();
        let present = if candidates.is_empty() {
            "none".to_string()
        } else {
            candidates
                .iter()
                .map(|c| {
                    format!(
                        "{} ({}, Vulkan {})",
                        c.name,
                        conv::map_device_type_name(c.props.device_type),
                        conv::map_api_version(c.props.api_version)
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        };
        if let Some(filter) = &desc.device_filter {
            let f = filter.to_lowercase();
            candidates.retain(|c| c.name.to_lowercase().contains(&f));
            if candidates.is_empty() {
                return Err(Error::DeviceNotFound {
                    wanted: filter.clone(),
                    present,
                });
            }
        }
        candidates.retain(|c| c.props.api_version >= vk::API_VERSION_1_3 && c.queue_family.is_some());
        candidates.sort_by_key(|c| conv::map_device_type_rank(c.props.device_type));
        candidates.into_iter().next().ok_or(Error::NoSuitableDevice { present })
    }

    /// Everything Tessera can use that the device has (or what `desc.features` asks for); each
    /// scene checks what it needs when it is prepared.
    fn features_to_enable(instance: &ash::Instance, chosen: &Candidate, desc: &ContextDesc) -> Result<EnabledFeatures> {
        let pd = chosen.pd;
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        // SAFETY: pd is valid and f2's chain points to live locals.
        unsafe { instance.get_physical_device_features2(pd, &mut f2) };
        let supported = EnabledFeatures::from_vk(&f2.features, &f13);
        let missing = EnabledFeatures::BASE.missing_from(&supported);
        if !missing.is_empty() {
            return Err(Error::MissingFeatures {
                device: chosen.name.clone(),
                missing,
            });
        }
        // Everything Tessera can use that the device has (or what was asked for); each scene
        // checks what it needs when it is prepared.
        let wanted = desc.features.unwrap_or(supported).union(&EnabledFeatures::BASE);
        Ok(EnabledFeatures {
            tessellation_shader: supported.tessellation_shader && wanted.tessellation_shader,
            fill_mode_non_solid: supported.fill_mode_non_solid && wanted.fill_mode_non_solid,
            pipeline_statistics_query: supported.pipeline_statistics_query && wanted.pipeline_statistics_query,
            sampler_anisotropy: supported.sampler_anisotropy && wanted.sampler_anisotropy,
            ..supported
        })
    }
}

/// `Err(MissingExtensions)` naming those of `wanted` that `have` lacks.
fn missing_extensions(owner: &str, wanted: &[&'static CStr], have: &[&CStr]) -> Result<()> {
    let missing: Vec<String> = wanted
        .iter()
        .filter(|w| !have.contains(w))
        .map(|w| w.to_string_lossy().into_owned())
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(Error::MissingExtensions {
            owner: owner.to_string(),
            missing,
        })
    }
}
