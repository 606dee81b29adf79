//! The brick digitizer: regions of bricks decided whole by the enclosure, undecided bricks
//! filled like the dense blocks.

use super::*;

/// The brick digitization of `shape` on `grid` (checked by the caller) over `domain` (see
/// [`Digitization::bricks`]).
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
pub(super) struct BrickFill<'a, S: ?Sized> {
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
        // Cancelled: no more classification either (the error is returned above); without
        // this the recursion would still classify every region down to the surface's bricks.
        if self.progress.cancelled() {
            return Vec::new();
        }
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
