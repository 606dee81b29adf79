//! Ball moments and what a normal is made from: covariance, smallest eigenvector, orientation.

use super::*;

/// Zeroth, first and second moments of a voxel set relative to an integer origin (voxel units).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Moments {
    /// Number of voxels.
    pub count: i64,
    /// `Σ d` with `d` the voxel offset from the origin.
    pub first: [i64; 3],
    /// `Σ d dᵀ`.
    pub second: [[i64; 3]; 3],
}

impl Moments {
    /// The same moments relative to `origin − shift` (offsets grow by `shift`).
    pub(super) fn shifted(&self, shift: [i64; 3]) -> Moments {
        let mut m = *self;
        for i in 0..3 {
            m.first[i] += self.count * shift[i];
            for j in 0..3 {
                m.second[i][j] += self.first[i] * shift[j]
                    + shift[i] * self.first[j]
                    + self.count * shift[i] * shift[j];
            }
        }
        m
    }

    /// Covariance matrix `Σ d dᵀ / n − mean meanᵀ` (voxel units²).
    pub fn covariance(&self) -> [[f64; 3]; 3] {
        let n = self.count as f64;
        let mean = self.first.map(|v| v as f64 / n);
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = self.second[i][j] as f64 / n - mean[i] * mean[j];
            }
        }
        c
    }
}

/// Eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix, unit length.
pub fn smallest_eigenvector(c: [[f64; 3]; 3]) -> [f64; 3] {
    let m = Matrix3::from_fn(|i, j| c[i][j]);
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imin();
    let v = eig.eigenvectors.column(k);
    [v[0], v[1], v[2]]
}

/// Mean offset of the balls' inside voxels from the surfel centroid (voxel units): it points
/// into the shape.
pub(super) fn inward_offset(balls: &[Moments; 2], trivial: [f64; 3]) -> [f64; 3] {
    let mut d = [0.0; 3];
    for m in balls.iter().filter(|m| m.count > 0) {
        for a in 0..3 {
            // Moments are relative to the inner voxel; the centroid is half a voxel outward.
            d[a] += m.first[a] as f64 / m.count as f64 - 0.5 * trivial[a];
        }
    }
    d
}

/// Orients the eigenvector like the trivial normal where that is unambiguous (angle < 60°);
/// otherwise — a voxel sticking out of a smooth surface has trivial normals perpendicular to the
/// true one — away from the inside mass of the balls, and like the trivial normal as last resort.
pub(super) fn orient(n: [f64; 3], trivial: [f64; 3], inward: [f64; 3]) -> [f64; 3] {
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let t = dot(n, trivial);
    let flip = if t.abs() >= 0.5 {
        t < 0.0
    } else {
        let i = dot(n, inward);
        if i != 0.0 {
            i > 0.0
        } else {
            t < 0.0
        }
    };
    if flip {
        n.map(|v| -v)
    } else {
        n
    }
}

/// The mean of the covariance matrices of a surfel's non-empty balls (DGtal averages the inner
/// and outer balls' covariances; the covariance of their union would add the spread between the
/// two centres along the trivial normal and bias the estimate).
pub fn surfel_covariance(balls: &[Moments; 2]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    let used: Vec<&Moments> = balls.iter().filter(|m| m.count > 0).collect();
    for m in &used {
        let cm = m.covariance();
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += cm[i][j] / used.len() as f64;
            }
        }
    }
    c
}
