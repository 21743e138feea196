//! Reading any glTF accessor as floats: every component type (`KHR_mesh_quantization` allows
//! bytes and shorts, normalised or not, for positions, normals, tangents and UVs; `COLOR_0` may be
//! normalised bytes or shorts), byte strides, and sparse substitution. Ranges are checked by
//! the caller (`Source::check_accessor`) before this runs; a range that still falls short reads as
//! an error, never a panic.

use gltf::accessor::{DataType, Dimensions};

use super::document::Source;
use crate::error::Result;

/// How many floats one element of `d` holds.
pub fn components(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

fn size_of(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// One component at `b`, as glTF reads it: normalised integers to [0, 1] (unsigned) or
/// [−1, 1] (signed, `max(c / MAX, −1)`), other integers as their value.
pub fn map_component(t: DataType, normalized: bool, b: &[u8]) -> f32 {
    match t {
        DataType::I8 => {
            let v = b[0] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = b[0] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

fn read_elements(
    data: &[u8],
    start: usize,
    stride: usize,
    count: usize,
    t: DataType,
    normalized: bool,
    n: usize,
) -> Option<Vec<f32>> {
    let cs = size_of(t);
    let mut out = Vec::with_capacity(count * n);
    for e in 0..count {
        let at = start.checked_add(e.checked_mul(stride)?)?;
        for c in 0..n {
            let o = at + c * cs;
            out.push(map_component(t, normalized, data.get(o..o + cs)?));
        }
    }
    Some(out)
}

/// The accessor's elements as `n = components(dimensions)` floats each, or `None` where a byte
/// range falls outside the data.
pub fn read_f32(a: &gltf::Accessor<'_>, buffers: &[gltf::buffer::Data]) -> Option<Vec<f32>> {
    let n = components(a.dimensions());
    let (t, norm) = (a.data_type(), a.normalized());
    let elem = size_of(t) * n;
    let mut out = match a.view() {
        Some(v) => {
            let data = buffers.get(v.buffer().index())?;
            let view = data.get(v.offset()..v.offset().checked_add(v.length())?)?;
            read_elements(view, a.offset(), v.stride().unwrap_or(elem), a.count(), t, norm, n)?
        }
        None => vec![0.0; a.count().checked_mul(n)?],
    };
    if let Some(sp) = a.sparse() {
        let iv = sp.indices().view();
        let idata = buffers.get(iv.buffer().index())?;
        let idata = idata.get(iv.offset()..iv.offset().checked_add(iv.length())?)?;
        let itype = match sp.indices().index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let indices = read_elements(
            idata,
            sp.indices().offset(),
            size_of(itype),
            sp.count(),
            itype,
            false,
            1,
        )?;
        let vv = sp.values().view();
        let vdata = buffers.get(vv.buffer().index())?;
        let vdata = vdata.get(vv.offset()..vv.offset().checked_add(vv.length())?)?;
        let values = read_elements(vdata, sp.values().offset(), elem, sp.count(), t, norm, n)?;
        for (k, &i) in indices.iter().enumerate() {
            let i = i as usize;
            out.get_mut(i * n..i * n + n)?
                .copy_from_slice(&values[k * n..k * n + n]);
        }
    }
    Some(out)
}

/// Reads attribute `name` as `n`-component floats (any component type).
pub(crate) fn read_attr(
    ctx: &Source<'_>,
    where_: &str,
    name: &str,
    a: &gltf::Accessor<'_>,
    n: &[usize],
) -> Result<Vec<f32>> {
    let have = components(a.dimensions());
    if !n.contains(&have) || a.dimensions() == gltf::accessor::Dimensions::Mat2 {
        return Err(ctx.prim_err(
            where_,
            format!("{name} is {:?}; glTF wants {n:?} components", a.dimensions()),
        ));
    }
    read_f32(a, ctx.buffers).ok_or_else(|| ctx.prim_err(where_, format!("{name} is not readable")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_follow_the_spec() {
        assert_eq!(map_component(DataType::U8, true, &[255]), 1.0);
        assert_eq!(map_component(DataType::U8, false, &[7]), 7.0);
        assert_eq!(map_component(DataType::I8, true, &[0x81]), -1.0);
        assert_eq!(map_component(DataType::I8, true, &[0x80]), -1.0, "−128 clamps to −1");
        assert_eq!(map_component(DataType::I16, true, &32767i16.to_le_bytes()), 1.0);
        assert_eq!(map_component(DataType::U16, true, &65535u16.to_le_bytes()), 1.0);
        assert_eq!(map_component(DataType::U16, false, &300u16.to_le_bytes()), 300.0);
        assert_eq!(map_component(DataType::F32, false, &1.5f32.to_le_bytes()), 1.5);
        assert_eq!(
            read_elements(&[1, 0, 2, 0, 9, 9, 3, 0, 4, 0], 0, 6, 2, DataType::U16, false, 2),
            Some(vec![1.0, 2.0, 3.0, 4.0])
        );
        assert_eq!(
            read_elements(&[1, 0], 0, 4, 2, DataType::U16, false, 1),
            None,
            "short data"
        );
    }
}
