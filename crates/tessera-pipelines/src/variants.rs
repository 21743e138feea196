//! The shader variant table, written once: every stage file's permutations (variant name and
//! the macros it is compiled with) and the names themselves. The root `build.rs` includes this
//! file (`#[path]`) to compile each permutation; [`crate::shader_names`] names the variant a
//! pipeline key needs through the same functions, so the two cannot drift apart. Plain `std`,
//! no `crate::` paths, so that `build.rs` can include it.

/// Macros a variant is compiled with.
pub type Macros = Vec<(&'static str, &'static str)>;

/// Shading variants (`NM`): vertex normal, tangent-space map, object-space map, wireframe.
pub const NORMAL_MAPS: [(&str, &str); 4] = [("nm0", "0"), ("nm1", "1"), ("nm2", "2"), ("wire", "3")];
/// Whether the patch stages carry a tangent (`TANGENT`).
pub const TANGENTS: [(&str, &str); 2] = [("notan", "0"), ("tan", "1")];
/// Tessellation domains and their macros.
pub const DOMAINS: [(&str, &str); 2] = [("quads", "DOMAIN_QUADS"), ("triangles", "DOMAIN_TRIANGLES")];
/// Tessellation spacings and the layout qualifier they set (`SPACING`).
pub const SPACINGS: [(&str, &str); 3] = [
    ("equal", "equal_spacing"),
    ("fractional_odd", "fractional_odd_spacing"),
    ("fractional_even", "fractional_even_spacing"),
];

fn extras(color: bool, uv1: bool) -> String {
    format!("{}{}", if color { "c" } else { "" }, if uv1 { "u" } else { "" })
}

fn x(extra: bool) -> &'static str {
    if extra {
        "x"
    } else {
        ""
    }
}

/// The static-mesh vertex stage of shading variant `nm` (a [`NORMAL_MAPS`] name).
pub fn mesh_vert(nm: &str) -> String {
    format!("mesh.{nm}.vert")
}
/// The leaf draw's vertex stage of shading variant `nm` (a subdivided grid, `shaders/cbt.vert`).
pub fn cbt_vert(nm: &str) -> String {
    format!("cbt.{nm}.vert")
}
/// The static-mesh vertex stage that also reads and hands on `COLOR_0` (`color`) and
/// `TEXCOORD_1` (`uv1`); at least one of them.
pub fn mesh_extra_vert(nm: &str, color: bool, uv1: bool) -> String {
    format!("mesh.{nm}{}.vert", extras(color, uv1))
}
/// The fragment stage of shading variant `nm`.
pub fn shade_frag(nm: &str) -> String {
    format!("shade.{nm}.frag")
}
/// The fragment stage that multiplies base colour by the vertex colour and/or reads the
/// second UV set.
pub fn shade_extra_frag(nm: &str, color: bool, uv1: bool) -> String {
    format!("shade.{nm}{}.frag", extras(color, uv1))
}
/// The fragment stage that also reads an environment (`ENVIRONMENT`: set 3), with or without
/// the extra streams.
pub fn shade_env_frag(nm: &str, color: bool, uv1: bool) -> String {
    format!("shade.{nm}{}e.frag", extras(color, uv1))
}
/// The static-mesh vertex stage that also hands on what parallax needs (the object index;
/// the world position is there in every tangent-space variant).
pub const MESH_PARALLAX_VERT: &str = "mesh.nm1p.vert";
/// The parallax fragment stage, with or without depth writing.
pub fn shade_parallax_frag(depth: bool) -> String {
    format!("shade.nm1p{}.frag", if depth { "d" } else { "" })
}
/// The patch vertex stage (`tan`: a [`TANGENTS`] name); `extra`: it also carries COLOR_0 and
/// TEXCOORD_1.
pub fn patch_vert(tan: &str, extra: bool) -> String {
    format!("patch.{tan}{}.vert", x(extra))
}
/// The control stage of a [`DOMAINS`] domain.
pub fn patch_tesc(domain: &str, tan: &str, extra: bool) -> String {
    format!("patch.{domain}.{tan}{}.tesc", x(extra))
}
/// The evaluation stage of a domain, a [`SPACINGS`] spacing and a shading variant.
pub fn patch_tese(domain: &str, spacing: &str, nm: &str, extra: bool) -> String {
    format!("patch.{domain}.{spacing}.{nm}{}.tese", x(extra))
}
/// The wireframe fragment stage.
pub const WIRE_FRAG: &str = "wire.frag";
/// The debug views' static-mesh vertex stage (`NM_DEBUG`: world frame and UV handed on).
pub const DEBUG_VERT: &str = "mesh.dbg.vert";
/// The debug views' leaf-draw vertex stage (a subdivided grid; it hands on the leaf's depth
/// as the heat map's level).
pub const CBT_DEBUG_VERT: &str = "cbt.dbg.vert";
/// The debug views' evaluation stage of a domain and spacing (it also hands on the level).
pub fn debug_tese(domain: &str, spacing: &str) -> String {
    format!("patch.{domain}.{spacing}.dbg.tese")
}
/// The debug views' fragment stage.
pub const DEBUG_FRAG: &str = "debug.frag";
/// `NM` of the debug views (`NM_DEBUG` in common.glsl).
const NM_DEBUG: &str = "4";

/// Static-mesh variants with extra vertex streams: vertex colours (glTF COLOR_0, suffix `c`),
/// the second UV set (TEXCOORD_1, `u`), or both (`cu`).
fn extra_variants(v: &mut Vec<(String, Macros)>, name: fn(&str, bool, bool) -> String) {
    for (n, nv) in &NORMAL_MAPS[..3] {
        for (color, uv1) in [(true, false), (false, true), (true, true)] {
            let on = |b: bool| if b { "1" } else { "0" };
            v.push((
                name(n, color, uv1),
                vec![("NM", *nv), ("VERTEX_COLOR", on(color)), ("UV1", on(uv1))],
            ));
        }
    }
}

/// `(variant name, macros)` for every permutation of a stage file (macros that change
/// interfaces or layout qualifiers, which specialization constants cannot).
pub fn permutations(file: &str) -> Vec<(String, Macros)> {
    match file {
        "mesh.vert" => mesh_vert_permutations(),
        "shade.frag" => shade_frag_permutations(),
        "cbt.vert" => {
            let mut v: Vec<_> = NORMAL_MAPS
                .iter()
                .map(|(n, nv)| (cbt_vert(n), vec![("NM", *nv)]))
                .collect();
            v.push((CBT_DEBUG_VERT.to_string(), vec![("NM", NM_DEBUG)]));
            v
        }
        "patch.vert" => TANGENTS
            .iter()
            .flat_map(|(t, tv)| {
                [
                    (patch_vert(t, false), vec![("TANGENT", *tv)]),
                    (patch_vert(t, true), vec![("TANGENT", *tv), ("PATCH_EXTRAS", "1")]),
                ]
            })
            .collect(),
        "patch.tesc" => patch_tesc_permutations(),
        "patch.tese" => patch_tese_permutations(),
        _ => vec![(file.to_string(), vec![])],
    }
}

fn mesh_vert_permutations() -> Vec<(String, Macros)> {
    let mut v: Vec<_> = NORMAL_MAPS
        .iter()
        .map(|(n, nv)| (mesh_vert(n), vec![("NM", *nv)]))
        .collect();
    v.push((MESH_PARALLAX_VERT.to_string(), vec![("NM", "1"), ("PARALLAX", "1")]));
    v.push((DEBUG_VERT.to_string(), vec![("NM", NM_DEBUG)]));
    extra_variants(&mut v, mesh_extra_vert);
    v
}

fn shade_frag_permutations() -> Vec<(String, Macros)> {
    let mut v: Vec<_> = NORMAL_MAPS[..3]
        .iter()
        .map(|(n, nv)| (shade_frag(n), vec![("NM", *nv)]))
        .collect();
    extra_variants(&mut v, shade_extra_frag);
    let on = |b: bool| if b { "1" } else { "0" };
    for (n, nv) in &NORMAL_MAPS[..3] {
        for (color, uv1) in [(false, false), (true, false), (false, true), (true, true)] {
            let macros = vec![
                ("NM", *nv),
                ("VERTEX_COLOR", on(color)),
                ("UV1", on(uv1)),
                ("ENVIRONMENT", "1"),
            ];
            v.push((shade_env_frag(n, color, uv1), macros));
        }
    }
    v.push((shade_parallax_frag(false), vec![("NM", "1"), ("PARALLAX", "1")]));
    v.push((
        shade_parallax_frag(true),
        vec![("NM", "1"), ("PARALLAX", "1"), ("PARALLAX_DEPTH", "1")],
    ));
    v
}

fn patch_tesc_permutations() -> Vec<(String, Macros)> {
    let mut v = Vec::new();
    for (d, dm) in DOMAINS {
        for (t, tv) in TANGENTS {
            v.push((patch_tesc(d, t, false), vec![(dm, "1"), ("TANGENT", tv)]));
            v.push((
                patch_tesc(d, t, true),
                vec![(dm, "1"), ("TANGENT", tv), ("PATCH_EXTRAS", "1")],
            ));
        }
    }
    v
}

fn patch_tese_permutations() -> Vec<(String, Macros)> {
    let mut v = Vec::new();
    for (d, dm) in DOMAINS {
        for (s, sm) in SPACINGS {
            v.push((debug_tese(d, s), vec![(dm, "1"), ("SPACING", sm), ("NM", NM_DEBUG)]));
            for (n, nv) in NORMAL_MAPS {
                v.push((patch_tese(d, s, n, false), vec![(dm, "1"), ("SPACING", sm), ("NM", nv)]));
                if n != "wire" {
                    let macros = vec![
                        (dm, "1"),
                        ("SPACING", sm),
                        ("NM", nv),
                        ("PATCH_EXTRAS", "1"),
                        ("VERTEX_COLOR", "1"),
                        ("UV1", "1"),
                    ];
                    v.push((patch_tese(d, s, n, true), macros));
                }
            }
        }
    }
    v
}
