//! The voxelization route on an icosphere, measured: eigenvalues of the heat-extrapolated
//! operator (t = 0.02, II measures) against l(l+1), and the M-orthonormality of the 25 first
//! eigenvectors carried back to the icosphere's vertices, under its own lumped mass (and with
//! that mass rescaled to the digital area, which isolates the transfer's own error).
//!
//! `cargo run --release --example mesh_transfer -- 0.025` (voxel size h, default 0.05).
//! Measured on 2 cores: h = 0.05 in a few seconds (4.5e-3), h = 0.025 in 1 min (1.7e-3),
//! h = 0.0125 in 20 min (120 414 surfels, 3.6e-4).

use digilap::mesh::TriangleMesh;
use digilap::operators::{
    build_operator, KernelTime, OperatorInputs, OperatorKind, OperatorOptions, VertexArea,
};
use digilap::spectral::{orthonormality_defect, smallest_eigenpairs, EigenOptions};
use digilap::transfer::Transfer;
use digilap::voxelize::MeshGrid;
use digilap::{Adjacency, DigitalSurface, IntegralInvariant, NormalField, SurfelMeasures, Volume};
use std::time::Instant;

fn main() -> digilap::Result<()> {
    let h: f64 = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("h"))
        .unwrap_or(0.05);
    let start = Instant::now();
    let mesh = TriangleMesh::icosphere(1.0, 6)?;
    let surface = DigitalSurface::extract(
        Volume::from_mesh(&mesh, MeshGrid::Step(h))?,
        Adjacency::Interior,
    )?;
    let normals = NormalField::integral_invariant(&surface, &IntegralInvariant::dgtal(h)?)?;
    let mu = SurfelMeasures::new(&surface, &normals)?;
    let options = OperatorOptions {
        t: KernelTime::Value(0.02),
        ..Default::default()
    };
    let inputs = OperatorInputs {
        surface: &surface,
        mesh: None,
        measures: Some(&mu),
        shape: None,
        normals: None,
    };
    let op = build_operator(OperatorKind::HeatExtrapolated, &inputs, &options)?;
    let pairs = smallest_eigenpairs(op.as_ref(), 25, &EigenOptions::default())?;
    let worst = (1..25)
        .map(|i| {
            let l = (i as f64).sqrt().floor();
            (pairs.values()[i] - l * (l + 1.0)).abs() / (l * (l + 1.0))
        })
        .fold(0.0, f64::max);
    let transfer = Transfer::new(&surface, Some(&mu), mesh.positions(), None)?;
    let mass = mesh.vertex_areas(VertexArea::Barycentric);
    let moved: Vec<Vec<f64>> = (0..25)
        .map(|i| transfer.apply(pairs.vector(i)))
        .collect::<digilap::Result<_>>()?;
    let ratio = mu.total_area() / mesh.area();
    let vectors: Vec<&[f64]> = moved.iter().map(Vec::as_slice).collect();
    let defect = orthonormality_defect(&vectors, &mass)?;
    let scaled: Vec<f64> = mass.iter().map(|m| m * ratio).collect();
    let rescaled = orthonormality_defect(&vectors, &scaled)?;
    println!(
        "h = {h}: {} surfels; eigenvalues l ≤ 4 within {:.2} % of l(l+1); transferred \
         eigenvectors M-orthonormal to {defect:.2e} (digital area error {:.2e}; {rescaled:.2e} \
         with the mass rescaled to the digital area); {:.1} s",
        surface.len(),
        100.0 * worst,
        (ratio - 1.0).abs(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
