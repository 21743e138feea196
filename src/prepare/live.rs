//! Live changes to a prepared scene that are only uniform updates: tessellation levels (or the
//! adaptive target), the displacement scale, and the tone map. Each takes effect in the next
//! [`GpuScene::record`]; none allocates, uploads or builds a pipeline. A change of method
//! (level mode, spacing, a texture, an effect) is a new [`GpuScene::prepare`] instead.

use tessera_pipelines::gpu::{ObjectData, ToneMap};

use super::meshes::level_data;
use super::GpuScene;
use crate::scene::TessellationSpec;
use crate::{Error, Result};

impl GpuScene {
    /// Gives scene object `object` new levels: `t`'s fixed outer and inner levels, or its
    /// adaptive target and bounds, clamped to the device as [`GpuScene::prepare`] clamps them.
    /// `t.mode` must be the mode the object was prepared with (the mode is a pipeline).
    /// Returns the warnings a prepare would give (levels raised to 1 or lowered to the device's
    /// limit). Draws are split for the new highest level as they are at prepare time.
    pub fn set_tessellation_levels(&mut self, object: usize, t: &TessellationSpec) -> Result<Vec<String>> {
        let max_level = self.ctx.caps().max_tessellation_generation_level;
        let mut warnings = Vec::new();
        let mut found = false;
        for i in 0..self.parts.len() {
            let part = &self.parts[i];
            if part.object != object {
                continue;
            }
            let Some(te) = part.effects.geometry.tessellation else {
                return Err(Error::NotTessellated { object });
            };
            if te.mode != t.mode {
                return Err(Error::LevelModeChange { object });
            }
            found = true;
            let mut od = self.objects[i];
            let (patch, expected) = level_data(t, te, max_level, &mut od, part.index_count, &mut warnings)?;
            self.objects[i] = od;
            let part = &mut self.parts[i];
            part.patch = Some(patch);
            part.expected_triangles = expected;
            for (_, d) in &mut self.part_draws[i].draws {
                if d.patch.is_some() {
                    d.patch = Some(patch);
                }
            }
        }
        if !found {
            return Err(self.unknown_object(object));
        }
        warnings.dedup();
        Ok(warnings)
    }

    /// Sets the displacement scale `d = scale · (h − midlevel)` of scene object `object`, which
    /// must displace; its culling bounds grow or shrink with it.
    pub fn set_height_scale(&mut self, object: usize, scale: f32) -> Result<()> {
        if !scale.is_finite() || scale.abs() > tessera_mesh::MAX_COORDINATE {
            return Err(Error::HeightScale { object, scale });
        }
        let mut found = false;
        for (part, od) in self.parts.iter_mut().zip(&mut self.objects) {
            if part.object != object {
                continue;
            }
            if !part.effects.geometry.tessellation.is_some_and(|t| t.displace) {
                return Err(Error::NotDisplaced { object });
            }
            found = true;
            od.displacement[0] = scale;
            part.pad = scale.abs() * part.pad_per_scale;
            od.displacement[2] = part.pad;
        }
        if found {
            Ok(())
        } else {
            Err(self.unknown_object(object))
        }
    }

    /// The tone map and the exposure applied before it, for every object.
    pub fn set_tone(&mut self, tone_map: ToneMap, exposure: f32) {
        self.tone[0] = tone_map.index() as f32;
        self.tone[1] = if exposure.is_finite() { exposure.max(0.0) } else { 1.0 };
    }

    /// Which debug view the debug pipelines show. Only a scene prepared with a `debug_view` has
    /// them: turning the view on or off is a new prepare, switching between views is this.
    pub fn set_debug_view(&mut self, view: tessera_pipelines::gpu::DebugView) {
        self.tone[2] = view.index() as f32;
    }

    /// The uniform block of the first part of scene object `object`, as the next frame uploads
    /// it (for tests and tools that show the levels in use).
    pub fn object_data(&self, object: usize) -> Option<&ObjectData> {
        self.parts
            .iter()
            .position(|p| p.object == object)
            .map(|i| &self.objects[i])
    }

    /// Whether scene object `object` was prepared with tessellation (so has levels to set).
    pub fn tessellates(&self, object: usize) -> bool {
        self.parts
            .iter()
            .any(|p| p.object == object && p.effects.geometry.tessellation.is_some())
    }

    fn unknown_object(&self, object: usize) -> Error {
        Error::UnknownObject {
            object,
            parts: self.parts.len(),
        }
    }
}

impl GpuScene {
    /// The world-space box around every part, displacement padding included (`None` for an
    /// empty scene): what a viewer frames.
    pub fn world_bounds(&self) -> Option<(glam::DVec3, glam::DVec3)> {
        let mut out: Option<(glam::DVec3, glam::DVec3)> = None;
        for p in &self.parts {
            if let Some((lo, hi)) = p.bounds_relative(glam::DVec3::ZERO) {
                let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
                out = Some(match out {
                    Some((a, b)) => (a.min(lo), b.max(hi)),
                    None => (lo, hi),
                });
            }
        }
        out
    }
}
