use ash::vk;

/// Everything that can go wrong in the device layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot load the Vulkan loader ({0}); install libvulkan1 and mesa-vulkan-drivers")]
    Loader(String),

    #[error("{call} failed with {result:?}")]
    Vk { call: &'static str, result: vk::Result },

    #[error(
        "validation was requested (TESSERA_VALIDATION) but VK_LAYER_KHRONOS_validation is not \
         installed; install vulkan-validationlayers or unset TESSERA_VALIDATION"
    )]
    ValidationLayerMissing,

    #[error("no Vulkan device matches TESSERA_DEVICE={wanted:?}; devices present: {present}")]
    DeviceNotFound { wanted: String, present: String },

    #[error(
        "no Vulkan 1.3 device with a graphics queue was found (devices present: {present}); \
         install mesa-vulkan-drivers for the lavapipe CPU device"
    )]
    NoSuitableDevice { present: String },

    #[error(
        "device {device:?} lacks required features: {}; pick another with TESSERA_DEVICE=<name>",
        missing.join(", ")
    )]
    MissingFeatures { device: String, missing: Vec<&'static str> },

    #[error("{owner} lacks the extensions {}; a window needs a display and a presenting driver", missing.join(", "))]
    MissingExtensions { owner: String, missing: Vec<String> },

    #[error("GPU memory allocation for {name:?} failed: {source}")]
    Allocation {
        name: String,
        #[source]
        source: gpu_allocator::AllocationError,
    },

    #[error("shader {0:?} is missing from the embedded SPIR-V table (build.rs compiles it from shaders/)")]
    MissingShader(String),

    #[error("shader {name:?} is not SPIR-V: {why}")]
    BadSpirv { name: String, why: String },

    #[error("invalid {what}: {why}")]
    Invalid { what: String, why: String },
}

/// The device layer's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) trait VkResultExt<T> {
    fn call(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for std::result::Result<T, vk::Result> {
    fn call(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vk { call, result })
    }
}
