//! The ball `|x − c| ≤ r`.

use super::{norm, square_range, sub, Aabb, ImplicitShape};
use crate::error::{ensure_finite, ensure_positive, Result};
use crate::numeric::Interval;

/// The ball of centre `c` and radius `r`: `f(x) = |x − c|² − r²`.
///
/// The projection is closed-form (`c + r·(x − c)/|x − c|`, exact to rounding); at the centre
/// itself, where every surface point is closest, it returns `c + r·e_z`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere {
    center: [f64; 3],
    radius: f64,
}

impl Sphere {
    /// A sphere; the radius must be finite and positive, the centre finite.
    pub fn new(center: [f64; 3], radius: f64) -> Result<Sphere> {
        for (i, &c) in center.iter().enumerate() {
            ensure_finite(["cx", "cy", "cz"][i], c)?;
        }
        Ok(Sphere {
            center,
            radius: ensure_positive("radius", radius)?,
        })
    }

    /// The unit sphere centred at the origin.
    pub fn unit() -> Sphere {
        Sphere {
            center: [0.0; 3],
            radius: 1.0,
        }
    }

    /// The centre.
    pub fn center(&self) -> [f64; 3] {
        self.center
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl ImplicitShape for Sphere {
    fn laplacian_spectrum(&self, count: usize) -> Option<Vec<f64>> {
        let r2 = self.radius * self.radius;
        Some(
            (0u32..)
                .flat_map(|l| std::iter::repeat_n(f64::from(l * (l + 1)) / r2, 2 * l as usize + 1))
                .take(count)
                .collect(),
        )
    }

    fn describe(&self) -> String {
        let c = self.center;
        format!(
            "sphere:radius={},cx={},cy={},cz={}",
            self.radius, c[0], c[1], c[2]
        )
    }

    fn value(&self, x: [f64; 3]) -> f64 {
        let d = sub(x, self.center);
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - self.radius * self.radius
    }

    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let d = sub(x, self.center);
        [2.0 * d[0], 2.0 * d[1], 2.0 * d[2]]
    }

    fn hessian(&self, _x: [f64; 3]) -> [[f64; 3]; 3] {
        [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]
    }

    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        let d = sub(x, self.center);
        let n = norm(d);
        let c = self.center;
        if n == 0.0 {
            return [c[0], c[1], c[2] + self.radius];
        }
        let s = self.radius / n;
        [c[0] + s * d[0], c[1] + s * d[1], c[2] + s * d[2]]
    }

    fn bounds(&self) -> Aabb {
        let (c, r) = (self.center, self.radius);
        Aabb {
            min: [c[0] - r, c[1] - r, c[2] - r],
            max: [c[0] + r, c[1] + r, c[2] + r],
        }
    }

    fn area(&self) -> Option<f64> {
        Some(4.0 * std::f64::consts::PI * self.radius * self.radius)
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let mut acc = Interval::new(-self.radius * self.radius, -self.radius * self.radius);
        for i in 0..3 {
            acc = acc + square_range(lo[i] - self.center[i], hi[i] - self.center[i]);
        }
        acc
    }
}
