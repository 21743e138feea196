//! The example engine's own Vulkan: instance, device, queue and allocator with its debug
//! messenger (`Engine`), its two frames in flight with their targets and readbacks (`Frames`),
//! the box it draws itself (`BoxDraw`) and its dynamic-rendering pass. None of this is Tessera's.

use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

use glam::{Mat4, Vec3};
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc};
use gpu_allocator::MemoryLocation;
use tessera::{ash, gpu_allocator, vk};

use super::{AnyResult, EngineOptions, EXAMPLE_SHADERS};

pub static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// The engine's own messenger: it keeps every message and forwards it into Tessera's log.
unsafe extern "system" fn engine_messenger(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the loader passes valid callback data for the duration of the call.
    let text = unsafe { CStr::from_ptr((*data).p_message) }
        .to_string_lossy()
        .into_owned();
    eprintln!("engine messenger: {text}");
    if let Ok(mut m) = MESSAGES.lock() {
        m.push(text.clone());
    }
    if !user.is_null() {
        // SAFETY: user data is the Tessera MessageLog the engine keeps alive past the messenger.
        let log = unsafe { &*(user as *const tessera::MessageLog) };
        let severity = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            tessera::Severity::Error
        } else {
            tessera::Severity::Warning
        };
        log.push(tessera::Message {
            severity,
            id_name: String::new(),
            text,
        });
    }
    vk::FALSE
}

pub struct EngineImage {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub memory: Option<Allocation>,
}

pub fn engine_image(
    device: &ash::Device,
    alloc: &Mutex<Allocator>,
    format: vk::Format,
    (w, h): (u32, u32),
    samples: vk::SampleCountFlags,
    usage: vk::ImageUsageFlags,
    aspect: vk::ImageAspectFlags,
) -> AnyResult<EngineImage> {
    let info = vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(format)
        .extent(vk::Extent3D {
            width: w,
            height: h,
            depth: 1,
        })
        .mip_levels(1)
        .array_layers(1)
        .samples(samples)
        .usage(usage);
    // SAFETY: valid create info on the engine's live device.
    let image = unsafe { device.create_image(&info, None) }?;
    // SAFETY: the image was just created.
    let requirements = unsafe { device.get_image_memory_requirements(image) };
    let memory = alloc.lock().unwrap().allocate(&AllocationCreateDesc {
        name: "engine.target",
        requirements,
        location: MemoryLocation::GpuOnly,
        linear: false,
        allocation_scheme: AllocationScheme::GpuAllocatorManaged,
    })?;
    // SAFETY: the allocation satisfies the image's requirements.
    unsafe { device.bind_image_memory(image, memory.memory(), memory.offset()) }?;
    let range = vk::ImageSubresourceRange::default()
        .aspect_mask(aspect)
        .level_count(1)
        .layer_count(1);
    let view_info = vk::ImageViewCreateInfo::default()
        .image(image)
        .view_type(vk::ImageViewType::TYPE_2D)
        .format(format)
        .subresource_range(range);
    // SAFETY: the image is bound to memory.
    let view = unsafe { device.create_image_view(&view_info, None) }?;
    Ok(EngineImage {
        image,
        view,
        memory: Some(memory),
    })
}

pub fn barrier(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    (old, new): (vk::ImageLayout, vk::ImageLayout),
    (src, dst): (vk::PipelineStageFlags2, vk::PipelineStageFlags2),
) {
    let b = [vk::ImageMemoryBarrier2::default()
        .image(image)
        .old_layout(old)
        .new_layout(new)
        .src_stage_mask(src)
        .src_access_mask(vk::AccessFlags2::MEMORY_WRITE)
        .dst_stage_mask(dst)
        .dst_access_mask(vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE)
        .subresource_range(
            vk::ImageSubresourceRange::default()
                .aspect_mask(aspect)
                .level_count(1)
                .layer_count(1),
        )];
    // SAFETY: cmd is recording outside a rendering pass.
    unsafe { device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&b)) };
}

/// The engine's pipeline for its box.
pub fn box_pipeline(
    device: &ash::Device,
    layout: vk::PipelineLayout,
    color: vk::Format,
    depth: vk::Format,
    samples: vk::SampleCountFlags,
    compare: vk::CompareOp,
) -> AnyResult<(vk::Pipeline, [vk::ShaderModule; 2])> {
    let module = |name: &str| -> AnyResult<vk::ShaderModule> {
        let bytes = EXAMPLE_SHADERS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or("engine shader")?
            .1;
        let words = ash::util::read_spv(&mut std::io::Cursor::new(bytes))?;
        // SAFETY: valid SPIR-V compiled at build time.
        Ok(unsafe { device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None) }?)
    };
    let modules = [module("engine_box.vert")?, module("engine_box.frag")?];
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(modules[0])
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(modules[1])
            .name(c"main"),
    ];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
    let ia = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let vp = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let rs = vk::PipelineRasterizationStateCreateInfo::default()
        .cull_mode(vk::CullModeFlags::NONE)
        .line_width(1.0);
    let ms = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
    let ds = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(compare);
    let att = [vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA)];
    let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&att);
    let dynamic = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dy = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
    let formats = [color];
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&formats)
        .depth_attachment_format(depth)
        .stencil_attachment_format(depth);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&ia)
        .viewport_state(&vp)
        .rasterization_state(&rs)
        .multisample_state(&ms)
        .depth_stencil_state(&ds)
        .color_blend_state(&cb)
        .dynamic_state(&dy)
        .layout(layout)
        .push_next(&mut rendering);
    // SAFETY: every pointer in `info` refers to locals alive for this call.
    let p =
        unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) }.map_err(|(_, e)| e)?;
    Ok((p[0], modules))
}

/// The engine's own Vulkan objects: instance, messenger, device, queue, allocator.
pub struct Engine {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub debug: ash::ext::debug_utils::Instance,
    pub messenger: vk::DebugUtilsMessengerEXT,
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub allocator: Arc<Mutex<Allocator>>,
    /// Tessera's message log, which the engine's messenger forwards into.
    pub tessera_log: Arc<tessera::MessageLog>,
}

impl Engine {
    /// An instance with the validation layer and a messenger, a device with one queue and the
    /// features the scene needs, and an allocator.
    pub fn new() -> AnyResult<Engine> {
        // SAFETY: loading the system loader.
        let entry = unsafe { ash::Entry::load() }?;
        let tessera_log = Arc::new(tessera::MessageLog::default());
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(engine_messenger))
            .user_data(Arc::as_ptr(&tessera_log) as *mut c_void);
        let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let exts = [ash::ext::debug_utils::NAME.as_ptr()];
        let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
        let sync = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut validation_features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&sync);
        let info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&exts)
            .push_next(&mut messenger_info)
            .push_next(&mut validation_features);
        // SAFETY: valid create info.
        let instance = unsafe { entry.create_instance(&info, None) }?;
        let debug = ash::ext::debug_utils::Instance::new(&entry, &instance);
        // SAFETY: the instance is live; the log outlives the messenger.
        let messenger = unsafe { debug.create_debug_utils_messenger(&messenger_info, None) }?;
        // SAFETY: the instance is live.
        let physical_device = unsafe { instance.enumerate_physical_devices() }?[0];
        let (device, queue) = Self::device(&instance, physical_device)?;
        let allocator = Arc::new(Mutex::new(Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })?));
        Ok(Engine {
            entry,
            instance,
            debug,
            messenger,
            physical_device,
            device,
            queue,
            allocator,
            tessera_log,
        })
    }

    /// The device, with dynamic rendering, synchronization2, tessellation and anisotropy.
    pub fn device(instance: &ash::Instance, pd: vk::PhysicalDevice) -> AnyResult<(ash::Device, vk::Queue)> {
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true);
        let core = Self::core_features();
        let prio = [1.0];
        let qi = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(0)
            .queue_priorities(&prio)];
        let dinfo = vk::DeviceCreateInfo::default()
            .queue_create_infos(&qi)
            .enabled_features(&core)
            .push_next(&mut f13);
        // SAFETY: valid create info for a live physical device.
        let device = unsafe { instance.create_device(pd, &dinfo, None) }?;
        // SAFETY: one queue was requested in family 0.
        let queue = unsafe { device.get_device_queue(0, 0) };
        Ok((device, queue))
    }

    pub fn core_features() -> vk::PhysicalDeviceFeatures {
        vk::PhysicalDeviceFeatures::default()
            .tessellation_shader(true)
            .sampler_anisotropy(true)
    }

    /// Tessera's counters and the allocator's live allocations.
    pub fn counters(&self, ctx: &tessera::Context) -> (tessera::stats::Counters, usize) {
        (
            ctx.counters(),
            self.allocator.lock().unwrap().generate_report().allocations.len(),
        )
    }

    /// Destroys the device, messenger and instance (everything made from them is gone).
    pub fn destroy(self) -> AnyResult<()> {
        drop(Arc::try_unwrap(self.allocator).map_err(|_| "Tessera kept the engine's allocator")?);
        // SAFETY: no child objects of the device remain.
        unsafe { self.device.destroy_device(None) };
        // SAFETY: the device is gone; the messenger goes before the instance.
        unsafe { self.debug.destroy_debug_utils_messenger(self.messenger, None) };
        // SAFETY: no child objects remain.
        unsafe { self.instance.destroy_instance(None) };
        Ok(())
    }
}

/// The engine's frame resources: two command buffers and fences (two frames in flight), a
/// colour, depth/stencil and (with MSAA) resolve target per slot, a readback buffer per frame.
pub struct Frames {
    pub pool: vk::CommandPool,
    pub cmds: Vec<vk::CommandBuffer>,
    pub fences: [vk::Fence; 2],
    pub targets: Vec<(EngineImage, EngineImage, Option<EngineImage>)>,
    pub readbacks: Vec<(vk::Buffer, Option<Allocation>)>,
    pub color_format: vk::Format,
    pub depth_format: vk::Format,
    pub samples: vk::SampleCountFlags,
}

pub const COLOR_ASPECT: vk::ImageAspectFlags = vk::ImageAspectFlags::COLOR;
pub const DEPTH_ASPECT: vk::ImageAspectFlags =
    vk::ImageAspectFlags::from_raw(vk::ImageAspectFlags::DEPTH.as_raw() | vk::ImageAspectFlags::STENCIL.as_raw());

impl Frames {
    pub fn new(e: &Engine, o: &EngineOptions) -> AnyResult<Frames> {
        let device = &e.device;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(0)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: the device is live.
        let pool = unsafe { device.create_command_pool(&pool_info, None) }?;
        let alloc_info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .command_buffer_count(2);
        // SAFETY: the pool is live.
        let cmds = unsafe { device.allocate_command_buffers(&alloc_info) }?;
        let signalled = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
        // SAFETY: the device is live.
        let fences = [unsafe { device.create_fence(&signalled, None) }?, unsafe {
            device.create_fence(&signalled, None)
        }?];
        let samples = if o.samples == 4 {
            vk::SampleCountFlags::TYPE_4
        } else {
            vk::SampleCountFlags::TYPE_1
        };
        let mut f = Frames {
            pool,
            cmds,
            fences,
            targets: Vec::new(),
            readbacks: Vec::new(),
            color_format: vk::Format::R8G8B8A8_SRGB,
            depth_format: vk::Format::D32_SFLOAT_S8_UINT,
            samples,
        };
        for _ in 0..2 {
            let t = f.target(e, o)?;
            f.targets.push(t);
        }
        for _ in 0..o.frames {
            let r = readback_buffer(e, (o.width * o.height * 4) as u64)?;
            f.readbacks.push(r);
        }
        Ok(f)
    }

    /// One slot's colour, depth/stencil and (with MSAA) resolve images.
    pub fn target(&self, e: &Engine, o: &EngineOptions) -> AnyResult<(EngineImage, EngineImage, Option<EngineImage>)> {
        let (d, a, size) = (&e.device, &e.allocator, (o.width, o.height));
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let color = engine_image(d, a, self.color_format, size, self.samples, usage, COLOR_ASPECT)?;
        let depth_usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        let depth = engine_image(d, a, self.depth_format, size, self.samples, depth_usage, DEPTH_ASPECT)?;
        let resolve = match o.samples > 1 {
            true => Some(engine_image(
                d,
                a,
                self.color_format,
                size,
                vk::SampleCountFlags::TYPE_1,
                usage,
                COLOR_ASPECT,
            )?),
            false => None,
        };
        Ok((color, depth, resolve))
    }

    /// The frames read back, as images.
    pub fn images(&self, o: &EngineOptions) -> AnyResult<Vec<image::RgbaImage>> {
        let bytes = (o.width * o.height * 4) as usize;
        let mut frames = Vec::new();
        for (_, mem) in &self.readbacks {
            let data = mem
                .as_ref()
                .and_then(|m| m.mapped_slice())
                .ok_or("readback is host-visible")?;
            frames.push(image::RgbaImage::from_raw(o.width, o.height, data[..bytes].to_vec()).ok_or("size")?);
        }
        Ok(frames)
    }

    pub fn destroy(self, e: &Engine) -> AnyResult<()> {
        let mut alloc = e.allocator.lock().unwrap();
        // SAFETY: every submitted frame has completed; nothing below is in use.
        unsafe {
            for (buffer, mem) in self.readbacks {
                e.device.destroy_buffer(buffer, None);
                alloc.free(mem.expect("allocated"))?;
            }
            for (c, d, r) in self.targets {
                for mut img in [Some(c), Some(d), r].into_iter().flatten() {
                    e.device.destroy_image_view(img.view, None);
                    e.device.destroy_image(img.image, None);
                    alloc.free(img.memory.take().expect("allocated"))?;
                }
            }
            for f in self.fences {
                e.device.destroy_fence(f, None);
            }
            e.device.destroy_command_pool(self.pool, None);
        }
        Ok(())
    }
}

/// A host-visible buffer to copy one frame into.
pub fn readback_buffer(e: &Engine, bytes: u64) -> AnyResult<(vk::Buffer, Option<Allocation>)> {
    let info = vk::BufferCreateInfo::default()
        .size(bytes)
        .usage(vk::BufferUsageFlags::TRANSFER_DST);
    // SAFETY: valid create info.
    let buffer = unsafe { e.device.create_buffer(&info, None) }?;
    // SAFETY: the buffer was just created.
    let requirements = unsafe { e.device.get_buffer_memory_requirements(buffer) };
    let memory = e.allocator.lock().unwrap().allocate(&AllocationCreateDesc {
        name: "engine.readback",
        requirements,
        location: MemoryLocation::GpuToCpu,
        linear: true,
        allocation_scheme: AllocationScheme::GpuAllocatorManaged,
    })?;
    // SAFETY: the allocation satisfies the buffer's requirements.
    unsafe { e.device.bind_buffer_memory(buffer, memory.memory(), memory.offset()) }?;
    Ok((buffer, Some(memory)))
}

/// The engine's own box: its pipeline layout (an MVP push constant), pipeline and modules.
pub struct BoxDraw {
    pub layout: vk::PipelineLayout,
    pub pipeline: vk::Pipeline,
    pub modules: [vk::ShaderModule; 2],
}

impl BoxDraw {
    pub fn new(e: &Engine, f: &Frames, compare: vk::CompareOp) -> AnyResult<BoxDraw> {
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::VERTEX)
            .size(64)];
        // SAFETY: valid create info.
        let layout = unsafe {
            e.device.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&push),
                None,
            )
        }?;
        let (pipeline, modules) = box_pipeline(&e.device, layout, f.color_format, f.depth_format, f.samples, compare)?;
        Ok(BoxDraw {
            layout,
            pipeline,
            modules,
        })
    }

    /// Draws the box with `mvp`, binding all of its own state.
    pub fn draw(&self, device: &ash::Device, cmd: vk::CommandBuffer, mvp: Mat4, area: vk::Rect2D) {
        // SAFETY: cmd is recording inside the engine's pass; the engine rebinds all of its state.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            device.cmd_set_viewport(cmd, 0, &[tessera::map_viewport(area)]);
            device.cmd_set_scissor(cmd, 0, &[area]);
            device.cmd_push_constants(
                cmd,
                self.layout,
                vk::ShaderStageFlags::VERTEX,
                0,
                bytemuck::cast_slice(&mvp.to_cols_array()),
            );
            device.cmd_draw(cmd, 36, 1, 0, 0);
        }
    }

    pub fn destroy(self, device: &ash::Device) {
        // SAFETY: every frame that drew the box has completed.
        unsafe {
            device.destroy_pipeline(self.pipeline, None);
            for m in self.modules {
                device.destroy_shader_module(m, None);
            }
            device.destroy_pipeline_layout(self.layout, None);
        }
    }
}

/// Begins the engine's dynamic-rendering pass: colour cleared to the background (resolved
/// into `resolve` with MSAA), depth cleared to far (0 with reversed-Z).
pub fn begin_pass(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    (color, depth, resolve): (&EngineImage, &EngineImage, Option<&EngineImage>),
    bg: Vec3,
    reversed_z: bool,
    area: vk::Rect2D,
) {
    let layout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
    let mut color_att = vk::RenderingAttachmentInfo::default()
        .image_view(color.view)
        .image_layout(layout)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [bg.x, bg.y, bg.z, 1.0],
            },
        });
    if let Some(r) = resolve {
        color_att = color_att
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(r.view)
            .resolve_image_layout(layout);
    }
    let depth_clear = vk::ClearDepthStencilValue {
        depth: if reversed_z { 0.0 } else { 1.0 },
        stencil: 0,
    };
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(depth.view)
        .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .clear_value(vk::ClearValue {
            depth_stencil: depth_clear,
        });
    let color_atts = [color_att];
    let info = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&color_atts)
        .depth_attachment(&depth_att)
        .stencil_attachment(&depth_att);
    // SAFETY: the attachments are in the layouts named above.
    unsafe { device.cmd_begin_rendering(cmd, &info) };
}
