//! The overlay: live numbers, a plot of recent GPU time, and every knob, drawn with egui in a
//! second rendering pass over the scene (so screenshots leave it out). Widgets never touch the
//! scene: they return [`Edit`]s, which the viewer applies exactly as a script's `set` does.

use std::collections::VecDeque;
use std::sync::Arc;

use tessera::scene::{Scene, Shading};
use tessera_vk::{vk, Context};

use crate::knobs::SceneDoc;
use crate::{Error, Result};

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

/// What the panel shows: the numbers, the scene's knobs as they are, and any error.
pub struct Panel<'a> {
    pub live: &'a Live,
    pub doc: &'a SceneDoc,
    pub scene: &'a Scene,
    pub error: Option<&'a str>,
    /// The right half's edits, when split.
    pub split: Option<&'a [Edit]>,
    pub samples: &'a [u32],
    pub device: &'a str,
}

const SPACINGS: [&str; 3] = ["equal", "fractional_odd", "fractional_even"];
const KERNELS: [&str; 5] = ["central", "sobel", "scharr", "prewitt", "sobel5"];
const PARALLAX: [&str; 5] = ["none", "basic", "steep", "occlusion", "relief"];
const TONE_MAPS: [&str; 3] = ["none", "khronos_neutral", "aces"];

impl Panel<'_> {
    fn show(&self, ui: &mut egui::Ui) -> Vec<Edit> {
        let mut edits = Vec::new();
        let height = (ui.max_rect().height() - 16.0).max(120.0);
        egui::Window::new("tessera")
            .default_pos([8.0, 8.0])
            .default_width(300.0)
            .default_height(height)
            .vscroll(true)
            .show(ui.ctx(), |ui| {
                if let Some(e) = self.error {
                    ui.colored_label(egui::Color32::from_rgb(255, 110, 90), e);
                    ui.separator();
                }
                self.numbers(ui);
                ui.separator();
                egui::CollapsingHeader::new("view")
                    .default_open(true)
                    .show(ui, |ui| self.global(ui, &mut edits));
                for i in 0..self.scene.objects.len() {
                    egui::CollapsingHeader::new(format!("objects[{i}]"))
                        .default_open(i == 0)
                        .show(ui, |ui| self.object(ui, i, &mut edits));
                }
                ui.label("drag: orbit · right/middle drag: pan · wheel: zoom · WASD/E/C: fly");
                ui.label("F: frame all · R: reset · F12: screenshot · Tab: overlay · Q/Esc: quit");
            });
        edits
    }

    fn numbers(&self, ui: &mut egui::Ui) {
        let l = self.live;
        let med = |v: &VecDeque<f64>| Live::median(v, 30).map_or("–".into(), |m| format!("{m:.2} ms"));
        egui::Grid::new("numbers").num_columns(2).show(ui, |ui| {
            let mut row = |k: &str, v: String| {
                ui.label(k);
                ui.monospace(v);
                ui.end_row();
            };
            row("device", self.device.to_string());
            row("GPU scene", med(&l.gpu_ms));
            row("GPU overlay", med(&l.overlay_gpu_ms));
            row("frame", med(&l.frame_ms));
            row("CPU record", format!("{:.3} ms", l.record_ms));
            row("triangles", l.triangles.to_string());
            row("patches", l.patches.to_string());
            row("evaluations", l.evaluations.to_string());
            row("pipelines", l.pipelines_built.to_string());
            row(
                "GPU memory",
                format!("{:.1} MiB", l.gpu_memory_bytes as f64 / (1 << 20) as f64),
            );
            row("prepares", format!("{} (last {:.1} ms)", l.prepares, l.last_prepare_ms));
            row(
                "uniform updates",
                format!("{} (last {:.3} ms)", l.uniform_updates, l.last_uniform_ms),
            );
        });
        plot(ui, &l.gpu_ms);
    }

    fn global(&self, ui: &mut egui::Ui, edits: &mut Vec<Edit>) {
        let n = self.scene.objects.len();
        let mut wire =
            (0..n).all(|i| self.doc.get(&format!("objects.{i}.wireframe")).as_deref() == Some("\"overlay\""));
        if ui.checkbox(&mut wire, "wireframe overlay").changed() {
            let v = if wire { "\"overlay\"" } else { "\"off\"" };
            edits.extend((0..n).map(|i| Edit::Set(format!("objects.{i}.wireframe"), v.into())));
        }
        let samples = self.scene.samples;
        combo(
            ui,
            "MSAA",
            &samples.to_string(),
            self.samples.iter().map(|s| s.to_string()),
            |v| edits.push(Edit::Set("render.samples".into(), v)),
        );
        let tone = self
            .doc
            .get("render.tone_map")
            .map(unquote)
            .unwrap_or_else(|| "none".into());
        combo(ui, "tone map", &tone, TONE_MAPS.iter().map(|s| s.to_string()), |v| {
            edits.push(Edit::Set("render.tone_map".into(), quote(&v)))
        });
        // On or off is a prepare (the debug pipelines); from one view to another, a uniform.
        let debug = self.scene.debug_view.map_or("none", |v| v.name());
        let views = std::iter::once("none").chain(tessera_pipelines::gpu::DebugView::ALL.iter().map(|(n, _)| *n));
        combo(ui, "debug view", debug, views.map(str::to_string), |v| {
            edits.push(Edit::Set("render.debug_view".into(), quote(&v)))
        });
        let mut exposure = self.scene.exposure;
        if ui
            .add(
                egui::Slider::new(&mut exposure, 0.05..=8.0)
                    .logarithmic(true)
                    .text("exposure"),
            )
            .changed()
        {
            edits.push(Edit::Set("render.exposure".into(), format!("{exposure:?}")));
        }
        self.split_presets(ui, edits);
        self.lights(ui, edits);
    }

    fn split_presets(&self, ui: &mut egui::Ui, edits: &mut Vec<Edit>) {
        let presets = [
            ("off", None),
            ("normal-mapped, not displaced", Some(self.normal_mapped_instead())),
            ("level 64", Some(self.every_level("64"))),
            ("level 4", Some(self.every_level("4"))),
            ("wireframe only", Some(self.every_object("wireframe", "\"only\""))),
        ];
        let current = match self.split {
            None => "off".to_string(),
            Some([]) => "same".to_string(),
            Some(e) => e.iter().map(describe).collect::<Vec<_>>().join(", "),
        };
        egui::ComboBox::from_label("split: right half")
            .selected_text(current)
            .show_ui(ui, |ui| {
                for (name, preset) in presets {
                    if ui.selectable_label(false, name).clicked() {
                        edits.push(Edit::Split(preset));
                    }
                }
            });
    }

    /// `key = value` on every object.
    fn every_object(&self, key: &str, value: &str) -> Vec<Edit> {
        (0..self.scene.objects.len())
            .map(|i| Edit::Set(format!("objects.{i}.{key}"), value.to_string()))
            .collect()
    }

    /// Every tessellated object at fixed level `level`.
    fn every_level(&self, level: &str) -> Vec<Edit> {
        let mut e = Vec::new();
        for (i, o) in self.scene.objects.iter().enumerate() {
            if o.tessellation.is_some() {
                e.extend(mode_edits(i, "fixed"));
                e.push(Edit::Set(format!("objects.{i}.tessellation.level"), level.to_string()));
            }
        }
        e
    }

    /// The right half of the split: every displacing material normal-mapped instead.
    fn normal_mapped_instead(&self) -> Vec<Edit> {
        let mut e = Vec::new();
        for (name, m) in &self.scene.materials {
            if m.displace {
                e.push(Edit::Set(format!("materials.{name}.displace"), "false".into()));
            }
        }
        e
    }

    fn lights(&self, ui: &mut egui::Ui, edits: &mut Vec<Edit>) {
        for i in 0.. {
            let key = |k: &str| format!("lights.{i}.{k}");
            let Some(intensity) = self
                .doc
                .get(&key("intensity"))
                .or_else(|| self.doc.get(&key("color")).map(|_| "1.0".into()))
            else {
                break;
            };
            ui.horizontal(|ui| {
                ui.label(format!("light {i}"));
                let mut v = intensity.parse::<f64>().unwrap_or(1.0);
                if ui
                    .add(egui::DragValue::new(&mut v).speed(0.1).range(0.0..=1e6).prefix("I "))
                    .changed()
                {
                    edits.push(Edit::Set(key("intensity"), format!("{v:?}")));
                }
                if let Some(l) = self.scene.lights.get(i) {
                    let mut p = l.position;
                    let mut moved = false;
                    for c in [&mut p.x, &mut p.y, &mut p.z] {
                        moved |= ui.add(egui::DragValue::new(c).speed(0.05)).changed();
                    }
                    if moved && self.doc.get(&key("position")).is_some() {
                        edits.push(Edit::Set(key("position"), format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z)));
                    }
                }
            });
        }
    }

    fn object(&self, ui: &mut egui::Ui, i: usize, edits: &mut Vec<Edit>) {
        let o = &self.scene.objects[i];
        let key = |k: &str| format!("objects.{i}.{k}");
        let mode = match &o.tessellation {
            None => "off".to_string(),
            Some(t) => format!("{:?}", t.mode).to_lowercase(),
        };
        combo(
            ui,
            "tessellation",
            &mode,
            ["off", "fixed", "adaptive"].map(String::from).into_iter(),
            |v| edits.extend(mode_edits(i, &v)),
        );
        if let Some(t) = &o.tessellation {
            if mode == "fixed" {
                let mut level = t.outer.first().copied().unwrap_or(1.0);
                if ui
                    .add(egui::Slider::new(&mut level, 1.0..=64.0).text("level"))
                    .changed()
                {
                    edits.push(Edit::Remove(key("tessellation.outer")));
                    edits.push(Edit::Remove(key("tessellation.inner")));
                    edits.push(Edit::Set(key("tessellation.level"), format!("{level:?}")));
                }
            } else {
                let mut px = t.target_px;
                if ui
                    .add(
                        egui::Slider::new(&mut px, 1.0..=64.0)
                            .logarithmic(true)
                            .text("target px"),
                    )
                    .changed()
                {
                    edits.push(Edit::Set(key("tessellation.target_px"), format!("{:?}", px as f64)));
                }
            }
            let spacing = format!("{:?}", t.spacing);
            let current = SPACINGS
                .iter()
                .find(|s| s.replace('_', "") == spacing.to_lowercase())
                .copied()
                .unwrap_or("equal");
            combo(ui, "spacing", current, SPACINGS.iter().map(|s| s.to_string()), |v| {
                edits.push(Edit::Set(key("tessellation.spacing"), quote(&v)))
            });
        }
        let shading = match o.shading {
            Some(Shading::Pbr) => "pbr",
            Some(Shading::Phong) => "phong",
            None => "default",
        };
        combo(
            ui,
            "shading",
            shading,
            ["phong", "pbr"].map(String::from).into_iter(),
            |v| edits.push(Edit::Set(key("shading"), quote(&v))),
        );
        if let Some(m) = o.material.as_deref() {
            self.material(ui, m, edits);
        }
    }

    fn material(&self, ui: &mut egui::Ui, name: &str, edits: &mut Vec<Edit>) {
        let Some(m) = self.scene.materials.get(name) else {
            return;
        };
        let key = |k: &str| format!("materials.{name}.{k}");
        ui.label(format!("material {name}"));
        if m.height.is_some() {
            let mut s = m.height_scale;
            if ui
                .add(
                    egui::DragValue::new(&mut s)
                        .speed(0.002)
                        .range(-10.0..=10.0)
                        .prefix("height scale "),
                )
                .changed()
            {
                edits.push(Edit::Set(key("height_scale"), format!("{:?}", s as f64)));
            }
            let mut displace = m.displace;
            if ui.checkbox(&mut displace, "displace").changed() {
                edits.push(Edit::Set(key("displace"), displace.to_string()));
            }
        }
        let normal = self
            .doc
            .get(&key("normal_map"))
            .map(unquote)
            .unwrap_or_else(|| "none".into());
        let mut choices = vec!["none".to_string()];
        if m.height.is_some() {
            choices.push("derive".into());
        }
        if !choices.contains(&normal) {
            choices.push(normal.clone());
        }
        combo(ui, "normal map", &normal, choices.into_iter(), |v| {
            edits.push(Edit::Set(key("normal_map"), quote(&v)))
        });
        if normal == "derive" {
            let kernel = self
                .doc
                .get(&key("normal_kernel"))
                .map(unquote)
                .unwrap_or_else(|| "sobel".into());
            combo(ui, "kernel", &kernel, KERNELS.iter().map(|s| s.to_string()), |v| {
                edits.push(Edit::Set(key("normal_kernel"), quote(&v)))
            });
            let strength = self
                .doc
                .get(&key("normal_strength"))
                .map(unquote)
                .unwrap_or_else(|| "auto".into());
            let mut auto = strength == "auto";
            ui.horizontal(|ui| {
                if ui.checkbox(&mut auto, "auto strength").changed() {
                    let v = if auto {
                        "\"auto\"".to_string()
                    } else {
                        "1.0".to_string()
                    };
                    edits.push(Edit::Set(key("normal_strength"), v));
                }
                let mut v = strength.parse::<f64>().unwrap_or(1.0);
                if !auto
                    && ui
                        .add(egui::DragValue::new(&mut v).speed(0.05).range(0.0..=100.0))
                        .changed()
                {
                    edits.push(Edit::Set(key("normal_strength"), format!("{v:?}")));
                }
            });
        }
        if !m.displace && m.height.is_some() {
            self.parallax(ui, name, edits);
        }
    }

    fn parallax(&self, ui: &mut egui::Ui, name: &str, edits: &mut Vec<Edit>) {
        let key = |k: &str| format!("materials.{name}.{k}");
        let method = self
            .doc
            .get(&key("parallax"))
            .map(unquote)
            .unwrap_or_else(|| "none".into());
        combo(ui, "parallax", &method, PARALLAX.iter().map(|s| s.to_string()), |v| {
            edits.push(Edit::Set(key("parallax"), quote(&v)))
        });
        if let Some(p) = self.scene.materials.get(name).and_then(|m| m.parallax) {
            let (mut lo, mut hi) = (p.min_layers, p.max_layers);
            ui.horizontal(|ui| {
                ui.label("layers");
                let a = ui.add(egui::DragValue::new(&mut lo).range(1..=256)).changed();
                let b = ui.add(egui::DragValue::new(&mut hi).range(1..=256)).changed();
                if a || b {
                    edits.push(Edit::Set(
                        key("parallax_layers"),
                        format!("[{}, {}]", lo.min(hi), hi.max(lo)),
                    ));
                }
            });
        }
    }
}

/// The edits that switch object `i`'s tessellation to `mode` ("off", "fixed", "adaptive"),
/// dropping the keys of the other mode.
pub fn mode_edits(i: usize, mode: &str) -> Vec<Edit> {
    let key = |k: &str| format!("objects.{i}.tessellation{k}");
    match mode {
        "off" => vec![Edit::Remove(key(""))],
        "fixed" => vec![
            Edit::Remove(key(".target_px")),
            Edit::Remove(key(".min_level")),
            Edit::Remove(key(".max_level")),
            Edit::Set(key(".mode"), "\"fixed\"".into()),
        ],
        _ => vec![
            Edit::Remove(key(".level")),
            Edit::Remove(key(".outer")),
            Edit::Remove(key(".inner")),
            Edit::Set(key(".mode"), "\"adaptive\"".into()),
        ],
    }
}

fn combo(
    ui: &mut egui::Ui,
    label: &str,
    current: &str,
    choices: impl Iterator<Item = String>,
    mut pick: impl FnMut(String),
) {
    egui::ComboBox::from_label(label)
        .selected_text(current)
        .show_ui(ui, |ui| {
            for c in choices {
                if ui.selectable_label(c == current, &c).clicked() && c != current {
                    pick(c);
                }
            }
        });
}

/// An edit as the overlay names it.
fn describe(e: &Edit) -> String {
    match e {
        Edit::Set(k, v) => format!("{k} = {v}"),
        Edit::Remove(k) => format!("no {k}"),
        Edit::Split(_) => "split".into(),
    }
}

fn quote(s: &str) -> String {
    format!("{s:?}")
}

fn unquote(s: String) -> String {
    s.trim_matches('"').to_string()
}

/// The last seconds of GPU time as a line, scaled to its maximum.
fn plot(ui: &mut egui::Ui, values: &VecDeque<f64>) {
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

    #[test]
    fn a_mode_switch_drops_the_other_modes_keys() {
        let e = mode_edits(2, "adaptive");
        assert!(e.contains(&Edit::Remove("objects.2.tessellation.level".into())));
        assert_eq!(
            e.last(),
            Some(&Edit::Set("objects.2.tessellation.mode".into(), "\"adaptive\"".into()))
        );
        assert_eq!(
            mode_edits(0, "off"),
            vec![Edit::Remove("objects.0.tessellation".into())]
        );
    }
}
