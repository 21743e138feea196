//! Textures: decoding, height maps, deriving normal maps (and baking them to object space), and
//! staging their uploads.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};
use tessera_mesh::{tangents, Mesh};
use tessera_normalmap::{mips, Edge, HeightMap, HeightSamples, Limits, NormalOptions};
use tessera_vk::{AddressMode, Image, TextureFormat, Uploads};

use super::materials::{MatDesc, NormalDesc, TexSrc};
use crate::scene::Strength;
use crate::{Error, Result};

/// Decodes a texture's file or embedded bytes (one clear error naming it, and `owner`, the
/// material that uses it, when that fails). Both are refused over `limits` from their header,
/// before any texel is decoded.
pub fn decode_image(owner: &str, src: &TexSrc, limits: Limits) -> Result<image::DynamicImage> {
    match src {
        // Scene paths are checked when the scene is read; a glTF file's image URIs only here.
        TexSrc::File(p) if !p.is_file() => Err(Error::Input(format!(
            "{owner}: image {} does not exist; keep the images beside the file that names them",
            p.display()
        ))),
        TexSrc::File(p) => tessera_normalmap::LoadedImage::open(p, limits)
            .map(|l| l.image)
            .map_err(Error::from),
        TexSrc::Bytes(b, name) => decode_embedded(b, name, limits),
        TexSrc::SpecGloss(s) => super::spec_gloss::decode(owner, s, limits),
    }
}

/// An embedded image, its header checked against `limits` first.
fn decode_embedded(bytes: &[u8], name: &str, limits: Limits) -> Result<image::DynamicImage> {
    let bad = |e: &dyn std::fmt::Display| Error::Input(format!("{name}: cannot decode embedded image: {e}"));
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(&e))?;
    let (w, h) = reader.into_dimensions().map_err(|e| bad(&e))?;
    let texels = w as u64 * h as u64;
    if texels > limits.max_texels || w.max(h) > limits.max_dimension {
        return Err(Error::Input(format!(
            "{name}: {}",
            crate::scene::Budget::over(
                "max_texels",
                &format!("the embedded image ({w}x{h}): its texel count"),
                texels,
                limits.max_texels
            )
        )));
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(&e))?;
    reader.no_limits();
    reader.decode().map_err(|e| bad(&e))
}

/// Images decoded ahead of the material loop, in parallel (rayon); a miss decodes on the spot.
#[derive(Default)]
pub struct Decoded {
    images: HashMap<TexSrc, Result<Arc<image::DynamicImage>>>,
    limits: Limits,
    /// Milliseconds spent building mip chains (the rest of "load" is decoding and staging).
    pub mips_ms: f64,
}

impl Decoded {
    /// Decodes `wanted` (owner for messages, source) in parallel; duplicates are decoded once.
    pub fn all(wanted: &[(String, TexSrc)], limits: Limits) -> Decoded {
        use rayon::prelude::*;
        let mut unique: Vec<&(String, TexSrc)> = Vec::new();
        for w in wanted {
            if !unique.iter().any(|u| u.1 == w.1) {
                unique.push(w);
            }
        }
        let images = unique
            .par_iter()
            .map(|(owner, src)| (src.clone(), decode_image(owner, src, limits).map(Arc::new)))
            .collect();
        Decoded {
            images,
            limits,
            mips_ms: 0.0,
        }
    }

    /// The image of `src` if it was decoded already (and decoded well).
    pub fn peek(&self, src: &TexSrc) -> Option<Arc<image::DynamicImage>> {
        self.images.get(src).and_then(|r| r.as_ref().ok().cloned())
    }

    /// The image of `src`: decoded already, or now.
    pub fn get(&mut self, owner: &str, src: &TexSrc) -> Result<Arc<image::DynamicImage>> {
        match self.images.remove(src) {
            Some(Ok(img)) => {
                self.images.insert(src.clone(), Ok(img.clone()));
                Ok(img)
            }
            Some(Err(e)) => Err(e),
            None => decode_image(owner, src, self.limits).map(Arc::new),
        }
    }
}

/// Loads a height map (luma of the linearised image; 16-bit stays 16-bit).
pub fn load_height(src: &TexSrc, limits: Limits) -> Result<HeightMap> {
    match src {
        TexSrc::File(p) => HeightMap::load(p, tessera_normalmap::Channel::Luma, false, limits).map_err(Error::from),
        TexSrc::Bytes(..) | TexSrc::SpecGloss(..) => {
            let img = decode_image(&src.name(), src, limits)?;
            HeightMap::from_image(&img, tessera_normalmap::Channel::Luma, false, Path::new(&src.name()))
                .map_err(Error::from)
        }
    }
}

/// Box-resamples a height map to `size × size` (for the normal-map resolution knob).
pub fn resample(h: &HeightMap, size: u32) -> HeightMap {
    if h.width() == size && h.height() == size {
        return h.clone();
    }
    let (w, hh) = (h.width() as f32, h.height() as f32);
    HeightMap::from_fn(size, size, |x, y| {
        // Average the source texels this target texel covers (at least one, bilinear when enlarging).
        let x0 = x as f32 * w / size as f32;
        let x1 = (x + 1) as f32 * w / size as f32;
        let y0 = y as f32 * hh / size as f32;
        let y1 = (y + 1) as f32 * hh / size as f32;
        if x1 - x0 <= 1.0 || y1 - y0 <= 1.0 {
            return h.sample_bilinear((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32, true);
        }
        let mut sum = 0.0;
        let mut n = 0.0;
        for sy in y0.floor() as u32..(y1.ceil() as u32).min(h.height()) {
            for sx in x0.floor() as u32..(x1.ceil() as u32).min(h.width()) {
                sum += h.get(sx, sy);
                n += 1.0;
            }
        }
        sum / n
    })
}

/// The height texture's levels: level 0 as stored (borrowed, not copied) and, with `mips`, a
/// 2×2 box-filtered chain down to 1×1 (odd sizes take the last row or column once more), each
/// level's rows in parallel.
pub fn height_texture_levels(h: &HeightMap, mips: bool) -> (TextureFormat, Vec<Cow<'_, [u8]>>) {
    fn halve<T: Copy + Into<u32> + Send + Sync>(
        prev: &[T],
        lw: u32,
        lh: u32,
        from: impl Fn(u32) -> T + Sync,
    ) -> Vec<T> {
        use rayon::prelude::*;
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let at = |x: u32, y: u32| prev[(y.min(lh - 1) * lw + x.min(lw - 1)) as usize].into();
        (0..nw as usize * nh as usize)
            .into_par_iter()
            .map(|i| {
                let (x, y) = ((i % nw as usize) as u32, (i / nw as usize) as u32);
                let s = at(2 * x, 2 * y) + at(2 * x + 1, 2 * y) + at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1);
                from((s + 2) / 4)
            })
            .collect()
    }
    fn chain<T: Copy + Into<u32> + Send + Sync + bytemuck::Pod>(
        w: u32,
        hh: u32,
        base: &[T],
        mips: bool,
        from: impl Fn(u32) -> T + Sync,
    ) -> Vec<Cow<'_, [u8]>> {
        let mut levels = vec![Cow::Borrowed(bytemuck::cast_slice(base))];
        let (mut lw, mut lh, mut prev) = (w, hh, Cow::Borrowed(base));
        while mips && (lw > 1 || lh > 1) {
            let next = halve(&prev, lw, lh, &from);
            levels.push(Cow::Owned(bytemuck::cast_slice(&next).to_vec()));
            (lw, lh, prev) = ((lw / 2).max(1), (lh / 2).max(1), Cow::Owned(next));
        }
        levels
    }
    let (w, hh) = (h.width(), h.height());
    match h.samples() {
        HeightSamples::U8(v) => (TextureFormat::R8Unorm, chain(w, hh, v, mips, |s| s as u8)),
        HeightSamples::U16(v) => (TextureFormat::R16Unorm, chain(w, hh, v, mips, |s| s as u16)),
    }
}

/// Converts a tangent-space normal map to object space for `mesh` by rasterising its triangles
/// in UV space; texels no triangle covers get the mesh's first normal.
pub fn bake_object_space(mesh: &Mesh, w: u32, h: u32, tangent: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let uncovered = mesh.normals.first().copied().unwrap_or(Vec3::Y).to_array();
    let mut out = vec![[f32::NAN; 3]; (w * h) as usize];
    let tan4 = |i: u32| {
        mesh.tangents
            .get(i as usize)
            .copied()
            .unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0))
    };
    for t in mesh.triangles() {
        let uv = t.map(|i| mesh.uvs[i as usize]);
        let px = uv.map(|u| Vec2::new(u.x * w as f32, u.y * h as f32));
        let area = (px[1] - px[0]).perp_dot(px[2] - px[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let lo = px[0].min(px[1]).min(px[2]).floor();
        let hi = px[0].max(px[1]).max(px[2]).ceil();
        for y in lo.y as i64..hi.y as i64 {
            for x in lo.x as i64..hi.x as i64 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let l = [
                    (px[1] - p).perp_dot(px[2] - p) / area,
                    (px[2] - p).perp_dot(px[0] - p) / area,
                    (px[0] - p).perp_dot(px[1] - p) / area,
                ];
                if l.iter().any(|&v| v < -1e-4) {
                    continue;
                }
                let mix = |f: &dyn Fn(u32) -> Vec3| f(t[0]) * l[0] + f(t[1]) * l[1] + f(t[2]) * l[2];
                let n = mix(&|i| mesh.normals[i as usize]).normalize_or(Vec3::Y);
                let tt = mix(&|i| tan4(i).truncate());
                let tt = (tt - n * n.dot(tt)).normalize_or(tangents::fallback_tangent(n));
                let b = n.cross(tt) * tan4(t[0]).w.signum();
                let (tx, ty) = (x.rem_euclid(w as i64) as u32, y.rem_euclid(h as i64) as u32);
                let ts = Vec3::from(tangent[(ty * w + tx) as usize]);
                out[(ty * w + tx) as usize] = (tt * ts.x + b * ts.y + n * ts.z).normalize_or(n).to_array();
            }
        }
    }
    for v in &mut out {
        if v[0].is_nan() {
            *v = uncovered;
        }
    }
    out
}

/// An image's texels written into `out` as RGBA8 (alpha 255 where it has none), rows in
/// parallel; formats other than 8-bit grey, RGB and RGBA go through `image`'s conversion.
fn rgba8_into(img: &image::DynamicImage, out: &mut [[u8; 4]]) {
    use image::DynamicImage as D;
    use rayon::prelude::*;
    let w = img.width() as usize;
    fn rows<const N: usize>(src: &[u8], w: usize, out: &mut [[u8; 4]], f: impl Fn(&[u8]) -> [u8; 4] + Sync) {
        out.par_chunks_mut(w)
            .zip(src.par_chunks(w * N))
            .for_each(|(o, i)| o.iter_mut().zip(i.chunks_exact(N)).for_each(|(o, p)| *o = f(p)));
    }
    match img {
        D::ImageRgba8(b) => rows::<4>(b.as_raw(), w, out, |p| [p[0], p[1], p[2], p[3]]),
        D::ImageRgb8(b) => rows::<3>(b.as_raw(), w, out, |p| [p[0], p[1], p[2], 255]),
        D::ImageLuma8(b) => rows::<1>(b.as_raw(), w, out, |p| [p[0], p[0], p[0], 255]),
        D::ImageLumaA8(b) => rows::<2>(b.as_raw(), w, out, |p| [p[0], p[0], p[0], p[1]]),
        other => out.copy_from_slice(bytemuck::cast_slice(other.to_rgba8().as_raw())),
    }
}

/// A staging level's bytes as texels of `T` (the staging memory is aligned for every format).
fn texels_mut<'a, T: bytemuck::Pod>(name: &str, level: &'a mut [u8]) -> Result<&'a mut [T]> {
    bytemuck::try_cast_slice_mut(level).map_err(|e| {
        Error::Vk(tessera_vk::Error::Invalid {
            what: format!("texture {name:?}'s staging memory"),
            why: format!("{e:?}"),
        })
    })
}

/// Every level of a staged texture as texels of `T`.
fn levels_mut<'a, T: bytemuck::Pod>(name: &str, levels: &'a mut [&mut [u8]]) -> Result<Vec<&'a mut [T]>> {
    levels.iter_mut().map(|l| texels_mut(name, l)).collect()
}

/// Uploads an 8-bit RGBA texture with its full mip chain, built by `chain` straight in the
/// staging memory from the decoded image.
fn upload_rgba8(
    up: &mut Uploads,
    dec: &mut Decoded,
    name: &str,
    src: &TexSrc,
    format: TextureFormat,
    chain: fn(u32, u32, &mut [&mut [[u8; 4]]]),
) -> Result<(Image, u64)> {
    let key = name.rsplit_once('.').map(|(k, _)| k).unwrap_or(name);
    let img = dec.get(key, src)?;
    let (w, h) = (img.width(), img.height());
    let sizes = mips::level_texels(w, h);
    let mut mips_ms = 0.0;
    let image = up.texture_with(name, format, w, h, sizes.len() as u32, |levels| -> Result<()> {
        let mut levels = levels_mut::<[u8; 4]>(name, levels)?;
        rgba8_into(&img, levels[0]);
        let t = std::time::Instant::now();
        chain(w, h, &mut levels);
        mips_ms = crate::ms_since(t);
        Ok(())
    })??;
    dec.mips_ms += mips_ms;
    Ok((image, sizes.iter().sum::<usize>() as u64 * 4))
}

/// Uploads a data texture (linear RGBA8: metallic-roughness, occlusion) with its mip chain.
pub fn upload_data(up: &mut Uploads, dec: &mut Decoded, name: &str, src: &TexSrc) -> Result<(Image, u64)> {
    upload_rgba8(
        up,
        dec,
        name,
        src,
        TextureFormat::Rgba8Unorm,
        mips::linear_rgba8_chain_into,
    )
}

/// Uploads a colour texture (sRGB, with its mip chain averaged in linear light) named `name`.
pub fn upload_color(up: &mut Uploads, dec: &mut Decoded, name: &str, src: &TexSrc) -> Result<(Image, u64)> {
    upload_rgba8(
        up,
        dec,
        name,
        src,
        TextureFormat::Rgba8Srgb,
        mips::srgb_rgba8_chain_into,
    )
}

/// The height map a derived normal map comes from (resampled to `normal_map_size`), the kernel's
/// options, and whether the relief is negative (carved: x and y flip).
fn derive_setup(
    m: &MatDesc,
    world_per_uv: Option<f32>,
    heights: &mut HeightCache,
    warnings: &mut Vec<String>,
) -> Result<(Arc<HeightMap>, NormalOptions, bool)> {
    let hm = cached_height(
        heights,
        m.height.as_ref().expect("validated: derive needs a height map"),
    )?;
    let hm = match m.normal_map_size {
        Some(s) => Arc::new(resample(&hm, s)),
        None => hm,
    };
    let strength = match m.strength {
        Strength::Value(v) => [v, v],
        Strength::Auto => match world_per_uv {
            // A texel spans world_per_uv / size metres along each axis.
            Some(wpu) if wpu > 0.0 => [hm.width(), hm.height()].map(|n| m.height_scale * n as f32 / wpu),
            _ => {
                warnings.push(format!(
                    "{}: normal_strength \"auto\" needs UV area; using height_scale alone",
                    m.key
                ));
                [m.height_scale; 2]
            }
        },
    };
    let opts = NormalOptions {
        kernel: m.kernel,
        strength: strength.map(f32::abs),
        edge: if m.address == AddressMode::Repeat {
            Edge::Wrap
        } else {
            Edge::Clamp
        },
        y_down: false,
    };
    Ok((hm, opts, strength[0] < 0.0))
}

/// Uploads a tangent-space normal map derived from the material's height map, made straight
/// in the staging memory in its texture format (RGBA8 or RGBA16: no f32 copy of the map), its
/// chain built from the encoded levels; read from and stored in `cache` where one is given.
/// The last value says whether the cache had it (`None` without a cache).
pub fn upload_derived_normal(
    up: &mut Uploads,
    m: &MatDesc,
    world_per_uv: Option<f32>,
    heights: &mut HeightCache,
    cache: Option<&Path>,
    warnings: &mut Vec<String>,
) -> Result<(Image, u64, Option<bool>)> {
    let (hm, opts, carve) = derive_setup(m, world_per_uv, heights, warnings)?;
    let (w, h) = (hm.width(), hm.height());
    let bits = if m.normal_bits == 16 { 16 } else { 8 };
    let (format, texel) = if bits == 16 {
        (TextureFormat::Rgba16Unorm, 8)
    } else {
        (TextureFormat::Rgba8Unorm, 4)
    };
    let cached = cache.map(|dir| (dir, super::derived_cache::key(&hm, &opts, carve, bits)));
    let sizes = mips::level_texels(w, h);
    let name = format!("{}.normal", m.key);
    let mut hit = None;
    let image = up.texture_with(&name, format, w, h, sizes.len() as u32, |levels| -> Result<()> {
        if let Some((dir, k)) = cached {
            let found = super::derived_cache::load_into(dir, k, w, h, bits, levels);
            hit = Some(found);
            if found {
                return Ok(());
            }
        }
        derive_into(&name, &hm, &opts, carve, bits, levels)?;
        if let Some((dir, k)) = cached {
            super::derived_cache::store(dir, k, w, h, bits, levels);
        }
        Ok(())
    })??;
    Ok((image, sizes.iter().sum::<usize>() as u64 * texel, hit))
}

/// The derived chain at `bits` (8 or 16) into `levels`, level 0 by the kernel.
fn derive_into(
    name: &str,
    hm: &HeightMap,
    opts: &NormalOptions,
    carve: bool,
    bits: u8,
    levels: &mut [&mut [u8]],
) -> Result<()> {
    use rayon::prelude::*;
    let (w, h) = (hm.width(), hm.height());
    // Carving flips x and y: the code of -c is 255 - code (65535 - code), ties aside.
    if bits == 16 {
        let mut l = levels_mut::<[u16; 4]>(name, levels)?;
        tessera_normalmap::normal_map_rgba16_into(hm, opts, l[0])?;
        if carve {
            l[0].par_iter_mut()
                .for_each(|p| [p[0], p[1]] = [65535 - p[0], 65535 - p[1]]);
        }
        mips::normal_chain_rgba16_into(w, h, &mut l);
    } else {
        let mut l = levels_mut::<[u8; 4]>(name, levels)?;
        tessera_normalmap::normal_map_rgba8_into(hm, opts, l[0])?;
        if carve {
            l[0].par_iter_mut()
                .for_each(|p| [p[0], p[1]] = [255 - p[0], 255 - p[1]]);
        }
        mips::normal_chain_rgba8_into(w, h, &mut l);
    }
    Ok(())
}

/// Uploads an 8-bit RGB or RGBA normal-map file at 8 bits, built in the staging memory: level 0
/// is each texel decoded, renormalised and re-encoded (alpha 255) exactly as the f32 path does,
/// and the chain comes from the encoded levels ([`mips::normal_chain_rgba8_into`]), with no f32
/// copy of the map. `None` for other files and depths, which take the f32 path
/// ([`normal_vectors`], [`upload_normal_map`]).
pub fn upload_normal_file_rgba8(
    up: &mut Uploads,
    dec: &mut Decoded,
    m: &MatDesc,
    warnings: &mut Vec<String>,
) -> Result<Option<(Image, u64)>> {
    use rayon::prelude::*;
    let NormalDesc::Map(src) = &m.normal else {
        return Ok(None);
    };
    if m.normal_bits == 16 {
        return Ok(None);
    }
    let img = dec.get(&m.key, src)?;
    let (raw, n) = match &*img {
        image::DynamicImage::ImageRgb8(b) => (b.as_raw(), 3),
        image::DynamicImage::ImageRgba8(b) => (b.as_raw(), 4),
        _ => return Ok(None),
    };
    let (w, h) = (img.width(), img.height());
    if raw.par_chunks_exact(n).all(|p| p[0] == p[1] && p[1] == p[2]) {
        return Err(grey_normal_map(m, src));
    }
    let sizes = mips::level_texels(w, h);
    let name = format!("{}.normal", m.key);
    let mut flat = 0;
    let image = up.texture_with(
        &name,
        TextureFormat::Rgba8Unorm,
        w,
        h,
        sizes.len() as u32,
        |levels| -> Result<()> {
            let mut l = levels_mut::<[u8; 4]>(&name, levels)?;
            flat = l[0]
                .par_chunks_mut(w as usize)
                .zip(raw.par_chunks(w as usize * n))
                .map(|(out, row)| {
                    let mut flat = 0;
                    for (o, p) in out.iter_mut().zip(row.chunks_exact(n)) {
                        let ([nx, ny, nz], f) = decode_normal_code([p[0], p[1], p[2]]);
                        flat += f as usize;
                        let [r, g, b] = tessera_normalmap::encode_rgb8(mips::renormalise([nx, ny, nz]));
                        *o = [r, g, b, 255];
                    }
                    flat
                })
                .sum();
            mips::normal_chain_rgba8_into(w, h, &mut l);
            Ok(())
        },
    )??;
    warn_flat(m, src, flat, w as u64 * h as u64, warnings);
    Ok(Some((image, sizes.iter().sum::<usize>() as u64 * 4)))
}

/// One 8-bit texel as [`tessera_normalmap::decode_normal_texels`] reads it (through `[0, 1]`),
/// and whether it was read as flat.
fn decode_normal_code(c: [u8; 3]) -> ([f32; 3], bool) {
    match tessera_normalmap::decode_normal_texel(c.map(|v| v as f32 / 255.0)) {
        Some(n) => (n, false),
        None => ([0.0, 0.0, 1.0], true),
    }
}

/// A grey image given as a normal map: almost surely a height map.
fn grey_normal_map(m: &MatDesc, src: &TexSrc) -> Error {
    Error::Input(format!(
        "{}.normal_map: {} is grey (R = G = B in every texel), so it looks like a height map; use `height = \"…\"` with normal_map = \"derive\"",
        m.key,
        src.name()
    ))
}

/// The warning for texels of (almost) no length, read as flat.
fn warn_flat(m: &MatDesc, src: &TexSrc, flat: usize, texels: u64, warnings: &mut Vec<String>) {
    if flat > 0 {
        warnings.push(format!(
            "{}.normal_map: {flat} of {texels} texels of {} have (almost) no length (such as RGB 128, 128, 128) and are read as flat (0, 0, 1)",
            m.key,
            src.name()
        ));
    }
}

/// A material's tangent-space normals: derived from its height map, or decoded from its file.
pub fn normal_vectors(
    m: &MatDesc,
    world_per_uv: Option<f32>,
    heights: &mut HeightCache,
    dec: &mut Decoded,
    warnings: &mut Vec<String>,
) -> Result<(u32, u32, Vec<[f32; 3]>)> {
    match &m.normal {
        NormalDesc::Derive => {
            let (hm, opts, carve) = derive_setup(m, world_per_uv, heights, warnings)?;
            let mut n = tessera_normalmap::normal_map_f32(&hm, &opts)?;
            if carve {
                n.iter_mut().for_each(|v| {
                    v[0] = -v[0];
                    v[1] = -v[1];
                });
            }
            Ok((hm.width(), hm.height(), n))
        }
        NormalDesc::Map(src) => {
            let img = dec.get(&m.key, src)?.to_rgb32f();
            let (w, h) = img.dimensions();
            // A grey image (R = G = B everywhere) is no normal map: its "normals" all lie along
            // (1, 1, 1) or point away from the surface. It is almost surely a height map.
            if img.pixels().all(|p| p.0[0] == p.0[1] && p.0[1] == p.0[2]) {
                return Err(grey_normal_map(m, src));
            }
            let (normals, flat) = tessera_normalmap::decode_normal_texels(img.pixels().map(|p| p.0));
            warn_flat(m, src, flat, w as u64 * h as u64, warnings);
            Ok((w, h, normals))
        }
        NormalDesc::None => unreachable!("only materials with a normal map get here"),
    }
}

/// Builds the renormalised mip chain of `normals` and uploads it as 8- or 16-bit UNORM.
pub fn upload_normal_map(
    up: &mut Uploads,
    m: &MatDesc,
    w: u32,
    h: u32,
    normals: Vec<[f32; 3]>,
) -> Result<(Image, u64)> {
    // Alpha: each level's mean unit-normal length, for Toksvig's specular anti-aliasing.
    let lengths = mips::mean_lengths(w, h, &normals);
    let chain = mips::normal_chain(w, h, normals);
    let name = format!("{}.normal", m.key);
    if m.normal_bits == 16 {
        let mut levels = mips::encode_chain_rgba16(&chain);
        mips::set_alpha_rgba16(&mut levels, &lengths);
        let bytes: Vec<&[u8]> = levels.iter().map(|l| bytemuck::cast_slice::<u16, u8>(l)).collect();
        let total = bytes.iter().map(|b| b.len() as u64).sum();
        Ok((up.texture(&name, TextureFormat::Rgba16Unorm, w, h, &bytes)?, total))
    } else {
        let mut levels = mips::encode_chain_rgba8(&chain);
        mips::set_alpha_rgba8(&mut levels, &lengths);
        let bytes: Vec<&[u8]> = levels.iter().map(|l| &l[..]).collect();
        let total = bytes.iter().map(|b| b.len() as u64).sum();
        Ok((up.texture(&name, TextureFormat::Rgba8Unorm, w, h, &bytes)?, total))
    }
}

/// Height maps loaded once per source for the whole preparation, each within the budget's
/// image limits.
pub struct HeightCache {
    maps: HashMap<TexSrc, Arc<HeightMap>>,
    limits: Limits,
}

impl HeightCache {
    pub fn new(limits: Limits) -> Self {
        HeightCache {
            maps: HashMap::new(),
            limits,
        }
    }

    /// Makes the height map of `src` from an image decoded already (an albedo that is also the
    /// height map), so the file is not decoded twice.
    pub fn prime(&mut self, src: &TexSrc, img: &image::DynamicImage) -> Result<()> {
        if !self.maps.contains_key(src) {
            let h = HeightMap::from_image(img, tessera_normalmap::Channel::Luma, false, Path::new(&src.name()))?;
            self.maps.insert(src.clone(), Arc::new(h));
        }
        Ok(())
    }

    /// The image limits every texture of this preparation is held to.
    pub fn limits(&self) -> Limits {
        self.limits
    }
}

/// The height map of `src`, loaded on first use.
pub fn cached_height(cache: &mut HeightCache, src: &TexSrc) -> Result<Arc<HeightMap>> {
    if let Some(h) = cache.maps.get(src) {
        return Ok(h.clone());
    }
    let h = Arc::new(load_height(src, cache.limits)?);
    cache.maps.insert(src.clone(), h.clone());
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn height_mips_box_filter_down_to_one_texel() {
        let h = HeightMap::from_u8(4, 2, vec![0, 4, 8, 12, 4, 8, 12, 16]).unwrap();
        let (fmt, levels) = height_texture_levels(&h, true);
        assert_eq!(fmt, TextureFormat::R8Unorm);
        assert_eq!(levels.len(), 3, "4×2, 2×1, 1×1");
        assert_eq!(&levels[1][..], &[4, 12]);
        assert_eq!(&levels[2][..], &[8]);
        let (_, one) = height_texture_levels(&h, false);
        assert_eq!(one.len(), 1);
        // 16-bit stays 16-bit, two bytes a texel at every level.
        let h16 = HeightMap::from_u16(3, 3, vec![0, 100, 200, 300, 400, 500, 600, 700, 65535]).unwrap();
        let (fmt, levels) = height_texture_levels(&h16, true);
        assert_eq!(fmt, TextureFormat::R16Unorm);
        assert_eq!(levels.iter().map(|l| l.len()).collect::<Vec<_>>(), vec![18, 2]);
    }
}
