//! The superquadric `x⁴ + y⁴ + z⁴ ≤ a⁴` (a rounded cube).

use super::{project_newton, square_range, Aabb, ImplicitShape};
use crate::error::{ensure_positive, Result};
use crate::numeric::{Interval, Scalar};

/// `f(x) = x⁴ + y⁴ + z⁴ − a⁴`.
///
/// No closed-form projection exists; [`project_newton`] is used (accuracy ≤ 1e-13·a on the
/// tested points within distance a/10 of the surface).
#[derive(Clone, Debug, PartialEq)]
pub struct Superquadric {
    a: f64,
}

impl Superquadric {
    /// A superquadric of "radius" `a > 0`.
    pub fn new(a: f64) -> Result<Superquadric> {
        Ok(Superquadric {
            a: ensure_positive("a", a)?,
        })
    }
}

impl ImplicitShape for Superquadric {
    fn describe(&self) -> String {
        format!("superquadric:a={}", self.a)
    }

    fn value(&self, x: [f64; 3]) -> f64 {
        x[0].powi(4) + x[1].powi(4) + x[2].powi(4) - self.a.powi(4)
    }

    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        [4.0 * x[0].powi(3), 4.0 * x[1].powi(3), 4.0 * x[2].powi(3)]
    }

    fn hessian(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        let mut h = [[0.0; 3]; 3];
        for i in 0..3 {
            h[i][i] = 12.0 * x[i] * x[i];
        }
        h
    }

    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        project_newton(self, x, self.a).point
    }

    fn bounds(&self) -> Aabb {
        Aabb {
            min: [-self.a; 3],
            max: [self.a; 3],
        }
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let mut acc = Interval::constant(-self.a.powi(4));
        for i in 0..3 {
            acc = acc + square_range(lo[i], hi[i]).powi(2);
        }
        acc
    }
}
