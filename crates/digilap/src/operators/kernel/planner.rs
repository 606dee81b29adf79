//! Picks the kernel-sum strategy of an operator from its evaluation and a cost model.

use super::all_pairs::AllPairs;
use super::cells::Truncated;
use super::grid::{GridSum, GridTransform};
use super::lattice::{factor_cut, LatticeSum, LatticeTransform};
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

/// The fast strategies the planner weighs for a per-pair error `delta`, with its cost
/// estimates (in the unit of one grid-stencil multiply-add; `INFINITY` where a strategy does
/// not apply or does not fit).
struct Candidates {
    grid: Option<GridTransform>,
    lattice: Option<LatticeTransform>,
    /// The gridded FFT transform.
    gridded: f64,
    /// The separable lattice passes, in their own unit (one table-driven pass step).
    separable: f64,
    /// The cheaper of all pairs and truncated cells.
    summed: f64,
}

/// Plans the candidate strategies for per-pair error `delta` (the lattice passes and the
/// direct sums' estimate only when `gridded_only` is false).
fn candidates(data: &KernelData, gridded_only: bool, delta: f64) -> Result<Candidates> {
    let n = data.len();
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
        return Ok(Candidates {
            grid,
            lattice: None,
            gridded,
            separable: f64::INFINITY,
            summed: f64::INFINITY,
        });
    }
    let lattice = match &data.geometry {
        Geometry::Lattice { coords, .. } => {
            LatticeTransform::plan(coords, &data.tables, factor_cut(data))
        }
        Geometry::Points { .. } => None,
    };
    let separable = lattice.as_ref().map_or(f64::INFINITY, |l| l.cost());
    let direct = 2.0 * (n as f64) * (n as f64);
    let truncated = 4.0 * n as f64 * estimated_neighbours(data, delta);
    Ok(Candidates {
        grid,
        lattice,
        gridded,
        separable,
        summed: direct.min(truncated),
    })
}

/// The strategy the cost model picks among the candidates.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Choice {
    Lattice,
    Grid,
    /// Direct or truncated sums (no transform).
    Summed,
}

impl Candidates {
    /// The lattice passes when `6·separable ≤ gridded` and `1.2·separable < summed`, else
    /// the grid when it is cheaper than direct sums.
    fn choice(&self) -> Choice {
        if self.lattice.is_some()
            && 6.0 * self.separable <= self.gridded
            && 1.2 * self.separable < self.summed
        {
            Choice::Lattice
        } else if self.grid.is_some() && self.gridded < self.summed {
            Choice::Grid
        } else {
            Choice::Summed
        }
    }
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
    if data.len() == 0 {
        return Ok(None);
    }
    let c = candidates(data, gridded_only, delta)?;
    let choice = if gridded_only {
        Choice::Grid
    } else {
        c.choice()
    };
    Ok(match choice {
        Choice::Lattice => c
            .lattice
            .map(|l| Box::new(LatticeSum::new(data, l)) as Box<dyn KernelSum>),
        Choice::Grid => c
            .grid
            .map(|plan| Box::new(GridSum::new(data, plan)) as Box<dyn KernelSum>),
        Choice::Summed => None,
    })
}

/// One strategy in [`strategy_timings`]: its name, the planner's estimate, and its measured
/// build (plan and degrees) and one Laplacian application, in seconds. The planner takes the
/// lattice passes when `6·lattice ≤ grid` and `1.2·lattice < cells`, else the grid when
/// `grid < cells`, else truncated cells.
#[cfg(feature = "internals")]
#[derive(Clone, Debug)]
pub struct StrategyTiming {
    /// `lattice`, `grid` or `cells`.
    pub name: &'static str,
    /// The planner's cost estimate: grid-stencil multiply-adds for the grid and the cells,
    /// table-driven pass steps for the lattice.
    pub estimate: f64,
    /// Planning (of every candidate) and the degrees `S[w]` (one transform), seconds.
    pub build_seconds: f64,
    /// One application `L u`, seconds.
    pub apply_seconds: f64,
    /// `max |L u − L_chosen u| / max |L_chosen u|` against the planner's choice.
    pub deviation: f64,
}

/// Every fast strategy available for `data` at relative tolerance `tolerance`, built and
/// applied to `u` once, with the planner's choice: the check that its cost model picks a
/// strategy near the fastest (the `planner_strategies` example).
#[cfg(feature = "internals")]
pub(crate) fn strategy_timings(
    data: &KernelData,
    tolerance: f64,
    u: &[f64],
) -> Result<(Vec<StrategyTiming>, String)> {
    use std::time::Instant;
    let delta = initial_delta(tolerance, data.t);
    let start = Instant::now();
    let c = candidates(data, false, delta)?;
    let planning = start.elapsed().as_secs_f64();
    let choice = c.choice();
    // Each strategy's timing and `L u`; the deviations from the choice come last.
    let mut out: Vec<StrategyTiming> = Vec::new();
    let mut results: Vec<(Choice, Vec<f64>)> = Vec::new();
    let mut measure = |name, kind, estimate, built: Instant, strategy: &dyn KernelSum| {
        let build_seconds = built.elapsed().as_secs_f64() + planning;
        let mut lu = vec![0.0; data.len()];
        let start = Instant::now();
        strategy.laplacian(data, u, &mut lu);
        out.push(StrategyTiming {
            name,
            estimate,
            build_seconds,
            apply_seconds: start.elapsed().as_secs_f64(),
            deviation: 0.0,
        });
        results.push((kind, lu));
    };
    let mut chosen_name = "cells".to_string();
    if let Some(l) = c.lattice {
        let start = Instant::now();
        let strategy = LatticeSum::new(data, l);
        if choice == Choice::Lattice {
            chosen_name = strategy.describe();
        }
        measure("lattice", Choice::Lattice, c.separable, start, &strategy);
    }
    if let Some(g) = c.grid {
        let start = Instant::now();
        let strategy = GridSum::new(data, g);
        if choice == Choice::Grid {
            chosen_name = strategy.describe();
        }
        measure("grid", Choice::Grid, c.gridded, start, &strategy);
    }
    let strategy = Truncated::new(tolerance);
    measure("cells", Choice::Summed, c.summed, Instant::now(), &strategy);
    let reference = results
        .iter()
        .find(|r| r.0 == choice)
        .map(|r| r.1.clone())
        .unwrap_or_default();
    let scale = super::sum::max_abs(&reference).max(f64::MIN_POSITIVE);
    for (timing, (_, lu)) in out.iter_mut().zip(&results) {
        timing.deviation = lu
            .iter()
            .zip(&reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale;
    }
    Ok((out, chosen_name))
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
