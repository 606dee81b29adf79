//! The torus of axis z centred at the origin.

use super::{norm, square_range, Aabb, ImplicitShape};
use crate::error::{ensure_positive, Error, Result};
use crate::numeric::{Interval, Scalar};

/// Torus of major radius `R` and minor radius `r < R`, axis z, centred at the origin:
/// `f(x) = (√(x² + y²) − R)² + z² − r²`.
///
/// The projection is closed-form: the nearest point `q` of the core circle, then
/// `q + r·(x − q)/|x − q|` (exact to rounding). On the z axis every core point is equally close;
/// the one on the +x side is used.
#[derive(Clone, Debug, PartialEq)]
pub struct Torus {
    major: f64,
    minor: f64,
}

impl Torus {
    /// A torus; requires `0 < r < R`.
    pub fn new(major: f64, minor: f64) -> Result<Torus> {
        let (major, minor) = (ensure_positive("R", major)?, ensure_positive("r", minor)?);
        if minor >= major {
            return Err(Error::InvalidArgument(format!(
                "torus needs r < R (got R = {major}, r = {minor})"
            )));
        }
        Ok(Torus { major, minor })
    }

    /// Major radius `R`.
    pub fn major_radius(&self) -> f64 {
        self.major
    }

    /// Minor radius `r`.
    pub fn minor_radius(&self) -> f64 {
        self.minor
    }

    fn core_point(&self, x: [f64; 3]) -> [f64; 3] {
        let rho = x[0].hypot(x[1]);
        if rho == 0.0 {
            [self.major, 0.0, 0.0]
        } else {
            [self.major * x[0] / rho, self.major * x[1] / rho, 0.0]
        }
    }
}

impl ImplicitShape for Torus {
    fn describe(&self) -> String {
        format!("torus:R={},r={}", self.major, self.minor)
    }

    fn value(&self, x: [f64; 3]) -> f64 {
        let rho = x[0].hypot(x[1]);
        (rho - self.major).powi(2) + x[2] * x[2] - self.minor * self.minor
    }

    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let rho = x[0].hypot(x[1]);
        if rho == 0.0 {
            return [0.0, 0.0, 2.0 * x[2]];
        }
        let s = 2.0 * (rho - self.major) / rho;
        [s * x[0], s * x[1], 2.0 * x[2]]
    }

    fn hessian(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        // f = ρ² − 2Rρ + R² + z² − r²: ∇²(ρ²) = 2 I₂, ∇²ρ = (I₂ − ρ̂ρ̂ᵀ)/ρ.
        let rho = x[0].hypot(x[1]);
        let mut h = [[0.0; 3]; 3];
        h[2][2] = 2.0;
        if rho == 0.0 {
            // ρ is not differentiable on the axis; the torus never reaches it.
            h[0][0] = f64::NAN;
            h[1][1] = f64::NAN;
            return h;
        }
        let u = [x[0] / rho, x[1] / rho];
        for i in 0..2 {
            for j in 0..2 {
                let id = if i == j { 1.0 } else { 0.0 };
                h[i][j] = 2.0 * id - 2.0 * self.major * (id - u[i] * u[j]) / rho;
            }
        }
        h
    }

    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        let q = self.core_point(x);
        let d = [x[0] - q[0], x[1] - q[1], x[2] - q[2]];
        let n = norm(d);
        if n == 0.0 {
            return [q[0], q[1], q[2] + self.minor];
        }
        let s = self.minor / n;
        [q[0] + s * d[0], q[1] + s * d[1], q[2] + s * d[2]]
    }

    fn bounds(&self) -> Aabb {
        let e = self.major + self.minor;
        Aabb {
            min: [-e, -e, -self.minor],
            max: [e, e, self.minor],
        }
    }

    fn area(&self) -> Option<f64> {
        Some(4.0 * std::f64::consts::PI * std::f64::consts::PI * self.major * self.minor)
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let rho = (square_range(lo[0], hi[0]) + square_range(lo[1], hi[1])).sqrt();
        (rho - Interval::constant(self.major)).powi(2) + square_range(lo[2], hi[2])
            - Interval::constant(self.minor * self.minor)
    }
}
