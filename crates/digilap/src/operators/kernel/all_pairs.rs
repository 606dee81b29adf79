//! All-pairs kernel sums: the `O(N²)` reference, exact up to rounding.

use super::points::KernelData;
use super::sum::KernelSum;
use rayon::prelude::*;

/// Sums over every pair (parallel over rows). No approximation.
pub(crate) struct AllPairs;

impl KernelSum for AllPairs {
    fn sums(&self, data: &KernelData, q: &[f64]) -> Vec<f64> {
        let n = data.len();
        (0..n)
            .into_par_iter()
            .map(|i| {
                // Cancelled: the remaining rows are skipped (the caller then returns the error).
                if crate::context::cancelled() {
                    return 0.0;
                }
                (0..n).map(|j| data.kernel(i, j) * q[j]).sum()
            })
            .collect()
    }

    fn laplacian(&self, data: &KernelData, u: &[f64], out: &mut [f64]) -> f64 {
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            if !crate::context::cancelled() {
                *o = data.c * data.row_sum(i, u);
            }
        });
        0.0
    }

    fn diagonal(&self, data: &KernelData) -> Vec<f64> {
        let n = data.len();
        (0..n)
            .into_par_iter()
            .map(|i| {
                if crate::context::cancelled() {
                    return 0.0;
                }
                let s: f64 = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| data.kernel(i, j) * data.weights[j])
                    .sum();
                -data.c * s
            })
            .collect()
    }

    fn describe(&self) -> String {
        "exact".into()
    }
}
