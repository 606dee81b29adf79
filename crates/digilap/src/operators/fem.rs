//! Linear finite elements on a triangle mesh: the stiffness matrix and the **consistent** mass
//! matrix, for the generalized eigenproblem `K x = λ B x` that ShapeDNA and LaPy solve on
//! surface meshes ([`crate::spectral::fem_eigenpairs`]).

use super::{Cotan, CsrMatrix, LaplaceOperator, VertexArea};
use crate::error::{Error, Result};
use crate::mesh::TriangleMesh;
use rayon::prelude::*;

/// The mass matrix of the linear finite element method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MassMatrix {
    /// `B_ii = Σ_t A_t/6`, `B_ij = Σ_t A_t/12` over the triangles `t` holding vertex `i` (edge
    /// `ij`): the exact Gram matrix of the hat functions (LaPy's default, `lump=False`).
    #[default]
    Consistent,
    /// Row sums of the consistent matrix on the diagonal: `B_ii = Σ_t A_t/3` (barycentric
    /// vertex areas; the cotan operator's weights).
    Lumped,
}

crate::named!(
    MassMatrix,
    "mass matrix",
    [
        (
            MassMatrix::Consistent,
            "consistent",
            "the exact Gram matrix of the hat functions (LaPy's default)"
        ),
        (
            MassMatrix::Lumped,
            "lumped",
            "row sums on the diagonal (barycentric vertex areas)"
        ),
    ]
);

/// The linear-FEM matrices of a closed (or Neumann-bounded) triangle mesh.
///
/// - stiffness `K` (`n × n`, length⁰): `K_ij = −½(cot α_ij + cot β_ij)` across edge `ij`,
///   `K_ii = −Σ_j K_ij`; symmetric positive semi-definite, `K·1 = 0` (libigl's `−cotmatrix`);
/// - consistent mass `B` (length²): symmetric positive definite, `1ᵀB1` = the mesh's area;
/// - lumped mass `D = diag(B·1)` (barycentric vertex areas).
///
/// `K x = λ B x` has `λ ≥ 0` (length⁻²), the eigenvalues of `−Δ`. Assembly `O(F)` (the
/// stiffness by [`Cotan::new`], the mass by triplets sorted in `O(F log F)`); memory about
/// `2·7·n` non-zeros on a closed mesh.
#[derive(Clone, Debug)]
pub struct LinearFem {
    stiffness: Cotan,
    mass: CsrMatrix,
    lumped: Vec<f64>,
}

impl LinearFem {
    /// Assembles both matrices. Degenerate (zero-area) triangles, non-finite positions,
    /// indices out of range and unreferenced vertices are errors (as [`Cotan::new`]).
    pub fn new(mesh: &TriangleMesh) -> Result<LinearFem> {
        let positions = mesh.positions();
        let triangles = mesh.triangles();
        let stiffness = Cotan::new(positions, triangles, VertexArea::Barycentric)?;
        let n = positions.len();
        let triplets: Vec<(u32, u32, f64)> = triangles
            .par_iter()
            .flat_map_iter(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize]);
                let area = 0.5 * norm(cross(sub(b, a), sub(c, a)));
                let mut local = Vec::with_capacity(9);
                for (i, &vi) in t.iter().enumerate() {
                    for (j, &vj) in t.iter().enumerate() {
                        local.push((vi, vj, if i == j { area / 6.0 } else { area / 12.0 }));
                    }
                }
                local
            })
            .collect();
        let mass = CsrMatrix::from_triplets(n, triplets)?;
        let lumped: Vec<f64> = (0..n)
            .map(|i| mass.vals[mass.row_ptr[i]..mass.row_ptr[i + 1]].iter().sum())
            .collect();
        if let Some(i) = lumped.iter().position(|w| !(*w > 0.0 && w.is_finite())) {
            return Err(Error::InvalidArgument(format!(
                "vertex {i} has mass {}: every vertex must belong to a triangle of positive \
                 area",
                lumped[i]
            )));
        }
        Ok(LinearFem {
            stiffness,
            mass,
            lumped,
        })
    }

    /// Degrees of freedom (vertices).
    pub fn len(&self) -> usize {
        self.lumped.len()
    }

    /// Whether the mesh has no vertex.
    pub fn is_empty(&self) -> bool {
        self.lumped.is_empty()
    }

    /// The cotan operator `L = D⁻¹(−K)` with the lumped mass `D` as its weights: the lumped
    /// linear-FEM operator.
    pub fn lumped_operator(&self) -> &Cotan {
        &self.stiffness
    }

    /// The consistent mass matrix `B` (CSR, both triangles stored; length²).
    pub fn mass(&self) -> &CsrMatrix {
        &self.mass
    }

    /// The lumped masses `D_ii = Σ_j B_ij` (length²).
    pub fn lumped_mass(&self) -> &[f64] {
        &self.lumped
    }

    /// The lower triangle of `K + σ·B` (`σ = 0`: the stiffness alone) as faer triplets.
    pub(crate) fn shifted_lower_triplets(
        &self,
        shift: f64,
    ) -> Result<Vec<faer::sparse::Triplet<usize, usize, f64>>> {
        let csr = self.stiffness.to_csr(0.0)?;
        let mut triplets = csr.stiffness_lower_triplets(&self.lumped);
        if shift != 0.0 {
            for i in 0..self.mass.n {
                for p in self.mass.row_ptr[i]..self.mass.row_ptr[i + 1] {
                    let j = self.mass.cols[p] as usize;
                    if j <= i {
                        triplets.push(faer::sparse::Triplet::new(i, j, shift * self.mass.vals[p]));
                    }
                }
            }
        }
        Ok(triplets)
    }

    /// `out = K·x` (length⁰), `O(nnz)`.
    pub fn apply_stiffness(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        // K = −D·L.
        self.stiffness.apply(x, out)?;
        for (o, w) in out.iter_mut().zip(&self.lumped) {
            *o *= -w;
        }
        Ok(())
    }

    /// `out = B·x` with the consistent mass (length²), `O(nnz)`.
    pub fn apply_mass(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.mass.mul_vec(x, out)
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
