//! Exact and FFT moments against the naive sums; normals on digitized shapes.

use super::*;
use crate::shape::{parse_shape, Sphere};
use crate::surface::Adjacency;
use crate::{digitize, Digitization};

#[test]
fn ball_rows_count_lattice_points_exactly() {
    for (r, parity) in [
        (3.0, [0, 0, 0]),
        (2.5, [1, 0, 0]),
        (4.2, [0, 1, 1]),
        (1.0, [1, 1, 1]),
    ] {
        let shape = BallShape::Isotropic {
            four_r2: 4.0 * r * r,
            reach: r.ceil() as i64 + 1,
        };
        let count = BallRows::new(&shape, parity).voxel_count();
        let mut brute = 0;
        let reach = 6;
        for z in -reach..=reach {
            for y in -reach..=reach {
                for x in -reach..=reach {
                    let e = [2 * x - parity[0], 2 * y - parity[1], 2 * z - parity[2]];
                    if ((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) as f64) <= 4.0 * r * r {
                        brute += 1;
                    }
                }
            }
        }
        assert_eq!(count, brute, "r = {r}, parity {parity:?}");
    }
    // The radius-3 ball around a lattice point has 123 lattice points.
    let three = BallShape::Isotropic {
        four_r2: 36.0,
        reach: 4,
    };
    assert_eq!(BallRows::new(&three, [0, 0, 0]).voxel_count(), 123);
}

#[test]
fn sparse_volumes_give_the_moments_of_dense_ones_on_the_exact_path() {
    for (spec, h, radius) in [
        ("sphere", 0.05, 0.3),
        ("torus:R=1,r=0.4", 0.04, 0.2),
        ("spheres:n=40,r=0.06,seed=8", 0.01, 0.04),
    ] {
        let shape = parse_shape(spec).unwrap();
        let dense = DigitalSurface::extract(
            digitize(shape.as_ref(), &Digitization::step(h)).unwrap(),
            Adjacency::Interior,
        )
        .unwrap();
        let sparse = DigitalSurface::extract(
            crate::digitize(shape.as_ref(), &Digitization::step(h).by_bricks()).unwrap(),
            Adjacency::Interior,
        )
        .unwrap();
        let ii = IntegralInvariant {
            radius,
            centering: BallCentering::InnerOuter,
            method: IiMethod::Exact,
        };
        let m = ii.moments(&sparse).unwrap();
        assert_eq!(m, ii.moments(&dense).unwrap(), "{spec}");
        assert_eq!(m, ii.moments_naive(&sparse).unwrap(), "{spec}");
        let auto = IntegralInvariant {
            method: IiMethod::Auto,
            ..ii
        };
        assert_eq!(auto.plan(&sparse).unwrap().method, IiMethod::Exact);
        let fft = IntegralInvariant {
            method: IiMethod::Fft,
            ..ii
        };
        assert!(fft.moments(&sparse).is_err());
    }
}

/// The two explicit paths (Auto is one of them).
const METHODS: [IiMethod; 2] = [IiMethod::Exact, IiMethod::Fft];

#[test]
fn fast_moments_equal_the_naive_reference() {
    for (spec, h) in [
        ("sphere", 0.2),
        ("torus:R=1,r=0.4", 0.1),
        ("cube:a=0.8,rx=20,ry=5", 0.15),
    ] {
        let shape = parse_shape(spec).unwrap();
        let v = digitize(shape.as_ref(), &Digitization::step(h)).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        for centering in [BallCentering::InnerOuter, BallCentering::Centroid] {
            let naive = IntegralInvariant {
                radius: 3.0 * h.cbrt(),
                centering,
                method: IiMethod::Exact,
            }
            .moments_naive(&s)
            .unwrap();
            for method in METHODS {
                let ii = IntegralInvariant {
                    radius: 3.0 * h.cbrt(),
                    centering,
                    method,
                };
                let fast = ii.moments(&s).unwrap();
                assert_eq!(fast, naive, "{spec} {centering:?} {method:?}");
            }
        }
    }
}

#[test]
fn fast_moments_equal_the_naive_reference_on_anisotropic_grids() {
    let shape = parse_shape("ellipsoid:a=1,b=0.8,c=0.6").unwrap();
    for spacing in [[0.1, 0.1, 0.2], [0.05, 0.12, 0.08]] {
        let grid = crate::Grid::with_spacing(spacing).unwrap();
        let v = crate::digitize(shape.as_ref(), &Digitization::on(grid)).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        for (centering, method) in [BallCentering::InnerOuter, BallCentering::Centroid]
            .into_iter()
            .flat_map(|c| METHODS.map(|m| (c, m)))
        {
            let ii = IntegralInvariant {
                radius: 0.45,
                centering,
                method,
            };
            let fast = ii.moments(&s).unwrap();
            assert_eq!(fast, ii.moments_naive(&s).unwrap(), "{spacing:?}");
            // The ball is an ellipsoid in index space: fewer voxels along coarse axes.
            let count = fast[0][0].count as f64;
            let volume = 4.0 / 3.0 * std::f64::consts::PI * 0.45f64.powi(3)
                / (spacing[0] * spacing[1] * spacing[2]);
            assert!(count < volume, "{count} voxels of {volume}");
        }
    }
}

#[test]
fn balls_leaving_the_volume_see_outside() {
    // A full 6³ block touching every face: balls are clipped by the box, never read outside.
    let v = Volume::from_mask([6, 6, 6], [0; 3], 1.0, &[1; 216]).unwrap();
    let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
    for method in METHODS {
        let ii = IntegralInvariant {
            radius: 2.5,
            centering: BallCentering::InnerOuter,
            method,
        };
        assert_eq!(ii.moments(&s).unwrap(), ii.moments_naive(&s).unwrap());
    }
    let ii = IntegralInvariant {
        radius: 2.5,
        centering: BallCentering::InnerOuter,
        method: IiMethod::Auto,
    };
    // Normals at face centres are the face normals.
    let n = ii.normals(&s).unwrap();
    let id = s.find([3, 3, 5], [0, 0, 1]).unwrap() as usize;
    assert!((n[id][2] - 1.0).abs() < 1e-12);
}

#[test]
fn rejects_degenerate_radii() {
    let v = digitize(&Sphere::unit(), &Digitization::step(0.1)).unwrap();
    let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
    for radius in [0.05, f64::NAN, -1.0, 1e6] {
        for method in METHODS {
            let ii = IntegralInvariant {
                radius,
                centering: BallCentering::Centroid,
                method,
            };
            assert!(ii.moments(&s).is_err(), "{radius}");
        }
    }
}
