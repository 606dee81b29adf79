//! Discrete Laplace–Beltrami operators on digital surfaces and their dual meshes.
//!
//! **Sign convention (all operators):** `L` approximates `Δ = div ∇`, negative semi-definite on
//! the continuous side: `L·1 = 0`, and for the positive-weight operators off-diagonal entries are
//! ≥ 0 and the diagonal ≤ 0. Every operator comes with a weight vector `w` (unit weights, vertex
//! areas or surfel measures) such that `diag(w)·L` is symmetric, i.e. `L` is self-adjoint for the
//! inner product `⟨u, v⟩_w = Σ w_i u_i v_i`, and `−diag(w)·L` is positive semi-definite for the
//! positive-weight operators.
//!
//! | operator | acts on | size | sparsity | POS |
//! |---|---|---|---|---|
//! | [`Combinatorial`] (`combi`, eq. 2) | surfels, surfel adjacency | N | 5 per row | yes |
//! | [`Cotan`] (`cotan`, eq. 4) | dual-mesh vertices | N | ~7 per row | no (obtuse angles) |
//! | [`KernelOperator`] `mesh` (eq. 9) | dual-mesh vertices, vertex areas | N | dense | yes |
//! | [`KernelOperator`] `mesh-projected` | vertices projected on the shape | N | dense | yes |
//! | [`KernelOperator`] `heat` (`L_h^*`, eqs. 10–11) | surfel centroids, measures μ | N | dense | yes |
//! | [`Extrapolated`] `heat-extrapolated` (`2L_{t/2} − L_t`) | as `heat` | N | dense | no |
//! | [`MeanValue`] `mean-value` (Floater) | dual-mesh vertices | N | ~7 per row | yes (not self-adjoint) |
//! | [`IntrinsicDelaunay`] `intrinsic-delaunay` | dual-mesh vertices, intrinsic areas | N | ~7 per row | yes |
//! | [`Polygonal`] `polygonal` (corrected normals) | **pointels**, lumped quad areas | P | ~9 per row | no |
//!
//! Every operator but `mean-value` is self-adjoint for its weights. `polygonal` is the one whose
//! degrees of freedom are not the surfels: [`LaplaceOperator::points`] gives their positions.

mod combinatorial;
mod cotan;
mod csr;
mod extrapolated;
mod fem;
mod intrinsic_delaunay;
mod kernel;
mod kinds;
mod mean_value;
mod polygonal;
mod scaled;
mod stiffness;

pub(crate) use crate::mesh::vertex_areas;
pub use crate::mesh::VertexArea;
pub use combinatorial::Combinatorial;
pub(crate) use cotan::check_indices as check_triangle_indices;
pub use cotan::Cotan;
pub use csr::{write_mass_matrix_market, CsrMatrix};
pub use extrapolated::Extrapolated;
pub use fem::{LinearFem, MassMatrix};
pub use intrinsic_delaunay::IntrinsicDelaunay;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub use kernel::StrategyTiming;
pub use kernel::{EvaluationMethod, KernelEvaluation, KernelOperator};
pub use kinds::{
    build_mesh_operator, build_operator, mesh_length_scale, mesh_object_scale, OperatorInputs,
    OperatorKind, OperatorOptions,
};
pub use mean_value::MeanValue;
pub use polygonal::{Polygonal, DEFAULT_LAMBDA as POLYGONAL_DEFAULT_LAMBDA};
pub use scaled::Scaled;

use crate::error::{Error, Result};

#[cfg(test)]
mod tests;

/// The common interface of every Laplace–Beltrami operator (sign: `Δ = div ∇`, `L·1 = 0`).
pub trait LaplaceOperator: Send + Sync {
    /// Short name ([`OperatorKind::name`]: `combi`, `cotan`, …, `polygonal`).
    fn name(&self) -> &str;

    /// Parameters as text, e.g. `t=0.029240,evaluation=exact`.
    fn parameters(&self) -> String;

    /// Size `n` of the (square) operator.
    fn len(&self) -> usize;

    /// Whether the operator is empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `out = L·u`. Both slices must have length `n` and `u` must be finite. Parallel.
    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()>;

    /// [`apply`](Self::apply) to several vectors at once: `u` and `out` hold `count` vectors
    /// column-major (vector `j` at `j·n..(j + 1)·n`), `count = u.len()/n`. Each result equals
    /// its single application (same tolerance; for the lattice passes the same bits). The
    /// default applies them one by one; the kernel operators' separable lattice passes share
    /// their walk across the vectors (a block of 12 costs a fraction of 12 applications).
    fn apply_block(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.len();
        check_block(n, u, out)?;
        if n == 0 {
            return Ok(());
        }
        for (u, out) in u.chunks_exact(n).zip(out.chunks_exact_mut(n)) {
            self.apply(u, out)?;
        }
        Ok(())
    }

    /// The diagonal of `L` (≤ 0 for positive-weight operators).
    fn diagonal(&self) -> Vec<f64>;

    /// The weights `w` with `diag(w)·L` symmetric (units: area, or 1 for `combi`).
    fn weights(&self) -> &[f64];

    /// `L` as a sparse matrix. Sparse operators are exact; kernel operators keep the entries
    /// whose kernel factor `exp(−d²/4t)` is ≥ `drop_tolerance` (0 keeps all) and set the
    /// diagonal to minus the kept off-diagonals, so that rows still sum to zero.
    fn to_csr(&self, drop_tolerance: f64) -> Result<CsrMatrix>;

    /// The lower triangle, column-major `n × n` (entry `(r, c)`, `r ≥ c`, at `c·n + r`; the strict
    /// upper triangle is 0), of the symmetric form `S = −W^{1/2} L W^{−1/2}` (`W = diag(w)`,
    /// positive weights): `S` is positive semi-definite with the eigenvalues of `−L`. Entries
    /// as in [`to_csr`](Self::to_csr) with `drop_tolerance`. `O(n²)` time and `8n²` bytes.
    /// The default goes through [`to_csr`](Self::to_csr) and averages `S_ij` with its mirror
    /// (equal in exact arithmetic).
    fn symmetric_dense_lower(&self, drop_tolerance: f64) -> Result<Vec<f64>> {
        let n = self.len();
        let sqrt_w = positive_sqrt_weights(self.weights())?;
        let csr = self.to_csr(drop_tolerance)?;
        let mut s = crate::context::try_zeroed_f64(n * n)?;
        for i in 0..n {
            for p in csr.row_ptr[i]..csr.row_ptr[i + 1] {
                let j = csr.cols[p] as usize;
                let v = -sqrt_w[i] / sqrt_w[j] * csr.vals[p];
                let (r, c) = if i >= j { (i, j) } else { (j, i) };
                s[c * n + r] += if i == j { v } else { 0.5 * v };
            }
        }
        Ok(s)
    }

    /// Whether the matrix has `O(n)` entries (`combi`, `cotan`, …): sparse factorisations pay
    /// off.
    fn is_sparse(&self) -> bool {
        false
    }

    /// Whether `diag(w)·L` is symmetric for [`weights`](Self::weights) (true for every kind but
    /// `mean-value`). The eigensolver, heat steps and geodesics need it and refuse an operator
    /// without it.
    fn is_self_adjoint(&self) -> bool {
        true
    }

    /// The positions (world, length units) of the degrees of freedom when they are not the
    /// surfels or the caller's mesh vertices: `Some` for `polygonal` (pointels), `None` (the
    /// default) when entry `i` is surfel (or vertex) `i`. Functions are sampled, and results
    /// read, at these points.
    fn points(&self) -> Option<&[[f64; 3]]> {
        None
    }

    /// A cheaper operator `L̃` for iterative methods that tolerate a small operator error (the
    /// eigensolver, whose residual target bounds the error it can absorb): same size and
    /// weights, with `‖S̃ − S‖₂ ≤ accuracy·‖S‖₂` on the symmetric forms
    /// `S = −W^{1/2} L W^{−1/2}`, verified when it is built (not estimated). `None` when the
    /// operator has none that pays — the default; the kernel operators on the lattice passes
    /// have one (a larger factor cut). Applying `L̃` skips the per-application tolerance check:
    /// its bound holds for every vector.
    fn approximation(&self, _accuracy: f64) -> Result<Option<Box<dyn LaplaceOperator>>> {
        Ok(None)
    }

    /// The heat operator `L_t` behind this operator, for the heat method: the `heat` operator
    /// itself, or the `t` operator of `heat-extrapolated`; `None` for the other kinds.
    fn heat_kernel(&self) -> Option<&KernelOperator> {
        None
    }

    /// The heat operator at `t/2` of `heat-extrapolated` (with [`heat_kernel`](Self::heat_kernel)
    /// at `t`, what the extrapolated heat method combines); `None` for the other kinds.
    fn half_time_kernel(&self) -> Option<&KernelOperator> {
        None
    }
}

/// The error of a symmetric-form request on an operator that is not self-adjoint.
pub(crate) fn not_self_adjoint(name: &str) -> Error {
    Error::InvalidArgument(format!(
        "operator '{name}' is not self-adjoint (no weights make diag(w)·L symmetric): it has no \
         symmetric form, eigenpairs, heat steps or geodesics"
    ))
}

/// Refuses an operator that is not self-adjoint, for the methods that need `diag(w)·L`
/// symmetric.
pub(crate) fn ensure_self_adjoint(op: &dyn LaplaceOperator) -> Result<()> {
    if op.is_self_adjoint() {
        Ok(())
    } else {
        Err(not_self_adjoint(op.name()))
    }
}

/// `√w` of positive, finite weights (an error names the first bad one).
pub(crate) fn positive_sqrt_weights(w: &[f64]) -> Result<Vec<f64>> {
    match w.iter().position(|&v| !(v > 0.0 && v.is_finite())) {
        Some(i) => Err(crate::error::Error::InvalidArgument(format!(
            "weight {i} is {}: the symmetric form needs positive weights",
            w[i]
        ))),
        None => Ok(w.iter().map(|v| v.sqrt()).collect()),
    }
}

/// Checks the lengths and finiteness of an `apply` call.
pub(crate) fn check_apply(n: usize, u: &[f64], out: &[f64]) -> Result<()> {
    if u.len() != n || out.len() != n {
        return Err(Error::InvalidArgument(format!(
            "operator of size {n} applied to a vector of length {} into one of length {}",
            u.len(),
            out.len()
        )));
    }
    finite_input(n, u)
}

/// The checks of [`check_apply`] for a column-major block: equal lengths, a multiple of `n`,
/// finite values.
pub(crate) fn check_block(n: usize, u: &[f64], out: &[f64]) -> Result<()> {
    if u.len() != out.len() || !u.len().is_multiple_of(n) {
        return Err(Error::InvalidArgument(format!(
            "operator of size {n} applied to a block of length {} into one of length {}",
            u.len(),
            out.len()
        )));
    }
    finite_input(n, u)
}

/// An error naming the first non-finite input value (and its vector, in a block of several).
fn finite_input(n: usize, u: &[f64]) -> Result<()> {
    match u.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) if u.len() <= n => Err(Error::InvalidArgument(format!(
            "input value {i} is {} (not finite)",
            u[i]
        ))),
        Some(i) => Err(Error::InvalidArgument(format!(
            "input value {} of vector {} is {} (not finite)",
            i % n,
            i / n,
            u[i]
        ))),
    }
}

/// `L·u` into a new vector.
pub fn apply_to_vec(op: &dyn LaplaceOperator, u: &[f64]) -> Result<Vec<f64>> {
    let mut out = vec![0.0; op.len()];
    op.apply(u, &mut out)?;
    Ok(out)
}

/// The kernel time `t` of the heat operators (squared length units), from the grid step `h` and
/// the object's length scale `ℓ` ([`DigitalSurface::length_scale`](crate::DigitalSurface::length_scale)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KernelTime {
    /// The default: the paper's rule made dimensionless, `t = 0.1·ℓ²·(h/ℓ)^{1/3}`. The same object
    /// at another resolution or in other units gets the same operator up to scaling; it is the
    /// paper's `0.1·h^{1/3}` for an object of unit size (ℓ = 1).
    Auto,
    /// `t = 0.1·h^{1/3}` (paper, section 4), which assumes an object of unit size: on a volume
    /// read with h = 1 it gives 0.1 voxel², a kernel narrower than a voxel.
    Paper,
    /// `t = 0.1·h^{2/3}` (DGtal's `heatLaplace` example; same assumption).
    Dgtal,
    /// An explicit `t > 0`.
    Value(f64),
}

impl KernelTime {
    /// The value of `t` at grid step `h` for an object of length scale `length` (both > 0;
    /// `length` is read by [`Auto`](KernelTime::Auto) only).
    pub fn at(self, h: f64, length: f64) -> Result<f64> {
        let t = match self {
            KernelTime::Auto => {
                let length = crate::error::ensure_positive("length scale", length)?;
                0.1 * length * length * (h / length).cbrt()
            }
            KernelTime::Paper => 0.1 * h.cbrt(),
            KernelTime::Dgtal => 0.1 * h.powf(2.0 / 3.0),
            KernelTime::Value(t) => t,
        };
        crate::error::ensure_positive("kernel time t", t)
    }
}

/// `auto`, `paper`, `dgtal` or the value: the text [`FromStr`](std::str::FromStr) reads back.
impl std::fmt::Display for KernelTime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KernelTime::Auto => f.write_str("auto"),
            KernelTime::Paper => f.write_str("paper"),
            KernelTime::Dgtal => f.write_str("dgtal"),
            KernelTime::Value(t) => write!(f, "{t}"),
        }
    }
}

impl std::str::FromStr for KernelTime {
    type Err = Error;
    fn from_str(s: &str) -> Result<KernelTime> {
        match s {
            "auto" => Ok(KernelTime::Auto),
            "paper" => Ok(KernelTime::Paper),
            "dgtal" => Ok(KernelTime::Dgtal),
            _ => {
                let v: f64 = s.parse().map_err(|_| {
                    Error::Parse(format!(
                        "kernel time '{s}': expected auto, paper, dgtal or a number"
                    ))
                })?;
                crate::error::ensure_positive("kernel time t", v)?;
                Ok(KernelTime::Value(v))
            }
        }
    }
}
