//! Three-dimensional FFTs of real data on a periodic grid, organised for correlations of one
//! signal with many kernels of small support, as the integral-invariant moments need.
//!
//! Real data are rows along x (`nx` values) indexed by `(y, z)`. Spectra keep the `nx/2 + 1`
//! non-negative x frequencies (the others follow by Hermitian symmetry). Two layouts, private to
//! this module and its caller: **plane-major** `[z][y][kx]` (after the x and y passes) and
//! **slab-major** `[ky][z][kx]` (after the z pass). Each pass gathers lines in blocks of
//! [`LINE_BLOCK`] consecutive x frequencies (contiguous reads) and writes its own output
//! chunks, so passes run in parallel without shared mutable state.
//!
//! A correlation `Σ_d s(p + d)·k(d)` costs: the kernel's x and y passes on the planes it
//! occupies only ([`partial_transform`](RealFft3::partial_transform)); one fused pass per column
//! that completes the kernel along z, multiplies by the signal's spectrum and transforms back
//! along z ([`correlate_along_z`](RealFft3::correlate_along_z)), so the kernel's spectrum is
//! never stored; then the inverse y pass and the inverse x pass of the rows asked for
//! ([`inverse_rows`](RealFft3::inverse_rows)). Transforms are unnormalised (the caller scales
//! by `1/(nx·ny·nz)`). Cost `O(N log N)` for `N = nx·ny·nz`.

use crate::context;
use rayon::prelude::*;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Lines transformed together in the y and z passes, gathered from `LINE_BLOCK` consecutive x
/// frequencies so that each read is one contiguous run.
const LINE_BLOCK: usize = 16;

const ZERO: Complex<f64> = Complex::new(0.0, 0.0);

/// Smallest `n ≥ x` of the form `2^i 3^j 5^k` (sizes the FFTs handle fastest).
pub(crate) fn smooth_size(x: usize) -> usize {
    let mut n = x.max(1);
    loop {
        let mut m = n;
        for p in [2, 3, 5] {
            while m.is_multiple_of(p) {
                m /= p;
            }
        }
        if m == 1 {
            return n;
        }
        n += 1;
    }
}

/// Planned real 3D FFTs of one grid size.
pub(crate) struct RealFft3 {
    dims: [usize; 3],
    half: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    /// `[y, z]` line transforms, forward and inverse.
    forward: [Arc<dyn Fft<f64>>; 2],
    inverse: [Arc<dyn Fft<f64>>; 2],
}

impl RealFft3 {
    /// Plans transforms of `dims = [nx, ny, nz]` real values (each ≥ 1).
    pub(crate) fn new(dims: [usize; 3]) -> RealFft3 {
        let mut real = RealFftPlanner::<f64>::new();
        let mut complex = FftPlanner::<f64>::new();
        RealFft3 {
            dims,
            half: dims[0] / 2 + 1,
            r2c: real.plan_fft_forward(dims[0]),
            c2r: real.plan_fft_inverse(dims[0]),
            forward: [1, 2].map(|a| complex.plan_fft_forward(dims[a])),
            inverse: [1, 2].map(|a| complex.plan_fft_inverse(dims[a])),
        }
    }

    /// Number of complex values in a spectrum (and in the work buffer).
    pub(crate) fn spectrum_len(&self) -> usize {
        self.half * self.dims[1] * self.dims[2]
    }

    /// Length of a plane-major buffer of `planes` planes.
    pub(crate) fn planes_len(&self, planes: usize) -> usize {
        self.half * self.dims[1] * planes
    }

    /// x passes of the rows `(y, planes[i])` into the plane-major `out` (`planes.len()` planes),
    /// then y passes on the planes that hold a non-zero row. `fill(y, z, row)` writes a zeroed
    /// row of `nx` values and returns `false` when it left it zero.
    fn xy_passes(
        &self,
        fill: &(impl Fn(usize, usize, &mut [f64]) -> bool + Sync),
        planes: &[usize],
        out: &mut [Complex<f64>],
    ) {
        let [nx, ny, _] = self.dims;
        let filled: Vec<bool> = out
            .par_chunks_mut(self.half)
            .enumerate()
            .map_init(
                || (vec![0.0; nx], self.r2c.make_scratch_vec()),
                |(row, scratch), (r, spectrum)| {
                    row.fill(0.0);
                    if context::cancelled() || !fill(r % ny, planes[r / ny], row) {
                        spectrum.fill(ZERO);
                        return false;
                    }
                    // Lengths match by construction; realfft only fails on wrong lengths.
                    let _ = self.r2c.process_with_scratch(row, spectrum, scratch);
                    true
                },
            )
            .collect();
        let active: Vec<bool> = filled.chunks(ny).map(|p| p.contains(&true)).collect();
        let (fft, half) = (&self.forward[0], self.half);
        out.par_chunks_mut(half * ny).zip(active).for_each_init(
            || self.line_buffers(fft, ny),
            |(buffer, scratch), (plane, active)| {
                if !active || context::cancelled() {
                    return;
                }
                for x0 in (0..half).step_by(LINE_BLOCK) {
                    let b = LINE_BLOCK.min(half - x0);
                    let lines = &mut buffer[..b * ny];
                    gather(lines, ny, |y| &plane[x0 + half * y..][..b]);
                    fft.process_with_scratch(lines, scratch);
                    scatter(lines, ny, plane, x0, half);
                }
            },
        );
    }

    /// A line buffer of [`LINE_BLOCK`] lines of `len` values and `fft`'s scratch.
    fn line_buffers(
        &self,
        fft: &Arc<dyn Fft<f64>>,
        len: usize,
    ) -> (Vec<Complex<f64>>, Vec<Complex<f64>>) {
        (
            vec![ZERO; LINE_BLOCK * len],
            vec![ZERO; fft.get_inplace_scratch_len()],
        )
    }

    /// Full forward transform of the grid whose rows `fill` writes (see
    /// [`partial_transform`](Self::partial_transform)) into the slab-major `out`
    /// (`spectrum_len` values); `work` is plane-major scratch of the same length. `tick` is
    /// called once per output slab (`ny` times), likewise in the other passes (`ny` times in
    /// [`correlate_along_z`](Self::correlate_along_z), once per plane holding a requested row
    /// in [`inverse_rows`](Self::inverse_rows)).
    /// Cancellation leaves `out` unspecified (the caller checks the context).
    pub(crate) fn transform(
        &self,
        fill: impl Fn(usize, usize, &mut [f64]) -> bool + Sync,
        work: &mut [Complex<f64>],
        out: &mut [Complex<f64>],
        tick: &(impl Fn() + Sync),
    ) {
        let [_, ny, nz] = self.dims;
        let all: Vec<usize> = (0..nz).collect();
        self.xy_passes(&fill, &all, work);
        let (fft, half, work) = (&self.forward[1], self.half, &*work);
        out.par_chunks_mut(half * nz).enumerate().for_each_init(
            || self.line_buffers(fft, nz),
            |(buffer, scratch), (ky, slab)| {
                if context::cancelled() {
                    return;
                }
                tick();
                for x0 in (0..half).step_by(LINE_BLOCK) {
                    let b = LINE_BLOCK.min(half - x0);
                    let lines = &mut buffer[..b * nz];
                    gather(lines, nz, |z| &work[x0 + half * (ky + ny * z)..][..b]);
                    fft.process_with_scratch(lines, scratch);
                    scatter(lines, nz, slab, x0, half);
                }
            },
        );
    }

    /// The x and y passes of a kernel whose non-zero rows lie in the grid planes `planes`
    /// (ascending), into the plane-major `partial` ([`planes_len`](Self::planes_len) values).
    pub(crate) fn partial_transform(
        &self,
        fill: impl Fn(usize, usize, &mut [f64]) -> bool + Sync,
        planes: &[usize],
        partial: &mut [Complex<f64>],
    ) {
        self.xy_passes(&fill, planes, partial);
    }

    /// For every column: completes the kernel along z from `partial` (plane `planes[i]` scaled
    /// by `weights[i]`, other planes zero), forms `signal · conj(kernel)` (`signal` a
    /// slab-major full spectrum; a normalisation goes into the weights) and transforms it back
    /// along z into the slab-major `out`.
    pub(crate) fn correlate_along_z(
        &self,
        signal: &[Complex<f64>],
        partial: &[Complex<f64>],
        planes: &[usize],
        weights: &[f64],
        out: &mut [Complex<f64>],
        tick: &(impl Fn() + Sync),
    ) {
        let [_, ny, nz] = self.dims;
        let half = self.half;
        let (forward, inverse) = (&self.forward[1], &self.inverse[1]);
        out.par_chunks_mut(half * nz).enumerate().for_each_init(
            || {
                let (buffer, mut scratch) = self.line_buffers(forward, nz);
                scratch.resize(scratch.len().max(inverse.get_inplace_scratch_len()), ZERO);
                (buffer, scratch)
            },
            |(buffer, scratch), (ky, slab)| {
                if context::cancelled() {
                    return;
                }
                tick();
                let spectrum = &signal[half * nz * ky..half * nz * (ky + 1)];
                for x0 in (0..half).step_by(LINE_BLOCK) {
                    let b = LINE_BLOCK.min(half - x0);
                    let lines = &mut buffer[..b * nz];
                    lines.fill(ZERO);
                    for (i, (&z, &w)) in planes.iter().zip(weights).enumerate() {
                        let src = &partial[x0 + half * (ky + ny * i)..][..b];
                        for (j, &v) in src.iter().enumerate() {
                            lines[j * nz + z] = v * w;
                        }
                    }
                    forward.process_with_scratch(lines, scratch);
                    for z in 0..nz {
                        for j in 0..b {
                            let k = &mut lines[j * nz + z];
                            *k = spectrum[x0 + j + half * z] * k.conj();
                        }
                    }
                    inverse.process_with_scratch(lines, scratch);
                    scatter(lines, nz, slab, x0, half);
                }
            },
        );
    }

    /// `sample(i, row)` for each row `rows[i] = (y, z)` of the inverse transform of the
    /// slab-major `spectrum`, `row` its `nx` real values: per plane holding a requested row, the
    /// inverse y pass into a plane buffer, then the inverse x pass of the requested rows only.
    pub(crate) fn inverse_rows<T: Send>(
        &self,
        spectrum: &[Complex<f64>],
        rows: &[(usize, usize)],
        sample: impl Fn(usize, &[f64]) -> T + Sync,
        tick: &(impl Fn() + Sync),
    ) -> Vec<T> {
        let [nx, ny, nz] = self.dims;
        let half = self.half;
        let mut by_plane: Vec<Vec<usize>> = vec![Vec::new(); nz];
        for (i, &(_, z)) in rows.iter().enumerate() {
            by_plane[z].push(i);
        }
        let fft = &self.inverse[0];
        let mut samples: Vec<(usize, T)> = by_plane
            .par_iter()
            .enumerate()
            .filter(|(_, members)| !members.is_empty())
            .map_init(
                || {
                    let (lines, scratch) = self.line_buffers(fft, ny);
                    let row = (vec![ZERO; half], vec![0.0; nx], self.c2r.make_scratch_vec());
                    (lines, scratch, vec![ZERO; half * ny], row)
                },
                |(buffer, scratch, plane, (line, row, row_scratch)), (z, members)| {
                    if context::cancelled() {
                        return Vec::new();
                    }
                    tick();
                    for x0 in (0..half).step_by(LINE_BLOCK) {
                        let b = LINE_BLOCK.min(half - x0);
                        let lines = &mut buffer[..b * ny];
                        gather(lines, ny, |y| &spectrum[x0 + half * (z + nz * y)..][..b]);
                        fft.process_with_scratch(lines, scratch);
                        scatter(lines, ny, plane, x0, half);
                    }
                    members
                        .iter()
                        .map(|&i| {
                            let y = rows[i].0;
                            line.copy_from_slice(&plane[half * y..half * (y + 1)]);
                            // The spectrum of a real row has real first (and, for even nx,
                            // last) values; round-off leaves tiny imaginary parts that realfft
                            // would reject.
                            line[0].im = 0.0;
                            if nx.is_multiple_of(2) {
                                line[half - 1].im = 0.0;
                            }
                            let _ = self.c2r.process_with_scratch(line, row, row_scratch);
                            (i, sample(i, row))
                        })
                        .collect::<Vec<_>>()
                },
            )
            .flatten()
            .collect();
        samples.sort_unstable_by_key(|s| s.0);
        samples.into_iter().map(|s| s.1).collect()
    }
}

/// `lines[j·count + l] = source(l)[j]`: the block's `b = lines.len() / count` lines, line `l`
/// of each read from one contiguous run.
#[inline]
fn gather<'a>(
    lines: &mut [Complex<f64>],
    count: usize,
    source: impl Fn(usize) -> &'a [Complex<f64>],
) {
    for l in 0..count {
        for (j, &v) in source(l).iter().enumerate() {
            lines[j * count + l] = v;
        }
    }
}

/// `target[x0 + j + half·l] = lines[j·count + l]`: the block's lines written back across
/// `target`'s rows of `half` values.
#[inline]
fn scatter(
    lines: &[Complex<f64>],
    count: usize,
    target: &mut [Complex<f64>],
    x0: usize,
    half: usize,
) {
    let b = lines.len() / count;
    for l in 0..count {
        for (j, v) in target[x0 + half * l..][..b].iter_mut().enumerate() {
            *v = lines[j * count + l];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pseudo-random real grid, deterministic.
    fn grid(dims: [usize; 3], seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..dims.iter().product::<usize>())
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 33) as f64 / (1u64 << 31) as f64) - 0.5
            })
            .collect()
    }

    /// Circular correlation `Σ_d a(p + d)·b(d)` by the definition.
    fn correlate(a: &[f64], b: &[f64], dims: [usize; 3], p: [usize; 3]) -> f64 {
        let [nx, ny, nz] = dims;
        let mut s = 0.0;
        for dz in 0..nz {
            for dy in 0..ny {
                for dx in 0..nx {
                    let q = [(p[0] + dx) % nx, (p[1] + dy) % ny, (p[2] + dz) % nz];
                    s += a[q[0] + nx * (q[1] + ny * q[2])] * b[dx + nx * (dy + ny * dz)];
                }
            }
        }
        s
    }

    #[test]
    fn spectra_products_are_circular_correlations() {
        // Odd and even sizes on every axis, and a kernel with zero rows and planes.
        for dims in [[6, 5, 4], [7, 8, 9], [5, 3, 10]] {
            let fft = RealFft3::new(dims);
            let [nx, ny, nz] = dims;
            let a = grid(dims, 1);
            let mut b = grid(dims, 2);
            for (i, v) in b.iter_mut().enumerate() {
                let (y, z) = ((i / nx) % ny, i / (nx * ny));
                if y == 1 || z == 2 {
                    *v = 0.0;
                }
            }
            let fill = |g: &[f64]| {
                let g = g.to_vec();
                move |y: usize, z: usize, row: &mut [f64]| {
                    let r = &g[nx * (y + ny * z)..nx * (y + ny * z + 1)];
                    row.copy_from_slice(r);
                    r.iter().any(|&v| v != 0.0)
                }
            };
            let n = fft.spectrum_len();
            let (mut work, mut sa) = (vec![ZERO; n], vec![ZERO; n]);
            fft.transform(fill(&a), &mut work, &mut sa, &|| ());
            // The kernel's planes, one of them weighted by 2 (the plane's values halved).
            let planes: Vec<usize> = (0..nz).filter(|&z| z != 2).collect();
            let weights: Vec<f64> = planes
                .iter()
                .map(|&z| if z == 1 { 2.0 } else { 1.0 })
                .collect();
            let fill_b = fill(&b);
            let halved = |y: usize, z: usize, row: &mut [f64]| {
                let keep = fill_b(y, z, row);
                if z == 1 {
                    row.iter_mut().for_each(|v| *v *= 0.5);
                }
                keep
            };
            let mut partial = vec![ZERO; fft.planes_len(planes.len())];
            fft.partial_transform(halved, &planes, &mut partial);
            let mut product = vec![ZERO; n];
            let scale = 1.0 / (nx * ny * nz) as f64;
            let weights: Vec<f64> = weights.iter().map(|w| w * scale).collect();
            fft.correlate_along_z(&sa, &partial, &planes, &weights, &mut product, &|| ());
            let rows = [(0, 0), (ny - 1, nz - 1), (1, 2), (2, 1)];
            let out = fft.inverse_rows(&product, &rows, |_, row| row.to_vec(), &|| ());
            for (&(y, z), row) in rows.iter().zip(&out) {
                for (x, &v) in row.iter().enumerate() {
                    let exact = correlate(&a, &b, dims, [x, y, z]);
                    assert!(
                        (v - exact).abs() < 1e-12,
                        "{dims:?} {x} {y} {z}: {v} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn smooth_sizes_have_only_small_factors() {
        assert_eq!(smooth_size(0), 1);
        assert_eq!(smooth_size(7), 8);
        assert_eq!(smooth_size(337), 360);
        assert_eq!(smooth_size(121), 125);
    }
}
