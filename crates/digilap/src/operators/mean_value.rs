//! Floater's mean-value Laplacian of a triangle mesh (the paper's Table 1, row MEAN VALUE [8]).

use super::stiffness::{stiffness_form_methods, StiffnessForm};
use super::{vertex_areas, CsrMatrix, LaplaceOperator, VertexArea};
use crate::dual_mesh::DualMesh;
use crate::error::{Error, Result};
use crate::numeric::vec3::{cross, dot, norm, sub};

/// `(L u)_i = (1/a_i)·Σ_j w_ij (u_j − u_i)` with Floater's mean-value weights
/// `w_ij = (tan(α_ij/2) + tan(β_ij/2)) / |x_j − x_i|`, where `α_ij`, `β_ij` are the angles *at
/// vertex i* between the edge `ij` and the two other edges leaving `i` in the triangles on
/// either side of `ij` (one on a border edge).
///
/// The row scale is `a_i = ¼·Σ_j w_ij |x_j − x_i|²`: the one that makes `L` exact on
/// `|x − x_i|²` for a star whose weighted edge moments are isotropic (`ΔF = 4` in the plane), so
/// that `L` approximates `Δ = div ∇` (units 1/length²) with the library's sign. A row scale
/// keeps the weights' defining property: on a flat star, `Σ_j w_ij (x_j − x_i) = 0`, so linear
/// functions of a plane are in the kernel (**LIN**, exact for every planar triangulation).
///
/// Local (the mesh edges), **positive** (`w_ij > 0` for every triangle that is not degenerate,
/// since the half-angles are below π/2), `L·1 = 0`, and **not symmetric** in any inner
/// product: `w_ij ≠ w_ji` in general, so no weight vector makes `diag(w)·L` symmetric
/// ([`LaplaceOperator::is_self_adjoint`] is false; the eigensolver, heat steps and geodesics
/// refuse it). [`weights`](LaplaceOperator::weights) are the barycentric vertex areas, the
/// measure a caller integrates with. Assembly `O(F log F)`, application `O(nnz)`.
#[derive(Clone, Debug)]
pub struct MeanValue {
    form: StiffnessForm,
    areas: Vec<f64>,
}

impl MeanValue {
    /// The mean-value Laplacian of the dual mesh.
    pub fn from_dual_mesh(mesh: &DualMesh) -> Result<MeanValue> {
        MeanValue::new(mesh.positions(), mesh.triangles())
    }

    /// The mean-value Laplacian of any triangle mesh (positions in length units). Degenerate
    /// triangles (a zero edge, or an angle of π) and vertices without a triangle are errors.
    pub fn new(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<MeanValue> {
        let n = positions.len();
        super::check_triangle_indices(n, triangles)?;
        let mut triplets = Vec::with_capacity(6 * triangles.len());
        let mut scale = vec![0.0f64; n];
        for (f, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let i = t[k];
                let (j1, j2) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                let u = sub(positions[j1 as usize], positions[i as usize]);
                let v = sub(positions[j2 as usize], positions[i as usize]);
                let (lu, lv) = (norm(u), norm(v));
                // tan(α/2) = |u × v| / (|u||v| + u·v): no cancellation for small angles; the
                // denominator vanishes only at α = π or a zero edge (degenerate).
                let denominator = lu * lv + dot(u, v);
                let half_tan = norm(cross(u, v)) / denominator;
                if !(denominator > 0.0 && lu > 0.0 && lv > 0.0 && half_tan.is_finite()) {
                    return Err(Error::InvalidArgument(format!(
                        "triangle {f} {t:?} is degenerate"
                    )));
                }
                triplets.push((i, j1, half_tan / lu));
                triplets.push((i, j2, half_tan / lv));
                scale[i as usize] += 0.25 * half_tan * (lu + lv);
            }
        }
        let stiffness = CsrMatrix::from_triplets(n, triplets)?;
        Ok(MeanValue {
            form: StiffnessForm::new(stiffness, scale)?,
            areas: vertex_areas(positions, triangles, VertexArea::Barycentric),
        })
    }

    /// The (non-symmetric) weights `w_ij`, as stored (no diagonal).
    pub fn stiffness(&self) -> &CsrMatrix {
        &self.form.stiffness
    }

    /// The row scales `a_i = ¼·Σ_j w_ij |x_j − x_i|²` (length units).
    pub fn row_scales(&self) -> &[f64] {
        &self.form.row_scale
    }
}

impl LaplaceOperator for MeanValue {
    stiffness_form_methods!();

    fn name(&self) -> &str {
        "mean-value"
    }

    fn parameters(&self) -> String {
        String::new()
    }

    fn weights(&self) -> &[f64] {
        &self.areas
    }

    fn is_self_adjoint(&self) -> bool {
        false
    }

    fn symmetric_dense_lower(&self, _drop_tolerance: f64) -> Result<Vec<f64>> {
        Err(super::not_self_adjoint(self.name()))
    }
}
