//! The scenes on screen: opening the source, preparing the left (and the split's right) half,
//! applying edits (uniforms in place, or a new prepare), and reloading saved files. A failed
//! edit or reload keeps the last good scene on screen and shows why in the overlay.

use std::path::PathBuf;
use std::time::Instant;

use tessera::scene::view::{view_scene_text, ViewDesc};
use tessera::scene::Scene;
use tessera::{GpuScene, PrepareOptions, TargetDesc};
use tessera_vk::vk;

use super::{App, Garbage, Side};
use crate::knobs::{apply_uniforms, classify, Change, SceneDoc};
use crate::overlay::Edit;
use crate::{Error, Result, Source};

/// Reads the source as a document and a scene: a scene file as it is, a model as `tessera
/// view` frames it. The camera is then written out explicitly (no `frame = "all"`), so later
/// edits do not frame again.
pub(super) fn open(source: &Source) -> Result<(SceneDoc, Scene)> {
    let (path, text) = match source {
        Source::Scene(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                tessera::Error::from(tessera::scene::SceneError {
                    file: p.clone(),
                    line: None,
                    column: None,
                    key: String::new(),
                    message: format!("cannot read the scene file: {e}"),
                })
            })?;
            (p.clone(), text)
        }
        Source::Model(m) => {
            // Scene::view checks the file and frames it; its text is what the window edits.
            let scene = Scene::view(m, &ViewDesc::default()).map_err(tessera::Error::from)?;
            let abs = std::path::absolute(m).unwrap_or_else(|_| m.clone());
            let mut doc = SceneDoc::parse(&abs, &view_scene_text(&abs, &ViewDesc::default())).map_err(input)?;
            doc.set_camera(&scene.camera);
            return Ok((doc, scene));
        }
    };
    let mut doc = SceneDoc::parse(&path, &text).map_err(input)?;
    let scene = doc.scene().map_err(tessera::Error::from)?;
    doc.set_camera(&scene.camera);
    Ok((doc, scene))
}

fn input(message: String) -> Error {
    Error::Tessera(tessera::Error::Input(message))
}

/// The files whose saving reloads the scene: the scene file (or the model) and what it names.
pub(super) fn watched(source: &Source, doc: &SceneDoc) -> Vec<PathBuf> {
    let own = match source {
        Source::Scene(p) | Source::Model(p) => std::path::absolute(p).unwrap_or_else(|_| p.clone()),
    };
    let mut files = vec![own];
    files.extend(doc.referenced_files());
    files
}

/// Applies `edits` to a copy of `doc`.
fn edited(doc: &SceneDoc, edits: &[Edit]) -> std::result::Result<SceneDoc, String> {
    let mut d = doc.clone();
    for e in edits {
        match e {
            Edit::Set(k, v) => d.set(k, v).map_err(|m| format!("{k}: {m}"))?,
            Edit::Remove(k) => d.remove(k),
            Edit::Split(_) => {}
        }
    }
    Ok(d)
}

impl App {
    /// The target the scenes are prepared for: the swapchain's format, the scene's samples.
    pub(super) fn target(&self) -> Option<TargetDesc> {
        let sc = self.win.as_ref()?.swapchain.as_ref()?;
        let samples = tessera_vk::conv::map_sample_count(self.scene.samples).unwrap_or(vk::SampleCountFlags::TYPE_1);
        Some(TargetDesc {
            samples,
            ..TargetDesc::new(sc.format, vk::Format::D32_SFLOAT)
        })
    }

    /// Prepares what must be prepared, recording the uploads into `cmd` (the frame's command
    /// buffer, before any pass); the replaced scenes are freed once this frame completes.
    pub(super) fn prepare_pending(&mut self, cmd: vk::CommandBuffer) -> Result<()> {
        if !self.needs_prepare {
            return Ok(());
        }
        let Some(target) = self.target() else { return Ok(()) };
        self.needs_prepare = false;
        let t = Instant::now();
        let left = self.prepare_side(&self.doc.clone(), &self.scene.clone(), &target, cmd);
        let right = match (&self.split, &left) {
            (Some(edits), Ok(_)) => Some(edited(&self.doc, edits).map_err(input).and_then(|d| {
                let s = d.scene().map_err(tessera::Error::from)?;
                self.prepare_side(&d, &s, &target, cmd)
            })),
            _ => None,
        };
        match (left, right.transpose()) {
            (Ok(l), Ok(r)) => {
                let old = [self.left.replace(l), std::mem::replace(&mut self.right, r)];
                for s in old.into_iter().flatten() {
                    self.garbage.push((self.frame_no, Garbage::Scene(Box::new(s.gpu))));
                }
                self.live.prepares += 1;
                self.live.last_prepare_ms = t.elapsed().as_secs_f64() * 1e3;
                self.live.pipelines_built = self.renderer.pipelines_built().len();
                Ok(())
            }
            (Err(e), _) | (_, Err(e)) if self.left.is_some() => {
                // Keep the last good scene drawing; say why the new one is not shown.
                self.error = Some(e.to_string());
                Ok(())
            }
            (Err(e), _) | (_, Err(e)) => Err(e),
        }
    }

    fn prepare_side(
        &mut self,
        doc: &SceneDoc,
        scene: &Scene,
        target: &TargetDesc,
        cmd: vk::CommandBuffer,
    ) -> Result<Side> {
        let opts = PrepareOptions {
            frames_in_flight: crate::frame::FRAMES_IN_FLIGHT,
            ..PrepareOptions::default()
        };
        let (mut gpu, uploads) = GpuScene::prepare_async(&self.renderer, scene, target, &opts, cmd)?;
        gpu.set_tone(scene.tone_map, scene.exposure);
        // The uploads run in the frame being recorded (frame_no + 1).
        self.garbage.push((self.frame_no + 1, Garbage::Uploads(uploads)));
        Ok(Side {
            gpu,
            scene: scene.clone(),
            doc: doc.clone(),
        })
    }

    /// Applies edits from the overlay or a script: uniforms in place when that is all they
    /// change, else a new prepare before the next frame. A bad edit changes nothing and is shown.
    pub(super) fn apply(&mut self, edits: Vec<Edit>) {
        if edits.is_empty() {
            return;
        }
        let mut plain = Vec::new();
        for e in edits {
            match e {
                Edit::Split(s) => {
                    self.split = s;
                    self.needs_prepare = true;
                }
                other => plain.push(other),
            }
        }
        if plain.is_empty() {
            return;
        }
        let t = Instant::now();
        let result = edited(&self.doc, &plain).and_then(|d| d.scene().map(|s| (d, s)).map_err(|e| e.to_string()));
        match result {
            Ok((doc, scene)) => {
                self.error = None;
                self.adopt(doc, scene);
            }
            Err(e) => self.error = Some(e),
        }
        // The whole edit: the TOML key set, the scene validated again, classified, applied.
        self.live.last_edit_ms = t.elapsed().as_secs_f64() * 1e3;
    }

    /// Makes `doc`/`scene` the left half's, updating what is on screen the cheapest way.
    fn adopt(&mut self, doc: SceneDoc, scene: Scene) {
        let change = classify(&self.scene, &scene);
        let camera_moved = format!("{:?}", self.scene.camera) != format!("{:?}", scene.camera);
        if camera_moved {
            self.controller = crate::camera::Controller::new(scene.camera);
        }
        let samples_changed = self.scene.samples != scene.samples;
        self.doc = doc;
        self.scene = scene;
        match change {
            Change::None => {}
            Change::Uniform => {
                let t = Instant::now();
                if let Err(e) = self.apply_uniforms() {
                    // Not expressible as uniforms after all: prepare.
                    log::info!("uniform update fell back to a prepare: {e}");
                    self.needs_prepare = true;
                }
                self.live.uniform_updates += 1;
                self.live.last_uniform_ms = t.elapsed().as_secs_f64() * 1e3;
            }
            Change::Prepare => self.needs_prepare = true,
        }
        if samples_changed {
            if let Err(e) = self.make_attachments() {
                self.error = Some(e.to_string());
            }
        }
    }

    fn apply_uniforms(&mut self) -> tessera::Result<()> {
        let scene = self.scene.clone();
        if let Some(l) = &mut self.left {
            for w in apply_uniforms(&mut l.gpu, &scene)? {
                log::warn!("{w}");
            }
            l.scene = scene.clone();
            l.doc = self.doc.clone();
        }
        if let (Some(r), Some(edits)) = (&mut self.right, &self.split) {
            let d = edited(&self.doc, edits).map_err(tessera::Error::Input)?;
            let s = d.scene()?;
            if classify(&r.scene, &s) == Change::Prepare {
                return Err(tessera::Error::Input("the right half needs a prepare".into()));
            }
            apply_uniforms(&mut r.gpu, &s)?;
            r.scene = s;
            r.doc = d;
        }
        Ok(())
    }

    /// Reloads after a save: the file read and validated again, then always prepared (a texture
    /// may have changed). A bad file keeps the last good scene and shows the error.
    pub(super) fn reload(&mut self) {
        self.reloads += 1;
        let fresh = match &self.desc.source {
            Source::Scene(p) => std::fs::read_to_string(p)
                .map_err(|e| format!("{}: cannot read the scene file: {e}", p.display()))
                .and_then(|t| SceneDoc::parse(p, &t))
                .and_then(|d| d.scene().map(|s| (d, s)).map_err(|e| e.to_string())),
            Source::Model(_) => self
                .doc
                .scene()
                .map(|s| (self.doc.clone(), s))
                .map_err(|e| e.to_string()),
        };
        match fresh {
            Ok((mut doc, scene)) => {
                // The document and the scene agree on the camera; the view stays where it is.
                doc.set_camera(&scene.camera);
                self.error = None;
                self.controller.home = scene.camera;
                let samples_changed = self.scene.samples != scene.samples;
                self.doc = doc;
                self.scene = scene;
                self.needs_prepare = true;
                if samples_changed {
                    if let Err(e) = self.make_attachments() {
                        self.error = Some(e.to_string());
                    }
                }
                self.watch = crate::reload::Watch::new(watched(&self.desc.source, &self.doc));
            }
            Err(e) => {
                log::warn!("reload: {e}");
                self.error = Some(e);
            }
        }
    }
}
