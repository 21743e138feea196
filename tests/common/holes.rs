//! The hole check shared by the watertightness tests: an unlit, pure-green plane under a
//! displaced surface and a magenta background, so that any green pixel is a hole through the
//! surface, however wide, and magenta shows where the surface is not.

/// The hole marker's colour.
pub const GREEN: [u8; 3] = [0, 255, 0];
/// The background the hole-check scenes clear to.
pub const MAGENTA: [u8; 3] = [255, 0, 255];

/// Pixels of exactly `rgb`.
pub fn count(img: &image::RgbaImage, rgb: [u8; 3]) -> usize {
    img.pixels().filter(|p| p.0[..3] == rgb).count()
}

/// Holes through the surface: the green plane under it shows.
pub fn holes(img: &image::RgbaImage) -> usize {
    count(img, GREEN)
}

/// Background (magenta) pixels.
pub fn background(img: &image::RgbaImage) -> usize {
    count(img, MAGENTA)
}

/// Scene TOML for the marker: a `material = "hole_marker"` grid of `size` × `size` at height `y`
/// (a little smaller than the surface above it, so that it never peeks out at its edges).
pub fn marker_plane(size: f32, y: f32) -> String {
    format!(
        r#"
[materials.hole_marker]
diffuse = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
specular = [0.0, 0.0, 0.0]
emissive = [0.0, 1.0, 0.0]
[[objects]]
mesh = "grid"
size = [{size}, {size}]
material = "hole_marker"
translation = [0.0, {y}, 0.0]
"#
    )
}
