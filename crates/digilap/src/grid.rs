//! Where a lattice sits in space: per-axis spacing, an origin and an orthonormal direction.
//!
//! Lattice point `p ∈ Z³` (a voxel's index coordinates, or half-integers for surfels and
//! pointels) is at the world position `x(p) = origin + D·diag(s)·p` (length units). Two frames
//! follow from it:
//!
//! - the **grid frame** `y = diag(s)·p`: physical lengths along the index axes, no rotation and
//!   no translation. Every metric computation of the pipeline (kernels, dual-mesh triangulation,
//!   integral invariants) happens here, because distances do not depend on `D` or the origin:
//!   operators are then exactly invariant under the grid's rigid placement;
//! - the **world frame** `x = origin + D·y`: what callers see (positions, normals, the implicit
//!   shape a volume was digitized from).
//!
//! `D` may be a reflection (`det D = −1`); surfaces are oriented in the grid frame, so that
//! outward stays outward in both frames, and world triangles are listed in reversed order to stay
//! counter-clockwise from outside ([`Grid::is_reflection`]).

use crate::error::{Error, Result};

/// The placement of a lattice in space (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Length of a lattice step along each index axis (> 0).
    pub spacing: [f64; 3],
    /// World position of lattice point `(0, 0, 0)`.
    pub origin: [f64; 3],
    /// Direction matrix `D`, row-major (`direction[r][c]`): column `c` is index axis `c`'s unit
    /// direction in the world. Orthonormal (reflections allowed).
    pub direction: [[f64; 3]; 3],
}

/// The identity direction.
pub const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl Default for Grid {
    /// Unit spacing, origin 0, identity direction.
    fn default() -> Grid {
        Grid {
            spacing: [1.0; 3],
            origin: [0.0; 3],
            direction: IDENTITY,
        }
    }
}

impl Grid {
    /// The isotropic, axis-aligned grid of step `h` at the world origin (checked).
    pub fn isotropic(h: f64) -> Result<Grid> {
        Grid::with_spacing([h; 3])
    }

    /// An axis-aligned grid of the given spacing at the world origin (checked).
    pub fn with_spacing(spacing: [f64; 3]) -> Result<Grid> {
        let g = Grid {
            spacing,
            ..Grid::default()
        };
        g.check()?;
        Ok(g)
    }

    /// Checks finiteness, positive spacing and an orthonormal direction (to 1e-6).
    pub fn check(&self) -> Result<()> {
        if let Some(s) = self.spacing.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            return Err(Error::InvalidArgument(format!(
                "voxel spacing {s} must be finite and > 0"
            )));
        }
        if self
            .origin
            .iter()
            .chain(self.direction.iter().flatten())
            .any(|v| !v.is_finite())
        {
            return Err(Error::InvalidArgument(
                "grid origin and direction must be finite".into(),
            ));
        }
        let d = &self.direction;
        for a in 0..3 {
            for b in 0..3 {
                let dot: f64 = (0..3).map(|r| d[r][a] * d[r][b]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                if (dot - want).abs() > 1e-6 {
                    return Err(Error::InvalidArgument(format!(
                        "direction matrix {d:?} is not orthonormal"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Whether the three spacings agree to a relative 1e-9.
    pub fn is_isotropic(&self) -> bool {
        let s = self.spacing;
        (1..3).all(|a| (s[a] - s[0]).abs() <= 1e-9 * s[0])
    }

    /// Whether the direction is the identity (to 1e-9).
    pub fn is_identity_direction(&self) -> bool {
        (0..3).all(|r| (0..3).all(|c| (self.direction[r][c] - IDENTITY[r][c]).abs() <= 1e-9))
    }

    /// Whether world and grid frames coincide exactly (identity direction, origin 0): then no
    /// transform is applied at all, so results are bit for bit those of the grid frame.
    pub fn is_canonical(&self) -> bool {
        self.direction == IDENTITY && self.origin == [0.0; 3]
    }

    /// The largest spacing (the `h` of parameter rules such as the paper's `t = 0.1·h^{1/3}`).
    pub fn h_max(&self) -> f64 {
        self.spacing[0].max(self.spacing[1]).max(self.spacing[2])
    }

    /// The smallest spacing.
    pub fn h_min(&self) -> f64 {
        self.spacing[0].min(self.spacing[1]).min(self.spacing[2])
    }

    /// `det D` (±1).
    pub fn determinant(&self) -> f64 {
        let d = &self.direction;
        d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1])
            - d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0])
            + d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0])
    }

    /// Whether `D` reverses orientation (`det D < 0`).
    pub fn is_reflection(&self) -> bool {
        self.determinant() < 0.0
    }

    /// Grid-frame coordinates `diag(s)·p` of lattice coordinates `p`.
    #[inline]
    pub fn lattice_to_frame(&self, p: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| self.spacing[a] * p[a])
    }

    /// World position `origin + D·y` of grid-frame point `y` (`y` itself when canonical).
    #[inline]
    pub fn frame_to_world(&self, y: [f64; 3]) -> [f64; 3] {
        if self.is_canonical() {
            return y;
        }
        let v = self.vector_to_world(y);
        [0, 1, 2].map(|r| self.origin[r] + v[r])
    }

    /// World vector `D·v` of grid-frame vector `v`.
    #[inline]
    pub fn vector_to_world(&self, v: [f64; 3]) -> [f64; 3] {
        if self.direction == IDENTITY {
            return v;
        }
        let d = &self.direction;
        [0, 1, 2].map(|r| d[r][0] * v[0] + d[r][1] * v[1] + d[r][2] * v[2])
    }

    /// Grid-frame point `Dᵀ·(x − origin)` of world point `x`.
    #[inline]
    pub fn world_to_frame(&self, x: [f64; 3]) -> [f64; 3] {
        if self.is_canonical() {
            return x;
        }
        self.vector_to_frame([0, 1, 2].map(|r| x[r] - self.origin[r]))
    }

    /// Grid-frame vector `Dᵀ·v` of world vector `v`.
    #[inline]
    pub fn vector_to_frame(&self, v: [f64; 3]) -> [f64; 3] {
        if self.direction == IDENTITY {
            return v;
        }
        let d = &self.direction;
        [0, 1, 2].map(|c| d[0][c] * v[0] + d[1][c] * v[1] + d[2][c] * v[2])
    }

    /// Area of a lattice face normal to index axis `axis`: the product of the other two spacings.
    #[inline]
    pub fn face_area(&self, axis: usize) -> f64 {
        self.spacing[(axis + 1) % 3] * self.spacing[(axis + 2) % 3]
    }

    /// The rotation `R` (row-major) about the x, then y, then z axis by the given angles in
    /// degrees: `R = Rz·Ry·Rx`, for grids that digitize a shape in a rotated frame.
    pub fn rotation_degrees(rx: f64, ry: f64, rz: f64) -> [[f64; 3]; 3] {
        let (sx, cx) = rx.to_radians().sin_cos();
        let (sy, cy) = ry.to_radians().sin_cos();
        let (sz, cz) = rz.to_radians().sin_cos();
        let x = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
        let y = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
        let z = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
        mat_mul(&z, &mat_mul(&y, &x))
    }
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for (r, row) in c.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|m| a[r][m] * b[m][k]).sum();
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip_and_preserve_lengths() {
        let g = Grid {
            spacing: [0.5, 0.75, 1.25],
            origin: [-10.0, 20.5, 3.0],
            direction: Grid::rotation_degrees(20.0, -35.0, 50.0),
        };
        g.check().unwrap();
        assert!((g.determinant() - 1.0).abs() < 1e-12);
        let y = g.lattice_to_frame([3.0, -2.0, 7.5]);
        assert_eq!(y, [1.5, -1.5, 9.375]);
        let x = g.frame_to_world(y);
        let back = g.world_to_frame(x);
        assert!((0..3).all(|a| (back[a] - y[a]).abs() < 1e-12));
        let v = [0.3, -0.4, 1.2];
        let w = g.vector_to_world(v);
        let n = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        assert!((n(w) - n(v)).abs() < 1e-15);
        assert_eq!(g.face_area(0), 0.75 * 1.25);
        assert_eq!((g.h_max(), g.h_min()), (1.25, 0.5));
    }

    #[test]
    fn canonical_grids_transform_nothing_and_reflections_are_seen() {
        let g = Grid::isotropic(0.1).unwrap();
        assert!(g.is_canonical() && g.is_isotropic() && !g.is_reflection());
        let y = [0.1 * 3.0, -0.7, 1e-300];
        assert_eq!(g.frame_to_world(y), y);
        let mirror = Grid {
            direction: [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            ..g
        };
        assert!(mirror.is_reflection());
        assert_eq!(mirror.frame_to_world([1.0, 2.0, 3.0]), [-1.0, 2.0, 3.0]);
        for bad in [[0.0, 1.0, 1.0], [f64::NAN, 1.0, 1.0], [-1.0, 1.0, 1.0]] {
            assert!(Grid::with_spacing(bad).is_err());
        }
        let skew = Grid {
            direction: [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            ..g
        };
        assert!(skew.check().is_err());
    }
}
