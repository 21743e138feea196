//! glTF import, one primitive: its attributes checked against their buffers and read (any
//! component type), morph targets and skin applied at rest, strips and fans turned into lists,
//! and flat normals where the file gives none.

use glam::{Vec2, Vec3, Vec4};

use super::accessor::{self, read_attr};
use super::deform::{self, Attrs, Deform};
use super::document::Source;
use super::material::Material;
use super::walk::{uv_sets, Warnings};
use super::MAX_COORDINATE;
use crate::error::Result;
use crate::{Mesh, Submesh, Topology};

/// The vertex attributes of a primitive, as read.
struct Attributes {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Vec<Vec2>,
    uvs1: Vec<Vec2>,
    tangents: Option<Vec<Vec4>>,
    colors: Vec<Vec4>,
}

fn vec3s(v: Vec<f32>) -> Vec<Vec3> {
    v.chunks_exact(3).map(Vec3::from_slice).collect()
}

/// The triangles a primitive declares, from its accessors' counts (0 for points and lines):
/// what the work budget counts before anything is read.
pub(crate) fn declared_triangles(prim: &gltf::Primitive<'_>) -> u64 {
    use gltf::mesh::Mode;
    let n = match prim.indices() {
        Some(i) => i.count(),
        None => prim.get(&gltf::Semantic::Positions).map(|a| a.count()).unwrap_or(0),
    } as u64;
    match prim.mode() {
        Mode::Triangles => n / 3,
        Mode::TriangleStrip | Mode::TriangleFan => n.saturating_sub(2),
        _ => 0,
    }
}

/// What one primitive reads as.
pub(crate) enum Read {
    /// A triangle mesh with one submesh, and whether it supplied its own tangents.
    Triangles(Mesh, bool),
    /// Points or line segments ([`Topology::Points`], [`Topology::Lines`]) with one submesh.
    Strokes(Mesh),
}

/// Reads a primitive into a mesh of its own with one submesh.
pub(crate) fn read_primitive(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    materials: &[Material],
    deform: &Deform,
    warn: &mut Warnings,
) -> Result<Read> {
    use gltf::mesh::Mode;
    let mode = prim.mode();
    if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
        return read_strokes(ctx, where_, prim, deform, warn).map(Read::Strokes);
    }
    let material = prim.material().index();
    let sets = uv_sets(ctx, where_, material.and_then(|i| materials.get(i)))?;
    let pos_acc = check_accessors(ctx, where_, prim, sets)?;
    let mut a = read_attributes(ctx, where_, prim, &pos_acc, sets)?;
    apply_deform(ctx, where_, prim, deform, &mut a)?;
    let indices = read_indices(ctx, where_, prim, a.positions.len(), mode)?;
    let (mesh, supplied) = assemble(a, indices, material);
    Ok(Read::Triangles(mesh, supplied))
}

/// A points or lines primitive: POSITION and COLOR_0 (textures, normals and morph targets mean
/// nothing to what the spec leaves unlit), strips and loops as segment lists, the loop closed.
fn read_strokes(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    deform: &Deform,
    warn: &mut Warnings,
) -> Result<Mesh> {
    use gltf::mesh::Mode;
    let pos_acc = check_accessors(ctx, where_, prim, [false, false])?;
    let mut a = read_attributes(ctx, where_, prim, &pos_acc, [false, false])?;
    if deform.joints.is_some() || prim.morph_targets().len() > 0 {
        warn.add(
            "points and lines are drawn at their base positions (skins and morph targets are not applied to them)"
                .into(),
        );
    }
    let n = a.positions.len();
    let mode = prim.mode();
    let list = read_raw_indices(ctx, where_, prim, n)?;
    let (indices, topology) = match mode {
        Mode::Points => (list, Topology::Points),
        Mode::Lines => (list.chunks_exact(2).flatten().copied().collect(), Topology::Lines),
        Mode::LineStrip => (list.windows(2).flatten().copied().collect(), Topology::Lines),
        _ => {
            // LINE_LOOP: the strip, then the last vertex back to the first.
            let mut v: Vec<u32> = list.windows(2).flatten().copied().collect();
            if list.len() > 1 {
                v.extend([list[list.len() - 1], list[0]]);
            }
            (v, Topology::Lines)
        }
    };
    let uvs = if a.uvs.len() == n {
        std::mem::take(&mut a.uvs)
    } else {
        vec![Vec2::ZERO; n]
    };
    let count = indices.len() as u32;
    Ok(Mesh {
        positions: a.positions,
        normals: vec![Vec3::Z; n],
        uvs,
        uvs1: Vec::new(),
        tangents: Vec::new(),
        colors: a.colors,
        indices,
        topology,
        submeshes: vec![Submesh {
            first_index: 0,
            index_count: count,
            material: prim.material().index(),
        }],
    })
}

/// Checks every accessor the primitive reads against its buffers and POSITION's count;
/// returns POSITION's.
fn check_accessors<'a>(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'a>,
    sets: [bool; 2],
) -> Result<gltf::Accessor<'a>> {
    let pos_acc = prim
        .get(&gltf::Semantic::Positions)
        .ok_or_else(|| ctx.prim_err(where_, "has no POSITION attribute; every primitive needs one"))?;
    ctx.check_accessor(where_, "POSITION", &pos_acc)?;
    let attrs = [
        (gltf::Semantic::Normals, "NORMAL"),
        (gltf::Semantic::Tangents, "TANGENT"),
        (gltf::Semantic::TexCoords(0), "TEXCOORD_0"),
        (gltf::Semantic::TexCoords(1), "TEXCOORD_1"),
        (gltf::Semantic::Colors(0), "COLOR_0"),
    ];
    for (sem, name) in &attrs {
        if let Some(a) = prim.get(sem) {
            ctx.check_accessor(where_, name, &a)?;
            if a.count() != pos_acc.count() {
                return Err(ctx.prim_err(
                    where_,
                    format!("{name} has {} entries but POSITION has {}", a.count(), pos_acc.count()),
                ));
            }
        }
    }
    if sets[1] && prim.get(&gltf::Semantic::TexCoords(1)).is_none() {
        return Err(ctx.prim_err(
            where_,
            "its material's textures read TEXCOORD_1, which the primitive does not have; give it the attribute or set texCoord to 0",
        ));
    }
    if let Some(a) = prim.indices() {
        ctx.check_accessor(where_, "indices", &a)?;
    }
    Ok(pos_acc)
}

/// Reads POSITION (finite and within [`MAX_COORDINATE`]), NORMAL, the UV sets the material
/// reads, TANGENT and COLOR_0.
fn read_attributes(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    pos_acc: &gltf::Accessor<'_>,
    sets: [bool; 2],
) -> Result<Attributes> {
    let positions = vec3s(read_attr(ctx, where_, "POSITION", pos_acc, &[3])?);
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(ctx.prim_err(
            where_,
            format!("POSITION {i} is {:?}, not finite", positions[i].to_array()),
        ));
    }
    if let Some(i) = positions.iter().position(|p| p.abs().max_element() > MAX_COORDINATE) {
        return Err(ctx.prim_err(
            where_,
            format!(
                "POSITION {i} is {:?}, beyond ±{MAX_COORDINATE:e} m: not a model in metres; rescale it",
                positions[i].to_array()
            ),
        ));
    }
    let n = positions.len();
    let get = |sem: gltf::Semantic, name: &str, comps: &[usize]| -> Result<Option<Vec<f32>>> {
        prim.get(&sem)
            .map(|a| read_attr(ctx, where_, name, &a, comps))
            .transpose()
    };
    // Quantized normals need renormalising (KHR_mesh_quantization); float ones stay as given.
    let quantized_normals = prim
        .get(&gltf::Semantic::Normals)
        .is_some_and(|a| a.data_type() != gltf::accessor::DataType::F32);
    let normals: Option<Vec<Vec3>> = get(gltf::Semantic::Normals, "NORMAL", &[3])?.map(|v| {
        let n = vec3s(v);
        if quantized_normals {
            n.into_iter().map(|n| n.normalize_or(n)).collect()
        } else {
            n
        }
    });
    let uvs: Vec<Vec2> = get(gltf::Semantic::TexCoords(0), "TEXCOORD_0", &[2])?
        .map(|v| v.chunks_exact(2).map(Vec2::from_slice).collect())
        .unwrap_or_else(|| vec![Vec2::ZERO; n]);
    // TEXCOORD_1 only where a texture reads it (its presence was checked above).
    let uvs1: Vec<Vec2> = match sets[1] {
        true => get(gltf::Semantic::TexCoords(1), "TEXCOORD_1", &[2])?
            .map(|v| v.chunks_exact(2).map(Vec2::from_slice).collect())
            .unwrap_or_default(),
        false => Vec::new(),
    };
    let tangents: Option<Vec<Vec4>> =
        get(gltf::Semantic::Tangents, "TANGENT", &[4])?.map(|v| v.chunks_exact(4).map(Vec4::from_slice).collect());
    let colors: Vec<Vec4> = match prim.get(&gltf::Semantic::Colors(0)) {
        None => Vec::new(),
        Some(a) => {
            let c = accessor::components(a.dimensions());
            read_attr(ctx, where_, "COLOR_0", &a, &[3, 4])?
                .chunks_exact(c)
                .map(|v| {
                    if c == 3 {
                        Vec3::from_slice(v).extend(1.0)
                    } else {
                        Vec4::from_slice(v)
                    }
                })
                .collect()
        }
    };
    Ok(Attributes {
        positions,
        normals,
        uvs,
        uvs1,
        tangents,
        colors,
    })
}

/// Morph targets at their default weights, then the skin at rest (see `deform`).
fn apply_deform(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    deform: &Deform,
    a: &mut Attributes,
) -> Result<()> {
    let mut attrs = Attrs {
        positions: &mut a.positions,
        normals: a.normals.as_mut(),
        tangents: a.tangents.as_mut(),
    };
    deform::morph(ctx, where_, prim, &deform.weights, &mut attrs)?;
    if let Some(j) = &deform.joints {
        deform::skin(ctx, where_, prim, j, &mut attrs)?;
    }
    let positions = &a.positions;
    if let Some(i) = positions
        .iter()
        .position(|p| !p.is_finite() || p.abs().max_element() > MAX_COORDINATE)
    {
        return Err(ctx.prim_err(
            where_,
            format!(
                "POSITION {i} is {:?} after its morph targets and skin: not finite or beyond ±{MAX_COORDINATE:e} m",
                positions[i].to_array()
            ),
        ));
    }
    Ok(())
}

/// The primitive's indices as the file gives them (0..n without an accessor), each checked
/// against its type and the vertex count.
fn read_raw_indices(ctx: &Source<'_>, where_: &str, prim: &gltf::Primitive<'_>, n: usize) -> Result<Vec<u32>> {
    // The gltf crate reaches `unreachable!()` for indices of another component type.
    if let Some(a) = prim.indices() {
        use gltf::accessor::{DataType, Dimensions};
        if !matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
            || a.dimensions() != Dimensions::Scalar
        {
            return Err(ctx.prim_err(
                where_,
                format!(
                    "indices accessor {} is {:?} {:?}; glTF indices are scalar unsigned bytes, shorts or ints",
                    a.index(),
                    a.dimensions(),
                    a.data_type()
                ),
            ));
        }
    }
    let reader = prim.reader(|b| ctx.buffers.get(b.index()).map(|d| &d[..]));
    let raw: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some((k, &v)) = raw.iter().enumerate().find(|(_, &v)| v as usize >= n) {
        return Err(ctx.prim_err(where_, format!("index {k} is {v}, out of range for {n} vertices")));
    }
    Ok(raw)
}

/// The primitive's triangles as a list (strips and fans converted), each index in range.
fn read_indices(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    n: usize,
    mode: gltf::mesh::Mode,
) -> Result<Vec<u32>> {
    use gltf::mesh::Mode;
    let raw = read_raw_indices(ctx, where_, prim, n)?;
    Ok(match mode {
        Mode::Triangles => raw.chunks_exact(3).flatten().copied().collect(),
        Mode::TriangleStrip => (2..raw.len())
            .flat_map(|i| {
                if i % 2 == 0 {
                    [raw[i - 2], raw[i - 1], raw[i]]
                } else {
                    [raw[i - 1], raw[i - 2], raw[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..raw.len()).flat_map(|i| [raw[0], raw[i - 1], raw[i]]).collect(),
        _ => unreachable!("filtered above"),
    })
}

/// The primitive's mesh, and whether it supplied its own tangents.
fn assemble(a: Attributes, indices: Vec<u32>, material: Option<usize>) -> (Mesh, bool) {
    let Attributes {
        positions,
        normals,
        uvs,
        uvs1,
        tangents,
        colors,
    } = a;
    let mut mesh = Mesh {
        positions,
        normals: vec![],
        uvs,
        uvs1,
        tangents: vec![],
        colors,
        indices,
        topology: Topology::Triangles,
        submeshes: vec![],
    };
    let supplied = match normals {
        Some(nrm) => {
            mesh.normals = nrm;
            match tangents {
                Some(t) => {
                    mesh.tangents = t
                        .into_iter()
                        .map(|t| Vec4::new(t.x, t.y, t.z, if t.w < 0.0 { -1.0 } else { 1.0 }))
                        .collect();
                    true
                }
                None => false,
            }
        }
        None => {
            // glTF: without normals, render flat and ignore any supplied tangents.
            flat_shade(&mut mesh);
            false
        }
    };
    mesh.submeshes = vec![Submesh {
        first_index: 0,
        index_count: mesh.indices.len() as u32,
        material,
    }];
    (mesh, supplied)
}

/// Gives every triangle its own three vertices carrying the face normal.
fn flat_shade(m: &mut Mesh) {
    let (mut p, mut n, mut uv, mut uv1, mut col) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.positions[i as usize]);
        let f = (b - a).cross(c - a).try_normalize().unwrap_or(Vec3::Y);
        for &i in t {
            p.push(m.positions[i as usize]);
            n.push(f);
            uv.push(m.uvs[i as usize]);
            if !m.uvs1.is_empty() {
                uv1.push(m.uvs1[i as usize]);
            }
            if !m.colors.is_empty() {
                col.push(m.colors[i as usize]);
            }
        }
    }
    m.indices = (0..p.len() as u32).collect();
    m.positions = p;
    m.normals = n;
    m.uvs = uv;
    m.uvs1 = uv1;
    m.colors = col;
}
