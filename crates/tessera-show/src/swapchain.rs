//! The window's surface and swapchain: FIFO present, an sRGB format, recreated on resize and on
//! `OUT_OF_DATE`/`SUBOPTIMAL`, and nothing while the window is minimised (zero extent).

use std::sync::Arc;

use tessera_vk::{ash, vk, Context};

use crate::{Error, Result};

/// The surface of one window. Destroyed on drop, before the instance (the viewer drops it
/// before its context).
pub struct Surface {
    // Held, never read: the instance must outlive the surface.
    _ctx: Arc<Context>,
    pub(crate) raw: vk::SurfaceKHR,
    pub(crate) fns: ash::khr::surface::Instance,
}

impl Surface {
    /// Creates the surface of `window` and checks that the context's queue can present to it.
    pub fn new(ctx: &Arc<Context>, window: &winit::window::Window) -> Result<Self> {
        use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
        let display = window.display_handle().map_err(|e| Error::NoDisplay(e.to_string()))?;
        let handle = window.window_handle().map_err(|e| Error::NoDisplay(e.to_string()))?;
        // SAFETY: the instance was created with ash_window's required extensions for this
        // display; the window outlives the surface (the viewer drops the surface first).
        let raw =
            unsafe { ash_window::create_surface(ctx.entry(), ctx.instance(), display.as_raw(), handle.as_raw(), None) }
                .map_err(|e| Error::Surface(format!("vkCreate*SurfaceKHR failed with {e:?}")))?;
        let fns = ash::khr::surface::Instance::new(ctx.entry(), ctx.instance());
        let s = Surface {
            _ctx: ctx.clone(),
            raw,
            fns,
        };
        // SAFETY: the physical device, queue family and surface belong to this instance.
        let ok = unsafe {
            s.fns
                .get_physical_device_surface_support(ctx.physical_device(), ctx.queue_family_index(), raw)
        }
        .unwrap_or(false);
        if !ok {
            return Err(Error::Surface(format!(
                "{} cannot present to this window (no surface support on its graphics queue)",
                ctx.caps().device_name
            )));
        }
        Ok(s)
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the swapchain made from it was destroyed first (field order in the viewer).
        unsafe { self.fns.destroy_surface(self.raw, None) };
    }
}

/// A swapchain and a view of each of its images.
pub struct Swapchain {
    ctx: Arc<Context>,
    fns: ash::khr::swapchain::Device,
    pub(crate) raw: vk::SwapchainKHR,
    pub(crate) images: Vec<vk::Image>,
    pub(crate) views: Vec<vk::ImageView>,
    pub(crate) format: vk::Format,
    pub(crate) extent: vk::Extent2D,
    /// One per image, signalled by the frame that renders into it and waited on by its present.
    pub(crate) rendered: Vec<vk::Semaphore>,
}

/// sRGB formats Tessera's colour targets can be, best first.
const FORMATS: [vk::Format; 2] = [vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB];

/// The format to use among those the surface offers: an 8-bit sRGB one (Tessera writes linear
/// colour and the attachment encodes it, as the offscreen target does).
pub fn map_surface_format(offered: &[vk::SurfaceFormatKHR]) -> Option<vk::SurfaceFormatKHR> {
    FORMATS.iter().find_map(|f| {
        offered
            .iter()
            .find(|o| o.format == *f && o.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
            .copied()
    })
}

/// The extent to ask for: the surface's own where it fixes one, else the window's clamped.
pub fn map_extent(caps: &vk::SurfaceCapabilitiesKHR, window: (u32, u32)) -> vk::Extent2D {
    if caps.current_extent.width != u32::MAX {
        return caps.current_extent;
    }
    vk::Extent2D {
        width: window.0.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
        height: window
            .1
            .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
    }
}

impl Swapchain {
    /// A swapchain for `surface` of the window's size, replacing `old` (which the caller then
    /// drops). `None` while the window has no area (minimised).
    pub fn new(
        ctx: &Arc<Context>,
        surface: &Surface,
        window: (u32, u32),
        old: Option<&Swapchain>,
    ) -> Result<Option<Self>> {
        let pd = ctx.physical_device();
        // SAFETY: surface and physical device belong to this instance.
        let caps = unsafe { surface.fns.get_physical_device_surface_capabilities(pd, surface.raw) }
            .map_err(|e| Error::Surface(format!("vkGetPhysicalDeviceSurfaceCapabilitiesKHR: {e:?}")))?;
        let extent = map_extent(&caps, window);
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        // SAFETY: as above.
        let formats = unsafe { surface.fns.get_physical_device_surface_formats(pd, surface.raw) }
            .map_err(|e| Error::Surface(format!("vkGetPhysicalDeviceSurfaceFormatsKHR: {e:?}")))?;
        let format = map_surface_format(&formats).ok_or_else(|| {
            Error::Surface(format!(
                "the window offers no 8-bit sRGB format (offered: {:?})",
                formats.iter().map(|f| f.format).collect::<Vec<_>>()
            ))
        })?;
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        if !caps.supported_usage_flags.contains(usage) {
            return Err(Error::Surface(
                "the window's images cannot be colour attachments and copied from".into(),
            ));
        }
        let mut count = (caps.min_image_count + 1).max(3);
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.raw));
        let fns = ash::khr::swapchain::Device::new(ctx.instance(), ctx.device());
        // SAFETY: info refers to live locals; the old swapchain (if any) is retired by this call.
        let raw = unsafe { fns.create_swapchain(&info, None) }
            .map_err(|e| Error::Surface(format!("vkCreateSwapchainKHR: {e:?}")))?;
        let mut s = Swapchain {
            ctx: ctx.clone(),
            fns,
            raw,
            images: Vec::new(),
            views: Vec::new(),
            format: format.format,
            extent,
            rendered: Vec::new(),
        };
        s.make_views()?;
        Ok(Some(s))
    }

    fn make_views(&mut self) -> Result<()> {
        let d = self.ctx.device();
        // SAFETY: the swapchain was created from this device.
        self.images = unsafe { self.fns.get_swapchain_images(self.raw) }
            .map_err(|e| Error::Surface(format!("vkGetSwapchainImagesKHR: {e:?}")))?;
        for (i, &image) in self.images.iter().enumerate() {
            let info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(self.format)
                .subresource_range(colour_range());
            // SAFETY: the image belongs to the swapchain, which outlives the view.
            let view = unsafe { d.create_image_view(&info, None) }.map_err(|e| vk_err("vkCreateImageView", e))?;
            self.views.push(view);
            self.ctx.set_name(view, &format!("show.swapchain.view{i}"));
            // SAFETY: plain object creation on a live device.
            let sem = unsafe { d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
                .map_err(|e| vk_err("vkCreateSemaphore", e))?;
            self.rendered.push(sem);
        }
        Ok(())
    }

    /// The next image to render into; `Ok(None)` when the swapchain must be recreated.
    pub fn acquire(&self, signal: vk::Semaphore) -> Result<Option<(u32, bool)>> {
        // SAFETY: the semaphore is unsignalled (its last wait completed: the slot's fence).
        match unsafe {
            self.fns
                .acquire_next_image(self.raw, u64::MAX, signal, vk::Fence::null())
        } {
            Ok((i, suboptimal)) => Ok(Some((i, suboptimal))),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(None),
            Err(e) => Err(vk_err("vkAcquireNextImageKHR", e)),
        }
    }

    /// Presents image `index` once `rendered[index]` is signalled; `Ok(false)` when the
    /// swapchain must be recreated.
    pub fn present(&self, index: u32) -> Result<bool> {
        let waits = [self.rendered[index as usize]];
        let chains = [self.raw];
        let indices = [index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&chains)
            .image_indices(&indices);
        let _queue = self.ctx.lock_queue();
        // SAFETY: the queue is locked; the image was acquired and rendered in this frame.
        match unsafe { self.fns.queue_present(self.ctx.raw_queue(), &info) } {
            Ok(false) => Ok(true),
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(false),
            Err(e) => Err(vk_err("vkQueuePresentKHR", e)),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        let d = self.ctx.device();
        // The viewer waits for the device before dropping a swapchain, so nothing uses these.
        for &v in &self.views {
            // SAFETY: no pending work uses the view (see above).
            unsafe { d.destroy_image_view(v, None) };
        }
        for &s in &self.rendered {
            // SAFETY: no pending work waits on the semaphore (see above).
            unsafe { d.destroy_semaphore(s, None) };
        }
        // SAFETY: its views are gone and the device is idle.
        unsafe { self.fns.destroy_swapchain(self.raw, None) };
    }
}

pub(crate) fn colour_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

pub(crate) fn vk_err(call: &'static str, result: vk::Result) -> Error {
    Error::Vk(tessera_vk::Error::Vk { call, result })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_srgb_format_is_picked_and_a_fixed_extent_kept() {
        let f = |format| vk::SurfaceFormatKHR {
            format,
            color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR,
        };
        let offered = [f(vk::Format::B8G8R8A8_UNORM), f(vk::Format::R8G8B8A8_SRGB)];
        assert_eq!(map_surface_format(&offered).unwrap().format, vk::Format::R8G8B8A8_SRGB);
        assert!(map_surface_format(&[f(vk::Format::B8G8R8A8_UNORM)]).is_none());
        let mut caps = vk::SurfaceCapabilitiesKHR {
            current_extent: vk::Extent2D {
                width: 300,
                height: 200,
            },
            ..Default::default()
        };
        assert_eq!(map_extent(&caps, (10, 10)).width, 300);
        caps.current_extent.width = u32::MAX;
        caps.max_image_extent = vk::Extent2D {
            width: 100,
            height: 100,
        };
        caps.min_image_extent = vk::Extent2D { width: 1, height: 1 };
        assert_eq!(map_extent(&caps, (500, 50)), vk::Extent2D { width: 100, height: 50 });
    }
}
