//! Tessera's own targets: colour (resolved under MSAA), depth, the queries, and one frame drawn
//! into them, submitted and waited for.

use std::time::Instant;

use tessera_pipelines::draw::DrawCounts;
use tessera_pipelines::TargetDesc;
use tessera_vk::{vk, ColorFormat, Image, ImageBarrier, PipelineStatistics, PipelineStatisticsQuery, TimestampQueries};

use super::Pixels;
use crate::prepare::GpuScene;
use crate::record::FrameParams;
use crate::{Error, Result};

/// Tessera's own colour and depth targets and queries: draws a [`GpuScene`] with any
/// [`FrameParams`] and reads the image back. [`crate::Renderer::render`] uses one; tests and tools that
/// move the camera or objects between frames use it directly.
pub struct OffscreenTarget {
    /// Single-sampled: what is read back (the resolve target under MSAA).
    color: Image,
    /// The multisampled colour attachment, resolved into `color` (MSAA only).
    msaa: Option<Image>,
    depth: Image,
    samples: vk::SampleCountFlags,
    format: ColorFormat,
    queries: Option<PipelineStatisticsQuery>,
    timestamps: Option<TimestampQueries>,
}

/// What one frame drawn by [`OffscreenTarget::draw`] cost: its draws, GPU and CPU time and
/// pipeline statistics.
pub struct FrameCost {
    pub counts: DrawCounts,
    /// GPU time of the frame (compute passes and rendering pass), from timestamps (`None`
    /// where the queue has none).
    pub gpu_ms: Option<f64>,
    /// Of `gpu_ms`: the compute passes before the rendering pass (compute subdivision).
    pub compute_ms: Option<f64>,
    pub pipeline_statistics: Option<PipelineStatistics>,
    /// CPU time spent recording.
    pub record_ms: f64,
}

impl OffscreenTarget {
    /// Targets of `width × height` in `format`, with `D32_SFLOAT` depth.
    pub fn new(
        ctx: &std::sync::Arc<tessera_vk::Context>,
        width: u32,
        height: u32,
        format: ColorFormat,
    ) -> Result<Self> {
        Self::with_samples(ctx, width, height, format, 1)
    }

    /// Targets with `samples` per pixel (MSAA, resolved by averaging at the end of each pass);
    /// an error names the counts the device supports when it lacks this one.
    pub fn with_samples(
        ctx: &std::sync::Arc<tessera_vk::Context>,
        width: u32,
        height: u32,
        format: ColorFormat,
        samples: u32,
    ) -> Result<Self> {
        let supported = ctx.caps().framebuffer_sample_counts;
        let flag = tessera_vk::conv::map_sample_count(samples)
            .filter(|f| supported.contains(*f))
            .ok_or_else(|| Error::UnsupportedSamples {
                samples,
                device: ctx.caps().device_name.clone(),
                supported: tessera_vk::conv::map_sample_counts_list(supported),
            })?;
        let msaa = (samples > 1)
            .then(|| Image::color_target_msaa(ctx, "frame.color.msaa", width, height, format, flag))
            .transpose()?;
        Ok(OffscreenTarget {
            color: Image::color_target(ctx, "frame.color", width, height, format)?,
            msaa,
            depth: Image::depth_target_msaa(ctx, "frame.depth", width, height, flag)?,
            samples: flag,
            format,
            queries: PipelineStatisticsQuery::new(ctx, "frame.pipeline_statistics", 1)?,
            // Before the compute passes, between them and the rendering pass, and after it.
            timestamps: TimestampQueries::new(ctx, "frame.timestamps", 3)?,
        })
    }

    /// The [`TargetDesc`] a scene drawn here must be prepared for.
    pub fn desc(&self) -> TargetDesc {
        TargetDesc {
            samples: self.samples,
            ..TargetDesc::new(tessera_vk::conv::map_color_format(self.format), vk::Format::D32_SFLOAT)
        }
    }

    /// Clears to `background`, records `scene` with `params`, submits and waits.
    pub fn draw(&self, scene: &mut GpuScene, params: &FrameParams<'_>, background: glam::Vec3) -> Result<FrameCost> {
        let ctx = scene.context().clone();
        let (w, h) = (self.color.width(), self.color.height());
        let mut record_ms = 0.0;
        let counts = ctx.submit_and_wait("frame", |cmd| {
            let r = Instant::now();
            let c = record_frame(cmd, self, scene, params, background, w, h);
            record_ms = crate::ms_since(r);
            c.map_err(|e| match e {
                Error::Vk(v) => v,
                other => tessera_vk::Error::Invalid {
                    what: "frame".into(),
                    why: other.to_string(),
                },
            })
        })?;
        let (gpu_ms, compute_ms) = match &self.timestamps {
            Some(ts) => {
                let ns = ts.read_ns()?;
                (Some((ns[2] - ns[0]) / 1e6), Some((ns[1] - ns[0]) / 1e6))
            }
            None => (None, None),
        };
        let pipeline_statistics = match &self.queries {
            Some(q) => Some(q.read(0)?),
            None => None,
        };
        Ok(FrameCost {
            counts,
            gpu_ms,
            compute_ms,
            pipeline_statistics,
            record_ms,
        })
    }

    /// Reads the last drawn depth back (`D32_SFLOAT`, rows from the top of the image).
    pub fn read_depth(&self) -> Result<Vec<f32>> {
        if self.msaa.is_some() {
            return Err(Error::DepthNeedsSingleSample);
        }
        let stage = vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        Ok(self
            .depth
            .read_depth(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL, stage)?)
    }

    /// Reads the last drawn image back.
    pub fn read(&self) -> Result<Pixels> {
        let layout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let stage = vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT;
        Ok(match self.format {
            ColorFormat::Rgba8Srgb | ColorFormat::Rgba8Unorm => Pixels::Srgb8(self.color.read_rgba8(layout, stage)?),
            ColorFormat::Rgba16Float | ColorFormat::Rgba32Float => {
                Pixels::Float(self.color.read_rgba32f(layout, stage)?)
            }
        })
    }
}

/// Records one offscreen frame: query resets, layout transitions, the timed and counted
/// rendering pass around [`GpuScene::record`], and the closing timestamp.
fn record_frame(
    cmd: vk::CommandBuffer,
    t: &OffscreenTarget,
    scene: &mut GpuScene,
    params: &FrameParams<'_>,
    clear: glam::Vec3,
    width: u32,
    height: u32,
) -> Result<DrawCounts> {
    let ctx = scene.context().clone();
    let d = ctx.device();
    if let Some(ts) = &t.timestamps {
        ts.reset(cmd);
    }
    if let Some(q) = &t.queries {
        q.reset(cmd);
    }
    to_attachment_layouts(&ctx, cmd, t);
    if let Some(ts) = &t.timestamps {
        ts.write(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
    }
    if let Some(q) = &t.queries {
        q.begin(cmd, 0);
    }
    // Compute subdivision before the pass that draws its leaves (nothing where none is).
    scene.record_compute(cmd, params)?;
    if let Some(ts) = &t.timestamps {
        ts.write(cmd, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 1);
    }
    begin_rendering(d, cmd, t, clear, scene.target().far_depth(), (width, height));
    let counts = scene.record(cmd, params);
    // SAFETY: matches cmd_begin_rendering above (also when recording failed, so cmd can end).
    unsafe { d.cmd_end_rendering(cmd) };
    let counts = counts?;
    if let Some(q) = &t.queries {
        q.end(cmd, 0);
    }
    if let Some(ts) = &t.timestamps {
        ts.write(cmd, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 2);
    }
    Ok(counts)
}

/// The colour (and MSAA) images to colour-attachment layout, depth to depth-attachment.
fn to_attachment_layouts(ctx: &tessera_vk::Context, cmd: vk::CommandBuffer, t: &OffscreenTarget) {
    let depth_access =
        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ;
    let fragment_tests = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
    let color_barrier = |image: vk::Image| ImageBarrier {
        image,
        aspect: vk::ImageAspectFlags::COLOR,
        old_layout: vk::ImageLayout::UNDEFINED,
        new_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        src_access: vk::AccessFlags2::NONE,
        dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        dst_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        mip_levels: 1,
    };
    if let Some(m) = &t.msaa {
        tessera_vk::image_barrier(ctx, cmd, &[color_barrier(m.raw())]);
    }
    tessera_vk::image_barrier(
        ctx,
        cmd,
        &[
            color_barrier(t.color.raw()),
            ImageBarrier {
                image: t.depth.raw(),
                aspect: vk::ImageAspectFlags::DEPTH,
                old_layout: vk::ImageLayout::UNDEFINED,
                new_layout: vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                src_stage: fragment_tests,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: fragment_tests,
                dst_access: depth_access,
                mip_levels: 1,
            },
        ],
    );
}

/// Begins the rendering pass: colour cleared to `clear` (resolved from the MSAA image when
/// there is one), depth cleared to `far_depth` and stored for depth readback.
fn begin_rendering(
    d: &tessera_vk::ash::Device,
    cmd: vk::CommandBuffer,
    t: &OffscreenTarget,
    clear: glam::Vec3,
    far_depth: f32,
    (width, height): (u32, u32),
) {
    let clear_color = vk::ClearValue {
        color: vk::ClearColorValue {
            float32: [clear.x, clear.y, clear.z, 1.0],
        },
    };
    let color_att = [match &t.msaa {
        None => vk::RenderingAttachmentInfo::default()
            .image_view(t.color.view())
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(clear_color),
        // MSAA: draw into the multisampled image, average it into `color` at the pass's end.
        Some(m) => vk::RenderingAttachmentInfo::default()
            .image_view(m.view())
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(clear_color)
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(t.color.view())
            .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
    }];
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(t.depth.view())
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        // Stored so that it can be read back (OffscreenTarget::read_depth; single-sampled only).
        .store_op(if t.msaa.is_some() {
            vk::AttachmentStoreOp::DONT_CARE
        } else {
            vk::AttachmentStoreOp::STORE
        })
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: far_depth,
                stencil: 0,
            },
        });
    let area = vk::Rect2D {
        offset: vk::Offset2D { x: 0, y: 0 },
        extent: vk::Extent2D { width, height },
    };
    let info = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&color_att)
        .depth_attachment(&depth_att);
    // SAFETY: attachments are in the layouts named above; cmd is recording.
    unsafe { d.cmd_begin_rendering(cmd, &info) };
}
