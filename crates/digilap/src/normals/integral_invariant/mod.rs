//! The integral-invariant (II) covariance normal estimator (Coeurjolly, Lachaud, Levallois).
//!
//! For a surfel, take the voxels of the shape (the volume's inside voxels) whose centres lie in
//! the Euclidean ball `B(c, r)`; their covariance matrix has its smallest eigenvalue along the
//! normal, whose eigenvector — oriented like the trivial normal where the two are within 60°,
//! else away from the balls' inside mass — is the estimate. The radius is
//! `r = k·h^α`: the theory's α is 1/3; DGtal's `Shortcuts` use k = 3 and α = 0.33, which
//! [`IntegralInvariant::dgtal`] reproduces. Voxel `p` belongs to the ball when `|h·p − c| ≤ r`,
//! evaluated exactly on doubled integer coordinates.
//!
//! **Anisotropic grids.** The ball is Euclidean in the grid frame: voxel `p` belongs to it when
//! `|diag(s)·(p − c)| ≤ r`, an ellipsoid of semi-axes `r/s_a` in index space, tested by one
//! predicate (monotone along each row) that the fast and the naive paths share, so they still
//! agree exactly. The covariance is taken in length units (`diag(s)·C·diag(s)` up to a common
//! factor); the normal is computed in the grid frame and placed in the world by the grid's
//! direction.
//!
//! The error on digitized spheres depends erratically on `r/h` (the ball's and the shape's
//! lattice samplings alias): at h = 0.025, k between 2.9 and 3.1 gives mean errors from 0.012° to
//! 0.032°. Compare estimators at identical radii.
//!
//! **Ball centre** ([`BallCentering`]): DGtal averages the covariance matrices of the balls
//! centred on the surfel's inner and outer voxels ([`BallCentering::InnerOuter`]);
//! [`BallCentering::Centroid`] uses one ball centred on the surfel centroid.
//!
//! **Cost.** The volume's x-rows are stored as runs of inside voxels; a ball is `O((r/h)²)` x-rows,
//! and the moments `Σ(1, x, x²)` of a run clipped to a row are closed-form, so one ball costs
//! `O((r/h)²·runs per row)` instead of the `O((r/h)³)` of the naive sum
//! ([`IntegralInvariant::moments_naive`], kept as the reference). All moments are exact integers
//! (`i64`), so both paths give bit-identical covariance matrices. Surfels are processed in
//! parallel; the run table takes a few bytes per row.

use crate::context::try_with_capacity;
use crate::error::{ensure_positive, Error, Result};
use crate::grid::Grid;
use crate::surface::DigitalSurface;
use crate::volume::{SparseVolume, Volume, Voxels, BRICK};
use nalgebra::{Matrix3, SymmetricEigen};
use rayon::prelude::*;

mod fft;

/// Seconds per ball row of the exact path on 2 cores (measured: AMD EPYC, AVX2).
pub(crate) const EXACT_ROW_SECONDS: f64 = 3.6e-9;
/// Seconds per `N·log₂N` unit of the FFT path on 2 cores (same machine).
pub(crate) const FFT_UNIT_SECONDS: f64 = 2.6e-10;
/// The largest FFT working set [`IiMethod::Auto`] chooses (8 GiB): beyond it the exact path,
/// which needs a few bytes per volume row, is taken whatever the estimated times, so that an
/// automatic choice never leans on memory the machine may not have.
const FFT_AUTO_MAX_BYTES: u64 = 8 << 30;
/// Balls checked against the exact row sums after an FFT evaluation.
const FFT_SPOT_CHECKS: usize = 32;

/// Where the II ball of a surfel is centred.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BallCentering {
    /// Two balls, centred on the inner and on the outer voxel, moments added (DGtal's choice).
    #[default]
    InnerOuter,
    /// One ball centred on the surfel centroid.
    Centroid,
}

crate::named!(
    BallCentering,
    "ball centring",
    [
        (
            BallCentering::InnerOuter,
            "inner-outer",
            "average of the balls at the inner and outer voxels (DGtal)"
        ),
        (
            BallCentering::Centroid,
            "centroid",
            "one ball at the surfel centroid"
        ),
    ]
);

/// How the balls' moments are computed. Both paths give the same integers, bit for bit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IiMethod {
    /// The cheaper of the two by the measured cost model ([`IntegralInvariant::planned_method`]),
    /// falling back to the exact path when the FFT's memory is refused by the context's budget.
    #[default]
    Auto,
    /// Row sums over the volume's runs: `O((r/h)²)` per distinct ball centre.
    Exact,
    /// Correlations by FFT over the volume's box padded by the ball's reach, rounded to the
    /// exact integers: `O(V log V)` for all balls, whatever their number. Dense volumes only
    /// (a [`crate::SparseVolume`] is an error; `Auto` takes the exact path on one).
    Fft,
}

crate::named!(
    IiMethod,
    "II method",
    [
        (
            IiMethod::Auto,
            "auto",
            "the cheaper of the two by the measured cost model"
        ),
        (
            IiMethod::Exact,
            "exact",
            "row sums over the volume's runs, O((r/h)²) per ball"
        ),
        (
            IiMethod::Fft,
            "fft",
            "correlations by FFT over the padded box, rounded to the exact integers"
        ),
    ]
);

/// How [`IntegralInvariant::moments`] computes a surface's moments, and why
/// ([`IntegralInvariant::plan`]). The estimates are calibrated on 2 cores (AMD EPYC, AVX2):
/// the exact path at `EXACT_ROW_SECONDS` per ball row, the FFT path at
/// `FFT_UNIT_SECONDS` per `N·log₂N` unit of its grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IiPlan {
    /// The method used: the one asked for, or for [`IiMethod::Auto`] the faster estimate
    /// (the exact path when the FFT would need more than 8 GiB).
    pub method: IiMethod,
    /// Distinct ball centres (inner and outer voxels, or centroids, shared between surfels).
    pub balls: usize,
    /// Estimated seconds of the exact path (distinct balls × rows per ball).
    pub exact_seconds: f64,
    /// Estimated seconds of the FFT path.
    pub fft_seconds: f64,
    /// The FFT path's periodic grid (points per axis).
    pub fft_grid: [usize; 3],
    /// The FFT path's working memory, bytes.
    pub fft_bytes: u64,
}

/// Parameters of the II estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegralInvariant {
    /// Ball radius `r`, Euclidean units (same as `h`).
    pub radius: f64,
    /// Ball centre.
    pub centering: BallCentering,
    /// How the moments are computed (same result either way).
    pub method: IiMethod,
}

/// Zeroth, first and second moments of a voxel set relative to an integer origin (voxel units).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Moments {
    /// Number of voxels.
    pub count: i64,
    /// `Σ d` with `d` the voxel offset from the origin.
    pub first: [i64; 3],
    /// `Σ d dᵀ`.
    pub second: [[i64; 3]; 3],
}

impl Moments {
    /// The same moments relative to `origin − shift` (offsets grow by `shift`).
    fn shifted(&self, shift: [i64; 3]) -> Moments {
        let mut m = *self;
        for i in 0..3 {
            m.first[i] += self.count * shift[i];
            for j in 0..3 {
                m.second[i][j] += self.first[i] * shift[j]
                    + shift[i] * self.first[j]
                    + self.count * shift[i] * shift[j];
            }
        }
        m
    }

    /// Covariance matrix `Σ d dᵀ / n − mean meanᵀ` (voxel units²).
    pub fn covariance(&self) -> [[f64; 3]; 3] {
        let n = self.count as f64;
        let mean = self.first.map(|v| v as f64 / n);
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = self.second[i][j] as f64 / n - mean[i] * mean[j];
            }
        }
        c
    }
}

/// Eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix, unit length.
pub fn smallest_eigenvector(c: [[f64; 3]; 3]) -> [f64; 3] {
    let m = Matrix3::from_fn(|i, j| c[i][j]);
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imin();
    let v = eig.eigenvectors.column(k);
    [v[0], v[1], v[2]]
}

/// Which voxels a ball holds, tested on doubled coordinates `e = 2v − C` (`C` the doubled
/// centre).
#[derive(Clone, Copy, Debug)]
enum BallShape {
    /// `|e|² ≤ 4R²`, `R` in voxels (isotropic grids): integer norms.
    Isotropic { four_r2: f64, reach: i64 },
    /// `Σ_a (s_a·e_a)² ≤ 4r²`, `r` in length units (per-axis spacing `s`).
    Anisotropic {
        spacing: [f64; 3],
        four_r2: f64,
        reach: [i64; 3],
    },
}

impl BallShape {
    /// Half-extent of the ball's bounding box per axis, in voxels (one voxel of slack).
    fn reach(&self) -> [i64; 3] {
        match *self {
            BallShape::Isotropic { reach, .. } => [reach; 3],
            BallShape::Anisotropic { reach, .. } => reach,
        }
    }

    #[inline]
    fn contains(&self, e: [i64; 3]) -> bool {
        match *self {
            BallShape::Isotropic { four_r2, .. } => {
                ((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) as f64) <= four_r2
            }
            BallShape::Anisotropic {
                spacing: s,
                four_r2,
                ..
            } => {
                let q = |a: usize| (s[a] * e[a] as f64) * (s[a] * e[a] as f64);
                q(0) + q(1) + q(2) <= four_r2
            }
        }
    }

    /// The largest `t ≥ 0` with `contains([t, ey, ez])` (`None` when not even `t = 0`): the row's
    /// doubled half-width. `contains` is monotone in `|e_x|`, so the row is `|e_x| ≤ t` exactly.
    fn half_width(&self, ey: i64, ez: i64) -> Option<i64> {
        match *self {
            BallShape::Isotropic { four_r2, .. } => {
                let rest = four_r2 - (ey * ey + ez * ez) as f64;
                if rest < 0.0 {
                    return None;
                }
                // Largest t with t² ≤ rest, exactly.
                let mut t = rest.sqrt() as i64;
                while ((t + 1) * (t + 1)) as f64 <= rest {
                    t += 1;
                }
                while t > 0 && (t * t) as f64 > rest {
                    t -= 1;
                }
                Some(t)
            }
            BallShape::Anisotropic {
                spacing: s,
                four_r2,
                ..
            } => {
                if !self.contains([0, ey, ez]) {
                    return None;
                }
                let rest = four_r2 - (s[1] * ey as f64).powi(2) - (s[2] * ez as f64).powi(2);
                let mut t = (rest.max(0.0).sqrt() / s[0]) as i64;
                while self.contains([t + 1, ey, ez]) {
                    t += 1;
                }
                while t > 0 && !self.contains([t, ey, ez]) {
                    t -= 1;
                }
                Some(t)
            }
        }
    }
}

/// The rows along x of a ball for one parity of its doubled centre, grouped by plane: offsets
/// `(dy, x_lo, x_hi)` from `floor(centre)`, voxel `x` in `[x_lo, x_hi]`.
#[derive(Clone, Debug)]
struct BallRows {
    /// `(dz, first row, end row)` per plane.
    planes: Vec<(i32, usize, usize)>,
    rows: Vec<[i32; 3]>,
}

impl BallRows {
    /// Rows of the voxels `v` with `shape.contains(2v − C)`, `C = 2·floor(C/2) + parity`.
    fn new(shape: &BallShape, parity: [i64; 3]) -> BallRows {
        let reach = shape.reach();
        let mut rows = Vec::new();
        let mut planes = Vec::new();
        for dz in -reach[2]..=reach[2] {
            let ez = 2 * dz - parity[2];
            let first = rows.len();
            for dy in -reach[1]..=reach[1] {
                let ey = 2 * dy - parity[1];
                let Some(t) = shape.half_width(ey, ez) else {
                    continue;
                };
                // 2x − px ∈ [−t, t].
                let lo = (parity[0] - t + 1).div_euclid(2);
                let hi = (parity[0] + t).div_euclid(2);
                if lo <= hi {
                    rows.push([dy as i32, lo as i32, hi as i32]);
                }
            }
            if rows.len() > first {
                planes.push((dz as i32, first, rows.len()));
            }
        }
        BallRows { planes, rows }
    }

    #[cfg(test)]
    fn voxel_count(&self) -> i64 {
        self.rows.iter().map(|t| i64::from(t[2] - t[1] + 1)).sum()
    }
}

/// `Σ_{x=a}^{b} x` and `Σ_{x=a}^{b} x²` for integers `a ≤ b + 1` (polynomial identities, exact).
#[inline]
fn power_sums(a: i64, b: i64) -> (i64, i64) {
    let h1 = |n: i64| n * (n + 1) / 2;
    let h2 = |n: i64| n * (n + 1) * (2 * n + 1) / 6;
    (h1(b) - h1(a - 1), h2(b) - h2(a - 1))
}

/// The inside voxels of each x-row of the volume as runs `[start, end)` (local x). Smooth shapes
/// have one or two runs per row, so this takes a few bytes per row and stays in cache.
struct RowRuns {
    dims: [usize; 3],
    row_start: Vec<u32>,
    runs: Vec<[u32; 2]>,
}

impl RowRuns {
    fn new(voxels: &Voxels) -> Result<RowRuns> {
        match voxels {
            Voxels::Dense(v) => RowRuns::dense(v),
            Voxels::Sparse(v) => RowRuns::sparse(v),
        }
    }

    /// The runs of a sparse volume: per row, its occupied bricks' bits, runs joined across
    /// bricks. Empty brick rows are skipped as a whole.
    fn sparse(volume: &SparseVolume) -> Result<RowRuns> {
        let [nx, ny, nz] = volume.dims();
        let bricks = volume.brick_dims();
        let layers: Vec<(Vec<u32>, Vec<[u32; 2]>)> = (0..nz)
            .into_par_iter()
            .map(|z| {
                let mut counts = vec![0u32; ny];
                let mut runs = Vec::new();
                for by in 0..bricks[1] {
                    if volume.brick_row_is_empty(by, z / BRICK) {
                        continue;
                    }
                    for y in by * BRICK..((by + 1) * BRICK).min(ny) {
                        let before = runs.len();
                        // The run being extended: its start, while its last voxel is inside.
                        let mut open: Option<u32> = None;
                        for bx in 0..bricks[0] {
                            let bits = volume.row_bits(bx, y as i64, z as i64);
                            let x0 = (bx * BRICK) as u32;
                            if bits == 0 {
                                if let Some(start) = open.take() {
                                    runs.push([start, x0]);
                                }
                                continue;
                            }
                            let mut i = 0u32;
                            while i < BRICK as u32 {
                                let rest = u32::from(bits) >> i;
                                if rest & 1 == 0 {
                                    if let Some(start) = open.take() {
                                        runs.push([start, x0 + i]);
                                    }
                                    if rest == 0 {
                                        break;
                                    }
                                    i += rest.trailing_zeros();
                                } else {
                                    open.get_or_insert(x0 + i);
                                    i += (!rest).trailing_zeros();
                                }
                            }
                        }
                        if let Some(start) = open {
                            runs.push([start, nx as u32]);
                        }
                        counts[y] = (runs.len() - before) as u32;
                    }
                }
                (counts, runs)
            })
            .collect();
        RowRuns::assemble([nx, ny, nz], layers)
    }

    fn dense(volume: &Volume) -> Result<RowRuns> {
        let [nx, ny, nz] = volume.dims();
        let voxels = volume.data();
        let layers: Vec<(Vec<u32>, Vec<[u32; 2]>)> = (0..nz)
            .into_par_iter()
            .map(|z| {
                let mut counts = Vec::with_capacity(ny);
                let mut runs = Vec::new();
                for y in 0..ny {
                    let row = &voxels[nx * (y + ny * z)..nx * (y + ny * z) + nx];
                    let before = runs.len();
                    let mut x = 0;
                    while x < nx {
                        if row[x] == 0 {
                            x += 1;
                            continue;
                        }
                        let start = x;
                        while x < nx && row[x] != 0 {
                            x += 1;
                        }
                        runs.push([start as u32, x as u32]);
                    }
                    counts.push((runs.len() - before) as u32);
                }
                (counts, runs)
            })
            .collect();
        RowRuns::assemble([nx, ny, nz], layers)
    }

    /// The index of the runs of every z layer (row counts and runs, in y order).
    fn assemble(
        [nx, ny, nz]: [usize; 3],
        layers: Vec<(Vec<u32>, Vec<[u32; 2]>)>,
    ) -> Result<RowRuns> {
        let total: usize = layers.iter().map(|l| l.1.len()).sum();
        if total >= u32::MAX as usize {
            return Err(Error::TooLarge(format!("{total} voxel runs")));
        }
        let mut row_start = try_with_capacity(ny * nz + 1, "the II row index")?;
        let mut runs = try_with_capacity(total, "the II voxel runs")?;
        row_start.push(0u32);
        for (counts, r) in layers {
            for c in counts {
                let last = *row_start.last().unwrap_or(&0);
                row_start.push(last + c);
            }
            runs.extend_from_slice(&r);
        }
        Ok(RowRuns {
            dims: [nx, ny, nz],
            row_start,
            runs,
        })
    }

    /// Moments of the inside voxels of a ball with rows `rows` around local origin `o`.
    fn ball(&self, ball: &BallRows, o: [i64; 3]) -> Moments {
        let [_, ny, nz] = self.dims.map(|d| d as i64);
        let (mut sx, mut sxx, mut sy, mut syy, mut sz, mut szz) = (0i64, 0, 0, 0, 0, 0);
        let (mut sxy, mut sxz, mut syz, mut n) = (0i64, 0, 0, 0);
        for &(dz, first, end) in &ball.planes {
            let z = o[2] + i64::from(dz);
            if z < 0 || z >= nz {
                continue;
            }
            // Per-plane partial sums; the dz factors are applied once per plane.
            let (mut pc, mut p1, mut p2, mut py, mut pyy, mut pxy) = (0i64, 0, 0, 0, 0, 0);
            for &[dy, lo, hi] in &ball.rows[first..end] {
                let y = o[1] + i64::from(dy);
                if y < 0 || y >= ny {
                    continue;
                }
                let r = (y + ny * z) as usize;
                let runs = &self.runs[self.row_start[r] as usize..self.row_start[r + 1] as usize];
                let (a, b) = (o[0] + i64::from(lo), o[0] + i64::from(hi));
                let (mut c, mut s1, mut s2) = (0i64, 0i64, 0i64);
                for run in runs {
                    let s = a.max(i64::from(run[0]));
                    let e = b.min(i64::from(run[1]) - 1);
                    if s <= e {
                        // Offsets from the origin keep the sums small.
                        let (q1, q2) = power_sums(s - o[0], e - o[0]);
                        c += e - s + 1;
                        s1 += q1;
                        s2 += q2;
                    }
                }
                if c != 0 {
                    let dy = i64::from(dy);
                    pc += c;
                    p1 += s1;
                    p2 += s2;
                    py += dy * c;
                    pyy += dy * dy * c;
                    pxy += dy * s1;
                }
            }
            let dz = i64::from(dz);
            n += pc;
            sx += p1;
            sxx += p2;
            sy += py;
            syy += pyy;
            sxy += pxy;
            sz += dz * pc;
            szz += dz * dz * pc;
            sxz += dz * p1;
            syz += dz * py;
        }
        Moments {
            count: n,
            first: [sx, sy, sz],
            second: [[sxx, sxy, sxz], [sxy, syy, syz], [sxz, syz, szz]],
        }
    }
}

/// DGtal's default radius factor `k` (`r-radius` = 3 in `Shortcuts`).
pub const DEFAULT_K: f64 = 3.0;
/// The radius factor of the scale-aware rule `r = k·ℓ·(h/ℓ)^α` ([`IntegralInvariant::for_surface`]),
/// 1: DGtal's `k = 3` in `r = 3·h^0.33` is tuned for its example shapes, whose size is 5–10 length
/// units; the dimensionless rule that gives the same radius at ℓ ≈ 5 has `k = 3/5^0.67 ≈ 1`. On
/// bunny-64 and bunny-128 (h = 1) it gives 9 and 14 voxels, where `3·ℓ^0.67` would give 27 and 43
/// (about the bunny's size: normals smoothed over the whole object).
pub const SCALED_K: f64 = 1.0;
/// DGtal's default exponent `α` in `r = k·h^α` (`alpha` = 0.33 in `Shortcuts`; the theory's 1/3).
pub const DGTAL_ALPHA: f64 = 0.33;

impl IntegralInvariant {
    /// Radius `k·h^α` (Euclidean units) with inner/outer ball centring. `k > 0`, `0 ≤ α ≤ 1`.
    pub fn new(k: f64, alpha: f64, h: f64) -> Result<IntegralInvariant> {
        let k = ensure_positive("II radius factor k", k)?;
        let h = ensure_positive("grid step h", h)?;
        if !(0.0..=1.0).contains(&alpha) {
            return Err(Error::InvalidArgument(format!(
                "II exponent alpha must be in [0, 1], got {alpha}"
            )));
        }
        Ok(IntegralInvariant {
            radius: k * h.powf(alpha),
            centering: BallCentering::default(),
            method: IiMethod::default(),
        })
    }

    /// The scale-aware radius `k·ℓ·(h/ℓ)^α` for an object of length scale `length` (see
    /// [`DigitalSurface::length_scale`](crate::DigitalSurface::length_scale)): DGtal's rule made
    /// dimensionless, equal to [`new`](Self::new) for ℓ = 1, and the same number of voxels for the
    /// same object at any spacing.
    pub fn scaled(k: f64, alpha: f64, h: f64, length: f64) -> Result<IntegralInvariant> {
        let length = ensure_positive("length scale", length)?;
        let mut ii = IntegralInvariant::new(k, alpha, ensure_positive("grid step h", h)? / length)?;
        ii.radius *= length;
        Ok(ii)
    }

    /// The scale-aware default of a surface: [`scaled`](Self::scaled) with `k = `[`SCALED_K`],
    /// DGtal's `α = 0.33`, and the surface's grid step and length scale: `r = ℓ^0.67·h^0.33`.
    pub fn for_surface(surface: &crate::DigitalSurface) -> Result<IntegralInvariant> {
        IntegralInvariant::scaled(SCALED_K, DGTAL_ALPHA, surface.h(), surface.length_scale())
    }

    /// DGtal's `Shortcuts` parameters: `r = 3·h^0.33`, inner/outer balls. With these, digilap
    /// computes the same estimator as DGtal 1.4 (docs/results.md, "Normals and measures", has the measured accuracy).
    pub fn dgtal(h: f64) -> Result<IntegralInvariant> {
        IntegralInvariant::new(DEFAULT_K, DGTAL_ALPHA, h)
    }

    /// The ball on `grid`, validated: at least 1 voxel along the coarsest axis, at most 4096
    /// along the finest.
    fn ball_shape(&self, grid: &Grid) -> Result<BallShape> {
        let radius = ensure_positive("II radius", self.radius)?;
        let (coarse, fine) = (grid.h_max(), grid.h_min());
        for (h, what) in [(coarse, "the largest"), (fine, "the smallest")] {
            let r = radius / h;
            if !(1.0..=4096.0).contains(&r) {
                return Err(Error::InvalidArgument(format!(
                    "II radius {radius} is {r} voxels along {what} spacing {h}; it must be \
                     between 1 and 4096 voxels"
                )));
            }
        }
        Ok(if grid.is_isotropic() {
            let r = radius / grid.spacing[0];
            BallShape::Isotropic {
                four_r2: 4.0 * r * r,
                reach: r.ceil() as i64 + 1,
            }
        } else {
            BallShape::Anisotropic {
                spacing: grid.spacing,
                four_r2: 4.0 * radius * radius,
                reach: grid.spacing.map(|s| (radius / s).ceil() as i64 + 1),
            }
        })
    }

    /// The doubled local centres (voxel units) of the balls of surfel `id`.
    fn centres(&self, surface: &DigitalSurface, id: usize) -> ([i64; 3], Option<[i64; 3]>) {
        let s = surface.surfel(id);
        let o = surface.voxels().origin();
        let p = [0, 1, 2].map(|a| s.inner[a] - o[a]);
        let q = [0, 1, 2].map(|a| s.outer()[a] - o[a]);
        match self.centering {
            BallCentering::InnerOuter => (p.map(|v| 2 * v), Some(q.map(|v| 2 * v))),
            BallCentering::Centroid => ([0, 1, 2].map(|a| p[a] + q[a]), None),
        }
    }

    /// Moments of the balls of every surfel (the second is empty for [`BallCentering::Centroid`]),
    /// relative to its inner voxel (fast path).
    pub fn moments(&self, surface: &DigitalSurface) -> Result<Vec<[Moments; 2]>> {
        let voxels = surface.voxels();
        let shape = self.ball_shape(voxels.grid())?;
        let runs = RowRuns::new(voxels)?;
        let tables = Self::row_tables(&shape);
        // Balls are shared: a voxel is the inner (or outer) voxel of several surfels. Distinct
        // centres are evaluated once, in (z, y, x) order for cache locality.
        let centres = self.distinct_centres(surface);
        let evaluate = |zyx: &[i64; 3]| {
            let c2 = [zyx[2], zyx[1], zyx[0]];
            let parity = c2.map(|v| v.rem_euclid(2));
            let o = c2.map(|v| v.div_euclid(2));
            let t = &tables[(parity[0] + 2 * parity[1] + 4 * parity[2]) as usize];
            runs.ball(t, o)
        };
        let mut computed = None;
        if self.plan_for(voxels, &shape, &tables, &centres).method == IiMethod::Fft {
            let Some(volume) = voxels.dense() else {
                return Err(Error::InvalidArgument(
                    "the II moments by FFT need a dense volume; a sparse one has the exact path"
                        .into(),
                ));
            };
            computed = match fft::ball_moments(volume, &shape, &centres) {
                Ok(Some(m)) => {
                    // A sample of balls against the exact sums: a defect of the FFT path
                    // must not pass unnoticed.
                    let step = centres.len().div_ceil(FFT_SPOT_CHECKS).max(1);
                    let agrees = (0..centres.len())
                        .step_by(step)
                        .all(|i| m[i] == evaluate(&centres[i]));
                    agrees.then_some(m)
                }
                Ok(None) => None,
                // Auto falls back when the budget refuses the spectra; Fft reports it.
                Err(Error::TooLarge(_) | Error::OutOfMemory(_))
                    if self.method == IiMethod::Auto =>
                {
                    None
                }
                Err(e) => return Err(e),
            };
            if computed.is_none() && self.method == IiMethod::Fft {
                return Err(Error::NotConverged(
                    "II moments by FFT failed their exactness checks".into(),
                ));
            }
        }
        let computed: Vec<Moments> = match computed {
            Some(m) => m,
            None => {
                let progress = crate::context::Counter::new(centres.len());
                centres
                    .par_iter()
                    .map(|zyx| {
                        // Cancelled: the remaining balls are skipped (the error is returned
                        // below).
                        if !progress.add(1) {
                            return Moments::default();
                        }
                        evaluate(zyx)
                    })
                    .collect()
            }
        };
        crate::context::check()?;
        let ball = |c2: [i64; 3], inner: [i64; 3]| {
            let i = centres
                .binary_search(&[c2[2], c2[1], c2[0]])
                .expect("every centre was evaluated");
            let o = c2.map(|v| v.div_euclid(2));
            computed[i].shifted([0, 1, 2].map(|a| o[a] - inner[a]))
        };
        Ok((0..surface.len())
            .into_par_iter()
            .map(|id| self.surfel_moments(surface, id, &ball))
            .collect())
    }

    /// How [`moments`](Self::moments) will compute `surface`'s moments, with both paths'
    /// estimated times (2-core calibration, see [`IiPlan`]).
    pub fn plan(&self, surface: &DigitalSurface) -> Result<IiPlan> {
        let voxels = surface.voxels();
        let shape = self.ball_shape(voxels.grid())?;
        let tables = Self::row_tables(&shape);
        Ok(self.plan_for(voxels, &shape, &tables, &self.distinct_centres(surface)))
    }

    fn plan_for(
        &self,
        voxels: &Voxels,
        shape: &BallShape,
        tables: &[BallRows],
        centres: &[[i64; 3]],
    ) -> IiPlan {
        let mut parities = [false; 8];
        let mut rows = 0.0;
        for zyx in centres {
            let p = fft::parity_index(zyx) as usize;
            parities[p] = true;
            rows += tables[p].rows.len() as f64;
        }
        let reach = shape.reach();
        let fft_grid = fft::grid_dims(voxels.dims(), reach);
        let groups = parities.iter().filter(|&&p| p).count();
        let fft_seconds = fft::cost_units(fft_grid, groups) * FFT_UNIT_SECONDS;
        let exact_seconds = rows * EXACT_ROW_SECONDS;
        let fft_bytes = fft::working_bytes(fft_grid, reach[2]);
        let method = match self.method {
            // The FFT transforms the dense box; a sparse volume keeps the exact path.
            IiMethod::Auto
                if fft_seconds < exact_seconds
                    && fft_bytes <= FFT_AUTO_MAX_BYTES
                    && voxels.dense().is_some() =>
            {
                IiMethod::Fft
            }
            IiMethod::Auto => IiMethod::Exact,
            chosen => chosen,
        };
        IiPlan {
            method,
            balls: centres.len(),
            exact_seconds,
            fft_seconds,
            fft_grid,
            fft_bytes,
        }
    }

    /// The ball rows for each of the eight parities of a doubled centre.
    fn row_tables(shape: &BallShape) -> Vec<BallRows> {
        (0..8)
            .map(|b| BallRows::new(shape, [b & 1, (b >> 1) & 1, (b >> 2) & 1]))
            .collect()
    }

    /// The distinct doubled local centres of all balls, stored `[z, y, x]` and sorted.
    fn distinct_centres(&self, surface: &DigitalSurface) -> Vec<[i64; 3]> {
        let mut centres: Vec<[i64; 3]> = (0..surface.len())
            .flat_map(|id| {
                let (c1, c2) = self.centres(surface, id);
                std::iter::once(c1).chain(c2)
            })
            .map(|c| [c[2], c[1], c[0]])
            .collect();
        centres.par_sort_unstable();
        centres.dedup();
        centres
    }

    fn surfel_moments(
        &self,
        surface: &DigitalSurface,
        id: usize,
        ball: &impl Fn([i64; 3], [i64; 3]) -> Moments,
    ) -> [Moments; 2] {
        let o = surface.voxels().origin();
        let inner = [0, 1, 2].map(|a| surface.surfel(id).inner[a] - o[a]);
        let (c1, c2) = self.centres(surface, id);
        [
            ball(c1, inner),
            c2.map(|c| ball(c, inner)).unwrap_or_default(),
        ]
    }

    /// The naive reference: every voxel of each ball's bounding cube is tested, `O((r/h)³)`.
    pub fn moments_naive(&self, surface: &DigitalSurface) -> Result<Vec<[Moments; 2]>> {
        let volume = surface.voxels();
        let shape = self.ball_shape(volume.grid())?;
        let reach = shape.reach();
        let ball = |c2: [i64; 3], inner: [i64; 3]| {
            let mut m = Moments::default();
            let o = c2.map(|v| v.div_euclid(2));
            for z in o[2] - reach[2]..=o[2] + reach[2] {
                for y in o[1] - reach[1]..=o[1] + reach[1] {
                    for x in o[0] - reach[0]..=o[0] + reach[0] {
                        let v = [x, y, z];
                        let e = [0, 1, 2].map(|a| 2 * v[a] - c2[a]);
                        if !shape.contains(e) {
                            continue;
                        }
                        if !volume.is_inside_local(x, y, z) {
                            continue;
                        }
                        let d = [0, 1, 2].map(|a| v[a] - inner[a]);
                        m.count += 1;
                        for i in 0..3 {
                            m.first[i] += d[i];
                            for j in 0..3 {
                                m.second[i][j] += d[i] * d[j];
                            }
                        }
                    }
                }
            }
            m
        };
        Ok((0..surface.len())
            .into_par_iter()
            .map(|id| self.surfel_moments(surface, id, &ball))
            .collect())
    }

    /// II normals of every surfel (world frame, unit), oriented like the trivial normals.
    pub fn normals(&self, surface: &DigitalSurface) -> Result<Vec<[f64; 3]>> {
        let moments = self.moments(surface)?;
        let grid = surface.grid();
        // Voxel units to length units, up to the common factor s_0 (exactly 1 when isotropic).
        let scale = grid.spacing.map(|s| s / grid.spacing[0]);
        let isotropic = scale == [1.0; 3];
        Ok(moments
            .par_iter()
            .enumerate()
            .map(|(id, m)| {
                let trivial = surface.frame_trivial_normal(id);
                let mut c = surfel_covariance(m);
                let mut inward = inward_offset(m, trivial);
                if !isotropic {
                    for i in 0..3 {
                        for j in 0..3 {
                            c[i][j] *= scale[i] * scale[j];
                        }
                        inward[i] *= scale[i];
                    }
                }
                let n = smallest_eigenvector(c);
                grid.vector_to_world(orient(n, trivial, inward))
            })
            .collect())
    }
}

/// Mean offset of the balls' inside voxels from the surfel centroid (voxel units): it points
/// into the shape.
fn inward_offset(balls: &[Moments; 2], trivial: [f64; 3]) -> [f64; 3] {
    let mut d = [0.0; 3];
    for m in balls.iter().filter(|m| m.count > 0) {
        for a in 0..3 {
            // Moments are relative to the inner voxel; the centroid is half a voxel outward.
            d[a] += m.first[a] as f64 / m.count as f64 - 0.5 * trivial[a];
        }
    }
    d
}

/// Orients the eigenvector like the trivial normal where that is unambiguous (angle < 60°);
/// otherwise — a voxel sticking out of a smooth surface has trivial normals perpendicular to the
/// true one — away from the inside mass of the balls, and like the trivial normal as last resort.
fn orient(n: [f64; 3], trivial: [f64; 3], inward: [f64; 3]) -> [f64; 3] {
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let t = dot(n, trivial);
    let flip = if t.abs() >= 0.5 {
        t < 0.0
    } else {
        let i = dot(n, inward);
        if i != 0.0 {
            i > 0.0
        } else {
            t < 0.0
        }
    };
    if flip {
        n.map(|v| -v)
    } else {
        n
    }
}

/// The mean of the covariance matrices of a surfel's non-empty balls (DGtal averages the inner
/// and outer balls' covariances; the covariance of their union would add the spread between the
/// two centres along the trivial normal and bias the estimate).
pub fn surfel_covariance(balls: &[Moments; 2]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    let used: Vec<&Moments> = balls.iter().filter(|m| m.count > 0).collect();
    for m in &used {
        let cm = m.covariance();
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += cm[i][j] / used.len() as f64;
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::digitize;
    use crate::shape::{parse_shape, Sphere};
    use crate::surface::Adjacency;

    #[test]
    fn ball_rows_count_lattice_points_exactly() {
        for (r, parity) in [
            (3.0, [0, 0, 0]),
            (2.5, [1, 0, 0]),
            (4.2, [0, 1, 1]),
            (1.0, [1, 1, 1]),
        ] {
            let shape = BallShape::Isotropic {
                four_r2: 4.0 * r * r,
                reach: r.ceil() as i64 + 1,
            };
            let count = BallRows::new(&shape, parity).voxel_count();
            let mut brute = 0;
            let reach = 6;
            for z in -reach..=reach {
                for y in -reach..=reach {
                    for x in -reach..=reach {
                        let e = [2 * x - parity[0], 2 * y - parity[1], 2 * z - parity[2]];
                        if ((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) as f64) <= 4.0 * r * r {
                            brute += 1;
                        }
                    }
                }
            }
            assert_eq!(count, brute, "r = {r}, parity {parity:?}");
        }
        // The radius-3 ball around a lattice point has 123 lattice points.
        let three = BallShape::Isotropic {
            four_r2: 36.0,
            reach: 4,
        };
        assert_eq!(BallRows::new(&three, [0, 0, 0]).voxel_count(), 123);
    }

    #[test]
    fn sparse_volumes_give_the_moments_of_dense_ones_on_the_exact_path() {
        for (spec, h, radius) in [
            ("sphere", 0.05, 0.3),
            ("torus:R=1,r=0.4", 0.04, 0.2),
            ("spheres:n=40,r=0.06,seed=8", 0.01, 0.04),
        ] {
            let shape = parse_shape(spec).unwrap();
            let dense = DigitalSurface::extract(
                digitize(shape.as_ref(), h, None).unwrap(),
                Adjacency::Interior,
            )
            .unwrap();
            let sparse = DigitalSurface::extract(
                crate::digitize_sparse(shape.as_ref(), h, None).unwrap(),
                Adjacency::Interior,
            )
            .unwrap();
            let ii = IntegralInvariant {
                radius,
                centering: BallCentering::InnerOuter,
                method: IiMethod::Exact,
            };
            let m = ii.moments(&sparse).unwrap();
            assert_eq!(m, ii.moments(&dense).unwrap(), "{spec}");
            assert_eq!(m, ii.moments_naive(&sparse).unwrap(), "{spec}");
            let auto = IntegralInvariant {
                method: IiMethod::Auto,
                ..ii
            };
            assert_eq!(auto.plan(&sparse).unwrap().method, IiMethod::Exact);
            let fft = IntegralInvariant {
                method: IiMethod::Fft,
                ..ii
            };
            assert!(fft.moments(&sparse).is_err());
        }
    }

    /// The two explicit paths (Auto is one of them).
    const METHODS: [IiMethod; 2] = [IiMethod::Exact, IiMethod::Fft];

    #[test]
    fn fast_moments_equal_the_naive_reference() {
        for (spec, h) in [
            ("sphere", 0.2),
            ("torus:R=1,r=0.4", 0.1),
            ("cube:a=0.8,rx=20,ry=5", 0.15),
        ] {
            let shape = parse_shape(spec).unwrap();
            let v = digitize(shape.as_ref(), h, None).unwrap();
            let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
            for centering in [BallCentering::InnerOuter, BallCentering::Centroid] {
                let naive = IntegralInvariant {
                    radius: 3.0 * h.cbrt(),
                    centering,
                    method: IiMethod::Exact,
                }
                .moments_naive(&s)
                .unwrap();
                for method in METHODS {
                    let ii = IntegralInvariant {
                        radius: 3.0 * h.cbrt(),
                        centering,
                        method,
                    };
                    let fast = ii.moments(&s).unwrap();
                    assert_eq!(fast, naive, "{spec} {centering:?} {method:?}");
                }
            }
        }
    }

    #[test]
    fn fast_moments_equal_the_naive_reference_on_anisotropic_grids() {
        let shape = parse_shape("ellipsoid:a=1,b=0.8,c=0.6").unwrap();
        for spacing in [[0.1, 0.1, 0.2], [0.05, 0.12, 0.08]] {
            let grid = crate::Grid::with_spacing(spacing).unwrap();
            let v = crate::digitize_on(shape.as_ref(), &grid, None).unwrap();
            let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
            for (centering, method) in [BallCentering::InnerOuter, BallCentering::Centroid]
                .into_iter()
                .flat_map(|c| METHODS.map(|m| (c, m)))
            {
                let ii = IntegralInvariant {
                    radius: 0.45,
                    centering,
                    method,
                };
                let fast = ii.moments(&s).unwrap();
                assert_eq!(fast, ii.moments_naive(&s).unwrap(), "{spacing:?}");
                // The ball is an ellipsoid in index space: fewer voxels along coarse axes.
                let count = fast[0][0].count as f64;
                let volume = 4.0 / 3.0 * std::f64::consts::PI * 0.45f64.powi(3)
                    / (spacing[0] * spacing[1] * spacing[2]);
                assert!(count < volume, "{count} voxels of {volume}");
            }
        }
    }

    #[test]
    fn balls_leaving_the_volume_see_outside() {
        // A full 6³ block touching every face: balls are clipped by the box, never read outside.
        let v = Volume::from_mask([6, 6, 6], [0; 3], 1.0, &[1; 216]).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        for method in METHODS {
            let ii = IntegralInvariant {
                radius: 2.5,
                centering: BallCentering::InnerOuter,
                method,
            };
            assert_eq!(ii.moments(&s).unwrap(), ii.moments_naive(&s).unwrap());
        }
        let ii = IntegralInvariant {
            radius: 2.5,
            centering: BallCentering::InnerOuter,
            method: IiMethod::Auto,
        };
        // Normals at face centres are the face normals.
        let n = ii.normals(&s).unwrap();
        let id = s.find([3, 3, 5], [0, 0, 1]).unwrap() as usize;
        assert!((n[id][2] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rejects_degenerate_radii() {
        let v = digitize(&Sphere::unit(), 0.1, None).unwrap();
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        for radius in [0.05, f64::NAN, -1.0, 1e6] {
            for method in METHODS {
                let ii = IntegralInvariant {
                    radius,
                    centering: BallCentering::Centroid,
                    method,
                };
                assert!(ii.moments(&s).is_err(), "{radius}");
            }
        }
    }
}
