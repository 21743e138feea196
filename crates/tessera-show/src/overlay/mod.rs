//! The overlay: live numbers, a plot of recent GPU time, and every knob, drawn with egui in a
//! second rendering pass over the scene (so screenshots leave it out). Widgets never touch the
//! scene: they return [`Edit`]s, which the viewer applies exactly as a script's `set` does.

use std::collections::VecDeque;
use std::sync::Arc;

use tessera_vk::{vk, Context};

use crate::{Error, Result};

mod panel;
pub use panel::{mode_edits, Panel};

/// A change the overlay (or a script) asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    Set(String, String),
    Remove(String),
    /// The right half: the scene with these edits too; `None` ends the split.
    Split(Option<Vec<Edit>>),
}

/// Numbers measured while the window runs, shown each frame.
#[derive(Debug, Clone, Default)]
pub struct Live {
    pub frames: u64,
    /// GPU ms of the scene pass and the overlay pass (timestamps), the last few seconds.
    pub gpu_ms: VecDeque<f64>,
    pub overlay_gpu_ms: VecDeque<f64>,
    /// Wall-clock ms between frames.
    pub frame_ms: VecDeque<f64>,
    pub record_ms: f64,
    pub triangles: u64,
    pub patches: u64,
    pub evaluations: u64,
    pub vertices: u64,
    pub pipelines_built: usize,
    pub gpu_memory_bytes: u64,
    pub prepares: u64,
    pub last_prepare_ms: f64,
    pub uniform_updates: u64,
    pub last_uniform_ms: f64,
    /// The last edit from the overlay or a script, start to end (TOML, validation, apply).
    pub last_edit_ms: f64,
    pub swapchains: u64,
}

/// Frames of history the plot and the medians keep.
pub const HISTORY: usize = 300;

impl Live {
    pub fn push(list: &mut VecDeque<f64>, v: f64) {
        if list.len() == HISTORY {
            list.pop_front();
        }
        list.push_back(v);
    }

    /// The median of the last `n` entries.
    pub fn median(list: &VecDeque<f64>, n: usize) -> Option<f64> {
        let mut v: Vec<f64> = list.iter().rev().take(n).copied().collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(v[v.len() / 2])
    }
}

/// egui's input state and its Vulkan renderer for one window.
pub struct Overlay {
    pub egui: egui::Context,
    state: egui_winit::State,
    renderer: egui_ash_renderer::Renderer<egui_ash_renderer::allocator::GpuAllocator>,
    ctx: Arc<Context>,
    /// Textures egui released, freed once the frames that may still draw them are done.
    to_free: Vec<(u64, Vec<egui::TextureId>)>,
    primitives: Vec<egui::ClippedPrimitive>,
    pixels_per_point: f32,
    pub visible: bool,
}

impl Overlay {
    pub fn new(ctx: &Arc<Context>, window: &winit::window::Window, format: vk::Format, frames: usize) -> Result<Self> {
        let egui = egui::Context::default();
        let state = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            Some(ctx.caps().max_image_dimension_2d as usize),
        );
        let renderer = egui_ash_renderer::Renderer::with_gpu_allocator(
            ctx.shared_allocator(),
            ctx.device().clone(),
            egui_ash_renderer::RenderMode::DynamicRendering(egui_ash_renderer::DynamicRendering {
                color_attachment_format: format,
                depth_attachment_format: None,
                stencil_attachment_format: None,
            }),
            egui_ash_renderer::Options {
                in_flight_frames: frames,
                srgb_framebuffer: true,
                ..Default::default()
            },
        )
        .map_err(|e| Error::Overlay(e.to_string()))?;
        Ok(Overlay {
            egui,
            state,
            renderer,
            ctx: ctx.clone(),
            to_free: Vec::new(),
            primitives: Vec::new(),
            pixels_per_point: 1.0,
            visible: true,
        })
    }

    /// Gives a window event to egui; `true` when egui used it (the camera then ignores it).
    /// Keys count as used only while egui edits text: the viewer's own keys (Tab, Q, F …)
    /// work whichever widget has focus.
    pub fn on_event(&mut self, window: &winit::window::Window, event: &winit::event::WindowEvent) -> bool {
        if !self.visible {
            return false;
        }
        let consumed = self.state.on_window_event(window, event).consumed;
        match event {
            winit::event::WindowEvent::KeyboardInput { .. } => self.egui.egui_wants_keyboard_input(),
            _ => consumed,
        }
    }

    /// Runs the UI for this frame and uploads its textures; returns the edits asked for.
    /// `frame` numbers the frame; `done` is the last frame known complete on the GPU.
    pub fn build(
        &mut self,
        window: &winit::window::Window,
        pool: vk::CommandPool,
        frame: u64,
        done: u64,
        panel: &Panel<'_>,
    ) -> Result<Vec<Edit>> {
        self.free_done(done)?;
        let input = self.state.take_egui_input(window);
        let mut edits = Vec::new();
        let visible = self.visible;
        let mut out = self.egui.run_ui(input, |ui| {
            if visible {
                edits = panel.show(ui);
            }
        });
        self.state
            .handle_platform_output(window, std::mem::take(&mut out.platform_output));
        {
            let _queue = self.ctx.lock_queue();
            for (id, deltas) in &out.textures_delta.set {
                for delta in deltas {
                    self.renderer
                        .set_texture(self.ctx.raw_queue(), pool, *id, delta)
                        .map_err(|e| Error::Overlay(e.to_string()))?;
                }
            }
        }
        if !out.textures_delta.free.is_empty() {
            self.to_free.push((frame, out.textures_delta.free.drain().collect()));
        }
        // Every delta is handled: the set ones uploaded above, the freed ones queued.
        out.textures_delta.clear();
        self.pixels_per_point = out.pixels_per_point;
        self.primitives = self
            .egui
            .tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point);
        Ok(edits)
    }

    fn free_done(&mut self, done: u64) -> Result<()> {
        let (ready, keep): (Vec<_>, Vec<_>) = self.to_free.drain(..).partition(|(f, _)| *f <= done);
        self.to_free = keep;
        for id in ready.into_iter().flat_map(|(_, ids)| ids) {
            self.renderer
                .free_texture(id)
                .map_err(|e| Error::Overlay(e.to_string()))?;
        }
        Ok(())
    }

    /// Records the overlay into `cmd`, inside a rendering pass over the swapchain image.
    pub fn record(&mut self, cmd: vk::CommandBuffer, extent: vk::Extent2D) -> Result<()> {
        if !self.visible {
            return Ok(());
        }
        self.renderer
            .cmd_draw(cmd, extent, self.pixels_per_point, &self.primitives)
            .map_err(|e| Error::Overlay(e.to_string()))
    }
}

/// The last seconds of GPU time as a line, scaled to its maximum.
pub(crate) fn plot(ui: &mut egui::Ui, values: &VecDeque<f64>) {
    let (resp, painter) = ui.allocate_painter(egui::vec2(ui.available_width().max(120.0), 48.0), egui::Sense::hover());
    let r = resp.rect;
    painter.rect_filled(r, 2.0, egui::Color32::from_black_alpha(120));
    let max = values.iter().copied().fold(1e-6, f64::max);
    let n = values.len().max(2);
    let points: Vec<egui::Pos2> = values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let x = r.left() + r.width() * i as f32 / (n - 1) as f32;
            let y = r.bottom() - r.height() * (*v / max) as f32;
            egui::pos2(x, y)
        })
        .collect();
    painter.add(egui::Shape::line(
        points,
        egui::Stroke::new(1.5, egui::Color32::from_rgb(120, 200, 255)),
    ));
    painter.text(
        r.left_top() + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("GPU ms, max {max:.2}"),
        egui::FontId::monospace(10.0),
        egui::Color32::LIGHT_GRAY,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_history_are_bounded() {
        let mut v = VecDeque::new();
        for i in 0..(HISTORY + 10) {
            Live::push(&mut v, i as f64);
        }
        assert_eq!(v.len(), HISTORY);
        assert_eq!(Live::median(&v, 3), Some((HISTORY + 8) as f64));
        assert_eq!(Live::median(&VecDeque::new(), 3), None);
    }
}
