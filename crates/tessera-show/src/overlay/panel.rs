//! The overlay's panel: the live numbers and every knob as widgets that return [`Edit`]s (keys
//! of the scene format), never touching the scene themselves.

use std::collections::VecDeque;

use tessera::scene::{Scene, Shading};

use super::{plot, Edit, Live};
use crate::knobs::SceneDoc;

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
    pub(super) fn show(&self, ui: &mut egui::Ui) -> Vec<Edit> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
