//! The per-axis factor cut of the separable passes: the bound policy (what the passes may
//! drop, and why it stays below the rounding the a-posteriori bound admits).

use super::*;

/// The smallest and the largest per-axis factor cut [`factor_cut`] returns (the dropped mass
/// is counted in the bound either way).
pub(crate) const FACTOR_CUT_FLOOR: f64 = 1e-24;
pub(super) const FACTOR_CUT_CEILING: f64 = 1e-14;

/// The per-axis factor below which the passes drop terms for `data`: where the dropped mass
/// `3·cut·Σw` of the bound equals the smallest rounding term it can have, `2·levels·ε·S_max`
/// (`levels` the fewest distinct levels of an axis, below any order's summation length;
/// `S_max` the largest exact `S[w]_i` of 16 sample points, below `max S[w]`). The cut thus at
/// most doubles the a-posteriori bound of exact-to-rounding passes, and it shortens the reach
/// (`√ln(1/cut)`: at t = 3 voxel² on bunny-128, 42 lattice steps instead of 51 at 1e-24).
/// Clamped to `[1e-24, 1e-14]`. `O(16·N + N log N)`.
pub(crate) fn factor_cut(data: &crate::operators::kernel::points::KernelData) -> f64 {
    let crate::operators::kernel::points::Geometry::Lattice { coords, .. } = &data.geometry else {
        return FACTOR_CUT_FLOOR;
    };
    let n = data.len();
    let total = data.total_weight();
    if n == 0 || !(total > 0.0 && total.is_finite()) {
        return FACTOR_CUT_FLOOR;
    }
    let levels = coords
        .iter()
        .map(|c| sorted_levels(c).len())
        .min()
        .unwrap_or(1);
    let samples: Vec<usize> = (0..n).step_by((n / 16).max(1)).collect();
    let s_max = samples
        .par_iter()
        .map(|&i| {
            (0..n)
                .map(|j| data.kernel(i, j) * data.weights[j])
                .sum::<f64>()
        })
        .reduce(|| 0.0, f64::max);
    let cut = 2.0 * levels as f64 * f64::EPSILON * s_max / (3.0 * total);
    if cut.is_nan() {
        return FACTOR_CUT_FLOOR;
    }
    // Separate groups of points: their Laplacians are shifted per group, so the rounding
    // follows each group's oscillation while the dropped mass still follows the whole
    // surface's. The floor keeps that term negligible.
    if separate_groups(data).is_some() {
        return FACTOR_CUT_FLOOR;
    }
    cut.clamp(FACTOR_CUT_FLOOR, FACTOR_CUT_CEILING)
}
