//! The axis-aligned ellipsoid centred at the origin.

use super::{square_range, Aabb, ImplicitShape};
use crate::error::{ensure_positive, Result};
use crate::numeric::Interval;

/// `f(x) = (x/a)² + (y/b)² + (z/c)² − 1`.
///
/// The projection follows Eberly's characterisation: the closest point is
/// `x_i = e_i² y_i / (t + e_i²)` for the root `t` of `Σ (e_i y_i / (t + e_i²))² = 1`
/// (safeguarded Newton on a certified bracket, to full double precision), compared with the
/// degenerate candidates `t = −e_j²` for coordinates `y_j = 0`; it is exact to rounding for every
/// point, including points on the axes and inside.
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipsoid {
    semi_axes: [f64; 3],
}

impl Ellipsoid {
    /// An ellipsoid with semi-axes `a`, `b`, `c` along x, y, z (all finite and > 0).
    pub fn new(a: f64, b: f64, c: f64) -> Result<Ellipsoid> {
        Ok(Ellipsoid {
            semi_axes: [
                ensure_positive("a", a)?,
                ensure_positive("b", b)?,
                ensure_positive("c", c)?,
            ],
        })
    }

    /// Semi-axes along x, y, z.
    pub fn semi_axes(&self) -> [f64; 3] {
        self.semi_axes
    }

    /// Closest point for `y ≥ 0` componentwise.
    fn project_positive(&self, y: [f64; 3]) -> [f64; 3] {
        let e = self.semi_axes;
        let dist2 = |p: [f64; 3]| (0..3).map(|i| (p[i] - y[i]).powi(2)).sum::<f64>();
        let active: Vec<usize> = (0..3).filter(|&i| y[i] > 0.0).collect();
        let mut best: Option<([f64; 3], f64)> = None;
        let mut consider = |p: [f64; 3]| {
            let d = dist2(p);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((p, d));
            }
        };
        if let Some(t) = self.root(&active, y) {
            let mut p = [0.0; 3];
            for &i in &active {
                p[i] = e[i] * e[i] * y[i] / (t + e[i] * e[i]);
            }
            consider(p);
        }
        // Degenerate stationary points: t = −e_j² with x_j ≠ 0 although y_j = 0.
        for j in (0..3).filter(|&j| y[j] == 0.0) {
            let ej2 = e[j] * e[j];
            if active.iter().any(|&i| e[i] * e[i] <= ej2) {
                continue;
            }
            let mut p = [0.0; 3];
            let mut s = 0.0;
            for &i in &active {
                p[i] = e[i] * e[i] * y[i] / (e[i] * e[i] - ej2);
                s += (p[i] / e[i]).powi(2);
            }
            if s < 1.0 {
                p[j] = e[j] * (1.0 - s).sqrt();
                consider(p);
            }
        }
        best.map(|(p, _)| p).unwrap_or([0.0; 3])
    }

    /// Root of `F(t) = Σ_{i∈P} (e_i y_i / (t + e_i²))² − 1` on `(−min e_i², ∞)`; F decreases
    /// and is convex there.
    fn root(&self, active: &[usize], y: [f64; 3]) -> Option<f64> {
        let e = self.semi_axes;
        let m = active.iter().map(|&i| e[i]).fold(f64::INFINITY, f64::min);
        if !m.is_finite() {
            return None;
        }
        let ym = active
            .iter()
            .filter(|&&i| e[i] == m)
            .map(|&i| y[i])
            .fold(0.0, f64::max);
        let f = |t: f64| -> (f64, f64) {
            let mut v = -1.0;
            let mut d = 0.0;
            for &i in active {
                let q = e[i] * y[i] / (t + e[i] * e[i]);
                v += q * q;
                d += -2.0 * q * q / (t + e[i] * e[i]);
            }
            (v, d)
        };
        let norm_ey = active
            .iter()
            .map(|&i| (e[i] * y[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let mut lo = -m * m + m * ym; // F(lo) ≥ 0
        let mut hi = -m * m + norm_ey; // F(hi) ≤ 0
        let mut t = hi;
        for _ in 0..300 {
            let (v, d) = f(t);
            if v == 0.0 {
                return Some(t);
            }
            if v > 0.0 {
                lo = lo.max(t);
            } else {
                hi = hi.min(t);
            }
            let mut next = t - v / d;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if next == t || hi - lo <= 4.0 * f64::EPSILON * hi.abs().max(lo.abs()) {
                return Some(next);
            }
            t = next;
        }
        Some(t)
    }
}

impl ImplicitShape for Ellipsoid {
    fn describe(&self) -> String {
        let e = self.semi_axes;
        format!("ellipsoid:a={},b={},c={}", e[0], e[1], e[2])
    }

    fn value(&self, x: [f64; 3]) -> f64 {
        let e = self.semi_axes;
        (x[0] / e[0]).powi(2) + (x[1] / e[1]).powi(2) + (x[2] / e[2]).powi(2) - 1.0
    }

    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let e = self.semi_axes;
        [
            2.0 * x[0] / (e[0] * e[0]),
            2.0 * x[1] / (e[1] * e[1]),
            2.0 * x[2] / (e[2] * e[2]),
        ]
    }

    fn hessian(&self, _x: [f64; 3]) -> [[f64; 3]; 3] {
        let e = self.semi_axes;
        let mut h = [[0.0; 3]; 3];
        for i in 0..3 {
            h[i][i] = 2.0 / (e[i] * e[i]);
        }
        h
    }

    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        let y = [x[0].abs(), x[1].abs(), x[2].abs()];
        let p = self.project_positive(y);
        [
            p[0].copysign(x[0]),
            p[1].copysign(x[1]),
            p[2].copysign(x[2]),
        ]
    }

    fn bounds(&self) -> Aabb {
        let e = self.semi_axes;
        Aabb {
            min: [-e[0], -e[1], -e[2]],
            max: e,
        }
    }

    /// Area by quadrature of `∫∫ |X_u × X_φ| du dφ` with `u = cos θ`: the integrand is analytic,
    /// so 96-point Gauss–Legendre in `u` and the 192-point trapezoid rule in `φ` (periodic)
    /// converge to rounding.
    fn area(&self) -> Option<f64> {
        let [a, b, c] = self.semi_axes;
        let (nodes, weights) = gauss_legendre(96);
        let m = 192;
        let mut total = 0.0;
        for (u, w) in nodes.iter().zip(&weights) {
            let s2 = 1.0 - u * u;
            let mut ring = 0.0;
            for j in 0..m {
                let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / m as f64;
                let (sp, cp) = phi.sin_cos();
                ring += (b * b * c * c * s2 * cp * cp
                    + a * a * c * c * s2 * sp * sp
                    + a * a * b * b * u * u)
                    .sqrt();
            }
            total += w * ring * 2.0 * std::f64::consts::PI / m as f64;
        }
        Some(total)
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let e = self.semi_axes;
        let mut acc = Interval::new(-1.0, -1.0);
        for i in 0..3 {
            acc = acc + square_range(lo[i] / e[i], hi[i] / e[i]);
        }
        acc
    }
}

/// Gauss–Legendre nodes and weights on `[−1, 1]` (Newton on the Legendre recurrence).
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        nodes[i] = x;
        weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    (nodes, weights)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::project_newton;

    #[test]
    fn area_matches_closed_forms_for_spheroids() {
        let pi = std::f64::consts::PI;
        let sphere = Ellipsoid::new(1.3, 1.3, 1.3).unwrap();
        assert!((sphere.area().unwrap() - 4.0 * pi * 1.69).abs() < 1e-12);
        // Oblate spheroid a = b = 1, c = 0.6: S = 2π(1 + (1 − e²)/e · atanh e), e² = 1 − c².
        let e = (1.0f64 - 0.36).sqrt();
        let oblate = 2.0 * pi * (1.0 + (1.0 - e * e) / e * e.atanh());
        let s = Ellipsoid::new(1.0, 1.0, 0.6).unwrap().area().unwrap();
        assert!((s - oblate).abs() < 1e-12 * oblate, "{s} vs {oblate}");
        // Prolate a = b = 0.6, c = 1: S = 2π b² (1 + c/(b e) asin e), e² = 1 − b²/c².
        let e = (1.0f64 - 0.36).sqrt();
        let prolate = 2.0 * pi * 0.36 * (1.0 + 1.0 / (0.6 * e) * e.asin());
        let s = Ellipsoid::new(0.6, 0.6, 1.0).unwrap().area().unwrap();
        assert!((s - prolate).abs() < 1e-12 * prolate, "{s} vs {prolate}");
    }

    #[test]
    fn agrees_with_newton_and_handles_axes() {
        let el = Ellipsoid::new(1.0, 0.8, 0.6).unwrap();
        // On the axes the closest point is the axis end (outside / near the surface).
        assert_eq!(el.project([0.0, 0.0, 0.65]), [0.0, 0.0, 0.6]);
        assert_eq!(el.project([-1.2, 0.0, 0.0]), [-1.0, 0.0, 0.0]);
        // Deep inside on the long axis, the closest point leaves the axis (degenerate case).
        let p = el.project([0.1, 0.0, 0.0]);
        assert!(p[2].abs() > 0.5 && el.value(p).abs() < 1e-15);
        // The centre projects to an end of the shortest axis.
        let c = el.project([0.0, 0.0, 0.0]);
        assert!((c[2].abs() - 0.6).abs() < 1e-15);
        for k in 0..50 {
            let t = f64::from(k) * 0.61;
            let x = [
                1.02 * t.cos() * t.sin(),
                0.79 * t.sin() * t.sin(),
                0.62 * t.cos(),
            ];
            let a = el.project(x);
            let b = project_newton(&el, x, 1.0).point;
            let d = (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
            assert!(d < 1e-14, "{x:?}: {a:?} vs {b:?}");
        }
    }
}
