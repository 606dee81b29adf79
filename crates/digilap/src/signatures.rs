//! Spectral point signatures from eigenpairs: the heat kernel signature (Sun, Ovsjanikov and
//! Guibas 2009), its scaled form, and the wave kernel signature (Aubry, Schlickewei and
//! Cremers 2011), with their standard samplings.
//!
//! With eigenpairs `(λᵢ, φᵢ)` of `(−M·L)φ = λMφ` (φ M-orthonormal, [`Eigenpairs`]), at each
//! degree of freedom `x`:
//!
//! - `HKS(x, t) = Σᵢ e^(−λᵢt) φᵢ(x)²` (length⁻²; `t` in length²): the heat kernel's diagonal,
//!   truncated at the computed pairs. Scaled: divided by the heat trace `Σᵢ e^(−λᵢt)`
//!   (dimensionless; its M-weighted sum over the surface is 1).
//! - `WKS(x, e) = Σᵢ φᵢ(x)² g(e − log λᵢ) / Σᵢ g(e − log λᵢ)` with `g(d) = exp(−d²/2σ²)`, over the
//!   pairs with `λᵢ > 0` (the constant modes have no log-energy): its M-weighted sum over the
//!   surface is exactly 1 for every energy (length⁻²·length² = 1; the values are length⁻²).
//!
//! Costs: `O(n·k)` per time or energy (`n` degrees of freedom, `k` pairs).

use crate::error::{Error, Result};
use crate::spectral::Eigenpairs;
use rayon::prelude::*;

/// Eigenvalues at most this fraction of the largest are the constant modes (zero up to the
/// solver's rounding): excluded from the WKS and from the sampling ranges.
const ZERO_FRACTION: f64 = 1e-9;

/// The positive eigenvalues' range `[λ_first, λ_max]` of `pairs` (the smallest non-zero and the
/// largest). Errors: fewer than two pairs, or none positive.
fn positive_range(pairs: &Eigenpairs) -> Result<(f64, f64)> {
    let values = pairs.values();
    let max = values.iter().copied().fold(0.0, f64::max);
    let first = values
        .iter()
        .copied()
        .find(|&l| l > ZERO_FRACTION * max)
        .filter(|&l| l < max);
    match first {
        Some(first) => Ok((first, max)),
        None => Err(Error::InvalidArgument(format!(
            "signatures need two distinct positive eigenvalues ({} pairs given)",
            values.len()
        ))),
    }
}

/// `count` heat-kernel times, geometric from `4·ln 10/λ_max` to `4·ln 10/λ_first` (length²; the
/// standard sampling: at the ends the largest, then the smallest positive mode has decayed to
/// e⁻⁴ˡⁿ¹⁰ = 10⁻⁴). `count ≥ 1` (one time: the geometric mean).
pub fn default_heat_times(pairs: &Eigenpairs, count: usize) -> Result<Vec<f64>> {
    let (first, max) = positive_range(pairs)?;
    let c = 4.0 * std::f64::consts::LN_10;
    Ok(geometric(c / max, c / first, count))
}

/// `count ≥ 1` values from `lo` to `hi`, equally spaced in `log` (one: the geometric mean).
fn geometric(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let (a, b) = (lo.ln(), hi.ln());
    match count {
        0 => Vec::new(),
        1 => vec![((a + b) / 2.0).exp()],
        _ => (0..count)
            .map(|i| (a + (b - a) * i as f64 / (count - 1) as f64).exp())
            .collect(),
    }
}

/// The heat kernel signature at each of `times` (length², finite and > 0): one vector of
/// `n` values (length⁻²) per time; `scaled` divides each by the heat trace `Σᵢ e^(−λᵢt)`.
/// Errors: a bad time, no pairs.
pub fn heat_kernel_signature(
    pairs: &Eigenpairs,
    times: &[f64],
    scaled: bool,
) -> Result<Vec<Vec<f64>>> {
    if pairs.is_empty() {
        return Err(Error::InvalidArgument("no eigenpairs".into()));
    }
    if let Some(t) = times.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(Error::InvalidArgument(format!(
            "heat kernel time {t} must be finite and > 0"
        )));
    }
    times
        .par_iter()
        .map(|&t| {
            crate::context::check()?;
            let weights: Vec<f64> = pairs.values().iter().map(|l| (-l * t).exp()).collect();
            let trace: f64 = weights.iter().sum();
            let scale = if scaled { 1.0 / trace } else { 1.0 };
            Ok(weighted_squares(pairs, &weights, scale))
        })
        .collect()
}

/// `count` wave-kernel energies (log λ) and the band width σ: σ = 7·(log λ_max − log λ_first)/count,
/// the energies linear from `log λ_first + s` to `log λ_max − s` with `s = 2σ` (the standard
/// sampling), `s` capped at a quarter of the log range so that fewer than 56 energies still
/// increase inside it. `count ≥ 1` (one: the middle). Errors: fewer than two distinct positive
/// eigenvalues.
pub fn default_wave_energies(pairs: &Eigenpairs, count: usize) -> Result<(Vec<f64>, f64)> {
    if count == 0 {
        return Err(Error::InvalidArgument("at least one energy".into()));
    }
    let (first, max) = positive_range(pairs)?;
    let (lo, hi) = (first.ln(), max.ln());
    let sigma = 7.0 * (hi - lo) / count as f64;
    let shrink = (2.0 * sigma).min((hi - lo) / 4.0);
    let (a, b) = (lo + shrink, hi - shrink);
    let energies = match count {
        1 => vec![(lo + hi) / 2.0],
        _ => (0..count)
            .map(|i| a + (b - a) * i as f64 / (count - 1) as f64)
            .collect(),
    };
    Ok((energies, sigma))
}

/// The wave kernel signature at each of `energies` (log-eigenvalue units, finite) with band
/// width `sigma` (finite, > 0): one vector of `n` values per energy, normalized so that
/// `Σₓ Mₓ·WKS(x, e) = 1`. Errors: bad energies or σ, no positive eigenvalue, or an energy so
/// far from every `log λᵢ` that all its weights underflow.
pub fn wave_kernel_signature(
    pairs: &Eigenpairs,
    energies: &[f64],
    sigma: f64,
) -> Result<Vec<Vec<f64>>> {
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "wave kernel σ {sigma} must be finite and > 0"
        )));
    }
    if let Some(e) = energies.iter().find(|e| !e.is_finite()) {
        return Err(Error::InvalidArgument(format!("energy {e} is not finite")));
    }
    let max = pairs.values().iter().copied().fold(0.0, f64::max);
    let logs: Vec<Option<f64>> = pairs
        .values()
        .iter()
        .map(|&l| (l > ZERO_FRACTION * max).then(|| l.ln()))
        .collect();
    if logs.iter().all(Option::is_none) {
        return Err(Error::InvalidArgument(
            "the wave kernel signature needs a positive eigenvalue".into(),
        ));
    }
    energies
        .par_iter()
        .map(|&e| {
            crate::context::check()?;
            let weights: Vec<f64> = logs
                .iter()
                .map(|log| {
                    log.map_or(0.0, |log| {
                        (-(e - log).powi(2) / (2.0 * sigma * sigma)).exp()
                    })
                })
                .collect();
            let total: f64 = weights.iter().sum();
            if total.is_nan() || total <= 0.0 {
                return Err(Error::InvalidArgument(format!(
                    "energy {e} is too far from every log-eigenvalue for σ = {sigma}"
                )));
            }
            Ok(weighted_squares(pairs, &weights, 1.0 / total))
        })
        .collect()
}

/// `scale·Σᵢ wᵢ φᵢ(x)²` at every degree of freedom.
fn weighted_squares(pairs: &Eigenpairs, weights: &[f64], scale: f64) -> Vec<f64> {
    let mut out = vec![0.0; pairs.dimension()];
    for (i, &w) in weights.iter().enumerate() {
        if w == 0.0 {
            continue;
        }
        for (o, x) in out.iter_mut().zip(pairs.vector(i)) {
            *o += w * x * x;
        }
    }
    for o in &mut out {
        *o *= scale;
    }
    out
}
