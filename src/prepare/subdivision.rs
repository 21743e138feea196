//! The subdivision phase of preparation, and its part of every frame: a tree on the GPU
//! (`tessera-subdivide`) for each subdivided grid, the set 2 its leaf draw reads, and the rule
//! each frame's camera feeds the compute passes. A scene with no subdivided object makes none of
//! it: no compute pipeline, buffer or dispatch.

use glam::{Vec2, Vec3, Vec4Swizzles};
use tessera_pipelines::draw::LeafDraw;
use tessera_pipelines::gpu::FrameUniforms;
use tessera_pipelines::layouts::{pool_sizes, SUBDIVISION_SET};
use tessera_pipelines::TextureSlot;
use tessera_subdivide::{map_rule, HeightMap, RuleBlock, Subdivider, SubdivisionDesc, TerrainRule};
use tessera_vk::{vk, DescriptorPool, Uploads};

use super::material_textures::SlotViews;
use super::parts::{Part, Parts};
use crate::shared::Shared;
use crate::Result;

/// One subdivided part's tree and the set its leaf draw binds.
pub(crate) struct Tree {
    pub part: usize,
    pub target_px: f32,
    pub set: vk::DescriptorSet,
    pub subdivider: Subdivider,
}

/// Every subdivided part's tree (none, and no pool, where nothing subdivides).
pub(crate) struct Trees {
    // Field order is drop order: the sets' pool after the trees they point at.
    pub trees: Vec<Tree>,
    pub _pool: Option<DescriptorPool>,
}

impl Trees {
    /// Per part, in part order, the leaf draw of a subdivided part.
    pub fn leaf_draws(&self, parts: usize) -> Vec<Option<LeafDraw>> {
        let mut out = vec![None; parts];
        for t in &self.trees {
            let (args, offset) = t.subdivider.draw_args();
            out[t.part] = Some(LeafDraw {
                tree_set: t.set,
                args,
                offset,
            });
        }
        out
    }

    /// Bytes of every tree's heap.
    pub fn heap_bytes(&self) -> u64 {
        self.trees.iter().map(|t| t.subdivider.heap_bytes()).sum()
    }
}

/// A tree for every subdivided part, sampling its material's height map (the view and sampler
/// of set 1's height slot, so the rule and the leaf draw read the same texels).
pub(crate) fn build_trees(
    shared: &Shared,
    frames_in_flight: u32,
    p: &Parts,
    views: &[SlotViews],
    up: &mut Uploads,
) -> Result<Trees> {
    let subdivided: Vec<(usize, &Part)> = p
        .parts
        .iter()
        .enumerate()
        .filter(|(_, q)| q.subdivision.is_some())
        .collect();
    if subdivided.is_empty() {
        return Ok(Trees {
            trees: Vec::new(),
            _pool: None,
        });
    }
    let ctx = &shared.ctx;
    let n = subdivided.len() as u32;
    let pool = DescriptorPool::new(
        ctx,
        "tessera.subdivision.sets",
        n,
        &pool_sizes(&[(&SUBDIVISION_SET, n)]),
    )?;
    let layout = shared.pipelines().layouts().subdivision;
    let mut trees = Vec::with_capacity(subdivided.len());
    for (i, part) in subdivided {
        let spec = part.subdivision.expect("filtered above");
        let (view, sampler) = views[part.material][TextureSlot::Height as usize];
        let desc = SubdivisionDesc {
            max_depth: spec.max_depth,
            frames_in_flight,
        };
        let subdivider = Subdivider::new(ctx, crate::shaders::SHADERS, &desc, HeightMap { view, sampler }, up)?;
        let set = pool.allocate(&format!("tessera.subdivision.objects[{}]", part.object), layout)?;
        write_tree_set(ctx, set, &subdivider);
        log::info!(
            "objects[{}]: compute subdivision to depth {} ({} bytes of heap), {} px leaves",
            part.object,
            spec.max_depth,
            subdivider.heap_bytes(),
            spec.target_px
        );
        trees.push(Tree {
            part: i,
            target_px: spec.target_px,
            set,
            subdivider,
        });
    }
    Ok(Trees {
        trees,
        _pool: Some(pool),
    })
}

/// Set 2: the live bits, the sums, and the live bits again as the decoded copy.
fn write_tree_set(ctx: &tessera_vk::Context, set: vk::DescriptorSet, s: &Subdivider) {
    let (bits, sums) = s.heap_buffers();
    let infos = [bits, sums, bits].map(|b| [vk::DescriptorBufferInfo::default().buffer(b).range(vk::WHOLE_SIZE)]);
    let writes: Vec<vk::WriteDescriptorSet> = infos
        .iter()
        .enumerate()
        .map(|(binding, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding as u32)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(info)
        })
        .collect();
    // SAFETY: the set and buffers are live; the types match SUBDIVISION_SET.
    unsafe { ctx.device().update_descriptor_sets(&writes, &[]) };
}

/// The rule block for `part` this frame: the frame's camera (camera-relative, as drawn) and the
/// grid placed by `model` (relative to the same origin), displaced as `cbt.vert` displaces it.
pub(crate) fn map_part_rule(frame: &FrameUniforms, part: &Part, model: glam::Mat4, target_px: f32) -> RuleBlock {
    let od = &part.object_data;
    let size = Vec2::new(od.outer[0], od.outer[1]);
    let corner = model.transform_point3(Vec3::new(-0.5 * size.x, 0.0, -0.5 * size.y));
    let normal = glam::Mat4::from_cols_array_2d(&od.normal_matrix).transform_vector3(Vec3::Y);
    let (scale, mid) = (od.displacement[0], od.displacement[1]);
    map_rule(&TerrainRule {
        view_proj: glam::Mat4::from_cols_array_2d(&frame.view_proj),
        eye: glam::Vec4::from(frame.camera_pos).xyz(),
        pixels_per_unit: frame.viewport[2],
        near: frame.viewport[3],
        target_px,
        corner,
        axis_u: model.x_axis.xyz() * size.x,
        axis_v: model.z_axis.xyz() * size.y,
        up: normal.normalize_or(Vec3::Y),
        height_scale: scale,
        height_offset: -scale * mid,
        uv_repeat: Vec2::new(od.outer[2], od.outer[3]),
    })
}
