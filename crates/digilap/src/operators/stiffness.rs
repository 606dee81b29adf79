//! The form shared by the sparse mesh operators: `(L u)_i = (1/a_i)·Σ_j W_ij (u_j − u_i)`.

use super::{check_apply, CsrMatrix};
use crate::error::Result;
use rayon::prelude::*;

/// An off-diagonal stiffness `W` (CSR, no diagonal entries; symmetric for the self-adjoint
/// operators) and a positive row scale `a` (vertex areas, or a normaliser). Writing each row as
/// differences `u_j − u_i` makes `L·1 = 0` exact whatever the rounding of `W`; the diagonal is
/// `−Σ_j W_ij / a_i`. Application `O(nnz)`, parallel over rows.
#[derive(Clone, Debug)]
pub(crate) struct StiffnessForm {
    pub(crate) stiffness: CsrMatrix,
    pub(crate) row_scale: Vec<f64>,
}

impl StiffnessForm {
    /// The form, refusing a row scale that is not positive and finite (an isolated vertex).
    pub(crate) fn new(stiffness: CsrMatrix, row_scale: Vec<f64>) -> Result<StiffnessForm> {
        if let Some(i) = row_scale.iter().position(|&a| !(a > 0.0 && a.is_finite())) {
            return Err(crate::error::Error::InvalidArgument(format!(
                "vertex {i} has no incident face (area {})",
                row_scale[i]
            )));
        }
        Ok(StiffnessForm {
            stiffness,
            row_scale,
        })
    }

    pub(crate) fn len(&self) -> usize {
        self.row_scale.len()
    }

    pub(crate) fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        check_apply(self.len(), u, out)?;
        let s = &self.stiffness;
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let (a, b) = (s.row_ptr[i], s.row_ptr[i + 1]);
            let acc: f64 = s.cols[a..b]
                .iter()
                .zip(&s.vals[a..b])
                .map(|(&j, &w)| w * (u[j as usize] - u[i]))
                .sum();
            *o = acc / self.row_scale[i];
        });
        Ok(())
    }

    pub(crate) fn diagonal(&self) -> Vec<f64> {
        let s = &self.stiffness;
        (0..self.len())
            .map(|i| {
                -s.vals[s.row_ptr[i]..s.row_ptr[i + 1]].iter().sum::<f64>() / self.row_scale[i]
            })
            .collect()
    }

    pub(crate) fn to_csr(&self) -> Result<CsrMatrix> {
        let s = &self.stiffness;
        let diag = self.diagonal();
        let mut t = Vec::with_capacity(s.nnz() + self.len());
        for i in 0..self.len() {
            t.push((i as u32, i as u32, diag[i]));
            for k in s.row_ptr[i]..s.row_ptr[i + 1] {
                t.push((i as u32, s.cols[k], s.vals[k] / self.row_scale[i]));
            }
        }
        CsrMatrix::from_triplets(self.len(), t)
    }
}

/// The [`LaplaceOperator`](super::LaplaceOperator) methods every operator on a
/// [`StiffnessForm`] shares (in its `form` field): size, application, diagonal, sparsity and
/// the exact CSR. Each operator writes its name, parameters and weights itself.
macro_rules! stiffness_form_methods {
    () => {
        fn len(&self) -> usize {
            self.form.len()
        }

        fn apply(&self, u: &[f64], out: &mut [f64]) -> $crate::error::Result<()> {
            self.form.apply(u, out)
        }

        fn diagonal(&self) -> Vec<f64> {
            self.form.diagonal()
        }

        fn is_sparse(&self) -> bool {
            true
        }

        fn to_csr(
            &self,
            _drop_tolerance: f64,
        ) -> $crate::error::Result<$crate::operators::CsrMatrix> {
            self.form.to_csr()
        }
    };
}
pub(crate) use stiffness_form_methods;
