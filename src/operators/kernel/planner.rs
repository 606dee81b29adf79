//! Picks the kernel-sum strategy of an operator from its evaluation and a cost model.

use super::all_pairs::AllPairs;
use super::cells::Truncated;
use super::grid::{GridSum, GridTransform};
use super::lattice::{LatticeSum, LatticeTransform};
use super::points::{Geometry, KernelData};
use super::sum::{laplacian_exponent, KernelSum};
use super::KernelEvaluation;
use crate::error::Result;
use crate::numeric::vec3::bounding_box;
use rayon::prelude::*;
use std::sync::Arc;

/// The strategy of `evaluation` for `data`: all pairs for `Exact`, truncated cells for
/// `Truncated`, and for `Fast`/`Gridded` the cheapest transform (falling back to truncated
/// cells where none pays off).
pub(crate) fn plan(data: &KernelData, evaluation: KernelEvaluation) -> Result<Arc<dyn KernelSum>> {
    Ok(match evaluation {
        KernelEvaluation::Exact => Arc::new(AllPairs),
        KernelEvaluation::Truncated { tolerance } => Arc::new(Truncated::new(tolerance)),
        KernelEvaluation::Fast { tolerance } | KernelEvaluation::Gridded { tolerance } => {
            let gridded_only = matches!(evaluation, KernelEvaluation::Gridded { .. });
            match plan_transform(data, gridded_only, initial_delta(tolerance, data.t))? {
                Some(transform) => Arc::from(transform),
                None => Arc::new(Truncated::new(tolerance)),
            }
        }
    })
}

/// First per-pair error target: the Laplacian is ~t times smaller than its two halves, and
/// the a-posteriori bound is ~8δ·osc(u)/t; ε·t/20 passes it for smooth functions.
fn initial_delta(tolerance: f64, t: f64) -> f64 {
    (tolerance * t.min(1.0) / 20.0).max(1e-15)
}

/// Plans a fast transform for per-pair error `delta`: the cheapest of the gridded FFT and the
/// separable lattice passes (lattice points only), or `None` where direct or truncated
/// summation is cheaper (small N, narrow kernels on scattered points, grids that do not fit).
/// `gridded_only` always takes the grid when it fits.
pub(crate) fn plan_transform(
    data: &KernelData,
    gridded_only: bool,
    delta: f64,
) -> Result<Option<Box<dyn KernelSum>>> {
    let n = data.len();
    if n == 0 {
        return Ok(None);
    }
    let (lo, hi) = bounding_box(&data.points());
    let on_lattice = matches!(data.geometry, Geometry::Lattice { .. });
    let grid = GridTransform::plan(n, lo, hi, data.t, delta, on_lattice)?;
    crate::context::check()?;
    // Cost model in units of one grid-stencil multiply-add: a direct pair ≈ 2, a truncated
    // candidate pair ≈ 4 (distance test, cell traversal). Measured on the unit sphere
    // (h = 0.025 … 0.01, 2 cores): a lattice pass step (gathers through the table) costs
    // about 6 such units against the grid, and about the same as a direct pair.
    let gridded = grid
        .as_ref()
        .map_or(f64::INFINITY, |plan| plan.cost(n, on_lattice));
    if gridded_only {
        return Ok(grid.map(|plan| Box::new(GridSum::new(data, plan)) as Box<dyn KernelSum>));
    }
    let lattice = match &data.geometry {
        Geometry::Lattice { coords, .. } => LatticeTransform::plan(coords, &data.tables),
        Geometry::Points { .. } => None,
    };
    let separable = lattice.as_ref().map_or(f64::INFINITY, |l| l.cost());
    let direct = 2.0 * (n as f64) * (n as f64);
    let truncated = 4.0 * n as f64 * estimated_neighbours(data, delta);
    let summed = direct.min(truncated);
    Ok(if 6.0 * separable <= gridded && 1.2 * separable < summed {
        lattice.map(|l| Box::new(LatticeSum::new(data, l)) as Box<dyn KernelSum>)
    } else if gridded < summed {
        grid.map(|plan| Box::new(GridSum::new(data, plan)) as Box<dyn KernelSum>)
    } else {
        None
    })
}

/// Average number of points within the first truncation radius of [`Truncated`] at the
/// tolerance a per-pair error `delta` stands for (ε ≈ 20δ/t), sampled on up to 64 points.
fn estimated_neighbours(data: &KernelData, delta: f64) -> f64 {
    let n = data.len();
    let tolerance = 20.0 * delta / data.t.min(1.0);
    let r2 = 4.0 * data.t * laplacian_exponent(data, tolerance);
    let step = (n / 64).max(1);
    let samples: Vec<usize> = (0..n).step_by(step).collect();
    let count: usize = samples
        .par_iter()
        .map(|&i| (0..n).filter(|&j| data.dist2(i, j) <= r2).count())
        .sum();
    count as f64 / samples.len().max(1) as f64
}
