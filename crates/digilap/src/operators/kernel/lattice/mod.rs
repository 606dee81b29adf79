//! Exact Gaussian sums `s_i = Σ_j K_ij q_j` on lattice points by three separable passes.
//!
//! Surfel centroids lie on the lattice `(h/2)Z³`, where the kernel factorises exactly:
//! `K_ij = E_x[|Δx|]·E_y[|Δy|]·E_z[|Δz|]` with `E_a[d] = exp(−(step_a·d)²/4t)` (one step per axis:
//! anisotropic grids keep the factorisation, since `|diag(s)·Δp|²` is a sum over axes). The sum
//! is then three one-dimensional convolutions, each evaluated only where the next one reads it:
//!
//! 1. along z, per occupied `(x, y)` column, onto the occupied z levels within reach of the
//!    column's points (elsewhere the sum has no term);
//! 2. along y, per occupied `(y, z)` row, onto the x levels within reach of the row's points
//!    (the only ones the last pass reads);
//! 3. along x, onto the points themselves.
//!
//! No approximation is made but the cut of per-axis factors below a `cut` (each dropped term is
//! below `cut·|q_j|`, so the sum moves by at most `cut·Σ|q|`); [`factor_cut`] puts that below
//! the rounding error the a-posteriori bound already admits.
//! The work follows the occupied shell, not the bounding box: per point, about the kernel's
//! reach in sums of each pass (e.g. t = 3 voxel² on bunny-64 or bunny-128: 1–2 µs per surfel
//! on one core), where the all-pairs sum is `N²` and a gridded FFT needs a large grid with
//! little locality. The passes run level by level (a row reads only its level's first pass, a
//! point only its row's second pass), so a transform needs O(N) memory besides its plan.

mod apply;
mod bound;
mod kernels;
mod lattice_sum;
mod plan;
#[cfg(test)]
mod tests;

pub(crate) use bound::{factor_cut, FACTOR_CUT_FLOOR};
#[cfg(test)]
pub(crate) use lattice_sum::point_groups;
pub(crate) use lattice_sum::{separate_groups, LatticeSum};
pub(crate) use plan::LatticeTransform;

use crate::operators::kernel::points::{sorted_levels, PointGroups};
use kernels::*;
use plan::*;
use rayon::prelude::*;
use std::sync::Arc;
