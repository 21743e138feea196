use std::ffi::{c_void, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use crate::conv;
use crate::error::{Error, Result, VkResultExt};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether the Khronos validation layer is enabled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Validation {
    Off,
    /// Enabled; creating the context fails when the layer is not installed.
    On,
}

/// How to create a [`Context`].
#[derive(Debug, Clone)]
pub struct ContextDesc {
    pub app_name: String,
    pub validation: Validation,
    /// Case-insensitive substring of the device name to pick (`TESSERA_DEVICE`).
    pub device_filter: Option<String>,
}

impl ContextDesc {
    /// Reads `TESSERA_VALIDATION` (`1`/`true`/`on` enables) and `TESSERA_DEVICE`.
    pub fn from_env() -> Self {
        let validation = match std::env::var("TESSERA_VALIDATION") {
            Ok(v) if matches!(v.to_ascii_lowercase().as_str(), "1" | "true" | "on" | "yes") => Validation::On,
            _ => Validation::Off,
        };
        let device_filter = std::env::var("TESSERA_DEVICE").ok().filter(|s| !s.trim().is_empty());
        ContextDesc {
            app_name: "tessera".into(),
            validation,
            device_filter,
        }
    }
}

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
    pub timestamp_period_ns: f32,
    /// 0 when the graphics queue cannot write timestamps.
    pub timestamp_valid_bits: u32,
}

impl DeviceCaps {
    pub fn is_cpu(&self) -> bool {
        self.device_type == vk::PhysicalDeviceType::CPU
    }
}

/// The features a context relies on. Required ones are checked at creation; optional ones are
/// used when `true`.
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
    fn missing_required(&self) -> Vec<&'static str> {
        let mut m = Vec::new();
        if !self.tessellation_shader {
            m.push("tessellationShader");
        }
        if !self.fill_mode_non_solid {
            m.push("fillModeNonSolid");
        }
        if !self.dynamic_rendering {
            m.push("dynamicRendering");
        }
        if !self.synchronization2 {
            m.push("synchronization2");
        }
        m
    }
}

/// Handles created by someone else (a Vulkan engine), for [`Context::from_external`].
///
/// The caller keeps ownership: the context never destroys the instance or the device, and the
/// caller must not destroy them before the context and all of its resources are dropped. The
/// caller must also not use `queue` from another thread while Tessera submits to it.
#[derive(Clone)]
pub struct ExternalContext {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue_family_index: u32,
    pub queue: vk::Queue,
    /// The features the caller enabled on `device`.
    pub enabled: EnabledFeatures,
    /// Whether `VK_EXT_debug_utils` is enabled on the instance (object names are set if so).
    pub debug_utils: bool,
}

/// Validation-layer message severity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Warning,
    Error,
}

/// One message from the validation layer or the driver.
#[derive(Debug, Clone)]
pub struct Message {
    pub severity: Severity,
    pub id_name: String,
    pub text: String,
}

/// Collects every validation warning and error. It outlives the context that fills it, so leak
/// reports from device destruction can be checked.
#[derive(Debug, Default)]
pub struct MessageLog {
    messages: Mutex<Vec<Message>>,
}

impl MessageLog {
    fn push(&self, m: Message) {
        if let Ok(mut v) = self.messages.lock() {
            v.push(m);
        }
    }

    /// All warnings and errors so far.
    pub fn problems(&self) -> Vec<Message> {
        self.messages.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// Removes and returns all messages so far.
    pub fn take(&self) -> Vec<Message> {
        self.messages
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }
}

struct DebugUtils {
    instance_fn: ash::ext::debug_utils::Instance,
    device_fn: ash::ext::debug_utils::Device,
    /// Null when the instance is not ours.
    messenger: vk::DebugUtilsMessengerEXT,
}

/// The Vulkan instance, device, queue and allocator that every resource hangs off.
pub struct Context {
    // Kept so the loader library stays mapped for the instance's lifetime.
    _entry: ash::Entry,
    instance: ash::Instance,
    physical_device: vk::PhysicalDevice,
    device: ash::Device,
    queue_family_index: u32,
    queue: Mutex<vk::Queue>,
    command_pool: Mutex<vk::CommandPool>,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    debug: Option<DebugUtils>,
    caps: DeviceCaps,
    log: Arc<MessageLog>,
    owns_device: bool,
    validation: bool,
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    let sev = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        Severity::Error
    } else {
        Severity::Warning
    };
    // SAFETY: the layer passes a valid callback-data struct for the duration of the call.
    let data = unsafe { &*data };
    let text = if data.p_message.is_null() {
        String::new()
    } else {
        // SAFETY: p_message is a NUL-terminated string owned by the layer for this call.
        unsafe { CStr::from_ptr(data.p_message) }.to_string_lossy().into_owned()
    };
    let id_name = if data.p_message_id_name.is_null() {
        String::new()
    } else {
        // SAFETY: as above, NUL-terminated and valid for this call.
        unsafe { CStr::from_ptr(data.p_message_id_name) }
            .to_string_lossy()
            .into_owned()
    };
    match sev {
        Severity::Error => log::error!("vulkan: {text}"),
        Severity::Warning => log::warn!("vulkan: {text}"),
    }
    if !user.is_null() {
        // SAFETY: `user` is `Arc::as_ptr` of the context's MessageLog, which the context keeps alive
        // until after the messenger is destroyed.
        let log = unsafe { &*(user as *const MessageLog) };
        log.push(Message {
            severity: sev,
            id_name,
            text,
        });
    }
    vk::FALSE
}

fn device_name(props: &vk::PhysicalDeviceProperties) -> String {
    props
        .device_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_else(|_| "<unnamed>".into())
}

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
        let has_debug_utils = exts
            .iter()
            .any(|e| e.extension_name_as_c_str().ok() == Some(ash::ext::debug_utils::NAME));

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
        let ext_ptrs: Vec<*const i8> = if has_debug_utils {
            vec![ash::ext::debug_utils::NAME.as_ptr()]
        } else {
            vec![]
        };
        let log = Arc::new(MessageLog::default());
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(debug_callback))
            .user_data(Arc::as_ptr(&log) as *mut c_void);
        let mut instance_info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_ptrs)
            .enabled_extension_names(&ext_ptrs);
        if has_debug_utils && validation {
            // Chained so that messages from vkCreateInstance/vkDestroyInstance are caught too.
            instance_info = instance_info.push_next(&mut messenger_info);
        }
        // SAFETY: every pointer in instance_info refers to locals that outlive this call.
        let instance = unsafe { entry.create_instance(&instance_info, None) }.call("vkCreateInstance")?;

        let mut ctx_debug_instance = None;
        let mut messenger = vk::DebugUtilsMessengerEXT::null();
        if has_debug_utils {
            let f = ash::ext::debug_utils::Instance::new(&entry, &instance);
            if validation {
                // SAFETY: the instance is live and the callback's user data (the log) outlives the messenger.
                match unsafe { f.create_debug_utils_messenger(&messenger_info, None) } {
                    Ok(m) => messenger = m,
                    Err(e) => {
                        // SAFETY: nothing else was created from this instance yet.
                        unsafe { instance.destroy_instance(None) };
                        return Err(Error::Vk {
                            call: "vkCreateDebugUtilsMessengerEXT",
                            result: e,
                        });
                    }
                }
            }
            ctx_debug_instance = Some(f);
        }

        let result = Self::create_device(&entry, &instance, desc);
        let (physical_device, device, queue_family_index, enabled) = match result {
            Ok(v) => v,
            Err(e) => {
                if let Some(f) = &ctx_debug_instance {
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
        let debug = ctx_debug_instance.map(|instance_fn| DebugUtils {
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
        )
    }

    fn create_device(
        entry: &ash::Entry,
        instance: &ash::Instance,
        desc: &ContextDesc,
    ) -> Result<(vk::PhysicalDevice, ash::Device, u32, EnabledFeatures)> {
        let _ = entry;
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
        let chosen = candidates
            .into_iter()
            .next()
            .ok_or(Error::NoSuitableDevice { present })?;
        let pd = chosen.pd;
        let qf = chosen.queue_family.unwrap_or(0);

        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        // SAFETY: pd is valid and f2's chain points to live locals.
        unsafe { instance.get_physical_device_features2(pd, &mut f2) };
        let core = f2.features;
        let available = EnabledFeatures {
            tessellation_shader: core.tessellation_shader == vk::TRUE,
            fill_mode_non_solid: core.fill_mode_non_solid == vk::TRUE,
            dynamic_rendering: f13.dynamic_rendering == vk::TRUE,
            synchronization2: f13.synchronization2 == vk::TRUE,
            pipeline_statistics_query: core.pipeline_statistics_query == vk::TRUE,
            sampler_anisotropy: core.sampler_anisotropy == vk::TRUE,
        };
        let missing = available.missing_required();
        if !missing.is_empty() {
            return Err(Error::MissingFeatures {
                device: chosen.name,
                missing,
            });
        }
        let enable_core = vk::PhysicalDeviceFeatures::default()
            .tessellation_shader(true)
            .fill_mode_non_solid(true)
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
            .enabled_features(&enable_core)
            .push_next(&mut enable13);
        // SAFETY: pd is valid; device_info's pointers refer to live locals.
        let device = unsafe { instance.create_device(pd, &device_info, None) }.call("vkCreateDevice")?;
        Ok((pd, device, qf, available))
    }

    /// Wraps an instance, device and queue that someone else created. Nothing the caller created
    /// is destroyed when the context drops; see [`ExternalContext`] for the caller's duties.
    pub fn from_external(ext: ExternalContext) -> Result<Self> {
        let missing = ext.enabled.missing_required();
        if !missing.is_empty() {
            // SAFETY: physical_device belongs to the caller's live instance.
            let props = unsafe { ext.instance.get_physical_device_properties(ext.physical_device) };
            return Err(Error::MissingFeatures {
                device: device_name(&props),
                missing,
            });
        }
        let debug = ext.debug_utils.then(|| DebugUtils {
            instance_fn: ash::ext::debug_utils::Instance::new(&ext.entry, &ext.instance),
            device_fn: ash::ext::debug_utils::Device::new(&ext.instance, &ext.device),
            messenger: vk::DebugUtilsMessengerEXT::null(),
        });
        Self::finish(
            ext.entry,
            ext.instance,
            ext.physical_device,
            ext.device,
            ext.queue_family_index,
            Some(ext.queue),
            ext.enabled,
            debug,
            Arc::new(MessageLog::default()),
            false,
            false,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        entry: ash::Entry,
        instance: ash::Instance,
        physical_device: vk::PhysicalDevice,
        device: ash::Device,
        queue_family_index: u32,
        queue: Option<vk::Queue>,
        enabled: EnabledFeatures,
        debug: Option<DebugUtils>,
        log: Arc<MessageLog>,
        owns_device: bool,
        validation: bool,
    ) -> Result<Self> {
        let queue = queue.unwrap_or_else(|| {
            // SAFETY: the device was created with one queue in this family.
            unsafe { device.get_device_queue(queue_family_index, 0) }
        });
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
        let caps = DeviceCaps {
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
            timestamp_period_ns: props.limits.timestamp_period,
            timestamp_valid_bits,
        };

        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family_index)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: the device is live.
        let command_pool = unsafe { device.create_command_pool(&pool_info, None) }.call("vkCreateCommandPool")?;

        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: {
                let mut d = gpu_allocator::AllocatorDebugSettings::default();
                d.log_leaks_on_shutdown = true;
                d
            },
            buffer_device_address: false,
            allocation_sizes: gpu_allocator::AllocationSizes::default(),
        })
        .map_err(|source| Error::Allocation {
            name: "allocator".into(),
            source,
        })?;

        let ctx = Context {
            _entry: entry,
            instance,
            physical_device,
            device,
            queue_family_index,
            queue: Mutex::new(queue),
            command_pool: Mutex::new(command_pool),
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            debug,
            caps,
            log,
            owns_device,
            validation,
        };
        ctx.set_name(command_pool, "tessera.command_pool");
        log::info!(
            "vulkan device: {} ({}), driver {} {}, API {}",
            ctx.caps.device_name,
            conv::map_device_type_name(ctx.caps.device_type),
            ctx.caps.driver_name,
            ctx.caps.driver_info,
            conv::map_api_version(ctx.caps.api_version)
        );
        Ok(ctx)
    }

    pub fn device(&self) -> &ash::Device {
        &self.device
    }
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }
    pub fn queue_family_index(&self) -> u32 {
        self.queue_family_index
    }
    pub fn caps(&self) -> &DeviceCaps {
        &self.caps
    }
    /// Whether the validation layer is on for this context.
    pub fn validation_enabled(&self) -> bool {
        self.validation
    }
    /// The shared log of validation warnings and errors.
    pub fn message_log(&self) -> Arc<MessageLog> {
        self.log.clone()
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A poisoned allocator means a panic mid-allocation elsewhere; its state is still usable.
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }
    pub(crate) fn queue(&self) -> MutexGuard<'_, vk::Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }
    pub(crate) fn command_pool(&self) -> MutexGuard<'_, vk::CommandPool> {
        self.command_pool.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Gives a Vulkan object a debug name (shown by validation messages and debuggers).
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(d) = &self.debug else { return };
        let Ok(cname) = CString::new(name) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&cname);
        // SAFETY: the handle belongs to this device and the name outlives the call.
        if let Err(e) = unsafe { d.device_fn.set_debug_utils_object_name(&info) } {
            log::debug!("naming {name} failed: {e:?}");
        }
    }

    /// Whether object names are being set.
    pub fn debug_names(&self) -> bool {
        self.debug.is_some()
    }

    /// Waits until the device has finished all submitted work.
    pub fn wait_idle(&self) -> Result<()> {
        // Holding the queue lock keeps other threads from submitting while we wait.
        let _q = self.queue();
        // SAFETY: the device is live; queue access is externally synchronised by the lock above.
        unsafe { self.device.device_wait_idle() }.call("vkDeviceWaitIdle")
    }

    /// Format features for optimal tiling.
    pub fn format_features(&self, format: vk::Format) -> vk::FormatFeatureFlags {
        // SAFETY: the physical device belongs to this instance.
        unsafe {
            self.instance
                .get_physical_device_format_properties(self.physical_device, format)
        }
        .optimal_tiling_features
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: waiting on our own device; errors (device lost) still let us tear down.
        if let Err(e) = unsafe { self.device.device_wait_idle() } {
            log::error!("vkDeviceWaitIdle during teardown: {e:?}");
        }
        let pool = *self.command_pool.get_mut().unwrap_or_else(|p| p.into_inner());
        // SAFETY: the device is idle, so no command buffer from this pool is pending.
        unsafe { self.device.destroy_command_pool(pool, None) };
        // SAFETY: dropped exactly once, here, before the device it allocates from is destroyed.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        if !self.owns_device {
            return;
        }
        // SAFETY: all resources hold an Arc<Context>, so none remain; the device is idle.
        unsafe { self.device.destroy_device(None) };
        if let Some(d) = &self.debug {
            if d.messenger != vk::DebugUtilsMessengerEXT::null() {
                // SAFETY: the messenger was created from our instance; the device is gone.
                unsafe { d.instance_fn.destroy_debug_utils_messenger(d.messenger, None) };
            }
        }
        // SAFETY: every child object of the instance has been destroyed above.
        unsafe { self.instance.destroy_instance(None) };
    }
}
