//! Scalar images: typed 3-D arrays with their geometry, and the selection that turns them into
//! the binary [`Volume`] the pipeline works on.
//!
//! An [`Image`] keeps its voxels in their own type (`u8` … `f64`, never widened in memory), x
//! fastest, then y, then z, with the geometry read from the file: voxel `(i, j, k)` sits at
//! `origin + D·diag(spacing)·(i, j, k)` (`D` the direction matrix, orthonormal). A
//! [`Selection`] decides which voxels are inside.
//!
//! The pipeline computes on an isotropic index lattice for now: [`Image::to_volume`] accepts
//! images whose spacing is isotropic, whose direction is the identity and whose origin is a
//! lattice point (`origin / spacing` integral), and refuses the others with a message saying so —
//! never a silently wrong surface. Anisotropic and rotated geometry is the next step.

mod dgtal;
mod metaimage;
mod mgh;
mod nifti;
mod nrrd;
mod payload;
mod selection;
mod vol;

pub use metaimage::{parse_metaimage, read_metaimage};
pub use mgh::{mgh_bytes, parse_mgh, read_mgh};
pub use nifti::{nifti_bytes, parse_nifti, read_nifti, write_nifti, NiftiOptions};
pub use nrrd::{parse_nrrd, read_nrrd};
pub use selection::{Bound, Selection};
pub(crate) use vol::KeyValueHeader;
pub use vol::MAX_HEADER_BYTES;

use crate::error::{Error, Result};
pub use crate::grid::Grid;
use crate::names::Named;
use crate::volume::{checked_voxel_count, Volume};

#[macro_use]
mod data;
#[cfg(test)]
mod tests;
pub use data::*;

/// The file formats [`Image::read`] recognises by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// DGtal `.vol` (grey values kept).
    Vol,
    /// DGtal `.longvol` (64-bit words, stored as `u32`).
    Longvol,
    /// DGtal `.pgm3d` (3-D PGM, ASCII or binary, 8 or 16 bits).
    Pgm3d,
    /// NIfTI-1/2: `.nii`, `.nii.gz`, `.hdr`/`.img` (optionally gzipped).
    Nifti,
    /// NRRD: `.nrrd`, `.nhdr`.
    Nrrd,
    /// MetaImage: `.mha`, `.mhd`.
    MetaImage,
    /// FreeSurfer MGH: `.mgh`, `.mgz` (gzipped).
    Mgh,
}

crate::named!(
    ImageFormat,
    "image format",
    [
        (ImageFormat::Vol, "vol", "DGtal .vol"),
        (ImageFormat::Longvol, "longvol", "DGtal .longvol"),
        (ImageFormat::Pgm3d, "pgm3d", "DGtal .pgm3d (3-D PGM)"),
        (
            ImageFormat::Nifti,
            "nifti",
            "NIfTI-1/2: .nii, .nii.gz, .hdr/.img"
        ),
        (ImageFormat::Nrrd, "nrrd", "NRRD: .nrrd, .nhdr"),
        (ImageFormat::MetaImage, "metaimage", "MetaImage: .mha, .mhd"),
        (ImageFormat::Mgh, "mgh", "FreeSurfer MGH: .mgh, .mgz"),
    ]
);

impl ImageFormat {
    /// Every format.
    pub const ALL: [ImageFormat; 7] = [
        ImageFormat::Vol,
        ImageFormat::Longvol,
        ImageFormat::Pgm3d,
        ImageFormat::Nifti,
        ImageFormat::Nrrd,
        ImageFormat::MetaImage,
        ImageFormat::Mgh,
    ];

    /// The format of `path` by its extension (`None`: not recognised).
    pub fn of(path: &std::path::Path) -> Option<ImageFormat> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        if name.ends_with(".vol") {
            Some(ImageFormat::Vol)
        } else if name.ends_with(".longvol") {
            Some(ImageFormat::Longvol)
        } else if name.ends_with(".pgm3d") {
            Some(ImageFormat::Pgm3d)
        } else if [".nii", ".hdr", ".img"].iter().any(|e| name.ends_with(e)) {
            Some(ImageFormat::Nifti)
        } else if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
            Some(ImageFormat::Nrrd)
        } else if name.ends_with(".mha") || name.ends_with(".mhd") {
            Some(ImageFormat::MetaImage)
        } else if name.ends_with(".mgh") || name.ends_with(".mgz") {
            Some(ImageFormat::Mgh)
        } else {
            None
        }
    }
}

/// What a selection kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SelectionReport {
    /// Voxels inside.
    pub inside: usize,
    /// NaN voxels (never inside).
    pub nan: usize,
}

/// A 3-D scalar image with its geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    dims: [usize; 3],
    data: ImageData,
    geometry: Grid,
}

impl Image {
    /// An image of `dims` voxels (x fastest). Fails on a wrong voxel count, absurd dimensions or
    /// an invalid geometry.
    pub fn new(dims: [usize; 3], data: ImageData, geometry: Grid) -> Result<Image> {
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        if data.len() != n {
            return Err(Error::InvalidArgument(format!(
                "{} voxels for dimensions {dims:?} ({n} needed)",
                data.len()
            )));
        }
        geometry.check()?;
        Ok(Image {
            dims,
            data,
            geometry,
        })
    }

    /// Dimensions `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The voxels.
    pub fn data(&self) -> &ImageData {
        &self.data
    }

    /// The scalar type.
    pub fn scalar_type(&self) -> ScalarType {
        self.data.scalar_type()
    }

    /// Spacing, origin and direction.
    pub fn geometry(&self) -> &Grid {
        &self.geometry
    }

    /// `(min, max)` over the non-NaN voxels (`None` when every voxel is NaN). `O(N)`.
    pub fn value_range(&self) -> Option<(f64, f64)> {
        fn range<T: Voxel>(v: &[T]) -> Option<(f64, f64)> {
            v.iter()
                .map(|x| x.to_f64())
                .filter(|x| !x.is_nan())
                .fold(None, |acc, x| {
                    Some(match acc {
                        None => (x, x),
                        Some((lo, hi)) => (lo.min(x), hi.max(x)),
                    })
                })
        }
        with_voxels!(&self.data, v => range(v))
    }

    /// Number of NaN voxels (0 for integer images).
    pub fn nan_count(&self) -> usize {
        match &self.data {
            ImageData::F32(v) => v.iter().filter(|x| x.is_nan()).count(),
            ImageData::F64(v) => v.iter().filter(|x| x.is_nan()).count(),
            _ => 0,
        }
    }

    /// The distinct values of an integer image with their voxel counts, increasing, or `None`
    /// for float images and for more than `max_labels` distinct values. `O(N log N)` at most.
    pub fn labels(&self, max_labels: usize) -> Option<Vec<(i64, usize)>> {
        fn histogram<T: Voxel>(v: &[T], max: usize) -> Option<Vec<(i64, usize)>> {
            let mut counts = std::collections::BTreeMap::<i64, usize>::new();
            for x in v {
                *counts.entry(x.to_f64() as i64).or_insert(0) += 1;
                if counts.len() > max {
                    return None;
                }
            }
            Some(counts.into_iter().collect())
        }
        if !self.scalar_type().is_integer() {
            return None;
        }
        with_voxels!(&self.data, v => histogram(v, max_labels))
    }

    /// How many voxels `selection` keeps (and how many are NaN), without building a volume.
    /// `O(N)`, parallel.
    pub fn count_selected(&self, selection: &Selection) -> Result<SelectionReport> {
        selection.check()?;
        Ok(with_voxels!(&self.data, v => select(v, selection, None)))
    }

    /// The binary volume of the voxels `selection` keeps, on the image's grid (spacing, origin
    /// and direction as read). When the direction is the identity and the origin is a whole
    /// number of voxels along each axis, the volume's lattice starts at `origin / spacing` on a
    /// grid at the world origin (as `.vol` files place their boxes); otherwise the lattice starts
    /// at 0 and the grid carries the origin. `O(N)`, parallel.
    pub fn to_volume(&self, selection: &Selection) -> Result<(Volume, SelectionReport)> {
        selection.check()?;
        let (grid, origin) = self.lattice();
        let mut mask: Vec<u8> = zeroed_vec(self.data.len())?;
        let report = with_voxels!(&self.data, v => select(v, selection, Some(&mut mask)));
        let volume = Volume::from_binary(self.dims, origin, grid.h_max(), mask)?.with_grid(grid)?;
        Ok((volume, report))
    }

    /// The grid and integer lattice origin of the volume of this image (see
    /// [`to_volume`](Self::to_volume)).
    pub(crate) fn lattice(&self) -> (Grid, [i64; 3]) {
        let g = self.geometry;
        if g.direction == crate::grid::IDENTITY {
            let p = [0, 1, 2].map(|a| g.origin[a] / g.spacing[a]);
            if p.iter()
                .all(|v| (v - v.round()).abs() <= 1e-6 && v.abs() <= 1e12)
            {
                let grid = Grid {
                    origin: [0.0; 3],
                    ..g
                };
                return (grid, p.map(|v| v.round() as i64));
            }
        }
        (g, [0; 3])
    }

    /// An image from a binary volume (`u8`, 1 inside, 0 outside) with its grid: the image's
    /// origin is the world position of the volume's first voxel.
    pub fn from_volume(volume: &Volume) -> Image {
        let grid = *volume.grid();
        let first = crate::digitize::grid_point(&grid, volume.origin());
        Image {
            dims: volume.dims(),
            data: ImageData::U8(volume.data().to_vec()),
            geometry: Grid {
                origin: first,
                ..grid
            },
        }
    }

    /// Reads an image file, its format chosen by extension ([`ImageFormat::of`]; headerless
    /// `.raw` files need [`Image::read_raw`]).
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<(ImageFormat, Image)> {
        let path = path.as_ref();
        let format = ImageFormat::of(path).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "{}: unknown image format (.vol, .longvol, .pgm3d, .nii, .nii.gz, .hdr/.img, .nrrd, .nhdr, .mha, .mhd, .mgh, .mgz; \
                 .raw with its layout)",
                path.display()
            ))
        })?;
        Ok((format, Image::read_as(path, format)?))
    }

    /// Reads an image file in the given format, whatever its extension.
    pub fn read_as(path: impl AsRef<std::path::Path>, format: ImageFormat) -> Result<Image> {
        let path = path.as_ref();
        match format {
            ImageFormat::Vol => Image::read_vol(path),
            ImageFormat::Longvol => Image::read_longvol(path),
            ImageFormat::Pgm3d => Image::read_pgm3d(path),
            ImageFormat::Nifti => read_nifti(path, NiftiOptions::default()),
            ImageFormat::Nrrd => read_nrrd(path),
            ImageFormat::MetaImage => read_metaimage(path),
            ImageFormat::Mgh => read_mgh(path),
        }
    }

    /// Reads a DGtal `.vol` file keeping its grey values (`u8`), unit spacing, origin from
    /// `Center-X/Y/Z` as [`Volume::read_vol`] places it.
    pub fn read_vol(path: impl AsRef<std::path::Path>) -> Result<Image> {
        let path = path.as_ref();
        let bytes = crate::context::read_file(path)?;
        Image::parse_vol(&bytes).map_err(|e| e.in_file(path.display()))
    }

    /// Parses `.vol` bytes keeping the grey values (see [`Image::read_vol`]).
    pub fn parse_vol(bytes: &[u8]) -> Result<Image> {
        let (dims, origin, data) = vol::parse_vol_voxels(bytes)?;
        Image::new(
            dims,
            ImageData::U8(data),
            Grid {
                origin: origin.map(|o| o as f64),
                ..Grid::default()
            },
        )
    }

    /// A headerless `.raw` file of `nx·ny·nz` voxels of type `t` (x fastest), little- or
    /// big-endian, unit geometry. The file size must match exactly (checked before reading).
    pub fn read_raw(
        path: impl AsRef<std::path::Path>,
        dims: [usize; 3],
        t: ScalarType,
        big_endian: bool,
    ) -> Result<Image> {
        let path = path.as_ref();
        let n = checked_voxel_count(dims.map(|d| d as u64))?;
        let need = (n as u64).checked_mul(t.size() as u64);
        let len = std::fs::metadata(path)
            .map_err(|e| Error::io(path.display(), e))?
            .len();
        if need != Some(len) {
            return Err(Error::Parse(format!(
                "{}: {len} bytes, {dims:?} voxels of {} need {}",
                path.display(),
                t.name(),
                need.map_or("more than 2^64".to_string(), |b| b.to_string())
            )));
        }
        let bytes = crate::context::read_file(path)?;
        Image::new(
            dims,
            ImageData::from_bytes(t, &bytes, big_endian)?,
            Grid::default(),
        )
    }
}
