//! The cotangent Laplacian of a triangle mesh, paper eq. 4.

use super::{check_apply, CsrMatrix, LaplaceOperator};
use crate::dual_mesh::DualMesh;
use crate::error::{Error, Result};
use crate::numeric::vec3::{cross, dot, norm, sub};
use rayon::prelude::*;

/// The area `A_w` attached to each vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VertexArea {
    /// One third of the incident triangle areas (the paper's choice).
    #[default]
    Barycentric,
    /// Meyer et al.'s mixed Voronoi area (Voronoi cell for non-obtuse triangles, area/2 at an
    /// obtuse vertex and area/4 at the others).
    MixedVoronoi,
}

/// `(L u)_w = 1/(2A_w) Σ_{p ∈ link(w)} (cot α_wp + cot β_wp)(u_p − u_w)`.
///
/// Sparse (vertex + its neighbours), `L·1 = 0`, weights `A_w`: `diag(A)·L` is the symmetric
/// stiffness matrix `W` with `W_wp = ½(cot α + cot β)` — libigl's `cotmatrix`, half of CGAL 5.5's
/// `cotangent_weight` sum. Off-diagonals are negative across edges whose opposite angles sum to
/// more than π (no POS). Assembly `O(F log F)`, application `O(nnz)`.
#[derive(Clone, Debug)]
pub struct Cotan {
    /// Off-diagonal stiffness `W_wp` (symmetric, no diagonal entries).
    stiffness: CsrMatrix,
    areas: Vec<f64>,
    area_kind: VertexArea,
}

impl Cotan {
    /// The cotan Laplacian of the dual mesh.
    pub fn from_dual_mesh(mesh: &DualMesh, area: VertexArea) -> Result<Cotan> {
        Cotan::new(mesh.positions(), mesh.triangles(), area)
    }

    /// The cotan Laplacian of any triangle mesh; degenerate (zero-area) triangles and isolated
    /// vertices are errors.
    pub fn new(positions: &[[f64; 3]], triangles: &[[u32; 3]], area: VertexArea) -> Result<Cotan> {
        let n = positions.len();
        if let Some(t) = triangles
            .iter()
            .find(|t| t.iter().any(|&v| v as usize >= n))
        {
            return Err(Error::InvalidArgument(format!(
                "triangle {t:?} out of range for {n} vertices"
            )));
        }
        // Per triangle: cotangents at its three corners and its area.
        let per_tri: Vec<([f64; 3], f64)> = triangles
            .par_iter()
            .map(|t| {
                let p = t.map(|v| positions[v as usize]);
                let mut cots = [0.0; 3];
                let mut twice_area = 0.0;
                for k in 0..3 {
                    let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
                    let (u, v) = (sub(b, a), sub(c, a));
                    let cr = norm(cross(u, v));
                    cots[k] = dot(u, v) / cr;
                    twice_area = cr;
                }
                (cots, 0.5 * twice_area)
            })
            .collect();
        if let Some(i) = per_tri
            .iter()
            .position(|(c, a)| a.is_nan() || *a <= 0.0 || c.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::InvalidArgument(format!(
                "triangle {i} {:?} is degenerate",
                triangles[i]
            )));
        }
        let mut trip = Vec::with_capacity(6 * triangles.len());
        for (t, (cots, _)) in triangles.iter().zip(&per_tri) {
            for k in 0..3 {
                // The angle at corner k opposes edge (k+1, k+2).
                let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                let w = 0.5 * cots[k];
                trip.push((i, j, w));
                trip.push((j, i, w));
            }
        }
        let stiffness = CsrMatrix::from_triplets(n, trip)?;
        let mut areas = vec![0.0; n];
        for (t, (cots, a)) in triangles.iter().zip(&per_tri) {
            match area {
                VertexArea::Barycentric => {
                    for &v in t {
                        areas[v as usize] += a / 3.0;
                    }
                }
                VertexArea::MixedVoronoi => {
                    let obtuse = (0..3).find(|&k| cots[k] < 0.0);
                    for k in 0..3 {
                        let contribution = match obtuse {
                            Some(o) if o == k => a / 2.0,
                            Some(_) => a / 4.0,
                            None => {
                                let p = t.map(|v| positions[v as usize]);
                                let (b, c) = ((k + 1) % 3, (k + 2) % 3);
                                let (eb, ec) = (sub(p[b], p[k]), sub(p[c], p[k]));
                                // Edge k→b opposes corner c, edge k→c opposes corner b.
                                (dot(eb, eb) * cots[c] + dot(ec, ec) * cots[b]) / 8.0
                            }
                        };
                        areas[t[k] as usize] += contribution;
                    }
                }
            }
        }
        if let Some(i) = areas.iter().position(|&a| a.is_nan() || a <= 0.0) {
            return Err(Error::InvalidArgument(format!(
                "vertex {i} has no incident triangle (area {})",
                areas[i]
            )));
        }
        Ok(Cotan {
            stiffness,
            areas,
            area_kind: area,
        })
    }

    /// The symmetric stiffness `W` (off-diagonal `½(cot α + cot β)`), as stored.
    pub fn stiffness(&self) -> &CsrMatrix {
        &self.stiffness
    }
}

impl LaplaceOperator for Cotan {
    fn name(&self) -> &str {
        "cotan"
    }

    fn parameters(&self) -> String {
        match self.area_kind {
            VertexArea::Barycentric => "area=barycentric".into(),
            VertexArea::MixedVoronoi => "area=mixed-voronoi".into(),
        }
    }

    fn len(&self) -> usize {
        self.areas.len()
    }

    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        check_apply(self.len(), u, out)?;
        let s = &self.stiffness;
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let (a, b) = (s.row_ptr[i], s.row_ptr[i + 1]);
            let acc: f64 = s.cols[a..b]
                .iter()
                .zip(&s.vals[a..b])
                .map(|(&j, &w)| w * (u[j as usize] - u[i]))
                .sum();
            *o = acc / self.areas[i];
        });
        Ok(())
    }

    fn diagonal(&self) -> Vec<f64> {
        let s = &self.stiffness;
        (0..self.len())
            .map(|i| -s.vals[s.row_ptr[i]..s.row_ptr[i + 1]].iter().sum::<f64>() / self.areas[i])
            .collect()
    }

    fn weights(&self) -> &[f64] {
        &self.areas
    }

    fn is_sparse(&self) -> bool {
        true
    }

    fn to_csr(&self, _drop_tolerance: f64) -> Result<CsrMatrix> {
        let s = &self.stiffness;
        let diag = self.diagonal();
        let mut t = Vec::with_capacity(s.nnz() + self.len());
        for i in 0..self.len() {
            t.push((i as u32, i as u32, diag[i]));
            for k in s.row_ptr[i]..s.row_ptr[i + 1] {
                t.push((i as u32, s.cols[k], s.vals[k] / self.areas[i]));
            }
        }
        CsrMatrix::from_triplets(self.len(), t)
    }
}
