//! Device-layer tests on whatever Vulkan device is present (lavapipe in CI), always validated.

use std::sync::Arc;

use tessera_vk::{
    ash, vk, AddressMode, Buffer, BufferDesc, ColorFormat, Context, ContextDesc, EnabledFeatures, ExternalContext,
    Image, MemoryLocation, PipelineStatisticsQuery, Sampler, SamplerDesc, TextureFormat, TimestampQueries, Validation,
};

fn context() -> Arc<Context> {
    let desc = ContextDesc {
        validation: Validation::On,
        ..ContextDesc::from_env()
    };
    Arc::new(Context::new(&desc).expect("a Vulkan 1.3 device with validation layers"))
}

fn assert_clean(log: &tessera_vk::MessageLog) {
    let problems = log.problems();
    assert!(problems.is_empty(), "validation reported: {problems:#?}");
}

/// Clears a colour target with a known value and reads it back.
fn clear_and_read(ctx: &Arc<Context>, format: ColorFormat, value: [f32; 4]) -> Image {
    let target = Image::new(
        ctx,
        &tessera_vk::ImageDesc {
            name: "test.clear",
            width: 8,
            height: 4,
            format: tessera_vk::conv::map_color_format(format),
            usage: vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
            mip_levels: 1,
            samples: vk::SampleCountFlags::TYPE_1,
            cube: false,
        },
    )
    .unwrap();
    ctx.submit_and_wait("test.clear", |cmd| {
        tessera_vk::image_barrier(
            ctx,
            cmd,
            &[tessera_vk::ImageBarrier {
                image: target.raw(),
                aspect: vk::ImageAspectFlags::COLOR,
                old_layout: vk::ImageLayout::UNDEFINED,
                new_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::NONE,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::CLEAR,
                dst_access: vk::AccessFlags2::TRANSFER_WRITE,
                mip_levels: 1,
            }],
        );
        let range = vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .level_count(1)
            .layer_count(1);
        // SAFETY: the image is in TRANSFER_DST layout and cmd is recording.
        unsafe {
            ctx.device().cmd_clear_color_image(
                cmd,
                target.raw(),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &vk::ClearColorValue { float32: value },
                &[range],
            )
        };
        Ok(())
    })
    .unwrap();
    target
}

#[test]
fn caps_are_sane_and_teardown_is_clean() {
    let ctx = context();
    let caps = ctx.caps().clone();
    assert!(caps.enabled.tessellation_shader && caps.enabled.fill_mode_non_solid);
    assert!(caps.max_tessellation_generation_level >= 64);
    assert!(caps.max_tessellation_patch_size >= 4);
    assert!(ctx.debug_names());
    let log = ctx.message_log();
    drop(ctx);
    assert_clean(&log);
}

#[test]
fn readback_of_every_color_format() {
    let ctx = context();
    let img = clear_and_read(&ctx, ColorFormat::Rgba8Unorm, [1.0, 0.0, 0.5, 1.0]);
    let px = img
        .read_rgba8(vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::PipelineStageFlags2::CLEAR)
        .unwrap();
    assert_eq!(px.dimensions(), (8, 4));
    assert_eq!(px.get_pixel(3, 2).0, [255, 0, 128, 255]);
    // sRGB targets store encoded bytes: linear 0.5 encodes to 188.
    let img = clear_and_read(&ctx, ColorFormat::Rgba8Srgb, [0.5, 0.5, 0.5, 1.0]);
    let px = img
        .read_rgba8(vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::PipelineStageFlags2::CLEAR)
        .unwrap();
    assert_eq!(px.get_pixel(0, 0).0[0], 188);
    for f in [ColorFormat::Rgba16Float, ColorFormat::Rgba32Float] {
        let img = clear_and_read(&ctx, f, [0.25, -2.0, 1e3, 1.0]);
        let px = img
            .read_rgba32f(vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::PipelineStageFlags2::CLEAR)
            .unwrap();
        assert_eq!(px.get_pixel(7, 3).0, [0.25, -2.0, 1000.0, 1.0], "{f:?}");
        assert!(img
            .read_rgba8(vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::PipelineStageFlags2::CLEAR)
            .is_err());
    }
    drop(img);
    let log = ctx.message_log();
    drop(ctx);
    assert_clean(&log);
}

#[test]
fn textures_buffers_samplers_queries_upload_and_free() {
    let ctx = context();
    let l0 = vec![7u8; 4 * 4 * 4];
    let l1 = vec![9u8; 2 * 2 * 4];
    let l2 = vec![11u8; 4];
    let tex = Image::texture(&ctx, "test.texture", TextureFormat::Rgba8Unorm, 4, 4, &[&l0, &l1, &l2]).unwrap();
    assert_eq!(tex.mip_levels(), 3);
    // A wrong level size is a clear error, not a crash.
    assert!(Image::texture(&ctx, "test.bad", TextureFormat::R16Unorm, 4, 4, &[&l1]).is_err());
    let data: Vec<u8> = (0..=255).collect();
    let gpu = Buffer::with_data(
        &ctx,
        &BufferDesc {
            name: "test.vertices",
            size: 256,
            usage: vk::BufferUsageFlags::VERTEX_BUFFER,
            location: MemoryLocation::GpuOnly,
        },
        &data,
    )
    .unwrap();
    assert_eq!(gpu.size(), 256);
    let mut host = Buffer::new(
        &ctx,
        &BufferDesc {
            name: "test.host",
            size: 16,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        },
    )
    .unwrap();
    host.write(4, &[1, 2, 3]).unwrap();
    assert_eq!(&host.read().unwrap()[4..7], &[1, 2, 3]);
    assert!(host.write(15, &[1, 2]).is_err(), "writes past the end are refused");
    let sampler = Sampler::new(
        &ctx,
        &SamplerDesc {
            name: "test.sampler",
            address: [AddressMode::Repeat; 2],
            filter: tessera_vk::conv::Filter::Anisotropic(16),
        },
    )
    .unwrap();
    let ts = TimestampQueries::new(&ctx, "test.timestamps", 2)
        .unwrap()
        .expect("timestamps");
    let stats = PipelineStatisticsQuery::new(&ctx, "test.stats", 1)
        .unwrap()
        .expect("pipeline statistics");
    ctx.submit_and_wait("test.queries", |cmd| {
        ts.reset(cmd);
        stats.reset(cmd);
        ts.write(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
        stats.begin(cmd, 0);
        stats.end(cmd, 0);
        ts.write(cmd, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 1);
        Ok(())
    })
    .unwrap();
    let t = ts.read_ns().unwrap();
    assert!(t[1] >= t[0]);
    assert_eq!(stats.read(0).unwrap(), tessera_vk::PipelineStatistics::default());
    drop((tex, gpu, host, sampler, ts, stats));
    let log = ctx.message_log();
    drop(ctx);
    assert_clean(&log);
}

#[test]
fn textures_filled_in_staging_memory_get_every_level_and_a_failed_fill_makes_nothing() {
    let ctx = context();
    let mut up = tessera_vk::Uploads::new(&ctx);
    // 5×3 RGBA16: levels of 5×3, 2×1 and 1×1 texels, 8 bytes each.
    let mut seen = Vec::new();
    let tex = up
        .texture_with("test.filled", TextureFormat::Rgba16Unorm, 5, 3, 3, |levels| {
            seen = levels.iter().map(|l| l.len()).collect();
            levels.iter_mut().for_each(|l| l.fill(0x5a));
            Ok::<(), ()>(())
        })
        .unwrap()
        .unwrap();
    assert_eq!(seen, [5 * 3 * 8, 2 * 8, 8]);
    assert_eq!(tex.mip_levels(), 3);
    let bytes = up.bytes();
    let failed = up
        .texture_with("test.failed", TextureFormat::Rgba8Unorm, 4, 4, 1, |_| Err("no texels"))
        .unwrap();
    assert_eq!(failed.err(), Some("no texels"));
    assert_eq!(up.bytes(), bytes, "a failed fill queues no copy");
    assert!(
        up.texture_with("test.levels", TextureFormat::Rgba8Unorm, 4, 4, 4, |_| Ok::<(), ()>(()))
            .is_err(),
        "more levels than a 4×4 image has"
    );
    up.submit_and_wait("test.filled.upload").unwrap();
    // Large host-visible memory (advised to use huge pages) keeps what is written to it.
    let mut big = Buffer::new(
        &ctx,
        &BufferDesc {
            name: "test.big",
            size: 9 << 20,
            usage: vk::BufferUsageFlags::TRANSFER_SRC,
            location: MemoryLocation::CpuToGpu,
        },
    )
    .unwrap();
    let pattern: Vec<u8> = (0..9u32 << 20).map(|i| (i * 7 + (i >> 12)) as u8).collect();
    big.mapped_mut().unwrap().copy_from_slice(&pattern);
    assert!(big.read().unwrap() == &pattern[..]);
    drop((tex, big));
    let log = ctx.message_log();
    drop(ctx);
    assert_clean(&log);
}

#[test]
fn leaked_object_is_reported_by_the_layer() {
    // Proves the leak check works: a buffer destroyed by nobody shows up at device destruction.
    let ctx = context();
    let info = vk::BufferCreateInfo::default()
        .size(64)
        .usage(vk::BufferUsageFlags::UNIFORM_BUFFER);
    // SAFETY: creating a buffer that is deliberately never destroyed.
    let _leak = unsafe { ctx.device().create_buffer(&info, None) }.unwrap();
    let log = ctx.message_log();
    drop(ctx);
    let problems = log.take();
    assert!(
        problems
            .iter()
            .any(|m| m.text.contains("VkBuffer") || m.id_name.contains("ObjectTracker")),
        "expected a leak report, got {problems:#?}"
    );
}

#[test]
fn leaked_allocation_is_reported_as_an_error() {
    // gpu-allocator frees leaked blocks itself, so the layer never sees them; the context must.
    let ctx = context();
    let a = ctx.shared_allocator();
    let info = vk::BufferCreateInfo::default()
        .size(256)
        .usage(vk::BufferUsageFlags::UNIFORM_BUFFER);
    // SAFETY: valid create info; the buffer is destroyed below, its memory deliberately not freed.
    let buffer = unsafe { ctx.device().create_buffer(&info, None) }.unwrap();
    // SAFETY: the buffer was just created.
    let requirements = unsafe { ctx.device().get_buffer_memory_requirements(buffer) };
    let leaked = a
        .lock()
        .unwrap()
        .allocate(&tessera_vk::gpu_allocator::vulkan::AllocationCreateDesc {
            name: "deliberately.leaked",
            requirements,
            location: tessera_vk::MemoryLocation::CpuToGpu,
            linear: true,
            allocation_scheme: tessera_vk::gpu_allocator::vulkan::AllocationScheme::GpuAllocatorManaged,
        })
        .unwrap();
    std::mem::forget(leaked);
    // SAFETY: the buffer never had memory bound and is unused.
    unsafe { ctx.device().destroy_buffer(buffer, None) };
    drop(a);
    let log = ctx.message_log();
    drop(ctx);
    let problems = log.take();
    assert!(
        problems
            .iter()
            .any(|m| m.id_name == "tessera-allocation-leak" && m.text.contains("deliberately.leaked")),
        "expected an allocation leak report, got {problems:#?}"
    );
}

#[test]
fn synchronization_validation_is_on() {
    // Two transfer writes to one buffer with no barrier between them: only synchronization
    // validation reports it (a write-after-write hazard).
    let ctx = context();
    let b = Buffer::new(
        &ctx,
        &BufferDesc {
            name: "test.hazard",
            size: 256,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: tessera_vk::MemoryLocation::GpuOnly,
        },
    )
    .unwrap();
    ctx.submit_and_wait("hazard", |cmd| {
        // SAFETY: the buffer is live and has TRANSFER_DST usage; the missing barrier is the point.
        unsafe { ctx.device().cmd_fill_buffer(cmd, b.raw(), 0, 256, 1) };
        // SAFETY: as above.
        unsafe { ctx.device().cmd_fill_buffer(cmd, b.raw(), 0, 256, 2) };
        Ok(())
    })
    .unwrap();
    drop(b);
    let log = ctx.message_log();
    drop(ctx);
    let problems = log.take();
    assert!(
        problems
            .iter()
            .any(|m| m.id_name.contains("SYNC-HAZARD") || m.text.contains("SYNC-HAZARD")),
        "expected a synchronization hazard report, got {problems:#?}"
    );
}

static ENGINE_PROBLEMS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

unsafe extern "system" fn engine_callback(
    _s: vk::DebugUtilsMessageSeverityFlagsEXT,
    _t: vk::DebugUtilsMessageTypeFlagsEXT,
    _d: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _u: *mut std::ffi::c_void,
) -> vk::Bool32 {
    ENGINE_PROBLEMS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    vk::FALSE
}

#[test]
fn wraps_an_engine_owned_device_without_destroying_it() {
    // SAFETY: loading the system loader.
    let entry = unsafe { ash::Entry::load() }.unwrap();
    let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
    let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
    let exts = [ash::ext::debug_utils::NAME.as_ptr()];
    // The "engine" watches validation itself: the wrapped context reports to the engine's messenger.
    let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(engine_callback));
    let info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&exts)
        .push_next(&mut messenger_info);
    // SAFETY: valid create info.
    let instance = unsafe { entry.create_instance(&info, None) }.unwrap();
    // SAFETY: instance is live.
    let pd = unsafe { instance.enumerate_physical_devices() }.unwrap()[0];
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
        .dynamic_rendering(true)
        .synchronization2(true);
    let core = vk::PhysicalDeviceFeatures::default()
        .tessellation_shader(true)
        .fill_mode_non_solid(true);
    let prio = [1.0];
    let qi = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(0)
        .queue_priorities(&prio)];
    let dinfo = vk::DeviceCreateInfo::default()
        .queue_create_infos(&qi)
        .enabled_features(&core)
        .push_next(&mut f13);
    // SAFETY: valid create info for a live physical device.
    let device = unsafe { instance.create_device(pd, &dinfo, None) }.unwrap();
    // SAFETY: one queue was requested in family 0.
    let queue = unsafe { device.get_device_queue(0, 0) };
    let enabled = EnabledFeatures {
        tessellation_shader: true,
        fill_mode_non_solid: true,
        dynamic_rendering: true,
        synchronization2: true,
        pipeline_statistics_query: false,
        sampler_anisotropy: false,
    };
    // The engine's own allocator, shared with Tessera.
    let allocator = Arc::new(std::sync::Mutex::new(
        tessera_vk::gpu_allocator::vulkan::Allocator::new(&tessera_vk::gpu_allocator::vulkan::AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: pd,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .unwrap(),
    ));
    let ext = ExternalContext {
        entry: entry.clone(),
        instance: instance.clone(),
        physical_device: pd,
        device: device.clone(),
        queue_family_index: 0,
        queue,
        enabled,
        debug_utils: true,
        allocator: allocator.clone(),
        queue_lock: None,
        message_log: None,
    };
    // Missing required features are named.
    let err = Context::from_external(ExternalContext {
        enabled: EnabledFeatures {
            dynamic_rendering: false,
            ..enabled
        },
        ..ext.clone()
    })
    .err()
    .expect("must refuse");
    assert!(err.to_string().contains("dynamicRendering"), "{err}");
    let ctx = Arc::new(Context::from_external(ext).unwrap());
    let img = clear_and_read(&ctx, ColorFormat::Rgba8Unorm, [0.0, 1.0, 0.0, 1.0]);
    let px = img
        .read_rgba8(vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::PipelineStageFlags2::CLEAR)
        .unwrap();
    assert_eq!(px.get_pixel(0, 0).0, [0, 255, 0, 255]);
    let before = allocator.lock().unwrap().generate_report().allocations.len();
    drop(img);
    let after = allocator.lock().unwrap().generate_report().allocations.len();
    assert_eq!(before, after + 1, "the image's memory came from the engine's allocator");
    drop(ctx);
    assert_eq!(Arc::strong_count(&allocator), 1, "the context gave the allocator back");
    drop(allocator);
    // The device is still ours to use and destroy.
    // SAFETY: the wrapped context and all its resources are gone.
    unsafe {
        device.device_wait_idle().unwrap();
    }
    // SAFETY: no child objects remain.
    unsafe { device.destroy_device(None) };
    // SAFETY: the device is gone.
    unsafe { instance.destroy_instance(None) };
    assert_eq!(
        ENGINE_PROBLEMS.load(std::sync::atomic::Ordering::SeqCst),
        0,
        "validation problems in the wrapped context"
    );
}
