//! The paper's Table 1, measured: symmetry, locality, linear precision, positive weights,
//! positive semi-definiteness and row sums of an operator's matrix.
//!
//! Dense measurements (eigenvalues) cost `O(N³)`: use small surfaces (a few thousand surfels).

use digilap::dual_mesh::DualMesh;
use digilap::error::{Error, Result};
use digilap::operators::{apply_to_vec, CsrMatrix, LaplaceOperator};
use nalgebra::{DMatrix, SymmetricEigen};
use std::collections::HashSet;

/// Measured properties of one operator (sign convention `Δ = div ∇`, so PSD means `−L ⪰ 0`).
#[derive(Clone, Debug, PartialEq)]
pub struct Properties {
    /// Operator name.
    pub name: String,
    /// `max |l_ij − l_ji| / max |l_ij|` (SYM when ≤ 1e-12).
    pub asymmetry: f64,
    /// `max |w_i l_ij − w_j l_ji| / max |w_i l_ij|`: 0 up to rounding for every operator here.
    pub weighted_asymmetry: f64,
    /// Whether every non-zero `l_ij`, `i ≠ j`, joins neighbours of the surface (LOC).
    pub local: bool,
    /// Non-zeros per row, on average.
    pub nonzeros_per_row: f64,
    /// Most negative off-diagonal entry relative to the largest entry (POS when ≥ 0).
    pub min_offdiagonal: f64,
    /// Smallest eigenvalue of `−(L + Lᵀ)/2`, relative to the largest (PSD in the paper's
    /// standard inner product when ≥ −1e-10).
    pub lambda_min: f64,
    /// Smallest eigenvalue of `−diag(w)·L` (symmetric), relative to the largest.
    pub lambda_min_weighted: f64,
    /// `max |L·1| / max |l_ii|`.
    pub row_sum: f64,
    /// Linear precision: `max |L u| / max |L q|` over the interior of a digitized plane, `u`
    /// linear and `q` quadratic on the plane (`None` when not measured).
    pub linear_precision: Option<f64>,
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0f64, |m, x| m.max(x.abs()))
}

fn smallest_eigenvalue(m: DMatrix<f64>) -> f64 {
    let eig = SymmetricEigen::new(m);
    let max = max_abs(eig.eigenvalues.iter().copied()).max(f64::MIN_POSITIVE);
    eig.eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        / max
}

/// Measures the properties of `op` on its surface; `neighbours[i]` lists the vertices sharing an
/// edge with `i` (surfel adjacency and dual-mesh edges). Fails above 6000 vertices (dense
/// eigenvalues).
pub fn measure(op: &dyn LaplaceOperator, neighbours: &[HashSet<u32>]) -> Result<Properties> {
    let n = op.len();
    if n > 6000 {
        return Err(Error::TooLarge(format!(
            "property measurement is dense (O(N³)); {n} vertices is too many (≤ 6000)"
        )));
    }
    if neighbours.len() != n {
        return Err(Error::InvalidArgument(
            "neighbour lists do not match".into(),
        ));
    }
    let csr: CsrMatrix = op.to_csr(0.0)?;
    let w = op.weights();
    let mut dense = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for k in csr.row_ptr[i]..csr.row_ptr[i + 1] {
            dense[(i, csr.cols[k] as usize)] = csr.vals[k];
        }
    }
    let scale = max_abs(dense.iter().copied()).max(f64::MIN_POSITIVE);
    let mut asym = 0.0f64;
    let mut wasym = 0.0f64;
    let mut wscale = 0.0f64;
    let mut min_off = 0.0f64;
    let mut local = true;
    for i in 0..n {
        for j in 0..n {
            let (a, b) = (dense[(i, j)], dense[(j, i)]);
            asym = asym.max((a - b).abs());
            wasym = wasym.max((w[i] * a - w[j] * b).abs());
            wscale = wscale.max((w[i] * a).abs());
            if i != j {
                min_off = min_off.min(a);
                if a != 0.0 && !neighbours[i].contains(&(j as u32)) {
                    local = false;
                }
            }
        }
    }
    let sym = -(&dense + dense.transpose()) * 0.5;
    let weighted = DMatrix::from_fn(n, n, |i, j| {
        -0.5 * (w[i] * dense[(i, j)] + w[j] * dense[(j, i)])
    });
    let ones = vec![1.0; n];
    let l1 = apply_to_vec(op, &ones)?;
    let diag = max_abs(op.diagonal().into_iter()).max(f64::MIN_POSITIVE);
    Ok(Properties {
        name: op.name().to_string(),
        asymmetry: asym / scale,
        weighted_asymmetry: wasym / wscale.max(f64::MIN_POSITIVE),
        local,
        nonzeros_per_row: dense.iter().filter(|v| **v != 0.0).count() as f64 / n as f64,
        min_offdiagonal: min_off / scale,
        lambda_min: smallest_eigenvalue(sym),
        lambda_min_weighted: smallest_eigenvalue(weighted),
        row_sum: max_abs(l1.into_iter()) / diag,
        linear_precision: None,
    })
}

/// Vertex neighbourhoods of a surface: surfel adjacency plus dual-mesh edges.
pub fn neighbourhoods(
    surface: &digilap::surface::DigitalSurface,
    mesh: &DualMesh,
) -> Vec<HashSet<u32>> {
    let mut nb: Vec<HashSet<u32>> = (0..surface.len())
        .map(|i| surface.neighbors(i).into_iter().collect())
        .collect();
    for t in mesh.triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            nb[a as usize].insert(b);
            nb[b as usize].insert(a);
        }
    }
    nb
}

/// Linear precision on a digitized plane: `max |L u| / max |L q|` over `interior` surfels for a
/// linear `u` and a quadratic `q` (values given per surfel).
pub fn linear_precision(
    op: &dyn LaplaceOperator,
    linear: &[f64],
    quadratic: &[f64],
    interior: &[usize],
) -> Result<f64> {
    let lu = apply_to_vec(op, linear)?;
    let lq = apply_to_vec(op, quadratic)?;
    let a = max_abs(interior.iter().map(|&i| lu[i]));
    let b = max_abs(interior.iter().map(|&i| lq[i])).max(f64::MIN_POSITIVE);
    Ok(a / b)
}
