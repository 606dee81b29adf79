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
mod intrinsic_delaunay;
mod kernel;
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
pub use intrinsic_delaunay::IntrinsicDelaunay;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub use kernel::StrategyTiming;
pub use kernel::{EvaluationMethod, KernelEvaluation, KernelOperator};
pub use mean_value::MeanValue;
pub use polygonal::{Polygonal, DEFAULT_LAMBDA as POLYGONAL_DEFAULT_LAMBDA};
pub use scaled::Scaled;

use crate::error::{Error, Result};
use crate::names::Named;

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

/// The operators by name, for command lines and the C ABI.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OperatorKind {
    /// [`Combinatorial`].
    Combi,
    /// [`Cotan`] on the dual mesh.
    Cotan,
    /// [`KernelOperator::mesh`].
    Mesh,
    /// [`KernelOperator::mesh_projected`] (needs the shape).
    MeshProjected,
    /// [`KernelOperator::heat`] (needs measures).
    Heat,
    /// [`Extrapolated`] heat operator (needs measures).
    HeatExtrapolated,
    /// [`MeanValue`] on the dual mesh (not self-adjoint).
    MeanValue,
    /// [`IntrinsicDelaunay`] on the dual mesh.
    IntrinsicDelaunay,
    /// [`Polygonal`] on the surfels' quads (needs normals; degrees of freedom: pointels).
    Polygonal,
}

/// The kind after `kind` in the paper's order (`None` starts the list, `None` ends it). An
/// exhaustive `match`: a new kind does not compile until it has its place, and
/// [`OperatorKind::ALL`] (hence the command line's `--operator` values) follows.
const fn next_kind(kind: Option<OperatorKind>) -> Option<OperatorKind> {
    use OperatorKind as K;
    match kind {
        None => Some(K::Combi),
        Some(K::Combi) => Some(K::Cotan),
        Some(K::Cotan) => Some(K::Mesh),
        Some(K::Mesh) => Some(K::MeshProjected),
        Some(K::MeshProjected) => Some(K::Heat),
        Some(K::Heat) => Some(K::HeatExtrapolated),
        Some(K::HeatExtrapolated) => Some(K::MeanValue),
        Some(K::MeanValue) => Some(K::IntrinsicDelaunay),
        Some(K::IntrinsicDelaunay) => Some(K::Polygonal),
        Some(K::Polygonal) => None,
    }
}

/// Number of operator kinds.
const KIND_COUNT: usize = {
    let mut count = 0;
    let mut kind = next_kind(None);
    while let Some(k) = kind {
        count += 1;
        kind = next_kind(Some(k));
    }
    count
};

impl OperatorKind {
    /// All kinds: the paper's order, then the rest of its Table 1 and the polygonal operator
    /// (built from the exhaustive `next_kind`).
    pub const ALL: [OperatorKind; KIND_COUNT] = {
        let mut all = [OperatorKind::Combi; KIND_COUNT];
        let mut i = 0;
        let mut kind = next_kind(None);
        while let Some(k) = kind {
            all[i] = k;
            i += 1;
            kind = next_kind(Some(k));
        }
        all
    };

    /// Whether the kind needs surfel measures μ (the heat operators).
    pub fn needs_measures(self) -> bool {
        use OperatorKind as K;
        match self {
            K::Heat | K::HeatExtrapolated => true,
            K::Combi
            | K::Cotan
            | K::Mesh
            | K::MeshProjected
            | K::MeanValue
            | K::IntrinsicDelaunay
            | K::Polygonal => false,
        }
    }

    /// Whether the kind needs the estimated normals (`polygonal`: its corrected normals).
    pub fn needs_normals(self) -> bool {
        matches!(self, OperatorKind::Polygonal)
    }

    /// Whether the kind needs the implicit shape (`mesh-projected`).
    pub fn needs_shape(self) -> bool {
        matches!(self, OperatorKind::MeshProjected)
    }

    /// Whether the kind acts on the dual mesh (built by [`build_operator`] when not given;
    /// `polygonal` numbers its pointels by the mesh's polygons).
    pub fn needs_mesh(self) -> bool {
        use OperatorKind as K;
        match self {
            K::Cotan
            | K::Mesh
            | K::MeshProjected
            | K::MeanValue
            | K::IntrinsicDelaunay
            | K::Polygonal => true,
            K::Combi | K::Heat | K::HeatExtrapolated => false,
        }
    }

    /// Whether the kind's degrees of freedom are the pointels (`polygonal`) rather than the
    /// surfels (see [`LaplaceOperator::points`]).
    pub fn acts_on_pointels(self) -> bool {
        matches!(self, OperatorKind::Polygonal)
    }
}

crate::named!(
    OperatorKind,
    "operator",
    [
        (
            OperatorKind::Combi,
            "combi",
            "combinatorial graph Laplacian of the surfel adjacency (the paper's eq. 2)"
        ),
        (
            OperatorKind::Cotan,
            "cotan",
            "cotangent Laplacian of the dual mesh"
        ),
        (
            OperatorKind::Mesh,
            "mesh",
            "Belkin et al.'s mesh Laplacian on the dual mesh (barycentric vertex areas)"
        ),
        (
            OperatorKind::MeshProjected,
            "mesh-projected",
            "mesh Laplacian on the dual mesh projected onto the implicit shape"
        ),
        (
            OperatorKind::Heat,
            "heat",
            "the paper's heat-kernel operator with surfel measures μ"
        ),
        (
            OperatorKind::HeatExtrapolated,
            "heat-extrapolated",
            "Richardson extrapolation 2·L(t/2) − L(t) of the heat operator"
        ),
        (
            OperatorKind::MeanValue,
            "mean-value",
            "Floater's mean-value Laplacian of the dual mesh (not self-adjoint)"
        ),
        (
            OperatorKind::IntrinsicDelaunay,
            "intrinsic-delaunay",
            "cotangent Laplacian of the dual mesh's intrinsic Delaunay triangulation"
        ),
        (
            OperatorKind::Polygonal,
            "polygonal",
            "polygonal Laplacian of the surfel quads with corrected normals (on the pointels)"
        ),
    ]
);

/// What the operators are built from; optional parts are required by some kinds only.
pub struct OperatorInputs<'a> {
    /// The digital surface.
    pub surface: &'a crate::surface::DigitalSurface,
    /// Its dual mesh (built when needed and absent).
    pub mesh: Option<&'a crate::dual_mesh::DualMesh>,
    /// Surfel measures μ (heat operators).
    pub measures: Option<&'a crate::measures::SurfelMeasures>,
    /// The implicit shape (`mesh-projected`).
    pub shape: Option<&'a dyn crate::shape::ImplicitShape>,
    /// Estimated unit normals, one per surfel (`polygonal`'s corrected normals).
    pub normals: Option<&'a crate::normals::NormalField>,
}

/// Parameters of the operators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatorOptions {
    /// Kernel time of `mesh`, `mesh-projected`, `heat`, `heat-extrapolated`.
    pub t: KernelTime,
    /// Kernel sum evaluation.
    pub evaluation: KernelEvaluation,
    /// Vertex areas of `cotan`.
    pub vertex_area: VertexArea,
    /// Regularisation weight λ of `polygonal` (dimensionless, > 0).
    pub polygonal_lambda: f64,
}

impl Default for OperatorOptions {
    fn default() -> Self {
        OperatorOptions {
            t: KernelTime::Auto,
            evaluation: KernelEvaluation::DEFAULT,
            vertex_area: VertexArea::Barycentric,
            polygonal_lambda: POLYGONAL_DEFAULT_LAMBDA,
        }
    }
}

/// Builds the operator `kind` (sign `Δ = div ∇`, `L·1 = 0`).
pub fn build_operator(
    kind: OperatorKind,
    inputs: &OperatorInputs,
    options: &OperatorOptions,
) -> Result<Box<dyn LaplaceOperator>> {
    let surface = inputs.surface;
    let owned_mesh;
    let mesh = match inputs.mesh {
        Some(m) => Some(m),
        None if kind.needs_mesh() => {
            owned_mesh = crate::dual_mesh::DualMesh::from_surface(surface)?;
            Some(&owned_mesh)
        }
        None => None,
    };
    let mesh = || mesh.ok_or_else(|| Error::InvalidArgument("dual mesh missing".into()));
    let t = options.t.at(surface.h(), surface.length_scale())?;
    let measures = || {
        inputs.measures.ok_or_else(|| {
            Error::InvalidArgument(format!("operator '{}' needs surfel measures", kind.name()))
        })
    };
    Ok(match kind {
        OperatorKind::Combi => Box::new(Combinatorial::new(surface)),
        OperatorKind::Cotan => Box::new(Cotan::from_dual_mesh(mesh()?, options.vertex_area)?),
        OperatorKind::Mesh => Box::new(KernelOperator::mesh(
            surface,
            mesh()?,
            t,
            options.evaluation,
        )?),
        OperatorKind::MeshProjected => {
            let shape = inputs.shape.ok_or_else(|| {
                Error::InvalidArgument("operator 'mesh-projected' needs an implicit shape".into())
            })?;
            Box::new(KernelOperator::mesh_projected(
                mesh()?,
                shape,
                t,
                options.evaluation,
            )?)
        }
        OperatorKind::Heat => Box::new(KernelOperator::heat(
            surface,
            measures()?,
            t,
            options.evaluation,
        )?),
        OperatorKind::HeatExtrapolated => Box::new(Extrapolated::new(KernelOperator::heat(
            surface,
            measures()?,
            t,
            options.evaluation,
        )?)?),
        OperatorKind::MeanValue => Box::new(MeanValue::from_dual_mesh(mesh()?)?),
        OperatorKind::IntrinsicDelaunay => Box::new(IntrinsicDelaunay::from_dual_mesh(mesh()?)?),
        OperatorKind::Polygonal => {
            let normals = inputs.normals.ok_or_else(|| {
                Error::InvalidArgument("operator 'polygonal' needs estimated normals".into())
            })?;
            Box::new(Polygonal::new(
                surface,
                mesh()?,
                normals,
                options.polygonal_lambda,
            )?)
        }
    })
}

/// The length scale `h` of a caller's mesh for the kernel-time rules (the grid step's role): its
/// mean edge length (each triangle's three edges, so interior edges count twice, like a
/// digital surface's spacing counts every face).
pub fn mesh_length_scale(mesh: &crate::mesh::TriangleMesh) -> Result<f64> {
    let mut sum = 0.0;
    for f in 0..mesh.triangle_count() {
        let p = mesh.corners(f);
        for k in 0..3 {
            sum += crate::numeric::vec3::norm(crate::numeric::vec3::sub(p[(k + 1) % 3], p[k]));
        }
    }
    let h = sum / (3 * mesh.triangle_count()) as f64;
    if h.is_finite() && h > 0.0 {
        Ok(h)
    } else {
        Err(Error::InvalidArgument(
            "the mesh has no edge of positive length".into(),
        ))
    }
}

/// The object length scale `ℓ = sqrt(A/4π)` of a caller's mesh (its area `A`), for
/// [`KernelTime::Auto`].
pub fn mesh_object_scale(mesh: &crate::mesh::TriangleMesh) -> Result<f64> {
    let area: f64 = mesh.vertex_areas(VertexArea::Barycentric).iter().sum();
    crate::error::ensure_positive("mesh area", (area / (4.0 * std::f64::consts::PI)).sqrt())
}

/// Builds the operator `kind` on a caller's triangle mesh: vertices are the mesh's vertices,
/// the weights their areas. `cotan`: the cotan Laplacian with the [`VertexArea`] of `options`;
/// refused, with the voxelization route named, unless the mesh is an oriented manifold
/// (boundaries allowed). `mesh`: Belkin et al.'s kernel Laplacian with barycentric areas (eq. 9).
/// `heat`, `heat-extrapolated`: the kernel operator on the vertices with the `options` vertex
/// areas as measures (equal to `mesh` with barycentric areas). `t` follows `options.t` at
/// `h` = [`mesh_length_scale`]. `combi` and `mesh-projected` need a digital surface or a shape
/// and are refused. Unreferenced vertices get weight 0 (kernel kinds) or are refused (cotan).
/// `mean-value` and `intrinsic-delaunay` take the mesh as it is (the latter needs an oriented
/// edge-manifold mesh); [`KernelTime::Auto`] uses ℓ = [`mesh_object_scale`].
pub fn build_mesh_operator(
    kind: OperatorKind,
    mesh: &crate::mesh::TriangleMesh,
    options: &OperatorOptions,
) -> Result<Box<dyn LaplaceOperator>> {
    if mesh.triangle_count() == 0 {
        return Err(Error::InvalidArgument("the mesh has no triangles".into()));
    }
    let t = || {
        options
            .t
            .at(mesh_length_scale(mesh)?, mesh_object_scale(mesh)?)
    };
    let kernel = |name: &str, area: VertexArea| {
        KernelOperator::named_points(
            name,
            mesh.positions(),
            mesh.vertex_areas(area),
            t()?,
            options.evaluation,
        )
    };
    Ok(match kind {
        OperatorKind::Cotan => {
            mesh.check_manifold()?;
            Box::new(Cotan::new(
                mesh.positions(),
                mesh.triangles(),
                options.vertex_area,
            )?)
        }
        OperatorKind::Mesh => Box::new(kernel("mesh", VertexArea::Barycentric)?),
        OperatorKind::Heat => Box::new(kernel("heat", options.vertex_area)?),
        OperatorKind::HeatExtrapolated => {
            Box::new(Extrapolated::new(kernel("heat", options.vertex_area)?)?)
        }
        OperatorKind::MeanValue => Box::new(MeanValue::new(mesh.positions(), mesh.triangles())?),
        OperatorKind::IntrinsicDelaunay => {
            mesh.check_manifold()?;
            Box::new(IntrinsicDelaunay::new(mesh.positions(), mesh.triangles())?)
        }
        OperatorKind::Combi | OperatorKind::MeshProjected | OperatorKind::Polygonal => {
            return Err(Error::InvalidArgument(format!(
                "operator '{}' acts on a digital surface, not on a caller's mesh \
                 (voxelize the mesh first, or use cotan, mesh, heat, heat-extrapolated, \
                 mean-value or intrinsic-delaunay)",
                kind.name()
            )))
        }
    })
}
