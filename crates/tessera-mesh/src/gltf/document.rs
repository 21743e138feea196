//! glTF import, the file itself: reading it within its limits, the checks that keep the gltf
//! crate from panicking on hostile files, and [`Source`], the file with its buffers that every
//! accessor read goes through.

use std::path::Path;

use super::SUPPORTED_REQUIRED;
use crate::error::{Error, Result};

/// The file being imported and its loaded buffers: what reading any accessor needs.
pub(crate) struct Source<'a> {
    pub(crate) path: &'a Path,
    pub(crate) buffers: &'a [gltf::buffer::Data],
}

impl Source<'_> {
    pub(crate) fn prim_err(&self, where_: &str, msg: impl Into<String>) -> Error {
        Error::Primitive {
            path: self.path.to_path_buf(),
            where_: where_.into(),
            msg: msg.into(),
        }
    }

    /// Checks that an accessor's bytes lie inside its view and its view inside its buffer.
    pub(crate) fn check_accessor(&self, where_: &str, name: &str, a: &gltf::Accessor<'_>) -> Result<()> {
        let check_view = |view: &gltf::buffer::View<'_>, need: usize| -> Result<()> {
            let buf = view.buffer();
            let data_len = self.buffers.get(buf.index()).map(|d| d.len()).unwrap_or(0);
            let end = view.offset().checked_add(view.length());
            if end.is_none_or(|e| e > data_len.min(buf.length())) {
                return Err(self.prim_err(
                    where_,
                    format!(
                        "{name}: buffer view {} (bytes {}..{}) lies outside buffer {} of {} bytes",
                        view.index(),
                        view.offset(),
                        view.offset() + view.length(),
                        buf.index(),
                        data_len
                    ),
                ));
            }
            if need > view.length() {
                return Err(self.prim_err(
                    where_,
                    format!(
                        "{name}: accessor {} needs {need} bytes but buffer view {} has {}",
                        a.index(),
                        view.index(),
                        view.length()
                    ),
                ));
            }
            Ok(())
        };
        let elem = a.size();
        if a.count() == 0 {
            return Err(self.prim_err(where_, format!("{name}: accessor {} is empty", a.index())));
        }
        if let Some(view) = a.view() {
            let stride = view.stride().unwrap_or(elem);
            let need = a
                .offset()
                .checked_add((a.count() - 1).saturating_mul(stride))
                .and_then(|v| v.checked_add(elem))
                .unwrap_or(usize::MAX);
            check_view(&view, need)?;
        }
        if let Some(sp) = a.sparse() {
            let n = sp.count();
            let iv = sp.indices().view();
            let isz = match sp.indices().index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            check_view(&iv, sp.indices().offset() + n * isz)?;
            check_view(&sp.values().view(), sp.values().offset() + n * elem)?;
        }
        Ok(())
    }
}

pub(crate) fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(&s[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// For GLB bytes (`glTF` magic): the header's total length must cover the header itself and
/// fit in the file. Anything else passes (it is JSON, checked by the parser).
pub fn check_glb_header(bytes: &[u8]) -> std::result::Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let declared = bytes
        .get(8..12)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .unwrap_or(0);
    if declared < 12 || declared > bytes.len() {
        return Err(format!(
            "the GLB header gives a length of {declared} bytes but the file has {}; the file is truncated or corrupt",
            bytes.len()
        ));
    }
    Ok(())
}

/// Parses and validates a glTF or GLB file's bytes, after the checks that keep the gltf crate
/// from panicking on hostile files (each found by fuzzing) and the required-extension check.
pub(crate) fn open_document(path: &Path, bytes: &[u8]) -> Result<(gltf::Document, Option<Vec<u8>>)> {
    let gltf_err = |e: gltf::Error| Error::Gltf {
        path: path.to_path_buf(),
        // One "not valid glTF:" is enough (the gltf crate says "invalid glTF:" again).
        msg: e.to_string().trim_start_matches("invalid glTF: ").to_string(),
    };
    // The gltf crate subtracts 12 from a GLB header's length unchecked (an overflow panic in
    // debug builds, found by the fuzz target `gltf_import` on a fresh machine).
    if let Err(msg) = check_glb_header(bytes) {
        return Err(Error::Gltf {
            path: path.to_path_buf(),
            msg,
        });
    }
    // Required extensions first, before validation reports them as "invalid glTF".
    if let Ok(raw) = gltf::Gltf::from_slice_without_validation(bytes) {
        // gltf-json's validation indexes the accessor of a primitive's POSITION without a
        // bounds check (a panic, found by the fuzz target `gltf_import`): check them first.
        let root = raw.document.as_json();
        for (mi, mesh) in root.meshes.iter().enumerate() {
            for (pi, prim) in mesh.primitives.iter().enumerate() {
                let refs = prim
                    .attributes
                    .values()
                    .map(|a| a.value())
                    .chain(prim.indices.iter().map(|a| a.value()));
                for a in refs {
                    if a >= root.accessors.len() {
                        return Err(Error::Gltf {
                            path: path.to_path_buf(),
                            msg: format!(
                                "mesh {mi} primitive {pi} refers to accessor {a}, but the file has {}",
                                root.accessors.len()
                            ),
                        });
                    }
                }
            }
        }
        // Likewise `Image::source` unwraps a missing URI, or a missing mimeType beside a bufferView.
        for (ii, img) in root.images.iter().enumerate() {
            let ok = match (&img.uri, &img.buffer_view) {
                (Some(_), None) => true,
                (None, Some(v)) => img.mime_type.is_some() && v.value() < root.buffer_views.len(),
                _ => false,
            };
            if !ok {
                return Err(Error::Gltf {
                    path: path.to_path_buf(),
                    msg: format!("image {ii} needs either a uri or a bufferView (of this file) with a mimeType"),
                });
            }
        }
        for ext in raw.document.extensions_required() {
            if !SUPPORTED_REQUIRED.contains(&ext) {
                return Err(Error::UnsupportedExtension {
                    path: path.to_path_buf(),
                    ext: ext.to_string(),
                });
            }
        }
    }
    // gltf-json's validation refuses required extensions it has no feature for, even those
    // Tessera reads itself (checked above): take them off the list, then validate.
    let gltf::Gltf { document, blob } = gltf::Gltf::from_slice_without_validation(bytes).map_err(gltf_err)?;
    let mut root = document.into_json();
    root.extensions_required.retain(|e| {
        !SUPPORTED_REQUIRED.contains(&e.as_str()) || gltf::json::extensions::ENABLED_EXTENSIONS.contains(&e.as_str())
    });
    let document = gltf::Document::from_json(root).map_err(gltf_err)?;
    super::graph::check(path, &document)?;
    Ok((document, blob))
}

/// The file's bytes, refused when larger than `max_file_bytes`.
pub(crate) fn read_bytes(path: &Path, max_file_bytes: u64) -> Result<Vec<u8>> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > max_file_bytes {
        return Err(Error::TooLarge {
            path: path.to_path_buf(),
            what: "file size in bytes",
            got: len,
            limit: max_file_bytes,
        });
    }
    std::fs::read(path).map_err(io)
}

/// The validated document of `path`, reading the JSON only (no buffers or images): what the
/// readers of node-placed things (lights, cameras) start from.
pub(crate) fn read_document(path: &Path, max_file_bytes: u64) -> Result<gltf::Document> {
    let bytes = read_bytes(path, max_file_bytes)?;
    Ok(open_document(path, &bytes)?.0)
}
