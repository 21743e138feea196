//! A `VkPipelineCache` kept on disk between runs, one file per device and driver.
//!
//! Off by default: on lavapipe (Mesa 22.3) it does not measurably shorten a cold start (the
//! README's startup table: 390 ms against 421 ms, inside the run-to-run spread), because
//! lavapipe compiles shaders at first draw, not at pipeline creation, and Mesa's own disk cache
//! already covers the warm case. `TESSERA_PIPELINE_CACHE=on` keeps it under the user's cache
//! folder (`$XDG_CACHE_HOME/tessera`, else `~/.cache/tessera`); `TESSERA_PIPELINE_CACHE=<folder>`
//! puts it there. A missing, unreadable or foreign file only means an empty cache (the driver
//! checks the header); failing to write it is logged, never an error.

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
    /// The cache file for `ctx`'s device, or `None` when off (the default) or no cache folder
    /// is known.
    pub fn for_context(ctx: &Context) -> Option<Self> {
        let v = std::env::var("TESSERA_PIPELINE_CACHE").ok()?;
        let dir = match v.to_ascii_lowercase().as_str() {
            "" | "off" | "0" | "no" | "false" => return None,
            "on" | "1" | "yes" | "true" => std::env::var_os("XDG_CACHE_HOME")
                .map(PathBuf::from)
                .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?
                .join("tessera"),
            _ => PathBuf::from(v),
        };
        let c = ctx.caps();
        let stem = map_file_stem(&format!(
            "{:04x} {} {} {}",
            c.vendor_id, c.device_name, c.driver_name, c.driver_info
        ));
        Some(PipelineCacheFile {
            path: dir.join(format!("pipelines-{stem}.bin")),
        })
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
        if let Err(e) = crate::output::write_atomic(&self.path, data) {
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
