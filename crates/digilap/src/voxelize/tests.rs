//! Winding-number voxelization of closed, open and broken meshes.

use super::*;

fn octahedron() -> TriangleMesh {
    let p = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let t = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    TriangleMesh::new(p, t).unwrap()
}

#[test]
fn winding_number_is_one_inside_zero_outside() {
    let m = octahedron();
    let w = WindingNumber::new(&m);
    assert!((w.exact([0.1, 0.2, 0.05]) - 1.0).abs() < 1e-12);
    assert!(w.exact([2.0, 0.1, 0.0]).abs() < 1e-12);
    // Half a sphere seen from the centre: one half.
    let mut top = m.clone();
    top = TriangleMesh::new(top.positions().to_vec(), top.triangles()[..4].to_vec()).unwrap();
    assert!((WindingNumber::new(&top).exact([0.0, 0.0, 0.0]) - 0.5).abs() < 1e-12);
}

#[test]
fn the_octahedron_voxelizes_to_its_lattice_points() {
    let m = octahedron();
    let v = voxelize(&m, MeshGrid::Step(0.1)).unwrap();
    let reference = voxelize_brute_force(&m, MeshGrid::Step(0.1)).unwrap();
    assert_eq!(
        (v.dims(), v.origin()),
        (reference.dims(), reference.origin())
    );
    // Inward orientation gives the same solid.
    let flipped = TriangleMesh::new(
        m.positions().to_vec(),
        m.triangles().iter().map(|t| [t[0], t[2], t[1]]).collect(),
    )
    .unwrap();
    let inward = voxelize(&flipped, MeshGrid::Step(0.1)).unwrap();
    // |x|+|y|+|z| ≤ 1 at h·p (points exactly on the faces count as inside or outside; the
    // strict interior and exterior are exact).
    let o = v.origin();
    let [nx, ny, nz] = v.dims();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = [o[0] + i as i64, o[1] + j as i64, o[2] + k as i64];
                let l1: i64 = p.iter().map(|c| c.abs()).sum();
                if l1 != 10 {
                    assert_eq!(v.is_inside(p), l1 < 10, "{p:?}");
                    assert_eq!(reference.is_inside(p), l1 < 10, "{p:?}");
                    assert_eq!(inward.is_inside(p), l1 < 10, "{p:?}");
                }
            }
        }
    }
}

#[test]
fn grids_and_bad_input() {
    let m = octahedron();
    let v = voxelize(&m, MeshGrid::Resolution(20)).unwrap();
    assert_eq!(v.dims(), [25, 25, 25]);
    assert_eq!(v.h(), 0.1);
    assert!(voxelize(&m, MeshGrid::Resolution(0)).is_err());
    assert!(voxelize(&m, MeshGrid::Step(f64::NAN)).is_err());
    assert!(matches!(
        voxelize(&m, MeshGrid::Step(1e-9)).unwrap_err(),
        Error::TooLarge(_)
    ));
    assert!(voxelize(&TriangleMesh::default(), MeshGrid::Resolution(8)).is_err());
}

#[test]
fn the_memory_budget_covers_the_whole_working_set() {
    // 25³ = 15 625 voxels take 15 625 bytes; the flags and corner values push the working
    // set past a budget of 16 000, which the voxel array alone would fit.
    let m = octahedron();
    let ctx = crate::Context::with_memory_budget(1, 16_000).unwrap();
    let e = ctx
        .run("test", &mut |_, _| true, || {
            voxelize(&m, MeshGrid::Resolution(20))
        })
        .unwrap_err();
    assert!(matches!(e, Error::TooLarge(_)), "{e}");
    assert!(e.to_string().contains("voxelization"), "{e}");
    let ctx = crate::Context::with_memory_budget(1, 40_000).unwrap();
    let v = ctx
        .run("test", &mut |_, _| true, || {
            voxelize(&m, MeshGrid::Resolution(20))
        })
        .unwrap();
    assert_eq!(v.dims(), [25, 25, 25]);
}
