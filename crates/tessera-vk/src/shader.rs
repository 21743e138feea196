//! SPIR-V out of a build script's table of embedded shaders, by name.

use std::io::Cursor;

use crate::{Error, Result};

/// The words of shader `name` in `table` (`(name, bytes)` pairs as build.rs embeds them).
pub fn spirv_words(table: &[(&str, &[u8])], name: &str) -> Result<Vec<u32>> {
    let bytes = table
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, b)| *b)
        .ok_or_else(|| Error::MissingShader(name.into()))?;
    ash::util::read_spv(&mut Cursor::new(bytes)).map_err(|e| Error::BadSpirv {
        name: name.into(),
        why: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_missing_and_the_malformed_shader() {
        // The SPIR-V magic number, little-endian, then one more word.
        let good: &[u8] = &[0x03, 0x02, 0x23, 0x07, 0, 0, 0, 0];
        let table: &[(&str, &[u8])] = &[("a.vert", good), ("b.frag", &[1, 2, 3])];
        assert_eq!(spirv_words(table, "a.vert").unwrap(), vec![0x0723_0203, 0]);
        let missing = spirv_words(table, "c.comp").unwrap_err().to_string();
        assert!(missing.contains("\"c.comp\""), "{missing}");
        let bad = spirv_words(table, "b.frag").unwrap_err().to_string();
        assert!(bad.contains("\"b.frag\"") && bad.contains("not SPIR-V"), "{bad}");
    }
}
