//! The heat method against exact distances on the sphere, sources, options.

use super::*;
use crate::operators::KernelEvaluation;
use crate::shape::{ImplicitShape, Sphere};
use crate::{digitize, Adjacency, DigitalSurface, Digitization, NormalField, SurfelMeasures};

/// The surfel of largest z: the source of these tests.
fn topmost(c: &[[f64; 3]]) -> usize {
    (0..c.len())
        .max_by(|&a, &b| c[a][2].total_cmp(&c[b][2]))
        .unwrap()
}

/// Great-circle distances on `sphere` (centred at the origin) between the projections of
/// the points `c` and of `c[source]`.
fn great_circle(sphere: &Sphere, c: &[[f64; 3]], source: usize) -> Vec<f64> {
    let p0 = sphere.project(c[source]);
    let radius2: f64 = p0.iter().map(|v| v * v).sum();
    c.iter()
        .map(|&p| {
            let q = sphere.project(p);
            let cos = (0..3).map(|a| q[a] * p0[a]).sum::<f64>() / radius2;
            radius2.sqrt() * cos.clamp(-1.0, 1.0).acos()
        })
        .collect()
}

fn sphere_distance(h: f64, t: f64) -> (f64, f64, f64) {
    let sphere = Sphere::unit();
    let s = DigitalSurface::extract(
        digitize(&sphere, &Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let normals = NormalField::exact(&s, &sphere);
    let mu = SurfelMeasures::new(&s, &normals).unwrap();
    let op = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
    let c = s.centroids();
    let north = topmost(&c);
    let d = heat_method(
        &op,
        normals.as_slice(),
        &[north],
        &GeodesicOptions::default(),
    )
    .unwrap();
    let exact = great_circle(&sphere, &c, north);
    distance_errors(&d.distance, &exact).unwrap()
}

#[test]
fn great_circle_distances_on_the_sphere() {
    let (mean_coarse, max_coarse, rel_coarse) = sphere_distance(0.1, 0.02);
    let (mean_fine, _, rel_fine) = sphere_distance(0.05, 0.01);
    // Measured: mean 0.035 (2.2 %), max 0.24 (near the antipode); 0.0175 (1.1 %).
    assert!(rel_coarse < 0.03, "relative {rel_coarse}");
    assert!(max_coarse < 0.3, "max {max_coarse}");
    // Halving h and t halves the error (the O(t) bias of the kernel operators).
    assert!(
        mean_fine < 0.6 * mean_coarse,
        "{mean_fine} vs {mean_coarse}"
    );
    assert!(rel_fine < rel_coarse);
}

/// The sphere of `radius` voxels digitized at h = 1, its surface, exact normals and the heat
/// operator of time `t` with their measures.
pub(crate) fn voxel_sphere_heat(
    radius: f64,
    t: f64,
) -> (Sphere, DigitalSurface, NormalField, KernelOperator) {
    let sphere = Sphere::new([0.0; 3], radius).unwrap();
    let s = DigitalSurface::extract(
        digitize(&sphere, &Digitization::step(1.0)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let normals = NormalField::exact(&s, &sphere);
    let mu = SurfelMeasures::new(&s, &normals).unwrap();
    let op = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
    (sphere, s, normals, op)
}

/// The heat method (t = 3 voxel², exact normals, source at the top) on the sphere of
/// `radius` voxels, its accuracy beyond 2√t, and whether the preconditioned solves agree with
/// the Jacobi ones (`check_jacobi`: the reference path, run a second time).
fn voxel_sphere_far_field(radius: f64, check_jacobi: bool) -> (GeodesicDistance, FarFieldAccuracy) {
    let t = 3.0;
    let (sphere, s, normals, op) = voxel_sphere_heat(radius, t);
    let c = s.centroids();
    let top = topmost(&c);
    let o = GeodesicOptions::default();
    let d = heat_method(&op, normals.as_slice(), &[top], &o).unwrap();
    assert_eq!(d.unresolved, 0);
    assert_eq!(d.flow_times[0], t);
    if check_jacobi {
        let jacobi = GeodesicOptions {
            near_field_preconditioner: false,
            ..o
        };
        let reference = heat_method(&op, normals.as_slice(), &[top], &jacobi).unwrap();
        assert_eq!(reference.flow_times, d.flow_times);
        assert!(
            reference.poisson.iterations > d.poisson.iterations,
            "Poisson: Jacobi {} vs near field {}",
            reference.poisson.iterations,
            d.poisson.iterations
        );
        let (_, max, _) = distance_errors(&d.distance, &reference.distance).unwrap();
        assert!(max < 1e-6 * radius, "near field vs Jacobi: {max}");
    }
    let exact = great_circle(&sphere, &c, top);
    let accuracy = far_field_accuracy(&d.distance, &exact, &c, top, 2.0 * t.sqrt()).unwrap();
    for (k, e) in accuracy.quarters.iter().enumerate() {
        assert!(*e <= 0.02, "radius {radius}, quarter {k}: {e}");
    }
    assert!(
        accuracy.min_chord_ratio >= 0.99,
        "radius {radius}: d/chord {}",
        accuracy.min_chord_ratio
    );
    (d, accuracy)
}

/// Far from the source the heat of one flow falls below the solver's accuracy; the longer
/// flows keep the direction field right at any distance. Spheres of radius 20 and 40 voxels,
/// t = 3 voxel²: mean relative error ≤ 2 % in every quarter of the distance range (beyond
/// 2√t), no distance below 0.99× the straight line. With one flow, radius 40 was 7.6 % and
/// 29.6 % off in its last two quarters, with distances down to 0.78× the chord. At radius 40
/// the Poisson solve is preconditioned by the near field: the same distances as with Jacobi.
#[test]
fn accurate_at_any_distance_on_voxel_spheres() {
    let (d, _) = voxel_sphere_far_field(20.0, false);
    // The first flow resolves 27.6·√t = 48 voxels of the 63 to the antipode.
    assert_eq!(d.flow_times.len(), 2);
    let (d, _) = voxel_sphere_far_field(40.0, true);
    assert!(d.flow_times.len() > 1, "{:?}", d.flow_times);
}

/// Radius 80 and 160 voxels (120 000 and 480 000 surfels) and the unit sphere at h = 0.0125
/// (extrapolated), minutes on 2 cores: run by CI's "large geodesics" stage with
/// `cargo test --lib -- --ignored large_voxel_spheres`.
#[test]
#[ignore]
fn large_voxel_spheres() {
    for radius in [80.0, 160.0] {
        let (d, accuracy) = voxel_sphere_far_field(radius, false);
        eprintln!(
            "radius {radius}: flows {:?}, quarters {:?}, min d/chord {}",
            d.flow_times, accuracy.quarters, accuracy.min_chord_ratio
        );
    }
    let accuracy = unit_sphere_extrapolated(0.0125);
    eprintln!(
        "unit sphere, h = 0.0125, extrapolated: quarters {:?}, min d/chord {}",
        accuracy.quarters, accuracy.min_chord_ratio
    );
}

/// The extrapolated heat method on the unit sphere digitized at `h`, default t, II normals:
/// mean relative error ≤ 2 % in every quarter of the distance range beyond 2√t, below the
/// plain heat method's in each, and no distance below 0.99× the straight line.
fn unit_sphere_extrapolated(h: f64) -> FarFieldAccuracy {
    use crate::operators::{Extrapolated, KernelTime};
    let sphere = Sphere::unit();
    let s = DigitalSurface::extract(
        digitize(&sphere, &Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let normals =
        NormalField::integral_invariant(&s, &crate::IntegralInvariant::for_surface(&s).unwrap())
            .unwrap();
    let mu = SurfelMeasures::new(&s, &normals).unwrap();
    let t = KernelTime::Auto.at(h, s.length_scale()).unwrap();
    let heat = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
    let extrapolated = Extrapolated::new(heat.clone()).unwrap();
    let c = s.centroids();
    let top = topmost(&c);
    let o = GeodesicOptions::default();
    let plain = distance(&heat, normals.as_slice(), &[top], &o).unwrap();
    let d = distance(&extrapolated, normals.as_slice(), &[top], &o).unwrap();
    let exact = great_circle(&sphere, &c, top);
    let far = 2.0 * t.sqrt();
    let accuracy = far_field_accuracy(&d.distance, &exact, &c, top, far).unwrap();
    let plain_quarters = far_field_accuracy(&plain.distance, &exact, &c, top, far)
        .unwrap()
        .quarters;
    for k in 0..4 {
        let e = accuracy.quarters[k];
        assert!(e <= 0.02, "h = {h}, quarter {k}: {e}");
        assert!(e < plain_quarters[k], "h = {h}, quarter {k}");
    }
    if h >= 0.025 {
        assert!(plain_quarters[3] > 0.02, "the plain method's bias");
    }
    assert!(
        accuracy.min_chord_ratio >= 0.99,
        "h = {h}: d/chord {}",
        accuracy.min_chord_ratio
    );
    accuracy
}

/// [`unit_sphere_extrapolated`] at h = 0.05 and 0.025 (0.0125 in
/// [`large_voxel_spheres`]); the plain heat method misses 2 % there (its O(t) bias).
#[test]
fn extrapolated_distances_on_the_unit_sphere() {
    for h in [0.05, 0.025] {
        unit_sphere_extrapolated(h);
    }
    // Other kinds have no heat method.
    let s = DigitalSurface::extract(
        digitize(&Sphere::unit(), &Digitization::step(0.3)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let combi = crate::operators::Combinatorial::new(&s);
    let n = NormalField::trivial(&s);
    assert!(distance(&combi, n.as_slice(), &[0], &GeodesicOptions::default()).is_err());
}

#[test]
fn bad_arguments_are_errors() {
    let sphere = Sphere::unit();
    let s = DigitalSurface::extract(
        digitize(&sphere, &Digitization::step(0.3)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let normals = NormalField::exact(&s, &sphere);
    let mu = SurfelMeasures::new(&s, &normals).unwrap();
    let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::Exact).unwrap();
    let o = GeodesicOptions::default();
    assert!(heat_method(&op, normals.as_slice(), &[], &o).is_err());
    assert!(heat_method(&op, normals.as_slice(), &[s.len()], &o).is_err());
    assert!(heat_method(&op, &normals.as_slice()[1..], &[0], &o).is_err());
    let nan = GeodesicOptions {
        tau: Some(f64::NAN),
        ..o
    };
    assert!(heat_method(&op, normals.as_slice(), &[0], &nan).is_err());
    assert!(distance_errors(&[1.0], &[1.0, 2.0]).is_err());
}
