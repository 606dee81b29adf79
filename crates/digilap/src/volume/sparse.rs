//! Sparse binary volumes: the same box of the lattice as [`Volume`], stored by bricks of
//! [`BRICK`]³ voxels so that memory follows the occupied shell, not the box.
//!
//! Each brick is empty, full (every voxel of the brick that lies in the box is inside) or mixed;
//! a mixed brick stores one bit per voxel, as [`BRICK`]² rows of [`BRICK`] bits along x. The
//! representation is canonical (a brick whose bits are all set or all clear is stored as full
//! or empty), so two sparse volumes are equal exactly when they hold the same voxels on the same
//! box and grid.
//!
//! Memory: 4 bytes per brick of the box (the directory: `voxels/1024` bytes, 8 MiB for a 2048³
//! box) plus 512 bytes per mixed brick; a dense [`Volume`] of the same box takes `voxels` bytes.
//! Lookups ([`SparseVolume::is_inside`]) are `O(1)`.

use super::{check_origin, Volume, MAX_DIM};
use crate::context::{try_filled, try_with_capacity};
use crate::error::{ensure_positive, Error, Result};
use crate::grid::Grid;
use rayon::prelude::*;

/// Side of a brick, in voxels.
pub const BRICK: usize = 16;
/// Rows of bits per brick (`BRICK²`; row `y + BRICK·z` holds the brick's voxels along x).
pub(crate) const BRICK_ROWS: usize = BRICK * BRICK;
/// Largest number of voxels a sparse box may span: surfel keys hold `linear index << 3`.
pub const MAX_SPARSE_VOXELS: u64 = 1 << 60;

const EMPTY: u32 = 0;
const FULL: u32 = 1;
/// Directory entries from this value on index the mixed bricks (`entry − MIXED`).
const MIXED: u32 = 2;

/// The bits of one mixed brick: row `y + BRICK·z`, bit `x` (local to the brick).
pub(crate) type BrickBits = [u16; BRICK_ROWS];

/// One brick's content, as produced by a digitizer.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum BrickContent {
    /// Every voxel of the brick inside the box is inside.
    Full,
    /// Some voxels inside: the bits (bits outside the box clear).
    Mixed(Box<BrickBits>),
}

/// A binary volume on a box of the lattice, stored by bricks (see the module documentation).
#[derive(Clone, PartialEq)]
pub struct SparseVolume {
    dims: [usize; 3],
    origin: [i64; 3],
    grid: Grid,
    /// Bricks per axis (`⌈dims / BRICK⌉`).
    bricks: [usize; 3],
    /// Per brick (x fastest): [`EMPTY`], [`FULL`] or `MIXED + index` into `mixed`.
    directory: Vec<u32>,
    mixed: Vec<BrickBits>,
}

impl std::fmt::Debug for SparseVolume {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (full, mixed) = self.brick_counts();
        f.debug_struct("SparseVolume")
            .field("dims", &self.dims)
            .field("origin", &self.origin)
            .field("grid", &self.grid)
            .field("full_bricks", &full)
            .field("mixed_bricks", &mixed)
            .finish()
    }
}

/// Checks the dimensions of a sparse box; returns its voxel count.
fn checked_sparse_count(dims: [usize; 3]) -> Result<u64> {
    if dims.contains(&0) {
        return Err(Error::InvalidArgument(format!(
            "volume dimensions must be ≥ 1, got {dims:?}"
        )));
    }
    if dims.iter().any(|&d| d > MAX_DIM) {
        return Err(Error::TooLarge(format!(
            "volume dimensions {dims:?} exceed the per-axis limit {MAX_DIM}"
        )));
    }
    let n = dims.iter().map(|&d| d as u64).product::<u64>();
    if n > MAX_SPARSE_VOXELS {
        return Err(Error::TooLarge(format!(
            "a box of {dims:?} voxels exceeds the limit of 2^60 voxels"
        )));
    }
    Ok(n)
}

/// Whether a content has any voxel inside (a full brick always has).
fn bits_any(content: &BrickContent) -> bool {
    match content {
        BrickContent::Full => true,
        BrickContent::Mixed(bits) => bits.iter().any(|&r| r != 0),
    }
}

/// Brick coordinates of brick index `b` among `bricks` per axis (x fastest).
#[inline]
fn brick_of(bricks: [usize; 3], b: usize) -> [usize; 3] {
    [
        b % bricks[0],
        (b / bricks[0]) % bricks[1],
        b / (bricks[0] * bricks[1]),
    ]
}

/// Bits `0..n` set (`n ≤ 16`).
#[inline]
fn low_bits(n: usize) -> u16 {
    if n >= 16 {
        u16::MAX
    } else {
        (1u16 << n) - 1
    }
}

impl SparseVolume {
    /// Assembles a volume from the digitized bricks `(brick index, content)` (any order, each
    /// brick at most once; absent bricks are empty). Canonicalises all-set and all-clear bits.
    pub(crate) fn from_bricks(
        dims: [usize; 3],
        origin: [i64; 3],
        grid: Grid,
        mut contents: Vec<(usize, BrickContent)>,
    ) -> Result<SparseVolume> {
        SparseVolume::check_box(dims, origin)?;
        grid.check()?;
        let bricks = dims.map(|d| d.div_ceil(BRICK));
        let count = bricks[0] * bricks[1] * bricks[2];
        let mut volume = SparseVolume {
            dims,
            origin,
            grid,
            bricks,
            directory: try_filled(count, EMPTY, "the brick directory")?,
            mixed: Vec::new(),
        };
        // Canonical form first, so that `mixed` is sized exactly.
        contents.retain_mut(|(b, content)| match content {
            BrickContent::Full => true,
            BrickContent::Mixed(bits) => {
                if *b < count && **bits == volume.full_rows(*b) {
                    *content = BrickContent::Full;
                }
                bits_any(content)
            }
        });
        let mixed_count = contents
            .iter()
            .filter(|(_, c)| matches!(c, BrickContent::Mixed(_)))
            .count();
        if mixed_count as u64 >= u64::from(u32::MAX - MIXED) {
            return Err(Error::TooLarge(format!("{mixed_count} mixed bricks")));
        }
        volume.mixed = try_with_capacity(mixed_count, "the mixed bricks")?;
        contents.sort_unstable_by_key(|(b, _)| *b);
        for (b, content) in contents {
            if b >= count || volume.directory[b] != EMPTY {
                return Err(Error::InvalidArgument(format!(
                    "brick {b} of {count} given twice or out of range"
                )));
            }
            volume.directory[b] = match content {
                BrickContent::Full => FULL,
                BrickContent::Mixed(bits) => {
                    volume.mixed.push(*bits);
                    MIXED + (volume.mixed.len() - 1) as u32
                }
            };
        }
        Ok(volume)
    }

    /// Checks a box for a sparse volume (dimensions, voxel count, lattice range) before any
    /// work is done on it.
    pub(crate) fn check_box(dims: [usize; 3], origin: [i64; 3]) -> Result<()> {
        checked_sparse_count(dims)?;
        check_origin(origin, dims)
    }

    /// The sparse form of a dense volume (same box, grid and voxels). `O(voxels)`.
    pub fn from_volume(volume: &Volume) -> Result<SparseVolume> {
        let dims = volume.dims();
        let bricks = dims.map(|d| d.div_ceil(BRICK));
        let data = volume.data();
        let [nx, ny, _] = dims;
        let contents: Vec<(usize, BrickContent)> = (0..bricks[0] * bricks[1] * bricks[2])
            .into_par_iter()
            .filter_map(|b| {
                let [bx, by, bz] = brick_of(bricks, b);
                let mut bits: BrickBits = [0; BRICK_ROWS];
                let mut any = false;
                for (r, row) in bits.iter_mut().enumerate() {
                    let (y, z) = (by * BRICK + r % BRICK, bz * BRICK + r / BRICK);
                    if y >= ny || z >= dims[2] {
                        continue;
                    }
                    for x in bx * BRICK..((bx + 1) * BRICK).min(nx) {
                        if data[x + nx * (y + ny * z)] != 0 {
                            *row |= 1 << (x - bx * BRICK);
                            any = true;
                        }
                    }
                }
                any.then(|| (b, BrickContent::Mixed(Box::new(bits))))
            })
            .collect();
        SparseVolume::from_bricks(dims, volume.origin(), *volume.grid(), contents)
    }

    /// The dense form (fails like [`Volume::new`] when the box is too large for bytes).
    pub fn to_volume(&self) -> Result<Volume> {
        let mut v = Volume::new(self.dims, self.origin, self.grid.h_max())?.with_grid(self.grid)?;
        let [nx, ny, _] = self.dims;
        let data = v.data_mut();
        data.par_chunks_mut(nx * ny)
            .enumerate()
            .for_each(|(z, layer)| {
                for y in 0..ny {
                    for bx in 0..self.bricks[0] {
                        let bits = self.row_bits(bx, y as i64, z as i64);
                        for i in 0..BRICK.min(nx - bx * BRICK) {
                            layer[bx * BRICK + i + nx * y] = u8::from(bits >> i & 1 == 1);
                        }
                    }
                }
            });
        Ok(v)
    }

    placement_accessors!();

    /// Number of voxels of the box.
    pub fn voxel_count(&self) -> u64 {
        self.dims.iter().map(|&d| d as u64).product()
    }

    /// Bricks per axis (`⌈dims / BRICK⌉`).
    pub fn brick_dims(&self) -> [usize; 3] {
        self.bricks
    }

    /// Numbers of full and of mixed bricks.
    pub fn brick_counts(&self) -> (usize, usize) {
        let full = self.directory.par_iter().filter(|&&e| e == FULL).count();
        (full, self.mixed.len())
    }

    /// Heap bytes held (directory and mixed bricks).
    pub fn heap_bytes(&self) -> usize {
        self.directory.len() * 4 + self.mixed.len() * std::mem::size_of::<BrickBits>()
    }

    /// The bits of full brick `b` (the voxels of the brick that lie in the box).
    fn full_rows(&self, b: usize) -> BrickBits {
        let [bx, by, bz] = self.brick_coords(b);
        let xs = low_bits(self.dims[0] - bx * BRICK);
        let mut rows = [0u16; BRICK_ROWS];
        for (r, row) in rows.iter_mut().enumerate() {
            let (y, z) = (by * BRICK + r % BRICK, bz * BRICK + r / BRICK);
            if y < self.dims[1] && z < self.dims[2] {
                *row = xs;
            }
        }
        rows
    }

    /// Brick coordinates of brick index `b`.
    #[inline]
    pub(crate) fn brick_coords(&self, b: usize) -> [usize; 3] {
        brick_of(self.bricks, b)
    }

    /// Indices of the bricks that are not empty, increasing.
    pub(crate) fn occupied_bricks(&self) -> Vec<usize> {
        self.directory
            .par_iter()
            .enumerate()
            .filter(|(_, &e)| e != EMPTY)
            .map(|(b, _)| b)
            .collect()
    }

    /// Whether brick `(bx, by, bz)` (in range) is full.
    #[inline]
    pub(crate) fn is_full_brick(&self, b: [usize; 3]) -> bool {
        self.directory[b[0] + self.bricks[0] * (b[1] + self.bricks[1] * b[2])] == FULL
    }

    /// Whether brick row `(by, bz)` has no occupied brick along x.
    pub(crate) fn brick_row_is_empty(&self, by: usize, bz: usize) -> bool {
        let start = self.bricks[0] * (by + self.bricks[1] * bz);
        self.directory[start..start + self.bricks[0]]
            .iter()
            .all(|&e| e == EMPTY)
    }

    /// The inside bits of local voxels `x = BRICK·bx + i` (bit `i`) of row `(y, z)`: 0 when the
    /// row or brick is outside the box.
    #[inline]
    pub(crate) fn row_bits(&self, bx: usize, y: i64, z: i64) -> u16 {
        if y < 0 || z < 0 || y >= self.dims[1] as i64 || z >= self.dims[2] as i64 {
            return 0;
        }
        if bx >= self.bricks[0] {
            return 0;
        }
        let (y, z) = (y as usize, z as usize);
        let b = bx + self.bricks[0] * (y / BRICK + self.bricks[1] * (z / BRICK));
        match self.directory[b] {
            EMPTY => 0,
            FULL => low_bits(self.dims[0] - bx * BRICK),
            m => self.mixed[(m - MIXED) as usize][y % BRICK + BRICK * (z % BRICK)],
        }
    }

    /// Whether local voxel `(i, j, k)` is inside; anything outside the box is outside.
    #[inline]
    pub fn is_inside_local(&self, i: i64, j: i64, k: i64) -> bool {
        if i < 0 || i >= self.dims[0] as i64 {
            return false;
        }
        let i = i as usize;
        self.row_bits(i / BRICK, j, k) >> (i % BRICK) & 1 == 1
    }

    /// Whether the lattice point `p` (global coordinates) is an inside voxel.
    #[inline]
    pub fn is_inside(&self, p: [i64; 3]) -> bool {
        self.is_inside_local(
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        )
    }

    /// Number of inside voxels.
    pub fn inside_count(&self) -> u64 {
        (0..self.directory.len())
            .into_par_iter()
            .map(|b| match self.directory[b] {
                EMPTY => 0,
                FULL => self
                    .full_rows(b)
                    .iter()
                    .map(|r| u64::from(r.count_ones()))
                    .sum(),
                m => self.mixed[(m - MIXED) as usize]
                    .iter()
                    .map(|r| u64::from(r.count_ones()))
                    .sum(),
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(dims: [usize; 3]) -> Volume {
        let mut v = Volume::new(dims, [-3, 5, 7], 0.5).unwrap();
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    // A ball, a full slab and some scattered voxels.
                    let (x, y, z) = (i as f64 - 20.0, j as f64 - 9.0, k as f64 - 12.0);
                    let inside =
                        x * x + y * y + z * z < 81.0 || k < 3 || (i * 7 + j * 3 + k) % 29 == 0;
                    v.set_local(i, j, k, inside).unwrap();
                }
            }
        }
        v
    }

    #[test]
    fn sparse_volumes_hold_the_same_voxels_as_dense_ones() {
        for dims in [[37, 19, 35], [16, 16, 16], [1, 1, 1], [40, 3, 17]] {
            let dense = checker(dims);
            let sparse = SparseVolume::from_volume(&dense).unwrap();
            assert_eq!(sparse.dims(), dims);
            assert_eq!(sparse.origin(), dense.origin());
            assert_eq!(sparse.inside_count(), dense.inside_count() as u64);
            for k in -1..=dims[2] as i64 {
                for j in -1..=dims[1] as i64 {
                    for i in -1..=dims[0] as i64 {
                        assert_eq!(
                            sparse.is_inside_local(i, j, k),
                            dense.is_inside_local(i, j, k),
                            "{dims:?} ({i}, {j}, {k})"
                        );
                    }
                }
            }
            assert_eq!(sparse.to_volume().unwrap(), dense);
        }
    }

    #[test]
    fn bricks_are_canonical_and_memory_follows_the_occupied_bricks() {
        let dense = checker([37, 19, 35]);
        let sparse = SparseVolume::from_volume(&dense).unwrap();
        let (full, mixed) = sparse.brick_counts();
        assert_eq!(sparse.brick_dims(), [3, 2, 3]);
        // The slab k < 3 fills no brick; bricks are mixed (scattered voxels are everywhere).
        assert_eq!(full, 0);
        assert_eq!(mixed, 18);
        // An all-inside box is only full bricks, the partial ones included.
        let all = Volume::from_mask([20, 17, 3], [0; 3], 1.0, &[1; 20 * 17 * 3]).unwrap();
        let s = SparseVolume::from_volume(&all).unwrap();
        assert_eq!(s.brick_counts(), (4, 0));
        assert_eq!(s.inside_count(), 20 * 17 * 3);
        assert_eq!(s.heap_bytes(), 4 * 4);
        // Equality is equality of voxels.
        let empty = Volume::new([20, 17, 3], [0; 3], 1.0).unwrap();
        let e = SparseVolume::from_volume(&empty).unwrap();
        assert_eq!(e.brick_counts(), (0, 0));
        assert_ne!(e, s);
        assert_eq!(e, SparseVolume::from_volume(&empty).unwrap());
    }

    #[test]
    fn absurd_sparse_boxes_are_errors() {
        let g = Grid::isotropic(1.0).unwrap();
        let e = SparseVolume::from_bricks([MAX_DIM + 1, 1, 1], [0; 3], g, Vec::new()).unwrap_err();
        assert!(matches!(e, Error::TooLarge(_)), "{e}");
        assert!(SparseVolume::from_bricks([0, 1, 1], [0; 3], g, Vec::new()).is_err());
        assert!(SparseVolume::from_bricks([4, 4, 4], [i64::MAX, 0, 0], g, Vec::new()).is_err());
        let e = SparseVolume::from_bricks([4, 4, 4], [0; 3], g, vec![(1, BrickContent::Full)]);
        assert!(e.is_err());
    }
}
