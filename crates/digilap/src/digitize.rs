//! Gauss digitization of implicit shapes: the voxels `p` of a lattice box with `f(x(p)) ≤ 0`,
//! `x(p) = h·p` on the usual isotropic grid, or the world position of `p` on any [`Grid`]
//! (anisotropic spacing, origin, rotation: [`digitize_on`]).
//!
//! [`digitize`] is exact — it produces the same voxels as [`digitize_brute_force`] — but skips
//! boxes of voxels on which the shape's interval enclosure of `f` is certainly negative (filled)
//! or certainly positive (left empty), with a relative safety margin of 1e-9 above rounding.
//! Only boxes of at most `LEAF_VOXELS` voxels that straddle the surface are evaluated point by
//! point, so the cost is about `O(area/h² · leaf + box/leaf)` evaluations instead of `O(box)`.
//! Slabs of the box are processed in parallel.

use crate::error::{ensure_positive, Error, Result};
use crate::grid::Grid;
use crate::numeric::Interval;
use crate::shape::{Aabb, ImplicitShape};
use crate::volume::{BrickBits, BrickContent, SparseVolume, Volume, BRICK, BRICK_ROWS};
use rayon::prelude::*;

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

fn domain_volume<S: ImplicitShape + ?Sized>(
    shape: &S,
    grid: &Grid,
    domain: Option<LatticeBox>,
) -> Result<Volume> {
    grid.check()?;
    let domain = domain.map_or_else(|| LatticeBox::of_shape(shape, grid), Ok)?;
    Volume::new(domain.dims()?, domain.min, grid.h_max())?.with_grid(*grid)
}

/// Gauss digitization of `shape` at grid step `h` in `domain` (default: the shape's bounds padded
/// by 2 voxels). Exactly the voxels with `shape.value(h·p) ≤ 0`.
pub fn digitize<S: ImplicitShape + ?Sized>(
    shape: &S,
    h: f64,
    domain: Option<LatticeBox>,
) -> Result<Volume> {
    let h = ensure_positive("grid step h", h)?;
    digitize_on(shape, &Grid::isotropic(h)?, domain)
}

/// Gauss digitization of `shape` on `grid` in `domain` (default: the lattice box covering the
/// shape's bounds, padded by 2 voxels): exactly the voxels with `shape.value(x(p)) ≤ 0`, `x(p)`
/// the world position of lattice point `p` ([`grid_point`]). The volume carries `grid`.
pub fn digitize_on<S: ImplicitShape + ?Sized>(
    shape: &S,
    grid: &Grid,
    domain: Option<LatticeBox>,
) -> Result<Volume> {
    let mut vol = domain_volume(shape, grid, domain)?;
    let grid = *vol.grid();
    let [nx, ny, nz] = vol.dims();
    let origin = vol.origin();
    let slab_len = nx * ny * SLAB;
    let progress = crate::context::Counter::new(nz.div_ceil(SLAB));
    vol.data_mut()
        .par_chunks_mut(slab_len)
        .enumerate()
        .for_each(|(s, slab)| {
            // Cancelled: the remaining slabs are skipped (the error is returned below).
            if !progress.add(1) {
                return;
            }
            let z0 = s * SLAB;
            let z1 = (z0 + SLAB).min(nz);
            let ctx = Fill {
                shape,
                grid,
                origin,
                nx,
                ny,
                z0,
            };
            ctx.fill(slab, [0, 0, z0], [nx, ny, z1]);
        });
    crate::context::check()?;
    Ok(vol)
}

/// Whether every lattice point of the box `[plo, phi]` (inclusive, global) is certainly inside
/// (`Some(true)`) or certainly outside (`Some(false)`) by the shape's interval enclosure, with a
/// relative safety margin of 1e-9; `None` when undecided.
fn classify_box<S: Membership + ?Sized>(
    shape: &S,
    grid: &Grid,
    plo: [i64; 3],
    phi: [i64; 3],
) -> Option<bool> {
    let (pmin, pmax) = if grid.is_canonical() {
        (grid_point(grid, plo), grid_point(grid, phi))
    } else {
        // The world box of the block's corners encloses the rotated block.
        corner_box(plo.map(|v| v as f64), phi.map(|v| v as f64), |corner| {
            grid_point(grid, corner.map(|v| v as i64))
        })
    };
    let range = shape.interval(pmin, pmax);
    if range.is_undefined() {
        return None;
    }
    let margin = 1e-9 * (1.0 + range.magnitude());
    if range.hi < -margin {
        Some(true)
    } else if range.lo > margin {
        Some(false)
    } else {
        None
    }
}

/// Gauss digitization of `shape` at grid step `h` straight into bricks ([`SparseVolume`]): the
/// same voxels as [`digitize`], without the box's bytes. See [`digitize_sparse_on`].
pub fn digitize_sparse<S: ImplicitShape + ?Sized>(
    shape: &S,
    h: f64,
    domain: Option<LatticeBox>,
) -> Result<SparseVolume> {
    let h = ensure_positive("grid step h", h)?;
    digitize_sparse_on(shape, &Grid::isotropic(h)?, domain)
}

/// Gauss digitization of `shape` on `grid` in `domain` (default: as [`digitize_on`]) by bricks of
/// [`BRICK`]³ voxels: exactly the voxels of [`digitize_on`], stored as a [`SparseVolume`] whose
/// memory follows the bricks the surface crosses (boxes up to 2^60 voxels). Regions of bricks
/// that the interval enclosure decides are filled or skipped whole; undecided bricks are
/// digitized like [`digitize_on`]'s blocks. Parallel over regions; `O(area/h²·BRICK +
/// bricks of the decided regions)` evaluations for a shape with a tight enclosure.
pub fn digitize_sparse_on<S: ImplicitShape + ?Sized>(
    shape: &S,
    grid: &Grid,
    domain: Option<LatticeBox>,
) -> Result<SparseVolume> {
    grid.check()?;
    let domain = domain.map_or_else(|| LatticeBox::of_shape(shape, grid), Ok)?;
    digitize_bricks(shape, grid, domain)
}

/// What the digitizers need of a solid: the sign of `f` at a point and an enclosure of `f`
/// over a box (every [`ImplicitShape`] is one; so is a caller's pair of callbacks).
pub(crate) trait Membership: Sync {
    /// `f(x)`; inside where `≤ 0`.
    fn value(&self, x: [f64; 3]) -> f64;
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

/// The brick digitization of `shape` on `grid` (checked by the caller) over `domain` (see
/// [`digitize_sparse_on`]).
pub(crate) fn digitize_bricks<S: Membership + ?Sized>(
    shape: &S,
    grid: &Grid,
    domain: LatticeBox,
) -> Result<SparseVolume> {
    let dims = domain.dims()?;
    // The box is checked before any work: the same checks as the assembly below.
    SparseVolume::check_box(dims, domain.min)?;
    let bricks = dims.map(|d| d.div_ceil(BRICK));
    let fill = BrickFill {
        shape,
        grid: *grid,
        origin: domain.min,
        dims,
        bricks,
        progress: crate::context::Counter::new(bricks.iter().product()),
    };
    let contents = fill.region([0; 3], bricks);
    crate::context::check()?;
    SparseVolume::from_bricks(dims, domain.min, *grid, contents)
}

/// The brick digitizer's shared state.
struct BrickFill<'a, S: ?Sized> {
    shape: &'a S,
    grid: Grid,
    origin: [i64; 3],
    dims: [usize; 3],
    /// Bricks per axis (`⌈dims / BRICK⌉`).
    bricks: [usize; 3],
    progress: crate::context::Counter,
}

impl<S: Membership + ?Sized> BrickFill<'_, S> {
    /// The contents of the bricks `[lo, hi)` (brick coordinates).
    fn region(&self, lo: [usize; 3], hi: [usize; 3]) -> Vec<(usize, BrickContent)> {
        let count: usize = (0..3).map(|a| hi[a] - lo[a]).product();
        let vlo = lo.map(|b| b * BRICK);
        let vhi = [0, 1, 2].map(|a| (hi[a] * BRICK).min(self.dims[a]));
        let plo = [0, 1, 2].map(|a| self.origin[a] + vlo[a] as i64);
        let phi = [0, 1, 2].map(|a| self.origin[a] + vhi[a] as i64 - 1);
        let bricks = self.bricks;
        let index = |b: [usize; 3]| b[0] + bricks[0] * (b[1] + bricks[1] * b[2]);
        match classify_box(self.shape, &self.grid, plo, phi) {
            Some(true) => {
                self.progress.add(count);
                let mut out = Vec::with_capacity(count);
                for bz in lo[2]..hi[2] {
                    for by in lo[1]..hi[1] {
                        for bx in lo[0]..hi[0] {
                            out.push((index([bx, by, bz]), BrickContent::Full));
                        }
                    }
                }
                out
            }
            Some(false) => {
                self.progress.add(count);
                Vec::new()
            }
            None if count == 1 => {
                // Cancelled: the remaining bricks are skipped (the error is returned above).
                if !self.progress.add(1) {
                    return Vec::new();
                }
                let bits = self.brick(plo, [0, 1, 2].map(|a| vhi[a] - vlo[a]));
                vec![(index(lo), BrickContent::Mixed(Box::new(bits)))]
            }
            None => {
                let axis = (0..3).max_by_key(|&a| hi[a] - lo[a]).unwrap_or(0);
                let mid = (lo[axis] + hi[axis]) / 2;
                let (mut hi1, mut lo2) = (hi, lo);
                hi1[axis] = mid;
                lo2[axis] = mid;
                let (mut a, b) = if count >= 8 {
                    rayon::join(|| self.region(lo, hi1), || self.region(lo2, hi))
                } else {
                    (self.region(lo, hi1), self.region(lo2, hi))
                };
                a.extend(b);
                a
            }
        }
    }

    /// The bits of the brick whose first voxel is lattice point `p0`, `extent` voxels per axis.
    fn brick(&self, p0: [i64; 3], extent: [usize; 3]) -> BrickBits {
        let mut bytes = [0u8; BRICK * BRICK_ROWS];
        let ctx = Fill {
            shape: self.shape,
            grid: self.grid,
            origin: p0,
            nx: BRICK,
            ny: BRICK,
            z0: 0,
        };
        ctx.fill(&mut bytes, [0; 3], extent);
        let mut bits = [0u16; BRICK_ROWS];
        for (r, row) in bits.iter_mut().enumerate() {
            for x in 0..BRICK {
                *row |= u16::from(bytes[x + BRICK * r]) << x;
            }
        }
        bits
    }
}

struct Fill<'a, S: ?Sized> {
    shape: &'a S,
    grid: Grid,
    origin: [i64; 3],
    nx: usize,
    ny: usize,
    z0: usize,
}

impl<S: Membership + ?Sized> Fill<'_, S> {
    fn global(&self, i: usize, a: usize) -> i64 {
        self.origin[a] + i as i64
    }

    /// Fills local block `[lo, hi)` of the slab (z relative to the volume).
    fn fill(&self, slab: &mut [u8], lo: [usize; 3], hi: [usize; 3]) {
        let count = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
        if count == 0 {
            return;
        }
        let plo = [0, 1, 2].map(|a| self.global(lo[a], a));
        let phi = [0, 1, 2].map(|a| self.global(hi[a] - 1, a));
        match classify_box(self.shape, &self.grid, plo, phi) {
            Some(true) => return self.set_block(slab, lo, hi),
            Some(false) => return,
            None => {}
        }
        if count <= LEAF_VOXELS {
            self.evaluate_block(slab, lo, hi);
            return;
        }
        let axis = (0..3).max_by_key(|&a| hi[a] - lo[a]).unwrap_or(0);
        let mid = (lo[axis] + hi[axis]) / 2;
        let (mut hi1, mut lo2) = (hi, lo);
        hi1[axis] = mid;
        lo2[axis] = mid;
        self.fill(slab, lo, hi1);
        self.fill(slab, lo2, hi);
    }

    fn row_offset(&self, j: usize, k: usize) -> usize {
        self.nx * (j + self.ny * (k - self.z0))
    }

    fn set_block(&self, slab: &mut [u8], lo: [usize; 3], hi: [usize; 3]) {
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                let r = self.row_offset(j, k);
                slab[r + lo[0]..r + hi[0]].fill(1);
            }
        }
    }

    fn evaluate_block(&self, slab: &mut [u8], lo: [usize; 3], hi: [usize; 3]) {
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                let r = self.row_offset(j, k);
                for i in lo[0]..hi[0] {
                    let p = [self.global(i, 0), self.global(j, 1), self.global(k, 2)];
                    slab[r + i] = u8::from(self.shape.value(grid_point(&self.grid, p)) <= 0.0);
                }
            }
        }
    }
}

/// A caller's implicit function: `f(x)` (inside where `≤ 0`) or an error that stops the work.
pub type PointFunction<'a> = dyn FnMut([f64; 3]) -> Result<f64> + Send + 'a;
/// A caller's enclosure of its function over the box `[lo, hi]`.
pub type BoxEnclosure<'a> = dyn FnMut([f64; 3], [f64; 3]) -> Result<Interval> + Send + 'a;

/// A caller's function `f` with the optional enclosure `bound` of `f` over a box, digitized by
/// bricks straight into a [`SparseVolume`] (no byte per voxel of the box): the voxels `p` of
/// the lattice box covering `bounds` (padded by 2 voxels) with `f(h·p) ≤ 0`. The two are called
/// one at a time (a lock serialises them; calls may come from the context's worker threads).
/// With `bound`, boxes it proves inside (`hi < 0`) or outside (`lo > 0`) are decided whole, so
/// calls follow the surface; without it every voxel of the box is evaluated. An `Err` or a NaN
/// value, or an enclosure with `lo > hi` or NaN bounds, stops the digitization with that error.
pub fn digitize_sparse_function<'a>(
    f: &'a mut PointFunction<'a>,
    bound: Option<&'a mut BoxEnclosure<'a>>,
    bounds: Aabb,
    h: f64,
) -> Result<SparseVolume> {
    let h = ensure_positive("grid step h", h)?;
    check_bounds(&bounds)?;
    let domain = LatticeBox::covering(bounds, h, DOMAIN_PAD)?;
    let solid = Serialized {
        state: std::sync::Mutex::new(SerializedState {
            f,
            bound,
            error: None,
        }),
    };
    let volume = digitize_bricks(&solid, &Grid::isotropic(h)?, domain);
    let error = solid
        .state
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .error;
    match error {
        Some(e) => Err(e),
        None => volume,
    }
}

fn check_bounds(bounds: &Aabb) -> Result<()> {
    for a in 0..3 {
        if !(bounds.min[a].is_finite()
            && bounds.max[a].is_finite()
            && bounds.min[a] <= bounds.max[a])
        {
            return Err(Error::InvalidArgument(format!(
                "bounds must be finite with min ≤ max, got {:?}..{:?}",
                bounds.min, bounds.max
            )));
        }
    }
    Ok(())
}

/// A caller's callbacks behind one lock, with the first error they reported.
struct Serialized<'a> {
    state: std::sync::Mutex<SerializedState<'a>>,
}

struct SerializedState<'a> {
    f: &'a mut PointFunction<'a>,
    bound: Option<&'a mut BoxEnclosure<'a>>,
    error: Option<Error>,
}

/// After an error everything is "certainly outside", which ends the recursion quickly.
const AFTER_ERROR: Interval = Interval { lo: 1.0, hi: 1.0 };

impl Membership for Serialized<'_> {
    fn value(&self, x: [f64; 3]) -> f64 {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if s.error.is_some() {
            return 1.0;
        }
        match (s.f)(x) {
            Ok(v) if !v.is_nan() => v,
            Ok(_) => {
                s.error = Some(Error::InvalidArgument(format!(
                    "the implicit function is NaN at {x:?}"
                )));
                1.0
            }
            Err(e) => {
                s.error = Some(e);
                1.0
            }
        }
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if s.error.is_some() {
            return AFTER_ERROR;
        }
        let Some(bound) = s.bound.as_mut() else {
            return Interval::ENTIRE;
        };
        match bound(lo, hi) {
            Ok(i) if i.lo <= i.hi => i,
            Ok(i) => {
                s.error = Some(Error::InvalidArgument(format!(
                    "the enclosure [{}, {}] over {lo:?}..{hi:?} is not an interval",
                    i.lo, i.hi
                )));
                AFTER_ERROR
            }
            Err(e) => {
                s.error = Some(e);
                AFTER_ERROR
            }
        }
    }
}

/// Gauss digitization of a caller's implicit function `f` (inside where `f(h·p) ≤ 0`) over the
/// lattice points covering `bounds` (padded by 2 voxels). `f` is called once per voxel, in
/// storage order, from the calling thread only (for callbacks that are not thread-safe); an
/// `Err` from `f` or a NaN value stops the digitization with an error (±∞ are fine).
/// `O(voxels)` calls.
pub fn digitize_function(
    f: &mut dyn FnMut([f64; 3]) -> Result<f64>,
    bounds: Aabb,
    h: f64,
) -> Result<Volume> {
    let h = ensure_positive("grid step h", h)?;
    check_bounds(&bounds)?;
    let domain = LatticeBox::covering(bounds, h, DOMAIN_PAD)?;
    let mut vol = Volume::new(domain.dims()?, domain.min, h)?;
    let [nx, ny, nz] = vol.dims();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = [
                    domain.min[0] + i as i64,
                    domain.min[1] + j as i64,
                    domain.min[2] + k as i64,
                ];
                let v = f(lattice_point(h, p))?;
                if v.is_nan() {
                    return Err(Error::InvalidArgument(format!(
                        "the implicit function is NaN at {:?}",
                        lattice_point(h, p)
                    )));
                }
                if v <= 0.0 {
                    vol.set_local(i, j, k, true)?;
                }
            }
        }
    }
    Ok(vol)
}

/// The reference rule, evaluating `f` at every voxel of the box (parallel over z layers).
pub fn digitize_brute_force<S: ImplicitShape + ?Sized>(
    shape: &S,
    h: f64,
    domain: Option<LatticeBox>,
) -> Result<Volume> {
    let h = ensure_positive("grid step h", h)?;
    digitize_brute_force_on(shape, &Grid::isotropic(h)?, domain)
}

/// [`digitize_brute_force`] on any grid.
pub fn digitize_brute_force_on<S: ImplicitShape + ?Sized>(
    shape: &S,
    grid: &Grid,
    domain: Option<LatticeBox>,
) -> Result<Volume> {
    let mut vol = domain_volume(shape, grid, domain)?;
    let grid = *vol.grid();
    let [nx, ny, nz] = vol.dims();
    let origin = vol.origin();
    let progress = crate::context::Counter::new(nz);
    vol.data_mut()
        .par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, layer)| {
            if !progress.add(1) {
                return;
            }
            for j in 0..ny {
                for i in 0..nx {
                    let p = [
                        origin[0] + i as i64,
                        origin[1] + j as i64,
                        origin[2] + k as i64,
                    ];
                    layer[i + nx * j] = u8::from(shape.value(grid_point(&grid, p)) <= 0.0);
                }
            }
        });
    crate::context::check()?;
    Ok(vol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{parse_shape, Sphere};

    #[test]
    fn fast_digitization_equals_brute_force_on_every_shape() {
        let shapes = [
            "sphere",
            "sphere:radius=1.3,cx=0.05,cy=-0.1,cz=0.02",
            "ellipsoid:a=1,b=0.8,c=0.6",
            "torus:R=1,r=0.4",
            "cube:a=1,rx=10,ry=20,rz=30",
            "cube:a=0.7",
            "superquadric:a=1",
            "poly:x^2+y^2+z^2-1",
        ];
        for s in shapes {
            let shape = parse_shape(s).unwrap();
            for h in [0.2, 0.1, 0.05, 0.037] {
                let a = digitize(shape.as_ref(), h, None).unwrap();
                let b = digitize_brute_force(shape.as_ref(), h, None).unwrap();
                assert_eq!(a, b, "{s} at h = {h}");
                assert!(a.inside_count() > 0);
            }
        }
        let goursat = parse_shape("goursat").unwrap();
        let a = digitize(goursat.as_ref(), 0.5, None).unwrap();
        assert_eq!(
            a,
            digitize_brute_force(goursat.as_ref(), 0.5, None).unwrap()
        );
    }

    #[test]
    fn digitization_on_anisotropic_and_rotated_grids_equals_brute_force() {
        let grids = [
            Grid::with_spacing([0.05, 0.1, 0.15]).unwrap(),
            Grid {
                spacing: [0.1, 0.07, 0.12],
                origin: [0.013, -0.02, 0.031],
                direction: Grid::rotation_degrees(25.0, -40.0, 70.0),
            },
            Grid {
                spacing: [0.1; 3],
                origin: [0.0; 3],
                direction: [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
            },
        ];
        for s in [
            "ellipsoid:a=1,b=0.8,c=0.6",
            "torus:R=1,r=0.4",
            "cube:a=1,rx=10",
        ] {
            let shape = parse_shape(s).unwrap();
            for grid in &grids {
                let a = digitize_on(shape.as_ref(), grid, None).unwrap();
                let b = digitize_brute_force_on(shape.as_ref(), grid, None).unwrap();
                assert_eq!(a, b, "{s} on {grid:?}");
                assert_eq!(a.grid(), grid);
                // The box covers the shape: its boundary layers are outside.
                let [nx, ny, nz] = a.dims();
                for (i, j, k) in [(0, ny / 2, nz / 2), (nx - 1, ny / 2, nz / 2)] {
                    assert!(!a.is_inside_local(i as i64, j as i64, k as i64));
                }
                assert!(a.inside_count() > 0);
            }
        }
    }

    #[test]
    fn brick_digitization_holds_the_voxels_of_the_dense_one() {
        let grids = [
            Grid::isotropic(0.05).unwrap(),
            Grid::isotropic(0.037).unwrap(),
            Grid {
                spacing: [0.1, 0.07, 0.12],
                origin: [0.013, -0.02, 0.031],
                direction: Grid::rotation_degrees(25.0, -40.0, 70.0),
            },
        ];
        for s in [
            "sphere",
            "ellipsoid:a=1,b=0.8,c=0.6",
            "torus:R=1,r=0.4",
            "cube:a=1,rx=10,ry=20,rz=30",
            "cube:a=0.7",
            "poly:x^2+y^2+z^2-1",
            "spheres:n=40,r=0.08,seed=4",
        ] {
            let shape = parse_shape(s).unwrap();
            for grid in &grids {
                let dense = digitize_on(shape.as_ref(), grid, None).unwrap();
                let sparse = digitize_sparse_on(shape.as_ref(), grid, None).unwrap();
                assert_eq!(sparse, SparseVolume::from_volume(&dense).unwrap(), "{s}");
                assert_eq!(sparse.to_volume().unwrap(), dense, "{s}");
                assert_eq!(sparse.inside_count(), dense.inside_count() as u64);
            }
        }
        // A caller's domain, not aligned with the bricks.
        let domain = LatticeBox {
            min: [-7, -30, -3],
            max: [25, 2, 40],
        };
        let dense = digitize(&Sphere::unit(), 0.05, Some(domain)).unwrap();
        let sparse = digitize_sparse(&Sphere::unit(), 0.05, Some(domain)).unwrap();
        assert_eq!(sparse.to_volume().unwrap(), dense);
    }

    #[test]
    fn a_box_too_large_for_bytes_is_digitized_by_bricks() {
        // 2048³ voxels (8 GiB of bytes) around a small ball: refused dense, 8 MiB of bricks.
        let ball = Sphere::new([0.3, -0.2, 0.1], 0.012).unwrap();
        let domain = LatticeBox {
            min: [-1024; 3],
            max: [1023; 3],
        };
        let h = 1.0 / 1024.0;
        let e = digitize(&ball, h, Some(domain)).unwrap_err();
        assert!(matches!(e, Error::TooLarge(_)), "{e}");
        let sparse = digitize_sparse(&ball, h, Some(domain)).unwrap();
        assert_eq!(sparse.dims(), [2048; 3]);
        let own = digitize(&ball, h, None).unwrap();
        assert_eq!(sparse.inside_count(), own.inside_count() as u64);
        let o = own.origin();
        let [nx, ny, nz] = own.dims();
        for k in 0..nz as i64 {
            for j in 0..ny as i64 {
                for i in 0..nx as i64 {
                    let p = [o[0] + i, o[1] + j, o[2] + k];
                    assert_eq!(sparse.is_inside(p), own.is_inside(p), "{p:?}");
                }
            }
        }
        assert!(sparse.heap_bytes() < 9 << 20, "{}", sparse.heap_bytes());
        // Beyond 2^60 voxels even bricks refuse, before any work.
        let huge = LatticeBox {
            min: [0; 3],
            max: [1 << 20; 3],
        };
        assert!(digitize_sparse(&ball, h, Some(huge)).is_err());
    }

    #[test]
    fn callbacks_are_digitized_by_bricks_with_or_without_an_enclosure() {
        let ball = Sphere::new([0.1, -0.05, 0.02], 0.7).unwrap();
        let h = 0.03;
        let reference = digitize_sparse(&ball, h, None).unwrap();
        let (mut with, mut without) = (0usize, 0usize);
        let mut f = |x: [f64; 3]| {
            with += 1;
            Ok(ImplicitShape::value(&ball, x))
        };
        let mut bound = |lo: [f64; 3], hi: [f64; 3]| Ok(ImplicitShape::interval(&ball, lo, hi));
        let v = digitize_sparse_function(&mut f, Some(&mut bound), ball.bounds(), h).unwrap();
        assert_eq!(v, reference);
        let mut g = |x: [f64; 3]| {
            without += 1;
            Ok(ImplicitShape::value(&ball, x))
        };
        let w = digitize_sparse_function(&mut g, None, ball.bounds(), h).unwrap();
        assert_eq!(w, reference);
        // Without an enclosure every voxel of the box is evaluated; with it, about the shell.
        assert_eq!(without as u64, w.voxel_count());
        assert!(with * 4 < without, "{with} {without}");
        // Errors, NaN values and inverted enclosures stop it with an error.
        let mut failing = |x: [f64; 3]| {
            if x[0] > 0.3 {
                Err(Error::InvalidArgument("stop".into()))
            } else {
                Ok(-1.0)
            }
        };
        let e = digitize_sparse_function(&mut failing, None, ball.bounds(), h).unwrap_err();
        assert!(e.to_string().contains("stop"), "{e}");
        let mut nan = |_: [f64; 3]| Ok(f64::NAN);
        assert!(digitize_sparse_function(&mut nan, None, ball.bounds(), h).is_err());
        let mut f = |x: [f64; 3]| Ok(ImplicitShape::value(&ball, x));
        let mut inverted = |_: [f64; 3], _: [f64; 3]| Ok(Interval { lo: 1.0, hi: -1.0 });
        assert!(digitize_sparse_function(&mut f, Some(&mut inverted), ball.bounds(), h).is_err());
        let bad = Aabb {
            min: [0.0, 0.0, f64::NAN],
            max: [1.0; 3],
        };
        assert!(digitize_sparse_function(&mut f, None, bad, h).is_err());
    }

    #[test]
    fn points_exactly_on_the_sphere_are_inside() {
        // h·10 = 1 exactly: (10, 0, 0) lies on the unit sphere and is kept (closed inequality).
        let v = digitize(&Sphere::unit(), 0.1, None).unwrap();
        assert!(v.is_inside([10, 0, 0]));
        assert!(v.is_inside([0, -10, 0]));
        assert!(!v.is_inside([11, 0, 0]));
        assert_eq!(v.origin(), [-12, -12, -12]);
        assert_eq!(v.dims(), [25, 25, 25]);
    }

    #[test]
    fn absurd_grids_are_errors() {
        assert!(digitize(&Sphere::unit(), 1e-6, None).is_err());
        assert!(digitize(&Sphere::unit(), 0.0, None).is_err());
        assert!(digitize(&Sphere::unit(), f64::NAN, None).is_err());
        assert!(digitize(&Sphere::unit(), -0.1, None).is_err());
    }
}
