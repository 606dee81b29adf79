//! The gridded transform against direct sums, within its stated bound.

use super::*;

/// The level-by-level spreading and gathering of lattice points computes the per-point
/// stencil sums (same weights, only the order of additions differs), on isotropic and
/// anisotropic steps, dense and sparse levels.
#[test]
fn lattice_slabs_match_per_point_stencils() {
    for (step, count, extent, t) in [
        ([0.05; 3], 2000, 30, 0.02),
        ([0.02, 0.05, 0.1], 2000, 40, 0.01),
        ([0.05; 3], 300, 120, 0.005),
    ] {
        let coords =
            crate::operators::kernel::points::random_lattice(0x9e37_79b9, count, [extent; 3]);
        let points: Vec<[f64; 3]> = (0..count)
            .map(|i| [0, 1, 2].map(|a| f64::from(coords[a][i]) * step[a]))
            .collect();
        let (lo, hi) = crate::numeric::vec3::bounding_box(&points);
        let plan = GridTransform::plan(count, lo, hi, t, 1e-8, true)
            .unwrap()
            .unwrap();
        let q: Vec<f64> = (0..count).map(|i| ((i * 7 % 13) as f64) - 6.0).collect();
        let direct = plan.transform(&points, &[&q]).remove(0);
        let slabs = LatticeSlabs::new(&plan, &coords, step);
        let fast = plan.transform_lattice(&slabs, &q);
        let scale = direct.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..count {
            assert!(
                (fast[i] - direct[i]).abs() <= 1e-13 * scale,
                "step {step:?}, point {i}: {} vs {}",
                fast[i],
                direct[i]
            );
        }
    }
}

#[test]
fn gridded_sums_match_direct_sums_to_delta() {
    let n = 500;
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let s = i as f64 * 0.618;
            let th = (1.0 - 2.0 * (i as f64 + 0.5) / n as f64).acos();
            [th.sin() * s.cos(), th.sin() * s.sin(), th.cos()]
        })
        .collect();
    let q: Vec<f64> = (0..n).map(|i| 1.0 + 0.5 * (i as f64).sin()).collect();
    for (t, delta) in [(0.03, 1e-12), (0.01, 1e-10), (0.1, 1e-8)] {
        let plan = GridTransform::plan(n, [-1.0; 3], [1.0; 3], t, delta, false)
            .unwrap()
            .unwrap();
        let s = plan.transform(&pts, &[&q]);
        for i in 0..n {
            let exact: f64 = (0..n)
                .map(|j| {
                    let d2: f64 = (0..3).map(|k| (pts[i][k] - pts[j][k]).powi(2)).sum();
                    q[j] * (-d2 / (4.0 * t)).exp()
                })
                .sum();
            let mass: f64 = (0..n)
                .map(|j| {
                    let d2: f64 = (0..3).map(|k| (pts[i][k] - pts[j][k]).powi(2)).sum();
                    q[j].abs() * (-d2 / (4.0 * (t - plan.a))).exp()
                })
                .sum();
            assert!(
                (s[0][i] - exact).abs() <= delta * mass * 4.0,
                "t = {t}: {} vs {exact} (δ·mass {})",
                s[0][i],
                delta * mass
            );
        }
    }
}
