//! Implicit shapes `X = {x : f(x) ≤ 0}` with value, gradient, Hessian, closest-point projection
//! and interval enclosures (used by the digitizer to skip boxes that are certainly inside or
//! outside).
//!
//! Built-in shapes and their text specifications (see [`parse_shape`]):
//!
//! | spec | shape | `f` |
//! |---|---|---|
//! | `sphere[:radius=r,cx=..,cy=..,cz=..]` | ball of radius r (default 1) | `|x−c|² − r²` |
//! | `ellipsoid:a=..,b=..,c=..` | axis-aligned ellipsoid | `(x/a)² + (y/b)² + (z/c)² − 1` |
//! | `torus:R=..,r=..` | torus of axis z | `(√(x²+y²) − R)² + z² − r²` |
//! | `cube:a=..,rx=..,ry=..,rz=..` | cube of half-side a, rotated (degrees) | `max_i |(Rᵀx)_i| − a` |
//! | `superquadric:a=..` | `x⁴ + y⁴ + z⁴ ≤ a⁴` | `x⁴ + y⁴ + z⁴ − a⁴` |
//! | `spheres:n=..,r=..,seed=..` | n disjoint balls of radius r (defaults 100, 0.02, 1) in `[−1, 1]³` | see [`SphereSet`] |
//! | `poly:EXPR` or `goursat` | any expression (see [`crate::expr`]) | `EXPR` |
//!
//! Lengths are in the same (Euclidean) units as the grid step `h` of the digitization.

mod cube;
mod ellipsoid;
mod expression;
mod projection;
mod sphere;
mod sphere_set;
mod superquadric;
mod torus;

pub use cube::RotatedCube;
pub use ellipsoid::Ellipsoid;
pub use expression::ExpressionShape;
pub use projection::{project_newton, ProjectionReport};
pub use sphere::Sphere;
pub use sphere_set::{SphereSet, MAX_SPHERES};
pub use superquadric::Superquadric;
pub use torus::Torus;

use crate::error::{ensure_finite, ensure_positive, Error, Result};
use crate::numeric::Interval;

/// An axis-aligned box `[min, max]` in Euclidean coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

/// A solid given by an implicit function: inside is `f ≤ 0`, the surface `M` is `f = 0`.
///
/// Implementations must be deterministic: the Gauss digitization is defined by the sign of
/// [`value`](ImplicitShape::value) at lattice points.
pub trait ImplicitShape: Send + Sync {
    /// A short description, e.g. `sphere:radius=1`.
    fn describe(&self) -> String;

    /// `f(x)`; negative inside, positive outside.
    fn value(&self, x: [f64; 3]) -> f64;

    /// `∇f(x)` (points outward on the surface).
    fn gradient(&self, x: [f64; 3]) -> [f64; 3];

    /// `∇²f(x)` (symmetric).
    fn hessian(&self, x: [f64; 3]) -> [[f64; 3]; 3];

    /// The closest point `ξ(x)` of the surface `f = 0` to `x`. Each shape documents its method
    /// and accuracy; for points within the reach of the surface the error is ≤ 1e-12 (relative to
    /// the shape's size) on all built-in shapes.
    fn project(&self, x: [f64; 3]) -> [f64; 3];

    /// A box containing the solid `f ≤ 0`.
    fn bounds(&self) -> Aabb;

    /// An enclosure of `f` over the box `[lo, hi]`. The default carries no information, which
    /// makes the digitizer evaluate every point.
    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let _ = (lo, hi);
        Interval::ENTIRE
    }

    /// The first `count` eigenvalues of `−Δ_M` on the surface, ascending with multiplicity
    /// (length⁻²), when they are known in closed form (the sphere: `l(l+1)/r²`, `2l + 1` times);
    /// `None` by default.
    fn laplacian_spectrum(&self, count: usize) -> Option<Vec<f64>> {
        let _ = count;
        None
    }

    /// The exact area of the surface `f = 0`, when known in closed form or by quadrature to
    /// ~1e-13 relative accuracy.
    fn area(&self) -> Option<f64> {
        None
    }

    /// The outward unit normal `∇f/|∇f|` at `x` (usually a point of the surface).
    fn unit_normal(&self, x: [f64; 3]) -> [f64; 3] {
        let g = self.gradient(x);
        let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if n > 0.0 {
            [g[0] / n, g[1] / n, g[2] / n]
        } else {
            [0.0, 0.0, 0.0]
        }
    }
}

/// A shared shape is the shape: a caller's handle (the C ABI's) can give a recipe its shape
/// without copying it.
impl<S: ImplicitShape + ?Sized> ImplicitShape for std::sync::Arc<S> {
    fn describe(&self) -> String {
        (**self).describe()
    }
    fn value(&self, x: [f64; 3]) -> f64 {
        (**self).value(x)
    }
    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        (**self).gradient(x)
    }
    fn hessian(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        (**self).hessian(x)
    }
    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        (**self).project(x)
    }
    fn bounds(&self) -> Aabb {
        (**self).bounds()
    }
    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        (**self).interval(lo, hi)
    }
    fn laplacian_spectrum(&self, count: usize) -> Option<Vec<f64>> {
        (**self).laplacian_spectrum(count)
    }
    fn area(&self) -> Option<f64> {
        (**self).area()
    }
    fn unit_normal(&self, x: [f64; 3]) -> [f64; 3] {
        (**self).unit_normal(x)
    }
}

/// DGtal's `goursat` polynomial shape (as in its `Shortcuts` polynomial list).
pub const GOURSAT: &str = "-1*(8-0.03*x^4-0.03*y^4-0.03*z^4+2*x^2+2*y^2+2*z^2)";

/// Parses a shape specification such as `sphere`, `sphere:radius=2`, `ellipsoid:a=1,b=0.8,c=0.6`,
/// `torus:R=1,r=0.4`, `cube:a=1,rx=10,ry=20,rz=30`, `superquadric:a=1`, `poly:EXPR`, `goursat`.
///
/// Unknown names, unknown or repeated keys, and non-finite or non-positive sizes are errors.
pub fn parse_shape(spec: &str) -> Result<Box<dyn ImplicitShape>> {
    let spec = spec.trim();
    let (name, rest) = match spec.split_once(':') {
        Some((n, r)) => (n.trim(), r.trim()),
        None => (spec, ""),
    };
    if name == "poly" {
        return Ok(Box::new(ExpressionShape::parse(rest)?));
    }
    if name == "goursat" && rest.is_empty() {
        return Ok(Box::new(ExpressionShape::parse(GOURSAT)?));
    }
    let params = Params::parse(rest)?;
    let shape: Box<dyn ImplicitShape> = match name {
        "sphere" => {
            let mut p = params;
            let r = p.positive("radius", 1.0)?;
            let c = [
                p.finite("cx", 0.0)?,
                p.finite("cy", 0.0)?,
                p.finite("cz", 0.0)?,
            ];
            p.finish(name)?;
            Box::new(Sphere::new(c, r)?)
        }
        "ellipsoid" => {
            let mut p = params;
            let (a, b, c) = (
                p.positive("a", 1.0)?,
                p.positive("b", 0.8)?,
                p.positive("c", 0.6)?,
            );
            p.finish(name)?;
            Box::new(Ellipsoid::new(a, b, c)?)
        }
        "torus" => {
            let mut p = params;
            let (big, small) = (p.positive("R", 1.0)?, p.positive("r", 0.4)?);
            p.finish(name)?;
            Box::new(Torus::new(big, small)?)
        }
        "cube" => {
            let mut p = params;
            let a = p.positive("a", 1.0)?;
            let angles = [
                p.finite("rx", 0.0)?,
                p.finite("ry", 0.0)?,
                p.finite("rz", 0.0)?,
            ];
            p.finish(name)?;
            Box::new(RotatedCube::from_degrees(a, angles)?)
        }
        "superquadric" => {
            let mut p = params;
            let a = p.positive("a", 1.0)?;
            p.finish(name)?;
            Box::new(Superquadric::new(a)?)
        }
        "spheres" => {
            let mut p = params;
            let n = p.integer("n", 100, MAX_SPHERES as u64)?;
            let r = p.positive("r", 0.02)?;
            let seed = p.integer("seed", 1, 1 << 53)?;
            p.finish(name)?;
            Box::new(SphereSet::new(n as usize, r, seed)?)
        }
        _ => {
            return Err(Error::Parse(format!(
                "unknown shape '{name}' (expected sphere, ellipsoid, torus, cube, superquadric, \
                 spheres, goursat or poly:EXPR)"
            )))
        }
    };
    Ok(shape)
}

/// `key=value` pairs of a shape spec; every key must be consumed exactly once.
struct Params(Vec<(String, f64)>);

impl Params {
    fn parse(text: &str) -> Result<Params> {
        let mut out: Vec<(String, f64)> = Vec::new();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| Error::Parse(format!("expected key=value, got '{item}'")))?;
            let k = k.trim().to_string();
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| Error::Parse(format!("invalid number for '{k}': '{}'", v.trim())))?;
            if out.iter().any(|(key, _)| *key == k) {
                return Err(Error::Parse(format!("parameter '{k}' given twice")));
            }
            out.push((k, v));
        }
        Ok(Params(out))
    }

    fn take(&mut self, key: &str) -> Option<f64> {
        let i = self.0.iter().position(|(k, _)| k == key)?;
        Some(self.0.remove(i).1)
    }

    fn finite(&mut self, key: &str, default: f64) -> Result<f64> {
        ensure_finite(key, self.take(key).unwrap_or(default))
    }

    fn positive(&mut self, key: &str, default: f64) -> Result<f64> {
        ensure_positive(key, self.take(key).unwrap_or(default))
    }

    /// A whole number in `[0, max]`.
    fn integer(&mut self, key: &str, default: u64, max: u64) -> Result<u64> {
        let v = self.take(key).unwrap_or(default as f64);
        if !(v.fract() == 0.0 && (0.0..=max as f64).contains(&v)) {
            return Err(Error::Parse(format!(
                "'{key}' must be a whole number in [0, {max}], got {v}"
            )));
        }
        Ok(v as u64)
    }

    fn finish(self, shape: &str) -> Result<()> {
        match self.0.first() {
            None => Ok(()),
            Some((k, _)) => Err(Error::Parse(format!(
                "unknown parameter '{k}' for shape '{shape}'"
            ))),
        }
    }
}

pub(crate) use crate::numeric::vec3::{dot, norm, sub};

/// Range of `t²` for `t ∈ [lo, hi]`.
pub(crate) fn square_range(lo: f64, hi: f64) -> Interval {
    use crate::numeric::Scalar;
    Interval::new(lo, hi).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_with_defaults_and_reject_garbage() {
        for ok in [
            "sphere",
            "sphere:radius=2",
            "ellipsoid:a=1,b=0.8,c=0.6",
            "torus:R=1,r=0.4",
            "cube:a=1,rx=10,ry=20,rz=30",
            "superquadric:a=1",
            "spheres:n=20,r=0.05,seed=7",
            "poly:x^2+y^2+z^2-1",
            "goursat",
        ] {
            assert!(parse_shape(ok).is_ok(), "{ok}");
        }
        for bad in [
            "blob",
            "sphere:radius=-1",
            "sphere:radius=nan",
            "sphere:radius=inf",
            "sphere:r=1",
            "sphere:radius=1,radius=2",
            "torus:R=1,r",
            "poly:",
            "poly:x^2+",
            "spheres:n=0",
            "spheres:n=2.5",
            "spheres:seed=-1",
            "spheres:r=0.5",
            "spheres:n=100000,r=0.2",
        ] {
            assert!(parse_shape(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn gradients_and_hessians_match_finite_differences() {
        let shapes = [
            "sphere:radius=1.3,cx=0.1",
            "ellipsoid:a=1,b=0.8,c=0.6",
            "torus:R=1,r=0.4",
            "superquadric:a=1",
            "goursat",
        ];
        let p = [0.37, -0.52, 0.61];
        let eps = 1e-5;
        for s in shapes {
            let shape = parse_shape(s).unwrap();
            let g = shape.gradient(p);
            let hm = shape.hessian(p);
            for i in 0..3 {
                let mut a = p;
                let mut b = p;
                a[i] += eps;
                b[i] -= eps;
                let fd = (shape.value(a) - shape.value(b)) / (2.0 * eps);
                assert!(
                    (fd - g[i]).abs() < 1e-6 * (1.0 + g[i].abs()),
                    "{s} grad {i}"
                );
                let (ga, gb) = (shape.gradient(a), shape.gradient(b));
                for j in 0..3 {
                    let fd2 = (ga[j] - gb[j]) / (2.0 * eps);
                    assert!(
                        (fd2 - hm[i][j]).abs() < 1e-5 * (1.0 + hm[i][j].abs()),
                        "{s} hess {i}{j}"
                    );
                }
            }
        }
    }

    /// ξ(x) lies on the surface, x − ξ(x) is normal there, and no sampled surface point is closer.
    #[test]
    fn projections_are_closest_points_to_1e12() {
        let shapes = [
            "sphere:radius=1.3,cx=0.1,cy=-0.2",
            "ellipsoid:a=1,b=0.8,c=0.6",
            "ellipsoid:a=0.5,b=1.2,c=0.9",
            "torus:R=1,r=0.4",
            "cube:a=1,rx=10,ry=20,rz=30",
            "superquadric:a=1",
            "goursat",
            "spheres:n=30,r=0.1,seed=3",
        ];
        let mut state = 12345u64;
        let mut rnd = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64) / ((1u64 << 53) as f64)
        };
        for s in shapes {
            let shape = parse_shape(s).unwrap();
            let b = shape.bounds();
            let mut tested = 0;
            while tested < 200 {
                let x = [
                    b.min[0] + (b.max[0] - b.min[0]) * rnd(),
                    b.min[1] + (b.max[1] - b.min[1]) * rnd(),
                    b.min[2] + (b.max[2] - b.min[2]) * rnd(),
                ];
                // Points near the surface, where the surfel centroids live.
                let xi0 = shape.project(x);
                if norm(sub(x, xi0)) > 0.1 {
                    continue;
                }
                tested += 1;
                let xi = shape.project(x);
                let scale = 1.0 + norm(xi);
                let g = shape.gradient(xi);
                assert!(
                    shape.value(xi).abs() / norm(g) < 1e-12 * scale,
                    "{s}: f(ξ) = {}",
                    shape.value(xi)
                );
                let d = sub(x, xi);
                if norm(d) > 1e-9 && !s.starts_with("cube") {
                    let c = dot(d, g) / (norm(d) * norm(g));
                    assert!((c.abs() - 1.0).abs() < 1e-12, "{s}: not normal, cos = {c}");
                }
                // Not beaten by a nearby surface point found from random directions.
                for _ in 0..20 {
                    let y = [
                        xi[0] + 0.05 * (rnd() - 0.5),
                        xi[1] + 0.05 * (rnd() - 0.5),
                        xi[2] + 0.05 * (rnd() - 0.5),
                    ];
                    let yp = shape.project(y);
                    assert!(
                        norm(sub(x, yp)) >= norm(d) - 1e-12,
                        "{s}: a closer point exists"
                    );
                }
            }
        }
    }

    #[test]
    fn interval_enclosures_contain_point_values() {
        let shapes = [
            "sphere:radius=1.3,cx=0.1",
            "ellipsoid:a=1,b=0.8,c=0.6",
            "torus:R=1,r=0.4",
            "cube:a=1,rx=10,ry=20,rz=30",
            "superquadric:a=1",
            "goursat",
            "spheres:n=30,r=0.1,seed=3",
            "spheres:n=3000,r=0.01,seed=5",
        ];
        for s in shapes {
            let shape = parse_shape(s).unwrap();
            for (lo, hi) in [
                ([-0.3, 0.2, -1.1], [0.4, 0.9, -0.2]),
                ([-0.05, 0.2, -0.6], [0.02, 0.23, -0.55]),
            ] {
                let i = shape.interval(lo, hi);
                for a in 0..=8 {
                    for b in 0..=8 {
                        for c in 0..=8 {
                            let t = |k: usize, q: i32| lo[k] + (hi[k] - lo[k]) * f64::from(q) / 8.0;
                            let v = shape.value([t(0, a), t(1, b), t(2, c)]);
                            assert!(v >= i.lo - 1e-12 && v <= i.hi + 1e-12, "{s}: {v} ∉ {i:?}");
                        }
                    }
                }
            }
        }
    }
}
