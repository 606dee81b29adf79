//! `Eigenpairs`: the computed pairs, their residuals and what produced them.

use super::*;

/// Eigenpairs of `(−M·L) x = λ M x`: increasing `λ ≥ 0`, M-orthonormal vectors.
#[derive(Clone, Debug)]
pub struct Eigenpairs {
    pub(super) n: usize,
    pub(super) values: Vec<f64>,
    /// Column-major `n × k`.
    pub(super) vectors: Vec<f64>,
    pub(super) weights: Vec<f64>,
    pub(super) residuals: Vec<f64>,
    pub(super) applications: usize,
    pub(super) method: &'static str,
    pub(super) phases: Vec<(&'static str, f64)>,
    pub(super) approximation: Option<String>,
}

impl Eigenpairs {
    /// Wall-clock seconds of each phase of the computation, in order (for the dense method:
    /// assembly, the eigensolver's reduction, divide and conquer and back-transformation
    /// phases, then the normalisation and residual checks).
    pub fn phases(&self) -> &[(&'static str, f64)] {
        &self.phases
    }

    /// The parameters of the operator approximation the Krylov method ran on (see
    /// `APPROXIMATION_SHARE`), when it used one; the values, vectors' checks and residuals
    /// are those of the operator itself.
    pub fn approximation(&self) -> Option<&str> {
        self.approximation.as_deref()
    }

    /// Number of pairs `k`.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether no pair was computed.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Size `n` of the operator.
    pub fn dimension(&self) -> usize {
        self.n
    }

    /// Eigenvalues `λ_0 ≤ λ_1 ≤ …` of `−L` (length⁻²).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Eigenvector `i` (M-orthonormal, length `n`).
    pub fn vector(&self, i: usize) -> &[f64] {
        &self.vectors[i * self.n..(i + 1) * self.n]
    }

    /// The weights `w` of the inner product `⟨u, v⟩_M = Σ w u v`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Residuals `‖L x_i + λ_i x_i‖_M`, computed from fresh operator applications.
    pub fn residuals(&self) -> &[f64] {
        &self.residuals
    }

    /// The largest residual (0 when empty).
    pub fn residual_max(&self) -> f64 {
        self.residuals.iter().fold(0.0, |m, &r| m.max(r))
    }

    /// Operator applications (or sparse solves) the method used, the final residual check
    /// included.
    pub fn applications(&self) -> usize {
        self.applications
    }

    /// `dense`, `krylov` or `krylov-shift-invert`.
    pub fn method(&self) -> &'static str {
        self.method
    }

    /// Spectral coefficients `c_i = ⟨x_i, f⟩_M` for the first `k` pairs. `O(n·k)`.
    pub fn coefficients(&self, f: &[f64], k: usize) -> Result<Vec<f64>> {
        self.check_function(f, k)?;
        Ok((0..k)
            .map(|i| {
                self.vector(i)
                    .iter()
                    .zip(f)
                    .zip(&self.weights)
                    .map(|((x, f), w)| x * f * w)
                    .sum()
            })
            .collect())
    }

    /// The reconstruction `f^(k) = E_k E_kᵀ M f = Σ_{i<k} ⟨x_i, f⟩_M x_i`: the M-orthogonal
    /// projection of `f` on the first `k` eigenvectors. `O(n·k)`.
    pub fn reconstruct(&self, f: &[f64], k: usize) -> Result<Vec<f64>> {
        let c = self.coefficients(f, k)?;
        let mut out = vec![0.0; self.n];
        for (i, ci) in c.iter().enumerate() {
            for (o, x) in out.iter_mut().zip(self.vector(i)) {
                *o += ci * x;
            }
        }
        Ok(out)
    }

    pub(super) fn check_function(&self, f: &[f64], k: usize) -> Result<()> {
        if f.len() != self.n {
            return Err(Error::InvalidArgument(format!(
                "function of length {} for an operator of size {}",
                f.len(),
                self.n
            )));
        }
        if k > self.len() {
            return Err(Error::InvalidArgument(format!(
                "{k} eigenvectors asked, {} computed",
                self.len()
            )));
        }
        if f.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument(
                "function values must be finite".into(),
            ));
        }
        Ok(())
    }
}
