//! Scale-aware defaults: the kernel time `t = 0.1·ℓ²·(h/ℓ)^{1/3}` and the II radius
//! `3·ℓ·(h/ℓ)^{0.33}` follow the object's length scale ℓ, so the same voxels read in other units,
//! or the same object at another resolution, give the same operator up to scaling.

use digilap::operators::{
    build_operator, KernelTime, OperatorInputs, OperatorKind, OperatorOptions,
};
use digilap::spectral::{smallest_eigenpairs, EigenOptions};
use digilap::Named;
use digilap::{
    digitize, shape::Sphere, Adjacency, DigitalSurface, DualMesh, IntegralInvariant, NormalField,
    SurfelMeasures, Volume,
};

/// The first `k` eigenvalues of `kind` with every default (II normals at the default radius,
/// `t = auto`).
fn default_spectrum(surface: &DigitalSurface, kind: OperatorKind, k: usize) -> Vec<f64> {
    let normals =
        NormalField::integral_invariant(surface, &IntegralInvariant::for_surface(surface).unwrap())
            .unwrap();
    let mu = SurfelMeasures::new(surface, &normals).unwrap();
    let mesh = DualMesh::from_surface(surface).unwrap();
    let inputs = OperatorInputs {
        surface,
        mesh: Some(&mesh),
        measures: Some(&mu),
        shape: None,
        normals: Some(&normals),
    };
    let op = build_operator(kind, &inputs, &OperatorOptions::default()).unwrap();
    smallest_eigenpairs(op.as_ref(), k, &EigenOptions::default())
        .unwrap()
        .values()
        .to_vec()
}

#[test]
fn length_scale_is_the_radius_of_the_unit_sphere_and_scales_with_h() {
    let v = digitize(&Sphere::unit(), &digilap::Digitization::step(0.05)).unwrap();
    let s = DigitalSurface::extract(v.clone(), Adjacency::Interior).unwrap();
    let ell = s.length_scale();
    assert!((ell - 1.0).abs() < 0.005, "{ell}");
    let mut voxels = v.clone().into_dense().unwrap();
    voxels.set_h(1.0).unwrap();
    let s1 = DigitalSurface::extract(voxels, Adjacency::Interior).unwrap();
    assert!((s1.length_scale() - ell / 0.05).abs() <= 1e-12 * s1.length_scale());
    // The defaults follow: t by h², the II radius by h.
    let (t, t1) = (
        KernelTime::Auto.at(0.05, ell).unwrap(),
        KernelTime::Auto.at(1.0, s1.length_scale()).unwrap(),
    );
    assert!((t1 * 0.05 * 0.05 - t).abs() <= 1e-13 * t);
    let (r, r1) = (
        IntegralInvariant::for_surface(&s).unwrap().radius,
        IntegralInvariant::for_surface(&s1).unwrap().radius,
    );
    assert!((r1 * 0.05 - r).abs() <= 1e-13 * r);
    // ℓ = 1: the paper's and DGtal's rules.
    assert!(
        (KernelTime::Auto.at(0.05, 1.0).unwrap() - KernelTime::Paper.at(0.05, 1.0).unwrap()).abs()
            < 1e-17
    );
    assert!(KernelTime::Auto.at(0.05, 0.0).is_err());
}

/// The unit sphere digitized at h = 0.05 and the same voxels read as a volume with h = 1 give
/// the same heat-operator eigenvalues after scaling by h², to 1e-9.
#[test]
fn the_same_voxels_in_other_units_give_the_same_spectrum() {
    let v = digitize(&Sphere::unit(), &digilap::Digitization::step(0.05)).unwrap();
    let unit = DigitalSurface::extract(v.clone(), Adjacency::Interior).unwrap();
    let mut voxels = v.clone().into_dense().unwrap();
    voxels.set_h(1.0).unwrap();
    let voxel_units = DigitalSurface::extract(voxels, Adjacency::Interior).unwrap();
    let a = default_spectrum(&unit, OperatorKind::Heat, 10);
    let b = default_spectrum(&voxel_units, OperatorKind::Heat, 10);
    for i in 1..10 {
        let scaled = b[i] / (0.05 * 0.05);
        assert!(
            (scaled - a[i]).abs() <= 1e-9 * a[i],
            "λ{i}: {} vs {scaled}",
            a[i]
        );
    }
    // And the eigenvalues are those of the unit sphere's l(l+1), within the heat operator's bias.
    assert!((a[1] - 2.0).abs() < 0.1 * 2.0, "{}", a[1]);
}

/// bunny-64 and bunny-128 (the same bunny at about twice the resolution, both read with h = 1):
/// the first 20 eigenvalues with the default II radius (the polygonal operator's corrected
/// normals), the finer scaled by the squared ratio of their length scales, agree within 3 %.
/// The ratio is 2.043, not 2: the files are not an exact 2× scaling (the cotan operator, which
/// has no parameter, shows the same 4.4 % under a plain factor 4, and agrees within 0.7 % under
/// the ratio).
#[test]
fn the_same_object_at_two_resolutions_gives_the_same_spectrum() {
    let read = |name: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data")
            .join(name);
        DigitalSurface::extract(Volume::read_vol(path).unwrap(), Adjacency::Interior).unwrap()
    };
    let (coarse, fine) = (read("bunny-64.vol"), read("bunny-128.vol"));
    let ratio = fine.length_scale() / coarse.length_scale();
    assert!((ratio - 2.0).abs() < 0.05, "{ratio}");
    // The default radius in voxels follows the object: ℓ^0.67 (9 and 14 voxels).
    let (r64, r128) = (
        IntegralInvariant::for_surface(&coarse).unwrap().radius,
        IntegralInvariant::for_surface(&fine).unwrap().radius,
    );
    assert!(
        (r128 / r64 - ratio.powf(0.67)).abs() < 1e-12,
        "{r64} {r128}"
    );
    for (kind, tolerance) in [(OperatorKind::Polygonal, 0.03), (OperatorKind::Cotan, 0.01)] {
        let a = default_spectrum(&coarse, kind, 20);
        let b = default_spectrum(&fine, kind, 20);
        for i in 1..20 {
            let scaled = ratio * ratio * b[i];
            assert!(
                (scaled - a[i]).abs() <= tolerance * a[i],
                "{}: λ{i} {} vs {scaled}",
                kind.name(),
                a[i]
            );
        }
    }
}
