//! `tessera examples` (the built-in scenes with what they read, written out) and
//! `tessera generate-assets` (Tessera's procedural textures and the bake figure's high mesh).

use std::path::Path;

use crate::{bake, builtin, user, Failure};

pub fn examples(out: &Path) -> Result<(), Failure> {
    let n = builtin::write_all(out)?;
    println!(
        "wrote {n} files under {}: render one with `tessera render {} -o out.png`",
        out.display(),
        out.join("scenes/paved_ground.toml").display()
    );
    Ok(())
}

pub fn generate_assets(out: &Path, models: &Path) -> Result<(), Failure> {
    for (flag, dir) in [("--out", out), ("--models", models)] {
        if !dir.is_dir() {
            return Err(user(format!("{flag} {}: folder does not exist", dir.display())));
        }
    }
    let torus = models.join("bumpy_torus.glb");
    crate::output::write_atomic(&torus, &bake::bumpy_torus_glb()?)?;
    println!("wrote {}", torus.display());
    for (name, g) in tessera::assets::all() {
        let hp = out.join(format!("{name}_height.png"));
        let ap = out.join(format!("{name}_albedo.png"));
        crate::output::write_png(&hp, &image::DynamicImage::ImageLuma16(g.height))?;
        crate::output::write_png(&ap, &image::DynamicImage::ImageRgb8(g.albedo))?;
        println!("wrote {} and {}", hp.display(), ap.display());
    }
    Ok(())
}
