//! Every rule and storage against the brute-force reference; callbacks; limits.

use super::*;
use crate::shape::{parse_shape, Sphere};

#[test]
fn fast_digitization_equals_brute_force_on_every_shape() {
    let shapes = [
        "sphere",
        "sphere:radius=1.3,cx=0.05,cy=-0.1,cz=0.02",
        "ellipsoid:a=1,b=0.8,c=0.6",
        "torus:R=1,r=0.4",
        "cube:a=1,rx=10,ry=20,rz=30",
        "cube:a=0.7",
        "superquadric:a=1",
        "poly:x^2+y^2+z^2-1",
    ];
    for s in shapes {
        let shape = parse_shape(s).unwrap();
        for h in [0.2, 0.1, 0.05, 0.037] {
            let a = digitize(shape.as_ref(), &crate::Digitization::step(h)).unwrap();
            let b = digitize(
                shape.as_ref(),
                &crate::Digitization::step(h).by_brute_force(),
            )
            .unwrap();
            assert_eq!(a, b, "{s} at h = {h}");
            assert!(a.inside_count() > 0);
        }
    }
    let goursat = parse_shape("goursat").unwrap();
    let a = digitize(goursat.as_ref(), &crate::Digitization::step(0.5)).unwrap();
    assert_eq!(
        a,
        digitize(
            goursat.as_ref(),
            &crate::Digitization::step(0.5).by_brute_force()
        )
        .unwrap()
    );
}

#[test]
fn digitization_on_anisotropic_and_rotated_grids_equals_brute_force() {
    let grids = [
        Grid::with_spacing([0.05, 0.1, 0.15]).unwrap(),
        Grid {
            spacing: [0.1, 0.07, 0.12],
            origin: [0.013, -0.02, 0.031],
            direction: Grid::rotation_degrees(25.0, -40.0, 70.0),
        },
        Grid {
            spacing: [0.1; 3],
            origin: [0.0; 3],
            direction: [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
        },
    ];
    for s in [
        "ellipsoid:a=1,b=0.8,c=0.6",
        "torus:R=1,r=0.4",
        "cube:a=1,rx=10",
    ] {
        let shape = parse_shape(s).unwrap();
        for grid in &grids {
            let a = digitize(shape.as_ref(), &crate::Digitization::on(*grid)).unwrap();
            let b = digitize(
                shape.as_ref(),
                &crate::Digitization::on(*grid).by_brute_force(),
            )
            .unwrap();
            assert_eq!(a, b, "{s} on {grid:?}");
            assert_eq!(a.grid(), grid);
            // The box covers the shape: its boundary layers are outside.
            let [nx, ny, nz] = a.dims();
            for (i, j, k) in [(0, ny / 2, nz / 2), (nx - 1, ny / 2, nz / 2)] {
                assert!(!a.is_inside_local(i as i64, j as i64, k as i64));
            }
            assert!(a.inside_count() > 0);
        }
    }
}

#[test]
fn brick_digitization_holds_the_voxels_of_the_dense_one() {
    let grids = [
        Grid::isotropic(0.05).unwrap(),
        Grid::isotropic(0.037).unwrap(),
        Grid {
            spacing: [0.1, 0.07, 0.12],
            origin: [0.013, -0.02, 0.031],
            direction: Grid::rotation_degrees(25.0, -40.0, 70.0),
        },
    ];
    for s in [
        "sphere",
        "ellipsoid:a=1,b=0.8,c=0.6",
        "torus:R=1,r=0.4",
        "cube:a=1,rx=10,ry=20,rz=30",
        "cube:a=0.7",
        "poly:x^2+y^2+z^2-1",
        "spheres:n=40,r=0.08,seed=4",
    ] {
        let shape = parse_shape(s).unwrap();
        for grid in &grids {
            let dense = digitize(shape.as_ref(), &crate::Digitization::on(*grid))
                .and_then(Voxels::into_dense)
                .unwrap();
            let sparse = digitize(shape.as_ref(), &crate::Digitization::on(*grid).by_bricks())
                .and_then(Voxels::into_sparse)
                .unwrap();
            assert_eq!(sparse, SparseVolume::from_volume(&dense).unwrap(), "{s}");
            assert_eq!(sparse.to_volume().unwrap(), dense, "{s}");
            assert_eq!(sparse.inside_count(), dense.inside_count() as u64);
        }
    }
    // A caller's domain, not aligned with the bricks.
    let domain = LatticeBox {
        min: [-7, -30, -3],
        max: [25, 2, 40],
    };
    let dense = digitize(
        &Sphere::unit(),
        &crate::Digitization::step(0.05).in_domain(domain),
    )
    .and_then(Voxels::into_dense)
    .unwrap();
    let sparse = digitize(
        &Sphere::unit(),
        &crate::Digitization::step(0.05)
            .in_domain(domain)
            .by_bricks(),
    )
    .and_then(Voxels::into_sparse)
    .unwrap();
    assert_eq!(sparse.to_volume().unwrap(), dense);
}

#[test]
fn a_box_too_large_for_bytes_is_digitized_by_bricks() {
    // 2048³ voxels (8 GiB of bytes) around a small ball: refused dense, 8 MiB of bricks.
    let ball = Sphere::new([0.3, -0.2, 0.1], 0.012).unwrap();
    let domain = LatticeBox {
        min: [-1024; 3],
        max: [1023; 3],
    };
    let h = 1.0 / 1024.0;
    let e = digitize(&ball, &crate::Digitization::step(h).in_domain(domain)).unwrap_err();
    assert!(matches!(e, Error::TooLarge(_)), "{e}");
    let sparse = digitize(
        &ball,
        &crate::Digitization::step(h).in_domain(domain).by_bricks(),
    )
    .unwrap();
    assert_eq!(sparse.dims(), [2048; 3]);
    let own = digitize(&ball, &crate::Digitization::step(h)).unwrap();
    assert_eq!(sparse.inside_count(), own.inside_count() as u64);
    let o = own.origin();
    let [nx, ny, nz] = own.dims();
    for k in 0..nz as i64 {
        for j in 0..ny as i64 {
            for i in 0..nx as i64 {
                let p = [o[0] + i, o[1] + j, o[2] + k];
                assert_eq!(sparse.is_inside(p), own.is_inside(p), "{p:?}");
            }
        }
    }
    assert!(sparse.heap_bytes() < 9 << 20, "{}", sparse.heap_bytes());
    // Beyond 2^60 voxels even bricks refuse, before any work.
    let huge = LatticeBox {
        min: [0; 3],
        max: [1 << 20; 3],
    };
    assert!(digitize(
        &ball,
        &crate::Digitization::step(h).in_domain(huge).by_bricks()
    )
    .is_err());
}

#[test]
fn callbacks_are_digitized_by_bricks_with_or_without_an_enclosure() {
    let ball = Sphere::new([0.1, -0.05, 0.02], 0.7).unwrap();
    let h = 0.03;
    let reference = digitize(&ball, &crate::Digitization::step(h).by_bricks()).unwrap();
    let (mut with, mut without) = (0usize, 0usize);
    let mut f = |x: [f64; 3]| {
        with += 1;
        Ok(ImplicitShape::value(&ball, x))
    };
    let mut bound = |lo: [f64; 3], hi: [f64; 3]| Ok(ImplicitShape::interval(&ball, lo, hi));
    let v = digitize_function(
        &mut f,
        Some(&mut bound),
        ball.bounds(),
        &crate::Digitization::step(h).by_bricks(),
    )
    .unwrap();
    assert_eq!(v, reference);
    let mut g = |x: [f64; 3]| {
        without += 1;
        Ok(ImplicitShape::value(&ball, x))
    };
    let w = digitize_function(
        &mut g,
        None,
        ball.bounds(),
        &crate::Digitization::step(h).by_bricks(),
    )
    .unwrap();
    assert_eq!(w, reference);
    // Without an enclosure every voxel of the box is evaluated; with it, about the shell.
    assert_eq!(
        without as u64,
        w.clone().into_sparse().unwrap().voxel_count()
    );
    assert!(with * 4 < without, "{with} {without}");
    // Errors, NaN values and inverted enclosures stop it with an error.
    let mut failing = |x: [f64; 3]| {
        if x[0] > 0.3 {
            Err(Error::InvalidArgument("stop".into()))
        } else {
            Ok(-1.0)
        }
    };
    let e = digitize_function(
        &mut failing,
        None,
        ball.bounds(),
        &crate::Digitization::step(h).by_bricks(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("stop"), "{e}");
    let mut nan = |_: [f64; 3]| Ok(f64::NAN);
    assert!(digitize_function(
        &mut nan,
        None,
        ball.bounds(),
        &crate::Digitization::step(h).by_bricks()
    )
    .is_err());
    let mut f = |x: [f64; 3]| Ok(ImplicitShape::value(&ball, x));
    let mut inverted = |_: [f64; 3], _: [f64; 3]| Ok(Interval { lo: 1.0, hi: -1.0 });
    assert!(digitize_function(
        &mut f,
        Some(&mut inverted),
        ball.bounds(),
        &crate::Digitization::step(h).by_bricks()
    )
    .is_err());
    let bad = Aabb {
        min: [0.0, 0.0, f64::NAN],
        max: [1.0; 3],
    };
    assert!(
        digitize_function(&mut f, None, bad, &crate::Digitization::step(h).by_bricks()).is_err()
    );
}

#[test]
fn points_exactly_on_the_sphere_are_inside() {
    // h·10 = 1 exactly: (10, 0, 0) lies on the unit sphere and is kept (closed inequality).
    let v = digitize(&Sphere::unit(), &crate::Digitization::step(0.1)).unwrap();
    assert!(v.is_inside([10, 0, 0]));
    assert!(v.is_inside([0, -10, 0]));
    assert!(!v.is_inside([11, 0, 0]));
    assert_eq!(v.origin(), [-12, -12, -12]);
    assert_eq!(v.dims(), [25, 25, 25]);
}

#[test]
fn absurd_grids_are_errors() {
    assert!(digitize(&Sphere::unit(), &crate::Digitization::step(1e-6)).is_err());
    assert!(digitize(&Sphere::unit(), &crate::Digitization::step(0.0)).is_err());
    assert!(digitize(&Sphere::unit(), &crate::Digitization::step(f64::NAN)).is_err());
    assert!(digitize(&Sphere::unit(), &crate::Digitization::step(-0.1)).is_err());
}

/// A vectorized function is asked for batches (a leaf box of at most 64 voxels by bricks, a
/// row of x dense) and gives the voxels the one-point function gives, in both storages, with
/// and without an enclosure; a NaN anywhere in a batch is an error naming its point.
#[test]
fn vectorized_functions_are_asked_in_batches_for_the_same_voxels() {
    let ball = Sphere::new([0.1, -0.05, 0.02], 0.7).unwrap();
    let h = 0.05;
    for bricks in [false, true] {
        let how = if bricks {
            crate::Digitization::step(h).by_bricks()
        } else {
            crate::Digitization::step(h)
        };
        let reference = digitize(&ball, &how).unwrap();
        let (mut calls, mut points, mut largest) = (0usize, 0usize, 0usize);
        let mut f = |xs: &[[f64; 3]], out: &mut [f64]| {
            calls += 1;
            points += xs.len();
            largest = largest.max(xs.len());
            for (x, v) in xs.iter().zip(out.iter_mut()) {
                *v = ImplicitShape::value(&ball, *x);
            }
            Ok(())
        };
        let mut bound = |lo: [f64; 3], hi: [f64; 3]| Ok(ImplicitShape::interval(&ball, lo, hi));
        let enclosure: Option<&mut BoxEnclosure> = if bricks { Some(&mut bound) } else { None };
        let v = digitize_points_function(&mut f, enclosure, ball.bounds(), &how).unwrap();
        assert_eq!(v, reference, "bricks: {bricks}");
        if bricks {
            assert!(
                largest <= crate::digitize::LEAF_VOXELS && largest > 8,
                "{largest}"
            );
        } else {
            let nx = v.clone().into_dense().unwrap().dims()[0];
            assert_eq!(largest, nx);
            assert_eq!(points, calls * nx);
        }
        assert!(points > 4 * calls, "{points} points in {calls} calls");
        let mut nan = |xs: &[[f64; 3]], out: &mut [f64]| {
            for (x, v) in xs.iter().zip(out.iter_mut()) {
                *v = if x[0] > 0.3 { f64::NAN } else { -1.0 };
            }
            Ok(())
        };
        let e = digitize_points_function(&mut nan, None, ball.bounds(), &how).unwrap_err();
        assert!(e.to_string().contains("NaN at"), "{e}");
    }
}
