//! Physical geometry: surfaces and operators on anisotropic, rotated and reflected grids.
//!
//! Metric work happens in the grid frame (`diag(s)·p`), so an image and the same image under a
//! rigid placement (rotation, reflection, translation) give the same operators; positions and
//! normals follow the placement. On anisotropic grids the accuracy matches the isotropic grid of
//! the same largest spacing.

use digilap::ground_truth::GroundTruth;
use digilap::operators::{
    apply_to_vec, build_operator, KernelTime, OperatorInputs, OperatorKind, OperatorOptions,
};
use digilap::{
    digitize, parse_shape, Adjacency, DigitalSurface, DualMesh, Grid, ImplicitShape,
    IntegralInvariant, NormalField, SurfelMeasures, Volume,
};

fn surface(volume: Volume) -> DigitalSurface {
    DigitalSurface::extract(volume, Adjacency::Interior).unwrap()
}

fn ii_normals(s: &DigitalSurface) -> NormalField {
    let ii = IntegralInvariant::dgtal(s.h()).unwrap();
    NormalField::integral_invariant(s, &ii).unwrap()
}

/// `max |a − b| / max |b|`.
fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn close3(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
}

fn mat_vec(d: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| d[r][0] * v[0] + d[r][1] * v[1] + d[r][2] * v[2])
}

/// The operators a placement must not change, applied to one vector (indexed by surfel).
fn operator_values(s: &DigitalSurface, normals: &NormalField, u: &[f64]) -> Vec<Vec<f64>> {
    let mu = SurfelMeasures::new(s, normals).unwrap();
    let mesh = DualMesh::from_surface(s).unwrap();
    let inputs = OperatorInputs {
        surface: s,
        mesh: Some(&mesh),
        measures: Some(&mu),
        shape: None,
        normals: None,
    };
    let options = OperatorOptions {
        t: KernelTime::Value(0.02),
        ..OperatorOptions::default()
    };
    [
        OperatorKind::Heat,
        OperatorKind::HeatExtrapolated,
        OperatorKind::Cotan,
        OperatorKind::Mesh,
        OperatorKind::Combi,
    ]
    .iter()
    .map(|&k| apply_to_vec(build_operator(k, &inputs, &options).unwrap().as_ref(), u).unwrap())
    .collect()
}

#[test]
fn rigid_placements_rotate_positions_and_keep_operators() {
    let shape = parse_shape("ellipsoid:a=1,b=0.8,c=0.6").unwrap();
    let grid = Grid::with_spacing([0.1, 0.08, 0.12]).unwrap();
    let volume = digitize(shape.as_ref(), &digilap::Digitization::on(grid))
        .and_then(digilap::Voxels::into_dense)
        .unwrap();
    let base = surface(volume.clone());
    let base_normals = ii_normals(&base);
    // One vector for every placement: a function of the grid-frame centroids.
    let u: Vec<f64> = base
        .frame_centroids()
        .iter()
        .map(|y| (3.0 * y[0]).sin() + y[1] * y[2])
        .collect();
    let reference = operator_values(&base, &base_normals, &u);
    let reference_mesh = DualMesh::from_surface(&base).unwrap();
    let rotation = Grid::rotation_degrees(30.0, -50.0, 110.0);
    let mut reflection = rotation;
    for row in &mut reflection {
        row[1] = -row[1];
    }
    for direction in [rotation, reflection] {
        let placed_grid = Grid {
            origin: [3.0, -1.5, 0.25],
            direction,
            ..grid
        };
        let placed = surface(volume.clone().with_grid(placed_grid).unwrap());
        assert_eq!(placed.len(), base.len());
        // Positions and normals follow the placement.
        for i in (0..base.len()).step_by(7) {
            let moved = mat_vec(&direction, base.centroid(i));
            let want = [0, 1, 2].map(|k| placed_grid.origin[k] + moved[k]);
            assert!(close3(placed.centroid(i), want, 1e-12), "centroid {i}");
        }
        let normals = ii_normals(&placed);
        for (n, m) in normals.as_slice().iter().zip(base_normals.as_slice()) {
            assert!(close3(*n, mat_vec(&direction, *m), 1e-12));
        }
        // Operators are unchanged (to rounding).
        let values = operator_values(&placed, &normals, &u);
        for (k, (a, b)) in values.iter().zip(&reference).enumerate() {
            let r = relative(a, b);
            assert!(r <= 1e-12, "operator {k}: relative difference {r:e}");
        }
        // The dual mesh stays closed, outward (positive volume) and of the same size.
        let mesh = DualMesh::from_surface(&placed).unwrap();
        assert_eq!(mesh.check_closed_manifold().unwrap(), 2);
        let (v, w) = (mesh.enclosed_volume(), reference_mesh.enclosed_volume());
        assert!(v > 0.0 && (v - w).abs() <= 1e-12 * w, "{v} vs {w}");
        assert!((mesh.area() - reference_mesh.area()).abs() <= 1e-12 * mesh.area());
    }
}

/// Exact area of the ellipsoid `x²/a² + y²/b² + z²/c² = 1` by a fine midpoint rule.
fn ellipsoid_area(a: f64, b: f64, c: f64) -> f64 {
    let (nt, np) = (2000, 1000);
    let mut area = 0.0;
    for i in 0..nt {
        let theta = (i as f64 + 0.5) * std::f64::consts::TAU / nt as f64;
        for j in 0..np {
            let phi = (j as f64 + 0.5) * std::f64::consts::PI / np as f64;
            let (st, ct, sp, cp) = (theta.sin(), theta.cos(), phi.sin(), phi.cos());
            let r_t = [-a * st * sp, b * ct * sp, 0.0];
            let r_p = [a * ct * cp, b * st * cp, -c * sp];
            let n = [
                r_t[1] * r_p[2] - r_t[2] * r_p[1],
                r_t[2] * r_p[0] - r_t[0] * r_p[2],
                r_t[0] * r_p[1] - r_t[1] * r_p[0],
            ];
            area += (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        }
    }
    area * std::f64::consts::TAU / nt as f64 * std::f64::consts::PI / np as f64
}

/// Total area with exact normals, mean II angle error (degrees) and the `heat-extrapolated` l2
/// error on `cos z` (II measures, the paper's `t` from the largest spacing).
fn accuracy(shape: &dyn ImplicitShape, grid: &Grid) -> (f64, f64, f64) {
    let s = surface(
        digitize(shape, &digilap::Digitization::on(*grid))
            .and_then(digilap::Voxels::into_dense)
            .unwrap(),
    );
    let exact = NormalField::exact(&s, shape);
    let area = SurfelMeasures::new(&s, &exact).unwrap().total_area();
    let ii = ii_normals(&s);
    let (mean_angle, _) = ii.angle_errors_deg(&exact).unwrap();
    let mu = SurfelMeasures::new(&s, &ii).unwrap();
    let inputs = OperatorInputs {
        surface: &s,
        mesh: None,
        measures: Some(&mu),
        shape: None,
        normals: None,
    };
    let op = build_operator(
        OperatorKind::HeatExtrapolated,
        &inputs,
        &OperatorOptions::default(),
    )
    .unwrap();
    let function = digilap::expr::Expr::parse("cos(z)").unwrap();
    let truth = GroundTruth::new(&s, shape, &function).unwrap();
    let lu = apply_to_vec(op.as_ref(), &truth.values).unwrap();
    let (l2, _) = truth.errors(&lu).unwrap();
    (area, mean_angle, l2)
}

#[test]
fn an_anisotropic_sphere_is_as_accurate_as_its_coarsest_isotropic_grid() {
    let sphere = parse_shape("sphere").unwrap();
    let aniso = accuracy(
        sphere.as_ref(),
        &Grid::with_spacing([0.025, 0.025, 0.05]).unwrap(),
    );
    let coarse = accuracy(sphere.as_ref(), &Grid::isotropic(0.05).unwrap());
    let fine = accuracy(sphere.as_ref(), &Grid::isotropic(0.025).unwrap());
    eprintln!("sphere (area, II mean angle °, heat-extrapolated l2 on cos z):");
    eprintln!("  (0.025, 0.025, 0.05): {aniso:?}\n  0.05: {coarse:?}\n  0.025: {fine:?}");
    let four_pi = 4.0 * std::f64::consts::PI;
    assert!((aniso.0 - four_pi).abs() <= 0.005 * four_pi, "{}", aniso.0);
    assert!(aniso.1 <= coarse.1, "{} vs {}", aniso.1, coarse.1);
    assert!(aniso.2 <= coarse.2, "{} vs {}", aniso.2, coarse.2);
}

#[test]
fn an_anisotropic_ellipsoid_has_its_area_and_a_convergent_laplacian() {
    let (a, b, c) = (1.0, 0.8, 0.6);
    let shape = parse_shape(&format!("ellipsoid:a={a},b={b},c={c}")).unwrap();
    let aniso = accuracy(
        shape.as_ref(),
        &Grid::with_spacing([0.02, 0.03, 0.04]).unwrap(),
    );
    let coarse = accuracy(shape.as_ref(), &Grid::isotropic(0.04).unwrap());
    eprintln!("ellipsoid: (0.02, 0.03, 0.04): {aniso:?}; 0.04: {coarse:?}");
    let area = ellipsoid_area(a, b, c);
    assert!(
        (aniso.0 - area).abs() <= 0.005 * area,
        "{} vs {area}",
        aniso.0
    );
    assert!(aniso.2 <= coarse.2, "{} vs {}", aniso.2, coarse.2);
}

/// The measurement behind `--positions auto` (docs/guide.md, `examples/subvoxel_table.rs`): on a
/// sampled signed-distance sphere, the interpolated crossings make `heat-extrapolated` more
/// accurate than the centroids, and leave `heat` as accurate.
#[test]
fn interpolated_crossings_help_the_heat_operators_on_a_grey_sphere() {
    use digilap::image::{Bound, ImageData};
    use digilap::subvoxel::{place, PositionMode};
    let h = 0.1;
    let sphere = parse_shape("sphere").unwrap();
    let domain = digilap::LatticeBox::covering(sphere.bounds(), h, 3).unwrap();
    let dims = domain.dims().unwrap();
    let mut values = Vec::new();
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let x = [i, j, k].map(|v| v as i64);
                let p = [0, 1, 2].map(|a| h * (domain.min[a] + x[a]) as f64);
                values.push(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0) as f32);
            }
        }
    }
    let grid = Grid {
        spacing: [h; 3],
        origin: domain.min.map(|v| v as f64 * h),
        ..Grid::default()
    };
    let image = digilap::Image::new(dims, ImageData::F32(values), grid).unwrap();
    let inside = digilap::Selection::Threshold {
        lo: Bound::Unbounded,
        hi: Bound::Closed(0.0),
    };
    let base = surface(image.to_volume(&inside).unwrap().0);
    let mu = SurfelMeasures::new(&base, &ii_normals(&base)).unwrap();
    let function = digilap::expr::Expr::parse("cos(z)").unwrap();
    let errors = |mode: PositionMode, kind: OperatorKind| {
        let s = place(base.clone(), &image, &inside, mode).unwrap();
        let truth = GroundTruth::new(&s, sphere.as_ref(), &function).unwrap();
        let inputs = OperatorInputs {
            surface: &s,
            mesh: None,
            measures: Some(&mu),
            shape: None,
            normals: None,
        };
        let op = build_operator(kind, &inputs, &OperatorOptions::default()).unwrap();
        truth
            .errors(&apply_to_vec(op.as_ref(), &truth.values).unwrap())
            .unwrap()
    };
    let (c, i) = (PositionMode::Centroid, PositionMode::Interpolated);
    let extrapolated = OperatorKind::HeatExtrapolated;
    let (centroid_l2, centroid_linf) = errors(c, extrapolated);
    let (crossing_l2, crossing_linf) = errors(i, extrapolated);
    eprintln!("heat-extrapolated l2/linf: centroids {centroid_l2}/{centroid_linf}, crossings {crossing_l2}/{crossing_linf}");
    assert!(crossing_l2 < 0.6 * centroid_l2 && crossing_linf < 0.6 * centroid_linf);
    let (heat_c, _) = errors(c, OperatorKind::Heat);
    let (heat_i, _) = errors(i, OperatorKind::Heat);
    assert!(heat_i < 1.05 * heat_c, "{heat_i} vs {heat_c}");
}
