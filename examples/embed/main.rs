//! An engine of its own that embeds Tessera. It owns its ash instance, device, queue,
//! gpu-allocator, debug messenger, command buffers, fences, two frames in flight, and its own
//! colour (R8G8B8A8_SRGB) and depth/stencil (D32_SFLOAT_S8_UINT) targets in its own dynamic
//! rendering pass, where it draws a box of its own depth-tested against Tessera's displaced
//! ground. Tessera only prepares the scene once and records into the engine's command buffers.
//!
//! `cargo run --example embed [SCENE.toml]` writes `target/embed/frame{0,1,2}.png`.
//! `tests/gpu/embed.rs` runs it and checks every frame against `tessera render`.
//!
//! The glue to Tessera is [`Tessera::new`] and [`Tessera::record`]; everything else is the
//! engine, which depends on nothing but `tessera` (ash and gpu-allocator are re-exported).
#![allow(dead_code)]

use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

use glam::{Mat4, Vec3};
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc};
use gpu_allocator::MemoryLocation;
use tessera::{ash, gpu_allocator, vk};

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

// The engine's own shaders (`engine_box.vert`, `engine_box.frag` beside this file), compiled by
// the crate's build script into a table of their own: the library's table does not carry them.
include!(concat!(env!("OUT_DIR"), "/example_shaders.rs"));

/// How the engine draws.
#[derive(Debug, Clone, Copy)]
pub struct EngineOptions {
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    /// Draw the engine's own box.
    pub own_object: bool,
    /// Let Tessera draw the ground (off: the box alone, for its silhouette).
    pub tessera: bool,
    /// Depth cleared to 0, compare GREATER, infinite reversed projection.
    pub reversed_z: bool,
    /// 1 or 4 (resolved into a single-sample image before readback).
    pub samples: u32,
}

impl Default for EngineOptions {
    fn default() -> Self {
        EngineOptions {
            width: 320,
            height: 180,
            frames: 3,
            own_object: true,
            tessera: true,
            reversed_z: false,
            samples: 1,
        }
    }
}

/// What the engine saw.
pub struct EngineReport {
    pub frames: Vec<image::RgbaImage>,
    /// The camera position of each frame.
    pub cameras: Vec<Vec3>,
    /// Messages the engine's own debug messenger received (validation included), over the whole run.
    pub messages: Vec<String>,
    /// Tessera's counters and the engine allocator's live allocations, after frame 1 and after the last.
    pub counters_after_first: (tessera::Counters, usize),
    pub counters_after_last: (tessera::Counters, usize),
}

/// The camera of frame `i`: moving around the ground's centre.
pub fn camera_for_frame(base: Vec3, target: Vec3, i: u32) -> Vec3 {
    let r = base - target;
    (Mat4::from_rotation_y(0.12 * i as f32).transform_vector3(r)) + target + Vec3::new(0.0, -0.3 * i as f32, 0.0)
}

/// The engine's box: a unit box scaled and placed half below the ground.
pub fn box_model() -> Mat4 {
    Mat4::from_translation(Vec3::new(0.6, 0.05, 0.8)) * Mat4::from_scale(Vec3::new(0.9, 0.3, 0.6))
}

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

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

struct EngineImage {
    image: vk::Image,
    view: vk::ImageView,
    memory: Option<Allocation>,
}

fn engine_image(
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

fn barrier(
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
fn box_pipeline(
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
struct Engine {
    entry: ash::Entry,
    instance: ash::Instance,
    debug: ash::ext::debug_utils::Instance,
    messenger: vk::DebugUtilsMessengerEXT,
    physical_device: vk::PhysicalDevice,
    device: ash::Device,
    queue: vk::Queue,
    allocator: Arc<Mutex<Allocator>>,
    /// Tessera's message log, which the engine's messenger forwards into.
    tessera_log: Arc<tessera::MessageLog>,
}

impl Engine {
    /// An instance with the validation layer and a messenger, a device with one queue and the
    /// features the scene needs, and an allocator.
    fn new() -> AnyResult<Engine> {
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
    fn device(instance: &ash::Instance, pd: vk::PhysicalDevice) -> AnyResult<(ash::Device, vk::Queue)> {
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

    fn core_features() -> vk::PhysicalDeviceFeatures {
        vk::PhysicalDeviceFeatures::default()
            .tessellation_shader(true)
            .sampler_anisotropy(true)
    }

    /// Tessera's counters and the allocator's live allocations.
    fn counters(&self, ctx: &tessera::Context) -> (tessera::Counters, usize) {
        (
            ctx.counters(),
            self.allocator.lock().unwrap().generate_report().allocations.len(),
        )
    }

    /// Destroys the device, messenger and instance (everything made from them is gone).
    fn destroy(self) -> AnyResult<()> {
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
struct Frames {
    pool: vk::CommandPool,
    cmds: Vec<vk::CommandBuffer>,
    fences: [vk::Fence; 2],
    targets: Vec<(EngineImage, EngineImage, Option<EngineImage>)>,
    readbacks: Vec<(vk::Buffer, Option<Allocation>)>,
    color_format: vk::Format,
    depth_format: vk::Format,
    samples: vk::SampleCountFlags,
}

const COLOR_ASPECT: vk::ImageAspectFlags = vk::ImageAspectFlags::COLOR;
const DEPTH_ASPECT: vk::ImageAspectFlags =
    vk::ImageAspectFlags::from_raw(vk::ImageAspectFlags::DEPTH.as_raw() | vk::ImageAspectFlags::STENCIL.as_raw());

impl Frames {
    fn new(e: &Engine, o: &EngineOptions) -> AnyResult<Frames> {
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
    fn target(&self, e: &Engine, o: &EngineOptions) -> AnyResult<(EngineImage, EngineImage, Option<EngineImage>)> {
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
    fn images(&self, o: &EngineOptions) -> AnyResult<Vec<image::RgbaImage>> {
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

    fn destroy(self, e: &Engine) -> AnyResult<()> {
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
fn readback_buffer(e: &Engine, bytes: u64) -> AnyResult<(vk::Buffer, Option<Allocation>)> {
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
struct BoxDraw {
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    modules: [vk::ShaderModule; 2],
}

impl BoxDraw {
    fn new(e: &Engine, f: &Frames, compare: vk::CompareOp) -> AnyResult<BoxDraw> {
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
    fn draw(&self, device: &ash::Device, cmd: vk::CommandBuffer, mvp: Mat4, area: vk::Rect2D) {
        // SAFETY: cmd is recording inside the engine's pass; the engine rebinds all of its state.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            device.cmd_set_viewport(cmd, 0, &[tessera::viewport(area.extent.width, area.extent.height)]);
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

    fn destroy(self, device: &ash::Device) {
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

/// The glue: Tessera on the engine's device, the scene prepared once (its uploads recorded into
/// the engine's first command buffer), recorded into the engine's pass every frame.
struct Tessera {
    // Field order is drop order: the scene and its uploads before the renderer and context.
    gpu_scene: tessera::GpuScene,
    uploads: tessera::Uploads,
    renderer: tessera::Renderer,
    renderer_uploads: tessera::Uploads,
    ctx: Arc<tessera::Context>,
    reversed_z: bool,
}

impl Tessera {
    /// Wraps the engine's handles and prepares `scene`; `cmd` is recording (the first frame's).
    fn new(
        e: &Engine,
        f: &Frames,
        scene: &tessera::scene::Scene,
        reversed_z: bool,
        cmd: vk::CommandBuffer,
    ) -> AnyResult<Self> {
        let core = Engine::core_features();
        let v13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true);
        let external = tessera::ExternalContext::new(
            e.entry.clone(),
            e.instance.clone(),
            e.physical_device,
            e.device.clone(),
            0,
            e.queue,
            e.allocator.clone(),
        )
        .with_features(tessera::EnabledFeatures::from_vk(&core, &v13))
        .with_debug_utils()
        .with_message_log(e.tessera_log.clone());
        let ctx = Arc::new(tessera::Context::from_external(external)?);
        // Both record into the engine's first command buffer: Tessera never submits on its own.
        let (renderer, renderer_uploads) = tessera::Renderer::new_async(&ctx, cmd)?;
        let target = tessera::TargetDesc {
            samples: f.samples,
            depth_compare: if reversed_z {
                vk::CompareOp::GREATER
            } else {
                vk::CompareOp::LESS
            },
            ..tessera::TargetDesc::new(f.color_format, f.depth_format)
        };
        let prepare = tessera::PrepareOptions::default(); // 2 frames in flight, as the engine has
        let (gpu_scene, uploads) = tessera::GpuScene::prepare_async(&renderer, scene, &target, &prepare, cmd)?;
        Ok(Tessera {
            gpu_scene,
            uploads,
            renderer,
            renderer_uploads,
            ctx,
            reversed_z,
        })
    }

    /// The projection the engine and Tessera share.
    fn projection(&self, camera: &tessera::scene::Camera, aspect: f32) -> Mat4 {
        match self.reversed_z {
            true => camera.projection_reversed_z(aspect),
            false => camera.projection(aspect),
        }
    }

    /// The frame's parameters for the engine's camera and slot.
    fn params<'a>(
        &self,
        scene: &'a tessera::scene::Scene,
        slot: u32,
        camera: &tessera::scene::Camera,
        (w, h): (u32, u32),
    ) -> tessera::FrameParams<'a> {
        // Camera-relative: Tessera renders `world − origin`, so the view is a rotation only. An
        // engine that keeps a world-space view matrix sets `view` and a zero `origin` instead.
        let mut params = tessera::FrameParams::from_camera(scene, camera, w, h);
        params.slot = slot;
        params.proj = self.projection(camera, w as f32 / h as f32);
        params
    }

    /// Records the compute passes (subdivided objects; nothing otherwise), before the
    /// engine's pass.
    fn record_compute(
        &mut self,
        scene: &tessera::scene::Scene,
        cmd: vk::CommandBuffer,
        slot: u32,
        camera: &tessera::scene::Camera,
        size: (u32, u32),
    ) -> AnyResult<()> {
        let params = self.params(scene, slot, camera, size);
        self.gpu_scene.record_compute(cmd, &params)?;
        Ok(())
    }

    /// Records the scene inside the engine's pass, seen through the engine's camera.
    fn record(
        &mut self,
        scene: &tessera::scene::Scene,
        cmd: vk::CommandBuffer,
        slot: u32,
        camera: &tessera::scene::Camera,
        size: (u32, u32),
    ) -> AnyResult<()> {
        let params = self.params(scene, slot, camera, size);
        self.gpu_scene.record(cmd, &params)?;
        Ok(())
    }
}

/// Records frame `f` into `cmd`: the engine's pass with Tessera's ground and its own box, then
/// the copy into the frame's readback buffer.
fn record_frame(
    e: &Engine,
    frames: &Frames,
    tessera: &mut Tessera,
    (scene, camera): (&tessera::scene::Scene, &tessera::scene::Camera),
    boxed: &BoxDraw,
    (f, cmd): (u32, vk::CommandBuffer),
    o: &EngineOptions,
) -> AnyResult<()> {
    let device = &e.device;
    let slot = (f % 2) as usize;
    let (color, depth, resolve) = &frames.targets[slot];
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: vk::Extent2D {
            width: o.width,
            height: o.height,
        },
    };
    let (u, ca_l, ds_l) = (
        vk::ImageLayout::UNDEFINED,
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    );
    let all = vk::PipelineStageFlags2::ALL_COMMANDS;
    barrier(device, cmd, color.image, COLOR_ASPECT, (u, ca_l), (all, all));
    barrier(device, cmd, depth.image, DEPTH_ASPECT, (u, ds_l), (all, all));
    if let Some(r) = resolve {
        barrier(device, cmd, r.image, COLOR_ASPECT, (u, ca_l), (all, all));
    }
    if o.tessera {
        tessera.record_compute(scene, cmd, slot as u32, camera, (o.width, o.height))?;
    }
    begin_pass(
        device,
        cmd,
        (color, depth, resolve.as_ref()),
        scene.background,
        o.reversed_z,
        area,
    );
    if o.tessera {
        tessera.record(scene, cmd, slot as u32, camera, (o.width, o.height))?;
    }
    if o.own_object {
        let mvp = tessera.projection(camera, o.width as f32 / o.height as f32) * camera.view() * box_model();
        boxed.draw(device, cmd, mvp, area);
    }
    // SAFETY: matches cmd_begin_rendering.
    unsafe { device.cmd_end_rendering(cmd) };
    let out = resolve.as_ref().unwrap_or(color).image;
    let src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
    barrier(device, cmd, out, COLOR_ASPECT, (ca_l, src), (all, all));
    let region = vk::BufferImageCopy::default()
        .image_subresource(
            vk::ImageSubresourceLayers::default()
                .aspect_mask(COLOR_ASPECT)
                .layer_count(1),
        )
        .image_extent(vk::Extent3D {
            width: o.width,
            height: o.height,
            depth: 1,
        });
    // SAFETY: the buffer holds the whole image; cmd is recording.
    unsafe { device.cmd_copy_image_to_buffer(cmd, out, src, frames.readbacks[f as usize].0, &[region]) };
    Ok(())
}

/// Begins the engine's dynamic-rendering pass: colour cleared to the background (resolved
/// into `resolve` with MSAA), depth cleared to far (0 with reversed-Z).
fn begin_pass(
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

/// Runs the engine on `scene_path` and returns its frames.
pub fn run(scene_path: &std::path::Path, o: &EngineOptions) -> AnyResult<EngineReport> {
    MESSAGES.lock().unwrap().clear();
    let e = Engine::new()?;
    let frames = Frames::new(&e, o)?;
    let compare = if o.reversed_z {
        vk::CompareOp::GREATER
    } else {
        vk::CompareOp::LESS
    };
    let boxed = BoxDraw::new(&e, &frames, compare)?;
    let scene = tessera::scene::Scene::load(scene_path)?;
    // The uploads go into the first frame's command buffer; they live until it completed.
    // SAFETY: the command buffer is new (its fence starts signalled and nothing was submitted).
    unsafe {
        e.device
            .begin_command_buffer(frames.cmds[0], &vk::CommandBufferBeginInfo::default())
    }?;
    let mut tessera = Tessera::new(&e, &frames, &scene, o.reversed_z, frames.cmds[0])?;
    let mut cameras = Vec::new();
    let mut counters_after_first = (tessera.ctx.counters(), 0);
    for f in 0..o.frames {
        let slot = (f % 2) as usize;
        let cmd = frames.cmds[slot];
        // SAFETY: the fence belongs to this device; waiting makes the slot's targets free.
        unsafe { e.device.wait_for_fences(&[frames.fences[slot]], true, u64::MAX) }?;
        // SAFETY: the fence is signalled and unused.
        unsafe { e.device.reset_fences(&[frames.fences[slot]]) }?;
        let mut camera = scene.camera;
        let moved = camera_for_frame(scene.camera.position.as_vec3(), scene.camera.target.as_vec3(), f);
        camera.position = moved.as_dvec3();
        cameras.push(moved);
        if f > 0 {
            // SAFETY: the command buffer is not pending (its fence was waited for).
            unsafe {
                e.device
                    .begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
            }?;
        }
        record_frame(&e, &frames, &mut tessera, (&scene, &camera), &boxed, (f, cmd), o)?;
        // SAFETY: cmd is recording.
        unsafe { e.device.end_command_buffer(cmd) }?;
        let submit = [vk::SubmitInfo::default().command_buffers(std::slice::from_ref(&cmd))];
        // SAFETY: the engine owns the queue; cmd is executable.
        unsafe { e.device.queue_submit(e.queue, &submit, frames.fences[slot]) }?;
        if f == 0 {
            counters_after_first = e.counters(&tessera.ctx);
        }
    }
    // SAFETY: waiting for the engine's own fences.
    unsafe { e.device.wait_for_fences(&frames.fences, true, u64::MAX) }?;
    let counters_after_last = e.counters(&tessera.ctx);
    let images = frames.images(o)?;
    // Teardown: Tessera first (its frames are done: the fences were waited for).
    drop(tessera);
    boxed.destroy(&e.device);
    frames.destroy(&e)?;
    e.destroy()?;
    Ok(EngineReport {
        frames: images,
        cameras,
        messages: MESSAGES.lock().unwrap().clone(),
        counters_after_first,
        counters_after_last,
    })
}

fn main() -> AnyResult<()> {
    let scene = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "assets/scenes/paved_ground.toml".into());
    let report = run(std::path::Path::new(&scene), &EngineOptions::default())?;
    std::fs::create_dir_all("target/embed")?;
    for (i, f) in report.frames.iter().enumerate() {
        let p = format!("target/embed/frame{i}.png");
        f.save(&p)?;
        println!("wrote {p} (camera at {:?})", report.cameras[i]);
    }
    println!("engine messenger: {} message(s)", report.messages.len());
    Ok(())
}
