//! Voxelization of triangle meshes by the generalized winding number: the fast path (a
//! hierarchy with third-order far fields and the block fill) against the brute-force exact sum
//! at every voxel, on a small grid, in the same run; then the fast path alone at resolution 256
//! on an 81 920-face icosphere and a 102 400-face torus (the issue's ≤ 5 s target).
//!
//! `cargo bench --bench meshes`

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::mesh::TriangleMesh;
use digilap::voxelize::{voxelize, voxelize_brute_force, MeshGrid};
use std::time::Duration;

fn against_brute_force(c: &mut Criterion) {
    let mesh = TriangleMesh::icosphere(1.0, 3).unwrap();
    let grid = MeshGrid::Resolution(32);
    assert_eq!(
        voxelize(&mesh, grid).unwrap(),
        voxelize_brute_force(&mesh, grid).unwrap()
    );
    let mut g = c.benchmark_group("voxelize_icosphere1280_res32");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("fast", |b| b.iter(|| voxelize(&mesh, grid).unwrap()));
    g.bench_function("brute_force", |b| {
        b.iter(|| voxelize_brute_force(&mesh, grid).unwrap())
    });
    g.finish();
}

fn resolution_256(c: &mut Criterion) {
    for (label, mesh) in [
        ("icosphere81920", TriangleMesh::icosphere(1.0, 6).unwrap()),
        (
            "torus102400",
            TriangleMesh::torus(1.0, 0.4, 320, 160).unwrap(),
        ),
    ] {
        let v = voxelize(&mesh, MeshGrid::Resolution(256)).unwrap();
        eprintln!(
            "{label}: {} triangles, {:?} voxels, {} inside",
            mesh.triangle_count(),
            v.dims(),
            v.inside_count()
        );
        let mut g = c.benchmark_group(format!("voxelize_{label}_res256"));
        g.sample_size(10).measurement_time(Duration::from_secs(20));
        g.bench_function("fast", |b| {
            b.iter(|| voxelize(&mesh, MeshGrid::Resolution(256)).unwrap())
        });
        g.finish();
    }
}

criterion_group!(benches, against_brute_force, resolution_256);
criterion_main!(benches);
