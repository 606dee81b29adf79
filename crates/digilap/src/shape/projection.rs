//! Closest-point projection onto an implicit surface by Newton's method on the Lagrange system.

use super::{dot, norm, sub, ImplicitShape};

/// The outcome of [`project_newton`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectionReport {
    /// The projected point `ξ(x)`.
    pub point: [f64; 3],
    /// `|f(ξ)| / |∇f(ξ)|`: the first-order distance of `ξ` to the surface.
    pub residual: f64,
    /// Newton iterations used (both phases).
    pub iterations: usize,
    /// Whether both phases met their tolerances.
    pub converged: bool,
}

/// Projects `x` onto `f = 0` for a smooth `f`.
///
/// Phase 1 walks to the surface along the gradient (`y ← y − f ∇f/|∇f|²`); phase 2 solves the
/// Lagrange conditions `y − x + λ∇f(y) = 0`, `f(y) = 0` by Newton's method (Jacobian
/// `[[I + λ∇²f, ∇f], [∇fᵀ, 0]]`) with step halving. It converges quadratically to the closest
/// point for `x` within the reach of the surface (closer than the smallest radius of curvature
/// and the medial axis); `scale` is the shape's size, used for the stopping tolerance
/// `1e-15·scale`. Cost: a few dozen evaluations of `f`, `∇f`, `∇²f`.
pub fn project_newton<S: ImplicitShape + ?Sized>(
    shape: &S,
    x: [f64; 3],
    scale: f64,
) -> ProjectionReport {
    let tol = 1e-15 * scale.max(f64::MIN_POSITIVE);
    let mut y = x;
    let mut iterations = 0;
    let mut phase1_ok = false;
    for _ in 0..200 {
        iterations += 1;
        let f = shape.value(y);
        let g = shape.gradient(y);
        let gg = dot(g, g);
        if gg.is_nan() || gg <= 0.0 || !f.is_finite() {
            break;
        }
        let s = f / gg;
        for i in 0..3 {
            y[i] -= s * g[i];
        }
        if (s * gg.sqrt()).abs() <= tol {
            phase1_ok = true;
            break;
        }
    }

    let residual_of = |y: [f64; 3], lambda: f64| -> ([f64; 4], f64) {
        let g = shape.gradient(y);
        let r = [
            y[0] - x[0] + lambda * g[0],
            y[1] - x[1] + lambda * g[1],
            y[2] - x[2] + lambda * g[2],
            shape.value(y) / norm(g).max(f64::MIN_POSITIVE),
        ];
        (
            r,
            (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]).sqrt(),
        )
    };

    let g0 = shape.gradient(y);
    let gg0 = dot(g0, g0);
    let mut lambda = if gg0 > 0.0 {
        dot(sub(x, y), g0) / gg0
    } else {
        0.0
    };
    let (_, mut rnorm) = residual_of(y, lambda);
    let mut phase2_ok = false;
    for _ in 0..60 {
        iterations += 1;
        let g = shape.gradient(y);
        let h = shape.hessian(y);
        let f = shape.value(y);
        let mut m = [[0.0; 5]; 4];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = lambda * h[i][j] + if i == j { 1.0 } else { 0.0 };
            }
            m[i][3] = g[i];
            m[3][i] = g[i];
            m[i][4] = -(y[i] - x[i] + lambda * g[i]);
        }
        m[3][3] = 0.0;
        m[3][4] = -f;
        let Some(step) = solve4(m) else { break };
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let yn = [y[0] + t * step[0], y[1] + t * step[1], y[2] + t * step[2]];
            let ln = lambda + t * step[3];
            let (_, rn) = residual_of(yn, ln);
            if rn.is_finite() && (rn < rnorm || rn <= tol) {
                y = yn;
                lambda = ln;
                rnorm = rn;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        let dy = t * norm([step[0], step[1], step[2]]);
        if !accepted || dy <= tol || rnorm <= tol {
            phase2_ok = accepted || rnorm <= 4.0 * tol;
            break;
        }
    }
    let g = shape.gradient(y);
    ProjectionReport {
        point: y,
        residual: shape.value(y).abs() / norm(g).max(f64::MIN_POSITIVE),
        iterations,
        converged: phase1_ok && phase2_ok,
    }
}

/// Solves the 4×4 system given as an augmented matrix, by Gaussian elimination with partial
/// pivoting; `None` when singular.
fn solve4(mut m: [[f64; 5]; 4]) -> Option<[f64; 4]> {
    for col in 0..4 {
        let piv = (col..4).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[piv][col] == 0.0 || m[piv][col].is_nan() {
            return None;
        }
        m.swap(col, piv);
        for r in col + 1..4 {
            let f = m[r][col] / m[col][col];
            for c in col..5 {
                m[r][c] -= f * m[col][c];
            }
        }
    }
    let mut out = [0.0; 4];
    for r in (0..4).rev() {
        let mut s = m[r][4];
        for c in r + 1..4 {
            s -= m[r][c] * out[c];
        }
        out[r] = s / m[r][r];
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{ExpressionShape, Sphere, Torus};

    #[test]
    fn newton_projection_agrees_with_closed_forms() {
        let sphere_expr = ExpressionShape::parse("x^2 + y^2 + z^2 - 1").unwrap();
        let torus_expr = ExpressionShape::parse("(sqrt(x^2+y^2) - 1)^2 + z^2 - 0.16").unwrap();
        let torus = Torus::new(1.0, 0.4).unwrap();
        let sphere = Sphere::unit();
        for k in 0..100 {
            let t = f64::from(k) * 0.37;
            let p = [
                (1.0 + 0.05 * t.sin()) * t.cos() * (0.7 * t).sin(),
                (1.0 + 0.05 * t.sin()) * t.sin() * (0.7 * t).sin(),
                (1.0 + 0.05 * t.sin()) * (0.7 * t).cos(),
            ];
            let r = project_newton(&sphere_expr, p, 1.0);
            assert!(r.converged);
            assert!(norm(sub(r.point, sphere.project(p))) < 1e-14, "{p:?}");
            let q = [1.2 * t.cos() + 0.03, 1.2 * t.sin(), 0.2 * (3.0 * t).sin()];
            let r = project_newton(&torus_expr, q, 1.4);
            assert!(r.converged);
            assert!(norm(sub(r.point, torus.project(q))) < 1e-13, "{q:?}");
        }
    }
}
