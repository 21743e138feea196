//! The window's event loop and state: what is open (the scenes, the window, its swapchain and
//! frames), what the user is doing (input, script), and the order things are torn down in.

use std::ffi::CStr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use tessera::scene::Scene;
use tessera::{GpuScene, Renderer};
use tessera_vk::{ash, Context, Uploads};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use crate::camera::Controller;
use crate::frame::Frames;
use crate::knobs::SceneDoc;
use crate::overlay::{Edit, Live, Overlay};
use crate::reload::Watch;
use crate::swapchain::{Surface, Swapchain};
use crate::{Error, Outcome, Result, ShowDesc};

mod draw;
mod input;
mod scenes;
mod scripted;

/// A prepared scene and the document it came from (the left half, or the split's right).
pub(crate) struct Side {
    pub gpu: GpuScene,
    pub scene: Scene,
    pub doc: SceneDoc,
}

/// Something the GPU may still read, freed (dropped) once its frame has completed.
#[allow(dead_code)] // held, never read: dropping it is the point
pub(crate) enum Garbage {
    Scene(Box<GpuScene>),
    Uploads(Uploads),
}

/// Everything tied to the window. Field order is drop order: the overlay and frames before the
/// swapchain, the swapchain before the surface, the surface before the window.
pub(crate) struct Win {
    pub overlay: Overlay,
    pub frames: Frames,
    pub swapchain: Option<Swapchain>,
    pub surface: Surface,
    pub window: Arc<Window>,
    /// The swapchain must be made again (resize, out of date, suboptimal).
    pub stale: bool,
}

pub(crate) struct App {
    // Field order is drop order (after `Drop for App` has waited for the device).
    pub win: Option<Win>,
    pub left: Option<Side>,
    pub right: Option<Side>,
    pub garbage: Vec<(u64, Garbage)>,
    pub renderer: Renderer,
    pub ctx: Arc<Context>,
    pub desc: ShowDesc,
    /// The left half's document and scene: the truth knobs edit.
    pub doc: SceneDoc,
    pub scene: Scene,
    /// Prepare the left (and right) again before the next frame.
    pub needs_prepare: bool,
    pub split: Option<Vec<Edit>>,
    pub controller: Controller,
    pub watch: Watch,
    pub reloads: u64,
    pub error: Option<String>,
    pub live: Live,
    pub input: input::Input,
    pub script: Option<scripted::Runner>,
    pub pending_shot: Option<PathBuf>,
    pub shots: u32,
    /// Frames submitted, and per slot the last frame submitted there.
    pub frame_no: u64,
    pub slot_frames: Vec<u64>,
    /// Every frame up to this one has completed on the GPU.
    pub completed: u64,
    pub last_frame: Option<Instant>,
    pub failure: Option<Error>,
    pub quit: bool,
}

/// Opens the window and runs until quit (see [`crate::run`]).
pub fn run(desc: ShowDesc) -> Result<Outcome> {
    let event_loop = EventLoop::new().map_err(|e| Error::NoDisplay(e.to_string()))?;
    let ctx = Arc::new(context(&event_loop, &desc)?);
    let log = ctx.message_log();
    let (doc, scene) = scenes::open(&desc.source)?;
    let mut app = App::new(ctx, desc, doc, scene)?;
    let ran = event_loop.run_app(&mut app);
    let frames = app.frame_no;
    let failure = app.failure.take();
    drop(app);
    ran.map_err(|e| Error::NoDisplay(e.to_string()))?;
    if let Some(f) = failure {
        return Err(f);
    }
    Ok(Outcome {
        frames,
        validation_messages: log.problems().iter().map(|m| m.text.clone()).collect(),
    })
}

/// A context whose instance has the window system's surface extensions and whose device has
/// `VK_KHR_swapchain`.
fn context(event_loop: &EventLoop<()>, desc: &ShowDesc) -> Result<Context> {
    use raw_window_handle::HasDisplayHandle;
    let display = event_loop
        .display_handle()
        .map_err(|e| Error::NoDisplay(e.to_string()))?;
    let exts = ash_window::enumerate_required_extensions(display.as_raw())
        .map_err(|e| Error::Surface(format!("this window system has no Vulkan surface ({e:?})")))?;
    let mut cdesc = desc.context.clone();
    cdesc.instance_extensions = exts
        .iter()
        // SAFETY: ash-window returns pointers to the extension names' static strings.
        .map(|&p| unsafe { CStr::from_ptr(p) })
        .collect();
    cdesc.device_extensions = vec![ash::khr::swapchain::NAME];
    Ok(Context::new(&cdesc)?)
}

impl App {
    fn new(ctx: Arc<Context>, desc: ShowDesc, doc: SceneDoc, scene: Scene) -> Result<Self> {
        let renderer = Renderer::new(&ctx)?;
        let script = match &desc.script {
            Some(p) => Some(scripted::Runner::new(crate::script::load(p)?)),
            None => None,
        };
        let watch = Watch::new(scenes::watched(&desc.source, &doc));
        Ok(App {
            win: None,
            left: None,
            right: None,
            garbage: Vec::new(),
            renderer,
            controller: Controller::new(scene.camera),
            ctx,
            desc,
            doc,
            scene,
            needs_prepare: true,
            split: None,
            watch,
            reloads: 0,
            error: None,
            live: Live::default(),
            input: input::Input::default(),
            script,
            pending_shot: None,
            shots: 0,
            frame_no: 0,
            slot_frames: vec![0; crate::frame::FRAMES_IN_FLIGHT as usize],
            completed: 0,
            last_frame: None,
            failure: None,
            quit: false,
        })
    }

    /// Creates the window and everything that draws into it.
    fn open_window(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let (w, h) = (
            self.desc.width.unwrap_or(self.scene.width),
            self.desc.height.unwrap_or(self.scene.height),
        );
        let attrs = Window::default_attributes()
            .with_title(format!("tessera show — {}", self.doc.path.display()))
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(el.create_window(attrs).map_err(|e| Error::NoDisplay(e.to_string()))?);
        let surface = Surface::new(&self.ctx, &window)?;
        let size = window.inner_size();
        let swapchain = Swapchain::new(&self.ctx, &surface, (size.width, size.height), None)?;
        let format = swapchain
            .as_ref()
            .map_or(tessera_vk::vk::Format::B8G8R8A8_SRGB, |s| s.format);
        let overlay = Overlay::new(&self.ctx, &window, format, crate::frame::FRAMES_IN_FLIGHT as usize)?;
        let frames = Frames::new(&self.ctx)?;
        self.win = Some(Win {
            overlay,
            frames,
            swapchain,
            surface,
            window,
            stale: false,
        });
        self.live.swapchains += 1;
        self.make_attachments()
    }

    /// Ends the run with `e` (shown after the window closes).
    fn fail(&mut self, el: &ActiveEventLoop, e: Error) {
        log::error!("{e}");
        self.failure.get_or_insert(e);
        self.quit = true;
        el.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.win.is_some() {
            return;
        }
        el.set_control_flow(ControlFlow::Poll);
        if let Err(e) = self.open_window(el) {
            self.fail(el, e);
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if self.quit {
            return;
        }
        let result = match event {
            WindowEvent::CloseRequested => {
                self.quit = true;
                el.exit();
                Ok(())
            }
            WindowEvent::RedrawRequested => self.frame(el),
            WindowEvent::Resized(_) => {
                if let Some(w) = &mut self.win {
                    w.stale = true;
                }
                Ok(())
            }
            other => {
                self.on_input(el, &other);
                Ok(())
            }
        };
        if let Err(e) = result {
            self.fail(el, e);
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        if self.quit {
            return;
        }
        if let Err(e) = self.tick(el) {
            self.fail(el, e);
            return;
        }
        if let Some(w) = &self.win {
            w.window.request_redraw();
        }
    }
}

impl Drop for App {
    fn drop(&mut self) {
        // Nothing may be destroyed while a frame that uses it is pending.
        if let Err(e) = self.ctx.wait_idle() {
            log::error!("waiting for the device before closing: {e}");
        }
        self.garbage.clear();
        self.right = None;
        self.left = None;
        self.win = None;
    }
}
