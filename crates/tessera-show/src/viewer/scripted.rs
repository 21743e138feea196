//! Replaying a script, one step at a time between frames, and the per-frame chores around it:
//! fly keys held, hot reload polling, and the `stats` JSON a test reads.

use std::time::{Duration, Instant};

use winit::event_loop::ActiveEventLoop;

use super::App;
use crate::overlay::{Edit, Live};
use crate::script::Step;
use crate::{Error, Result};

/// How long a script waits for a resize or a reload before it fails.
const PATIENCE: Duration = Duration::from_secs(10);

/// Where a script is.
pub(crate) struct Runner {
    steps: Vec<Step>,
    next: usize,
    /// Frames still to draw before the next step.
    frames_left: u32,
    /// A fly key held for `frames_left` frames.
    held: Option<String>,
    /// Waiting for the window to reach this size, since then.
    resize: Option<((u32, u32), Instant)>,
    /// Waiting for a reload beyond this count, since then.
    reload: Option<(u64, Instant)>,
    /// Frames drawn when the last step ran (a step waits for at least one new frame).
    last_frame: u64,
}

impl Runner {
    pub fn new(steps: Vec<Step>) -> Self {
        Runner {
            steps,
            next: 0,
            frames_left: 0,
            held: None,
            resize: None,
            reload: None,
            last_frame: 0,
        }
    }
}

/// One scripted frame lasts this long for the fly keys (a 60 Hz frame), whatever the machine.
const SCRIPT_FRAME_S: f64 = 1.0 / 60.0;

impl App {
    /// Between frames: reload saved files, then run the script up to its next wait.
    pub(super) fn tick(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let waiting_reload = self.script.as_ref().is_some_and(|r| r.reload.is_some());
        if self.watch.changed(waiting_reload) {
            self.reload();
        }
        let Some(mut r) = self.script.take() else { return Ok(()) };
        let result = self.run_script(el, &mut r);
        self.script = Some(r);
        result
    }

    fn run_script(&mut self, el: &ActiveEventLoop, r: &mut Runner) -> Result<()> {
        if self.frame_no == r.last_frame && self.frame_no > 0 && r.next > 0 {
            return Ok(()); // no frame drawn since the last step
        }
        if r.frames_left > 0 {
            if self.frame_no > r.last_frame {
                r.frames_left -= 1;
                r.last_frame = self.frame_no;
                if r.held.is_some() {
                    self.fly(SCRIPT_FRAME_S);
                }
            }
            if r.frames_left > 0 {
                return Ok(());
            }
            if let Some(k) = r.held.take() {
                self.input.held.remove(&k);
            }
        }
        if !self.waited(r)? {
            return Ok(());
        }
        while let Some(step) = r.steps.get(r.next).cloned() {
            r.next += 1;
            r.last_frame = self.frame_no;
            if self.step(el, r, step)? {
                return Ok(());
            }
        }
        Ok(())
    }

    /// Whether a pending resize or reload is over; an error after [`PATIENCE`].
    fn waited(&mut self, r: &mut Runner) -> Result<bool> {
        if let Some(((w, h), since)) = r.resize {
            let now = self
                .win
                .as_ref()
                .and_then(|w| w.swapchain.as_ref())
                .map(|s| (s.extent.width, s.extent.height));
            if now == Some((w, h)) && self.frame_no > r.last_frame {
                r.resize = None;
            } else if since.elapsed() > PATIENCE {
                return Err(self.script_error(r, format!("the window did not reach {w}×{h} (it is {now:?})")));
            } else {
                return Ok(false);
            }
        }
        if let Some((count, since)) = r.reload {
            if self.reloads > count && !self.needs_prepare && self.frame_no > r.last_frame {
                r.reload = None;
            } else if since.elapsed() > PATIENCE {
                return Err(self.script_error(r, "no reload: the watched files did not change".into()));
            } else {
                return Ok(false);
            }
        }
        Ok(true)
    }

    fn script_error(&self, r: &Runner, message: String) -> Error {
        Error::Script {
            file: self.desc.script.clone().unwrap_or_default(),
            line: r.next,
            message,
        }
    }

    /// Runs one step; `true` when it waits for frames (or an event) before the next.
    fn step(&mut self, el: &ActiveEventLoop, r: &mut Runner, step: Step) -> Result<bool> {
        match step {
            Step::Wait(n) => r.frames_left = n,
            Step::Key { name, frames } => {
                self.press(el, &name);
                if super::input::is_fly_key(&name) {
                    r.held = Some(name);
                }
                r.frames_left = frames;
            }
            Step::Drag { button, dx, dy } => self.drag(button, dx, dy),
            Step::Scroll(lines) => self.scroll(lines),
            Step::Set { key, value } => self.apply(vec![Edit::Set(key, value)]),
            Step::Unset(key) => self.apply(vec![Edit::Remove(key)]),
            Step::Split(s) => self.apply(vec![Edit::Split(s.map(|(k, v)| vec![Edit::Set(k, v)]))]),
            Step::Overlay(on) => {
                if let Some(w) = &mut self.win {
                    w.overlay.visible = on;
                }
            }
            Step::Resize(w, h) => {
                if let Some(win) = &self.win {
                    let _ = win.window.request_inner_size(winit::dpi::PhysicalSize::new(w, h));
                }
                r.resize = Some(((w, h), Instant::now()));
                return Ok(true);
            }
            Step::Screenshot(path) => {
                self.pending_shot = Some(path);
                r.frames_left = 1;
            }
            Step::Stats(path) => self.write_stats(&path)?,
            Step::Copy(from, to) => copy(&from, &to)?,
            Step::WaitReload => {
                r.reload = Some((self.reloads, Instant::now()));
                return Ok(true);
            }
            Step::Quit => {
                self.quit = true;
                el.exit();
                return Ok(true);
            }
        }
        Ok(r.frames_left > 0)
    }

    /// The live numbers and counters as JSON (for tests and for people comparing settings).
    fn write_stats(&self, path: &std::path::Path) -> Result<()> {
        let l = &self.live;
        let c = self.ctx.counters();
        let extent = self
            .win
            .as_ref()
            .and_then(|w| w.swapchain.as_ref())
            .map(|s| [s.extent.width, s.extent.height]);
        let json = serde_json::json!({
            "frames": l.frames,
            "gpu_ms_median": Live::median(&l.gpu_ms, 30),
            "overlay_gpu_ms_median": Live::median(&l.overlay_gpu_ms, 30),
            "frame_ms_median": Live::median(&l.frame_ms, 30),
            "record_ms": l.record_ms,
            "triangles": l.triangles,
            "patches": l.patches,
            "evaluations": l.evaluations,
            "vertices": l.vertices,
            "pipelines_built": self.renderer.pipelines_built().len(),
            "gpu_memory_bytes": self.ctx.memory_report().allocated_bytes,
            "prepares": l.prepares,
            "last_prepare_ms": l.last_prepare_ms,
            "uniform_updates": l.uniform_updates,
            "last_uniform_ms": l.last_uniform_ms,
            "last_edit_ms": l.last_edit_ms,
            "swapchains": l.swapchains,
            "reloads": self.reloads,
            "extent": extent,
            "split": self.right.is_some(),
            "error": self.error,
            "counters": {
                "allocations": c.allocations,
                "objects": c.objects,
                "upload_bytes": c.upload_bytes,
                "submits": c.submits,
            },
            "validation_messages": self.ctx.message_log().problems().len(),
        });
        let text = serde_json::to_string_pretty(&json).expect("JSON values serialise");
        crate::shot::write_atomic(path, text.as_bytes())
    }
}

fn copy(from: &std::path::Path, to: &std::path::Path) -> Result<()> {
    let bytes = std::fs::read(from).map_err(|e| Error::Write {
        path: from.to_path_buf(),
        message: format!("cannot read: {e}"),
    })?;
    // A plain write, as an editor saving in place does (the watcher must see it).
    std::fs::write(to, bytes).map_err(|e| Error::Write {
        path: to.to_path_buf(),
        message: format!("cannot write: {e}"),
    })
}
