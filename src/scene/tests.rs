//! Parsing and validating scenes: defaults, keys, limits and the messages bad input gets.

use super::*;

fn parse(src: &str) -> Result<Scene, SceneError> {
    Scene::parse(Path::new("/nonexistent/scene.toml"), src)
}

const MIN: &str = "[camera]\nposition = [0, 1, 3]\ntarget = [0, 0, 0]\n[materials.m]\n[[objects]]\nmesh = \"grid\"\nmaterial = \"m\"\n";

#[test]
fn serde_messages_lose_internal_type_names() {
    assert_eq!(
        map_serde_message("invalid type: integer `3`, expected struct FileTessellation"),
        "invalid type: integer `3`, expected a table"
    );
    assert_eq!(
        map_serde_message("data did not match any variant of untagged enum FileStrength"),
        "the value has none of the accepted forms"
    );
}

#[test]
fn minimal_scene_parses() {
    let s = parse(MIN).unwrap();
    assert_eq!(s.objects.len(), 1);
    assert_eq!((s.width, s.height), (960, 540));
    assert!(s.objects[0].tessellation.is_none());
}

#[test]
fn errors_name_line_and_key() {
    let e = parse(&MIN.replace("[materials.m]", "[materials.m]\nshininess = \"shiny\"")).unwrap_err();
    assert_eq!(e.line, Some(5), "{e}");
    assert!(e.key.contains("materials.m.shininess"), "{e}");
    let e = parse(&MIN.replace("[materials.m]", "[materials.m]\nshinyness = 3")).unwrap_err();
    assert!(e.to_string().contains("shinyness"), "{e}");
    assert_eq!(e.line, Some(5), "{e}");
    let e = parse(&MIN.replace("material = \"m\"", "material = \"nope\"")).unwrap_err();
    assert_eq!(e.key, "objects[0].material");
    assert_eq!(e.line, Some(7), "{e}");
    assert!(e.to_string().contains("no material named \"nope\""));
    let e = parse("[camera\nposition = 1").unwrap_err();
    assert_eq!(e.line, Some(1), "{e}");
    let e = parse(&MIN.replace("[materials.m]", "[materials.m]\nalbedo = \"missing.png\"")).unwrap_err();
    assert!(
        e.to_string().contains("missing.png") && e.to_string().contains("does not exist"),
        "{e}"
    );
    let e = parse(&MIN.replace("position = [0, 1, 3]", "position = [0, 0, 0]")).unwrap_err();
    assert_eq!(e.key, "camera.target");
}

#[test]
fn tessellation_levels_are_checked() {
    let with = |t: &str| parse(&format!("{MIN}tessellation = {t}\n"));
    let s = with("{ level = 19 }").unwrap();
    let t = s.objects[0].tessellation.as_ref().unwrap();
    assert_eq!(
        (t.outer.clone(), t.inner.clone(), t.mode),
        (vec![19.0; 4], vec![19.0; 2], LevelMode::Fixed)
    );
    let e = with("{ outer = [1, nan, 1, 1], inner = [1, 1] }").unwrap_err();
    assert_eq!(e.key, "objects[0].tessellation.outer[1]", "{e}");
    assert!(with("{ outer = [1, 1, 1], inner = [1, 1] }")
        .unwrap_err()
        .to_string()
        .contains("4 outer levels"));
    assert!(with("{ target_px = 0 }").is_err());
    assert_eq!(
        with("{ target_px = 4 }").unwrap().objects[0]
            .tessellation
            .as_ref()
            .unwrap()
            .mode,
        LevelMode::Adaptive
    );
    // Zero and negative levels pass parsing; the renderer raises them to 1 with a warning.
    assert!(with("{ outer = [0, -3, 1, 1], inner = [0.5, 100] }").is_ok());
}

#[test]
fn subdivision_is_checked_and_replaces_tessellation() {
    let with = |t: &str| parse(&format!("{MIN}subdivision = {t}\n"));
    let s = with("{ mode = \"cbt\" }").unwrap();
    let o = &s.objects[0];
    assert_eq!(
        o.subdivision,
        Some(SubdivisionSpec {
            target_px: SubdivisionSpec::DEFAULT_TARGET_PX,
            max_depth: SubdivisionSpec::DEFAULT_MAX_DEPTH
        })
    );
    assert!(o.tessellation.is_none());
    let s = with("{ target_px = 2.5, max_depth = 12 }").unwrap();
    assert_eq!(s.objects[0].subdivision.unwrap().max_depth, 12);
    for (table, key, says) in [
        ("{ mode = \"leb\" }", "objects[0].subdivision.mode", "cbt"),
        ("{ target_px = 0 }", "objects[0].subdivision.target_px", "0.5..=1024"),
        ("{ target_px = nan }", "objects[0].subdivision.target_px", "0.5..=1024"),
        ("{ max_depth = 5 }", "objects[0].subdivision.max_depth", "6..=28"),
        ("{ max_depth = 29 }", "objects[0].subdivision.max_depth", "6..=28"),
    ] {
        let e = with(table).unwrap_err();
        assert_eq!(e.key, key, "{table}: {e}");
        assert!(e.to_string().contains(says), "{table}: {e}");
    }
    let both = parse(&format!("{MIN}subdivision = {{}}\ntessellation = {{ level = 4 }}\n")).unwrap_err();
    assert_eq!(both.key, "objects[0].subdivision", "{both}");
    assert!(both.to_string().contains("not both"), "{both}");
    let sphere = parse(&format!(
        "{}subdivision = {{}}\n",
        MIN.replace("\"grid\"", "\"sphere\"")
    ))
    .unwrap_err();
    assert!(sphere.to_string().contains("refines a grid"), "{sphere}");
    // The leaves draw as wireframes and in the debug views too.
    let wire = parse(&format!("{MIN}subdivision = {{}}\nwireframe = \"overlay\"\n")).unwrap();
    assert_eq!(wire.objects[0].wireframe, Wireframe::Overlay);
    let debug = parse(&format!(
        "[render]\ndebug_view = \"world_normal\"\n{MIN}subdivision = {{}}\n"
    ))
    .unwrap();
    assert!(debug.debug_view.is_some() && debug.objects[0].subdivision.is_some());
    let typo = with("{ target = 3 }").unwrap_err();
    assert!(typo.to_string().contains("target"), "{typo}");
}
