//! Buffers: each owns its Vulkan buffer and memory and frees both on drop.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use crate::context::Context;
use crate::error::{Error, Result, VkResultExt};

/// A buffer to create.
#[derive(Debug, Clone, Copy)]
pub struct BufferDesc<'a> {
    pub name: &'a str,
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
    pub location: MemoryLocation,
}

/// A buffer and its memory. Freed on drop (see the crate's ownership model).
pub struct Buffer {
    ctx: Arc<Context>,
    raw: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
    name: String,
}

/// Host-mapped device memory (all of it on lavapipe, where device memory is host memory) is
/// backed by transparent huge pages where it is large: it is written once, whole, right after
/// it is made, and 4 KiB faults on that first touch cost more than the copy. No-op elsewhere.
pub(super) fn advise_huge_pages(a: &Allocation) {
    if let Some(p) = a.mapped_ptr() {
        tessera_hugepages::advise(p.as_ptr() as *const u8, a.size() as usize);
    }
}

impl Buffer {
    pub fn new(ctx: &Arc<Context>, desc: &BufferDesc<'_>) -> Result<Self> {
        if desc.size == 0 {
            return Err(Error::Invalid {
                what: format!("buffer {:?}", desc.name),
                why: "size is zero".into(),
            });
        }
        let device = ctx.device();
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { device.create_buffer(&info, None) }.call("vkCreateBuffer")?;
        // SAFETY: raw was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let allocation = ctx.allocator().allocate(&AllocationCreateDesc {
            name: desc.name,
            requirements,
            location: desc.location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: raw has no memory bound and is unused.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(Error::Allocation {
                    name: desc.name.into(),
                    source,
                });
            }
        };
        let buffer = Buffer {
            ctx: ctx.clone(),
            raw,
            allocation: Some(allocation),
            size: desc.size,
            name: desc.name.into(),
        };
        let a = buffer.allocation.as_ref().expect("just set");
        advise_huge_pages(a);
        // SAFETY: the allocation satisfies raw's requirements and is not bound elsewhere.
        unsafe { device.bind_buffer_memory(raw, a.memory(), a.offset()) }.call("vkBindBufferMemory")?;
        ctx.set_name(raw, desc.name);
        ctx.note_objects(1);
        ctx.note_allocation();
        Ok(buffer)
    }

    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }
    pub fn size(&self) -> u64 {
        self.size
    }
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Copies `data` into a host-visible buffer at `offset`.
    pub fn write(&mut self, offset: u64, data: &[u8]) -> Result<()> {
        let name = self.name.clone();
        let size = self.size;
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::Invalid {
                what: format!("buffer {name:?}"),
                why: "not host-visible".into(),
            })?;
        let end = offset
            .checked_add(data.len() as u64)
            .filter(|&e| e <= size)
            .ok_or_else(|| Error::Invalid {
                what: format!("write to buffer {name:?}"),
                why: format!("{} bytes at {offset} exceed its {size} bytes", data.len()),
            })?;
        slice[offset as usize..end as usize].copy_from_slice(data);
        Ok(())
    }

    /// A host-visible buffer's memory, to be written in place.
    pub fn mapped_mut(&mut self) -> Result<&mut [u8]> {
        let (name, size) = (&self.name, self.size as usize);
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .map(|s| &mut s[..size])
            .ok_or_else(|| Error::Invalid {
                what: format!("buffer {name:?}"),
                why: "not host-visible".into(),
            })
    }

    /// The contents of a host-visible buffer.
    pub fn read(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.size as usize])
            .ok_or_else(|| Error::Invalid {
                what: format!("buffer {:?}", self.name),
                why: "not host-visible".into(),
            })
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses this buffer (crate ownership model).
        unsafe { self.ctx.device().destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Err(e) = self.ctx.allocator().free(a) {
                log::error!("freeing {}: {e}", self.name);
            }
        }
    }
}
