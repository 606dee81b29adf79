//! # digilap
//!
//! Laplace–Beltrami operators on digital surfaces — the boundaries of voxel sets — and the
//! geometry processing built on them, after *Heat kernel Laplace–Beltrami operator on digital
//! surfaces* (Caissard, Coeurjolly, Lachaud, Roussillon).
//!
//! The pipeline, one module per arrow:
//!
//! ```text
//! shape (implicit) ──digitize(grid)──▶ Volume ◀── .vol / .raw / images + selection / caller's mask
//! triangle mesh ──voxelize (winding number)──▶ Volume
//! shape (implicit) ──digitize (by bricks)──▶ SparseVolume (bricks of the shell, huge boxes)
//! Volume | SparseVolume ──extract──▶ DigitalSurface (surfels, centroids, trivial normals, adjacency, pointels)
//! DigitalSurface ──estimate──▶ NormalField (trivial | exact | integral invariant | caller's)
//! NormalField ──▶ SurfelMeasures μ(s) = h²·|n(s)·n_trivial(s)|
//! DigitalSurface ──▶ DualMesh (vertices = surfel centroids, faces = pointel rings)
//! {surface, measures, dual mesh} ──▶ LaplaceOperator ──▶ apply · CSR · diffusion · spectral · geodesic
//! per-surfel values ──transfer──▶ any points
//! ```
//!
//! ## The layers
//!
//! Modules in pipeline order; each is for one job and uses only the layers above it (and
//! [`context`], which every long computation reports to):
//!
//! | layer | modules | for |
//! |---|---|---|
//! | foundations | [`error`], [`numeric`], [`grid`], [`context`] | the error type; 3-vectors, jets, intervals; where a lattice sits; threads, progress, cancellation and the memory budget |
//! | inputs | [`expr`], [`shape`], [`volume`], [`image`], [`digitize`], [`mesh`], [`mesh_io`], [`voxelize`] | implicit shapes and their digitization; binary volumes and their readers; typed images and selections; a caller's triangle mesh, its files and its voxelization |
//! | surfaces | [`surface`], [`subvoxel`], [`dual_mesh`] | the digital surface and its cells; sub-voxel positions; the dual triangle mesh |
//! | geometry | [`normals`], [`measures`] | normal fields; surfel measures μ |
//! | operators | [`operators`], [`preconditioner`] | every Laplace–Beltrami operator behind [`LaplaceOperator`]; the kernel's near-field preconditioner |
//! | solvers | [`spectral`], [`diffusion`], [`geodesic`], [`transfer`] | eigenpairs (dense ones by the `digilap-dense-eigen` crate); heat steps; the heat method; values carried to other points |
//! | descriptors | [`shape_dna`], [`signatures`] | ShapeDNA/BrainPrint spectra, area and volume of every structure of a label map; heat and wave kernel signatures |
//! | reference | [`ground_truth`] | exact Laplace–Beltrami values to test against |
//!
//! Tuning constants (cost-model calibrations, thresholds) are crate-private; limits and defaults
//! a caller may need (e.g. [`volume::MAX_VOXELS`], [`spectral::MAX_DENSE`]) are public.
//!
//! ## Conventions
//! - A voxel is an integer point `p ∈ Z³`; with grid step `h` it sits at `h·p` (on a [`Grid`],
//!   at its origin plus its direction times the spacings times `p`).
//! - Gauss digitization of `X = {f ≤ 0}` keeps the voxels with `f(h·p) ≤ 0`.
//! - A surfel is an ordered pair (inside voxel `p`, outside voxel `q = p ± e_k`); its centroid is
//!   `h·(p + q)/2`, its trivial normal `q − p` (outward).
//! - Laplacians: `Δ = div ∇`, negative semi-definite, `L·1 = 0`.

// Index loops over 3-vectors and small matrices read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

// Foundations.
pub mod context;
pub mod error;
pub mod grid;
pub mod names;
pub mod numeric;
// Inputs.
pub mod digitize;
pub mod expr;
pub mod image;
pub mod mesh;
pub mod mesh_io;
pub mod shape;
pub mod volume;
pub mod voxelize;
// Surfaces.
pub mod dual_mesh;
pub mod subvoxel;
pub mod surface;
// Geometry.
pub mod measures;
pub mod normals;
// Operators.
pub mod operators;
pub mod preconditioner;
// The whole chain as one value.
pub mod pipeline;
// Solvers (the dense eigensolver is its own crate, `digilap-dense-eigen`).
pub mod diffusion;
pub mod geodesic;
pub mod spectral;
pub mod transfer;
// Descriptors: of segmented structures, of points.
pub mod shape_dna;
pub mod signatures;
// Reference.
pub mod ground_truth;

pub use context::Context;
pub use digitize::{
    digitize, digitize_function, digitize_points_function, Digitization, LatticeBox,
};
pub use dual_mesh::DualMesh;
pub use error::{Error, Result};
pub use grid::Grid;
pub use image::{Image, ImageData, ScalarType, Selection};
pub use measures::SurfelMeasures;
pub use names::Named;
pub use normals::{BallCentering, IiMethod, IiPlan, IntegralInvariant, NormalField};
pub use operators::LaplaceOperator;
pub use pipeline::{Input, Prepared, Recipe, Scales};
pub use shape::{parse_shape, ImplicitShape};
pub use surface::{Adjacency, DigitalSurface};
pub use volume::{SparseVolume, Volume, Voxels};
