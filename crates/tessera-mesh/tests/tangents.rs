//! Tangent frames on known surfaces, mirrored and degenerate inputs, random meshes and a real asset.

use std::path::PathBuf;

use glam::{Vec2, Vec3, Vec4};
use proptest::prelude::*;
use tessera_mesh::tangents::{self, compare, Method};
use tessera_mesh::{generate, Mesh, Submesh, Topology};

const METHODS: [Method; 2] = [Method::Lecture, Method::Mikktspace];

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
}

fn assert_frames(m: &Mesh, what: &str) {
    assert_eq!(m.tangents.len(), m.positions.len(), "{what}");
    for (i, (t, n)) in m.tangents.iter().zip(&m.normals).enumerate() {
        assert!(t.is_finite(), "{what}: tangent {i} {t:?}");
        assert!(t.w == 1.0 || t.w == -1.0, "{what}: w {}", t.w);
        assert!(
            (t.truncate().length() - 1.0).abs() < 1e-4,
            "{what}: |T| {}",
            t.truncate().length()
        );
        assert!(
            t.truncate().dot(n.normalize()).abs() < 1e-4,
            "{what}: T·N {}",
            t.truncate().dot(*n)
        );
    }
}

#[test]
fn plane_gives_exact_axes() {
    for method in METHODS {
        let mut m = generate::grid(Vec2::new(3.0, 2.0), [3, 2], Vec2::new(2.0, 1.0));
        m.tangents.clear();
        let r = tangents::generate(&mut m, method);
        assert_eq!(
            (r.split_vertices, r.degenerate_triangles, r.fallback_frames),
            (0, 0, 0),
            "{method:?}"
        );
        for t in &m.tangents {
            assert!((t.truncate() - Vec3::X).length() < 1e-6, "{method:?}: {t:?}");
            assert_eq!(t.w, 1.0);
            // B = w·cross(N, T) points to the image top, which lies toward −Z.
            assert!((Vec3::Y.cross(t.truncate()) * t.w - Vec3::NEG_Z).length() < 1e-6);
        }
    }
}

fn check_against_analytic(mut m: Mesh, keep: impl Fn(Vec3) -> bool, what: &str) {
    let analytic = m.tangents.clone();
    let positions = m.positions.clone();
    for method in METHODS {
        let mut g = m.clone();
        g.tangents.clear();
        let r = tangents::generate(&mut g, method);
        assert_frames(&g, what);
        let mut worst = 0.0f32;
        for (v, t) in g.tangents.iter().enumerate() {
            let src = r.source_vertex[v] as usize;
            if !keep(positions[src]) {
                continue;
            }
            let a = analytic[src];
            worst = worst.max(angle_deg(t.truncate(), a.truncate()));
            assert_eq!(t.w, a.w, "{what} {method:?}: handedness at vertex {src}");
        }
        assert!(worst <= 0.5, "{what} {method:?}: worst {worst}° from analytic ∂P/∂u");
    }
    m.tangents.clear();
}

#[test]
fn sphere_and_torus_match_analytic_tangents() {
    // The UV seam (u = 0 and u = 1) is split, so seam vertices see triangles on one side only and
    // lean by half a segment angle times sin(latitude); 400 segments keep that under 0.5°.
    // Away from the poles: |latitude| < 70°.
    let limit = 70f32.to_radians().sin();
    check_against_analytic(generate::uv_sphere(1.0, 400, 100), |p| p.y.abs() < limit, "sphere");
    check_against_analytic(generate::torus(1.0, 0.35, 400, 100), |_| true, "torus");
    check_against_analytic(generate::cylinder(0.5, 2.0, 400), |p| p.y.abs() < 0.99, "cylinder");
}

/// Two quads sharing the edge x = 0; the right one has its UVs mirrored in u, so the shared
/// vertices (same position, normal and UV) see both handednesses.
fn mirrored_pair() -> Mesh {
    let positions = vec![
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(-1.0, 0.0, 1.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
    ];
    let uvs = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(0.0, 0.0),
        Vec2::new(0.0, 1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ];
    Mesh {
        normals: vec![Vec3::Y; 6],
        positions,
        uvs,
        tangents: vec![],
        uvs1: vec![],
        colors: vec![],
        indices: vec![0, 3, 4, 0, 4, 1, 1, 4, 5, 1, 5, 2],
        topology: Topology::Triangles,
        submeshes: vec![Submesh {
            first_index: 0,
            index_count: 12,
            material: None,
        }],
    }
}

#[test]
fn mirrored_quads_get_opposite_handedness_and_split() {
    for method in METHODS {
        let mut m = mirrored_pair();
        let r = tangents::generate(&mut m, method);
        assert_frames(&m, "mirror");
        assert!(
            r.split_vertices >= 2,
            "{method:?}: shared mirror-line vertices must split: {r:?}"
        );
        // Left quad: T = +X, w = +1. Right quad (u mirrored): T = −X, and B still toward −Z, so w = −1.
        let left = m.tangents[0];
        let right = m.tangents[2];
        assert!((left.truncate() - Vec3::X).length() < 1e-5, "{method:?} {left:?}");
        assert!((right.truncate() + Vec3::X).length() < 1e-5, "{method:?} {right:?}");
        assert_eq!((left.w, right.w), (1.0, -1.0), "{method:?}");
        // Each triangle's corners agree on w after splitting: nothing was averaged across.
        for t in m.indices.chunks(3) {
            let w: Vec<f32> = t.iter().map(|&i| m.tangents[i as usize].w).collect();
            assert!(w.iter().all(|&x| x == w[0]), "{method:?}: mixed handedness in {t:?}");
        }
    }
}

#[test]
fn uv_seam_is_not_averaged_across() {
    // Two quads meet at x = 0 with a UV seam: the right quad's UVs are rotated 90°, so the seam
    // has two vertices per position and each side keeps its own tangent.
    let mut m = mirrored_pair();
    m.positions.extend([Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0)]);
    m.normals.extend([Vec3::Y; 2]);
    // Right quad vertices: 6 (x=0,z=0), 7 (x=0,z=1), 2 (x=1,z=0), 5 (x=1,z=1), rotated UVs: u along +Z.
    m.uvs[2] = Vec2::new(0.0, 0.0);
    m.uvs[5] = Vec2::new(1.0, 0.0);
    m.uvs.extend([Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0)]);
    m.indices = vec![0, 3, 4, 0, 4, 1, 6, 7, 5, 6, 5, 2];
    for method in METHODS {
        let mut g = m.clone();
        tangents::generate(&mut g, method);
        assert_frames(&g, "seam");
        assert!(
            (g.tangents[1].truncate() - Vec3::X).length() < 1e-5,
            "{method:?} left side {:?}",
            g.tangents[1]
        );
        assert!(
            (g.tangents[6].truncate() - Vec3::Z).length() < 1e-5,
            "{method:?} right side {:?}",
            g.tangents[6]
        );
    }
}

#[test]
fn degenerate_triangles_give_finite_frames() {
    let mut m = Mesh {
        positions: vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Z,
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::ONE,
            Vec3::ONE,
            Vec3::ONE,
        ],
        normals: vec![
            Vec3::Y,
            Vec3::Y,
            Vec3::Y,
            Vec3::ZERO,
            Vec3::new(f32::NAN, 0.0, 0.0),
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
        ],
        uvs: vec![
            Vec2::ZERO,
            Vec2::ZERO,
            Vec2::ZERO,
            Vec2::ZERO,
            Vec2::X,
            Vec2::Y,
            Vec2::ZERO,
            Vec2::ONE,
        ],
        tangents: vec![],
        uvs1: vec![],
        colors: vec![],
        // zero-UV-area, collinear (zero area), and all-same-position triangles
        indices: vec![0, 1, 2, 0, 3, 4, 5, 6, 7],
        topology: Topology::Triangles,
        submeshes: vec![],
    };
    for method in METHODS {
        let mut g = m.clone();
        let r = tangents::generate(&mut g, method);
        assert_frames(&g, &format!("degenerate {method:?}"));
        assert_eq!(r.degenerate_triangles, 3, "{method:?}: {r:?}");
        assert!(r.fallback_frames > 0, "{method:?}");
        assert!(r.repaired_normals >= 2);
    }
    m.tangents.clear();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_meshes_always_get_orthonormal_frames(
        verts in prop::collection::vec(
            (prop::array::uniform3(prop_oneof![Just(0.0f32), -10.0f32..10.0]),
             prop::array::uniform3(prop_oneof![Just(0.0f32), -1.0f32..1.0]),
             prop::array::uniform2(prop_oneof![Just(0.0f32), Just(1.0f32), -2.0f32..2.0])),
            3..30),
        tris in prop::collection::vec(prop::array::uniform3(0usize..30), 1..40),
        mikk in any::<bool>(),
    ) {
        let n = verts.len();
        let mut m = Mesh {
            positions: verts.iter().map(|v| Vec3::from(v.0)).collect(),
            normals: verts.iter().map(|v| Vec3::from(v.1)).collect(),
            uvs: verts.iter().map(|v| Vec2::from(v.2)).collect(),
            tangents: vec![],
            uvs1: vec![],
            colors: vec![],
            indices: tris.iter().flat_map(|t| t.map(|i| (i % n) as u32)).collect(),
            topology: Topology::Triangles,
            submeshes: vec![],
        };
        let r = tangents::generate(&mut m, if mikk { Method::Mikktspace } else { Method::Lecture });
        prop_assert_eq!(m.tangents.len(), m.positions.len());
        prop_assert_eq!(r.source_vertex.len(), m.positions.len());
        for (t, nrm) in m.tangents.iter().zip(&m.normals) {
            prop_assert!(t.is_finite());
            prop_assert!(t.w.abs() == 1.0);
            prop_assert!((t.truncate().length() - 1.0).abs() < 1e-4);
            prop_assert!((nrm.length() - 1.0).abs() < 1e-4);
            prop_assert!(t.truncate().dot(*nrm).abs() < 1e-4);
        }
        m.validate().unwrap();
    }
}

fn shared_asset(rel: &str) -> Option<PathBuf> {
    let root = std::env::var_os("TESSERA_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let p = root.join("assets").join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("TESSERA_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("TESSERA_REQUIRE_SHARED=1 but {} is missing", p.display());
    }
    eprintln!("skipping: shared asset {} is absent (set TESSERA_SHARED)", p.display());
    None
}

#[test]
fn mikktspace_reproduces_the_supplied_tangents_of_normal_tangent_mirror_test() {
    let Some(path) = shared_asset("NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf") else {
        return;
    };
    let scene = tessera_mesh::gltf::load(&path, Default::default()).unwrap();
    assert!(scene.tangents_supplied);
    assert_eq!(scene.mesh.vertex_count(), 2770);
    assert_eq!(scene.mesh.primitive_count(), 5240);
    let supplied: Vec<Vec4> = scene.mesh.tangents.clone();
    for method in METHODS {
        let mut m = scene.mesh.clone();
        m.tangents.clear();
        let r = tangents::generate(&mut m, method);
        let c = compare(&m.tangents, &supplied, &r.source_vertex);
        println!(
            "{method:?}: mean {:.3}° p99 {:.3}° max {:.3}°, w agreement {:.4}%, split {}, degenerate {}, fallback {}, {:?}",
            c.mean_deg, c.p99_deg, c.max_deg, c.w_agreement * 100.0, r.split_vertices, r.degenerate_triangles, r.fallback_frames, r.elapsed
        );
        if method == Method::Mikktspace {
            assert!(c.p99_deg <= 1.0, "p99 {}°", c.p99_deg);
            assert!(c.w_agreement >= 0.999, "w agreement {}", c.w_agreement);
        }
    }
}

/// Found by the fuzz target `tangents`: coordinates near 1e38 made the mikktspace crate overflow
/// to NaN and index out of bounds (a panic). Such triangles now get fallback frames.
#[test]
fn huge_coordinates_do_not_crash_mikktspace() {
    let mut m = Mesh {
        positions: vec![
            Vec3::new(-1.78125, 1.7e-32, 1.87e38),
            Vec3::new(3.65625, -6.75e-12, -480.0),
            Vec3::new(-3.46875, -3.1875, -2.04e38),
        ],
        normals: vec![
            Vec3::new(5.36e17, 0.3125, -1.28),
            Vec3::new(-1.8e-19, -3.78, 2.56),
            Vec3::new(2.34, 0.22, 1.94),
        ],
        uvs: vec![
            Vec2::new(-0.84, 1.19),
            Vec2::new(-3.34, -168.6),
            Vec2::new(-6.9e-12, 1.03),
        ],
        tangents: vec![],
        uvs1: vec![],
        colors: vec![],
        indices: vec![0, 1, 2],
        topology: Topology::Triangles,
        submeshes: vec![],
    };
    assert!(m.validate().is_err(), "validate refuses coordinates beyond ±1e12");
    let r = tangents::generate(&mut m, Method::Mikktspace);
    assert_eq!(r.fallback_frames, 3);
    assert!(m.tangents.iter().all(|t| t.is_finite()));
}
