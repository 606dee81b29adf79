//! # digilap
//!
//! Laplace–Beltrami operators on digital surfaces — the boundaries of voxel sets — and the
//! geometry processing built on them, after *Heat kernel Laplace–Beltrami operator on digital
//! surfaces* (Caissard, Coeurjolly, Lachaud, Roussillon).
//!
//! The pipeline, one module per arrow:
//!
//! ```text
//! shape (implicit) ──digitize(h)──▶ Volume ◀── .vol / .raw / caller's mask
//! shape (implicit) ──digitize_sparse(h)──▶ SparseVolume (bricks of the shell, huge boxes)
//! Volume | SparseVolume ──extract──▶ DigitalSurface (surfels, centroids, trivial normals, adjacency, pointels)
//! DigitalSurface ──estimate──▶ NormalField (trivial | exact | integral invariant | caller's)
//! NormalField ──▶ SurfelMeasures μ(s) = h²·|n(s)·n_trivial(s)|
//! DigitalSurface ──▶ DualMesh (vertices = surfel centroids, faces = pointel rings)
//! ```
//!
//! ## Conventions
//! - A voxel is an integer point `p ∈ Z³`; with grid step `h` it sits at `h·p`.
//! - Gauss digitization of `X = {f ≤ 0}` keeps the voxels with `f(h·p) ≤ 0`.
//! - A surfel is an ordered pair (inside voxel `p`, outside voxel `q = p ± e_k`); its centroid is
//!   `h·(p + q)/2`, its trivial normal `q − p` (outward).
//! - Sign of Laplacians (later modules): `Δ = div ∇`, negative semi-definite, `L·1 = 0`.

// Index loops over 3-vectors and small matrices read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod context;
// The dense eigensolver's internals (panel and band sizes, the reductions, the bulge kernels)
// are crate-private; `--features internals` exposes them to the phase example and the bench.
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod dense_eigen;
#[cfg(not(feature = "internals"))]
pub(crate) mod dense_eigen;
pub mod diffusion;
pub mod digitize;
pub mod dual_mesh;
pub mod error;
pub mod expr;
pub mod geodesic;
pub mod grid;
pub mod ground_truth;
pub mod image;
pub mod measures;
pub mod mesh;
pub mod mesh_io;
pub mod normals;
pub mod numeric;
pub mod operators;
pub mod preconditioner;
pub mod shape;
pub mod spectral;
pub mod subvoxel;
pub mod surface;
pub mod transfer;
pub mod volume;
pub mod voxelize;

pub use context::Context;
pub use digitize::{
    digitize, digitize_brute_force, digitize_function, digitize_on, digitize_sparse,
    digitize_sparse_function, digitize_sparse_on, LatticeBox,
};
pub use dual_mesh::DualMesh;
pub use error::{Error, Result};
pub use grid::Grid;
pub use image::{Image, ImageData, ScalarType, Selection};
pub use measures::SurfelMeasures;
pub use normals::{BallCentering, IiMethod, IiPlan, IntegralInvariant, NormalField};
pub use operators::LaplaceOperator;
pub use shape::{parse_shape, ImplicitShape};
pub use surface::{Adjacency, DigitalSurface};
pub use volume::{SparseVolume, Volume, Voxels};
