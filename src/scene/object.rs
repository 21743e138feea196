//! Validation of an `[[objects]]` entry: its mesh, material, transform, style, displacement
//! and tessellation table, resolved into an [`Object`].

use std::collections::BTreeMap;
use std::path::PathBuf;

use glam::{EulerRot, Vec2, Vec3};
use tessera_pipelines::{Domain, LevelMode, Spacing, Wireframe};

use super::file::*;
use super::*;

/// `size`, `cells` and `uv_repeat` of a grid-like object.
type GridLayout = ([f32; 2], [u32; 2], [f32; 2]);

impl Validator<'_> {
    /// One `[[objects]]` entry, checked key by key in the order a reader meets them.
    pub(super) fn object(
        &self,
        i: usize,
        o: &FileObject,
        materials: &BTreeMap<String, Material>,
    ) -> Result<Object, SceneError> {
        let grid = self.grid_layout(i, o)?;
        self.unused_object_keys(i, o)?;
        let mesh = self.object_mesh(i, o, grid)?;
        let material = self.object_material(i, o, &mesh, materials)?;
        let mat = material.as_ref().and_then(|m| materials.get(m));
        let transform = self.object_transform(i, o)?;
        let (shading, wireframe, tangent_method) = self.object_style(i, o)?;
        let gltf_height = self.gltf_height(i, o, &mesh)?;
        let subdivision = self.object_subdivision(i, o, &mesh, mat)?;
        let tessellation = match subdivision {
            Some(_) => None,
            None => self.object_tessellation(i, o, &mesh, mat, gltf_height.is_some())?,
        };
        let normal_green_up = match o.normal_convention.as_deref() {
            None => None,
            Some(c) => Some(self.choice(
                &format!("objects[{i}].normal_convention"),
                c,
                &[("opengl", true), ("directx", false)],
            )?),
        };
        if normal_green_up.is_some() && !matches!(mesh, MeshSpec::Gltf { .. }) {
            return Err(self.err(
                format!("objects[{i}].normal_convention"),
                "applies to glTF objects; set it on the material instead",
            ));
        }
        Ok(Object {
            specular_aa: o
                .specular_aa
                .as_deref()
                .map(|v| self.specular_aa(&format!("objects[{i}].specular_aa"), Some(v)))
                .transpose()?,
            gltf_height,
            shading,
            normal_green_up,
            index: i,
            mesh,
            material,
            transform,
            wireframe,
            tessellation,
            subdivision,
            tangent_method,
        })
    }

    /// `size`, `cells` and `uv_repeat`, the layout of grids and heightfields.
    fn grid_layout(&self, i: usize, o: &FileObject) -> Result<GridLayout, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let size = o.size.unwrap_or([2.0, 2.0]);
        if size.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(self.err(k("size"), format!("{size:?} must be two positive lengths")));
        }
        let cells = o.cells.unwrap_or([1, 1]);
        if cells.iter().any(|c| *c == 0 || *c > 4096) {
            return Err(self.err(k("cells"), format!("{cells:?} must be two counts in 1..=4096")));
        }
        let uv_repeat = o.uv_repeat.unwrap_or([1.0, 1.0]);
        if uv_repeat.iter().any(|s| !(s.is_finite() && *s != 0.0)) {
            return Err(self.err(
                k("uv_repeat"),
                format!("{uv_repeat:?} must be two finite, non-zero repeats"),
            ));
        }
        Ok((size, cells, uv_repeat))
    }

    /// The object's mesh: a generated shape with its dimensions, or a glTF file.
    fn object_mesh(
        &self,
        i: usize,
        o: &FileObject,
        (size, cells, uv_repeat): GridLayout,
    ) -> Result<MeshSpec, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let (size, uv_repeat) = (Vec2::from(size), Vec2::from(uv_repeat));
        let mesh = match o.mesh.as_str() {
            "grid" => MeshSpec::Grid { size, cells, uv_repeat },
            "quad" => MeshSpec::Grid {
                size,
                cells: [1, 1],
                uv_repeat,
            },
            "heightfield" => MeshSpec::Heightfield {
                size,
                cells,
                uv_repeat,
                base_normals: match o.normals.as_deref() {
                    None => false,
                    Some(n) => self.choice(&k("normals"), n, &[("geometry", false), ("base", true)])?,
                },
            },
            "cube" | "sphere" | "torus" | "cylinder" => self.solid_mesh(i, o)?,
            "gltf" => {
                let p = o
                    .path
                    .as_deref()
                    .ok_or_else(|| self.err(k("mesh"), "mesh = \"gltf\" needs `path = \"model.gltf\"`"))?;
                MeshSpec::Gltf {
                    path: self.path(&k("path"), p)?,
                }
            }
            other => {
                return Err(self.err(
                    k("mesh"),
                    format!("{other:?} is not one of grid, quad, heightfield, cube, sphere, torus, cylinder, gltf"),
                ))
            }
        };
        if o.normals.is_some() && !matches!(mesh, MeshSpec::Heightfield { .. }) {
            return Err(self.err(k("normals"), "only mesh = \"heightfield\" takes `normals`"));
        }
        if o.path.is_some() && !matches!(mesh, MeshSpec::Gltf { .. }) {
            return Err(self.err(k("path"), "only mesh = \"gltf\" reads a path"));
        }
        Ok(mesh)
    }

    /// A generated solid (`cube`, `sphere`, `torus`, `cylinder`) with its dimensions checked.
    fn solid_mesh(&self, i: usize, o: &FileObject) -> Result<MeshSpec, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let positive = |field: &str, v: Option<f32>, default: f32| -> Result<f32, SceneError> {
            let v = v.unwrap_or(default);
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(k(field), format!("{v} must be a positive length")));
            }
            Ok(v)
        };
        let count = |field: &str, v: Option<u32>, default: u32| -> Result<u32, SceneError> {
            let v = v.unwrap_or(default);
            if !(3..=4096).contains(&v) {
                return Err(self.err(k(field), format!("{v} is outside 3..=4096")));
            }
            Ok(v)
        };
        Ok(match o.mesh.as_str() {
            "cube" => MeshSpec::Cube {
                size: positive("size", o.size.map(|s| s[0]), 1.0)?,
            },
            "sphere" => MeshSpec::Sphere {
                radius: positive("radius", o.radius, 1.0)?,
                segments: count("segments", o.segments, 64)?,
                rings: count("rings", o.rings, 32)?,
            },
            "torus" => MeshSpec::Torus {
                radius: positive("radius", o.radius, 1.0)?,
                minor_radius: positive("minor_radius", o.minor_radius, 0.3)?,
                segments: count("segments", o.segments, 64)?,
                rings: count("rings", o.rings, 32)?,
            },
            _ => MeshSpec::Cylinder {
                radius: positive("radius", o.radius, 0.5)?,
                length: positive("length", o.length, 1.0)?,
                segments: count("segments", o.segments, 64)?,
            },
        })
    }

    /// The object's material: a defined scene material, or none for a glTF file's own.
    fn object_material(
        &self,
        i: usize,
        o: &FileObject,
        mesh: &MeshSpec,
        materials: &BTreeMap<String, Material>,
    ) -> Result<Option<String>, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let material = match &o.material {
            Some(name) => {
                if !materials.contains_key(name) {
                    let known: Vec<&str> = materials.keys().map(String::as_str).collect();
                    let hint = if known.is_empty() {
                        format!("the scene defines no materials; add [materials.{name}]")
                    } else {
                        format!("defined: {}", known.join(", "))
                    };
                    return Err(self.err(k("material"), format!("no material named {name:?}; {hint}")));
                }
                Some(name.clone())
            }
            None if matches!(mesh, MeshSpec::Gltf { .. }) => None,
            None => return Err(self.err(k("material"), "every non-glTF object needs `material = \"name\"`")),
        };
        let mat = material.as_ref().and_then(|m| materials.get(m));
        if matches!(mesh, MeshSpec::Heightfield { .. }) && mat.is_none_or(|m| m.height.is_none()) {
            return Err(self.err(
                k("mesh"),
                "a heightfield is displaced by its material's height map; give the material `height = \"…\"`",
            ));
        }
        Ok(material)
    }

    /// Scale, rotation and translation as one double-precision model matrix.
    fn object_transform(&self, i: usize, o: &FileObject) -> Result<glam::DMat4, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let scale = match o.scale {
            None => Vec3::ONE,
            Some(FileScale::Uniform(s)) => Vec3::splat(s),
            Some(FileScale::Axes(a)) => Vec3::from(a),
        };
        if scale.to_array().iter().any(|s| !s.is_finite() || *s == 0.0) {
            return Err(self.err(
                k("scale"),
                format!("{:?} must be finite and non-zero", scale.to_array()),
            ));
        }
        let rot = self.finite3(&k("rotation_deg"), o.rotation_deg)?;
        let rotation = glam::DQuat::from_euler(
            EulerRot::XYZ,
            (rot.x as f64).to_radians(),
            (rot.y as f64).to_radians(),
            (rot.z as f64).to_radians(),
        );
        Ok(glam::DMat4::from_scale_rotation_translation(
            scale.as_dvec3(),
            rotation,
            self.finite3_f64(&k("translation"), o.translation)?,
        ))
    }

    /// `shading`, `wireframe` and `tangents`.
    fn object_style(
        &self,
        i: usize,
        o: &FileObject,
    ) -> Result<(Option<super::Shading>, Wireframe, tessera_mesh::tangents::Method), SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let shading = match o.shading.as_deref() {
            None => None,
            Some(s) => Some(self.choice(
                &k("shading"),
                s,
                &[("phong", super::Shading::Phong), ("pbr", super::Shading::Pbr)],
            )?),
        };
        let wireframe = match o.wireframe.as_deref() {
            None => Wireframe::Off,
            Some(s) => self.choice(
                &k("wireframe"),
                s,
                &[
                    ("off", Wireframe::Off),
                    ("only", Wireframe::Only),
                    ("overlay", Wireframe::Overlay),
                ],
            )?,
        };
        let tangent_method = match o.tangents.as_deref() {
            None => tessera_mesh::tangents::Method::Mikktspace,
            Some(s) => self.choice(
                &k("tangents"),
                s,
                &[
                    ("lecture", tessera_mesh::tangents::Method::Lecture),
                    ("mikktspace", tessera_mesh::tangents::Method::Mikktspace),
                ],
            )?,
        };
        Ok((shading, wireframe, tangent_method))
    }

    /// A glTF object's own displacement: `height`, `height_scale`, `midlevel`.
    fn gltf_height(
        &self,
        i: usize,
        o: &FileObject,
        mesh: &MeshSpec,
    ) -> Result<Option<(PathBuf, f32, f32)>, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        Ok(match (&o.height, mesh) {
            (None, _) => {
                for (key, set) in [
                    ("height_scale", o.height_scale.is_some()),
                    ("midlevel", o.midlevel.is_some()),
                ] {
                    if set {
                        return Err(self.err(
                            k(key),
                            "applies with `height = \"…\"` on a glTF object; add it or remove this",
                        ));
                    }
                }
                None
            }
            (Some(_), MeshSpec::Gltf { .. }) if o.material.is_some() => return Err(self.err(
                k("height"),
                "this object's material replaces the file's; give that material `height` and `displace = true` instead",
            )),
            (Some(h), MeshSpec::Gltf { .. }) => {
                let scale = o.height_scale.unwrap_or(0.1);
                let mid = o.midlevel.unwrap_or(0.0);
                if !scale.is_finite() || !mid.is_finite() {
                    return Err(self.err(k("height_scale"), "height_scale and midlevel must be finite"));
                }
                Some((self.path(&k("height"), h)?, scale, mid))
            }
            (Some(_), _) => {
                return Err(self.err(
                    k("height"),
                    "applies to glTF objects; give a scene material `height` and `displace = true` instead",
                ))
            }
        })
    }

    /// The `subdivision` table: a grid's compute subdivision, instead of tessellation.
    fn object_subdivision(
        &self,
        i: usize,
        o: &FileObject,
        mesh: &MeshSpec,
        mat: Option<&Material>,
    ) -> Result<Option<SubdivisionSpec>, SceneError> {
        let Some(sd) = &o.subdivision else { return Ok(None) };
        let k = |field: &str| format!("objects[{i}].subdivision{field}");
        if o.tessellation.is_some() {
            return Err(self.err(
                k(""),
                "an object is tessellated or subdivided, not both; drop its tessellation table or its subdivision table",
            ));
        }
        if let Some(m) = sd.mode.as_deref() {
            self.choice(&k(".mode"), m, &[("cbt", ())])?;
        }
        let target_px = sd.target_px.unwrap_or(SubdivisionSpec::DEFAULT_TARGET_PX);
        if !(target_px.is_finite() && (0.5..=1024.0).contains(&target_px)) {
            return Err(self.err(
                k(".target_px"),
                format!("{target_px} must be a pixel length in 0.5..=1024"),
            ));
        }
        let max_depth = sd.max_depth.unwrap_or(SubdivisionSpec::DEFAULT_MAX_DEPTH);
        let depths = tessera_cbt::MIN_DEPTH..=tessera_cbt::MAX_DEPTH;
        if !depths.contains(&max_depth) {
            return Err(self.err(
                k(".max_depth"),
                format!(
                    "{max_depth} must be in {}..={} (the heap doubles with each level: 6 MiB at 24)",
                    depths.start(),
                    depths.end()
                ),
            ));
        }
        let refuse = |why: &str| Err(self.err(k(""), why.to_string()));
        match mesh {
            MeshSpec::Grid { .. } => {}
            MeshSpec::Heightfield { .. } => {
                return refuse("a heightfield is already displaced on the CPU; use mesh = \"grid\" to subdivide")
            }
            _ => {
                return refuse(
                    "compute subdivision refines a grid; use mesh = \"grid\" (or tessellation for other meshes)",
                )
            }
        }
        if mat.is_some_and(|m| m.parallax.is_some()) {
            return refuse("the material uses parallax, which is per-pixel on a static mesh; drop the subdivision table or the parallax");
        }
        Ok(Some(SubdivisionSpec { target_px, max_depth }))
    }

    /// The tessellation table, or adaptive levels by default where the material displaces.
    fn object_tessellation(
        &self,
        i: usize,
        o: &FileObject,
        mesh: &MeshSpec,
        mat: Option<&Material>,
        gltf_height: bool,
    ) -> Result<Option<TessellationSpec>, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let quads_ok = matches!(mesh, MeshSpec::Grid { .. });
        let tessellation = match &o.tessellation {
            Some(t) => Some(self.tessellation(&k("tessellation"), t, quads_ok)?),
            // Displacement needs tessellation: default to adaptive levels.
            None if (mat.is_some_and(|m| m.displace) || gltf_height)
                && !matches!(mesh, MeshSpec::Heightfield { .. }) =>
            {
                log::info!("objects[{i}]: material displaces, so the object is tessellated adaptively (8 px edges)");
                Some(TessellationSpec {
                    mode: LevelMode::Adaptive,
                    domain: if quads_ok { Domain::Quads } else { Domain::Triangles },
                    spacing: Spacing::FractionalOdd,
                    outer: vec![],
                    inner: vec![],
                    target_px: 8.0,
                    min_level: 1.0,
                    max_level: 64.0,
                    cull_backfaces: false,
                    frustum_cull: true,
                    key: k("tessellation"),
                })
            }
            None => None,
        };
        if tessellation.is_some() && mat.is_some_and(|m| m.parallax.is_some()) {
            return Err(self.err(
                k("tessellation"),
                "the material uses parallax, which is per-pixel on a static mesh; drop the tessellation table (or use displace = true instead of parallax)",
            ));
        }
        if tessellation.is_some() && matches!(mesh, MeshSpec::Heightfield { .. }) {
            return Err(self.err(
                k("tessellation"),
                "a heightfield is already displaced on the CPU; use mesh = \"grid\" to tessellate",
            ));
        }
        Ok(tessellation)
    }

    /// An object's `tessellation` table: mode, domain, spacing, fixed levels, adaptive target.
    fn tessellation(&self, key: &str, t: &FileTessellation, quads_ok: bool) -> Result<TessellationSpec, SceneError> {
        let (mode, domain, spacing) = self.tessellation_kind(key, t, quads_ok)?;
        let (outer, inner) = self.fixed_levels(key, t, domain)?;
        let (target_px, min_level, max_level) = self.adaptive_levels(key, t)?;
        Ok(TessellationSpec {
            mode,
            domain,
            spacing,
            outer,
            inner,
            target_px,
            min_level,
            max_level,
            cull_backfaces: t.cull_backfaces,
            frustum_cull: t.frustum_cull,
            key: key.to_string(),
        })
    }

    /// `mode`, `domain` (quads only from grids) and `spacing`.
    fn tessellation_kind(
        &self,
        key: &str,
        t: &FileTessellation,
        quads_ok: bool,
    ) -> Result<(LevelMode, Domain, Spacing), SceneError> {
        let k = |f: &str| format!("{key}.{f}");
        let mode = match t.mode.as_deref() {
            None if t.target_px.is_some() => LevelMode::Adaptive,
            None => LevelMode::Fixed,
            Some(s) => self.choice(
                &k("mode"),
                s,
                &[("fixed", LevelMode::Fixed), ("adaptive", LevelMode::Adaptive)],
            )?,
        };
        let domain = match t.domain.as_deref() {
            None if quads_ok => Domain::Quads,
            None => Domain::Triangles,
            Some(s) => self.choice(
                &k("domain"),
                s,
                &[("quads", Domain::Quads), ("triangles", Domain::Triangles)],
            )?,
        };
        if domain == Domain::Quads && !quads_ok {
            return Err(self.err(
                k("domain"),
                "quad patches come only from grid and quad meshes; use domain = \"triangles\"",
            ));
        }
        let spacing = match t.spacing.as_deref() {
            None => Spacing::Equal,
            Some(s) => self.choice(
                &k("spacing"),
                s,
                &[
                    ("equal", Spacing::Equal),
                    ("fractional_odd", Spacing::FractionalOdd),
                    ("fractional_even", Spacing::FractionalEven),
                ],
            )?,
        };
        Ok((mode, domain, spacing))
    }

    /// A level that is not a finite number.
    fn level_check(&self, key: String, v: f64) -> Result<(), SceneError> {
        if v.is_finite() {
            return Ok(());
        }
        Err(self.err(
            key,
            format!("{v} is not a finite level; use a number between 1 and the device's maximum (64 on lavapipe)"),
        ))
    }

    /// `level`, or `outer` and `inner` with as many levels as the domain has.
    fn fixed_levels(
        &self,
        key: &str,
        t: &FileTessellation,
        domain: Domain,
    ) -> Result<(Vec<f64>, Vec<f64>), SceneError> {
        let k = |f: &str| format!("{key}.{f}");
        let nan_check = |field: &str, v: f64| self.level_check(k(field), v);
        let (no, ni) = match domain {
            Domain::Quads => (4, 2),
            Domain::Triangles => (3, 1),
        };
        let level = t.level.unwrap_or(1.0);
        if let Some(l) = t.level {
            nan_check("level", l)?;
        }
        let outer = t.outer.clone().unwrap_or_else(|| vec![level; no]);
        let inner = t.inner.clone().unwrap_or_else(|| vec![level; ni]);
        if outer.len() != no {
            return Err(self.err(
                k("outer"),
                format!(
                    "{} levels given; {} patches have {no} outer levels",
                    outer.len(),
                    domain.name()
                ),
            ));
        }
        if inner.len() != ni {
            return Err(self.err(
                k("inner"),
                format!(
                    "{} levels given; {} patches have {ni} inner levels",
                    inner.len(),
                    domain.name()
                ),
            ));
        }
        for (j, v) in outer.iter().enumerate() {
            nan_check(&format!("outer[{j}]"), *v)?;
        }
        for (j, v) in inner.iter().enumerate() {
            nan_check(&format!("inner[{j}]"), *v)?;
        }
        Ok((outer, inner))
    }

    /// `target_px`, `min_level` and `max_level` of adaptive levels.
    fn adaptive_levels(&self, key: &str, t: &FileTessellation) -> Result<(f32, f64, f64), SceneError> {
        let k = |f: &str| format!("{key}.{f}");
        let nan_check = |field: &str, v: f64| self.level_check(k(field), v);
        let target_px = t.target_px.unwrap_or(8.0);
        if !(target_px.is_finite() && target_px >= 0.25) {
            return Err(self.err(k("target_px"), format!("{target_px} must be at least 0.25 pixels")));
        }
        let min_level = t.min_level.unwrap_or(1.0);
        let max_level = t.max_level.unwrap_or(64.0);
        nan_check("min_level", min_level)?;
        nan_check("max_level", max_level)?;
        if max_level < min_level {
            return Err(self.err(k("max_level"), format!("{max_level} is below min_level {min_level}")));
        }
        Ok((target_px, min_level, max_level))
    }
}
