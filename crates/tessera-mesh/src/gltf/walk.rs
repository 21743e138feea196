//! glTF import, the parts between the file and its primitives: the node walk (iterative, with
//! `EXT_mesh_gpu_instancing` flattened and counted against the instance budget), the UV sets a material reads, and the once-per-kind
//! warnings for ignored features.

use glam::{Mat4, Vec3};

use super::accessor;
use super::document::Source;
use super::material::Material;
use crate::error::{Error, Result};

/// Ignored features, each counted once per kind.
#[derive(Default)]
pub(crate) struct Warnings(Vec<(String, usize)>);

impl Warnings {
    pub(crate) fn add(&mut self, what: String) {
        match self.0.iter_mut().find(|(w, _)| *w == what) {
            Some((_, n)) => *n += 1,
            None => self.0.push((what, 1)),
        }
    }
    pub(crate) fn lines(&self) -> Vec<String> {
        self.0
            .iter()
            .map(|(w, n)| if *n == 1 { w.clone() } else { format!("{w} ({n}×)") })
            .collect()
    }
}

/// The root nodes of the default scene (or the first scene).
fn roots<'a>(doc: &'a gltf::Document) -> Option<impl Iterator<Item = gltf::Node<'a>>> {
    doc.default_scene().or_else(|| doc.scenes().next()).map(|s| s.nodes())
}

/// Calls `f` with every node under `roots` and its world transform, parents first and in file
/// order. The walk keeps its own stack, so a chain of any depth cannot overflow the thread's;
/// it visits each node once because [`super::graph::check`] has made the graph a forest.
fn depth_first<'a, E>(
    roots: impl Iterator<Item = gltf::Node<'a>>,
    mut f: impl FnMut(&gltf::Node<'a>, Mat4) -> Result<(), E>,
) -> Result<(), E> {
    let mut stack: Vec<(gltf::Node<'a>, Mat4)> = roots.map(|n| (n, Mat4::IDENTITY)).collect();
    stack.reverse();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        f(&node, world)?;
        let first = stack.len();
        stack.extend(node.children().map(|c| (c, world)));
        stack[first..].reverse();
    }
    Ok(())
}

/// Calls `f` with every node of the default scene and its world transform, parents first.
pub(crate) fn for_each_node(doc: &gltf::Document, mut f: impl FnMut(&gltf::Node<'_>, Mat4)) {
    if let Some(roots) = roots(doc) {
        let _ = depth_first::<()>(roots, |n, w| {
            f(n, w);
            Ok(())
        });
    }
}

/// One drawn mesh: its index, world transform and the node that places it.
pub(crate) struct Instance {
    pub(crate) mesh: usize,
    pub(crate) world: Mat4,
    pub(crate) node: Option<usize>,
}

/// What the node walk gathers: the mesh instances and every visited node's world transform.
#[derive(Default)]
pub(crate) struct Walk {
    pub(crate) instances: Vec<Instance>,
    pub(crate) node_world: Vec<Option<Mat4>>,
}

/// Collects the mesh instances of the default scene; `EXT_mesh_gpu_instancing` nodes give one
/// entry per instance. More than `max_instances` is refused before their transforms are read.
pub(crate) fn walk(ctx: &Source<'_>, doc: &gltf::Document, max_instances: u64) -> Result<Walk> {
    let mut out = Walk {
        instances: Vec::new(),
        node_world: vec![None; doc.nodes().len()],
    };
    let Some(roots) = roots(doc) else {
        return Ok(out);
    };
    // Counted first from the accessors' sizes alone, so the error gives the file's whole count.
    let mut asked: u64 = 0;
    let _ = depth_first::<()>(roots, |node, _| {
        if node.mesh().is_some() {
            asked = asked.saturating_add(instance_count(doc, node));
        }
        Ok(())
    });
    if asked > max_instances {
        return Err(Error::OverBudget {
            path: ctx.path.to_path_buf(),
            what: "the mesh instance count (nodes × EXT_mesh_gpu_instancing)",
            got: asked,
            limit: max_instances,
            key: "max_instances",
        });
    }
    let roots = self::roots(doc).expect("found above");
    depth_first(roots, |node, world| {
        out.node_world[node.index()] = Some(world);
        let Some(m) = node.mesh() else {
            return Ok(());
        };
        let at = |world| Instance {
            mesh: m.index(),
            world,
            node: Some(node.index()),
        };
        match instance_transforms(ctx, doc, node)? {
            None => out.instances.push(at(world)),
            Some(list) => out.instances.extend(list.into_iter().map(|t| at(world * t))),
        }
        Ok(())
    })?;
    Ok(out)
}

/// How many instances a mesh node draws, from its accessors' counts alone (1 for a plain node).
fn instance_count(doc: &gltf::Document, node: &gltf::Node<'_>) -> u64 {
    let Some(attrs) = node
        .extension_value("EXT_mesh_gpu_instancing")
        .and_then(|e| e.get("attributes"))
        .and_then(|a| a.as_object())
    else {
        return 1;
    };
    attrs
        .values()
        .filter_map(|v| v.as_u64())
        .filter_map(|i| doc.accessors().nth(i as usize))
        .map(|a| a.count() as u64)
        .max()
        .unwrap_or(0)
}

/// The instance transforms of an `EXT_mesh_gpu_instancing` node (TRANSLATION, ROTATION, SCALE;
/// any may be missing), or `None` for a plain node.
pub(crate) fn instance_transforms(
    ctx: &Source<'_>,
    doc: &gltf::Document,
    node: &gltf::Node<'_>,
) -> Result<Option<Vec<Mat4>>> {
    let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else {
        return Ok(None);
    };
    let where_ = format!("node {} EXT_mesh_gpu_instancing", node.index());
    let attrs = ext.get("attributes").and_then(|a| a.as_object());
    let read = |name: &str, n: usize| -> Result<Option<Vec<f32>>> {
        let Some(i) = attrs.and_then(|a| a.get(name)).and_then(|v| v.as_u64()) else {
            return Ok(None);
        };
        let a = doc
            .accessors()
            .nth(i as usize)
            .ok_or_else(|| ctx.prim_err(&where_, format!("{name} refers to accessor {i}, which does not exist")))?;
        ctx.check_accessor(&where_, name, &a)?;
        if accessor::components(a.dimensions()) != n {
            return Err(ctx.prim_err(&where_, format!("{name} is {:?}, not {n} components", a.dimensions())));
        }
        accessor::read_f32(&a, ctx.buffers)
            .map(Some)
            .ok_or_else(|| ctx.prim_err(&where_, format!("{name} is not readable")))
    };
    let (t, r, sc) = (read("TRANSLATION", 3)?, read("ROTATION", 4)?, read("SCALE", 3)?);
    let count = [
        t.as_ref().map(|v| v.len() / 3),
        r.as_ref().map(|v| v.len() / 4),
        sc.as_ref().map(|v| v.len() / 3),
    ];
    let n = count.iter().flatten().copied().max().unwrap_or(0);
    if count.iter().flatten().any(|&c| c != n) {
        return Err(ctx.prim_err(&where_, format!("the attributes have different counts {count:?}")));
    }
    Ok(Some(
        (0..n)
            .map(|i| {
                let tr = t.as_ref().map(|v| Vec3::from_slice(&v[3 * i..])).unwrap_or(Vec3::ZERO);
                let ro = r
                    .as_ref()
                    .map(|v| glam::Quat::from_slice(&v[4 * i..]).normalize())
                    .filter(|q| q.is_finite())
                    .unwrap_or(glam::Quat::IDENTITY);
                let s = sc.as_ref().map(|v| Vec3::from_slice(&v[3 * i..])).unwrap_or(Vec3::ONE);
                Mat4::from_scale_rotation_translation(s, ro, tr)
            })
            .collect(),
    ))
}

/// Which UV sets (`TEXCOORD_0`, `TEXCOORD_1`) a primitive's material reads; a texture that reads
/// another set is an error.
pub(crate) fn uv_sets(ctx: &Source<'_>, where_: &str, m: Option<&Material>) -> Result<[bool; 2]> {
    let mut sets = [false; 2];
    for t in m.into_iter().flat_map(Material::textures) {
        match t.texcoord {
            0 | 1 => sets[t.texcoord as usize] = true,
            n => {
                let name = m.and_then(|m| m.name.clone()).unwrap_or_else(|| "(unnamed)".into());
                return Err(ctx.prim_err(
                    where_,
                    format!("material {name:?} has a texture reading TEXCOORD_{n}; Tessera reads TEXCOORD_0 and TEXCOORD_1, so set texCoord to 0 or 1"),
                ));
            }
        }
    }
    Ok(sets)
}
