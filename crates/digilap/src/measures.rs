//! Surfel measures `μ(s) = a(s)·|n(s)·n_trivial(s)|`: the area of surfel `s` projected onto the
//! tangent plane of the estimated normal `n(s)`, with `a(s)` the face's physical area (`h²` on an
//! isotropic grid, `s_y·s_z` for a face normal to x on an anisotropic one). Their sum estimates the surface area; it is
//! multigrid convergent when the normals are (exact or II normals), and not for trivial normals
//! (≈ 1.5× the area on a sphere).

use crate::error::{Error, Result};
use crate::normals::NormalField;
use crate::surface::DigitalSurface;

/// One measure per surfel (Euclidean units², in surfel order).
#[derive(Clone, Debug, PartialEq)]
pub struct SurfelMeasures {
    values: Vec<f64>,
}

impl SurfelMeasures {
    /// `μ(s) = a(s)·|n(s)·n_trivial(s)|` for the given (world) normals. `O(N)`.
    pub fn new(surface: &DigitalSurface, normals: &NormalField) -> Result<SurfelMeasures> {
        if normals.len() != surface.len() {
            return Err(Error::InvalidArgument(format!(
                "{} normals for {} surfels",
                normals.len(),
                surface.len()
            )));
        }
        let grid = surface.grid();
        let values = normals
            .as_slice()
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                let axis = surface.surfel(i).axis;
                // n·(D e_k) = (Dᵀ n)_k.
                grid.face_area(axis) * grid.vector_to_frame(n)[axis].abs()
            })
            .collect();
        Ok(SurfelMeasures { values })
    }

    /// Caller-supplied measures (finite, ≥ 0, one per surfel).
    pub fn from_values(surface: &DigitalSurface, values: Vec<f64>) -> Result<SurfelMeasures> {
        if values.len() != surface.len() {
            return Err(Error::InvalidArgument(format!(
                "{} measures for {} surfels",
                values.len(),
                surface.len()
            )));
        }
        if let Some((i, v)) = values
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
        {
            return Err(Error::InvalidArgument(format!(
                "measure {i} = {v} must be finite and ≥ 0"
            )));
        }
        Ok(SurfelMeasures { values })
    }

    /// The measures μ, in surfel order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Total area `Σ μ(s)` (compensated summation).
    pub fn total_area(&self) -> f64 {
        let (mut sum, mut comp) = (0.0f64, 0.0f64);
        for &v in &self.values {
            let y = v - comp;
            let t = sum + y;
            comp = (t - sum) - y;
            sum = t;
        }
        sum
    }
}
