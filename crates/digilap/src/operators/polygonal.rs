//! The polygonal Laplacian with corrected normals on the digital surface's quads (Coeurjolly &
//! Lachaud, "A simple discrete calculus for digital surfaces", DGMM 2022; de Goes, Butts &
//! Desbrun, "Discrete differential operators on polygonal meshes", 2020; DGtal's
//! `PolygonalCalculus` with `EmbedderFromNormalVectors`).

use super::stiffness::{stiffness_form_methods, StiffnessForm};
use super::{CsrMatrix, LaplaceOperator};
use crate::dual_mesh::DualMesh;
use crate::error::{Error, Result};
use crate::normals::NormalField;
use crate::numeric::vec3::{cross, dot, norm, sub};
use crate::surface::DigitalSurface;

/// The regularisation weight λ of [`Polygonal`] by default (DGtal's and the DGMM paper's).
pub const DEFAULT_LAMBDA: f64 = 1.0;

/// The polygonal corrected-normal Laplacian. **Degrees of freedom: the pointels** (the corners of
/// the surfels; one per pointel ring, i.e. per polygon of the [`DualMesh`], so a pointel where
/// the surface pinches counts once per sheet), in dual-mesh polygon order, at the positions
/// [`points`](LaplaceOperator::points) returns. The faces are the surfels, as quads.
///
/// Per surfel `f` with estimated unit normal `n_f` (the corrected normal), its four corners are
/// projected onto the plane through the surfel centre orthogonal to `n_f`: `x_i` (so the quad's
/// area is the surfel measure `μ(f) = a(f)·|n_f·n_trivial|`). On that quad, de Goes et al.'s
/// operators: `D` (vertex → edge differences), the edge vectors `E = D X`, the vector area
/// `a_f = ½ Σ x_i × x_{i+1}`, the sharp `U = (1/|a_f|)·[n]×·(Bᵀ − c 1ᵀ)` (`B` edge midpoints,
/// `c` the centroid), the flat `V = E (I − n nᵀ)`, the projection `P = I − V U`, the inner
/// product on edges `M_f = |a_f|·UᵀU + λ·PᵀP` and the local stiffness `K_f = Dᵀ M_f D`
/// (symmetric, PSD, `K_f·1 = 0`). `λ > 0` (dimensionless, default [`DEFAULT_LAMBDA`]) weighs the
/// stabilisation term that gives `K_f` its full rank on non-constant functions; the consistent
/// part `|a_f|·UᵀU` is exact for linear functions, so λ changes the operator's error, not its
/// consistency.
///
/// `L = −M₀⁻¹ K` with `K = Σ_f K_f` and the lumped mass `M₀ = Σ_f |a_f|/4` per corner. Sign
/// `Δ = div ∇`, `L·1 = 0`; `diag(M₀)·L = −K` is symmetric and `−diag(M₀)·L` **PSD**; local (the
/// eight pointels around a pointel's surfels); not positive in general. Faces whose normal is
/// orthogonal to the surfel (`μ = 0`) add nothing. Assembly `O(N)`, application `O(nnz)`.
#[derive(Clone, Debug)]
pub struct Polygonal {
    form: StiffnessForm,
    lambda: f64,
    points: Vec<[f64; 3]>,
}

/// `4 × 4` matrices of the local operators.
type Mat4 = [[f64; 4]; 4];

/// The local stiffness `K_f = Dᵀ M_f D` of a quad with corners `x` (already in the plane
/// orthogonal to its normal, centred near 0) and its area, or `None` when the area vanishes.
fn quad_stiffness(x: [[f64; 3]; 4], lambda: f64) -> Option<(Mat4, f64)> {
    let next = |i: usize| (i + 1) % 4;
    let mut vector_area = [0.0; 3];
    for i in 0..4 {
        let c = cross(x[i], x[next(i)]);
        for a in 0..3 {
            vector_area[a] += 0.5 * c[a];
        }
    }
    let area = norm(vector_area);
    if !(area > 0.0 && area.is_finite()) {
        return None;
    }
    let normal = vector_area.map(|v| v / area);
    let centroid = [0, 1, 2].map(|a| 0.25 * (x[0][a] + x[1][a] + x[2][a] + x[3][a]));
    // Sharp: column i = n × (b_i − c) / area; flat: row i = e_i − (e_i·n) n.
    let mut sharp = [[0.0; 3]; 4];
    let mut flat = [[0.0; 3]; 4];
    for i in 0..4 {
        let midpoint = [0, 1, 2].map(|a| 0.5 * (x[i][a] + x[next(i)][a]));
        sharp[i] = cross(normal, sub(midpoint, centroid)).map(|v| v / area);
        let e = sub(x[next(i)], x[i]);
        let en = dot(e, normal);
        flat[i] = [0, 1, 2].map(|a| e[a] - en * normal[a]);
    }
    let mut projection = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            projection[i][j] = f64::from(u8::from(i == j)) - dot(flat[i], sharp[j]);
        }
    }
    let mut inner = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            let pp: f64 = (0..4).map(|k| projection[k][i] * projection[k][j]).sum();
            inner[i][j] = area * dot(sharp[i], sharp[j]) + lambda * pp;
        }
    }
    // (D u)_e = u_{e+1} − u_e, so K_ij = Σ_{e,e'} D_ei M_ee' D_e'j.
    let d = |e: usize, i: usize| -> f64 {
        if i == e {
            -1.0
        } else if i == next(e) {
            1.0
        } else {
            0.0
        }
    };
    let mut k = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            let mut s = 0.0;
            for e in 0..4 {
                for f in 0..4 {
                    s += d(e, i) * inner[e][f] * d(f, j);
                }
            }
            k[i][j] = s;
        }
    }
    Some((k, area))
}

impl Polygonal {
    /// The operator on `surface` with its dual mesh (whose polygons number the pointels) and
    /// world normals (one unit vector per surfel, e.g. II); `lambda` finite and > 0.
    pub fn new(
        surface: &DigitalSurface,
        mesh: &DualMesh,
        normals: &NormalField,
        lambda: f64,
    ) -> Result<Polygonal> {
        crate::error::ensure_positive("polygonal regularisation lambda", lambda)?;
        if normals.len() != surface.len() || mesh.vertex_count() != surface.len() {
            return Err(Error::InvalidArgument(format!(
                "{} normals and a dual mesh of {} vertices for {} surfels",
                normals.len(),
                mesh.vertex_count(),
                surface.len()
            )));
        }
        let corners = mesh.surfel_corner_polygons(surface)?;
        let p = mesh.polygon_count();
        let points: Vec<[f64; 3]> = (0..p)
            .map(|r| surface.cell_position(mesh.polygon_pointel(r)))
            .collect();
        let mut triplets = Vec::with_capacity(12 * surface.len());
        let mut mass = vec![0.0; p];
        for (s, ids) in corners.iter().enumerate() {
            let n = normals.as_slice()[s];
            let corner = ids.map(|r| points[r as usize]);
            let centre = [0, 1, 2].map(|a| 0.25 * corner.iter().map(|c| c[a]).sum::<f64>());
            let x = corner.map(|c| {
                let q = sub(c, centre);
                let qn = dot(q, n);
                [0, 1, 2].map(|a| q[a] - qn * n[a])
            });
            let Some((k, area)) = quad_stiffness(x, lambda) else {
                continue;
            };
            for i in 0..4 {
                mass[ids[i] as usize] += 0.25 * area;
                for j in 0..4 {
                    if i != j {
                        triplets.push((ids[i], ids[j], -k[i][j]));
                    }
                }
            }
        }
        let stiffness = CsrMatrix::from_triplets(p, triplets)?;
        Ok(Polygonal {
            form: StiffnessForm::new(stiffness, mass)?,
            lambda,
            points,
        })
    }

    /// The regularisation weight λ.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// The symmetric stiffness `−K` off the diagonal (may hold negative entries), as stored.
    pub fn stiffness(&self) -> &CsrMatrix {
        &self.form.stiffness
    }
}

impl LaplaceOperator for Polygonal {
    stiffness_form_methods!();

    fn name(&self) -> &str {
        "polygonal"
    }

    fn parameters(&self) -> String {
        format!("lambda={}", self.lambda)
    }

    fn weights(&self) -> &[f64] {
        &self.form.row_scale
    }

    fn points(&self) -> Option<&[[f64; 3]]> {
        Some(&self.points)
    }
}
