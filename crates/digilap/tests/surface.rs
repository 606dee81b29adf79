//! Integration tests of the foundation: shape → voxels → surfels → dual mesh.

use digilap::shape::{ImplicitShape, Sphere};
use digilap::{digitize, parse_shape, Adjacency, DigitalSurface, DualMesh, SparseVolume, Volume};
use proptest::prelude::*;

fn data(name: &str) -> String {
    format!("{}/../../data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Surfels counted straight from the implicit function, without Volume or DigitalSurface.
fn independent_surfel_count(shape: &dyn ImplicitShape, h: f64) -> usize {
    let b = shape.bounds();
    let lo: Vec<i64> = (0..3).map(|a| (b.min[a] / h).floor() as i64 - 2).collect();
    let hi: Vec<i64> = (0..3).map(|a| (b.max[a] / h).ceil() as i64 + 2).collect();
    let inside =
        |p: [i64; 3]| shape.value([h * p[0] as f64, h * p[1] as f64, h * p[2] as f64]) <= 0.0;
    let mut count = 0;
    for z in lo[2]..=hi[2] {
        for y in lo[1]..=hi[1] {
            for x in lo[0]..=hi[0] {
                if !inside([x, y, z]) {
                    continue;
                }
                for d in [
                    [1, 0, 0],
                    [-1, 0, 0],
                    [0, 1, 0],
                    [0, -1, 0],
                    [0, 0, 1],
                    [0, 0, -1],
                ] {
                    if !inside([x + d[0], y + d[1], z + d[2]]) {
                        count += 1;
                    }
                }
            }
        }
    }
    count
}

#[test]
fn unit_sphere_surfel_counts_and_topology() {
    let sphere = Sphere::unit();
    let v = digitize(&sphere, &digilap::Digitization::step(0.1)).unwrap();
    let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
    assert_eq!(
        s.len(),
        1854,
        "docs/design.md §1: the unit sphere at h = 0.1 has 1854 surfels"
    );
    for h in [0.2, 0.15, 0.1, 0.07, 0.05, 0.033, 0.025] {
        let v = digitize(&sphere, &digilap::Digitization::step(h)).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        assert_eq!(s.len(), independent_surfel_count(&sphere, h), "h = {h}");
        assert_eq!(s.euler_characteristic(), 2, "h = {h}");
        assert_eq!(s.components().0, 1, "h = {h}");
    }
}

#[test]
fn torus_has_euler_characteristic_zero() {
    let torus = parse_shape("torus:R=1,r=0.4").unwrap();
    for h in [0.1, 0.05, 0.03] {
        let v = digitize(torus.as_ref(), &digilap::Digitization::step(h)).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        assert_eq!(s.len(), independent_surfel_count(torus.as_ref(), h));
        assert_eq!(s.euler_characteristic(), 0, "h = {h}");
        assert_eq!(s.components().0, 1);
    }
}

#[test]
fn dgtal_volumes_have_the_published_surfel_counts() {
    for (name, surfels) in [
        ("bunny-32.vol", 3496),
        ("bunny-64.vol", 13236),
        ("bunny-128.vol", 55262),
        ("cat10.vol", 3966),
    ] {
        let v = Volume::read_vol(data(name)).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        assert_eq!(s.len(), surfels, "{name}");
    }
    // The two tutorial volumes: fertility has genus 4 (χ = −6), the torus knot genus 1 (χ = 0);
    // 367 660 surfels is the torus knot's count of the scale issue's table.
    for (name, surfels, euler) in [
        ("fertility-64.vol", 9596, -6),
        ("torus-knot-256.vol", 367660, 0),
    ] {
        let v = Volume::read_vol(data(name)).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        assert_eq!(s.len(), surfels, "{name}");
        assert_eq!(s.euler_characteristic(), euler, "{name}");
        assert_eq!(s.components().0, 1, "{name}");
    }
    let v = Volume::read_vol(data("bunny-64.vol")).unwrap();
    assert_eq!(v.dims(), [64, 64, 64]);
    assert_eq!(v.origin(), [-1, -1, -1]);
    assert_eq!(v.inside_count(), 47705);
}

/// Vertex count = surfel count, closed oriented manifold, enclosed volume close to the voxels'.
fn check_dual_mesh(s: &DigitalSurface, what: &str) -> DualMesh {
    let m = DualMesh::from_surface(s).unwrap();
    assert_eq!(m.vertex_count(), s.len(), "{what}");
    let chi = m
        .check_closed_manifold()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(chi, m.polygon_count() as i64 - s.len() as i64, "{what}");
    let h = s.h();
    let voxel_volume = s.voxels().inside_count() as f64 * h.powi(3);
    let v = m.enclosed_volume();
    // The dual mesh cuts the voxels' convex edges and corners: it loses at most a slab of
    // thickness h/2 over the boundary, i.e. about (N·h²)·h/2.
    let slab = s.len() as f64 * h * h * h / 2.0;
    assert!(v > 0.0 && v < voxel_volume, "{what}: {v} vs {voxel_volume}");
    assert!(
        voxel_volume - v < 0.5 * slab,
        "{what}: {v} vs {voxel_volume} (slab {slab})"
    );
    // Triangles face outward: their normals agree with their vertices' trivial normals.
    let pos = m.positions();
    let backwards = m
        .triangles()
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let t_sum = t.iter().fold([0.0; 3], |acc, &i| {
                let tn = s.trivial_normal(i as usize);
                [acc[0] + tn[0], acc[1] + tn[1], acc[2] + tn[2]]
            });
            // Exactly 0 happens at saddle pointels, where opposite trivial normals cancel.
            n[0] * t_sum[0] + n[1] * t_sum[1] + n[2] * t_sum[2] < 0.0
        })
        .count();
    assert_eq!(backwards, 0, "{what}: {backwards} triangles face inward");
    m
}

#[test]
fn dual_meshes_of_sphere_torus_and_bunny_are_closed_oriented_manifolds() {
    let sphere = digitize(&Sphere::unit(), &digilap::Digitization::step(0.05)).unwrap();
    let s = DigitalSurface::extract(sphere, Adjacency::Interior).unwrap();
    let m = check_dual_mesh(&s, "sphere");
    assert_eq!(m.check_closed_manifold().unwrap(), 2);
    // The mesh converges to the sphere: its area and volume are within O(h) of 4π and 4π/3.
    assert!((m.enclosed_volume() - 4.0 * std::f64::consts::PI / 3.0).abs() < 0.15);

    let torus = parse_shape("torus:R=1,r=0.4").unwrap();
    let v = digitize(torus.as_ref(), &digilap::Digitization::step(0.05)).unwrap();
    let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
    assert_eq!(
        check_dual_mesh(&s, "torus")
            .check_closed_manifold()
            .unwrap(),
        0
    );

    for adj in [Adjacency::Interior, Adjacency::Exterior] {
        let v = Volume::read_vol(data("bunny-64.vol")).unwrap();
        let s = DigitalSurface::extract(v, adj).unwrap();
        check_dual_mesh(&s, &format!("bunny-64 {adj:?}"));
    }
    let cube = parse_shape("cube:a=1,rx=10,ry=20,rz=30").unwrap();
    let v = digitize(cube.as_ref(), &digilap::Digitization::step(0.07)).unwrap();
    let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
    check_dual_mesh(&s, "rotated cube");
}

#[test]
fn surfel_order_is_documented_order() {
    let v = Volume::read_vol(data("cat10.vol")).unwrap();
    let dims = v.dims();
    let origin = v.origin();
    let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
    let key = |id: usize| {
        let sf = s.surfel(id);
        let l: Vec<usize> = (0..3).map(|a| (sf.inner[a] - origin[a]) as usize).collect();
        let lin = l[0] + dims[0] * (l[1] + dims[1] * l[2]);
        (lin, sf.axis, sf.positive)
    };
    for id in 1..s.len() {
        assert!(key(id - 1) < key(id));
    }
}

/// Two surfaces with the same surfels in the same order and the same adjacency.
fn assert_same_surface(a: &DigitalSurface, b: &DigitalSurface, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for id in 0..a.len() {
        assert_eq!(a.surfel(id), b.surfel(id), "{what}: surfel {id}");
    }
    assert_eq!(a.neighbor_table(), b.neighbor_table(), "{what}");
    assert_eq!(a.cell_counts(), b.cell_counts(), "{what}");
    assert_eq!(a.voxels().inside_count(), b.voxels().inside_count());
}

#[test]
fn sparse_and_dense_volumes_give_the_same_surface() {
    // Random voxel sets over several bricks (every local configuration, bricks cut by the box).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for (dims, density) in [
        ([37, 19, 21], 0.5),
        ([50, 33, 17], 0.1),
        ([16, 32, 48], 0.9),
    ] {
        let mask: Vec<u8> = (0..dims[0] * dims[1] * dims[2])
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                u8::from(((state >> 11) as f64 / (1u64 << 53) as f64) < density)
            })
            .collect();
        let dense = Volume::from_mask(dims, [-5, 3, 17], 0.5, &mask).unwrap();
        let sparse = SparseVolume::from_volume(&dense).unwrap();
        for adj in [Adjacency::Interior, Adjacency::Exterior] {
            let a = DigitalSurface::extract(dense.clone(), adj).unwrap();
            let b = DigitalSurface::extract(sparse.clone(), adj).unwrap();
            assert_same_surface(&a, &b, &format!("{dims:?} at {density}"));
            assert!(b.volume().is_none() && a.volume().is_some());
        }
    }
    // Shapes digitized by bricks: full bricks inside, mixed ones on the shell.
    for (spec, h) in [
        ("sphere", 0.05),
        ("cube:a=0.9", 0.02),
        ("torus:R=1,r=0.4", 0.04),
        ("spheres:n=50,r=0.05,seed=2", 0.01),
    ] {
        let shape = parse_shape(spec).unwrap();
        let a = DigitalSurface::extract(
            digitize(shape.as_ref(), &digilap::Digitization::step(h)).unwrap(),
            Adjacency::Interior,
        )
        .unwrap();
        let sparse = digitize(shape.as_ref(), &digilap::Digitization::step(h).by_bricks()).unwrap();
        let b = DigitalSurface::extract(sparse, Adjacency::Interior).unwrap();
        assert_same_surface(&a, &b, spec);
    }
}

fn random_volume(bits: &[bool], dims: [usize; 3]) -> Volume {
    let mask: Vec<u8> = bits.iter().map(|&b| u8::from(b)).collect();
    Volume::from_mask(dims, [-1, 2, 0], 0.5, &mask).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any voxel set: surfels match the face count, adjacency pairs surfels, the dual mesh is a
    /// closed oriented manifold, under both adjacencies.
    #[test]
    fn any_voxel_set_gives_a_consistent_surface(bits in proptest::collection::vec(any::<bool>(), 5 * 4 * 6)) {
        let dims = [5, 4, 6];
        let v = random_volume(&bits, dims);
        let mut faces = 0;
        for z in 0..6i64 {
            for y in 0..4i64 {
                for x in 0..5i64 {
                    if !v.is_inside_local(x, y, z) { continue; }
                    for d in [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]] {
                        if !v.is_inside_local(x + d[0], y + d[1], z + d[2]) { faces += 1; }
                    }
                }
            }
        }
        for adj in [Adjacency::Interior, Adjacency::Exterior] {
            let s = DigitalSurface::extract(v.clone(), adj).unwrap();
            prop_assert_eq!(s.len(), faces);
            for id in 0..s.len() {
                for nb in s.neighbors(id) {
                    prop_assert!(s.neighbors(nb as usize).contains(&(id as u32)));
                }
            }
            let m = DualMesh::from_surface(&s).unwrap();
            let chi = m.check_closed_manifold();
            prop_assert!(chi.is_ok(), "{:?}", chi);
            // Each dual component is a closed surface: χ is even per component.
            prop_assert_eq!(chi.unwrap().rem_euclid(2), 0);
        }
    }
}
