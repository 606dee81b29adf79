//! Ball moments by FFT: each moment `Σ_{d ∈ B} I(o + d)·d^α` is a correlation of the volume's
//! indicator `I` with the ball monomial `B(d)·d^α`, for the ten monomials of degree ≤ 2, so all
//! balls of one centre parity cost ten correlations on a periodic grid, whatever their number.
//!
//! **Exactness.** The moments are integers below `2^53`, so each FFT value is rounded to the
//! nearest integer; the transforms' round-off (observed `≈ 1e-5` at `r = 77` voxels) is far
//! below one half. Every rounded value is checked to lie within [`ROUNDING_LIMIT`] of an
//! integer, and the caller compares a sample of balls with the exact row sums; either check
//! failing sends the caller back to the exact path, so the result is bit for bit that of the
//! exact path or the exact path itself.
//!
//! **Grid.** Along each axis `N ≥ n + reach + 1` (no ball wraps around onto the volume, even
//! one centred on an outer voxel just outside it; those centres are taken modulo `N`) and
//! `N ≥ 2·reach + 1` (the ball's offsets are distinct modulo `N`), rounded up to a size with
//! factors 2, 3, 5. Memory: two spectra of `16·(N_x/2 + 1)·N_y·N_z` bytes and the kernel's partial
//! transform on the ball's `2·reach + 1` planes.

use super::{BallRows, BallShape, Moments};
use crate::context;
use crate::context::try_filled;
use crate::error::Result;
use crate::numeric::fft3::{smooth_size, RealFft3};
use crate::volume::Volume;
use rustfft::num_complex::Complex;

const ZERO: Complex<f64> = Complex::new(0.0, 0.0);

/// `(a, b)` and the channels `(c, moment)` it serves.
type XyMonomial = ([u32; 2], &'static [(u32, usize)]);

/// The monomials `dx^a·dy^b·dz^c` of the moments, grouped by `(a, b)`: the x and y passes of
/// `B(d)·dx^a·dy^b` serve every `c` (plane `dz` weighted by `dz^c`). Each entry: `(a, b)` and
/// its channels `(c, moment)`, moments numbered count, x, y, z, xx, xy, xz, yy, yz, zz.
const MONOMIALS: [XyMonomial; 6] = [
    ([0, 0], &[(0, 0), (1, 3), (2, 9)]),
    ([1, 0], &[(0, 1), (1, 6)]),
    ([0, 1], &[(0, 2), (1, 8)]),
    ([2, 0], &[(0, 4)]),
    ([1, 1], &[(0, 5)]),
    ([0, 2], &[(0, 7)]),
];

/// Largest accepted distance of an FFT value from the integer it is rounded to.
pub(super) const ROUNDING_LIMIT: f64 = 1.0 / 32.0;

/// The periodic grid of the correlations for a volume of `dims` voxels and a ball of `reach`.
pub(super) fn grid_dims(dims: [usize; 3], reach: [i64; 3]) -> [usize; 3] {
    [0, 1, 2].map(|a| {
        let r = reach[a].max(0) as usize;
        smooth_size((dims[a] + r + 1).max(2 * r + 1))
    })
}

/// Bytes of the two spectra on `grid` (the indicator's and a product) and of the kernel's
/// partial transform on the `2·reach + 1` planes of the ball.
pub(super) fn working_bytes(grid: [usize; 3], reach: i64) -> u64 {
    let plane = 16 * (grid[0] / 2 + 1) as u64 * grid[1] as u64;
    plane * (2 * grid[2] as u64 + (2 * reach as u64 + 1).min(grid[2] as u64))
}

/// The estimated cost of the FFT path in units of `N·log₂N` (`N` the grid points) for
/// `parities` distinct centre parities: the indicator's transform, then per parity six partial
/// kernel transforms (x and y passes on the ball's planes) and ten correlations (two z passes,
/// the inverse y pass and the x pass of the rows holding centres), measured at about 1.2
/// transforms each.
pub(super) fn cost_units(grid: [usize; 3], parities: usize) -> f64 {
    let n = grid.iter().map(|&g| g as f64).product::<f64>();
    n * n.log2() * (1.0 + parities as f64 * (6.0 * 0.3 + 10.0 * 1.2))
}

/// `px + 2·py + 4·pz` for the parities of a doubled centre stored `[z, y, x]`.
pub(super) fn parity_index(zyx: &[i64; 3]) -> i64 {
    zyx[2].rem_euclid(2) + 2 * zyx[1].rem_euclid(2) + 4 * zyx[0].rem_euclid(2)
}

/// Stores moment number `channel` (count, x, y, z, xx, xy, xz, yy, yz, zz) of `m`.
fn set_moment(m: &mut Moments, channel: usize, v: i64) {
    match channel {
        0 => m.count = v,
        1..=3 => m.first[channel - 1] = v,
        _ => {
            let (i, j) = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)][channel - 4];
            m.second[i][j] = v;
            m.second[j][i] = v;
        }
    }
}

/// `d^e` for small exponents, exact in `f64`.
fn power(d: i64, e: u32) -> f64 {
    (d as f64).powi(e as i32)
}

/// Offset `d ∈ (−N/2, N/2]` of grid index `i` on a periodic axis of `n` points.
fn offset(i: usize, n: usize) -> i64 {
    if i <= n / 2 {
        i as i64
    } else {
        i as i64 - n as i64
    }
}

/// Moments relative to `floor(c/2)` of the inside voxels of the balls at doubled local centres
/// `centres` (stored `[z, y, x]`, sorted, distinct). `None` when a value is not within
/// [`ROUNDING_LIMIT`] of an integer.
pub(super) fn ball_moments(
    volume: &Volume,
    shape: &BallShape,
    centres: &[[i64; 3]],
) -> Result<Option<Vec<Moments>>> {
    let reach = shape.reach();
    let [vx, vy, vz] = volume.dims();
    let grid = grid_dims([vx, vy, vz], reach);
    context::reserve(working_bytes(grid, reach[2]), "the II moments' FFT spectra")?;
    let fft = RealFft3::new(grid);
    let len = fft.spectrum_len();
    // The ball's planes on the periodic z axis, ascending, with their offsets dz.
    let mut planes: Vec<(usize, i64)> = (-reach[2]..=reach[2])
        .map(|dz| (dz.rem_euclid(grid[2] as i64) as usize, dz))
        .collect();
    planes.sort_unstable();
    let plane_index: Vec<usize> = planes.iter().map(|p| p.0).collect();
    let what = "an FFT spectrum";
    let mut indicator = try_filled(len, ZERO, what)?;
    let mut product = try_filled(len, ZERO, what)?;
    let mut partial = try_filled(fft.planes_len(planes.len()), ZERO, what)?;
    // Progress per slab or plane of each pass: the indicator's z pass, then per parity ten
    // correlations (z slabs, then the planes holding centres).
    let groups = (0..8)
        .filter(|&p| centres.iter().any(|c| parity_index(c) == p))
        .count();
    let progress = context::Counter::new(grid[1] * (1 + 10 * groups) + grid[2] * 10 * groups);
    let tick = || {
        progress.add(1);
    };
    let voxels = volume.data();
    fft.transform(
        |y, z, row| {
            if y >= vy || z >= vz {
                return false;
            }
            let start = vx * (y + vy * z);
            let mut any = false;
            for (r, &v) in row.iter_mut().zip(&voxels[start..start + vx]) {
                if v != 0 {
                    *r = 1.0;
                    any = true;
                }
            }
            any
        },
        &mut product,
        &mut indicator,
        &tick,
    );
    context::check()?;
    let scale = 1.0 / grid.iter().map(|&g| g as f64).product::<f64>();
    let mut moments = vec![Moments::default(); centres.len()];
    for parity in 0..8i64 {
        let p = [parity & 1, (parity >> 1) & 1, (parity >> 2) & 1];
        // Members of this parity, in (z, y, x) order of their origins `floor(c/2)`.
        let members: Vec<usize> = (0..centres.len())
            .filter(|&i| parity_index(&centres[i]) == parity)
            .collect();
        if members.is_empty() {
            continue;
        }
        // Outer voxels may lie one voxel outside the volume: indices modulo the grid.
        let origin = |i: usize| {
            [0, 1, 2].map(|a| centres[i][2 - a].div_euclid(2).rem_euclid(grid[a] as i64))
        };
        // The grid rows holding origins, and each row's members `bounds[r]..bounds[r + 1]`.
        let mut rows: Vec<(usize, usize)> = Vec::new();
        let mut bounds = Vec::new();
        for (k, &i) in members.iter().enumerate() {
            let o = origin(i);
            let row = (o[1] as usize, o[2] as usize);
            if rows.last() != Some(&row) {
                rows.push(row);
                bounds.push(k);
            }
        }
        bounds.push(members.len());
        let ball = BallRows::new(shape, p);
        // The ball's x-range per (dy, dz) offset.
        let side = [1, 2].map(|a| (2 * reach[a] + 1) as usize);
        let mut extent: Vec<Option<(i64, i64)>> = vec![None; side[0] * side[1]];
        for &(dz, first, end) in &ball.planes {
            for &[dy, lo, hi] in &ball.rows[first..end] {
                let cell = (i64::from(dy) + reach[1]) as usize
                    + side[0] * (i64::from(dz) + reach[2]) as usize;
                extent[cell] = Some((i64::from(lo), i64::from(hi)));
            }
        }
        let dz_of = |z: usize| offset(z, grid[2]);
        for &([a, b], channels) in &MONOMIALS {
            fft.partial_transform(
                |y, z, row| {
                    let (dy, dz) = (offset(y, grid[1]), dz_of(z));
                    if dy.abs() > reach[1] || dz.abs() > reach[2] {
                        return false;
                    }
                    let cell = (dy + reach[1]) as usize + side[0] * (dz + reach[2]) as usize;
                    let Some((lo, hi)) = extent[cell] else {
                        return false;
                    };
                    let factor = power(dy, b);
                    for dx in lo..=hi {
                        row[dx.rem_euclid(grid[0] as i64) as usize] = power(dx, a) * factor;
                    }
                    true
                },
                &plane_index,
                &mut partial,
            );
            context::check()?;
            for &(c, channel) in channels {
                // dz^c times the inverse transform's normalisation 1/N.
                let weights: Vec<f64> =
                    planes.iter().map(|&(_, dz)| power(dz, c) * scale).collect();
                fft.correlate_along_z(
                    &indicator,
                    &partial,
                    &plane_index,
                    &weights,
                    &mut product,
                    &tick,
                );
                context::check()?;
                let samples = fft.inverse_rows(
                    &product,
                    &rows,
                    |r, row| {
                        let mut worst = 0.0f64;
                        let values: Vec<i64> = members[bounds[r]..bounds[r + 1]]
                            .iter()
                            .map(|&i| {
                                let v = row[origin(i)[0] as usize];
                                let rounded = v.round();
                                let miss = (v - rounded).abs();
                                // A NaN is kept (f64::max would drop it).
                                if miss.is_nan() || miss > worst {
                                    worst = miss;
                                }
                                rounded as i64
                            })
                            .collect();
                        (values, worst)
                    },
                    &tick,
                );
                context::check()?;
                let mut k = 0;
                for (values, worst) in samples {
                    // NaN fails too.
                    if worst.is_nan() || worst > ROUNDING_LIMIT {
                        return Ok(None);
                    }
                    for v in values {
                        set_moment(&mut moments[members[k]], channel, v);
                        k += 1;
                    }
                }
            }
        }
    }
    Ok(Some(moments))
}
