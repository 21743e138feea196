//! A `VkPipelineCache` kept on disk between runs, one file per device and driver.
//!
//! The caller picks the folder (the `tessera` CLI reads `TESSERA_PIPELINE_CACHE`; an engine
//! usually has its own cache). On lavapipe (Mesa 22.3) it does not measurably shorten a cold
//! start (390 ms against 421 ms, inside the run-to-run spread; docs/measurements.md), because
//! lavapipe compiles shaders at first draw, not at pipeline creation, and Mesa's own disk cache
//! already covers the warm case. A missing, unreadable or foreign file only means an empty cache
//! (the driver checks the header); failing to write it is logged, never an error.

use std::path::PathBuf;

use tessera_vk::Context;

/// Where one device's pipeline cache lives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PipelineCacheFile {
    pub path: PathBuf,
}

/// A file-name-safe form of `s`.
pub fn map_file_stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect::<String>()
        .split('-')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("-")
}

impl PipelineCacheFile {
    /// The cache file for `ctx`'s device in `dir`.
    pub fn in_dir(dir: &std::path::Path, ctx: &Context) -> Self {
        let c = ctx.caps();
        let stem = map_file_stem(&format!(
            "{:04x} {} {} {}",
            c.vendor_id, c.device_name, c.driver_name, c.driver_info
        ));
        PipelineCacheFile {
            path: dir.join(format!("pipelines-{stem}.bin")),
        }
    }

    /// The stored data, if any.
    pub fn load(&self) -> Option<Vec<u8>> {
        std::fs::read(&self.path).ok().filter(|d| !d.is_empty())
    }

    /// Stores `data` atomically (temporary file, then rename); failures are logged.
    pub fn save(&self, data: &[u8]) {
        if let Some(dir) = self.path.parent() {
            if let Err(e) = std::fs::create_dir_all(dir) {
                log::warn!("pipeline cache: cannot create {}: {e}", dir.display());
                return;
            }
        }
        if let Err(e) = crate::atomic::write_atomic(&self.path, data) {
            log::warn!("pipeline cache: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_names_become_safe_file_stems() {
        assert_eq!(
            map_file_stem("10005 llvmpipe (LLVM 15.0.6, 256 bits) llvmpipe Mesa 22.3.6"),
            "10005-llvmpipe-llvm-15-0-6-256-bits-llvmpipe-mesa-22-3-6"
        );
    }
}
