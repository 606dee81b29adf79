//! Normals and surfel measures: convergence on shapes with known geometry.

use digilap::shape::{ImplicitShape, Sphere};
use digilap::{
    digitize, parse_shape, Adjacency, BallCentering, DigitalSurface, IntegralInvariant,
    NormalField, SurfelMeasures, Volume,
};

fn surface(shape: &dyn ImplicitShape, h: f64) -> DigitalSurface {
    DigitalSurface::extract(
        digitize(shape, &digilap::Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap()
}

fn area(s: &DigitalSurface, n: &NormalField) -> f64 {
    SurfelMeasures::new(s, n).unwrap().total_area()
}

#[test]
fn sphere_area_converges_with_exact_normals_and_not_with_trivial_ones() {
    let sphere = Sphere::unit();
    let four_pi = 4.0 * std::f64::consts::PI;
    let mut errors = Vec::new();
    for h in [0.2, 0.1, 0.05, 0.025] {
        let s = surface(&sphere, h);
        let exact = area(&s, &NormalField::exact(&s, &sphere));
        errors.push(((exact - four_pi) / four_pi).abs());
        let trivial = area(&s, &NormalField::trivial(&s));
        if h <= 0.1 {
            // Trivial normals: each surfel counts h², about 1.5 × the area, for every h.
            assert!(
                (trivial / four_pi - 1.5).abs() < 0.03,
                "h = {h}: {}",
                trivial / four_pi
            );
        }
    }
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "{errors:?}");
    }
    assert!(errors[3] < 1e-3, "{errors:?}");
}

#[test]
fn ii_normals_converge_on_the_sphere() {
    let sphere = Sphere::unit();
    let mut angles = Vec::new();
    for h in [0.1, 0.05, 0.025] {
        let s = surface(&sphere, h);
        let exact = NormalField::exact(&s, &sphere);
        let ii =
            NormalField::integral_invariant(&s, &IntegralInvariant::dgtal(h).unwrap()).unwrap();
        let (mean, max) = ii.angle_errors_deg(&exact).unwrap();
        assert!(max < 1.0, "h = {h}: max {max}°");
        angles.push(mean);
        let rel = (area(&s, &ii) - 4.0 * std::f64::consts::PI).abs() / (4.0 * std::f64::consts::PI);
        assert!(rel < 10.0 * h * h, "h = {h}: area error {rel}");
    }
    assert!(angles[0] > angles[1] && angles[1] > angles[2], "{angles:?}");
    // DGtal 1.4.2 (same parameters): 0.048° at h = 0.05, 0.013° at h = 0.025.
    assert!(angles[1] <= 0.048 && angles[2] <= 0.013, "{angles:?}");
}

#[test]
fn ii_normals_converge_on_torus_and_ellipsoid() {
    // Radii small enough for the tube (r = 0.4) and the ellipsoid's ends (radius 0.36).
    for spec in ["torus:R=1,r=0.4", "ellipsoid:a=1,b=0.8,c=0.6"] {
        let shape = parse_shape(spec).unwrap();
        let exact_area = shape.area().unwrap();
        let mut angles = Vec::new();
        let mut areas = Vec::new();
        for h in [0.05, 0.025, 0.0125] {
            let s = surface(shape.as_ref(), h);
            let exact = NormalField::exact(&s, shape.as_ref());
            let ii = IntegralInvariant::new(0.5, 0.33, h).unwrap();
            let n = NormalField::integral_invariant(&s, &ii).unwrap();
            let (mean, max) = n.angle_errors_deg(&exact).unwrap();
            assert!(max < 10.0, "{spec} h = {h}: max {max}° (a flipped normal?)");
            angles.push(mean);
            areas.push(((area(&s, &n) - exact_area) / exact_area).abs());
        }
        assert!(angles.windows(2).all(|w| w[1] < w[0]), "{spec}: {angles:?}");
        assert!(areas.windows(2).all(|w| w[1] < w[0]), "{spec}: {areas:?}");
        assert!(areas[2] < 2e-3, "{spec}: {areas:?}");
    }
}

#[test]
fn centroid_ball_is_an_alternative_with_the_same_fast_and_naive_moments() {
    let s = surface(&Sphere::unit(), 0.1);
    let ii = IntegralInvariant {
        centering: BallCentering::Centroid,
        ..IntegralInvariant::dgtal(0.1).unwrap()
    };
    assert_eq!(ii.moments(&s).unwrap(), ii.moments_naive(&s).unwrap());
    let n = NormalField::integral_invariant(&s, &ii).unwrap();
    let (mean, _) = n
        .angle_errors_deg(&NormalField::exact(&s, &Sphere::unit()))
        .unwrap();
    assert!(mean < 1.0);
}

#[test]
fn bunny_ii_normals_are_outward_and_smooth() {
    let path = format!("{}/../../data/bunny-64.vol", env!("CARGO_MANIFEST_DIR"));
    let s = DigitalSurface::extract(Volume::read_vol(path).unwrap(), Adjacency::Interior).unwrap();
    let ii = IntegralInvariant::new(6.0, 0.0, 1.0).unwrap(); // the paper's radius: 6 voxels
    assert_eq!(ii.radius, 6.0);
    let n = NormalField::integral_invariant(&s, &ii).unwrap();
    // Outward: about 45° from the trivial normals on average, as on a sphere.
    let t = NormalField::trivial(&s);
    let (mean_to_trivial, _) = n.angle_errors_deg(&t).unwrap();
    assert!(mean_to_trivial < 50.0, "{mean_to_trivial}");
    // Consistently oriented: a normal opposing the mean of its neighbours is rare (protruding
    // voxels, whose trivial normals are perpendicular to the surface, are oriented by the balls'
    // inside mass).
    let ns = n.as_slice();
    let opposed = (0..s.len())
        .filter(|&i| {
            let mut m = [0.0; 3];
            for j in s.neighbors(i) {
                for a in 0..3 {
                    m[a] += ns[j as usize][a];
                }
            }
            m[0] * ns[i][0] + m[1] * ns[i][1] + m[2] * ns[i][2] <= 0.0
        })
        .count();
    assert!(
        opposed * 100 < s.len(),
        "{opposed} normals oppose their neighbours"
    );
    // Smooth: neighbouring normals differ little on average.
    let mut total = 0.0;
    for i in 0..s.len() {
        for j in s.neighbors(i) {
            let (a, b) = (ns[i], ns[j as usize]);
            total += (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
        }
    }
    let mean_neighbour = total / (4 * s.len()) as f64;
    assert!(mean_neighbour < 6.0, "{mean_neighbour}°");
    // The area is that of a smooth bunny, well below the staircase's N·h².
    let a = area(&s, &n);
    assert!(a < 0.8 * s.len() as f64 && a > 0.55 * s.len() as f64, "{a}");
}

#[test]
fn caller_normals_and_measures_are_validated() {
    let s = surface(&Sphere::unit(), 0.2);
    assert!(NormalField::from_vectors(&s, vec![[0.0, 0.0, 1.0]; 3]).is_err());
    let mut v = vec![[0.0, 0.0, 2.0]; s.len()];
    let n = NormalField::from_vectors(&s, v.clone()).unwrap();
    assert_eq!(n.as_slice()[0], [0.0, 0.0, 1.0]);
    v[5] = [0.0, 0.0, 0.0];
    assert!(NormalField::from_vectors(&s, v.clone()).is_err());
    v[5] = [f64::NAN, 0.0, 1.0];
    assert!(NormalField::from_vectors(&s, v).is_err());
    assert!(SurfelMeasures::from_values(&s, vec![1.0; s.len() - 1]).is_err());
    let mut m = vec![0.01; s.len()];
    m[0] = -1.0;
    assert!(SurfelMeasures::from_values(&s, m).is_err());
    assert!(IntegralInvariant::new(f64::NAN, 0.33, 0.1).is_err());
    assert!(IntegralInvariant::new(3.0, 2.0, 0.1).is_err());
}
