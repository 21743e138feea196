//! Mouse and keys → camera and commands. Real events and a script's steps end in the same
//! calls ([`App::press`], [`App::drag`], [`App::scroll`]), so a scripted run is a person's run.

use std::collections::HashSet;

use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{KeyCode, PhysicalKey};

use super::App;
use crate::script::Button;

/// The mouse and held keys.
#[derive(Debug, Default)]
pub(crate) struct Input {
    pub buttons: HashSet<u8>,
    pub cursor: Option<(f64, f64)>,
    /// Fly keys held down (w, a, s, d, e, c), by name.
    pub held: HashSet<String>,
}

/// The name a key has in scripts; `None` for keys the viewer does not bind.
pub fn map_key(code: KeyCode) -> Option<&'static str> {
    Some(match code {
        KeyCode::KeyF => "f",
        KeyCode::KeyR => "r",
        KeyCode::KeyW => "w",
        KeyCode::KeyA => "a",
        KeyCode::KeyS => "s",
        KeyCode::KeyD => "d",
        KeyCode::KeyE => "e",
        KeyCode::KeyC => "c",
        KeyCode::KeyQ => "q",
        KeyCode::Escape => "escape",
        KeyCode::Tab => "tab",
        KeyCode::F12 => "f12",
        _ => return None,
    })
}

fn map_button(b: MouseButton) -> Option<Button> {
    match b {
        MouseButton::Left => Some(Button::Left),
        MouseButton::Right => Some(Button::Right),
        MouseButton::Middle => Some(Button::Middle),
        _ => None,
    }
}

fn button_bit(b: Button) -> u8 {
    match b {
        Button::Left => 0,
        Button::Right => 1,
        Button::Middle => 2,
    }
}

/// Whether `name` is a fly key (held, not pressed once).
pub fn is_fly_key(name: &str) -> bool {
    matches!(name, "w" | "a" | "s" | "d" | "e" | "c")
}

impl App {
    /// A window event that is not a redraw, resize or close.
    pub(super) fn on_input(&mut self, el: &ActiveEventLoop, event: &WindowEvent) {
        let consumed = match &mut self.win {
            Some(w) => w.overlay.on_event(&w.window, event),
            None => false,
        };
        match event {
            WindowEvent::KeyboardInput { event: k, .. } => {
                let Some(name) = (match k.physical_key {
                    PhysicalKey::Code(c) => map_key(c),
                    _ => None,
                }) else {
                    return;
                };
                match k.state {
                    ElementState::Released => {
                        self.input.held.remove(name);
                    }
                    ElementState::Pressed if !consumed && !k.repeat => self.press(el, name),
                    ElementState::Pressed => {}
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                if let Some(b) = map_button(*button) {
                    match state {
                        ElementState::Pressed if !consumed => {
                            self.input.buttons.insert(button_bit(b));
                        }
                        _ => {
                            self.input.buttons.remove(&button_bit(b));
                        }
                    }
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let now = (position.x, position.y);
                if let Some(last) = self.input.cursor {
                    let (dx, dy) = (now.0 - last.0, now.1 - last.1);
                    if self.input.buttons.contains(&0) {
                        self.drag(Button::Left, dx, dy);
                    } else if self.input.buttons.contains(&1) || self.input.buttons.contains(&2) {
                        self.drag(Button::Right, dx, dy);
                    }
                }
                self.input.cursor = Some(now);
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => *y as f64,
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                self.scroll(lines);
            }
            _ => {}
        }
    }

    /// A key pressed (by a person or a script).
    pub(super) fn press(&mut self, el: &ActiveEventLoop, name: &str) {
        match name {
            "q" | "escape" => {
                self.quit = true;
                el.exit();
            }
            "f" => {
                if let Some((lo, hi)) = self.left.as_ref().and_then(|s| s.gpu.world_bounds()) {
                    self.controller.frame(lo, hi);
                }
            }
            "r" => self.controller.reset(),
            "tab" => {
                if let Some(w) = &mut self.win {
                    w.overlay.visible = !w.overlay.visible;
                }
            }
            "f12" => {
                self.shots += 1;
                self.pending_shot = Some(std::path::PathBuf::from(format!("tessera-shot-{}.png", self.shots)));
            }
            fly if is_fly_key(fly) => {
                self.input.held.insert(fly.to_string());
            }
            _ => {}
        }
    }

    /// A mouse drag of `dx`, `dy` pixels.
    pub(super) fn drag(&mut self, button: Button, dx: f64, dy: f64) {
        match button {
            Button::Left => self.controller.orbit(dx, dy),
            Button::Right | Button::Middle => {
                let h = self
                    .win
                    .as_ref()
                    .and_then(|w| w.swapchain.as_ref())
                    .map_or(1.0, |s| s.extent.height as f64);
                self.controller.pan(dx, dy, h);
            }
        }
    }

    pub(super) fn scroll(&mut self, lines: f64) {
        self.controller.zoom(lines);
    }

    /// Moves the camera for the fly keys held, over `seconds`.
    pub(super) fn fly(&mut self, seconds: f64) {
        if self.input.held.is_empty() {
            return;
        }
        let step = self.controller.fly_step(seconds);
        let h = &self.input.held;
        let axis = |pos: &str, neg: &str| (h.contains(pos) as i32 - h.contains(neg) as i32) as f64;
        let (f, r, u) = (axis("w", "s"), axis("d", "a"), axis("e", "c"));
        self.controller.fly(f * step, r * step, u * step);
    }
}
