//! The cube of half-side `a` centred at the origin, under any rotation.

use super::{Aabb, ImplicitShape};
use crate::error::{ensure_finite, ensure_positive, Result};
use crate::numeric::{Interval, Scalar};

/// `f(x) = max_i |u_i| − a` with `u = Rᵀ x`, where `R = R_z(rz)·R_y(ry)·R_x(rx)` rotates the
/// axis-aligned cube into place (angles in degrees, right-handed).
///
/// `f` is the exact (Chebyshev-like) distance in the cube's frame; it is not smooth on edges,
/// where the gradient is that of the face with the largest `|u_i|` (ties: lowest index) and the
/// Hessian is zero. The projection is exact: clamping `u` to the cube for outside points, pushing
/// the dominant coordinate to the nearest face for inside points.
#[derive(Clone, Debug, PartialEq)]
pub struct RotatedCube {
    half_side: f64,
    /// Columns are the cube's axes in world coordinates.
    rotation: [[f64; 3]; 3],
    angles_deg: [f64; 3],
}

impl RotatedCube {
    /// A cube of half-side `a` rotated by `(rx, ry, rz)` degrees about x, then y, then z.
    pub fn from_degrees(a: f64, angles_deg: [f64; 3]) -> Result<RotatedCube> {
        let a = ensure_positive("a", a)?;
        for (i, &t) in angles_deg.iter().enumerate() {
            ensure_finite(["rx", "ry", "rz"][i], t)?;
        }
        let [ax, ay, az] = angles_deg.map(f64::to_radians);
        let (sx, cx) = ax.sin_cos();
        let (sy, cy) = ay.sin_cos();
        let (sz, cz) = az.sin_cos();
        let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
        let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
        let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
        let rotation = matmul(rz, matmul(ry, rx));
        Ok(RotatedCube {
            half_side: a,
            rotation,
            angles_deg,
        })
    }

    /// The rotation matrix `R` (world = R · cube frame).
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        self.rotation
    }

    fn to_local(&self, x: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        [0, 1, 2].map(|i| r[0][i] * x[0] + r[1][i] * x[1] + r[2][i] * x[2])
    }

    fn to_world(&self, u: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        [0, 1, 2].map(|i| r[i][0] * u[0] + r[i][1] * u[1] + r[i][2] * u[2])
    }

    fn dominant_axis(u: [f64; 3]) -> usize {
        let mut k = 0;
        for i in 1..3 {
            if u[i].abs() > u[k].abs() {
                k = i;
            }
        }
        k
    }
}

fn matmul(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

impl ImplicitShape for RotatedCube {
    fn describe(&self) -> String {
        let t = self.angles_deg;
        format!(
            "cube:a={},rx={},ry={},rz={}",
            self.half_side, t[0], t[1], t[2]
        )
    }

    fn value(&self, x: [f64; 3]) -> f64 {
        let u = self.to_local(x);
        u[0].abs().max(u[1].abs()).max(u[2].abs()) - self.half_side
    }

    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let u = self.to_local(x);
        let k = Self::dominant_axis(u);
        let s = if u[k] < 0.0 { -1.0 } else { 1.0 };
        let r = &self.rotation;
        [s * r[0][k], s * r[1][k], s * r[2][k]]
    }

    fn hessian(&self, _x: [f64; 3]) -> [[f64; 3]; 3] {
        [[0.0; 3]; 3]
    }

    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        let a = self.half_side;
        let mut u = self.to_local(x);
        if u.iter().all(|v| v.abs() <= a) {
            let k = Self::dominant_axis(u);
            u[k] = if u[k] < 0.0 { -a } else { a };
        } else {
            for v in &mut u {
                *v = v.clamp(-a, a);
            }
        }
        self.to_world(u)
    }

    fn bounds(&self) -> Aabb {
        let r = &self.rotation;
        let e = [0, 1, 2].map(|i| self.half_side * (r[i][0].abs() + r[i][1].abs() + r[i][2].abs()));
        Aabb {
            min: [-e[0], -e[1], -e[2]],
            max: e,
        }
    }

    fn area(&self) -> Option<f64> {
        Some(24.0 * self.half_side * self.half_side)
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let r = &self.rotation;
        let mid = [0, 1, 2].map(|j| 0.5 * (lo[j] + hi[j]));
        let half = [0, 1, 2].map(|j| 0.5 * (hi[j] - lo[j]));
        let mut acc_lo = f64::NEG_INFINITY;
        let mut acc_hi = f64::NEG_INFINITY;
        for i in 0..3 {
            let c: f64 = (0..3).map(|j| r[j][i] * mid[j]).sum();
            let w: f64 = (0..3).map(|j| r[j][i].abs() * half[j]).sum();
            let a = Interval::new(c - w, c + w).abs();
            acc_lo = acc_lo.max(a.lo);
            acc_hi = acc_hi.max(a.hi);
        }
        Interval::new(acc_lo, acc_hi) - Interval::constant(self.half_side)
    }
}
