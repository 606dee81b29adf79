use super::*;
use crate::shape::Sphere;
use crate::surface::Adjacency;

#[test]
fn constants_and_linear_fields_are_carried_to_points_near_and_far() {
    let sphere = Sphere::new([0.0; 3], 1.0).unwrap();
    let volume = crate::digitize(&sphere, &crate::Digitization::step(0.1)).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let points = [
        [0.0, 0.0, 1.0],
        [0.6, 0.0, 0.8],
        [5.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ];
    let t = Transfer::new(&surface, None, &points, None).unwrap();
    for p in 0..points.len() {
        let sum: f64 = t.weights_of(p).map(|(_, w)| w).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(t.weights_of(p).all(|(_, w)| w > 0.0));
    }
    let ones = vec![2.5; surface.len()];
    assert!(t
        .apply(&ones)
        .unwrap()
        .iter()
        .all(|v| (v - 2.5).abs() < 1e-12));
    // z at the pole: the Gaussian average of nearby centroids' z (within a voxel).
    let z: Vec<f64> = surface.positions().iter().map(|p| p[2]).collect();
    let at = t.apply(&z).unwrap();
    assert!((at[0] - 1.0).abs() < 0.1, "{}", at[0]);
    assert!((at[1] - 0.8).abs() < 0.1, "{}", at[1]);
    // Far from the surface: the nearest surfels (those at x ≈ 1).
    assert!(t.weights_of(2).count() >= 1);
    assert!(t.apply(&[1.0; 3]).is_err());
    assert!(Transfer::new(&surface, None, &[[f64::NAN; 3]], None).is_err());
}

#[test]
fn stray_points_far_away_take_their_nearest_surfels_in_bounded_time() {
    // 10⁴ voxels away a cube search would visit ~10¹² cells; the occupied-cell scan
    // visits a few hundred per point. The far side of the sphere gets no weight.
    let sphere = Sphere::new([0.0; 3], 1.0).unwrap();
    let volume = crate::digitize(&sphere, &crate::Digitization::step(0.1)).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let points = vec![[1000.0, 0.0, 0.0]; 64];
    let t = Transfer::new(&surface, None, &points, None).unwrap();
    let x: Vec<f64> = surface.positions().iter().map(|p| p[0]).collect();
    let nearest = x.iter().cloned().fold(f64::MIN, f64::max);
    for v in t.apply(&x).unwrap() {
        assert!((v - nearest).abs() < 0.15, "{v} against {nearest}");
    }
    for p in 0..points.len() {
        let sum: f64 = t.weights_of(p).map(|(_, w)| w).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(t.weights_of(p).all(|(s, _)| x[s] > 0.5));
    }
    assert!(Transfer::new(&surface, None, &points, Some(0.0)).is_err());
}

#[test]
fn nearest_points_agree_with_brute_force() {
    let sphere = Sphere::new([0.0; 3], 1.0).unwrap();
    let volume = crate::digitize(&sphere, &crate::Digitization::step(0.1)).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let sources = surface.positions();
    // Points on, inside, outside and far from the surface, and the sources themselves.
    let mut targets: Vec<[f64; 3]> = (0..200)
        .map(|i| {
            let a = i as f64 * 0.37;
            let r = 0.2 + (i % 7) as f64 * 0.3;
            [r * a.cos(), r * a.sin() * 0.8, r * (a * 0.3).sin()]
        })
        .collect();
    targets.push([50.0, -3.0, 2.0]);
    targets.extend(sources.iter().step_by(97));
    let found = nearest_points(&sources, &targets).unwrap();
    for (t, &(i, d)) in targets.iter().zip(&found) {
        let brute = sources
            .iter()
            .enumerate()
            .map(|(k, s)| (dot(sub(*s, *t), sub(*s, *t)), k))
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
        assert_eq!(i, brute.1, "target {t:?}");
        assert!((d - brute.0.sqrt()).abs() < 1e-12);
    }
    assert!(nearest_points(&[], &targets).is_err());
    assert!(nearest_points(&sources, &[[f64::NAN, 0.0, 0.0]]).is_err());
}

#[test]
fn points_to_points_reproduce_constants_and_carry_smooth_fields() {
    // An irregular point cloud on the unit sphere (a Fibonacci spiral, 2 000 points)
    // carried to the surfels of the digitized sphere: constants exactly, z to O(σ²).
    let n = 2000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let sources: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect();
    let sphere = Sphere::new([0.0; 3], 1.0).unwrap();
    let volume = crate::digitize(&sphere, &crate::Digitization::step(0.05)).unwrap();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
    let targets = surface.positions();
    let t = Transfer::between(&sources, &vec![1.0; n], &targets, 0.06).unwrap();
    assert_eq!(t.len(), targets.len());
    let ones = t.apply(&vec![-1.5; n]).unwrap();
    assert!(ones.iter().all(|v| (v + 1.5).abs() < 1e-12));
    let z: Vec<f64> = sources.iter().map(|p| p[2]).collect();
    let at = t.apply(&z).unwrap();
    // The surfel centroids lie within a voxel of the sphere: compare with z/|x|.
    let worst = targets
        .iter()
        .zip(&at)
        .map(|(p, v)| (v - p[2] / dot(*p, *p).sqrt()).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5e-3, "worst z error {worst}");
    assert!(Transfer::between(&sources, &vec![1.0; n - 1], &targets, 0.06).is_err());
    assert!(Transfer::between(&sources, &vec![-1.0; n], &targets, 0.06).is_err());
    assert!(Transfer::between(&[], &[], &targets, 0.06).is_err());
    assert!(Transfer::between(&sources, &vec![1.0; n], &targets, 0.0).is_err());
}
