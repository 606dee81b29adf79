//! Richardson extrapolation of the heat operator: `2·L_{t/2} − L_t`.

use super::{check_apply, CsrMatrix, KernelOperator, LaplaceOperator};
use crate::error::Result;

/// `L = 2·L_{t/2} − L_t` for a kernel operator `L_t`: removes the `O(t)` bias of `L_t u = Δu +
/// O(t)`. Same weights as `L_t` (so `diag(w)·L` is symmetric) and `L·1 = 0`, but off-diagonals
/// `c(2·4·K_{t/2} − K_t)w_j` turn negative at large distances: no POS, and PSD is not
/// guaranteed.
#[derive(Clone, Debug)]
pub struct Extrapolated {
    half: KernelOperator,
    full: KernelOperator,
    name: String,
}

impl Extrapolated {
    /// Extrapolates `base` (at its time `t`).
    pub fn new(base: KernelOperator) -> Result<Extrapolated> {
        let half = base.with_time(0.5 * base.t())?;
        let name = format!("{}-extrapolated", base.name());
        Ok(Extrapolated {
            half,
            full: base,
            name,
        })
    }
}

impl LaplaceOperator for Extrapolated {
    fn name(&self) -> &str {
        &self.name
    }

    fn parameters(&self) -> String {
        self.full.parameters()
    }

    fn heat_kernel(&self) -> Option<&KernelOperator> {
        self.full.heat_kernel()
    }

    fn half_time_kernel(&self) -> Option<&KernelOperator> {
        self.half.heat_kernel()
    }

    fn len(&self) -> usize {
        self.full.len()
    }

    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        check_apply(self.len(), u, out)?;
        let mut tmp = vec![0.0; self.len()];
        self.half.apply(u, out)?;
        self.full.apply(u, &mut tmp)?;
        for (o, t) in out.iter_mut().zip(&tmp) {
            *o = 2.0 * *o - t;
        }
        Ok(())
    }

    fn apply_block(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        super::check_block(self.len(), u, out)?;
        let mut tmp = vec![0.0; u.len()];
        self.half.apply_block(u, out)?;
        self.full.apply_block(u, &mut tmp)?;
        for (o, t) in out.iter_mut().zip(&tmp) {
            *o = 2.0 * *o - t;
        }
        Ok(())
    }

    fn diagonal(&self) -> Vec<f64> {
        let (a, b) = (self.half.diagonal(), self.full.diagonal());
        a.iter().zip(&b).map(|(x, y)| 2.0 * x - y).collect()
    }

    fn weights(&self) -> &[f64] {
        self.full.weights()
    }

    fn to_csr(&self, drop_tolerance: f64) -> Result<CsrMatrix> {
        let (a, b) = (
            self.half.to_csr(drop_tolerance)?,
            self.full.to_csr(drop_tolerance)?,
        );
        let mut t = Vec::with_capacity(a.nnz() + b.nnz());
        for (m, f) in [(&a, 2.0), (&b, -1.0)] {
            for i in 0..m.n {
                for k in m.row_ptr[i]..m.row_ptr[i + 1] {
                    t.push((i as u32, m.cols[k], f * m.vals[k]));
                }
            }
        }
        CsrMatrix::from_triplets(self.len(), t)
    }
}
