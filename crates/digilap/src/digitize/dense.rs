//! The dense digitizers: the certified fill of a byte volume, slab by slab, and the
//! brute-force reference.

use super::*;

/// The empty volume of `domain` on `grid` (checked by the caller).
pub(super) fn domain_volume(grid: &Grid, domain: LatticeBox) -> Result<Volume> {
    Volume::new(domain.dims()?, domain.min, grid.h_max())?.with_grid(*grid)
}

/// The certified dense digitization of `shape` on `grid` over `domain`: boxes decided by the
/// enclosure are filled or skipped whole, leaves evaluated point by point.
pub(super) fn certified_dense<S: ImplicitShape + ?Sized>(
    shape: &S,
    grid: &Grid,
    domain: LatticeBox,
) -> Result<Volume> {
    let mut vol = domain_volume(grid, domain)?;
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
pub(super) fn classify_box<S: Membership + ?Sized>(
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

pub(super) struct Fill<'a, S: ?Sized> {
    pub(super) shape: &'a S,
    pub(super) grid: Grid,
    pub(super) origin: [i64; 3],
    pub(super) nx: usize,
    pub(super) ny: usize,
    pub(super) z0: usize,
}

impl<S: Membership + ?Sized> Fill<'_, S> {
    fn global(&self, i: usize, a: usize) -> i64 {
        self.origin[a] + i as i64
    }

    /// Fills local block `[lo, hi)` of the slab (z relative to the volume).
    pub(super) fn fill(&self, slab: &mut [u8], lo: [usize; 3], hi: [usize; 3]) {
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

    /// The voxels of a leaf box (at most `LEAF_VOXELS`), their values asked in one batch.
    fn evaluate_block(&self, slab: &mut [u8], lo: [usize; 3], hi: [usize; 3]) {
        let mut points = [[0.0; 3]; LEAF_VOXELS];
        let mut values = [0.0; LEAF_VOXELS];
        let mut n = 0;
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                for i in lo[0]..hi[0] {
                    let p = [self.global(i, 0), self.global(j, 1), self.global(k, 2)];
                    points[n] = grid_point(&self.grid, p);
                    n += 1;
                }
            }
        }
        self.shape.values(&points[..n], &mut values[..n]);
        let mut n = 0;
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                let r = self.row_offset(j, k);
                for i in lo[0]..hi[0] {
                    slab[r + i] = u8::from(values[n] <= 0.0);
                    n += 1;
                }
            }
        }
    }
}

/// The reference rule, evaluating `f` at every voxel of `domain` (parallel over z layers).
pub(super) fn brute_force_dense<S: ImplicitShape + ?Sized>(
    shape: &S,
    grid: &Grid,
    domain: LatticeBox,
) -> Result<Volume> {
    let mut vol = domain_volume(grid, domain)?;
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
