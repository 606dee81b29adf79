//! Fast Gauss transform by Gaussian gridding (Greengard–Lee style), with a stated error bound.
//!
//! Computes `S_i = Σ_j q_j exp(−|x_i − x_j|²/4t)` for all points at once in
//! `O(N·(2m+1)³ + G log G)` (stencil half-width `m`, `G` grid points) instead of `O(N²)`.
//!
//! With `E_s(r) = exp(−|r|²/4s)` and `t = 2a + b`, the heat semigroup gives
//! `E_t(x − y) = C⁻¹ ∫∫ E_a(x − z') E_b(z' − z) E_a(z − y) dz dz'`, `C = (4π)³ (a²b/t)^{3/2}`.
//! The integrals become sums on a grid of spacing `H` (trapezoid rule): the sources are spread
//! with the narrow `E_a` (separable, `(2m+1)³` stencil), convolved with `E_b` by FFT on a periodic
//! grid large enough that wrap-around is negligible, and gathered with `E_a`.
//!
//! **Error.** By Poisson summation each grid sum reproduces its integral up to a relative
//! aliasing error `2·exp(−4π²τ/H²)` per axis, `τ` the variance-time of the product Gaussian, so
//! every pair's kernel is reproduced with relative error ≤ `δ_q = 12·exp(−4π²τ_min/H²)`.
//! Truncating `E_a` at `ρ = m·H` and the wrap-around of `E_b` add at most `δ_t` of the total
//! Gaussian mass. `H` and `m` are chosen from the requested `δ`: `δ_q ≤ δ/2` and `δ_t ≤ δ/2`.

use crate::context::try_with_capacity;
use crate::error::{Error, Result};
use crate::numeric::fft3::smooth_size;
use rayon::prelude::*;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

mod slabs;
#[cfg(test)]
mod tests;
use slabs::*;

/// Largest FFT grid accepted (points); beyond it the caller sums directly.
const MAX_GRID_POINTS: usize = 1 << 25;

/// A planned gridded Gauss transform for a fixed point set and time `t`.
pub(crate) struct GridTransform {
    a: f64,
    spacing: f64,
    origin: [f64; 3],
    dims: [usize; 3],
    half_width: usize,
    /// FFT of the sampled `E_b`, times `H⁶/C` and the FFT normalisation.
    kernel_hat: Vec<Complex<f64>>,
    forward: [Arc<dyn Fft<f64>>; 3],
    inverse: [Arc<dyn Fft<f64>>; 3],
    /// The relative error bound δ the transform was planned for.
    pub(crate) delta: f64,
}

impl GridTransform {
    /// Plans the transform for `n` points inside the box `[lo, hi]` at time `t` with per-pair
    /// relative error `delta`. The split `t = 2a + b` is chosen to minimise the estimated cost
    /// [`cost`](Self::cost) (`lattice`: the points lie on a lattice and will be spread by
    /// [`transform_lattice`](Self::transform_lattice)). `None` when the grid would exceed
    /// [`MAX_GRID_POINTS`].
    pub(crate) fn plan(
        n: usize,
        lo: [f64; 3],
        hi: [f64; 3],
        t: f64,
        delta: f64,
        lattice: bool,
    ) -> Result<Option<Self>> {
        let valid = delta > 0.0 && delta < 1.0 && t > 0.0 && t.is_finite();
        if !valid {
            return Err(Error::InvalidArgument(format!(
                "Gauss transform needs t > 0 and 0 < δ < 1 (t = {t}, δ = {delta})"
            )));
        }
        let log = (24.0 / delta).ln();
        // (cost, a, spacing, half width, origin, dims)
        type Candidate = (f64, f64, f64, usize, [f64; 3], [usize; 3]);
        let mut best: Option<Candidate> = None;
        for fraction in [1.0 / 64.0, 1.0 / 32.0, 1.0 / 16.0, 1.0 / 8.0, 1.0 / 4.0] {
            let a = t * fraction;
            let b = t - 2.0 * a;
            // Variance-time of the product Gaussians in the two grid sums.
            let tau = (a * b / (a + b)).min(a * (a + b) / t);
            let spacing = (4.0 * PI * PI * tau / log).sqrt();
            let half_width = ((4.0 * a * log).sqrt() / spacing).ceil() as usize;
            let rho_b = (4.0 * b * (4.0 / delta).ln()).sqrt();
            let margin = (half_width as f64 + 1.0) * spacing;
            let origin = [0, 1, 2].map(|k| lo[k] - margin);
            let dims = [0, 1, 2].map(|k| {
                let extent = (hi[k] - lo[k]) + 2.0 * margin + rho_b;
                smooth_size((extent / spacing).ceil() as usize + 1)
            });
            let g = dims.iter().fold(1.0f64, |p, &d| p * d as f64);
            if g > MAX_GRID_POINTS as f64 {
                continue;
            }
            let cost = spreading_cost(n, 2 * half_width + 1, lattice) + 10.0 * g * g.log2();
            if best.as_ref().is_none_or(|bst| cost < bst.0) {
                best = Some((cost, a, spacing, half_width, origin, dims));
            }
        }
        let Some((_, a, spacing, half_width, origin, dims)) = best else {
            return Ok(None);
        };
        let b = t - 2.0 * a;
        let total = dims[0] * dims[1] * dims[2];
        let mut planner = FftPlanner::<f64>::new();
        let forward = dims.map(|n| planner.plan_fft_forward(n));
        let inverse = dims.map(|n| planner.plan_fft_inverse(n));
        // E_b at minimum-image offsets, scaled by H⁶/C and 1/total (unnormalised inverse FFT).
        let c = (4.0 * PI).powi(3) * (a * a * b / t).powf(1.5);
        let scale = spacing.powi(6) / c / total as f64;
        let axis = |k: usize| -> Vec<f64> {
            (0..dims[k])
                .map(|i| {
                    let d = if i <= dims[k] / 2 {
                        i as f64
                    } else {
                        i as f64 - dims[k] as f64
                    };
                    (-(d * spacing).powi(2) / (4.0 * b)).exp()
                })
                .collect()
        };
        let (kx, ky, kz) = (axis(0), axis(1), axis(2));
        // The kernel's spectrum, and during a transform a grid per worker and charge vector.
        let workers = rayon::current_num_threads().max(1) as u64;
        crate::context::reserve(
            total as u64 * (16 + 8 * workers),
            "the Gauss transform's grids",
        )?;
        let mut kernel: Vec<Complex<f64>> =
            try_with_capacity(total, "the Gauss kernel's spectrum")?;
        for z in 0..dims[2] {
            crate::context::check()?;
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    kernel.push(Complex::new(kx[x] * ky[y] * kz[z] * scale, 0.0));
                }
            }
        }
        let mut plan = GridTransform {
            a,
            spacing,
            origin,
            dims,
            half_width,
            kernel_hat: Vec::new(),
            forward,
            inverse,
            delta,
        };
        plan.fft3(&mut kernel, true);
        plan.kernel_hat = kernel;
        Ok(Some(plan))
    }

    /// The planner's cost estimate of one transform of `n` points (units of one stencil
    /// multiply-add): spreading and gathering plus `40·G·log₂G` for the FFTs.
    pub(crate) fn cost(&self, n: usize, lattice: bool) -> f64 {
        let cells = self.grid_points() as f64;
        spreading_cost(n, self.stencil(), lattice) + 40.0 * cells * cells.log2()
    }

    /// Stencil size per axis.
    pub(crate) fn stencil(&self) -> usize {
        2 * self.half_width + 1
    }

    /// Number of grid points.
    pub(crate) fn grid_points(&self) -> usize {
        self.dims.iter().product()
    }

    /// In-place 3D FFT (x fastest), forward or inverse (unnormalised).
    fn fft3(&self, data: &mut [Complex<f64>], forward: bool) {
        let [nx, ny, nz] = self.dims;
        let plans = if forward {
            &self.forward
        } else {
            &self.inverse
        };
        // Cancelled: the remaining lines are skipped (the caller then returns the error).
        let cancelled = crate::context::cancelled;
        data.par_chunks_mut(nx).for_each(|row| {
            if !cancelled() {
                plans[0].process(row)
            }
        });
        // y lines, one z plane at a time.
        data.par_chunks_mut(nx * ny).for_each(|plane| {
            if cancelled() {
                return;
            }
            let mut line = vec![Complex::new(0.0, 0.0); ny];
            for x in 0..nx {
                for y in 0..ny {
                    line[y] = plane[x + nx * y];
                }
                plans[1].process(&mut line);
                for y in 0..ny {
                    plane[x + nx * y] = line[y];
                }
            }
        });
        // z lines: gather columns (x, y) in parallel blocks of y.
        let layer = nx * ny;
        let columns: Vec<Vec<Complex<f64>>> = (0..layer)
            .into_par_iter()
            .map(|c| {
                if cancelled() {
                    return Vec::new();
                }
                let mut line: Vec<Complex<f64>> = (0..nz).map(|z| data[c + layer * z]).collect();
                plans[2].process(&mut line);
                line
            })
            .collect();
        for (c, line) in columns.iter().enumerate() {
            for (z, &v) in line.iter().enumerate() {
                data[c + layer * z] = v;
            }
        }
    }

    /// Grid index range and weights of the stencil around coordinate `x` along `axis`.
    #[inline]
    fn weights(&self, x: f64, axis: usize, out: &mut [f64]) -> usize {
        let g = (x - self.origin[axis]) / self.spacing;
        let first = (g.round() as i64 - self.half_width as i64).max(0) as usize;
        for (k, w) in out.iter_mut().enumerate() {
            let d = (first + k) as f64 * self.spacing + self.origin[axis] - x;
            *w = (-d * d / (4.0 * self.a)).exp();
        }
        first
    }

    /// `S_i = Σ_j q_j exp(−|x_i − x_j|²/4t)` for every point and every charge vector in `charges`.
    ///
    /// Each point spreads and gathers its own `(2m+1)³` stencil; on lattice points
    /// [`transform_lattice`](Self::transform_lattice) computes the same sums in about
    /// `(2m+1)²` operations per point.
    pub(crate) fn transform(&self, points: &[[f64; 3]], charges: &[&[f64]]) -> Vec<Vec<f64>> {
        let [nx, ny, _] = self.dims;
        let total = self.grid_points();
        let m = self.stencil();
        let k = charges.len();
        // Spread: one grid per worker (points split in as many chunks), then summed.
        let workers = rayon::current_num_threads().max(1);
        let chunk = points.len().div_ceil(workers).max(1);
        let partial: Vec<Vec<f64>> = points
            .par_chunks(chunk)
            .enumerate()
            .map(|(ci, pts)| {
                let mut grid = vec![0.0f64; total * k];
                let (mut wx, mut wy, mut wz) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
                for (jj, p) in pts.iter().enumerate() {
                    // Cancelled: the remaining points are skipped (the caller returns the error).
                    if jj % 1024 == 0 && crate::context::cancelled() {
                        break;
                    }
                    let j = ci * chunk + jj;
                    let x0 = self.weights(p[0], 0, &mut wx);
                    let y0 = self.weights(p[1], 1, &mut wy);
                    let z0 = self.weights(p[2], 2, &mut wz);
                    for (c, q) in charges.iter().enumerate() {
                        let qj = q[j];
                        if qj == 0.0 {
                            continue;
                        }
                        let g = &mut grid[c * total..(c + 1) * total];
                        for (dz, &vz) in wz.iter().enumerate() {
                            for (dy, &vy) in wy.iter().enumerate() {
                                let f = qj * vz * vy;
                                let base = x0 + nx * ((y0 + dy) + ny * (z0 + dz));
                                for (cell, &vx) in g[base..base + m].iter_mut().zip(&wx) {
                                    *cell += f * vx;
                                }
                            }
                        }
                    }
                }
                grid
            })
            .collect();
        let smoothed = self.convolve(&sum_grids(&partial, total * k), k);
        // Gather.
        let per_point: Vec<Vec<f64>> = points
            .par_iter()
            .map(|p| {
                let (mut wx, mut wy, mut wz) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
                let x0 = self.weights(p[0], 0, &mut wx);
                let y0 = self.weights(p[1], 1, &mut wy);
                let z0 = self.weights(p[2], 2, &mut wz);
                smoothed
                    .iter()
                    .map(|g| {
                        let mut acc = 0.0;
                        for (dz, &vz) in wz.iter().enumerate() {
                            for (dy, &vy) in wy.iter().enumerate() {
                                let base = x0 + nx * ((y0 + dy) + ny * (z0 + dz));
                                let row: f64 =
                                    g[base..base + m].iter().zip(&wx).map(|(a, b)| a * b).sum();
                                acc += vz * vy * row;
                            }
                        }
                        acc
                    })
                    .collect()
            })
            .collect();
        (0..k)
            .map(|c| per_point.iter().map(|v| v[c]).collect())
            .collect()
    }

    /// The `k` grids of `spread` (concatenated), each convolved with `E_b` by FFT.
    fn convolve(&self, spread: &[f64], k: usize) -> Vec<Vec<f64>> {
        let total = self.grid_points();
        (0..k)
            .map(|c| {
                let mut buf: Vec<Complex<f64>> = spread[c * total..(c + 1) * total]
                    .iter()
                    .map(|&v| Complex::new(v, 0.0))
                    .collect();
                self.fft3(&mut buf, true);
                buf.par_iter_mut()
                    .zip(&self.kernel_hat)
                    .for_each(|(v, kh)| *v *= kh);
                self.fft3(&mut buf, false);
                buf.into_iter().map(|v| v.re).collect()
            })
            .collect()
    }

    /// [`transform`](Self::transform) of one charge vector on lattice points, laid out by
    /// [`LatticeSlabs`]: the same gridded sums (the same stencil weights, truncation and
    /// grid; only the order of the additions differs), with the spreading and the gathering
    /// factored along z.
    ///
    /// The points of one z level share their z weights, so each spreads its 2D stencil
    /// `(2m+1)²` into the level's plane, and the plane goes to the `2m+1` grid planes of the
    /// level's z stencil (only the rows the points touched, each over the span they touched);
    /// the gathering is the transpose. On a surface that is `(2m+1)²` per point plus
    /// `(2m+1)·(footprint of a level)` per level, against `2·(2m+1)³` per point.
    pub(crate) fn transform_lattice(&self, slabs: &LatticeSlabs, q: &[f64]) -> Vec<f64> {
        let total = self.grid_points();
        let plane = self.dims[0] * self.dims[1];
        let m = self.stencil();
        // Spread: contiguous runs of levels with about equal point counts, one grid each.
        let workers = rayon::current_num_threads().max(1);
        let runs = slabs.runs(workers);
        let partial: Vec<Vec<f64>> = runs
            .par_iter()
            .map(|run| {
                let mut grid = vec![0.0f64; total];
                for level in run.clone() {
                    if crate::context::cancelled() {
                        break;
                    }
                    let footprint = slabs.footprint(level);
                    let mut level_plane = vec![0.0f64; footprint.len()];
                    for &p in slabs.points(level) {
                        let qp = q[p as usize];
                        if qp == 0.0 {
                            continue;
                        }
                        let (x0, wx) = slabs.stencil(0, p);
                        let (y0, wy) = slabs.stencil(1, p);
                        for (row, &vy) in footprint.stencil_rows(y0, x0, m).zip(wy) {
                            let f = qp * vy;
                            for (cell, &vx) in level_plane[row].iter_mut().zip(wx) {
                                *cell += f * vx;
                            }
                        }
                    }
                    let (z0, wz) = slabs.level_stencil(level);
                    for (dz, &vz) in wz.iter().enumerate() {
                        let g = &mut grid[(z0 + dz) * plane..][..plane];
                        footprint.for_each_span(|grid_start, span| {
                            for (cell, v) in g[grid_start..][..span.len()]
                                .iter_mut()
                                .zip(&level_plane[span])
                            {
                                *cell += vz * v;
                            }
                        });
                    }
                }
                grid
            })
            .collect();
        let smoothed = self.convolve(&sum_grids(&partial, total), 1).remove(0);
        // Gather, level by level (each level writes only its own points).
        let mut sums = vec![0.0; slabs.len()];
        let values: Vec<Vec<(u32, f64)>> = (0..slabs.levels())
            .into_par_iter()
            .map(|level| {
                let footprint = slabs.footprint(level);
                let mut level_plane = vec![0.0f64; footprint.len()];
                let (z0, wz) = slabs.level_stencil(level);
                for (dz, &vz) in wz.iter().enumerate() {
                    let g = &smoothed[(z0 + dz) * plane..][..plane];
                    footprint.for_each_span(|grid_start, span| {
                        for (cell, v) in level_plane[span].iter_mut().zip(&g[grid_start..]) {
                            *cell += vz * v;
                        }
                    });
                }
                slabs
                    .points(level)
                    .iter()
                    .map(|&p| {
                        let (x0, wx) = slabs.stencil(0, p);
                        let (y0, wy) = slabs.stencil(1, p);
                        let mut acc = 0.0;
                        for (row, &vy) in footprint.stencil_rows(y0, x0, m).zip(wy) {
                            let s: f64 = level_plane[row].iter().zip(wx).map(|(a, b)| a * b).sum();
                            acc += vy * s;
                        }
                        (p, acc)
                    })
                    .collect()
            })
            .collect();
        for (p, v) in values.into_iter().flatten() {
            sums[p as usize] = v;
        }
        sums
    }
}

/// The spreading and gathering cost of `n` points with a stencil of `m` per axis: `2n·m³` one
/// stencil at a time, `6n·m²` by levels on a lattice (`2n·m²` for the points' planes, and
/// about as much again twice for the planes' z stencils: measured 7.7× below the per-point
/// stencils at m = 21 on the unit sphere, h = 1/256).
fn spreading_cost(n: usize, m: usize, lattice: bool) -> f64 {
    let m = m as f64;
    if lattice {
        6.0 * n as f64 * m * m
    } else {
        2.0 * n as f64 * m * m * m
    }
}

/// The sum of per-worker grids of `len` values each.
fn sum_grids(partial: &[Vec<f64>], len: usize) -> Vec<f64> {
    let mut spread = vec![0.0f64; len];
    spread
        .par_chunks_mut(1 << 16)
        .enumerate()
        .for_each(|(b, out)| {
            let (start, len) = (b << 16, out.len());
            for g in partial {
                for (o, v) in out.iter_mut().zip(&g[start..start + len]) {
                    *o += v;
                }
            }
        });
    spread
}

/// The gridded transform as a kernel-sum strategy, with the degrees `S[w]` it computes.
pub(crate) struct GridSum {
    plan: GridTransform,
    degree: Vec<f64>,
    points: GridPoints,
}

/// How [`GridSum`] spreads and gathers: lattice points by z level (see
/// [`GridTransform::transform_lattice`]), other points one stencil each.
enum GridPoints {
    Lattice(Box<LatticeSlabs>),
    /// Coordinates (length units), spread and gathered at every application.
    Points(Vec<[f64; 3]>),
}

impl GridSum {
    /// The strategy of `plan` for `data` (computes the degrees: one transform).
    pub(crate) fn new(data: &super::points::KernelData, plan: GridTransform) -> GridSum {
        let points = match &data.geometry {
            super::points::Geometry::Lattice { coords, step } => {
                GridPoints::Lattice(Box::new(LatticeSlabs::new(&plan, coords, *step)))
            }
            super::points::Geometry::Points { .. } => GridPoints::Points(data.points()),
        };
        let mut sum = GridSum {
            plan,
            degree: Vec::new(),
            points,
        };
        sum.degree = super::sum::KernelSum::sums(&sum, data, &data.weights);
        sum
    }
}

impl super::sum::KernelSum for GridSum {
    fn sums(&self, _data: &super::points::KernelData, q: &[f64]) -> Vec<f64> {
        match &self.points {
            GridPoints::Lattice(slabs) => self.plan.transform_lattice(slabs, q),
            GridPoints::Points(points) => self.plan.transform(points, &[q]).remove(0),
        }
    }

    /// Each of the two sums of `c·(S[wv] − v·S[w])` is within 4δ of the Gaussian mass (times
    /// `|v| ≤ osc/2`): the bound is `8·c·δ·osc·max S[w]`.
    fn laplacian(&self, data: &super::points::KernelData, u: &[f64], out: &mut [f64]) -> f64 {
        let osc = super::sum::shifted_laplacian(data, |q| self.sums(data, q), &self.degree, u, out);
        8.0 * data.c * self.plan.delta * osc * super::sum::max_abs(&self.degree)
    }

    fn diagonal(&self, data: &super::points::KernelData) -> Vec<f64> {
        super::sum::diagonal_from_degrees(data, &self.degree)
    }

    fn describe(&self) -> String {
        format!(
            "fast,grid={},stencil={}",
            self.plan.grid_points(),
            self.plan.stencil()
        )
    }

    fn is_transform(&self) -> bool {
        true
    }

    fn grid_delta(&self) -> Option<f64> {
        Some(self.plan.delta)
    }
}
