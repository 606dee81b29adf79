//! # digilap-lab
//!
//! The paper's experiments on [`digilap`]: the multigrid convergence of the Laplace–Beltrami
//! operators on shapes with exact Laplacians ([`convergence`], the main job of the `digilap`
//! command) and the property table of the operators (Table 1: symmetry, definiteness, row sums,
//! linear precision; [`properties`]).

// Index loops over 3-vectors and small matrices read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod convergence;
pub mod properties;
