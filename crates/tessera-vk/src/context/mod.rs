//! The [`Context`]: instance, device, queue and allocator, owned or borrowed from an engine.

use std::ffi::{CStr, CString};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use crate::caps::{device_caps, DeviceCaps};
use crate::conv;
use crate::error::{Error, Result, VkResultExt};
use crate::features::EnabledFeatures;
use crate::messages::MessageLog;

mod create;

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
    /// Enable only these of the optional features (`None`: every one the device has). The
    /// base features ([`EnabledFeatures::BASE`]) are always enabled.
    pub features: Option<EnabledFeatures>,
    /// Instance extensions beyond Tessera's own (a window's surface extensions, from
    /// `ash_window::enumerate_required_extensions`); creating the context fails when one is
    /// missing.
    pub instance_extensions: Vec<&'static CStr>,
    /// Device extensions beyond Tessera's own (`VK_KHR_swapchain` for a window).
    pub device_extensions: Vec<&'static CStr>,
}

impl Default for ContextDesc {
    /// No validation, any device, every optional feature, no extra extensions.
    fn default() -> Self {
        ContextDesc {
            app_name: "tessera".into(),
            validation: Validation::Off,
            device_filter: None,
            features: None,
            instance_extensions: Vec::new(),
            device_extensions: Vec::new(),
        }
    }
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
            validation,
            device_filter,
            ..ContextDesc::default()
        }
    }
}

/// What a context has created, counted as it happens (for tests that prove a frame creates
/// nothing). Read with [`Context::counters`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Memory allocations made through the allocator.
    pub allocations: u64,
    /// Vulkan objects created (buffers, images, views, samplers, pools, descriptor sets, pipelines, …).
    pub objects: u64,
    /// Bytes copied from staging buffers to the device.
    pub upload_bytes: u64,
    /// Queue submissions made by Tessera itself.
    pub submits: u64,
}

/// Live GPU memory, from [`Context::memory_report`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MemoryReport {
    pub allocations: usize,
    pub allocated_bytes: u64,
    pub blocks: usize,
    pub capacity_bytes: u64,
}

#[derive(Default)]
struct AtomicCounters {
    allocations: AtomicU64,
    objects: AtomicU64,
    upload_bytes: AtomicU64,
    submits: AtomicU64,
}

pub(crate) struct DebugUtils {
    pub(crate) instance_fn: ash::ext::debug_utils::Instance,
    pub(crate) device_fn: ash::ext::debug_utils::Device,
    /// Null when the instance is not ours.
    pub(crate) messenger: vk::DebugUtilsMessengerEXT,
}

/// The Vulkan instance, device, queue and allocator that every resource hangs off.
pub struct Context {
    // Kept so the loader library stays mapped for the instance's lifetime.
    _entry: ash::Entry,
    instance: ash::Instance,
    physical_device: vk::PhysicalDevice,
    device: ash::Device,
    queue_family_index: u32,
    queue: vk::Queue,
    queue_lock: Arc<Mutex<()>>,
    /// Created on the first synchronous submit.
    command_pool: Mutex<Option<vk::CommandPool>>,
    /// `None` only during drop.
    allocator: Option<Arc<Mutex<Allocator>>>,
    counters: AtomicCounters,
    debug: Option<DebugUtils>,
    caps: DeviceCaps,
    log: Arc<MessageLog>,
    owns_device: bool,
    validation: bool,
}

impl Context {
    #[allow(clippy::too_many_arguments)] // every field of a Context, from two very different callers
    pub(crate) fn finish(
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
        allocator: Option<Arc<Mutex<Allocator>>>,
        queue_lock: Option<Arc<Mutex<()>>>,
    ) -> Result<Self> {
        let queue = queue.unwrap_or_else(|| {
            // SAFETY: the device was created with one queue in this family.
            unsafe { device.get_device_queue(queue_family_index, 0) }
        });
        let caps = device_caps(&instance, physical_device, queue_family_index, enabled);

        let allocator = match allocator {
            Some(a) => a,
            None => Arc::new(Mutex::new(
                Allocator::new(&AllocatorCreateDesc {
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
                })?,
            )),
        };

        let ctx = Context {
            _entry: entry,
            instance,
            physical_device,
            device,
            queue_family_index,
            queue,
            queue_lock: queue_lock.unwrap_or_default(),
            command_pool: Mutex::new(None),
            allocator: Some(allocator),
            counters: AtomicCounters::default(),
            debug,
            caps,
            log,
            owns_device,
            validation,
        };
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
    /// The loader entry the instance was created from (for extension loaders such as
    /// `ash::khr::surface::Instance`).
    pub fn entry(&self) -> &ash::Entry {
        &self._entry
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

    /// What gpu-allocator holds right now: live allocations and their bytes, and the memory
    /// blocks under them (gpu-allocator's `generate_report`, summed). For soak tests and tools.
    pub fn memory_report(&self) -> MemoryReport {
        let r = self.allocator().generate_report();
        MemoryReport {
            allocations: r.allocations.len(),
            allocated_bytes: r.total_allocated_bytes,
            blocks: r.blocks.len(),
            capacity_bytes: r.total_capacity_bytes,
        }
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        let a = self
            .allocator
            .as_ref()
            .expect("the allocator lives until the context drops");
        // A poisoned allocator means a panic mid-allocation elsewhere; its state is still usable.
        a.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The allocator all of Tessera's memory comes from (the engine's, for an external context).
    pub fn shared_allocator(&self) -> Arc<Mutex<Allocator>> {
        self.allocator
            .clone()
            .expect("the allocator lives until the context drops")
    }

    /// The raw queue; submissions to it must hold [`Context::lock_queue`].
    pub fn raw_queue(&self) -> vk::Queue {
        self.queue
    }

    /// Locks the queue (the engine's lock for an external context that gave one).
    pub fn lock_queue(&self) -> MutexGuard<'_, ()> {
        self.queue_lock.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The command pool for synchronous submits, created on first use.
    pub(crate) fn command_pool(&self) -> Result<MutexGuard<'_, Option<vk::CommandPool>>> {
        let mut pool = self.command_pool.lock().unwrap_or_else(|p| p.into_inner());
        if pool.is_none() {
            let info = vk::CommandPoolCreateInfo::default()
                .queue_family_index(self.queue_family_index)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
            // SAFETY: the device is live.
            let p = unsafe { self.device.create_command_pool(&info, None) }.call("vkCreateCommandPool")?;
            self.set_name(p, "tessera.command_pool");
            self.note_objects(1);
            *pool = Some(p);
        }
        Ok(pool)
    }

    /// What this context has created so far.
    pub fn counters(&self) -> Counters {
        let c = &self.counters;
        Counters {
            allocations: c.allocations.load(Ordering::Relaxed),
            objects: c.objects.load(Ordering::Relaxed),
            upload_bytes: c.upload_bytes.load(Ordering::Relaxed),
            submits: c.submits.load(Ordering::Relaxed),
        }
    }

    /// Counts `n` Vulkan objects created on this device (crates that create objects call it).
    pub fn note_objects(&self, n: u64) {
        self.counters.objects.fetch_add(n, Ordering::Relaxed);
    }
    pub(crate) fn note_allocation(&self) {
        self.counters.allocations.fetch_add(1, Ordering::Relaxed);
    }
    pub(crate) fn note_upload(&self, bytes: u64) {
        self.counters.upload_bytes.fetch_add(bytes, Ordering::Relaxed);
    }
    pub(crate) fn note_submit(&self) {
        self.counters.submits.fetch_add(1, Ordering::Relaxed);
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

    /// Waits until the device has finished all submitted work. Tessera calls it only on
    /// contexts it owns; an engine decides for its own device.
    pub fn wait_idle(&self) -> Result<()> {
        // Holding the queue lock keeps other threads from submitting while we wait.
        let _q = self.lock_queue();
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
        // Every synchronous submit waited for its fence, so no command buffer from the pool is
        // pending; an engine's device is not waited on. Our own device is, before it is destroyed.
        if self.owns_device {
            // SAFETY: waiting on our own device; errors (device lost) still let us tear down.
            if let Err(e) = unsafe { self.device.device_wait_idle() } {
                log::error!("vkDeviceWaitIdle during teardown: {e:?}");
            }
        }
        if let Some(pool) = self.command_pool.get_mut().unwrap_or_else(|p| p.into_inner()).take() {
            // SAFETY: no command buffer from this pool is pending (see above).
            unsafe { self.device.destroy_command_pool(pool, None) };
        }
        // Our clone of the allocator goes first; when we own the device it is the last one, so
        // the allocator frees its memory blocks before the device is destroyed. gpu-allocator
        // would only log a leaked allocation and free its block itself, so the layer never sees
        // it: report every allocation still live in our own allocator as an error instead.
        if let Some(a) = self.allocator.take() {
            if self.owns_device {
                let report = a.lock().unwrap_or_else(|p| p.into_inner()).generate_report();
                for leak in &report.allocations {
                    self.log.push(crate::messages::Message {
                        severity: crate::messages::Severity::Error,
                        id_name: "tessera-allocation-leak".into(),
                        text: format!(
                            "allocation {:?} ({} bytes) was never freed before the context was destroyed",
                            leak.name, leak.size
                        ),
                    });
                    log::error!("leaked GPU allocation {:?} ({} bytes)", leak.name, leak.size);
                }
            }
            drop(a);
        }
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
