use super::*;

fn tetrahedron() -> TriangleMesh {
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let t = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    TriangleMesh::new(p, t).unwrap()
}

#[test]
fn a_tetrahedron_is_a_closed_manifold_sphere() {
    let m = tetrahedron();
    let top = m.check_manifold().unwrap();
    assert!(top.is_closed_manifold());
    assert_eq!((top.edges, top.euler_characteristic), (6, 2));
    assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
    let areas = m.vertex_areas(VertexArea::Barycentric);
    assert!((areas.iter().sum::<f64>() - m.area()).abs() < 1e-14);
    let voronoi = m.vertex_areas(VertexArea::MixedVoronoi);
    assert!((voronoi.iter().sum::<f64>() - m.area()).abs() < 1e-14);
}

#[test]
fn defects_are_counted_and_refused_with_the_way_out() {
    let mut m = tetrahedron();
    // A fin on edge (0, 1), a flipped face, a hole.
    m.positions.push([0.5, -1.0, 0.0]);
    m.triangles.push([0, 1, 4]);
    let top = m.topology();
    assert_eq!(top.non_manifold_edges, 1);
    let err = m.check_manifold().unwrap_err().to_string();
    assert!(err.contains("voxelize"), "{err}");
    let mut flipped = tetrahedron();
    flipped.triangles[3] = [1, 3, 2];
    assert_eq!(flipped.topology().inconsistent_edges, 3);
    let mut open = tetrahedron();
    open.triangles.pop();
    let top = open.check_manifold().unwrap();
    assert_eq!((top.boundary_edges, top.euler_characteristic), (3, 1));
    // Two tetrahedra sharing one vertex: a pinched vertex.
    let mut pinched = tetrahedron();
    pinched
        .positions
        .extend([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
    pinched
        .triangles
        .extend([[0, 4, 5], [0, 5, 6], [0, 6, 4], [4, 6, 5]]);
    assert_eq!(pinched.topology().non_manifold_vertices, 1);
}

#[test]
fn icospheres_are_closed_outward_spheres() {
    let m = TriangleMesh::icosphere(2.0, 3).unwrap();
    assert_eq!((m.vertex_count(), m.triangle_count()), (642, 1280));
    let top = m.check_manifold().unwrap();
    assert!(top.is_closed_manifold());
    assert_eq!(top.euler_characteristic, 2);
    let v = m.signed_volume();
    assert!(v > 0.0 && v < 4.0 / 3.0 * std::f64::consts::PI * 8.0);
}

#[test]
fn bad_input_is_refused() {
    assert!(TriangleMesh::new(vec![[f64::NAN, 0.0, 0.0]], vec![]).is_err());
    assert!(TriangleMesh::new(vec![[0.0; 3]], vec![[0, 0, 1]]).is_err());
    assert!(TriangleMesh::from_flat(&[0.0; 4], &[]).is_err());
    assert!(TriangleMesh::from_flat(&[0.0; 9], &[0, 1, 2]).is_ok());
}
