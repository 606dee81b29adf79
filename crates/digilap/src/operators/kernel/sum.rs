//! The kernel-sum interface: one implementation per evaluation strategy, picked by the planner.

use super::points::{KernelData, PointGroups};
use rayon::prelude::*;

/// One way of evaluating the Gaussian sums of a [`KernelData`]: all pairs, cells within a
/// truncation radius, gridding + FFT, or separable lattice passes.
///
/// Every method takes the data it was planned for (strategies keep only what they precompute).
pub(crate) trait KernelSum: Send + Sync {
    /// Unnormalised sums `s_i = Σ_j K_ij q_j` (the pairs the strategy keeps).
    fn sums(&self, data: &KernelData, q: &[f64]) -> Vec<f64>;

    /// `out = L u`, `(L u)_i = c Σ_j K_ij w_j (u_j − u_i)`; returns an a-posteriori bound on
    /// `max_i |out_i − (L_exact u)_i|` (0 for exact strategies).
    fn laplacian(&self, data: &KernelData, u: &[f64], out: &mut [f64]) -> f64;

    /// [`laplacian`](Self::laplacian) of `count` vectors at once, column-major (`u[j·n + i]`),
    /// into `out` likewise; returns the bound of each. The default applies them one by one;
    /// transforms that share their work across vectors override it.
    fn laplacian_block(
        &self,
        data: &KernelData,
        u: &[f64],
        out: &mut [f64],
        count: usize,
    ) -> Vec<f64> {
        let n = data.len();
        debug_assert_eq!(u.len(), n * count);
        u.chunks_exact(n.max(1))
            .zip(out.chunks_exact_mut(n.max(1)))
            .take(count)
            .map(|(u, out)| self.laplacian(data, u, out))
            .collect()
    }

    /// The diagonal `L_ii = −c Σ_{j≠i} K_ij w_j`.
    fn diagonal(&self, data: &KernelData) -> Vec<f64>;

    /// Text for `parameters()`, e.g. `fast,grid=…,stencil=…`.
    fn describe(&self) -> String;

    /// Whether this is a fast transform (grid or lattice) whose result must be checked against
    /// the tolerance by the caller; direct strategies meet it by construction.
    fn is_transform(&self) -> bool {
        false
    }

    /// A cheaper plan of this strategy for iterative solvers: its Laplacian `L̃` differs from
    /// this one's by at most `accuracy·‖S‖₂` on the symmetric form `S = −W^{1/2} L W^{−1/2}`
    /// (verified on the plan, see [`super::lattice::LatticeSum`]), returned with the verified
    /// bound as a fraction of `‖S‖₂`; `None` when the strategy has none that pays.
    fn relaxed(&self, _data: &KernelData, _accuracy: f64) -> Option<(Box<dyn KernelSum>, f64)> {
        None
    }

    /// The per-pair error δ of a gridded transform (`None` for the others).
    fn grid_delta(&self) -> Option<f64> {
        None
    }
}

/// The exponent `E = max(1, ln(mass/target))` of the truncation radius `R = √(4tE)` at which
/// a Gaussian tail `mass·e^{−R²/4t}` falls to `target`. The one formula behind every
/// tolerance-derived radius: the Laplacian's (`mass = c·Σw`, `target = ε·t`, see
/// [`laplacian_exponent`]) and the unnormalised sums' (`mass = 1`, `target = ε·10⁻³`).
pub(crate) fn tail_exponent(mass: f64, target: f64) -> f64 {
    (mass / target).ln().max(1.0)
}

/// The radius `√(4t·E)` of a tail exponent `E` (length units).
pub(crate) fn radius(t: f64, exponent: f64) -> f64 {
    (4.0 * t * exponent).sqrt()
}

/// The first truncation exponent of the Laplacian at relative tolerance ε: where the crude
/// tail bound `c·Σw·e^{−R²/4t}` is `ε·t` (the Laplacian is O(t) smaller than its halves).
pub(crate) fn laplacian_exponent(data: &KernelData, tolerance: f64) -> f64 {
    tail_exponent(data.c * data.total_weight(), tolerance * data.t)
}

/// `out = L u` through a transform's sums: `c(S[w(u − m)] − (u − m)·S[w])`, `m` the mid-range
/// of `u` (L annihilates constants, and the shift halves the error bound), `degree = S[w]`.
/// Returns `osc(u) = max u − min u`.
pub(crate) fn shifted_laplacian(
    data: &KernelData,
    sums: impl Fn(&[f64]) -> Vec<f64>,
    degree: &[f64],
    u: &[f64],
    out: &mut [f64],
) -> f64 {
    let (lo, hi) = shifted_laplacian_block(data, |q, _| sums(q), degree, u, out, 1, None)[0];
    hi - lo
}

/// [`shifted_laplacian`] of `count` column-major vectors through block sums (`sums` takes and
/// returns point-major blocks, `q[p·count + j]`), each vector shifted by its mid-range on each
/// of `groups` (one group when `None`): the same arithmetic per vector as one at a time, bit for
/// bit. Returns the range `(min, max)` of each vector on each group, `[j·groups + g]`.
pub(crate) fn shifted_laplacian_block(
    data: &KernelData,
    sums: impl Fn(&[f64], usize) -> Vec<f64>,
    degree: &[f64],
    u: &[f64],
    out: &mut [f64],
    count: usize,
    groups: Option<&PointGroups>,
) -> Vec<(f64, f64)> {
    let n = data.len();
    let group_count = groups.map_or(1, |g| g.count);
    let group = |i: usize| groups.map_or(0, |g| g.label[i] as usize);
    let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); group_count * count];
    for (j, col) in u.chunks_exact(n.max(1)).take(count).enumerate() {
        for (i, &v) in col.iter().enumerate() {
            let r = &mut ranges[j * group_count + group(i)];
            *r = (r.0.min(v), r.1.max(v));
        }
    }
    let mids: Vec<f64> = ranges.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect();
    let mid = |j: usize, i: usize| mids[j * group_count + group(i)];
    let mut q = vec![0.0; n * count];
    q.par_chunks_mut(count.max(1))
        .enumerate()
        .for_each(|(i, qi)| {
            for (j, x) in qi.iter_mut().enumerate() {
                *x = (u[j * n + i] - mid(j, i)) * data.weights[i];
            }
        });
    let s = sums(&q, count);
    out.par_chunks_mut(n.max(1))
        .take(count)
        .enumerate()
        .for_each(|(j, col)| {
            for (i, o) in col.iter_mut().enumerate() {
                let v = u[j * n + i] - mid(j, i);
                *o = data.c * (s[i * count + j] - v * degree[i]);
            }
        });
    ranges
}

/// `max_i |d_i|`.
pub(crate) fn max_abs(d: &[f64]) -> f64 {
    d.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The diagonal `−c(S[w]_i − w_i)` from a transform's degrees.
pub(crate) fn diagonal_from_degrees(data: &KernelData, degree: &[f64]) -> Vec<f64> {
    (0..data.len())
        .map(|i| -data.c * (degree[i] - data.weights[i]))
        .collect()
}
