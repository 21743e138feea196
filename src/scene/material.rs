//! Validation of a `[materials.<name>]` table: every key checked, in the order a reader meets
//! them, and resolved into a [`Material`].

use tessera_normalmap::Kernel;
use tessera_pipelines::NormalMap;

use super::file::*;
use super::*;

impl Validator<'_> {
    /// One `[materials.<name>]` table, checked key by key in the order a reader meets them.
    pub(super) fn material(&self, name: &str, m: &FileMaterial) -> Result<Material, SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        let unit = |field: &str, v: Option<f32>, default: f32| -> Result<f32, SceneError> {
            match v {
                None => Ok(default),
                Some(x) if (0.0..=1.0).contains(&x) => Ok(x),
                Some(x) => Err(self.err(k(field), format!("{x} is outside 0..=1"))),
            }
        };
        self.material_numbers(name, m)?;
        let albedo = m.albedo.as_deref().map(|p| self.path(&k("albedo"), p)).transpose()?;
        let height = m.height.as_deref().map(|p| self.path(&k("height"), p)).transpose()?;
        let normal = self.normal_source(name, m, height.is_some())?;
        if m.displace && height.is_none() {
            return Err(self.err(
                k("displace"),
                "displacement needs a height map; add `height = \"…png\"`",
            ));
        }
        let (normal_space, normal_kernel, normal_strength) = self.normal_options(name, m)?;
        let address = match m.address.as_deref() {
            None => tessera_vk::AddressMode::Repeat,
            Some(s) => self.choice(
                &k("address"),
                s,
                &[
                    ("repeat", tessera_vk::AddressMode::Repeat),
                    ("clamp", tessera_vk::AddressMode::Clamp),
                ],
            )?,
        };
        let (normal_filter, texture_filter) = self.material_filters(name, m, &normal, albedo.is_some())?;
        let normal_green_up = match m.normal_convention.as_deref() {
            None => true,
            Some(c) => self.choice(&k("normal_convention"), c, &[("opengl", true), ("directx", false)])?,
        };
        self.unused_material_keys(name, m, matches!(normal, NormalSource::File(_)))?;
        let parallax = self.parallax(name, m, height.is_some(), &normal, normal_space)?;
        Ok(Material {
            specular_aa: self.specular_aa(&k("specular_aa"), m.specular_aa.as_deref())?,
            normal_green_up,
            parallax,
            name: name.to_string(),
            albedo,
            diffuse: self.color(&k("diffuse"), m.diffuse)?,
            specular: self.color(&k("specular"), m.specular)?,
            shininess: m.shininess,
            metallic: unit("metallic", m.metallic, 0.0)?,
            roughness: unit("roughness", m.roughness, 0.5)?,
            ambient: self.color(&k("ambient"), m.ambient)?,
            emissive: self.color(&k("emissive"), m.emissive)?,
            height,
            height_scale: m.height_scale,
            midlevel: m.midlevel,
            displace: m.displace,
            normal,
            normal_space,
            normal_kernel,
            normal_strength,
            normal_scale: m.normal_scale,
            normal_map_size: m.normal_map_size,
            normal_bits: m.normal_bits,
            address,
            normal_filter,
            texture_filter,
            double_sided: m.double_sided || m.back_face_color.is_some(),
            back_face_color: m
                .back_face_color
                .map(|c| self.color(&k("back_face_color"), c))
                .transpose()?,
        })
    }

    /// `normal_filter` and `texture_filter`, each refused where there is no map for it to filter.
    fn material_filters(
        &self,
        name: &str,
        m: &FileMaterial,
        normal: &NormalSource,
        has_albedo: bool,
    ) -> Result<(tessera_vk::conv::Filter, tessera_vk::conv::Filter), SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        let normal_filter = self.filter(&k("normal_filter"), m.normal_filter.as_deref())?;
        if m.normal_filter.is_some() && matches!(normal, NormalSource::None) {
            return Err(self.err(
                k("normal_filter"),
                "has no effect without a normal map: add normal_map = \"derive\" (or a file), or drop it",
            ));
        }
        let texture_filter = self.filter(&k("texture_filter"), m.texture_filter.as_deref())?;
        if m.texture_filter.is_some() && !has_albedo {
            return Err(self.err(
                k("texture_filter"),
                "has no effect without an albedo texture: add albedo = \"…png\", or drop it",
            ));
        }
        Ok((normal_filter, texture_filter))
    }

    /// The numbers every material has: shininess, height scale, midlevel, normal scale.
    fn material_numbers(&self, name: &str, m: &FileMaterial) -> Result<(), SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        if !(m.shininess >= 1.0 && m.shininess <= 10000.0) {
            return Err(self.err(k("shininess"), format!("{} is outside 1..=10000", m.shininess)));
        }
        if !m.height_scale.is_finite() {
            return Err(self.err(k("height_scale"), "must be a finite number of metres"));
        }
        if !m.midlevel.is_finite() {
            return Err(self.err(k("midlevel"), "must be finite"));
        }
        if !(m.normal_scale.is_finite()) {
            return Err(self.err(k("normal_scale"), "must be finite"));
        }
        Ok(())
    }

    /// `normal_map`: none, derived from the height map, or a file.
    fn normal_source(&self, name: &str, m: &FileMaterial, has_height: bool) -> Result<NormalSource, SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        Ok(match &m.normal_map {
            None => NormalSource::None,
            Some(FileNormalMap::Name(s)) if s == "none" => NormalSource::None,
            Some(FileNormalMap::Name(s)) if s == "derive" => {
                if !has_height {
                    return Err(self.err(
                        k("normal_map"),
                        "\"derive\" needs a height map; add `height = \"…png\"`",
                    ));
                }
                NormalSource::Derive
            }
            Some(FileNormalMap::Name(p)) => NormalSource::File(self.path(&k("normal_map"), p)?),
        })
    }

    /// `normal_space`, `normal_kernel`, `normal_strength`, `normal_map_size`, `normal_bits`.
    fn normal_options(&self, name: &str, m: &FileMaterial) -> Result<(NormalMap, Kernel, Strength), SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        let normal_space = match m.normal_space.as_deref() {
            None => NormalMap::Tangent,
            Some(s) => self.choice(
                &k("normal_space"),
                s,
                &[("tangent", NormalMap::Tangent), ("object", NormalMap::Object)],
            )?,
        };
        let normal_kernel = match m.normal_kernel.as_deref() {
            None => Kernel::Sobel,
            Some(s) => s.parse().map_err(|_| {
                self.err(
                    k("normal_kernel"),
                    format!("{s:?} is not one of central, sobel, scharr, prewitt, sobel5"),
                )
            })?,
        };
        let normal_strength = match &m.normal_strength {
            None => Strength::Auto,
            Some(FileStrength::Auto(s)) if s == "auto" => Strength::Auto,
            Some(FileStrength::Auto(s)) => {
                return Err(self.err(k("normal_strength"), format!("{s:?} is neither \"auto\" nor a number")))
            }
            Some(FileStrength::Number(v)) => {
                if !(v.is_finite() && *v >= 0.0 && *v <= tessera_normalmap::MAX_STRENGTH) {
                    return Err(self.err(k("normal_strength"), format!("{v} must be a finite number in 0..=1e9")));
                }
                Strength::Value(*v)
            }
        };
        if let Some(s) = m.normal_map_size {
            if !(1..=16384).contains(&s) {
                return Err(self.err(k("normal_map_size"), format!("{s} is outside 1..=16384")));
            }
        }
        if m.normal_bits != 8 && m.normal_bits != 16 {
            return Err(self.err(k("normal_bits"), format!("{} must be 8 or 16", m.normal_bits)));
        }
        Ok((normal_space, normal_kernel, normal_strength))
    }

    /// A texture filter key (`normal_filter`, `texture_filter`; default anisotropic ×16).
    fn filter(&self, key: &str, v: Option<&str>) -> Result<tessera_vk::conv::Filter, SceneError> {
        use tessera_vk::conv::Filter;
        match v {
            None => Ok(Filter::Anisotropic(16)),
            Some(f) => self.choice(
                key,
                f,
                &[
                    ("nearest", Filter::Nearest),
                    ("bilinear", Filter::Bilinear),
                    ("trilinear", Filter::Trilinear),
                    ("anisotropic4", Filter::Anisotropic(4)),
                    ("anisotropic16", Filter::Anisotropic(16)),
                ],
            ),
        }
    }
}
