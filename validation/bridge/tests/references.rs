//! digilap's cotan Laplacian against CGAL 5.5 and OpenMesh 9 through the cxx bridge, on the
//! dual meshes of digitized shapes; and the bridge's CGAL heat method on the unit sphere.

use digilap::operators::{Cotan, VertexArea};
use digilap::{digitize, parse_shape, Adjacency, DigitalSurface, Digitization, DualMesh};
use digilap_validation::{Library, ReferenceMesh};

fn dual_mesh(spec: &str, h: f64) -> DualMesh {
    let shape = parse_shape(spec).unwrap();
    let surface = DigitalSurface::extract(
        digitize(shape.as_ref(), &Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    DualMesh::from_surface(&surface).unwrap()
}

/// Max over entries of `|a − b| / |W_row|` where `|W_row|` is the row's Σ|W_ij|, and max
/// relative area difference.
fn differences(ours: &Cotan, reference: &digilap_validation::ReferenceCotan) -> (f64, f64) {
    let (a, b) = (ours.stiffness(), &reference.stiffness);
    assert_eq!(a.n, b.n);
    let mut entry = 0.0f64;
    for i in 0..a.n {
        let scale: f64 = b.vals[b.row_ptr[i]..b.row_ptr[i + 1]]
            .iter()
            .map(|v| v.abs())
            .sum();
        for k in b.row_ptr[i]..b.row_ptr[i + 1] {
            entry = entry.max((a.get(i, b.cols[k] as usize) - b.vals[k]).abs() / scale);
        }
        for k in a.row_ptr[i]..a.row_ptr[i + 1] {
            entry = entry.max((a.vals[k] - b.get(i, a.cols[k] as usize)).abs() / scale);
        }
    }
    let area = ours
        .weights_slice()
        .iter()
        .zip(&reference.areas)
        .map(|(x, y)| (x - y).abs() / y)
        .fold(0.0, f64::max);
    (entry, area)
}

trait Weights {
    fn weights_slice(&self) -> &[f64];
}
impl Weights for Cotan {
    fn weights_slice(&self) -> &[f64] {
        digilap::LaplaceOperator::weights(self)
    }
}

#[test]
fn cotan_matches_cgal_and_openmesh_entry_by_entry() {
    for (spec, h) in [("sphere", 0.1), ("torus:R=1,r=0.4", 0.08)] {
        let mesh = dual_mesh(spec, h);
        for library in [Library::Cgal, Library::OpenMesh] {
            let reference =
                ReferenceMesh::new(library, mesh.positions(), mesh.triangles()).unwrap();
            for (area, mixed) in [
                (VertexArea::Barycentric, false),
                (VertexArea::MixedVoronoi, true),
            ] {
                let ours = Cotan::from_dual_mesh(&mesh, area).unwrap();
                let theirs = reference.cotan(mixed).unwrap();
                assert_eq!(
                    ours.stiffness().nnz(),
                    theirs.stiffness.nnz(),
                    "{spec} {library:?}"
                );
                let (entry, area_diff) = differences(&ours, &theirs);
                assert!(
                    entry <= 1e-12,
                    "{spec} {library:?} {area:?}: entries differ by {entry:e}"
                );
                assert!(
                    area_diff <= 1e-12,
                    "{spec} {library:?} {area:?}: areas differ by {area_diff:e}"
                );
            }
        }
    }
}

#[test]
fn a_perturbed_reference_is_caught() {
    // The comparison must be able to fail: scale one CGAL weight by (1 + 1e-9).
    let mesh = dual_mesh("sphere", 0.2);
    let reference = ReferenceMesh::new(Library::Cgal, mesh.positions(), mesh.triangles()).unwrap();
    let mut theirs = reference.cotan(false).unwrap();
    theirs.stiffness.vals[7] *= 1.0 + 1e-9;
    let ours = Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap();
    assert!(differences(&ours, &theirs).0 > 1e-11);
}

#[test]
fn non_manifold_input_is_an_error_not_a_crash() {
    // Three triangles on one edge.
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, -1.0, 0.0],
    ];
    let triangles = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
    assert!(ReferenceMesh::new(Library::Cgal, &positions, &triangles).is_err());
    assert!(ReferenceMesh::new(Library::OpenMesh, &positions, &[[0, 1, 7]]).is_err());
}

#[test]
fn cgal_heat_method_on_the_sphere_is_near_the_great_circle_distance() {
    let mesh = dual_mesh("sphere", 0.05);
    let reference = ReferenceMesh::new(Library::Cgal, mesh.positions(), mesh.triangles()).unwrap();
    let ReferenceMesh::Cgal(cgal) = &reference else {
        unreachable!()
    };
    let d = digilap_validation::cgal_heat_geodesic(cgal, 0, true).unwrap();
    let p = mesh.positions();
    let unit = |q: [f64; 3]| {
        let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        [q[0] / r, q[1] / r, q[2] / r]
    };
    let s = unit(p[0]);
    let (mut err, mut total) = (0.0, 0.0);
    for (q, di) in p.iter().zip(&d) {
        let u = unit(*q);
        let exact = (s[0] * u[0] + s[1] * u[1] + s[2] * u[2])
            .clamp(-1.0, 1.0)
            .acos();
        err += (di - exact).abs();
        total += exact;
    }
    let relative = err / total;
    assert!(
        relative < 0.05,
        "CGAL heat method: mean relative error {relative}"
    );
    assert!(digilap_validation::cgal_heat_geodesic(cgal, u32::MAX, true).is_err());
}
