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
mod moments;
mod rows;
#[cfg(test)]
mod tests;
pub use moments::*;
use rows::*;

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
