//! Normal maps on their way to the GPU: derived from a height map or read from a file, each
//! built straight in the staging memory where it can be, the f32 path where it cannot (16-bit
//! output from 8-bit files, other formats, object space baked from a derived map).

use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};
use tessera_mesh::{tangents, Mesh};
use tessera_normalmap::{mips, Edge, HeightMap, NormalOptions};
use tessera_vk::{AddressMode, Image, TextureFormat, Uploads};

use super::materials::{MatDesc, NormalDesc};
use super::texture::convert::resample;
use super::texture::TexSrc;
use super::texture::{cached_height, levels_mut, Decoded, HeightCache};
use crate::scene::Strength;
use crate::{Error, Result};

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
    Error::GreyNormalMap {
        material: m.key.clone(),
        image: src.name(),
    }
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
