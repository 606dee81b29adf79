//! The digital surface of a volume: every face between an inside and an outside voxel.
//!
//! **Order.** Surfels are numbered by their inside voxel in the volume's storage order (x
//! fastest, then y, then z) and, for one voxel, by outward direction `−x, +x, −y, +y, −z, +z`.
//! The order depends only on the volume, so ids are stable across runs and thread counts.
//!
//! **Geometry.** Surfel `s = (p, q)`, `q = p + n` with `n = ±e_k` the trivial (outward) normal,
//! has Khalimsky coordinates `p + q + 1` (even along `k`, odd elsewhere) and centroid
//! `h·(p + q)/2` (on the volume's [`Grid`]: `diag(s)·(p + q)/2` in the grid frame, placed in the
//! world by the grid's origin and direction). Its four edges (linels) are listed counter-clockwise around `n`, seen from
//! outside: with `(e_i, e_j, e_k)` right-handed, the sides `+e_i, +e_j, −e_i, −e_j` for `n = +e_k`
//! and `+e_i, −e_j, −e_i, +e_j` for `n = −e_k`. Corner `m` is the pointel shared by edges `m` and
//! `m + 1`.
//!
//! **Adjacency.** Across each edge on side `d`, with `a = p + d` and `b = p + d + n`, the
//! neighbour is one of `(p, a)` (turn around `p`), `(a, b)` (flat) or `(b, q)` (turn around `q`).
//! [`Adjacency::Interior`] (the default, DGtal's `SurfelAdjacency(true)`) tests them in that
//! order; [`Adjacency::Exterior`] in the reverse order. They differ only at linels where two
//! inside voxels touch along an edge only: interior adjacency keeps their surfaces apart, exterior
//! adjacency joins them. Both relations are symmetric, so every linel pairs its surfels.

use crate::context::Counter;
use crate::context::{try_filled, try_with_capacity};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::volume::{SparseVolume, Volume, Voxels, BRICK, BRICK_ROWS};
use rayon::prelude::*;
use std::sync::Arc;

mod cells;
mod keys;
#[cfg(test)]
mod tests;
pub use cells::*;
use keys::*;

/// How surfels are linked across linels where two inside voxels share only an edge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Adjacency {
    /// Interior-to-exterior (DGtal `SurfelAdjacency(true)`): turn around the inside voxel first.
    #[default]
    Interior,
    /// Exterior-to-interior: turn around the outside voxel first.
    Exterior,
}

crate::named!(
    Adjacency,
    "adjacency",
    [
        (
            Adjacency::Interior,
            "interior",
            "surfaces stay apart where inside voxels share only an edge (DGtal's interior adjacency)"
        ),
        (
            Adjacency::Exterior,
            "exterior",
            "surfaces join where inside voxels share only an edge"
        ),
    ]
);

/// The boundary of a volume's inside voxels, with indexed surfels and their adjacency.
///
/// Immutable after construction; shareable across threads. Memory: 8 bytes per surfel for the
/// surfel codes, 16 for the adjacency, 4 per row of the box for the index, and the voxels it
/// was extracted from (shared: a dense [`Volume`] or a [`SparseVolume`]).
#[derive(Clone, Debug)]
pub struct DigitalSurface {
    voxels: Voxels,
    adjacency: Adjacency,
    /// `(linear index of the inside voxel) << 3 | direction code`, strictly increasing.
    keys: Vec<u64>,
    /// `row_start[j + ny·k]` = first surfel whose inside voxel lies in row `(j, k)`.
    row_start: Vec<u32>,
    neighbors: Vec<[u32; 4]>,
    /// Sub-voxel positions: per surfel, the fraction `τ ∈ [0, 1]` of the way from the inside
    /// voxel's centre to the outside voxel's centre (`None`: `τ = ½`, the centroids).
    crossings: Option<Arc<Vec<f64>>>,
}

impl DigitalSurface {
    /// Extracts all surfels of `voxels` (a [`Volume`] or a [`SparseVolume`]; outside the box
    /// counts as outside) and their adjacency. The same voxels give the same surface, ids and
    /// adjacency whichever storage holds them. Cost: one pass over the voxels of a dense volume
    /// (parallel over z layers) or over the occupied bricks of a sparse one, plus
    /// `O(N log(N/rows))` for the adjacency; surfel ids must fit in `u32`.
    pub fn extract(voxels: impl Into<Voxels>, adjacency: Adjacency) -> Result<DigitalSurface> {
        let voxels = voxels.into();
        let keys = match &voxels {
            Voxels::Dense(v) => dense_keys(v)?,
            Voxels::Sparse(v) => sparse_keys(v)?,
        };
        let [nx, ny, nz] = voxels.dims();
        let rows = ny
            .checked_mul(nz)
            .ok_or_else(|| Error::TooLarge("rows of the surfel index".into()))?;
        let mut row_start = try_filled(rows + 1, 0u32, "the surfel index")?;
        for &key in &keys {
            let row = ((key >> 3) / nx as u64) as usize;
            row_start[row + 1] += 1;
        }
        for r in 0..rows {
            row_start[r + 1] += row_start[r];
        }

        let mut surface = DigitalSurface {
            voxels,
            adjacency,
            keys,
            row_start,
            neighbors: Vec::new(),
            crossings: None,
        };
        surface.neighbors = surface.compute_neighbors()?;
        Ok(surface)
    }
    fn compute_neighbors(&self) -> Result<Vec<[u32; 4]>> {
        crate::context::check()?;
        // The second half of the extraction's progress (the first: the voxel layers).
        let progress = crate::context::Counter::new(2 * self.keys.len());
        progress.add(self.keys.len());
        let found: Vec<Option<[u32; 4]>> = (0..self.keys.len())
            .into_par_iter()
            .map(|id| {
                if id % 1024 == 0 && !progress.add(1024) {
                    return None;
                }
                let s = self.surfel(id);
                let n = s.normal();
                let mut out = [0u32; 4];
                for (m, d) in s.edge_directions().into_iter().enumerate() {
                    let a = add(s.inner, d);
                    let b = add(a, n);
                    let (ain, bin) = (self.voxels.is_inside(a), self.voxels.is_inside(b));
                    let turn_inner = (s.inner, d);
                    let flat = (a, n);
                    let turn_outer = (b, d.map(|v| -v));
                    let (voxel, dir) = match self.adjacency {
                        Adjacency::Interior if !ain => turn_inner,
                        Adjacency::Interior if !bin => flat,
                        Adjacency::Interior => turn_outer,
                        Adjacency::Exterior if bin => turn_outer,
                        Adjacency::Exterior if ain => flat,
                        Adjacency::Exterior => turn_inner,
                    };
                    out[m] = self.find(voxel, dir)?;
                }
                Some(out)
            })
            .collect();
        crate::context::check()?;
        found
            .into_iter()
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| Error::InvalidArgument("inconsistent surfel adjacency".into()))
    }

    /// Number of surfels `N`.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether the volume has no inside voxel.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The voxels the surface was extracted from (dense or sparse).
    pub fn voxels(&self) -> &Voxels {
        &self.voxels
    }

    /// The dense volume the surface was extracted from (`None` for a [`SparseVolume`]).
    pub fn volume(&self) -> Option<&Arc<Volume>> {
        self.voxels.dense()
    }

    /// Grid step `h` (the largest spacing on an anisotropic grid).
    pub fn h(&self) -> f64 {
        self.voxels.h()
    }

    /// The volume's grid (spacing, origin, direction).
    pub fn grid(&self) -> &Grid {
        self.voxels.grid()
    }

    /// The adjacency used for [`neighbors`](Self::neighbors).
    pub fn adjacency(&self) -> Adjacency {
        self.adjacency
    }

    /// Surfel number `id` (`id < N`).
    pub fn surfel(&self, id: usize) -> Surfel {
        let key = self.keys[id];
        let code = (key & 7) as usize;
        let lin = (key >> 3) as usize;
        let [nx, ny, _] = self.voxels.dims();
        let o = self.voxels.origin();
        let local = [lin % nx, (lin / nx) % ny, lin / (nx * ny)];
        Surfel {
            inner: [0, 1, 2].map(|a| o[a] + local[a] as i64),
            axis: code / 2,
            positive: code % 2 == 1,
        }
    }

    /// The surface with sub-voxel positions: surfel `i` sits at `p + τ_i·(q − p)` (lattice units,
    /// then placed by the grid) instead of its centroid (`τ = ½`), e.g. the iso-surface crossings
    /// of a grey image ([`crate::subvoxel`]). Every `τ` must be finite in `[0, 1]`. Positions
    /// ([`position`](Self::position)) feed the dual mesh and the operators; the combinatorics do
    /// not change.
    pub fn with_crossings(mut self, crossings: Vec<f64>) -> Result<DigitalSurface> {
        if crossings.len() != self.len() {
            return Err(Error::InvalidArgument(format!(
                "{} crossings for {} surfels",
                crossings.len(),
                self.len()
            )));
        }
        if let Some((i, t)) = crossings
            .iter()
            .enumerate()
            .find(|(_, t)| !(0.0..=1.0).contains(*t))
        {
            return Err(Error::InvalidArgument(format!(
                "crossing {i} = {t} must be in [0, 1]"
            )));
        }
        self.crossings = Some(Arc::new(crossings));
        Ok(self)
    }

    /// The sub-voxel crossings `τ`, when the surface has them.
    pub fn crossings(&self) -> Option<&[f64]> {
        self.crossings.as_deref().map(|v| v.as_slice())
    }

    /// Position of surfel `id` in the grid frame: its centroid, or its sub-voxel crossing
    /// ([`with_crossings`](Self::with_crossings)).
    pub fn frame_position(&self, id: usize) -> [f64; 3] {
        match &self.crossings {
            None => self.frame_centroid(id),
            Some(t) => {
                let sf = self.surfel(id);
                let n = sf.normal();
                let sp = self.grid().spacing;
                [0, 1, 2].map(|a| sp[a] * (sf.inner[a] as f64 + t[id] * n[a] as f64))
            }
        }
    }

    /// Position of surfel `id` in the world (see [`frame_position`](Self::frame_position)).
    pub fn position(&self, id: usize) -> [f64; 3] {
        self.grid().frame_to_world(self.frame_position(id))
    }

    /// All world positions, in surfel order.
    pub fn positions(&self) -> Vec<[f64; 3]> {
        self.per_surfel(|i| self.position(i))
    }

    /// All grid-frame positions, in surfel order.
    pub fn frame_positions(&self) -> Vec<[f64; 3]> {
        self.per_surfel(|i| self.frame_position(i))
    }

    /// Centroid of surfel `id` in the grid frame: `diag(s)·(p + q)/2` (length units; `h·(p + q)/2`
    /// on an isotropic grid). Operators are computed in this frame.
    pub fn frame_centroid(&self, id: usize) -> [f64; 3] {
        self.frame_cell_position(self.surfel(id).khalimsky())
    }

    /// Position in the grid frame of the cell with Khalimsky coordinates `k` (a voxel's centre,
    /// a surfel's centroid, a linel's midpoint, a pointel): `diag(s)·(k − 1)/2`.
    pub fn frame_cell_position(&self, k: [i64; 3]) -> [f64; 3] {
        let s = self.grid().spacing;
        [0, 1, 2].map(|a| 0.5 * s[a] * (k[a] - 1) as f64)
    }

    /// World position of the cell with Khalimsky coordinates `k` (length units), e.g. a
    /// pointel's.
    pub fn cell_position(&self, k: [i64; 3]) -> [f64; 3] {
        self.grid().frame_to_world(self.frame_cell_position(k))
    }

    /// Centroid of surfel `id` in the world (length units): the grid frame's centroid placed by
    /// the grid's origin and direction (the same numbers on a canonical grid).
    pub fn centroid(&self, id: usize) -> [f64; 3] {
        self.grid().frame_to_world(self.frame_centroid(id))
    }

    /// All world centroids, in surfel order.
    pub fn centroids(&self) -> Vec<[f64; 3]> {
        self.per_surfel(|i| self.centroid(i))
    }

    /// All grid-frame centroids, in surfel order.
    pub fn frame_centroids(&self) -> Vec<[f64; 3]> {
        self.per_surfel(|i| self.frame_centroid(i))
    }

    /// Trivial outward normal of surfel `id` in the world: `D·(q − p)` (a unit vector, an axis
    /// vector on an axis-aligned grid).
    pub fn trivial_normal(&self, id: usize) -> [f64; 3] {
        self.grid().vector_to_world(self.frame_trivial_normal(id))
    }

    /// Trivial outward normal `q − p` of surfel `id` in the grid frame (a unit axis vector).
    pub fn frame_trivial_normal(&self, id: usize) -> [f64; 3] {
        self.surfel(id).normal().map(|v| v as f64)
    }

    /// `f(i)` for every surfel `i`, in surfel order (parallel).
    fn per_surfel(&self, f: impl Fn(usize) -> [f64; 3] + Sync + Send) -> Vec<[f64; 3]> {
        (0..self.len()).into_par_iter().map(f).collect()
    }

    /// The object's length scale `ℓ` (length units), from which the scale-aware defaults are
    /// derived ([`KernelTime::Auto`](crate::operators::KernelTime::Auto), the II radius): the
    /// radius of the sphere with the surface's area, `ℓ = sqrt(A / 4π)`, with the area estimated
    /// from the surfel faces as `A = Σ a(s) / 1.5` — faces overcount a smooth surface's area by
    /// `|n|₁`, whose mean over directions is 1.5. It needs no normals (no circular dependency on
    /// the II radius), is exactly proportional to the spacing (the same voxels read with another
    /// `h` give `ℓ` scaled by the same factor), and is 0.997 for the unit sphere at h = 0.05
    /// (0.99–1.0 for h ≤ 0.2). For shapes far from a sphere's mix of directions it is within
    /// `sqrt(1.5)` of `sqrt(A/4π)` (an axis-aligned box's faces count exactly). `O(N)`.
    pub fn length_scale(&self) -> f64 {
        let grid = self.grid();
        let face: [f64; 3] = [0, 1, 2].map(|a| grid.face_area(a));
        let mut counts = [0usize; 3];
        for i in 0..self.len() {
            counts[self.surfel(i).axis] += 1;
        }
        let faces: f64 = (0..3).map(|a| counts[a] as f64 * face[a]).sum();
        (faces / (1.5 * 4.0 * std::f64::consts::PI)).sqrt()
    }

    /// All world trivial normals, in surfel order.
    pub fn trivial_normals(&self) -> Vec<[f64; 3]> {
        (0..self.len()).map(|i| self.trivial_normal(i)).collect()
    }

    /// The four neighbours of surfel `id` across its edges, in the counter-clockwise edge order
    /// of [`Surfel::edge_directions`].
    pub fn neighbors(&self, id: usize) -> [u32; 4] {
        self.neighbors[id]
    }

    /// The neighbour table of all surfels.
    pub fn neighbor_table(&self) -> &[[u32; 4]] {
        &self.neighbors
    }

    /// The id of the surfel with inside voxel `inner` and outward normal `normal` (a unit axis
    /// vector), if it is a surfel of this surface. `O(log)` in the surfels of one voxel row.
    pub fn find(&self, inner: [i64; 3], normal: [i64; 3]) -> Option<u32> {
        let axis = normal.iter().position(|&v| v != 0)?;
        if normal.iter().filter(|&&v| v != 0).count() != 1 || normal[axis].abs() != 1 {
            return None;
        }
        let code = (axis as u64) * 2 + u64::from(normal[axis] > 0);
        let [nx, ny, nz] = self.voxels.dims();
        let o = self.voxels.origin();
        let l = [0, 1, 2].map(|a| inner[a] - o[a]);
        if l[0] < 0 || l[1] < 0 || l[2] < 0 {
            return None;
        }
        let l = l.map(|v| v as usize);
        if l[0] >= nx || l[1] >= ny || l[2] >= nz {
            return None;
        }
        let row = l[1] + ny * l[2];
        let key = ((l[0] + nx * row) as u64) << 3 | code;
        let (lo, hi) = (
            self.row_start[row] as usize,
            self.row_start[row + 1] as usize,
        );
        self.keys[lo..hi]
            .binary_search(&key)
            .ok()
            .map(|i| (lo + i) as u32)
    }

    /// The id of the surfel with Khalimsky coordinates `k` (exactly one coordinate even), if any.
    pub fn find_khalimsky(&self, k: [i64; 3]) -> Option<u32> {
        let even: Vec<usize> = (0..3).filter(|&a| k[a].rem_euclid(2) == 0).collect();
        let [axis] = even[..] else { return None };
        // p + q + 1 = k along the axis: the two voxels are k/2 − 1 and k/2.
        let base = [0, 1, 2].map(|a| {
            if a == axis {
                k[a] / 2 - 1
            } else {
                (k[a] - 1) / 2
            }
        });
        let mut e = [0; 3];
        e[axis] = 1;
        let upper = add(base, e);
        match (self.voxels.is_inside(base), self.voxels.is_inside(upper)) {
            (true, false) => self.find(base, e),
            (false, true) => self.find(upper, e.map(|v| -v)),
            _ => None,
        }
    }

    /// Number of surfels sharing edge `m` of surfel `s`: 2, or 4 where two inside voxels touch
    /// along that edge only.
    fn linel_multiplicity(&self, s: &Surfel, m: usize) -> u32 {
        let d = s.edge_directions()[m];
        let a = add(s.inner, d);
        let b = add(a, s.normal());
        if !self.voxels.is_inside(a) && self.voxels.is_inside(b) {
            4
        } else {
            2
        }
    }

    /// Number of surfels incident to the pointel with Khalimsky coordinates `kp` (all even): the
    /// boundary faces among the 12 inner faces of its 2×2×2 voxel block.
    pub fn pointel_multiplicity(&self, kp: [i64; 3]) -> u32 {
        let base = kp.map(|c| c / 2 - 1);
        let mut config = 0usize;
        for bit in 0..8 {
            let v = [
                base[0] + (bit & 1),
                base[1] + ((bit >> 1) & 1),
                base[2] + ((bit >> 2) & 1),
            ];
            if self.voxels.is_inside(v) {
                config |= 1 << bit;
            }
        }
        u32::from(POINTEL_FACES[config])
    }

    /// Counts of surfels, distinct linels and distinct pointels (parallel, `O(N)`).
    pub fn cell_counts(&self) -> CellCounts {
        let (l2, l4, pointel_hist) = (0..self.len())
            .into_par_iter()
            .fold(
                || (0u64, 0u64, [0u64; 13]),
                |(mut l2, mut l4, mut hist), id| {
                    let s = self.surfel(id);
                    for m in 0..4 {
                        match self.linel_multiplicity(&s, m) {
                            4 => l4 += 1,
                            _ => l2 += 1,
                        }
                        hist[self.pointel_multiplicity(s.corner(m)) as usize] += 1;
                    }
                    (l2, l4, hist)
                },
            )
            .reduce(
                || (0, 0, [0; 13]),
                |a, b| {
                    let mut h = a.2;
                    for i in 0..13 {
                        h[i] += b.2[i];
                    }
                    (a.0 + b.0, a.1 + b.1, h)
                },
            );
        // Each linel of multiplicity k is seen k times, each pointel of multiplicity k k times.
        let pointels: u64 = (1..13).map(|k| pointel_hist[k] / k as u64).sum();
        CellCounts {
            surfels: self.len(),
            linels: (l2 / 2 + l4 / 4) as usize,
            pointels: pointels as usize,
        }
    }

    /// Euler characteristic `pointels − linels + surfels` of the surface's cubical complex.
    pub fn euler_characteristic(&self) -> i64 {
        self.cell_counts().euler_characteristic()
    }

    /// Connected components under the surface's adjacency: their number, and a label per surfel
    /// (labels numbered in order of their first surfel). `O(N α(N))`.
    pub fn components(&self) -> (usize, Vec<u32>) {
        let n = self.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn root(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let p = parent[x as usize];
                parent[x as usize] = parent[p as usize];
                x = p;
            }
            x
        }
        for (id, nb) in self.neighbors.iter().enumerate() {
            for &o in nb {
                let (a, b) = (root(&mut parent, id as u32), root(&mut parent, o));
                if a != b {
                    // Attach the larger root under the smaller: roots stay first surfels.
                    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                    parent[hi as usize] = lo;
                }
            }
        }
        let mut labels = vec![u32::MAX; n];
        let mut count = 0u32;
        for id in 0..n {
            let r = root(&mut parent, id as u32) as usize;
            if labels[r] == u32::MAX {
                labels[r] = count;
                count += 1;
            }
            labels[id] = labels[r];
        }
        (count as usize, labels)
    }
}

/// Boundary faces among the 12 inner faces of a 2×2×2 block, per inside/outside configuration
/// (bit `x + 2y + 4z` set = voxel inside).
const POINTEL_FACES: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut c = 0;
    while c < 256 {
        let mut count = 0u8;
        let mut v = 0;
        while v < 8 {
            let mut axis = 0;
            while axis < 3 {
                let bit = 1 << axis;
                if v & bit == 0 && ((c >> v) & 1) != ((c >> (v | bit)) & 1) {
                    count += 1;
                }
                axis += 1;
            }
            v += 1;
        }
        t[c] = count;
        c += 1;
    }
    t
};
