//! Validation-layer messages: the log that collects them and the debug-utils callback that fills it.

use std::ffi::{c_void, CStr};
use std::sync::Mutex;

use ash::vk;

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
    /// Adds a message. An engine with its own debug messenger forwards what it receives here
    /// (or passes [`debug_callback`] with this log as user data) so Tessera's tests and
    /// `--stats` see the same messages.
    pub fn push(&self, m: Message) {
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

/// A `PFN_vkDebugUtilsMessengerCallbackEXT` that logs through `log` and, when `user` is
/// `Arc::as_ptr` of a [`MessageLog`], appends to that log.
///
/// # Safety
/// Called by the Vulkan loader only. `user` must be null or point to a `MessageLog` that outlives
/// the messenger it is registered with.
pub unsafe extern "system" fn debug_callback(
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
