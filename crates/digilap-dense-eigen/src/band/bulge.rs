//! Stage 2: bulge chasing from band to tridiagonal, on band storage.

use super::*;

/// Number of stage-2 reflector slots per sweep (`⌈(n − 1)/b⌉`).
pub fn slots_per_sweep(n: usize, b: usize) -> usize {
    (n.saturating_sub(1)).div_ceil(b)
}

/// Where sweep `i`'s reflectors live: the strict upper triangle of column `n − 1 − i`
/// (`n − 1 − i` entries, exactly the rows `i+1 … n−1` the sweep's reflectors tile).
pub(super) fn sweep_offset(n: usize, i: usize) -> usize {
    (n - 1 - i) * n
}

/// Band storage: `B[r, c]` for `0 ≤ r − c < 2b` at `r + c·(2b − 1)`.
pub(super) struct Band {
    pub(super) data: Vec<f64>,
    pub(super) ld: usize,
}

impl Band {
    #[inline(always)]
    pub(super) fn at(&self, r: usize, c: usize) -> usize {
        r + c * self.ld
    }
}

/// Stage 2: reduces the band matrix left in `a` by [`reduce_to_band`] (half-bandwidth `b`) to
/// the tridiagonal `T = Q₂ᵀ B Q₂` (`diag`, length `n`; `sub`, length `n`, last entry 0).
///
/// The reflectors of `Q₂` go to the strict upper triangle of `a` (sweep `i` in column
/// `n − 1 − i`, reflector `(i, k)` at offset `k·b`, unit first entry stored), their
/// `1/τ` (0 for an identity) to `scales[i·slots + k]` with `slots` = [`slots_per_sweep`]; the
/// band part of `a` is left unchanged. `Q₂ = ∏ᵢ ∏ₖ H_(i,k)` in sweep order.
/// Cost: `≈ 6b·n²` flops, single-threaded, on `2b·n` doubles of band storage.
pub fn band_to_tridiagonal(
    a: &mut [f64],
    n: usize,
    b: usize,
    diag: &mut [f64],
    sub: &mut [f64],
    scales: &mut [f64],
) -> Result<()> {
    assert!(b >= 1 && b < n, "bandwidth {b} for n = {n}");
    let slots = slots_per_sweep(n, b);
    assert_eq!(scales.len(), n * slots, "scale buffer");
    assert!(diag.len() == n && sub.len() == n, "tridiagonal buffers");
    let ld = 2 * b - 1;
    let mut band = Band {
        data: try_zeroed_f64(n * 2 * b)?,
        ld,
    };
    for c in 0..n {
        let end = (c + b + 1).min(n);
        let at = band.at(c, c);
        band.data[at..at + end - c].copy_from_slice(&a[c * n + c..c * n + end]);
    }
    scales.fill(0.0);
    let mut w = vec![0.0; b];
    let mut yv = vec![0.0; b];
    let mut v = vec![0.0; b];
    let mut vnext = vec![0.0; b];
    for i in 0..n.saturating_sub(2) {
        if i % 64 == 0 {
            crate::monitor::check()?;
            crate::monitor::report(i as f64 / n as f64);
        }
        let mut s = i + 1;
        let mut e = (i + b).min(n - 1);
        let seg = sweep_offset(n, i);
        // The reflector that annihilates column i below its subdiagonal.
        let mut len = e - s + 1;
        let at = band.at(s, i);
        let mut scale = reflector(&mut band.data, at, len, &mut v);
        let mut k = 0;
        loop {
            scales[i * slots + k] = scale;
            a[seg + k * b..seg + k * b + len].copy_from_slice(&v[..len]);
            if scale != 0.0 {
                two_sided(&mut band, s, len, &v[..len], scale, &mut w);
            }
            let o0 = e + 1;
            if o0 >= n {
                break;
            }
            let o1 = (e + b).min(n - 1);
            let rows = o1 - o0 + 1;
            // O = B[o0..=o1, s..=e] ← O H.
            if scale != 0.0 {
                let y = &mut yv[..rows];
                y.fill(0.0);
                for (q, &vq) in v[..len].iter().enumerate() {
                    let at = band.at(o0, s + q);
                    axpy(vq, &band.data[at..at + rows], y);
                }
                for (q, &vq) in v[..len].iter().enumerate() {
                    let at = band.at(o0, s + q);
                    axpy(-vq * scale, y, &mut band.data[at..at + rows]);
                }
            }
            // The next reflector annihilates the bulge's first column, then acts on the rest
            // of the bulge from the left.
            let at = band.at(o0, s);
            let next = reflector(&mut band.data, at, rows, &mut vnext);
            if next != 0.0 {
                for c in s + 1..=e {
                    let at = band.at(o0, c);
                    let col = &mut band.data[at..at + rows];
                    let d = dot(&vnext[..rows], col) * next;
                    axpy(-d, &vnext[..rows], col);
                }
            }
            std::mem::swap(&mut v, &mut vnext);
            scale = next;
            s = o0;
            e = o1;
            len = rows;
            k += 1;
        }
    }
    for c in 0..n {
        diag[c] = band.data[band.at(c, c)];
        sub[c] = if c + 1 < n {
            band.data[band.at(c + 1, c)]
        } else {
            0.0
        };
    }
    Ok(())
}

/// Householder reflector of the `len` band entries starting at `at` (one column): on return
/// the column is `(β, 0, …, 0)`, `v = (1, essential…)` and the result is `1/τ` (0 when the
/// reflector is the identity, including `len = 1`).
pub(super) fn reflector(data: &mut [f64], at: usize, len: usize, v: &mut [f64]) -> f64 {
    v[0] = 1.0;
    if len < 2 {
        return 0.0;
    }
    let (head, tail) = data[at..at + len].split_first_mut().unwrap();
    let info = householder::make_householder_in_place(head, ColMut::from_slice_mut(tail));
    v[1..len].copy_from_slice(tail);
    tail.fill(0.0);
    if info.tau.is_finite() {
        1.0 / info.tau
    } else {
        0.0
    }
}

/// `D ← H D H` for the symmetric diagonal block `D = B[s..s+l, s..s+l]` (lower triangle in
/// band storage) and `H = I − σ v vᵀ`.
pub(super) fn two_sided(band: &mut Band, s: usize, l: usize, v: &[f64], sigma: f64, w: &mut [f64]) {
    let w = &mut w[..l];
    w.fill(0.0);
    for c in 0..l {
        let at = band.at(s + c, s + c);
        let col = &band.data[at..at + l - c];
        w[c] += col[0] * v[c] + dot(&col[1..], &v[c + 1..]);
        axpy(v[c], &col[1..], &mut w[c + 1..]);
    }
    // w ← σ w − ½ σ² (wᵀv) v, then D −= v wᵀ + w vᵀ.
    w.iter_mut().for_each(|x| *x *= sigma);
    let alpha = -0.5 * sigma * dot(w, v);
    axpy(alpha, v, w);
    for c in 0..l {
        let at = band.at(s + c, s + c);
        let col = &mut band.data[at..at + l - c];
        let (wc, vc) = (w[c], v[c]);
        for ((o, &vr), &wr) in col.iter_mut().zip(&v[c..]).zip(&w[c..]) {
            *o -= vr * wc + wr * vc;
        }
    }
}

#[inline]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    super::super::dot(a, b)
}

#[inline]
pub(super) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (o, &xi) in y.iter_mut().zip(x) {
        *o += alpha * xi;
    }
}
