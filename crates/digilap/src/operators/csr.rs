//! Compressed sparse row matrices and Matrix Market output.

use crate::error::{Error, Result};
use std::io::Write;

/// A square sparse matrix in CSR form (column indices sorted within each row, no duplicates).
#[derive(Clone, Debug, PartialEq)]
pub struct CsrMatrix {
    /// Size `n`.
    pub n: usize,
    /// Row `i` occupies `row_ptr[i]..row_ptr[i + 1]` of `cols` and `vals`.
    pub row_ptr: Vec<usize>,
    /// Column indices.
    pub cols: Vec<u32>,
    /// Values.
    pub vals: Vec<f64>,
}

impl CsrMatrix {
    /// Builds a CSR matrix from triplets `(row, col, value)`, summing duplicates. `O(nnz log nnz)`
    /// (parallel sort).
    pub fn from_triplets(n: usize, mut triplets: Vec<(u32, u32, f64)>) -> Result<CsrMatrix> {
        use rayon::prelude::*;
        if let Some(t) = triplets
            .iter()
            .find(|t| t.0 as usize >= n || t.1 as usize >= n)
        {
            return Err(Error::InvalidArgument(format!(
                "triplet ({}, {}) out of range for size {n}",
                t.0, t.1
            )));
        }
        triplets.par_sort_unstable_by_key(|t| (t.0, t.1));
        let mut row_ptr = vec![0usize; n + 1];
        let mut cols = Vec::with_capacity(triplets.len());
        let mut vals: Vec<f64> = Vec::with_capacity(triplets.len());
        let mut last: Option<(u32, u32)> = None;
        for (r, c, v) in triplets {
            if last == Some((r, c)) {
                if let Some(x) = vals.last_mut() {
                    *x += v;
                }
                continue;
            }
            last = Some((r, c));
            row_ptr[r as usize + 1] += 1;
            cols.push(c);
            vals.push(v);
        }
        for i in 0..n {
            row_ptr[i + 1] += row_ptr[i];
        }
        Ok(CsrMatrix {
            n,
            row_ptr,
            cols,
            vals,
        })
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.vals.len()
    }

    /// Entry `(i, j)` (0 when not stored). `O(log row length)`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
        match self.cols[a..b].binary_search(&(j as u32)) {
            Ok(k) => self.vals[a + k],
            Err(_) => 0.0,
        }
    }

    /// The lower triangle (row ≥ column, diagonal included) of the stiffness `S = −W·A` of this
    /// matrix `A = L` with weights `w` (`W·L` symmetric), each off-diagonal entry averaged with
    /// its mirror (equal in exact arithmetic), as faer triplets `(row, column, S_rc)` in row
    /// order. `O(nnz·log(row length))`.
    pub(crate) fn stiffness_lower_triplets(
        &self,
        w: &[f64],
    ) -> Vec<faer::sparse::Triplet<usize, usize, f64>> {
        let mut triplets = Vec::with_capacity(self.nnz() / 2 + self.n);
        for i in 0..self.n {
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.cols[p] as usize;
                if j <= i {
                    let s = if j == i {
                        -w[i] * self.vals[p]
                    } else {
                        -0.5 * (w[i] * self.vals[p] + w[j] * self.get(j, i))
                    };
                    triplets.push(faer::sparse::Triplet::new(i, j, s));
                }
            }
        }
        triplets
    }

    /// `out = A·u` (parallel over rows).
    pub fn mul_vec(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        use rayon::prelude::*;
        super::check_apply(self.n, u, out)?;
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
            *o = self.cols[a..b]
                .iter()
                .zip(&self.vals[a..b])
                .map(|(&c, &v)| v * u[c as usize])
                .sum();
        });
        Ok(())
    }

    /// Writes the matrix in Matrix Market coordinate format (`real general`, 1-based indices,
    /// values with round-trip precision).
    pub fn write_matrix_market(&self, out: &mut impl Write) -> Result<()> {
        let io = |e| Error::io("writing Matrix Market", e);
        writeln!(out, "%%MatrixMarket matrix coordinate real general").map_err(io)?;
        writeln!(
            out,
            "% digilap Laplace-Beltrami operator (sign: Delta = div grad, L*1 = 0)"
        )
        .map_err(io)?;
        writeln!(out, "{} {} {}", self.n, self.n, self.nnz()).map_err(io)?;
        for i in 0..self.n {
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                writeln!(out, "{} {} {:e}", i + 1, self.cols[k] + 1, self.vals[k]).map_err(io)?;
            }
        }
        Ok(())
    }
}

/// Writes the mass matrix `M = diag(weights)` of the generalized problem `(−M·L) x = λ M x`
/// as a Matrix Market coordinate file (symmetric, `n` diagonal entries, shortest round-trip
/// decimal form), so that a reader gets the same `M` as digilap bit for bit. `O(n)`.
pub fn write_mass_matrix_market(weights: &[f64], out: &mut impl Write) -> Result<()> {
    let io = |e| Error::io("writing Matrix Market", e);
    writeln!(out, "%%MatrixMarket matrix coordinate real symmetric").map_err(io)?;
    writeln!(
        out,
        "% digilap mass matrix M = diag(weights): (-M*L) x = lambda M x"
    )
    .map_err(io)?;
    let n = weights.len();
    writeln!(out, "{n} {n} {n}").map_err(io)?;
    for (i, w) in weights.iter().enumerate() {
        writeln!(out, "{} {} {w:e}", i + 1, i + 1).map_err(io)?;
    }
    Ok(())
}
