//! A private X server for the window tests and the window benchmark: `Xvfb` on a free display
//! (it picks one and says which through `-displayfd`), killed on drop. Absent Xvfb skips with a
//! notice, or fails where `TESSERA_REQUIRE_SHARED=1` (`.ci/run`) says the machine must have it.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

pub struct Xvfb {
    child: Child,
    /// `:N`, for `DISPLAY`.
    pub display: String,
}

impl Xvfb {
    /// Starts a server with a 1920×1200 screen; `None` (with a notice) where Xvfb is missing
    /// and not required.
    pub fn start() -> Option<Xvfb> {
        let spawned = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1920x1200x24",
                "-nolisten",
                "tcp",
                "-noreset",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn();
        let mut child = match spawned {
            Ok(c) => c,
            Err(e) => {
                let required = std::env::var("TESSERA_REQUIRE_SHARED").is_ok_and(|v| v == "1");
                assert!(
                    !required,
                    "Xvfb is required here but cannot start ({e}); run `sh scripts/setup.sh`"
                );
                eprintln!("skipping: Xvfb is absent ({e}); `sh scripts/setup.sh` installs it");
                return None;
            }
        };
        let mut line = String::new();
        let out = child.stdout.take().expect("piped");
        BufReader::new(out)
            .read_line(&mut line)
            .expect("Xvfb names its display");
        let n: u32 = line
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("Xvfb printed {line:?}, not a display number"));
        Some(Xvfb {
            child,
            display: format!(":{n}"),
        })
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
