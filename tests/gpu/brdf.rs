//! The glTF metallic-roughness BRDF on the GPU equals the CPU's (`tessera::brdf`, itself held
//! to the specification's formulas by its unit tests): a quad facing the camera, lit head-on by
//! a directional light under a uniform environment, rendered to RGBA32F, against
//! `brdf::light + brdf::environment` for dielectrics and metals, smooth and rough.

use crate::common;

use common::{parse, Gpu};
use glam::Vec3;
use tessera::{Pixels, RenderOptions};
use tessera_vk::ColorFormat;

#[test]
fn the_shader_computes_the_cpu_brdf() {
    let mut gpu = Gpu::new();
    let (env, e) = (Vec3::splat(0.1), Vec3::new(2.0, 1.8, 1.6));
    let cases = [
        (Vec3::new(0.8, 0.3, 0.2), 0.0f32, 0.5f32),
        (Vec3::new(1.0, 0.77, 0.34), 1.0, 0.3),
        (Vec3::new(0.5, 0.5, 0.5), 0.0, 1.0),
        (Vec3::new(0.9, 0.9, 0.9), 0.5, 0.08),
    ];
    for (c, metallic, roughness) in cases {
        let s = parse(&format!(
            r#"[render]
width = 16
height = 16
ambient = [{a}, {a}, {a}]
[camera]
position = [0, 0, 2]
target = [0, 0, 0]
[[lights]]
type = "directional"
direction = [0, 0, -1]
color = [1.0, 0.9, 0.8]
intensity = 2.0
[materials.m]
diffuse = [{}, {}, {}]
metallic = {metallic}
roughness = {roughness}
[[objects]]
mesh = "quad"
size = [4, 4]
rotation_deg = [90, 0, 0]
material = "m"
shading = "pbr"
"#,
            c.x,
            c.y,
            c.z,
            a = env.x
        ));
        let f = gpu.render(
            &s,
            &RenderOptions {
                format: ColorFormat::Rgba32Float,
                ..Default::default()
            },
        );
        assert!(f.stats.objects[0].effects.contains(&"pbr".to_string()));
        let Pixels::Float(img) = &f.pixels else { panic!() };
        let p = img.get_pixel(8, 8).0;
        let got = Vec3::new(p[0], p[1], p[2]);
        // Pixel (8, 8)'s centre lies half a pixel right of and below the image centre: on the
        // quad (z = 0) at x = 0.5/8 · tan(22.5°) · 2 m, y = −x; the light arrives along +Z.
        let off = 0.5 / 8.0 * (22.5f32).to_radians().tan() * 2.0;
        let v = (Vec3::new(0.0, 0.0, 2.0) - Vec3::new(off, -off, 0.0)).normalize();
        let n = Vec3::Z;
        let want = tessera::brdf::light(n, n, v, c, metallic, roughness.max(0.03), e)
            + tessera::brdf::environment(n, v, c, metallic, roughness.max(0.03), env);
        let err = ((got - want) / want).abs().max_element();
        println!("base {c} metallic {metallic} roughness {roughness}: GPU {got}, CPU {want}, relative {err:.2e}");
        assert!(err < 1e-3, "GPU {got} against CPU {want}");
    }
    gpu.finish();
}

/// The same under a sky/ground hemisphere, on a quad tilted 30° toward the sky so that both
/// halves show: the GPU against `brdf::light + brdf::environment_hemisphere`, and the Phong term's
/// ambient against the hemisphere's irradiance.
#[test]
fn the_shader_computes_the_cpu_hemisphere_environment() {
    let mut gpu = Gpu::new();
    let (sky, ground, e) = (
        Vec3::new(0.3, 0.35, 0.4),
        Vec3::new(0.05, 0.04, 0.02),
        Vec3::new(2.0, 1.8, 1.6),
    );
    let tilt = 60.0f32.to_radians();
    // rotation_deg [60, 0, 0] turns the quad's +Y normal to (0, cos 60°, sin 60°).
    let n = Vec3::new(0.0, tilt.cos(), tilt.sin());
    let eye = Vec3::new(0.0, 0.0, 2.0);
    let off = 0.5 / 8.0 * (22.5f32).to_radians().tan() * 2.0;
    let d = Vec3::new(off, -off, -2.0);
    let p = eye + d * (-eye.dot(n) / d.dot(n));
    let v = (eye - p).normalize();
    // A flat height map: its derived 16-bit tangent-space map must shade like the vertex
    // normal, so world up reaches the tangent-space variant (v_up_ts) intact.
    let dir = tempfile::tempdir().unwrap();
    let flat = dir.path().join("flat.png");
    image::GrayImage::from_pixel(8, 8, image::Luma([128]))
        .save(&flat)
        .unwrap();
    let mapped = format!(
        "height = {:?}\nnormal_map = \"derive\"\nnormal_bits = 16\n",
        flat.display().to_string()
    );
    for (c, metallic, roughness, shading, extra) in [
        (Vec3::new(0.8, 0.3, 0.2), 0.0f32, 0.5f32, "pbr", ""),
        (Vec3::new(1.0, 0.77, 0.34), 1.0, 0.3, "pbr", ""),
        (Vec3::new(0.5, 0.5, 0.5), 0.0, 1.0, "pbr", ""),
        (Vec3::new(0.6, 0.5, 0.4), 0.0, 0.5, "phong", ""),
        (Vec3::new(0.6, 0.5, 0.4), 0.0, 0.5, "phong", mapped.as_str()),
        (Vec3::new(0.8, 0.3, 0.2), 0.0, 0.5, "pbr", mapped.as_str()),
    ] {
        let s = parse(&format!(
            r#"[render]
width = 16
height = 16
ambient = [{}, {}, {}]
ambient_ground = [{}, {}, {}]
[camera]
position = [0, 0, 2]
target = [0, 0, 0]
[[lights]]
type = "directional"
direction = [0, 0, -1]
color = [1.0, 0.9, 0.8]
intensity = 2.0
[materials.m]
diffuse = [{}, {}, {}]
ambient = [{}, {}, {}]
specular = [0, 0, 0]
metallic = {metallic}
roughness = {roughness}
{extra}
[[objects]]
mesh = "quad"
size = [4, 4]
rotation_deg = [60, 0, 0]
material = "m"
shading = "{shading}"
"#,
            sky.x, sky.y, sky.z, ground.x, ground.y, ground.z, c.x, c.y, c.z, c.x, c.y, c.z
        ));
        let f = gpu.render(
            &s,
            &RenderOptions {
                format: ColorFormat::Rgba32Float,
                ..Default::default()
            },
        );
        let mapped = f.stats.objects[0].effects.contains(&"normal_map_tangent".to_string());
        assert_eq!(mapped, !extra.is_empty());
        let Pixels::Float(img) = &f.pixels else { panic!() };
        let px = img.get_pixel(8, 8).0;
        let got = Vec3::new(px[0], px[1], px[2]);
        let l = Vec3::Z;
        let want = if shading == "pbr" {
            tessera::brdf::light(n, l, v, c, metallic, roughness, e)
                + tessera::brdf::environment_hemisphere(n, v, c, metallic, roughness, sky, ground)
        } else {
            // Phong: max(n·l, 0) s_d m_d + E(n)/π m_a, with no specular.
            n.dot(l).max(0.0) * e * c + tessera::brdf::hemisphere(n.y, 1.0, sky, ground) * c
        };
        let err = ((got - want) / want).abs().max_element();
        let what = if mapped { " (tangent-space map)" } else { "" };
        println!("{shading}{what} base {c} metallic {metallic} roughness {roughness}: GPU {got}, CPU {want}, relative {err:.2e}");
        assert!(err < 1e-3, "GPU {got} against CPU {want}");
    }
    gpu.finish();
}
