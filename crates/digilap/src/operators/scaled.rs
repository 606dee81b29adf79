//! An operator times a constant factor.

use super::{CsrMatrix, LaplaceOperator};
use crate::error::{ensure_positive, Result};

/// `c·L` for `c > 0` (same weights, same sign convention). Used to put the combinatorial
/// Laplacian in length units: `L_COMBI / h²` approximates `Δ` on flat regions.
pub struct Scaled<O: LaplaceOperator> {
    inner: O,
    factor: f64,
    name: String,
}

impl<O: LaplaceOperator> Scaled<O> {
    /// `factor · inner` (factor finite and > 0).
    pub fn new(inner: O, factor: f64) -> Result<Scaled<O>> {
        let factor = ensure_positive("scale factor", factor)?;
        let name = format!("{}/h2", inner.name());
        Ok(Scaled {
            inner,
            factor,
            name,
        })
    }
}

impl<O: LaplaceOperator> LaplaceOperator for Scaled<O> {
    fn name(&self) -> &str {
        &self.name
    }
    fn parameters(&self) -> String {
        format!("factor={},{}", self.factor, self.inner.parameters())
    }
    fn len(&self) -> usize {
        self.inner.len()
    }
    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        self.inner.apply(u, out)?;
        out.iter_mut().for_each(|v| *v *= self.factor);
        Ok(())
    }
    fn apply_block(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        self.inner.apply_block(u, out)?;
        out.iter_mut().for_each(|v| *v *= self.factor);
        Ok(())
    }
    fn diagonal(&self) -> Vec<f64> {
        self.inner
            .diagonal()
            .into_iter()
            .map(|d| d * self.factor)
            .collect()
    }
    fn weights(&self) -> &[f64] {
        self.inner.weights()
    }
    fn is_sparse(&self) -> bool {
        self.inner.is_sparse()
    }

    fn to_csr(&self, drop_tolerance: f64) -> Result<CsrMatrix> {
        let mut m = self.inner.to_csr(drop_tolerance)?;
        m.vals.iter_mut().for_each(|v| *v *= self.factor);
        Ok(m)
    }
}
