//! Normal vector fields on the surfels of a digital surface.
//!
//! All fields hold one unit vector per surfel, in surfel order, oriented outward (positive dot
//! product with the trivial normal for the estimated ones).
//!
//! | field | source | cost |
//! |---|---|---|
//! | [`NormalField::trivial`] | `q − p` of each surfel | `O(N)` |
//! | [`NormalField::exact`] | `∇f/|∇f|` of the implicit shape at `ξ(ṡ)` | `O(N)` projections |
//! | [`NormalField::from_vectors`] | the caller (any estimator) | `O(N)` |
//! | [`NormalField::integral_invariant`] | II covariance estimator, see [`integral_invariant`] | `O(N·(r/h)²)` |

pub mod integral_invariant;

pub use integral_invariant::{BallCentering, IiMethod, IiPlan, IntegralInvariant};

use crate::error::{Error, Result};
use crate::shape::ImplicitShape;
use crate::surface::DigitalSurface;
use rayon::prelude::*;

/// One outward unit normal per surfel.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalField {
    normals: Vec<[f64; 3]>,
}

fn normalize(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n.is_finite() && n > 0.0).then(|| [v[0] / n, v[1] / n, v[2] / n])
}

impl NormalField {
    /// The trivial normals `q − p`.
    pub fn trivial(surface: &DigitalSurface) -> NormalField {
        NormalField {
            normals: surface.trivial_normals(),
        }
    }

    /// The exact normals of `shape` at the projections `ξ(ṡ)` of the surfel centroids. Where the
    /// gradient vanishes or is not finite, the trivial normal is used.
    pub fn exact(surface: &DigitalSurface, shape: &dyn ImplicitShape) -> NormalField {
        let normals = (0..surface.len())
            .into_par_iter()
            .map(|i| {
                let xi = shape.project(surface.position(i));
                normalize(shape.gradient(xi)).unwrap_or_else(|| surface.trivial_normal(i))
            })
            .collect();
        NormalField { normals }
    }

    /// A caller's normals (one per surfel, finite, non-zero; normalised to unit length).
    pub fn from_vectors(surface: &DigitalSurface, normals: Vec<[f64; 3]>) -> Result<NormalField> {
        if normals.len() != surface.len() {
            return Err(Error::InvalidArgument(format!(
                "{} normals for {} surfels",
                normals.len(),
                surface.len()
            )));
        }
        NormalField::from_point_vectors(normals)
    }

    /// Caller-supplied normals at arbitrary points (a caller's mesh vertices, for the heat
    /// method on an operator built on that mesh), normalised; each must be finite and non-zero.
    pub fn from_point_vectors(normals: Vec<[f64; 3]>) -> Result<NormalField> {
        let normals = normals
            .into_iter()
            .enumerate()
            .map(|(i, v)| {
                normalize(v).ok_or_else(|| {
                    Error::InvalidArgument(format!("normal {i} = {v:?} is zero or not finite"))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(NormalField { normals })
    }

    /// The integral-invariant covariance estimate (see [`IntegralInvariant`]).
    pub fn integral_invariant(
        surface: &DigitalSurface,
        estimator: &IntegralInvariant,
    ) -> Result<NormalField> {
        Ok(NormalField {
            normals: estimator.normals(surface)?,
        })
    }

    /// The unit normals, in surfel order.
    pub fn as_slice(&self) -> &[[f64; 3]] {
        &self.normals
    }

    /// Number of normals (= surfels).
    pub fn len(&self) -> usize {
        self.normals.len()
    }

    /// Whether the field is empty.
    pub fn is_empty(&self) -> bool {
        self.normals.is_empty()
    }

    /// Mean and maximum angle (degrees) between this field and `reference`, surfel by surfel.
    /// The angle is computed as `atan2(|a × b|, a·b)`, accurate also for tiny angles.
    pub fn angle_errors_deg(&self, reference: &NormalField) -> Result<(f64, f64)> {
        if reference.len() != self.len() || self.is_empty() {
            return Err(Error::InvalidArgument(format!(
                "comparing {} normals with {}",
                self.len(),
                reference.len()
            )));
        }
        let (sum, max) = self
            .normals
            .par_iter()
            .zip(&reference.normals)
            .map(|(a, b)| {
                let c = [
                    a[1] * b[2] - a[2] * b[1],
                    a[2] * b[0] - a[0] * b[2],
                    a[0] * b[1] - a[1] * b[0],
                ];
                let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
                s.atan2(d).to_degrees()
            })
            .fold(|| (0.0, 0.0f64), |(s, m), e| (s + e, m.max(e)))
            .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)));
        Ok((sum / self.len() as f64, max))
    }
}
