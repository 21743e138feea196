//! `tessera show --script FILE`: a scripted run, one command a line, replayed frame by frame
//! through the same handlers as the mouse, the keys and the overlay, so that a test drives the
//! window as a person would and gets the same pixels every time.
//!
//! ```text
//! # comments and blank lines are skipped
//! wait 3                       # draw 3 frames
//! key f                        # press a key (f, r, w, a, s, d, q, escape, tab, f12); `key w 10` holds it 10 frames
//! drag left 120 -40            # orbit (left), pan (right or middle) by pixels
//! scroll 2                     # zoom in 2 lines (negative: out)
//! set objects.0.tessellation.level 32   # a knob: any scene key, a TOML value
//! unset objects.0.tessellation          # remove a key
//! split objects.0.tessellation.level 64 # the right half with this knob changed; `split off`
//! overlay off                  # hide or show the overlay
//! resize 640 360               # ask the window system for a new size, then wait for it
//! screenshot shot.png          # the view as PNG (no overlay) and shot.toml beside it
//! stats stats.json             # the live numbers and counters as JSON
//! copy good.toml scene.toml    # copy a file (an editor saving), then:
//! wait_reload                  # wait until the watcher has reloaded (or failed to)
//! quit
//! ```

use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// A mouse button as the camera uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Button {
    /// Orbit.
    Left,
    /// Pan.
    Right,
    /// Pan.
    Middle,
}

/// One scripted step.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    Wait(u32),
    Key { name: String, frames: u32 },
    Drag { button: Button, dx: f64, dy: f64 },
    Scroll(f64),
    Set { key: String, value: String },
    Unset(String),
    Split(Option<(String, String)>),
    Overlay(bool),
    Resize(u32, u32),
    Screenshot(PathBuf),
    Stats(PathBuf),
    Copy(PathBuf, PathBuf),
    WaitReload,
    Quit,
}

/// The keys a script may press (those the viewer binds).
pub const KEYS: &[&str] = &["f", "r", "w", "a", "s", "d", "e", "c", "q", "escape", "tab", "f12"];

/// Reads a script; paths in it are relative to the script's folder.
pub fn load(path: &Path) -> Result<Vec<Step>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Script {
        file: path.to_path_buf(),
        line: 0,
        message: format!("cannot read the script: {e}"),
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    parse(&text, base).map_err(|(line, message)| Error::Script {
        file: path.to_path_buf(),
        line,
        message,
    })
}

/// Parses script text; `Err((line, message))` names the first bad line.
pub fn parse(text: &str, base: &Path) -> std::result::Result<Vec<Step>, (usize, String)> {
    let mut steps = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split_once(" #").map_or(raw, |(a, _)| a).trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        steps.push(parse_line(line, base).map_err(|m| (i + 1, m))?);
    }
    Ok(steps)
}

/// One line's command and its arguments, with the readers every command uses.
struct Line<'a> {
    cmd: &'a str,
    rest: &'a str,
    args: Vec<&'a str>,
    base: &'a Path,
}

type Parsed<T> = std::result::Result<T, String>;

impl Line<'_> {
    fn num(&self, i: usize, what: &str) -> Parsed<f64> {
        self.args
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{}: {what} must be a number, e.g. `{}`", self.cmd, example(self.cmd)))
    }

    fn count(&self, i: usize, what: &str) -> Parsed<u32> {
        self.args.get(i).and_then(|v| v.parse::<u32>().ok()).ok_or_else(|| {
            format!(
                "{}: {what} must be a whole number, e.g. `{}`",
                self.cmd,
                example(self.cmd)
            )
        })
    }

    fn path(&self) -> Parsed<PathBuf> {
        if self.rest.is_empty() {
            return Err(format!("{}: give a file, e.g. `{}`", self.cmd, example(self.cmd)));
        }
        Ok(self.base.join(self.rest))
    }

    fn knob(&self) -> Parsed<(String, String)> {
        match self.rest.split_once(char::is_whitespace) {
            Some((k, v)) if !v.trim().is_empty() => Ok((k.to_string(), v.trim().to_string())),
            _ => Err(format!(
                "{}: give a scene key and a value, e.g. `{}`",
                self.cmd,
                example(self.cmd)
            )),
        }
    }

    fn key(&self) -> Parsed<Step> {
        let name = self.args.first().map(|s| s.to_ascii_lowercase()).unwrap_or_default();
        if !KEYS.contains(&name.as_str()) {
            return Err(format!(
                "key {name:?}: not a key the viewer binds; one of {}",
                KEYS.join(", ")
            ));
        }
        let frames = if self.args.len() > 1 {
            self.count(1, "the frames held")?
        } else {
            1
        };
        Ok(Step::Key { name, frames })
    }

    fn drag(&self) -> Parsed<Step> {
        let button = match self.args.first().copied() {
            Some("left") => Button::Left,
            Some("right") => Button::Right,
            Some("middle") => Button::Middle,
            _ => return Err("drag: the button is left, right or middle, e.g. `drag left 100 0`".into()),
        };
        Ok(Step::Drag {
            button,
            dx: self.num(1, "dx")?,
            dy: self.num(2, "dy")?,
        })
    }

    fn resize(&self) -> Parsed<Step> {
        let (w, h) = (self.count(0, "the width")?, self.count(1, "the height")?);
        if !(1..=8192).contains(&w) || !(1..=8192).contains(&h) {
            return Err("resize: width and height are 1..=8192 pixels".into());
        }
        Ok(Step::Resize(w, h))
    }
}

fn parse_line(line: &str, base: &Path) -> Parsed<Step> {
    let (cmd, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
    let rest = rest.trim();
    let l = Line {
        cmd,
        rest,
        args: rest.split_whitespace().collect(),
        base,
    };
    Ok(match cmd {
        "wait" => Step::Wait(l.count(0, "the frame count")?),
        "key" => l.key()?,
        "drag" => l.drag()?,
        "scroll" => Step::Scroll(l.num(0, "the lines")?),
        "set" => {
            let (key, value) = l.knob()?;
            Step::Set { key, value }
        }
        "unset" if !rest.is_empty() => Step::Unset(rest.to_string()),
        "split" if rest == "off" => Step::Split(None),
        "split" => Step::Split(Some(l.knob()?)),
        "overlay" => match rest {
            "on" => Step::Overlay(true),
            "off" => Step::Overlay(false),
            _ => return Err("overlay: on or off".into()),
        },
        "resize" => l.resize()?,
        "screenshot" => Step::Screenshot(l.path()?),
        "stats" => Step::Stats(l.path()?),
        "copy" => match l.args.as_slice() {
            [a, b] => Step::Copy(base.join(a), base.join(b)),
            _ => return Err("copy: give two files, e.g. `copy good.toml scene.toml`".into()),
        },
        "wait_reload" => Step::WaitReload,
        "quit" => Step::Quit,
        other => {
            return Err(format!(
                "unknown command {other:?}; commands: wait, key, drag, scroll, set, unset, split, overlay, resize, screenshot, stats, copy, wait_reload, quit"
            ))
        }
    })
}

fn example(cmd: &str) -> &'static str {
    match cmd {
        "wait" => "wait 3",
        "key" => "key w 10",
        "drag" => "drag left 100 -20",
        "scroll" => "scroll 2",
        "set" => "set objects.0.tessellation.level 32",
        "split" => "split objects.0.tessellation.level 64",
        "resize" => "resize 640 360",
        "screenshot" => "screenshot shot.png",
        "stats" => "stats stats.json",
        _ => "quit",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_parses() {
        let text = "# a run\nwait 2\nkey F\nkey w 5\ndrag left 10 -4.5\nscroll -1\n\
                    set objects.0.tessellation.level 32\nsplit render.exposure 2.0\nsplit off\n\
                    overlay off\nresize 320 200\nscreenshot a.png # shot\nstats s.json\n\
                    copy x.toml y.toml\nwait_reload\nquit\n";
        let steps = parse(text, Path::new("/tmp")).unwrap();
        assert_eq!(steps.len(), 15);
        assert_eq!(
            steps[1],
            Step::Key {
                name: "f".into(),
                frames: 1
            }
        );
        assert_eq!(
            steps[3],
            Step::Drag {
                button: Button::Left,
                dx: 10.0,
                dy: -4.5
            }
        );
        assert_eq!(
            steps[5],
            Step::Set {
                key: "objects.0.tessellation.level".into(),
                value: "32".into()
            }
        );
        assert_eq!(steps[10], Step::Screenshot(PathBuf::from("/tmp/a.png")));
    }

    #[test]
    fn bad_lines_name_their_line_and_a_fix() {
        for (text, line, needle) in [
            ("wait 1\nwait x", 2, "whole number"),
            ("key z", 1, "one of f, r"),
            ("drag up 1 2", 1, "left, right or middle"),
            ("set objects.0.level", 1, "a scene key and a value"),
            ("resize 0 10", 1, "1..=8192"),
            ("jump", 1, "unknown command"),
            ("drag left inf 1", 1, "must be a number"),
        ] {
            let (l, m) = parse(text, Path::new(".")).unwrap_err();
            assert_eq!(l, line, "{text}");
            assert!(m.contains(needle), "{text}: {m}");
        }
    }
}
