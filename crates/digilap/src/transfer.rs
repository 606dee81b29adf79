//! Values on surfels carried to arbitrary points — a caller's mesh vertices first.
//!
//! **Interpolation.** The value at a query point `x` is the normalized Gaussian average of the
//! surfel values around it:
//!
//! ```text
//! f(x) = Σ_s μ_s g_s(x) f_s / Σ_s μ_s g_s(x),   g_s(x) = exp(−(|x − x_s|² − d₀²) / 2σ²),
//! ```
//!
//! over the surfels `s` (world positions `x_s`: centroids or sub-voxel positions, measures `μ_s`)
//! with `|x − x_s|² ≤ d₀² + 18σ²`, where `d₀` is the distance from `x` to its nearest surfel.
//! The shift by `d₀²` cancels in the ratio: near the surface (`d₀ ≲ h`) this is the plain
//! Gaussian of width `σ` truncated where it falls below `e⁻⁹ ≈ 1.2·10⁻⁴`; far from it (a stray
//! vertex of a broken mesh) the average is still defined, over the surfels nearest the point.
//! The weights `T` are smooth in `x`, positive and sum to one. Averaging smooths: on an
//! eigenfunction of eigenvalue `λ` it scales values by about `a = 1 − λσ²/2`. The transfer
//! removes that first-order bias by one Richardson step, `f(x) = 2·(T f)(x) − (T S f)(x)`, with
//! `S` the same average from surfels to surfels (`2a − a² = 1 − O(λ²σ⁴)`): constants are still
//! reproduced exactly, values may overshoot the surfel range by `O(σ²)` where the field bends.
//! Default width `σ = h/√2` (`h`: the largest grid spacing). Measured on the unit sphere
//! (25 eigenvectors, l ≤ 4, carried to an 81 920-face icosphere's vertices, M-orthonormality
//! under its lumped mass): the plain average reaches 2.3·10⁻² at h = 0.05, the corrected
//! transfer 4.5·10⁻³ at h = 0.05, 1.7·10⁻³ at h = 0.025 and 3.6·10⁻⁴ at h = 0.0125. Most of it is
//! the digital measures' own `O(h²)` area-density error (their total area is off by 3.0·10⁻³,
//! 0.9·10⁻³ and 2.8·10⁻⁴), not the transfer (`docs/design.md` §11).
//!
//! Built once per point set (`O((N + P)·k)` for `k` surfels within reach; a stray point far
//! from the surface costs at most one scan of the occupied cells), applied to any number of
//! per-surfel fields in `O((N + P)·k)`.

use crate::error::{Error, Result};
use crate::measures::SurfelMeasures;
use crate::numeric::vec3::{dot, sub};
use crate::surface::DigitalSurface;
use rayon::prelude::*;

/// Truncation: surfels with `|x − x_s|² − d₀² ≤ REACH·σ²` are kept (`e^{−REACH/2}`).
const REACH: f64 = 18.0;

/// Interpolation weights from the surfels of a surface to a set of query points.
#[derive(Clone, Debug)]
pub struct Transfer {
    surfels: usize,
    /// `T`: surfels to points.
    to_points: Weights,
    /// `S`: surfels to surfels, the same average.
    smoothing: Weights,
    width: f64,
}

/// Normalized Gaussian weights, one row per target point.
#[derive(Clone, Debug)]
struct Weights {
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    weights: Vec<f64>,
}

impl Weights {
    fn row(&self, p: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.row_ptr[p]..self.row_ptr[p + 1];
        self.cols[r.clone()]
            .iter()
            .zip(&self.weights[r])
            .map(|(&c, &w)| (c as usize, w))
    }

    fn len(&self) -> usize {
        self.row_ptr.len() - 1
    }

    fn apply(&self, values: &[f64]) -> Vec<f64> {
        (0..self.len())
            .into_par_iter()
            .map(|p| self.row(p).map(|(s, w)| w * values[s]).sum())
            .collect()
    }

    /// The normalized Gaussian rows of `points` (module documentation).
    fn new(
        buckets: &Buckets,
        positions: &[[f64; 3]],
        mass: &[f64],
        points: &[[f64; 3]],
        sigma: f64,
    ) -> Result<Weights> {
        let progress = crate::context::Counter::new(points.len().div_ceil(1024));
        let rows: Vec<Vec<(u32, f64)>> = points
            .par_chunks(1024)
            .flat_map_iter(|chunk| {
                let go = progress.add(1);
                chunk.iter().map(move |&p| {
                    if !go {
                        return Vec::new();
                    }
                    let (d0, _) = buckets.nearest(positions, p);
                    let limit = d0 + REACH * sigma * sigma;
                    let mut row = Vec::new();
                    let mut total = 0.0;
                    buckets.visit_within(p, limit, |i| {
                        let d = sub(positions[i as usize], p);
                        let d2 = dot(d, d);
                        if d2 <= limit {
                            let w = mass[i as usize] * (-(d2 - d0) / (2.0 * sigma * sigma)).exp();
                            total += w;
                            row.push((i, w));
                        }
                    });
                    if total > 0.0 {
                        for e in &mut row {
                            e.1 /= total;
                        }
                    } else {
                        // Zero measures everywhere in reach: the nearest surfel alone.
                        row.retain(|e| {
                            let d = sub(positions[e.0 as usize], p);
                            dot(d, d) <= d0
                        });
                        row.truncate(1);
                        if let Some(e) = row.first_mut() {
                            e.1 = 1.0;
                        }
                    }
                    row.sort_unstable_by_key(|e| e.0);
                    row
                })
            })
            .collect();
        crate::context::check()?;
        let mut row_ptr = Vec::with_capacity(points.len() + 1);
        row_ptr.push(0);
        let total: usize = rows.iter().map(Vec::len).sum();
        let mut cols = Vec::with_capacity(total);
        let mut weights = Vec::with_capacity(total);
        for row in rows {
            for (c, w) in row {
                cols.push(c);
                weights.push(w);
            }
            row_ptr.push(cols.len());
        }
        Ok(Weights {
            row_ptr,
            cols,
            weights,
        })
    }
}

/// The nearest of `sources` to each of `targets`: `(index, distance)` per target (length
/// units; the lowest index among equally near sources). Fails on empty `sources` or
/// non-finite points. `O((N + P)·k)` with a bucket grid of the sources' mean spacing; a target
/// far from every source costs at most one scan of the occupied cells. Parallel, cancellable.
pub fn nearest_points(sources: &[[f64; 3]], targets: &[[f64; 3]]) -> Result<Vec<(usize, f64)>> {
    if sources.is_empty() {
        return Err(Error::InvalidArgument("no source point".into()));
    }
    for (what, set) in [("source", sources), ("query", targets)] {
        if let Some(i) = set.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(Error::InvalidArgument(format!(
                "{what} point {i} {:?} is not finite",
                set[i]
            )));
        }
    }
    // A cell of about the sources' spacing: the bounding box's area over the count (a
    // surface-like point set), never zero.
    let (lo, hi) = sources.iter().fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
            )
        },
    );
    let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let area = 2.0 * (e[0] * e[1] + e[1] * e[2] + e[0] * e[2]);
    let mut cell = (area / sources.len() as f64).sqrt() * 2.0;
    if !(cell.is_finite() && cell > 0.0) {
        cell = e.iter().cloned().fold(0.0, f64::max).max(1.0);
    }
    let buckets = &Buckets::new(sources, cell);
    let progress = crate::context::Counter::new(targets.len().div_ceil(1024));
    let found: Vec<(usize, f64)> = targets
        .par_chunks(1024)
        .flat_map_iter(|chunk| {
            let go = progress.add(1);
            chunk.iter().map(move |&p| {
                if !go {
                    return (0, 0.0);
                }
                let (d2, i) = buckets.nearest(sources, p);
                (i as usize, d2.sqrt())
            })
        })
        .collect();
    crate::context::check()?;
    Ok(found)
}

/// A bucket grid of surfel positions (cubic cells of edge `cell`).
struct Buckets {
    cell: f64,
    keys: Vec<[i64; 3]>,
    starts: Vec<usize>,
    ids: Vec<u32>,
}

impl Buckets {
    fn new(positions: &[[f64; 3]], cell: f64) -> Buckets {
        let key = |p: &[f64; 3]| p.map(|v| (v / cell).floor() as i64);
        let mut order: Vec<u32> = (0..positions.len() as u32).collect();
        order.par_sort_unstable_by_key(|&i| key(&positions[i as usize]));
        let mut keys = Vec::new();
        let mut starts = Vec::new();
        for (k, &i) in order.iter().enumerate() {
            let c = key(&positions[i as usize]);
            if keys.last() != Some(&c) {
                keys.push(c);
                starts.push(k);
            }
        }
        starts.push(order.len());
        Buckets {
            cell,
            keys,
            starts,
            ids: order,
        }
    }

    /// The surfels of occupied cell number `b` (in `keys` order).
    fn bucket(&self, b: usize) -> &[u32] {
        &self.ids[self.starts[b]..self.starts[b + 1]]
    }

    fn cell_ids(&self, c: [i64; 3]) -> &[u32] {
        match self.keys.binary_search(&c) {
            Ok(b) => self.bucket(b),
            Err(_) => &[],
        }
    }

    fn key(&self, p: [f64; 3]) -> [i64; 3] {
        p.map(|v| (v / self.cell).floor() as i64)
    }

    /// Squared distance from `p` to the box of cell `c` (0 inside).
    fn box_distance2(&self, p: [f64; 3], c: [i64; 3]) -> f64 {
        (0..3)
            .map(|a| {
                let lo = c[a] as f64 * self.cell;
                let d = (lo - p[a]).max(p[a] - (lo + self.cell)).max(0.0);
                d * d
            })
            .sum()
    }

    /// Whether a cube of `rings` cells around a point has more cells than the grid has
    /// occupied ones: then scanning the occupied cells is cheaper, and bounded by `O(N)`
    /// whatever the point's distance (a stray vertex far from the surface).
    fn scan_is_cheaper(&self, rings: i64) -> bool {
        let side = 2 * rings.min(1 << 20) + 1;
        side.saturating_mul(side).saturating_mul(side) > self.keys.len() as i64
    }

    /// Calls `f` on every surfel of the cells within distance `√limit2` of `p` (a superset of
    /// the surfels within that distance). `O(min(r³, cells) + visited)` for `r = √limit2/cell`.
    fn visit_within(&self, p: [f64; 3], limit2: f64, mut f: impl FnMut(u32)) {
        let rings = (limit2.sqrt() / self.cell).ceil() as i64;
        if self.scan_is_cheaper(rings) {
            for (b, &c) in self.keys.iter().enumerate() {
                if self.box_distance2(p, c) <= limit2 {
                    self.bucket(b).iter().for_each(|&i| f(i));
                }
            }
            return;
        }
        let c = self.key(p);
        for dz in -rings..=rings {
            for dy in -rings..=rings {
                for dx in -rings..=rings {
                    for &i in self.cell_ids([c[0] + dx, c[1] + dy, c[2] + dz]) {
                        f(i);
                    }
                }
            }
        }
    }

    /// The squared distance from `p` to its nearest point and that point's index (the lowest
    /// among equally near ones): the cells are searched shell by shell until the next shell
    /// (at least `ring·cell` away) cannot hold a point as near; once a shell's cube would have
    /// more cells than are occupied, the occupied cells are scanned instead (skipping those
    /// whose box is farther than the best so far).
    fn nearest(&self, positions: &[[f64; 3]], p: [f64; 3]) -> (f64, u32) {
        let c = self.key(p);
        let mut best = (f64::INFINITY, u32::MAX);
        let consider = |i: u32, best: &mut (f64, u32)| {
            let d = sub(positions[i as usize], p);
            let d2 = dot(d, d);
            if d2 < best.0 || (d2 == best.0 && i < best.1) {
                *best = (d2, i);
            }
        };
        let mut ring = 0i64;
        while !self.scan_is_cheaper(ring) {
            for dz in -ring..=ring {
                for dy in -ring..=ring {
                    let on_face = dz.abs() == ring || dy.abs() == ring;
                    let step = if on_face { 1 } else { (2 * ring).max(1) };
                    let mut dx = -ring;
                    while dx <= ring {
                        for &i in self.cell_ids([c[0] + dx, c[1] + dy, c[2] + dz]) {
                            consider(i, &mut best);
                        }
                        dx += step;
                    }
                }
            }
            let next = ring as f64 * self.cell;
            // Strictly farther: a point of the next shell at exactly the best distance may
            // have a lower index.
            if best.0.is_finite() && next * next > best.0 {
                return best;
            }
            ring += 1;
        }
        for (b, &k) in self.keys.iter().enumerate() {
            if self.box_distance2(p, k) <= best.0 {
                for &i in self.bucket(b) {
                    consider(i, &mut best);
                }
            }
        }
        best
    }
}

impl Transfer {
    /// The weights carrying values from `surface`'s surfels (weighted by `measures`, or by
    /// their face areas without) to `points` (world coordinates), with Gaussian width `width`
    /// (length units; `None`: `h/√2`). Fails on non-finite points, a non-positive width or an
    /// empty surface. Parallel, cancellable.
    pub fn new(
        surface: &DigitalSurface,
        measures: Option<&SurfelMeasures>,
        points: &[[f64; 3]],
        width: Option<f64>,
    ) -> Result<Transfer> {
        if surface.is_empty() {
            return Err(Error::InvalidArgument("the surface has no surfel".into()));
        }
        if let Some(m) = measures.filter(|m| m.values().len() != surface.len()) {
            return Err(Error::InvalidArgument(format!(
                "{} measures for {} surfels",
                m.values().len(),
                surface.len()
            )));
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(Error::InvalidArgument(format!(
                "query point {i} {:?} is not finite",
                points[i]
            )));
        }
        let sigma = match width {
            Some(w) => crate::error::ensure_positive("transfer width", w)?,
            None => surface.grid().h_max() / std::f64::consts::SQRT_2,
        };
        let grid = surface.grid();
        let mass: Vec<f64> = match measures {
            Some(m) => m.values().to_vec(),
            None => (0..surface.len())
                .map(|i| grid.face_area(surface.surfel(i).axis))
                .collect(),
        };
        Transfer::between(&surface.positions(), &mass, points, sigma)
    }

    /// The weights carrying values from a caller's points (mesh vertices, equal weights) to
    /// `surface`'s surfels, with Gaussian width `width` (length units; `None`: `max(h/√2,
    /// √2·d)`, `d` the root mean square distance from a surfel to its nearest point, so that a
    /// mesh coarser than the voxels is averaged over several vertices rather than copied from
    /// the nearest). See [`between`](Self::between).
    pub fn to_surface(
        points: &[[f64; 3]],
        surface: &DigitalSurface,
        width: Option<f64>,
    ) -> Result<Transfer> {
        if surface.is_empty() {
            return Err(Error::InvalidArgument("the surface has no surfel".into()));
        }
        let targets = surface.positions();
        let sigma = match width {
            Some(w) => w,
            None => {
                let near = nearest_points(points, &targets)?;
                let mean2 = near.iter().map(|&(_, d)| d * d).sum::<f64>() / near.len() as f64;
                (surface.grid().h_max() / std::f64::consts::SQRT_2)
                    .max(std::f64::consts::SQRT_2 * mean2.sqrt())
            }
        };
        Transfer::between(points, &vec![1.0; points.len()], &targets, sigma)
    }

    /// The weights carrying values from arbitrary source points (a caller's mesh vertices,
    /// each of mass `mass[i]`, e.g. its vertex area or 1) to `targets` (e.g. a surface's
    /// surfel positions), with Gaussian width `sigma` (length units, > 0): the same
    /// bias-corrected normalized average as [`new`](Self::new), with the sources in the
    /// surfels' place. Fails on non-finite or empty input, or masses that are negative or not
    /// finite. `O((N + P)·k)`. Parallel, cancellable.
    pub fn between(
        sources: &[[f64; 3]],
        mass: &[f64],
        targets: &[[f64; 3]],
        sigma: f64,
    ) -> Result<Transfer> {
        let sigma = crate::error::ensure_positive("transfer width", sigma)?;
        if sources.is_empty() {
            return Err(Error::InvalidArgument("no source point".into()));
        }
        if mass.len() != sources.len() {
            return Err(Error::InvalidArgument(format!(
                "{} masses for {} source points",
                mass.len(),
                sources.len()
            )));
        }
        if let Some(i) = mass.iter().position(|m| !m.is_finite() || *m < 0.0) {
            return Err(Error::InvalidArgument(format!(
                "mass {i} = {} is negative or not finite",
                mass[i]
            )));
        }
        for (what, set) in [("source", sources), ("query", targets)] {
            if let Some(i) = set.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
                return Err(Error::InvalidArgument(format!(
                    "{what} point {i} {:?} is not finite",
                    set[i]
                )));
            }
        }
        let reach = (REACH * sigma * sigma).sqrt();
        let buckets = Buckets::new(sources, reach);
        let to_points = Weights::new(&buckets, sources, mass, targets, sigma)?;
        let smoothing = Weights::new(&buckets, sources, mass, sources, sigma)?;
        Ok(Transfer {
            surfels: sources.len(),
            to_points,
            smoothing,
            width: sigma,
        })
    }

    /// Number of query points.
    pub fn len(&self) -> usize {
        self.to_points.len()
    }

    /// Whether there is no query point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The Gaussian width σ (length units).
    pub fn width(&self) -> f64 {
        self.width
    }

    /// The Gaussian average's weights `T` at point `p`: `(surfel, weight)` pairs, positive and
    /// summing to 1 (before the bias correction of [`apply`](Self::apply)).
    pub fn weights_of(&self, p: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.to_points.row(p)
    }

    /// The values of a per-surfel field at the query points (`values.len()` = surfels):
    /// `2·T f − T S f` (module documentation). `O((N + P)·k)`.
    pub fn apply(&self, values: &[f64]) -> Result<Vec<f64>> {
        if values.len() != self.surfels {
            return Err(Error::InvalidArgument(format!(
                "{} values for {} surfels",
                values.len(),
                self.surfels
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "value {i} is {} (not finite)",
                values[i]
            )));
        }
        let smoothed = self.smoothing.apply(values);
        let twice_smoothed = self.to_points.apply(&smoothed);
        let mut out = self.to_points.apply(values);
        for (o, s) in out.iter_mut().zip(&twice_smoothed) {
            *o = 2.0 * *o - s;
        }
        Ok(out)
    }

    /// Several fields at once: `fields` holds `k` fields of `surfels` values each, one after
    /// the other (field-major, as eigenvectors come); returns `k` fields of points.
    pub fn apply_many(&self, fields: &[f64]) -> Result<Vec<f64>> {
        if self.surfels == 0 || !fields.len().is_multiple_of(self.surfels) {
            return Err(Error::InvalidArgument(format!(
                "{} values are not a whole number of fields of {} surfels",
                fields.len(),
                self.surfels
            )));
        }
        let mut out = Vec::with_capacity(fields.len() / self.surfels * self.len());
        for field in fields.chunks_exact(self.surfels) {
            out.extend(self.apply(field)?);
        }
        Ok(out)
    }

    /// Unit vectors (normals) at the query points: the Gaussian average `T`, normalised.
    pub fn apply_unit_vectors(&self, vectors: &[[f64; 3]]) -> Result<Vec<[f64; 3]>> {
        if vectors.len() != self.surfels {
            return Err(Error::InvalidArgument(format!(
                "{} vectors for {} surfels",
                vectors.len(),
                self.surfels
            )));
        }
        (0..self.len())
            .into_par_iter()
            .map(|p| {
                let mut v = [0.0; 3];
                for (s, w) in self.weights_of(p) {
                    for a in 0..3 {
                        v[a] += w * vectors[s][a];
                    }
                }
                let n = dot(v, v).sqrt();
                if n.is_finite() && n > 0.0 {
                    Ok(v.map(|c| c / n))
                } else {
                    Err(Error::InvalidArgument(format!(
                        "the vectors around point {p} cancel out"
                    )))
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests;
