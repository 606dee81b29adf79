//! The operator kinds: their names (the command line's `--operator`, the C ABI's
//! `digilap_operator_kind`), the paper's order, what each one needs, and the one place that
//! maps a kind to its constructor (on a digital surface or a caller's mesh). A new kind is its
//! own module, declared in `operators/mod.rs`, with its variant, name and constructor here.

use super::{
    Combinatorial, Cotan, Extrapolated, IntrinsicDelaunay, KernelEvaluation, KernelOperator,
    KernelTime, LaplaceOperator, MeanValue, Polygonal, VertexArea, POLYGONAL_DEFAULT_LAMBDA,
};
use crate::error::{Error, Result};
use crate::names::Named;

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
