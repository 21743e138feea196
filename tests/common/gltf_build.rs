//! Writing small glTF files in tests: buffer views packed into one data-URI buffer.

use base64::Engine as _;

/// Little-endian bytes of a slice of plain numbers.
pub fn bytes<T: Copy>(v: &[T], put: impl Fn(T, &mut Vec<u8>)) -> Vec<u8> {
    let mut out = Vec::new();
    for &x in v {
        put(x, &mut out);
    }
    out
}

/// A glTF file from buffer views (bytes, optional stride) and the rest of its JSON.
pub fn gltf(views: &[(Vec<u8>, Option<usize>)], rest: &str) -> String {
    let mut buf = Vec::new();
    let mut view_json = Vec::new();
    for (b, stride) in views {
        while buf.len() % 4 != 0 {
            buf.push(0);
        }
        let s = stride.map(|s| format!(",\"byteStride\":{s}")).unwrap_or_default();
        view_json.push(format!(
            "{{\"buffer\":0,\"byteOffset\":{},\"byteLength\":{}{s}}}",
            buf.len(),
            b.len()
        ));
        buf.extend_from_slice(b);
    }
    let b64 = base64::engine::general_purpose::STANDARD.encode(&buf);
    format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"buffers\":[{{\"byteLength\":{},\"uri\":\"data:application/octet-stream;base64,{b64}\"}}],\"bufferViews\":[{}],{rest}}}",
        buf.len(),
        view_json.join(",")
    )
}

pub const F32: fn(f32, &mut Vec<u8>) = |x, o| o.extend_from_slice(&x.to_le_bytes());
pub const U16: fn(u16, &mut Vec<u8>) = |x, o| o.extend_from_slice(&x.to_le_bytes());
