//! What a newcomer trips over says so: keys that do nothing are errors, a grey image given as a
//! normal map is refused, and scenes without lights, with clamped levels or with a wall that
//! faces away from the camera warn once, in the log and in `--stats`.

use crate::common;

use common::{parse, Gpu};
use tessera::RenderOptions;

fn scene_error(text: &str) -> tessera::scene::SceneError {
    tessera::scene::Scene::parse(&common::repo().join("assets/scenes/x.toml"), text).unwrap_err()
}

const HEAD: &str = "[camera]\nposition = [0, 1, 3]\ntarget = [0, 0, 0]\n[[lights]]\nposition = [0, 2, 2]\n";

#[test]
fn keys_that_would_do_nothing_are_errors() {
    for (object, key, needle) in [
        (
            "mesh = \"sphere\"\nsize = [2.0, 2.0]",
            "objects[0].size",
            "takes radius, segments, rings",
        ),
        (
            "mesh = \"quad\"\ncells = [4, 4]",
            "objects[0].cells",
            "takes size, uv_repeat",
        ),
        ("mesh = \"cube\"\nradius = 2.0", "objects[0].radius", "takes size"),
        (
            "mesh = \"torus\"\nlength = 2.0",
            "objects[0].length",
            "mesh = \"torus\"",
        ),
    ] {
        let e = scene_error(&format!(
            "{HEAD}[materials.m]\n[[objects]]\n{object}\nmaterial = \"m\"\n"
        ));
        assert_eq!(e.key, key, "{e}");
        assert!(
            e.to_string().contains(needle) && e.to_string().contains("remove it"),
            "{e}"
        );
    }
    for key in [
        "normal_kernel = \"sobel\"",
        "normal_strength = 3.0",
        "normal_map_size = 128",
    ] {
        let e = scene_error(&format!(
            "{HEAD}[materials.m]\nnormal_map = \"../textures/paving_albedo.png\"\n{key}\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\n"
        ));
        assert!(e.key.starts_with("materials.m.normal_"), "{e}");
        assert!(e.to_string().contains("read from a file"), "{e}");
    }
}

#[test]
fn a_grey_image_given_as_a_normal_map_is_refused() {
    let mut gpu = Gpu::new();
    let s = parse(&format!(
        "{HEAD}[materials.m]\nnormal_map = \"../textures/paving_height.png\"\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\n"
    ));
    let e = gpu
        .renderer
        .render(&s, &RenderOptions::default())
        .err()
        .expect("must refuse")
        .to_string();
    assert!(
        e.contains("materials.m.normal_map") && e.contains("looks like a height map") && e.contains("derive"),
        "{e}"
    );
    gpu.finish();
}

#[test]
fn quiet_mistakes_warn_once() {
    let mut gpu = Gpu::new();
    // No lights.
    let dark = parse("[camera]\nposition = [0, 1, 3]\ntarget = [0, 0, 0]\n[materials.m]\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\n");
    let f = gpu.render(&dark, &RenderOptions::default());
    assert_eq!(f.stats.prepared.warnings.len(), 1, "{:?}", f.stats.prepared.warnings);
    assert!(
        f.stats.prepared.warnings[0].contains("no [[lights]]"),
        "{:?}",
        f.stats.prepared.warnings
    );
    // No lights, but an environment lights every shaded part: no warning. A Phong part does not
    // read the environment, so the same scene with it warns, naming the object.
    let sky = |shading: &str| {
        parse(&format!(
            "[render]\nenvironment = \"procedural\"\n[camera]\nposition = [0, 1, 3]\ntarget = [0, 0, 0]\n\
             [materials.m]\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\nshading = \"{shading}\"\n"
        ))
    };
    let lit = gpu.render(&sky("pbr"), &RenderOptions::default());
    assert!(
        lit.stats.prepared.warnings.is_empty(),
        "{:?}",
        lit.stats.prepared.warnings
    );
    let phong = gpu.render(&sky("phong"), &RenderOptions::default());
    assert!(
        phong.stats.prepared.warnings.len() == 1
            && phong.stats.prepared.warnings[0].contains("objects[0] does not read the environment"),
        "{:?}",
        phong.stats.prepared.warnings
    );
    // A wall turned the wrong way: the quad lies in XZ facing +Y; rotated −90° about X it faces
    // −Z, away from a camera on +Z, and back-face culling leaves nothing (+90° faces the camera).
    let wall = |rx: f32, double: bool| {
        parse(&format!(
            "{HEAD}[materials.m]\ndouble_sided = {double}\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\nrotation_deg = [{rx}, 0, 0]\n"
        ))
    };
    let away = gpu.render(&wall(-90.0, false), &RenderOptions::default());
    assert_eq!(
        away.stats.pipeline_statistics.unwrap().fragment_shader_invocations,
        0,
        "nothing is drawn"
    );
    let w = away.stats.prepared.warnings.join("\n");
    assert!(
        w.contains("objects[0] drew nothing: it faces away from the camera") && w.contains("double_sided"),
        "{w}"
    );
    for (rx, double) in [(90.0, false), (-90.0, true)] {
        let ok = gpu.render(&wall(rx, double), &RenderOptions::default());
        assert!(ok.stats.pipeline_statistics.unwrap().fragment_shader_invocations > 0);
        assert!(
            ok.stats.prepared.warnings.is_empty(),
            "rx {rx}, double_sided {double}: {:?}",
            ok.stats.prepared.warnings
        );
    }
    // Level 0 on every edge: one warning for the object, not six.
    let zero = parse(&format!(
        "{HEAD}[materials.m]\n[[objects]]\nmesh = \"grid\"\nmaterial = \"m\"\ntessellation = {{ level = 0 }}\n"
    ));
    let f = gpu.render(&zero, &RenderOptions::default());
    assert_eq!(f.stats.prepared.warnings.len(), 1, "{:?}", f.stats.prepared.warnings);
    assert!(
        f.stats.prepared.warnings[0].contains("are below 1 and raised to 1"),
        "{:?}",
        f.stats.prepared.warnings
    );
    gpu.finish();
}
