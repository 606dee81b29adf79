//! Heat diffusion on digital surfaces: implicit Euler steps solved by conjugate gradient on the
//! symmetric positive definite form, and the direct heat-kernel solution.
//!
//! One implicit step `(I − τL) g = g₀` is solved as `(M − τ·M·L) g = M g₀` with `M = diag(w)`
//! the operator's weights: `M·L` is symmetric and `−M·L` positive semi-definite for the
//! positive-weight operators, so the system is SPD and CG converges; for the heat operator its
//! condition number is about `1 + τ/t` (spectrum of `L` in `[−1/t, 0]`). Matrix-free: one
//! application of `L` per iteration, Jacobi preconditioning with `diag(M − τML)`.

use crate::error::{ensure_positive, Error, Result};
use crate::operators::LaplaceOperator;
use crate::preconditioner::NearFieldFactor;

/// Convergence report of a CG solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgReport {
    /// Iterations performed.
    pub iterations: usize,
    /// Final relative residual `‖b − A g‖₂ / ‖b‖₂`.
    pub relative_residual: f64,
}

/// Solves `(M − τ·M·L) g = M g₀` by preconditioned CG to relative residual `tolerance`
/// (at most `max_iterations`). Errors when it does not converge (e.g. an operator whose
/// `−M·L` is not PSD with too large a τ).
pub fn implicit_step(
    op: &dyn LaplaceOperator,
    g0: &[f64],
    tau: f64,
    tolerance: f64,
    max_iterations: usize,
) -> Result<(Vec<f64>, CgReport)> {
    implicit_step_with(op, g0, tau, tolerance, max_iterations, None, None)
}

/// [`implicit_step`], preconditioned by `near_field` (the factor of `M + τ·c·S_near`) instead
/// of Jacobi when given, and started from `start` (default `g₀`; e.g. a shorter step's
/// solution, much closer to a long step's than `g₀` is).
pub(crate) fn implicit_step_with(
    op: &dyn LaplaceOperator,
    g0: &[f64],
    tau: f64,
    tolerance: f64,
    max_iterations: usize,
    near_field: Option<&NearFieldFactor>,
    start: Option<&[f64]>,
) -> Result<(Vec<f64>, CgReport)> {
    crate::operators::ensure_self_adjoint(op)?;
    let n = op.len();
    if g0.len() != n {
        return Err(Error::InvalidArgument(format!(
            "initial values have length {}, operator size {n}",
            g0.len()
        )));
    }
    if start.is_some_and(|x| x.len() != n) {
        return Err(Error::InvalidArgument(format!(
            "a start of length {} for operator size {n}",
            start.map_or(0, |x| x.len())
        )));
    }
    let tau = ensure_positive("time step tau", tau)?;
    let tolerance = ensure_positive("CG tolerance", tolerance)?;
    let w = op.weights();
    if w.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(Error::InvalidArgument(
            "implicit diffusion needs positive weights (measures or areas)".into(),
        ));
    }
    let diag = op.diagonal();
    let precond: Vec<f64> = (0..n)
        .map(|i| 1.0 / (w[i] * (1.0 - tau * diag[i])))
        .collect();
    let mut lx = vec![0.0; n];
    let mut apply = |x: &[f64], out: &mut [f64]| -> Result<()> {
        op.apply(x, &mut lx)?;
        for i in 0..n {
            out[i] = w[i] * (x[i] - tau * lx[i]);
        }
        Ok(())
    };
    let b: Vec<f64> = (0..n).map(|i| w[i] * g0[i]).collect();
    let precond = match near_field {
        Some(factor) => Preconditioner::NearField(factor),
        None => Preconditioner::Jacobi(&precond),
    };
    conjugate_gradient(
        &mut apply,
        &b,
        &precond,
        start.unwrap_or(g0).to_vec(),
        tolerance,
        max_iterations,
    )
}

/// How CG preconditions its residual: `z = P⁻¹ r`.
pub(crate) enum Preconditioner<'a> {
    /// `P` diagonal; the slice holds `1/P_ii` (Jacobi).
    Jacobi(&'a [f64]),
    /// `P` a factored sparse matrix (the kernel's near field, see [`crate::preconditioner`]).
    NearField(&'a NearFieldFactor),
}

impl Preconditioner<'_> {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        match self {
            Preconditioner::Jacobi(inverse) => {
                for ((z, r), d) in z.iter_mut().zip(r).zip(inverse.iter()) {
                    *z = d * r;
                }
            }
            Preconditioner::NearField(factor) => factor.solve(r, z),
        }
    }
}

/// A linear map applied in place: `out = A·x`.
pub(crate) type LinearMap<'a> = dyn FnMut(&[f64], &mut [f64]) -> Result<()> + 'a;

/// Preconditioned conjugate gradient for a symmetric positive (semi-)definite `apply`, from
/// `x`, to relative residual `‖b − Ax‖₂ ≤ tolerance·‖b‖₂`, preconditioned by `precond`.
/// A singular PSD system converges when `b` is in the range of `A` (e.g. Poisson problems
/// whose right-hand side sums to zero). Errors on breakdown (`InvalidArgument`: not positive
/// definite) or non-convergence ([`Error::NotConverged`]).
///
/// Why not faer's matrix-free `conjugate_gradient`: its operator trait (`LinOp::apply`) cannot
/// fail, while applying a kernel operator can (the a-posteriori accuracy check may re-plan a
/// transform, which can run out of memory), and that error must reach the caller as a status,
/// not a panic inside faer; this loop is 30 lines and keeps the published iteration counts.
pub(crate) fn conjugate_gradient(
    apply: &mut LinearMap,
    b: &[f64],
    precond: &Preconditioner,
    mut x: Vec<f64>,
    tolerance: f64,
    max_iterations: usize,
) -> Result<(Vec<f64>, CgReport)> {
    let n = b.len();
    let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    if bnorm == 0.0 {
        return Ok((
            vec![0.0; n],
            CgReport {
                iterations: 0,
                relative_residual: 0.0,
            },
        ));
    }
    let mut ax = vec![0.0; n];
    apply(&x, &mut ax)?;
    let mut r: Vec<f64> = (0..n).map(|i| b[i] - ax[i]).collect();
    let mut z = vec![0.0; n];
    precond.apply(&r, &mut z);
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut ap = vec![0.0; n];
    for it in 0..max_iterations {
        crate::context::check()?;
        let rnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        // Progress: the residual's way down to the tolerance, on a log scale.
        crate::context::report((rnorm / bnorm).ln() / tolerance.ln());
        if rnorm <= tolerance * bnorm {
            return Ok((
                x,
                CgReport {
                    iterations: it,
                    relative_residual: rnorm / bnorm,
                },
            ));
        }
        apply(&p, &mut ap)?;
        let pap: f64 = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        if pap.is_nan() || pap <= 0.0 {
            return Err(Error::InvalidArgument(format!(
                "CG breakdown (pᵀAp = {pap}): the system is not positive definite"
            )));
        }
        let alpha = rz / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        precond.apply(&r, &mut z);
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    let rnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
    Err(Error::NotConverged(format!(
        "CG did not converge in {max_iterations} iterations (relative residual {:.2e})",
        rnorm / bnorm
    )))
}

/// The direct heat-kernel solution from a unit mass at `source`: `g(x) = e^{−|x − x₀|²/4t}/(4πt)`
/// (eq. 7's ambient heat kernel), at `points`.
pub fn heat_kernel_from_point(points: &[[f64; 3]], source: [f64; 3], t: f64) -> Result<Vec<f64>> {
    let t = ensure_positive("diffusion time t", t)?;
    Ok(points
        .iter()
        .map(|p| {
            let d2: f64 = (0..3).map(|a| (p[a] - source[a]).powi(2)).sum();
            (-d2 / (4.0 * t)).exp() / (4.0 * std::f64::consts::PI * t)
        })
        .collect())
}

/// Coefficient of variation (std / mean) of `values` over the indices `ring` — an isotropy
/// number: 0 when diffusion from a point depends on distance only.
pub fn coefficient_of_variation(values: &[f64], ring: &[usize]) -> Result<f64> {
    if ring.is_empty() {
        return Err(Error::InvalidArgument("empty ring".into()));
    }
    let n = ring.len() as f64;
    let mean = ring.iter().map(|&i| values[i]).sum::<f64>() / n;
    let var = ring
        .iter()
        .map(|&i| (values[i] - mean).powi(2))
        .sum::<f64>()
        / n;
    Ok(var.sqrt() / mean.abs())
}

/// Isotropy number of a diffusion from a point: the RMS residual of `ln g` over the surfels
/// `ring` after a least-squares fit `ln g ≈ a + b·d + c·d²` in the distance `d` to the source.
/// It is the coefficient of variation at equal distance generalised to a ring of finite width:
/// 0 when `g` depends on the distance only; ≈ the relative spread of `g` otherwise.
pub fn radial_residual(values: &[f64], distances: &[f64], ring: &[usize]) -> Result<f64> {
    if ring.len() < 4 {
        return Err(Error::InvalidArgument(
            "the ring needs at least 4 surfels".into(),
        ));
    }
    if ring.iter().any(|&i| values[i].is_nan() || values[i] <= 0.0) {
        return Err(Error::InvalidArgument(
            "diffusion values must be > 0 on the ring".into(),
        ));
    }
    // Normal equations of the quadratic fit.
    let mut m = [[0.0f64; 4]; 3];
    for &i in ring {
        let d = distances[i];
        let basis = [1.0, d, d * d];
        let y = values[i].ln();
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] += basis[r] * basis[c];
            }
            m[r][3] += basis[r] * y;
        }
    }
    for col in 0..3 {
        let piv = (col..3)
            .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
            .unwrap_or(col);
        m.swap(col, piv);
        if m[col][col].abs() < 1e-300 {
            return Err(Error::InvalidArgument(
                "degenerate ring (all at one distance?)".into(),
            ));
        }
        for r in 0..3 {
            if r != col {
                let f = m[r][col] / m[col][col];
                for c in col..4 {
                    m[r][c] -= f * m[col][c];
                }
            }
        }
    }
    let coef = [m[0][3] / m[0][0], m[1][3] / m[1][1], m[2][3] / m[2][2]];
    let ss: f64 = ring
        .iter()
        .map(|&i| {
            let d = distances[i];
            (values[i].ln() - (coef[0] + coef[1] * d + coef[2] * d * d)).powi(2)
        })
        .sum();
    Ok((ss / ring.len() as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operators::{Combinatorial, KernelEvaluation, KernelOperator};
    use crate::shape::Sphere;
    use crate::{digitize, Adjacency, DigitalSurface, Digitization, NormalField, SurfelMeasures};

    #[test]
    fn implicit_step_solves_the_system_and_conserves_mass() {
        let sphere = Sphere::unit();
        let s = DigitalSurface::extract(
            digitize(&sphere, &Digitization::step(0.2)).unwrap(),
            Adjacency::Interior,
        )
        .unwrap();
        let mu = SurfelMeasures::new(&s, &NormalField::exact(&s, &sphere)).unwrap();
        let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::Exact).unwrap();
        let mut g0 = vec![0.0; s.len()];
        g0[10] = 1.0 / mu.values()[10];
        let (g, rep) = implicit_step(&op, &g0, 0.01, 1e-12, 500).unwrap();
        assert!(
            rep.relative_residual <= 1e-12 && rep.iterations < 100,
            "{rep:?}"
        );
        // (I − τL) g = g₀ holds, and the μ-mass is conserved (Lᵀμ = 0 since M·L is symmetric).
        let mut lg = vec![0.0; s.len()];
        op.apply(&g, &mut lg).unwrap();
        for i in 0..s.len() {
            assert!((g[i] - 0.01 * lg[i] - g0[i]).abs() < 1e-9 * g0[10]);
        }
        let mass: f64 = g.iter().zip(mu.values()).map(|(a, b)| a * b).sum();
        assert!((mass - 1.0).abs() < 1e-10, "{mass}");
        assert!(g.iter().all(|v| *v > 0.0), "positivity (M-matrix)");
        let combi = Combinatorial::new(&s);
        assert!(implicit_step(&combi, &g0, 0.1, 1e-10, 500).is_ok());
        assert!(implicit_step(&op, &g0, -1.0, 1e-10, 10).is_err());
        assert!(implicit_step(&op, &g0[1..], 0.1, 1e-10, 10).is_err());
    }

    #[test]
    fn coefficient_of_variation_of_constants_is_zero() {
        assert_eq!(
            coefficient_of_variation(&[2.0, 2.0, 5.0], &[0, 1]).unwrap(),
            0.0
        );
        assert!(coefficient_of_variation(&[1.0], &[]).is_err());
        // A radial function has zero radial residual.
        let d: Vec<f64> = (0..20).map(|i| 0.2 + 0.01 * i as f64).collect();
        let g: Vec<f64> = d.iter().map(|x| (-x * x / 0.04).exp()).collect();
        let ring: Vec<usize> = (0..20).collect();
        assert!(radial_residual(&g, &d, &ring).unwrap() < 1e-12);
        let mut noisy = g.clone();
        noisy[3] *= 1.2;
        assert!(radial_residual(&noisy, &d, &ring).unwrap() > 0.01);
        let g = heat_kernel_from_point(&[[0.0; 3], [1.0, 0.0, 0.0]], [0.0; 3], 0.25).unwrap();
        assert!((g[0] - 1.0 / std::f64::consts::PI).abs() < 1e-15);
        assert!((g[1] / g[0] - (-1.0f64).exp()).abs() < 1e-15);
    }
}
