//! The combinatorial (graph) Laplacian of the surfel adjacency, paper eq. 2.

use super::{check_apply, CsrMatrix, LaplaceOperator};
use crate::error::Result;
use crate::surface::DigitalSurface;
use rayon::prelude::*;

/// `(L u)_w = Σ_{p ∈ adj(w)} (u_p − u_w)` over the 4 surfel neighbours (a neighbour reached
/// through two edges counts twice). Symmetric, `L·1 = 0`, off-diagonals ≥ 0, diagonal −4;
/// weights 1. Not convergent (no metric information). `O(N)` per application.
#[derive(Clone, Debug)]
pub struct Combinatorial {
    neighbors: Vec<[u32; 4]>,
    weights: Vec<f64>,
}

impl Combinatorial {
    /// The combinatorial Laplacian of `surface`'s adjacency.
    pub fn new(surface: &DigitalSurface) -> Combinatorial {
        Combinatorial {
            neighbors: surface.neighbor_table().to_vec(),
            weights: vec![1.0; surface.len()],
        }
    }
}

impl LaplaceOperator for Combinatorial {
    fn name(&self) -> &str {
        "combi"
    }

    fn parameters(&self) -> String {
        String::new()
    }

    fn len(&self) -> usize {
        self.neighbors.len()
    }

    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        check_apply(self.len(), u, out)?;
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            *o = self.neighbors[i]
                .iter()
                .map(|&j| u[j as usize] - u[i])
                .sum();
        });
        Ok(())
    }

    fn diagonal(&self) -> Vec<f64> {
        vec![-4.0; self.len()]
    }

    fn weights(&self) -> &[f64] {
        &self.weights
    }

    fn is_sparse(&self) -> bool {
        true
    }

    fn to_csr(&self, _drop_tolerance: f64) -> Result<CsrMatrix> {
        let mut t = Vec::with_capacity(5 * self.len());
        for (i, nb) in self.neighbors.iter().enumerate() {
            t.push((i as u32, i as u32, -4.0));
            for &j in nb {
                t.push((i as u32, j, 1.0));
            }
        }
        CsrMatrix::from_triplets(self.len(), t)
    }
}
