//! The rest of the paper's Table 1 (mean value, intrinsic Delaunay) and the polygonal
//! corrected-normal operator: their defining properties, checked where they are exact.

use digilap::expr::Expr;
use digilap::ground_truth::GroundTruth;
use digilap::operators::{
    apply_to_vec, Cotan, IntrinsicDelaunay, LaplaceOperator, MeanValue, Polygonal, VertexArea,
};
use digilap::shape::{Aabb, ExpressionShape, ImplicitShape, Sphere};
use digilap::spectral::dense_eigenpairs;
use digilap::{digitize, Adjacency, DigitalSurface, DualMesh, NormalField, SurfelMeasures};

fn surface(shape: &dyn ImplicitShape, h: f64) -> DigitalSurface {
    DigitalSurface::extract(
        digitize(shape, &digilap::Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap()
}

/// A jittered planar grid (tilted plane), `m × m` vertices, split along random diagonals:
/// irregular, with obtuse triangles. Returns positions, triangles and the interior vertices.
fn planar_mesh(m: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<usize>) {
    let mut state = 12345u64;
    let mut rand = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let mut positions = Vec::new();
    for j in 0..m {
        for i in 0..m {
            let (x, y) = (
                i as f64 + 0.35 * (rand() - 0.5),
                j as f64 + 0.35 * (rand() - 0.5),
            );
            positions.push([x, y, 0.3 * x - 0.2 * y]);
        }
    }
    let id = |i: usize, j: usize| (j * m + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..m - 1 {
        for i in 0..m - 1 {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if rand() < 0.5 {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    let interior = (0..m * m)
        .filter(|&v| {
            let (i, j) = (v % m, v / m);
            i > 0 && j > 0 && i < m - 1 && j < m - 1
        })
        .collect();
    (positions, triangles, interior)
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Floater's weights reproduce linear functions on any planar triangulation (LIN), are
/// positive, sum rows to 0, are not symmetric, and the row scale makes `L|x − x_i|² = 4` on a
/// regular star.
#[test]
fn mean_value_has_linear_precision_and_positive_weights() {
    let (p, t, interior) = planar_mesh(9);
    let op = MeanValue::new(&p, &t).unwrap();
    let linear: Vec<f64> = p.iter().map(|x| 2.0 * x[0] - x[1] + 0.5).collect();
    let quadratic: Vec<f64> = p.iter().map(|x| x[0] * x[0] + x[1] * x[1]).collect();
    let lu = apply_to_vec(&op, &linear).unwrap();
    let lq = apply_to_vec(&op, &quadratic).unwrap();
    let lin = max_abs(interior.iter().map(|&i| lu[i]));
    let quad = max_abs(interior.iter().map(|&i| lq[i]));
    assert!(lin <= 1e-12 * quad, "LIN: {lin} vs {quad}");
    // The same mesh's cotan operator has linear precision too; the combinatorial would not.
    let cot = Cotan::new(&p, &t, VertexArea::Barycentric).unwrap();
    let lc = apply_to_vec(&cot, &linear).unwrap();
    assert!(max_abs(interior.iter().map(|&i| lc[i])) <= 1e-12 * quad);
    let csr = op.to_csr(0.0).unwrap();
    let mut asymmetric = 0.0f64;
    for i in 0..csr.n {
        let mut row = 0.0;
        for k in csr.row_ptr[i]..csr.row_ptr[i + 1] {
            let j = csr.cols[k] as usize;
            row += csr.vals[k];
            if j != i {
                assert!(csr.vals[k] > 0.0, "POS at ({i}, {j})");
                asymmetric = asymmetric.max((csr.vals[k] - csr.get(j, i)).abs());
            }
        }
        assert!(row.abs() <= 1e-12 * csr.get(i, i).abs());
    }
    assert!(asymmetric > 1e-3, "mean-value weights are not symmetric");
    assert!(!op.is_self_adjoint());
    assert!(dense_eigenpairs(&op, Some(3), 0.0, 3).is_err());
    // A regular hexagonal star: L|x|² = 4 at the centre.
    let mut star = vec![[0.0; 3]];
    let mut tri = Vec::new();
    for k in 0..6 {
        let a = std::f64::consts::PI / 3.0 * k as f64;
        star.push([a.cos(), a.sin(), 0.0]);
        tri.push([0, 1 + k as u32, 1 + ((k + 1) % 6) as u32]);
    }
    let hex = MeanValue::new(&star, &tri).unwrap();
    let q: Vec<f64> = star.iter().map(|x| x[0] * x[0] + x[1] * x[1]).collect();
    let l = apply_to_vec(&hex, &q).unwrap();
    assert!((l[0] - 4.0).abs() < 1e-13, "{}", l[0]);
}

/// In the plane the intrinsic Delaunay triangulation is the Delaunay triangulation: a quad cut
/// along its long diagonal is flipped once, and the Laplacian equals the cotan Laplacian of the
/// quad cut along the other diagonal, entry by entry.
#[test]
fn intrinsic_delaunay_flips_to_the_planar_delaunay_triangulation() {
    let p = vec![
        [0.0, 0.0, 0.0],
        [2.0, -0.3, 0.0],
        [4.0, 0.1, 0.0],
        [2.0, 0.5, 0.0],
    ];
    // Diagonal 0–2 opposes angles at 1 and 3 that sum above π.
    let bad = [[0u32, 1, 2], [0, 2, 3]];
    let good = [[0u32, 1, 3], [1, 2, 3]];
    let op = IntrinsicDelaunay::new(&p, &bad).unwrap();
    assert_eq!(op.flips(), 1);
    let reference = Cotan::new(&p, &good, VertexArea::Barycentric).unwrap();
    let (a, b) = (op.to_csr(0.0).unwrap(), reference.to_csr(0.0).unwrap());
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                (a.get(i, j) - b.get(i, j)).abs() <= 1e-13 * b.get(i, i).abs(),
                "({i}, {j}): {} vs {}",
                a.get(i, j),
                b.get(i, j)
            );
        }
        assert!((op.weights()[i] - reference.weights()[i]).abs() < 1e-14);
    }
    // Already Delaunay: no flip, the cotan operator itself.
    let same = IntrinsicDelaunay::new(&p, &good).unwrap();
    assert_eq!(same.flips(), 0);
    // Non-manifold or degenerate input is refused.
    assert!(IntrinsicDelaunay::new(&p, &[[0, 1, 2], [0, 1, 3]]).is_err());
    assert!(
        IntrinsicDelaunay::new(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], &[[0, 1, 2]])
            .is_err()
    );
}

/// On dual meshes, which have obtuse triangles (cotan is not POS there), the intrinsic
/// Delaunay operator is POS and PSD, keeps the area, and flips a fraction of the edges.
#[test]
fn intrinsic_delaunay_is_positive_and_psd_on_dual_meshes() {
    for (shape, h) in [
        (digilap::parse_shape("sphere").unwrap(), 0.2),
        (digilap::parse_shape("torus:R=1,r=0.4").unwrap(), 0.15),
    ] {
        let s = surface(shape.as_ref(), h);
        let mesh = DualMesh::from_surface(&s).unwrap();
        let cot = Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap();
        assert!(
            cot.stiffness().vals.iter().any(|&w| w < 0.0),
            "the dual mesh has non-Delaunay edges"
        );
        let op = IntrinsicDelaunay::from_dual_mesh(&mesh).unwrap();
        assert!(op.flips() > 0 && op.flips() < mesh.triangles().len());
        assert!(op.stiffness().vals.iter().all(|&w| w >= 0.0), "POS");
        let area: f64 = op.weights().iter().sum();
        assert!((area - mesh.area()).abs() <= 1e-12 * area);
        let pairs = dense_eigenpairs(&op, None, 0.0, 0).unwrap();
        let top = pairs.values().last().copied().unwrap();
        assert!(
            pairs.values()[0] >= -1e-12 * top,
            "PSD: {}",
            pairs.values()[0]
        );
        // One closed component: a one-dimensional kernel.
        assert!(pairs.values()[1] > 1e-6 * top);
    }
}

/// The polygonal operator: pointel degrees of freedom, mass = Σμ, symmetric in the mass, PSD,
/// exact on linear functions of a digital plane with its exact normals, and consistent on the
/// sphere (error decreasing with λ).
#[test]
fn polygonal_operator_properties_and_linear_precision() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.2);
    let mesh = DualMesh::from_surface(&s).unwrap();
    let normals = NormalField::exact(&s, &sphere);
    let mu = SurfelMeasures::new(&s, &normals).unwrap();
    let op = Polygonal::new(&s, &mesh, &normals, 1.0).unwrap();
    assert_eq!(op.len(), mesh.polygon_count());
    let points = op.points().unwrap();
    for (r, &p) in points.iter().enumerate() {
        assert_eq!(p, s.cell_position(mesh.polygon_pointel(r)));
    }
    let mass: f64 = op.weights().iter().sum();
    assert!((mass - mu.total_area()).abs() <= 1e-12 * mass);
    let pairs = dense_eigenpairs(&op, None, 0.0, 0).unwrap();
    let top = pairs.values().last().copied().unwrap();
    assert!(pairs.values()[0].abs() <= 1e-12 * top && pairs.values()[1] > 1e-6 * top);
    assert!(Polygonal::new(&s, &mesh, &normals, 0.0).is_err());
    assert!(Polygonal::new(&s, &mesh, &normals, f64::NAN).is_err());

    // LIN on a digital plane (exact normals: every quad projects into the plane).
    let plane = ExpressionShape::parse("(x + 2*y + 3*z - 0.05) / sqrt(14)")
        .unwrap()
        .with_bounds(Aabb {
            min: [-2.0; 3],
            max: [2.0; 3],
        })
        .unwrap();
    let ps = surface(&plane, 0.2);
    let pm = DualMesh::from_surface(&ps).unwrap();
    let pop = Polygonal::new(&ps, &pm, &NormalField::exact(&ps, &plane), 1.0).unwrap();
    let pts = pop.points().unwrap();
    let interior: Vec<usize> = (0..pts.len())
        .filter(|&i| pts[i].iter().all(|v| v.abs() < 0.6) && plane.value(pts[i]).abs() < 0.2)
        .collect();
    assert!(interior.len() > 20);
    let xi: Vec<[f64; 3]> = pts.iter().map(|&p| plane.project(p)).collect();
    let linear: Vec<f64> = xi.iter().map(|p| 2.0 * p[0] - p[1] + 0.5).collect();
    let quadratic: Vec<f64> = xi.iter().map(|p| (2.0 * p[0] - p[1]).powi(2)).collect();
    let lu = apply_to_vec(&pop, &linear).unwrap();
    let lq = apply_to_vec(&pop, &quadratic).unwrap();
    let (a, b) = (
        max_abs(interior.iter().map(|&i| lu[i])),
        max_abs(interior.iter().map(|&i| lq[i])),
    );
    assert!(a <= 1e-12 * b, "LIN {a} vs {b}");

    // Against Δ_M at the projected pointels of the sphere: the error falls with λ.
    let f = Expr::parse("x").unwrap();
    let s2 = surface(&sphere, 0.05);
    let m2 = DualMesh::from_surface(&s2).unwrap();
    let n2 = NormalField::exact(&s2, &sphere);
    let mut errors = Vec::new();
    for lambda in [1.0, 0.1, 0.01] {
        let op = Polygonal::new(&s2, &m2, &n2, lambda).unwrap();
        let truth = GroundTruth::at_points(op.points().unwrap(), &sphere, &f).unwrap();
        let lu = apply_to_vec(&op, &truth.values).unwrap();
        errors.push(truth.errors(&lu).unwrap().0);
    }
    assert!(
        errors[0] > errors[1] && errors[1] > errors[2] && errors[2] < 0.1,
        "{errors:?}"
    );
}
