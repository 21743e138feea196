//! Hostile glTF files, generated: node graphs that share children, cycle, nest deep or fan out
//! wide, instance and triangle bombs, and a decompression bomb. Each family is swept over sizes
//! (2 to 200,000 nodes, odd and even); `tessera view` must finish quickly with exit 2 and a
//! one-line message that names the problem, or render within the work budget.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use crate::common::gltf_build::{bytes, gltf, F32, U16};

/// What a case must end in.
enum Expect {
    /// Exit 2 with one `error:` line containing this.
    Refused(&'static str),
    /// Exit 0 and an image.
    Renders,
}

/// One triangle's buffer views (positions, UVs) and accessors 0 and 1, then `extra_views` and
/// `extra_accessors` (from view 2 and accessor 2 on), `rest` (meshes and more), nodes and roots.
fn triangle_file(
    nodes: &str,
    roots: &str,
    extra_views: &[(Vec<u8>, Option<usize>)],
    extra_accessors: &str,
    rest: &str,
) -> String {
    let pos = bytes(&[0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], F32);
    let uv = bytes(&[0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0], F32);
    let mut views = vec![(pos, None), (uv, None)];
    views.extend(extra_views.iter().cloned());
    gltf(
        &views,
        &format!(
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},{{"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"}}{extra_accessors}],{rest},"nodes":[{nodes}],"scenes":[{{"nodes":[{roots}]}}],"scene":0"#
        ),
    )
}

/// The default mesh: the triangle, no material.
const MESH: &str = r#""meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1}}]}]"#;

fn join(v: impl Iterator<Item = String>) -> String {
    v.collect::<Vec<_>>().join(",")
}

/// A chain of `depth` nodes, each listing the next `copies` times; the last holds the mesh.
fn shared_chain(depth: usize, copies: usize) -> String {
    let nodes = join((0..depth).map(|i| match i + 1 < depth {
        true => format!(
            r#"{{"children":[{}]}}"#,
            join(std::iter::repeat_n((i + 1).to_string(), copies))
        ),
        false => r#"{"mesh":0}"#.into(),
    }));
    triangle_file(&nodes, "0", &[], "", MESH)
}

/// Levels of two nodes, both listing both nodes of the next level (a lattice: 2^depth paths).
fn lattice(depth: usize) -> String {
    let nodes = join((0..2 * depth).map(|i| {
        let next = 2 * (i / 2 + 1);
        match next < 2 * depth {
            true => format!(r#"{{"children":[{next},{}]}}"#, next + 1),
            false => r#"{"mesh":0}"#.into(),
        }
    }));
    triangle_file(&nodes, "0,1", &[], "", MESH)
}

/// A root pointing into a cycle of `len` nodes.
fn cycle(len: usize) -> String {
    let nodes = join((0..len).map(|i| format!(r#"{{"mesh":0,"children":[{}]}}"#, (i + 1) % len)));
    triangle_file(&nodes, "0", &[], "", MESH)
}

/// A chain of `depth` nested nodes, each translated a little, the triangle at the bottom.
fn deep(depth: usize) -> String {
    let nodes = join((0..depth).map(|i| match i + 1 < depth {
        true => format!(r#"{{"children":[{}],"translation":[0,0,-0.000001]}}"#, i + 1),
        false => r#"{"mesh":0}"#.into(),
    }));
    triangle_file(&nodes, "0", &[], "", MESH)
}

/// One root with `n` children, each placing the triangle.
fn fan(n: usize) -> String {
    let kids = join((1..=n).map(|i| i.to_string()));
    let nodes = format!(
        r#"{{"children":[{kids}]}},{}"#,
        join((0..n).map(|i| format!(r#"{{"mesh":0,"translation":[{},0,0]}}"#, i as f32 * 1.2)))
    );
    triangle_file(&nodes, "0", &[], "", MESH)
}

/// `nodes` nodes, each drawing `per_node` instances of the triangle (one shared accessor).
fn instance_bomb(nodes: usize, per_node: usize) -> String {
    let t: Vec<f32> = (0..per_node)
        .flat_map(|i| [(i % 100) as f32 * 1.5, (i / 100) as f32 * 1.5, 0.0])
        .collect();
    let inst = r#""extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":2}}}"#;
    let node_list = join((0..nodes).map(|k| format!(r#"{{"mesh":0,"translation":[0,0,{}],{inst}}}"#, -(k as f32))));
    let roots = join((0..nodes).map(|i| i.to_string()));
    let acc = format!(r#",{{"bufferView":2,"componentType":5126,"count":{per_node},"type":"VEC3"}}"#);
    let rest = format!(r#""extensionsUsed":["EXT_mesh_gpu_instancing"],{MESH}"#);
    triangle_file(&node_list, &roots, &[(bytes(&t, F32), None)], &acc, &rest)
}

/// `nodes` nodes sharing one mesh of `triangles` triangles (indices over the three vertices).
fn triangle_bomb(nodes: usize, triangles: usize) -> String {
    let idx: Vec<u16> = (0..triangles).flat_map(|_| [0u16, 1, 2]).collect();
    let acc = format!(
        r#",{{"bufferView":2,"componentType":5123,"count":{},"type":"SCALAR"}}"#,
        3 * triangles
    );
    let rest = r#""meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1},"indices":2}]}]"#;
    let node_list = join((0..nodes).map(|_| r#"{"mesh":0}"#.to_string()));
    let roots = join((0..nodes).map(|i| i.to_string()));
    triangle_file(&node_list, &roots, &[(bytes(&idx, U16), None)], &acc, rest)
}

/// The triangle with a base-colour texture embedded as a data URI: `png`'s bytes.
fn embedded_texture(png: &[u8]) -> String {
    use base64::Engine as _;
    let b64 = base64::engine::general_purpose::STANDARD.encode(png);
    let rest = format!(
        r#""images":[{{"uri":"data:image/png;base64,{b64}"}}],"textures":[{{"source":0}}],"materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}},"material":0}}]}}]"#
    );
    triangle_file(r#"{"mesh":0}"#, "0", &[], "", &rest)
}

/// Runs `tessera view` on `text` and checks the outcome and the time it took.
fn check(dir: &Path, name: &str, text: &str, expect: &Expect, within: Duration) -> Result<Duration, String> {
    let model = dir.join(format!("{name}.gltf"));
    std::fs::write(&model, text).unwrap();
    let out = dir.join(format!("{name}.png"));
    let start = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args([
            "view",
            model.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "72",
        ])
        .env("TESSERA_VALIDATION", "1")
        .env("TESSERA_PIPELINE_CACHE", "off")
        .output()
        .unwrap();
    let took = start.elapsed();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    let fail = |why: String| {
        Err(format!(
            "{name}: {why} (exit {:?}, {took:?}): {stderr}",
            o.status.code()
        ))
    };
    match expect {
        Expect::Refused(msg) if o.status.code() != Some(2) => return fail(format!("expected exit 2 with {msg:?}")),
        Expect::Refused(msg) if errors.len() != 1 || !errors[0].contains(msg) => {
            return fail(format!("expected one error line with {msg:?}"))
        }
        Expect::Refused(_) if out.exists() => return fail("wrote an output".into()),
        Expect::Renders if !o.status.success() || !out.is_file() => return fail("expected a render".into()),
        _ => {}
    }
    if took > within {
        return fail(format!("took longer than {within:?}"));
    }
    Ok(took)
}

#[test]
fn hostile_graphs_and_bombs_are_refused_quickly_or_render_within_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    // Debug build, lavapipe, the suite running beside it: a refusal reads a header or walks a
    // node list once (measured 0.00-0.04 s each), so 3 s is slack, not tuning.
    let quick = Duration::from_secs(3);
    let render = Duration::from_secs(60);
    let bomb = std::fs::read(crate::common::repo().join("tests/bad_inputs/bomb_16384.png")).unwrap();
    let mut cases: Vec<(String, String, Expect, Duration)> = Vec::new();
    for depth in [2, 3, 17, 40, 64] {
        for copies in [2, 3] {
            let e = Expect::Refused("lists node 1 twice among its children");
            cases.push((
                format!("shared_{depth}x{copies}"),
                shared_chain(depth, copies),
                e,
                quick,
            ));
        }
        let e = Expect::Refused("is a child of both node");
        cases.push((format!("lattice_{depth}"), lattice(depth), e, quick));
    }
    cases.push((
        "cycle_1".into(),
        cycle(1),
        Expect::Refused("node 0 lists itself as its child"),
        quick,
    ));
    for len in [2, 3, 17, 1000] {
        let e = Expect::Refused("is its own ancestor (a cycle of children)");
        cases.push((format!("cycle_{len}"), cycle(len), e, quick));
    }
    for depth in [1, 10, 1001, 200_000] {
        cases.push((format!("deep_{depth}"), deep(depth), Expect::Renders, render));
    }
    for n in [1, 10, 999, 20_000] {
        cases.push((format!("fan_{n}"), fan(n), Expect::Renders, render));
    }
    cases.push((
        "instances_4x1000".into(),
        instance_bomb(4, 1000),
        Expect::Renders,
        render,
    ));
    let e =
        Expect::Refused("instance count (nodes × EXT_mesh_gpu_instancing) is 1280000, over the budget of 1048576; if the file is trusted, raise it with `--limit max_instances=N`");
    cases.push(("instances_64x20000".into(), instance_bomb(64, 20_000), e, quick));
    let e = Expect::Refused("the triangle count after instancing is 20000000, over the budget of 16777216");
    cases.push(("triangles_2000x10000".into(), triangle_bomb(2000, 10_000), e, quick));
    cases.push((
        "triangles_3x10000".into(),
        triangle_bomb(3, 10_000),
        Expect::Renders,
        render,
    ));
    let e = Expect::Refused("(16384x16384): its texel count is 268435456, over the budget of 67108864");
    cases.push(("embedded_bomb".into(), embedded_texture(&bomb), e, quick));
    let mut failures = Vec::new();
    for (name, text, expect, within) in &cases {
        match check(dir.path(), name, text, expect, *within) {
            Ok(t) => eprintln!("{name}: {} bytes, {t:.2?}", text.len()),
            Err(e) => failures.push(e),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
