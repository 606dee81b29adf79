//! Gauss digitization of implicit shapes and of a caller's functions: the voxels `p` of a
//! lattice box with `f(x(p)) ≤ 0`, `x(p)` the world position of `p` on a [`Grid`] (`h·p` on
//! the usual isotropic grid; anisotropic spacing, origin and rotation alike). One entry,
//! [`digitize`] (and [`digitize_function`] for callbacks), with a [`Digitization`] saying on
//! which grid, over which box, into which storage and by which rule.
//!
//! The default rule is exact — it produces the same voxels as the brute-force reference
//! ([`Digitization::by_brute_force`]) — but skips boxes of voxels on which the shape's interval
//! enclosure of `f` is certainly negative (filled) or certainly positive (left empty), with a
//! relative safety margin of 1e-9 above rounding. Only boxes of at most `LEAF_VOXELS` voxels
//! that straddle the surface are evaluated point by point, so the cost is about
//! `O(area/h² · leaf + box/leaf)` evaluations instead of `O(box)`. Slabs of the box (or regions
//! of bricks) are processed in parallel.

use crate::error::{ensure_positive, Error, Result};
use crate::grid::Grid;
use crate::numeric::Interval;
use crate::shape::{Aabb, ImplicitShape};
use crate::volume::{BrickBits, BrickContent, SparseVolume, Volume, Voxels, BRICK, BRICK_ROWS};
use rayon::prelude::*;

mod bricks;
mod dense;
mod function;
#[cfg(test)]
mod tests;
use bricks::*;
use dense::*;
use function::*;
pub use function::{BoxEnclosure, PointFunction, PointsFunction};

/// Boxes of at most this many voxels that straddle the surface are evaluated point by point.
pub(crate) const LEAF_VOXELS: usize = 64;
/// Thickness (in z layers) of the slabs processed in parallel.
const SLAB: usize = 8;

/// Voxels of padding around a shape's or a function's bounds in the digitizers' default domain.
const DOMAIN_PAD: i64 = 2;

/// An inclusive box `[min, max]` of lattice points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LatticeBox {
    /// Lowest lattice point.
    pub min: [i64; 3],
    /// Highest lattice point (inclusive).
    pub max: [i64; 3],
}

impl LatticeBox {
    /// The lattice points whose Euclidean positions `h·p` cover `bounds`, padded by `pad` voxels
    /// on every side. Fails on a non-finite box or a box too large for the lattice range.
    pub fn covering(bounds: Aabb, h: f64, pad: i64) -> Result<LatticeBox> {
        let h = ensure_positive("grid step h", h)?;
        LatticeBox::covering_grid(bounds, &Grid::isotropic(h)?, pad)
    }

    /// The lattice points of `grid` whose world positions cover `bounds` (the lattice box of the
    /// bounds' eight corners in the grid frame), padded by `pad` voxels on every side.
    pub fn covering_grid(bounds: Aabb, grid: &Grid, pad: i64) -> Result<LatticeBox> {
        let (lo_f, hi_f) = if grid.is_canonical() {
            (
                [0, 1, 2].map(|a| bounds.min[a] / grid.spacing[a]),
                [0, 1, 2].map(|a| bounds.max[a] / grid.spacing[a]),
            )
        } else {
            corner_box(bounds.min, bounds.max, |corner| {
                let y = grid.world_to_frame(corner);
                [0, 1, 2].map(|a| y[a] / grid.spacing[a])
            })
        };
        let h = grid.h_max();
        let mut min = [0i64; 3];
        let mut max = [0i64; 3];
        for a in 0..3 {
            let (lo, hi) = (lo_f[a], hi_f[a]);
            if !(lo.is_finite() && hi.is_finite()) || lo > hi || lo.abs() > 1e15 || hi.abs() > 1e15
            {
                return Err(Error::TooLarge(format!(
                    "shape bounds {bounds:?} at h = {h} are out of the lattice range"
                )));
            }
            min[a] = lo.floor() as i64 - pad;
            max[a] = hi.ceil() as i64 + pad;
        }
        Ok(LatticeBox { min, max })
    }

    /// The digitizers' default domain for `shape` on `grid`: the lattice box covering its
    /// bounds, padded by 2 voxels on every side (so the box's boundary layers are outside).
    pub fn of_shape<S: ImplicitShape + ?Sized>(shape: &S, grid: &Grid) -> Result<LatticeBox> {
        LatticeBox::covering_grid(shape.bounds(), grid, DOMAIN_PAD)
    }

    /// Number of lattice points of the box.
    pub fn voxel_count(&self) -> Result<u64> {
        Ok(self.dims()?.iter().map(|&d| d as u64).product())
    }

    /// Extent `(nx, ny, nz)` of the box (each ≥ 1 when `min ≤ max`).
    pub fn dims(&self) -> Result<[usize; 3]> {
        let mut d = [0usize; 3];
        for a in 0..3 {
            let n = self.max[a]
                .checked_sub(self.min[a])
                .and_then(|v| v.checked_add(1))
                .filter(|&v| v >= 1)
                .ok_or_else(|| Error::InvalidArgument(format!("empty or invalid box {self:?}")))?;
            d[a] = usize::try_from(n).map_err(|_| Error::TooLarge(format!("box {self:?}")))?;
        }
        Ok(d)
    }
}

/// The axis-aligned box `(min, max)` of the images under `map` of the eight corners of the box
/// `[lo, hi]`.
fn corner_box(
    lo: [f64; 3],
    hi: [f64; 3],
    map: impl Fn([f64; 3]) -> [f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    for c in 0..8 {
        let corner = [0, 1, 2].map(|a| if c >> a & 1 == 0 { lo[a] } else { hi[a] });
        let x = map(corner);
        for a in 0..3 {
            min[a] = min[a].min(x[a]);
            max[a] = max[a].max(x[a]);
        }
    }
    (min, max)
}

/// Euclidean position `h·p` of lattice point `p`.
#[inline]
pub fn lattice_point(h: f64, p: [i64; 3]) -> [f64; 3] {
    [h * p[0] as f64, h * p[1] as f64, h * p[2] as f64]
}

/// World position of lattice point `p` on `grid` (`h·p` on an isotropic canonical grid, the same
/// bits as [`lattice_point`]); both digitizers use exactly this expression.
#[inline]
pub fn grid_point(grid: &Grid, p: [i64; 3]) -> [f64; 3] {
    grid.frame_to_world(grid.lattice_to_frame(p.map(|v| v as f64)))
}

/// What the digitizers need of a solid: the sign of `f` at a point and an enclosure of `f`
/// over a box (every [`ImplicitShape`] is one; so is a caller's pair of callbacks).
pub(crate) trait Membership: Sync {
    /// `f(x)`; inside where `≤ 0`.
    fn value(&self, x: [f64; 3]) -> f64;
    /// `f` at each of `xs` into `out` (same length): one call for a leaf box, so that a
    /// caller's vectorized function is asked once per batch.
    fn values(&self, xs: &[[f64; 3]], out: &mut [f64]) {
        for (x, v) in xs.iter().zip(out.iter_mut()) {
            *v = self.value(*x);
        }
    }
    /// An enclosure of `f` over the box `[lo, hi]` ([`Interval::ENTIRE`] when unknown).
    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval;
}

impl<S: ImplicitShape + ?Sized> Membership for S {
    fn value(&self, x: [f64; 3]) -> f64 {
        ImplicitShape::value(self, x)
    }
    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        ImplicitShape::interval(self, lo, hi)
    }
}

/// How a shape is digitized: on which grid, over which lattice box, into which storage and by
/// which rule. Every combination gives exactly the voxels `p` with `f(x(p)) ≤ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Digitization {
    /// The lattice (spacing, origin, direction; checked by [`digitize`]).
    pub grid: Grid,
    /// The lattice box (default: the box covering the shape's bounds, padded by 2 voxels).
    pub domain: Option<LatticeBox>,
    /// Bricks of [`BRICK`]³ voxels ([`SparseVolume`], memory following the bricks the surface
    /// crosses, boxes up to 2^60 voxels) instead of one byte per voxel of the box.
    pub bricks: bool,
    /// The reference rule: every voxel of the box evaluated, no box decided by the enclosure
    /// (for tests; the result is the same).
    pub brute_force: bool,
}

impl Digitization {
    /// On the isotropic grid of step `h` at the world origin (length units; checked by
    /// [`digitize`]).
    pub fn step(h: f64) -> Digitization {
        Digitization::on(Grid {
            spacing: [h; 3],
            ..Grid::default()
        })
    }

    /// On `grid`, over the default box, one byte per voxel, by the certified rule.
    pub fn on(grid: Grid) -> Digitization {
        Digitization {
            grid,
            domain: None,
            bricks: false,
            brute_force: false,
        }
    }

    /// Over the lattice box `domain`.
    pub fn in_domain(self, domain: LatticeBox) -> Digitization {
        Digitization {
            domain: Some(domain),
            ..self
        }
    }

    /// Into bricks ([`SparseVolume`]).
    pub fn by_bricks(self) -> Digitization {
        Digitization {
            bricks: true,
            ..self
        }
    }

    /// By the brute-force reference rule.
    pub fn by_brute_force(self) -> Digitization {
        Digitization {
            brute_force: true,
            ..self
        }
    }
}

/// Gauss digitization of `shape` as `how` says: exactly the voxels with `shape.value(x(p)) ≤ 0`,
/// `x(p)` the world position of lattice point `p` on `how.grid` ([`grid_point`]); the volume
/// carries the grid. Errors: [`Error::InvalidArgument`] for a bad grid,
/// [`Error::TooLarge`] for a box beyond the storage's limit (dense: 2^32 voxels; bricks: 2^60),
/// [`Error::Cancelled`] from the context. Cost: see the module's documentation; the brute-force
/// rule is `O(box)` evaluations.
pub fn digitize<S: ImplicitShape + ?Sized>(shape: &S, how: &Digitization) -> Result<Voxels> {
    how.grid.check()?;
    let domain = how
        .domain
        .map_or_else(|| LatticeBox::of_shape(shape, &how.grid), Ok)?;
    Ok(match (how.bricks, how.brute_force) {
        (false, false) => Voxels::from(certified_dense(shape, &how.grid, domain)?),
        (false, true) => Voxels::from(brute_force_dense(shape, &how.grid, domain)?),
        (true, false) => Voxels::from(digitize_bricks(shape, &how.grid, domain)?),
        (true, true) => Voxels::from(SparseVolume::from_volume(&brute_force_dense(
            shape, &how.grid, domain,
        )?)?),
    })
}

/// Gauss digitization of a caller's function `f` (inside where `f(x) ≤ 0`) over the lattice box
/// covering `bounds` (padded by 2 voxels; `how.domain` replaces it), with the optional enclosure
/// `bound` of `f` over a box: [`digitize_points_function`] asking `f` one point at a time.
pub fn digitize_function(
    f: &mut PointFunction<'_>,
    bound: Option<&mut BoxEnclosure<'_>>,
    bounds: Aabb,
    how: &Digitization,
) -> Result<Voxels> {
    let mut each = |xs: &[[f64; 3]], out: &mut [f64]| -> Result<()> {
        for (x, v) in xs.iter().zip(out.iter_mut()) {
            *v = f(*x)?;
        }
        Ok(())
    };
    digitize_points_function(&mut each, bound, bounds, how)
}

/// Gauss digitization of a caller's vectorized function `f` (it writes `f(x)` for a batch of
/// points; inside where `f(x) ≤ 0`) over the lattice box covering `bounds` (padded by 2
/// voxels; `how.domain` replaces it), with the optional enclosure `bound` of `f` over a box.
/// An `Err` or a NaN value from `f`, or an enclosure with `lo > hi` or NaN bounds, stops the
/// digitization with that error (±∞ are fine).
/// - By bricks (`how.bricks`): the callbacks are called one at a time (a lock serialises them;
///   calls may come from the context's worker threads), `f` with the voxel centres of a box of
///   at most `LEAF_VOXELS` = 64 voxels; with `bound`, boxes it proves inside (`hi < 0`) or
///   outside (`lo > 0`) are decided whole, so calls follow the surface; without it every voxel
///   of the box is evaluated.
/// - Dense: `f` is called once per row of x (in storage order) from the calling thread only
///   (for callbacks that are not thread-safe); `bound` is not used. `O(voxels)` evaluations.
pub fn digitize_points_function(
    f: &mut PointsFunction<'_>,
    bound: Option<&mut BoxEnclosure<'_>>,
    bounds: Aabb,
    how: &Digitization,
) -> Result<Voxels> {
    how.grid.check()?;
    check_bounds(&bounds)?;
    let domain = match how.domain {
        Some(d) => d,
        None => LatticeBox::covering_grid(bounds, &how.grid, DOMAIN_PAD)?,
    };
    if how.bricks {
        Ok(Voxels::from(bricks_of_function(
            f, bound, &how.grid, domain,
        )?))
    } else {
        Ok(Voxels::from(dense_of_function(f, &how.grid, domain)?))
    }
}
