//! `tessera show`: the window (crates/tessera-show), opened on a scene, a model, or the default
//! scene built into the binary.

use std::path::PathBuf;

use crate::{user, Failure};

#[derive(clap::Args)]
pub struct ShowArgs {
    /// A scene (.toml) or a glTF model (.gltf, .glb); default: the built-in paved ground.
    pub input: Option<PathBuf>,
    /// The window's size (default: the scene's [render] size).
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    /// Replay a scripted run (keys, drags, knobs, screenshots; see docs/show.md) and exit.
    #[arg(long)]
    pub script: Option<PathBuf>,
}

pub fn show(a: ShowArgs) -> Result<(), Failure> {
    for (flag, v) in [("--width", a.width), ("--height", a.height)] {
        if let Some(v) = v {
            crate::render::check_size(flag, v, "")?;
        }
    }
    let input = match a.input {
        Some(p) => p,
        None => default_scene()?,
    };
    let ext = input.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let source = match ext.as_deref() {
        Some("gltf" | "glb") => tessera_show::Source::Model(input),
        Some("toml") => tessera_show::Source::Scene(input),
        _ => {
            return Err(user(format!(
                "{}: tessera show opens a scene (.toml) or a glTF model (.gltf, .glb)",
                input.display()
            )))
        }
    };
    let desc = tessera_show::ShowDesc {
        source,
        width: a.width,
        height: a.height,
        script: a.script,
        context: tessera_vk::ContextDesc::from_env(),
    };
    let outcome = tessera_show::run(desc).map_err(map_error)?;
    if !outcome.validation_messages.is_empty() {
        return Err(Failure {
            user: false,
            err: anyhow::anyhow!(
                "{} validation message(s) during the run (listed above as `vulkan:` lines)",
                outcome.validation_messages.len()
            ),
        });
    }
    log::info!("{} frames", outcome.frames);
    Ok(())
}

/// The built-in paved ground, written out once (from the binary, so an installed `tessera
/// show` opens it) under the user's cache folder, where it stays: editing it reloads the
/// window, and a screenshot's TOML can name its textures after the window has closed.
fn default_scene() -> Result<PathBuf, Failure> {
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir);
    let dir = cache.join(format!("tessera/examples-{}", env!("CARGO_PKG_VERSION")));
    let scene = dir.join("scenes/paved_ground.toml");
    if !scene.is_file() {
        crate::builtin::write_all(&dir)?;
        eprintln!(
            "tessera show: the default scene is {} (edit it: the window reloads)",
            scene.display()
        );
    }
    Ok(scene)
}

fn map_error(e: tessera_show::Error) -> Failure {
    match e {
        tessera_show::Error::Tessera(t) => Failure::from(t),
        other => Failure {
            user: other.is_user_error(),
            err: other.into(),
        },
    }
}
