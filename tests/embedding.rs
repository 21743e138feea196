//! An engine embeds Tessera's pipelines in its own frame: it owns the command buffer, the
//! render pass (dynamic rendering), the target and the buffers, and asks `tessera-pipelines` only
//! for a pipeline, the layouts and the recorded draws.

mod common;

use std::sync::Arc;

use glam::{Mat4, Vec3};
use tessera_pipelines::draw::{self, Draw};
use tessera_pipelines::gpu::{FrameUniforms, Light, MaterialUniforms, ObjectData};
use tessera_pipelines::{EffectSet, Pipelines};
use tessera_vk::{
    vk, Buffer, BufferDesc, ColorFormat, Context, ContextDesc, DescriptorPool, Image, ImageBarrier, MemoryLocation,
    TextureFormat, Validation,
};

#[test]
fn pipelines_record_into_an_engines_command_buffer() {
    let ctx = Arc::new(
        Context::new(&ContextDesc {
            validation: Validation::On,
            ..ContextDesc::from_env()
        })
        .unwrap(),
    );
    let log = ctx.message_log();
    let mut pipelines = Pipelines::new(&ctx, tessera::shaders::SHADERS).unwrap();
    let (w, h) = (64u32, 64u32);
    // The engine's own resources.
    let color = Image::color_target(&ctx, "engine.color", w, h, ColorFormat::Rgba8Unorm).unwrap();
    let depth = Image::depth_target(&ctx, "engine.depth", w, h).unwrap();
    let mesh = tessera_mesh::generate::grid(glam::Vec2::new(2.0, 2.0), [1, 1], glam::Vec2::ONE);
    let verts: Vec<f32> = (0..mesh.vertex_count())
        .flat_map(|i| {
            let (p, n, uv) = (mesh.positions[i], mesh.normals[i], mesh.uvs[i]);
            [p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y, 1.0, 0.0, 0.0, 1.0]
        })
        .collect();
    let vb = Buffer::with_data(
        &ctx,
        &BufferDesc {
            name: "engine.vertices",
            size: 0,
            usage: vk::BufferUsageFlags::VERTEX_BUFFER,
            location: MemoryLocation::GpuOnly,
        },
        bytemuck::cast_slice(&verts),
    )
    .unwrap();
    let ib = Buffer::with_data(
        &ctx,
        &BufferDesc {
            name: "engine.indices",
            size: 0,
            usage: vk::BufferUsageFlags::INDEX_BUFFER,
            location: MemoryLocation::GpuOnly,
        },
        bytemuck::cast_slice(&mesh.indices),
    )
    .unwrap();
    let view = glam::camera::rh::view::look_at_mat4(Vec3::new(0.0, 3.0, 0.001), Vec3::ZERO, Vec3::Y);
    let vp = tessera_pipelines::gpu::projection(1.0, 1.0, 0.1, 10.0) * view;
    let light = Light {
        position: Vec3::new(0.0, 1.0, 0.0),
        diffuse: Vec3::ONE,
        specular: Vec3::ZERO,
    };
    let frame = FrameUniforms::new(
        vp,
        Vec3::new(0.0, 3.0, 0.0),
        w,
        h,
        1.0,
        0.1,
        Vec3::ZERO,
        &[light],
        Vec3::ONE,
    );
    let fb = Buffer::with_data(
        &ctx,
        &BufferDesc {
            name: "engine.frame",
            size: 0,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        },
        bytemuck::bytes_of(&frame),
    )
    .unwrap();
    let objects = [ObjectData::from_model(Mat4::IDENTITY)];
    let ob = Buffer::with_data(
        &ctx,
        &BufferDesc {
            name: "engine.objects",
            size: 0,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::CpuToGpu,
        },
        bytemuck::cast_slice(&objects),
    )
    .unwrap();
    let mat = MaterialUniforms {
        diffuse: [1.0, 0.5, 0.25, 1.0],
        specular: [0.0, 0.0, 0.0, 8.0],
        ambient: [0.0; 4],
        emissive: [0.0; 4],
        params: [1.0, 1.0, 0.0, 0.0],
    };
    let mb = Buffer::with_data(
        &ctx,
        &BufferDesc {
            name: "engine.material",
            size: 0,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        },
        bytemuck::bytes_of(&mat),
    )
    .unwrap();
    let white = [255u8; 4];
    let tex = Image::texture(&ctx, "engine.white", TextureFormat::Rgba8Unorm, 1, 1, &[&white]).unwrap();
    let sampler = tessera_vk::Sampler::new(
        &ctx,
        &tessera_vk::SamplerDesc {
            name: "engine.sampler",
            address: tessera_vk::AddressMode::Repeat,
            anisotropy: false,
        },
    )
    .unwrap();
    let pool = DescriptorPool::new(
        &ctx,
        "engine.pool",
        2,
        &[
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: 2,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 1,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: 3,
            },
        ],
    )
    .unwrap();
    // What the engine asks of Tessera.
    let key = EffectSet::default().pipeline_keys(vk::Format::R8G8B8A8_UNORM, vk::Format::D32_SFLOAT)[0];
    let pipeline = pipelines.get(&key).unwrap();
    let layouts = pipelines.layouts();
    let frame_set = pool.allocate("engine.frame_set", layouts.frame).unwrap();
    layouts.write_frame_set(frame_set, fb.raw(), ob.raw());
    let material_set = pool.allocate("engine.material_set", layouts.material).unwrap();
    layouts.write_material_set(material_set, mb.raw(), [(tex.view(), sampler.raw()); 3]);
    let draws = [Draw {
        pipeline,
        vertex_buffer: vb.raw(),
        index_buffer: ib.raw(),
        first_index: 0,
        index_count: 6,
        object_index: 0,
        material_set,
        patch: None,
    }];

    // The engine's frame, in its own command buffer.
    let counts = ctx
        .submit_and_wait("engine.frame", |cmd| {
            let d = ctx.device();
            tessera_vk::image_barrier(
                &ctx,
                cmd,
                &[
                    ImageBarrier {
                        image: color.raw(),
                        aspect: vk::ImageAspectFlags::COLOR,
                        old_layout: vk::ImageLayout::UNDEFINED,
                        new_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                        src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                        src_access: vk::AccessFlags2::NONE,
                        dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                        dst_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                        mip_levels: 1,
                    },
                    ImageBarrier {
                        image: depth.raw(),
                        aspect: vk::ImageAspectFlags::DEPTH,
                        old_layout: vk::ImageLayout::UNDEFINED,
                        new_layout: vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                        src_stage: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                        src_access: vk::AccessFlags2::NONE,
                        dst_stage: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                        dst_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                        mip_levels: 1,
                    },
                ],
            );
            let ca = [vk::RenderingAttachmentInfo::default()
                .image_view(color.view())
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)];
            let da = vk::RenderingAttachmentInfo::default()
                .image_view(depth.view())
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 },
                });
            let area = vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: vk::Extent2D { width: w, height: h },
            };
            let info = vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .color_attachments(&ca)
                .depth_attachment(&da);
            // SAFETY: attachments are in the layouts named above.
            unsafe { d.cmd_begin_rendering(cmd, &info) };
            // SAFETY: viewport and scissor are dynamic in Tessera's pipelines.
            unsafe { d.cmd_set_viewport(cmd, 0, &[tessera_pipelines::viewport(w, h)]) };
            // SAFETY: as above.
            unsafe { d.cmd_set_scissor(cmd, 0, &[area]) };
            // SAFETY: set 0 of Tessera's shared pipeline layout.
            unsafe {
                d.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    layouts.pipeline,
                    0,
                    &[frame_set],
                    &[],
                )
            };
            let counts = draw::record(
                &ctx,
                cmd,
                layouts,
                &draws,
                tessera_pipelines::levels::MAX_EVALUATIONS_PER_DRAW,
            );
            // SAFETY: matches cmd_begin_rendering.
            unsafe { d.cmd_end_rendering(cmd) };
            Ok(counts)
        })
        .unwrap();
    assert_eq!(counts.draw_calls, 1);
    let img = color
        .read_rgba8(
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        )
        .unwrap();
    // The quad fills the middle of the view, lit from straight above: diffuse (1, 0.5, 0.25).
    let c = img.get_pixel(w / 2, h / 2).0;
    assert!(
        c[0] > 240 && (120..135).contains(&c[1]) && (55..70).contains(&c[2]),
        "{c:?}"
    );
    assert_eq!(
        img.get_pixel(0, 0).0,
        [0, 0, 0, 0],
        "outside the quad the clear colour stays"
    );
    ctx.wait_idle().unwrap();
    drop((draws, pool, sampler, tex, mb, ob, fb, ib, vb, depth, color, pipelines));
    drop(ctx);
    let problems = log.take();
    assert!(problems.is_empty(), "{problems:#?}");
}
