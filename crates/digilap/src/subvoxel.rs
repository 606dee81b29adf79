//! Sub-voxel surfel positions from grey levels: the iso-surface crossing on each surfel's segment.
//!
//! A surfel joins an inside voxel `p` (value `a`) and an outside voxel `q` (value `b`); a
//! threshold `θ` of the selection lies between them, and the linearly interpolated grey level
//! crosses it at `p + τ·(q − p)` with `τ = (a − θ)/(a − b)`, clamped to
//! `[MIN_CROSSING, 1 − MIN_CROSSING]` (a voxel exactly at the iso-level would otherwise put all
//! its surfels on its centre and make degenerate dual triangles). Moving each
//! surfel from its centroid (`τ = ½`) to its crossing turns the dual mesh into an interpolated,
//! marching-cubes-like mesh of the grey image ([`PositionMode::Interpolated`]).
//!
//! [`gradient_normals`] is a further normal estimator from the same data: the grey levels'
//! central-difference gradient, interpolated between the two voxels at the crossing.
//!
//! The threshold of a surfel is the end of the selection interval that its outside value lies
//! beyond (the lower end for `]lo, +∞[`, the upper for `]−∞, hi]`, whichever is crossed for a
//! two-sided interval). Label and non-zero selections have no iso-level: their surfels stay at
//! the centroids. A surfel whose outside voxel is off the image, or whose values make no
//! crossing (equal, NaN), stays at its centroid too.

use crate::error::{Error, Result};
use crate::image::{Bound, Image, Selection};
use crate::normals::NormalField;
use crate::surface::DigitalSurface;
use rayon::prelude::*;

/// Smallest distance of a crossing from a voxel centre, in units of the surfel's segment.
pub(crate) const MIN_CROSSING: f64 = 0.01;

/// Where surfels sit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PositionMode {
    /// At the centroids of the faces (the paper's convention; exact lattice geometry).
    #[default]
    Centroid,
    /// At the iso-surface crossings of the grey levels (threshold selections of grey images).
    Interpolated,
}

crate::named!(
    PositionMode,
    "position mode",
    [
        (PositionMode::Centroid, "centroid", "face centroids"),
        (
            PositionMode::Interpolated,
            "interpolated",
            "iso-surface crossings of the grey levels (needs a threshold selection)"
        ),
    ]
);

/// The iso-level between an inside value `a` and an outside value `b` under `selection`.
fn iso_level(selection: &Selection, b: f64) -> Option<f64> {
    let Selection::Threshold { lo, hi } = selection else {
        return None;
    };
    let value = |bound: &Bound| match *bound {
        Bound::Unbounded => None,
        Bound::Closed(v) | Bound::Open(v) => Some(v),
    };
    match (value(lo), value(hi)) {
        (Some(l), None) => Some(l),
        (None, Some(h)) => Some(h),
        (Some(l), Some(h)) => Some(if b > h { h } else { l }),
        (None, None) => None,
    }
}

/// The crossing `τ` of every surfel of `surface` (extracted from `image` selected by
/// `selection`: same dimensions), `½` where there is none (see the module documentation).
/// `O(N)`, parallel.
pub fn iso_crossings(
    surface: &DigitalSurface,
    image: &Image,
    selection: &Selection,
) -> Result<Vec<f64>> {
    check_same_box(surface, image)?;
    let data = image.data();
    let index = |p: [i64; 3]| voxel_index(surface, image, p);
    Ok((0..surface.len())
        .into_par_iter()
        .map(|id| {
            let s = surface.surfel(id);
            let (Some(ip), Some(iq)) = (index(s.inner), index(s.outer())) else {
                return 0.5;
            };
            let (a, b) = (data.value(ip), data.value(iq));
            match iso_level(selection, b) {
                Some(theta) if a != b => {
                    let t = (a - theta) / (a - b);
                    if t.is_finite() {
                        t.clamp(MIN_CROSSING, 1.0 - MIN_CROSSING)
                    } else {
                        0.5
                    }
                }
                _ => 0.5,
            }
        })
        .collect())
}

/// Whether `surface` comes from a volume of `image`'s dimensions (its voxels index the image).
fn check_same_box(surface: &DigitalSurface, image: &Image) -> Result<()> {
    if surface.voxels().dims() != image.dims() {
        return Err(Error::InvalidArgument(format!(
            "the surface's volume has dimensions {:?}, the image {:?}",
            surface.voxels().dims(),
            image.dims()
        )));
    }
    Ok(())
}

/// The index of lattice voxel `p` in `image` (the surface's volume box), or `None` off the box.
fn voxel_index(surface: &DigitalSurface, image: &Image, p: [i64; 3]) -> Option<usize> {
    let [nx, ny, nz] = image.dims();
    let o = surface.voxels().origin();
    let l = [0, 1, 2].map(|a| p[a] - o[a]);
    let inside_box = (0..3).all(|a| l[a] >= 0 && (l[a] as usize) < [nx, ny, nz][a]);
    inside_box.then(|| l[0] as usize + nx * (l[1] as usize + ny * l[2] as usize))
}

/// Normals from the grey levels: at each surfel, the central-difference gradient of `image`
/// (one-sided at the box's faces, in length units along the grid axes) at its two voxels,
/// interpolated at the surfel's position (`τ`, ½ for centroids), oriented from the inside
/// value towards the outside one and placed in the world by the grid's direction. Where the
/// gradient vanishes or is not finite, the trivial normal is used. `O(N)`, parallel.
pub fn gradient_normals(surface: &DigitalSurface, image: &Image) -> Result<NormalField> {
    check_same_box(surface, image)?;
    let data = image.data();
    let spacing = surface.grid().spacing;
    let value = |p: [i64; 3]| voxel_index(surface, image, p).map(|i| data.value(i));
    let gradient = |p: [i64; 3]| -> [f64; 3] {
        [0, 1, 2].map(|a| {
            let (mut lo, mut hi) = (p, p);
            lo[a] -= 1;
            hi[a] += 1;
            match (value(lo), value(p), value(hi)) {
                (Some(l), _, Some(h)) => (h - l) / (2.0 * spacing[a]),
                (None, Some(c), Some(h)) => (h - c) / spacing[a],
                (Some(l), Some(c), None) => (c - l) / spacing[a],
                _ => 0.0,
            }
        })
    };
    let normals = (0..surface.len())
        .into_par_iter()
        .map(|id| {
            let s = surface.surfel(id);
            let (p, q) = (s.inner, s.outer());
            let t = surface.crossings().map_or(0.5, |c| c[id]);
            let (gp, gq) = (gradient(p), gradient(q));
            let g: [f64; 3] = [0, 1, 2].map(|a| (1.0 - t) * gp[a] + t * gq[a]);
            // Outward = towards the outside voxel's value: along +∇ when it is the larger.
            let a = value(p).unwrap_or(f64::NAN);
            let sign = match value(q) {
                Some(b) if b < a => -1.0,
                _ => 1.0,
            };
            let norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if norm.is_finite() && norm > 0.0 {
                let n = g.map(|v| sign * v / norm);
                surface.grid().vector_to_world(n)
            } else {
                surface.trivial_normal(id)
            }
        })
        .collect();
    NormalField::from_vectors(surface, normals)
}

/// `surface` with its surfels at the crossings of `image` under `selection` (unchanged for
/// [`PositionMode::Centroid`]).
pub fn place(
    surface: DigitalSurface,
    image: &Image,
    selection: &Selection,
    mode: PositionMode,
) -> Result<DigitalSurface> {
    match mode {
        PositionMode::Centroid => Ok(surface),
        PositionMode::Interpolated => {
            let crossings = iso_crossings(&surface, image, selection)?;
            surface.with_crossings(crossings)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::{Grid, ImageData};
    use crate::surface::Adjacency;

    /// A linear ramp along x: value `x − 2.3` at voxel `(x, y, z)`; inside `≤ 0`.
    #[test]
    fn a_linear_ramp_puts_every_crossing_on_its_plane() {
        let dims = [6, 3, 3];
        let values: Vec<f32> = (0..54).map(|i| (i % 6) as f32 - 2.3).collect();
        let image = Image::new(dims, ImageData::F32(values), Grid::default()).unwrap();
        let selection = Selection::Threshold {
            lo: Bound::Unbounded,
            hi: Bound::Closed(0.0),
        };
        let (volume, _) = image.to_volume(&selection).unwrap();
        let surface = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
        let placed = place(surface, &image, &selection, PositionMode::Interpolated).unwrap();
        let mut on_plane = 0;
        for id in 0..placed.len() {
            let s = placed.surfel(id);
            if s.axis == 0 && s.positive && s.outer()[0] < 6 {
                // Between x = 2 (value −0.3) and x = 3 (value 0.7): the plane x = 2.3.
                assert!((placed.position(id)[0] - 2.3).abs() < 1e-6, "{id}");
                on_plane += 1;
            } else if s.axis != 0 || s.outer()[0] < 0 {
                // Faces towards the box's outside have no grey value there: centroids.
                assert_eq!(placed.position(id), placed.centroid(id));
            }
        }
        assert_eq!(on_plane, 9);
        // The gradient of the ramp is +x: the normals of the +x faces are +x, outward.
        let normals = gradient_normals(&placed, &image).unwrap();
        for id in 0..placed.len() {
            let s = placed.surfel(id);
            if s.axis == 0 && s.positive {
                assert_eq!(normals.as_slice()[id], [1.0, 0.0, 0.0]);
            }
        }
        // Labels have no iso-level: centroids everywhere.
        let t = iso_crossings(&placed, &image, &Selection::Labels(vec![1])).unwrap();
        assert!(t.iter().all(|&v| v == 0.5));
    }
}
