//! A context on an engine's own handles: [`ExternalContext`] and [`Context::from_external`].

use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::Allocator;

use crate::caps::device_name;
use crate::context::{Context, DebugUtils};
use crate::error::{Error, Result};
use crate::features::EnabledFeatures;
use crate::messages::MessageLog;

/// Handles created by someone else (a Vulkan engine), for [`Context::from_external`]; the
/// `*CreateDesc` of embedding, as gpu-allocator's `AllocatorCreateDesc` is.
///
/// # Ownership and lifetimes
/// * The caller keeps ownership of everything here. The context never destroys the instance,
///   the device or the allocator, and never waits for the device to go idle.
/// * The caller must not destroy the device before the context and every resource made from it
///   (they hold an `Arc<Context>`) are dropped, and must not drop a resource while a command
///   buffer that uses it is pending: wait on the engine's own fence first.
/// * Memory comes from the caller's `allocator`; Tessera creates no allocator of its own.
/// * `queue` is used only by the synchronous helpers ([`Context::submit_and_wait`], and uploads
///   and readbacks built on it). Those take `queue_lock` when given; an engine that submits to
///   the same queue from other threads passes the lock it uses. Tessera creates a command pool
///   only on the first synchronous submit.
#[derive(Clone)]
pub struct ExternalContext {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue_family_index: u32,
    pub queue: vk::Queue,
    /// The features the caller enabled on `device`; checked against what the device supports.
    pub enabled: EnabledFeatures,
    /// Whether `VK_EXT_debug_utils` is enabled on the instance (object names are set if so).
    pub debug_utils: bool,
    /// The engine's allocator, shared.
    pub allocator: Arc<Mutex<Allocator>>,
    /// The engine's lock around `queue`, if it has one.
    pub queue_lock: Option<Arc<Mutex<()>>>,
    /// Where validation messages go: the engine can forward its messenger's messages into this
    /// log ([`MessageLog::push`]) and read what Tessera sees. `None` makes a fresh log.
    pub message_log: Option<Arc<MessageLog>>,
}

impl ExternalContext {
    /// The engine's handles, with [`EnabledFeatures::BASE`] as what it enabled, no debug
    /// utils, no queue lock and a fresh message log; the `with_*` methods set the rest.
    pub fn new(
        entry: ash::Entry,
        instance: ash::Instance,
        physical_device: vk::PhysicalDevice,
        device: ash::Device,
        queue_family_index: u32,
        queue: vk::Queue,
        allocator: Arc<Mutex<Allocator>>,
    ) -> Self {
        ExternalContext {
            entry,
            instance,
            physical_device,
            device,
            queue_family_index,
            queue,
            enabled: EnabledFeatures::BASE,
            debug_utils: false,
            allocator,
            queue_lock: None,
            message_log: None,
        }
    }

    /// The features the engine enabled on its device ([`EnabledFeatures::from_vk`] reads them
    /// from the structs it passed to `vkCreateDevice`).
    pub fn with_features(mut self, enabled: EnabledFeatures) -> Self {
        self.enabled = enabled;
        self
    }

    /// `VK_EXT_debug_utils` is enabled on the instance: Tessera names its objects.
    pub fn with_debug_utils(mut self) -> Self {
        self.debug_utils = true;
        self
    }

    /// The engine's lock around its queue, taken around every submit Tessera makes.
    pub fn with_queue_lock(mut self, lock: Arc<Mutex<()>>) -> Self {
        self.queue_lock = Some(lock);
        self
    }

    /// The log validation messages go to (the engine's messenger can push into it).
    pub fn with_message_log(mut self, log: Arc<MessageLog>) -> Self {
        self.message_log = Some(log);
        self
    }
}

impl Context {
    /// Wraps an instance, device, queue and allocator that someone else created. Nothing the
    /// caller created is destroyed when the context drops; see [`ExternalContext`] for the
    /// caller's duties.
    ///
    /// Fails, naming the features, when `ext.enabled` lacks `dynamicRendering` or
    /// `synchronization2`, or declares a feature the physical device does not support.
    pub fn from_external(ext: ExternalContext) -> Result<Self> {
        // SAFETY: physical_device belongs to the caller's live instance.
        let props = unsafe { ext.instance.get_physical_device_properties(ext.physical_device) };
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        // SAFETY: the physical device is valid and f2's chain points to live locals.
        unsafe { ext.instance.get_physical_device_features2(ext.physical_device, &mut f2) };
        let supported = EnabledFeatures::from_vk(&f2.features, &f13);
        let unsupported = ext.enabled.missing_from(&supported);
        if !unsupported.is_empty() {
            return Err(Error::Invalid {
                what: "ExternalContext::enabled".into(),
                why: format!(
                    "declares {} but device {:?} does not support {}",
                    unsupported.join(", "),
                    device_name(&props),
                    if unsupported.len() == 1 { "it" } else { "them" }
                ),
            });
        }
        let missing = EnabledFeatures::BASE.missing_from(&ext.enabled);
        if !missing.is_empty() {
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
            ext.message_log.unwrap_or_default(),
            false,
            false,
            Some(ext.allocator),
            ext.queue_lock,
        )
    }
}
