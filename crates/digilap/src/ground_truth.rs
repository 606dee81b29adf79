//! Exact Laplace–Beltrami operators of smooth ambient functions restricted to implicit surfaces.
//!
//! For `F : R³ → R` and the surface `M = {f = 0}` with unit normal `n = ∇f/|∇f|`:
//!
//! `Δ_M F = ΔF − nᵀ(∇²F)n − κ·∂_n F`, with mean-curvature sum `κ = div n = (Δf − nᵀ(∇²f)n)/|∇f|`
//!
//! (κ = 2 on the unit sphere; sign convention `Δ = div ∇`). Derivatives of `F` come from exact
//! forward differentiation of its expression; those of `f` from the shape. Evaluated at the
//! projections `ξ(ṡ)` of the surfel centroids, as the experiments require (`docs/design.md` §1).

use crate::error::{Error, Result};
use crate::expr::Expr;
use crate::shape::ImplicitShape;
use crate::surface::DigitalSurface;
use rayon::prelude::*;

/// `Δ_M F` at the surface point `x` (not projected: `x` should lie on `M`).
pub fn laplace_beltrami_at(shape: &dyn ImplicitShape, function: &Expr, x: [f64; 3]) -> f64 {
    let g = shape.gradient(x);
    let hf = shape.hessian(x);
    let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let n = g.map(|v| v / gn);
    let quad = |h: &[[f64; 3]; 3]| {
        (0..3)
            .map(|i| (0..3).map(|j| n[i] * h[i][j] * n[j]).sum::<f64>())
            .sum::<f64>()
    };
    let kappa = (hf[0][0] + hf[1][1] + hf[2][2] - quad(&hf)) / gn;
    let jet = function.jet(x);
    let lap = jet.h[0][0] + jet.h[1][1] + jet.h[2][2];
    let dn = jet.g[0] * n[0] + jet.g[1] * n[1] + jet.g[2] * n[2];
    lap - quad(&jet.h) - kappa * dn
}

/// The extension `ũ(s) = F(ξ(ṡ))` and the exact `Δ_M F(ξ(ṡ))` for every surfel.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundTruth {
    /// `ũ`, in surfel order.
    pub values: Vec<f64>,
    /// `Δ_M F ∘ ξ`, in surfel order.
    pub laplacian: Vec<f64>,
}

impl GroundTruth {
    /// Computes the extension and exact Laplacian of `function` on `surface` digitized from
    /// `shape`. Fails when a value is not finite (e.g. `log` of a negative number).
    pub fn new(
        surface: &DigitalSurface,
        shape: &dyn ImplicitShape,
        function: &Expr,
    ) -> Result<GroundTruth> {
        GroundTruth::at_points(&surface.positions(), shape, function)
    }

    /// The same at arbitrary points near the shape (projected by `ξ` first): an operator's own
    /// degrees of freedom ([`LaplaceOperator::points`](crate::operators::LaplaceOperator::points),
    /// the pointels of `polygonal`). Fails when a value is not finite.
    pub fn at_points(
        points: &[[f64; 3]],
        shape: &dyn ImplicitShape,
        function: &Expr,
    ) -> Result<GroundTruth> {
        let pairs: Vec<(f64, f64)> = points
            .par_iter()
            .map(|&p| {
                let xi = shape.project(p);
                (function.value(xi), laplace_beltrami_at(shape, function, xi))
            })
            .collect();
        if let Some(i) = pairs
            .iter()
            .position(|(a, b)| !(a.is_finite() && b.is_finite()))
        {
            return Err(Error::InvalidArgument(format!(
                "function '{}' or its Laplacian is not finite at point {i}",
                function.text()
            )));
        }
        let (values, laplacian) = pairs.into_iter().unzip();
        Ok(GroundTruth { values, laplacian })
    }

    /// `(l2, linf)`: RMS and maximum over surfels of `estimate − Δ_M F∘ξ` (`docs/design.md` §1).
    pub fn errors(&self, estimate: &[f64]) -> Result<(f64, f64)> {
        if estimate.len() != self.laplacian.len() || estimate.is_empty() {
            return Err(Error::InvalidArgument(format!(
                "{} estimates for {} surfels",
                estimate.len(),
                self.laplacian.len()
            )));
        }
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        for (e, t) in estimate.iter().zip(&self.laplacian) {
            let d = (e - t).abs();
            sum += d * d;
            max = max.max(d);
        }
        Ok(((sum / estimate.len() as f64).sqrt(), max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{parse_shape, Sphere};

    /// On the unit sphere, a function of one coordinate c has Δ_M F = (1 − c²)F'' − 2cF'.
    #[test]
    fn sphere_closed_forms() {
        let s = Sphere::unit();
        type Case = (&'static str, usize, fn(f64) -> f64);
        let cases: [Case; 4] = [
            ("cos(z)", 2, |c| {
                -c.cos() + c * c * c.cos() + 2.0 * c * c.sin()
            }),
            ("x^2", 0, |c| 2.0 - 6.0 * c * c),
            ("exp(x)", 0, |c| c.exp() * (1.0 - c * c - 2.0 * c)),
            ("y", 1, |c| -2.0 * c),
        ];
        for (text, axis, exact) in cases {
            let f = Expr::parse(text).unwrap();
            for k in 0..40 {
                let th = 0.3 + 0.07 * f64::from(k);
                let ph = 1.1 * f64::from(k);
                let x = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
                let got = laplace_beltrami_at(&s, &f, x);
                let want = exact(x[axis]);
                assert!(
                    (got - want).abs() < 1e-13,
                    "{text} at {x:?}: {got} vs {want}"
                );
            }
        }
        // Radius 2: Δ_M z = −2z/r².
        let s2 = parse_shape("sphere:radius=2").unwrap();
        let z = Expr::parse("z").unwrap();
        let got = laplace_beltrami_at(s2.as_ref(), &z, [0.0, 1.2, 1.6]);
        assert!((got + 2.0 * 1.6 / 4.0).abs() < 1e-14);
    }

    #[test]
    fn torus_coordinate_laplacian() {
        // On a surface, Δ_M x = −κ n_x (the mean-curvature vector); at the outer equator of the
        // torus (R = 1, r = 0.4) κ = 1/r + 1/(R + r).
        let t = parse_shape("torus:R=1,r=0.4").unwrap();
        let x = Expr::parse("x").unwrap();
        let got = laplace_beltrami_at(t.as_ref(), &x, [1.4, 0.0, 0.0]);
        assert!((got + (1.0 / 0.4 + 1.0 / 1.4)).abs() < 1e-13, "{got}");
    }
}
