//! Binary voxel volumes: a box of the lattice `Z³` with a grid step, one byte per voxel.
//!
//! Voxel `(i, j, k)` of the box (local indices, `0 ≤ i < nx` …) is the lattice point
//! `p = origin + (i, j, k)`, at world position `grid.origin + D·diag(s)·p` ([`Grid`]; for the
//! usual isotropic grid of step `h`, `h·p`). Storage is x fastest, then y, then z.
//! A voxel is inside when its byte is non-zero; constructors normalise inside voxels to 1.
//! Everything outside the box is outside.

/// The placement accessors of [`Volume`] and [`SparseVolume`] (both hold `dims`, `origin` and
/// `grid` fields): one definition, so that the two kinds of voxels stay interchangeable.
macro_rules! placement_accessors {
    () => {
        /// Extent `(nx, ny, nz)` in voxels.
        pub fn dims(&self) -> [usize; 3] {
            self.dims
        }

        /// Lattice coordinates of local voxel `(0, 0, 0)`.
        pub fn origin(&self) -> [i64; 3] {
            self.origin
        }

        /// Grid step `h` (length of a voxel edge); on an anisotropic grid, the largest spacing.
        pub fn h(&self) -> f64 {
            self.grid.h_max()
        }

        /// Where the lattice sits: spacing, origin and direction.
        pub fn grid(&self) -> &Grid {
            &self.grid
        }

        /// Sets an isotropic grid step (finite, > 0), keeping the grid's origin and direction.
        pub fn set_h(&mut self, h: f64) -> Result<()> {
            let h = ensure_positive("grid step h", h)?;
            self.set_grid(Grid {
                spacing: [h; 3],
                ..self.grid
            })
        }

        /// Places the lattice on `grid` (checked: positive spacing, orthonormal direction).
        pub fn set_grid(&mut self, grid: Grid) -> Result<()> {
            grid.check()?;
            self.grid = grid;
            Ok(())
        }
    };
}

mod io;
mod sparse;

pub(crate) use sparse::{BrickBits, BrickContent, BRICK_ROWS};

pub use io::VolVersion;
pub use sparse::{SparseVolume, BRICK, MAX_SPARSE_VOXELS};

use crate::context::try_zeroed_bytes;
use crate::error::{ensure_positive, Error, Result};
use crate::grid::Grid;
use std::sync::Arc;

/// Largest number of voxels a volume may hold (4 GiB of bytes).
pub const MAX_VOXELS: u64 = 1 << 32;
/// Largest extent along one axis.
pub const MAX_DIM: usize = 1 << 20;

/// A binary volume on a box of the lattice.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    dims: [usize; 3],
    origin: [i64; 3],
    grid: Grid,
    data: Vec<u8>,
}

/// Checks dims against [`MAX_DIM`] and [`MAX_VOXELS`]; returns the voxel count.
pub fn checked_voxel_count(dims: [u64; 3]) -> Result<usize> {
    if dims.contains(&0) {
        return Err(Error::InvalidArgument(format!(
            "volume dimensions must be ≥ 1, got {dims:?}"
        )));
    }
    if dims.iter().any(|&d| d > MAX_DIM as u64) {
        return Err(Error::TooLarge(format!(
            "volume dimensions {dims:?} exceed the per-axis limit {MAX_DIM}"
        )));
    }
    let n = dims[0]
        .checked_mul(dims[1])
        .and_then(|v| v.checked_mul(dims[2]))
        .filter(|&n| n <= MAX_VOXELS)
        .ok_or_else(|| {
            Error::TooLarge(format!(
                "volume of {} × {} × {} voxels exceeds the limit of {MAX_VOXELS} voxels",
                dims[0], dims[1], dims[2]
            ))
        })?;
    usize::try_from(n).map_err(|_| Error::TooLarge(format!("{n} voxels do not fit in memory")))
}

fn check_origin(origin: [i64; 3], dims: [usize; 3]) -> Result<()> {
    // Khalimsky coordinates 2p+1 of every voxel and its neighbours must fit comfortably in i64.
    const LIMIT: i64 = 1 << 40;
    for a in 0..3 {
        let end = origin[a].checked_add(dims[a] as i64);
        if origin[a].abs() > LIMIT || end.is_none_or(|e| e.abs() > LIMIT) {
            return Err(Error::TooLarge(format!(
                "volume origin {origin:?} is out of range (|coordinate| ≤ 2^40)"
            )));
        }
    }
    Ok(())
}

impl Volume {
    /// An all-outside volume. Fails (without allocating) on absurd sizes, or when the memory
    /// cannot be reserved.
    pub fn new(dims: [usize; 3], origin: [i64; 3], h: f64) -> Result<Volume> {
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        check_origin(origin, dims)?;
        let h = ensure_positive("grid step h", h)?;
        Ok(Volume {
            dims,
            origin,
            grid: Grid::isotropic(h)?,
            data: try_zeroed_bytes(n)?,
        })
    }

    /// A volume from a caller's mask (x fastest; non-zero = inside). `mask.len()` must equal
    /// `nx·ny·nz`.
    pub fn from_mask(dims: [usize; 3], origin: [i64; 3], h: f64, mask: &[u8]) -> Result<Volume> {
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        if mask.len() != n {
            return Err(Error::InvalidArgument(format!(
                "mask has {} bytes, dimensions {dims:?} need {n}",
                mask.len()
            )));
        }
        let mut v = Volume::new(dims, origin, h)?;
        for (d, &m) in v.data.iter_mut().zip(mask) {
            *d = u8::from(m != 0);
        }
        Ok(v)
    }

    /// Takes ownership of a mask that is already 0/1 (no normalising pass).
    pub(crate) fn from_binary(
        dims: [usize; 3],
        origin: [i64; 3],
        h: f64,
        data: Vec<u8>,
    ) -> Result<Volume> {
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        check_origin(origin, dims)?;
        let h = ensure_positive("grid step h", h)?;
        if data.len() != n {
            return Err(Error::InvalidArgument(format!(
                "{} voxel bytes for dimensions {dims:?} ({n} needed)",
                data.len()
            )));
        }
        debug_assert!(data.iter().all(|&d| d <= 1));
        Ok(Volume {
            dims,
            origin,
            grid: Grid::isotropic(h)?,
            data,
        })
    }

    /// Takes ownership of raw bytes, normalising non-zero to 1.
    pub(crate) fn from_bytes(
        dims: [usize; 3],
        origin: [i64; 3],
        h: f64,
        mut data: Vec<u8>,
    ) -> Result<Volume> {
        for d in &mut data {
            *d = u8::from(*d != 0);
        }
        Volume::from_binary(dims, origin, h, data)
    }

    placement_accessors!();

    /// The volume placed on `grid` (checked).
    pub fn with_grid(mut self, grid: Grid) -> Result<Volume> {
        self.set_grid(grid)?;
        Ok(self)
    }

    /// Number of voxels of the box.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether the box has no voxel (never true for a constructed volume).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The voxel bytes (0 = outside, 1 = inside), x fastest.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    pub(crate) fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Linear index of local voxel `(i, j, k)` (no bounds check beyond debug assertions).
    #[inline]
    pub fn linear_index(&self, i: usize, j: usize, k: usize) -> usize {
        debug_assert!(i < self.dims[0] && j < self.dims[1] && k < self.dims[2]);
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Whether local voxel `(i, j, k)` is inside; anything outside the box is outside.
    #[inline]
    pub fn is_inside_local(&self, i: i64, j: i64, k: i64) -> bool {
        let [nx, ny, nz] = self.dims;
        if i < 0 || j < 0 || k < 0 || i >= nx as i64 || j >= ny as i64 || k >= nz as i64 {
            return false;
        }
        self.data[i as usize + nx * (j as usize + ny * k as usize)] != 0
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

    /// Marks local voxel `(i, j, k)` inside or outside; out-of-box indices are an error.
    pub fn set_local(&mut self, i: usize, j: usize, k: usize, inside: bool) -> Result<()> {
        if i >= self.dims[0] || j >= self.dims[1] || k >= self.dims[2] {
            return Err(Error::InvalidArgument(format!(
                "voxel ({i}, {j}, {k}) outside volume of dimensions {:?}",
                self.dims
            )));
        }
        let idx = self.linear_index(i, j, k);
        self.data[idx] = u8::from(inside);
        Ok(())
    }

    /// Number of inside voxels.
    pub fn inside_count(&self) -> usize {
        self.data.iter().map(|&b| usize::from(b)).sum()
    }
}

/// The voxels a surface is made of: a dense [`Volume`] or a [`SparseVolume`] (same box model,
/// same lattice coordinates; the surfaces extracted from either are identical).
#[derive(Clone, Debug, PartialEq)]
pub enum Voxels {
    /// One byte per voxel of the box.
    Dense(Arc<Volume>),
    /// Bricks of the occupied shell.
    Sparse(Arc<SparseVolume>),
}

impl From<Volume> for Voxels {
    fn from(v: Volume) -> Voxels {
        Voxels::Dense(Arc::new(v))
    }
}

impl From<Arc<Volume>> for Voxels {
    fn from(v: Arc<Volume>) -> Voxels {
        Voxels::Dense(v)
    }
}

impl From<SparseVolume> for Voxels {
    fn from(v: SparseVolume) -> Voxels {
        Voxels::Sparse(Arc::new(v))
    }
}

impl From<Arc<SparseVolume>> for Voxels {
    fn from(v: Arc<SparseVolume>) -> Voxels {
        Voxels::Sparse(v)
    }
}

impl Voxels {
    /// The voxels as a dense [`Volume`]: moved when dense (copied if shared), converted from
    /// bricks otherwise ([`Error::TooLarge`](crate::Error::TooLarge) beyond the dense limit).
    /// `O(box)` for bricks.
    pub fn into_dense(self) -> crate::error::Result<Volume> {
        match self {
            Voxels::Dense(v) => Ok(Arc::try_unwrap(v).unwrap_or_else(|v| (*v).clone())),
            Voxels::Sparse(v) => v.to_volume(),
        }
    }

    /// The voxels as bricks: moved when sparse (copied if shared), converted otherwise.
    pub fn into_sparse(self) -> crate::error::Result<SparseVolume> {
        match self {
            Voxels::Sparse(v) => Ok(Arc::try_unwrap(v).unwrap_or_else(|v| (*v).clone())),
            Voxels::Dense(v) => SparseVolume::from_volume(&v),
        }
    }

    /// Extent `(nx, ny, nz)` in voxels.
    pub fn dims(&self) -> [usize; 3] {
        match self {
            Voxels::Dense(v) => v.dims(),
            Voxels::Sparse(v) => v.dims(),
        }
    }

    /// Lattice coordinates of local voxel `(0, 0, 0)`.
    pub fn origin(&self) -> [i64; 3] {
        match self {
            Voxels::Dense(v) => v.origin(),
            Voxels::Sparse(v) => v.origin(),
        }
    }

    /// Where the lattice sits: spacing, origin and direction.
    pub fn grid(&self) -> &Grid {
        match self {
            Voxels::Dense(v) => v.grid(),
            Voxels::Sparse(v) => v.grid(),
        }
    }

    /// Grid step `h`; on an anisotropic grid, the largest spacing.
    pub fn h(&self) -> f64 {
        self.grid().h_max()
    }

    /// Whether local voxel `(i, j, k)` is inside; anything outside the box is outside. `O(1)`.
    #[inline]
    pub fn is_inside_local(&self, i: i64, j: i64, k: i64) -> bool {
        match self {
            Voxels::Dense(v) => v.is_inside_local(i, j, k),
            Voxels::Sparse(v) => v.is_inside_local(i, j, k),
        }
    }

    /// Whether the lattice point `p` (global coordinates) is an inside voxel. `O(1)`.
    #[inline]
    pub fn is_inside(&self, p: [i64; 3]) -> bool {
        match self {
            Voxels::Dense(v) => v.is_inside(p),
            Voxels::Sparse(v) => v.is_inside(p),
        }
    }

    /// Number of inside voxels.
    pub fn inside_count(&self) -> u64 {
        match self {
            Voxels::Dense(v) => v.inside_count() as u64,
            Voxels::Sparse(v) => v.inside_count(),
        }
    }

    /// The dense volume, when the voxels are one.
    pub fn dense(&self) -> Option<&Arc<Volume>> {
        match self {
            Voxels::Dense(v) => Some(v),
            Voxels::Sparse(_) => None,
        }
    }

    /// Heap bytes held by the voxels.
    pub fn heap_bytes(&self) -> usize {
        match self {
            Voxels::Dense(v) => v.len(),
            Voxels::Sparse(v) => v.heap_bytes(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absurd_sizes_fail_before_allocating() {
        let e = Volume::new([1_000_000, 1_000_000, 1_000_000], [0; 3], 1.0).unwrap_err();
        assert!(matches!(e, Error::TooLarge(_)), "{e}");
        let e = checked_voxel_count([u64::MAX, u64::MAX, 2]).unwrap_err();
        assert!(matches!(e, Error::TooLarge(_)));
        assert!(Volume::new([0, 4, 4], [0; 3], 1.0).is_err());
        assert!(Volume::new([4, 4, 4], [0; 3], f64::NAN).is_err());
        assert!(Volume::new([4, 4, 4], [i64::MAX, 0, 0], 1.0).is_err());
    }

    #[test]
    fn mask_is_normalised_and_outside_of_box_is_outside() {
        let v = Volume::from_mask([2, 1, 1], [5, -3, 0], 0.5, &[0, 7]).unwrap();
        assert_eq!(v.data(), &[0, 1]);
        assert!(v.is_inside([6, -3, 0]));
        assert!(!v.is_inside([5, -3, 0]));
        assert!(!v.is_inside([7, -3, 0]));
        assert!(!v.is_inside_local(-1, 0, 0));
        assert!(Volume::from_mask([2, 2, 1], [0; 3], 1.0, &[1, 2, 3]).is_err());
    }
}
