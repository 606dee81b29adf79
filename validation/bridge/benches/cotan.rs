//! Side-by-side cotan assembly (stiffness + barycentric areas) on the same dual meshes:
//! digilap vs CGAL 5.5 vs OpenMesh 9, in one run. Inputs: bunny-128 (`data/`) and the
//! unit sphere at h = 1/128. The references start from their own halfedge mesh (built once,
//! outside the timing); digilap from its indexed triangles. Each assembles a sorted sparse matrix
//! (digilap: its CSR; CGAL/OpenMesh: Eigen's `setFromTriplets`, the usual route). The mesh
//! construction of the references is timed separately.
//!
//! Run: `cargo bench -p digilap-validation --bench cotan`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use digilap::operators::{Cotan, VertexArea};
use digilap::{digitize, parse_shape, Adjacency, DigitalSurface, Digitization, DualMesh, Volume};
use digilap_validation::{Library, ReferenceMesh};
use std::hint::black_box;

fn meshes() -> Vec<(&'static str, DualMesh)> {
    let mut out = Vec::new();
    let bunny = format!("{}/../../data/bunny-128.vol", env!("CARGO_MANIFEST_DIR"));
    match Volume::read_vol(&bunny) {
        Ok(v) => {
            let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
            out.push(("bunny-128", DualMesh::from_surface(&s).unwrap()));
        }
        Err(e) => eprintln!("skipping bunny-128: {e}"),
    }
    let sphere = parse_shape("sphere").unwrap();
    let s = DigitalSurface::extract(
        digitize(sphere.as_ref(), &Digitization::step(1.0 / 128.0)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    out.push(("sphere-h1/128", DualMesh::from_surface(&s).unwrap()));
    out
}

fn cotan_assembly(c: &mut Criterion) {
    eprintln!(
        "cores: {}",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    for (name, mesh) in meshes() {
        eprintln!(
            "{name}: {} vertices, {} triangles",
            mesh.vertex_count(),
            mesh.triangles().len()
        );
        let mut group = c.benchmark_group(format!("cotan_assembly/{name}"));
        group.sample_size(10);
        group.bench_function("digilap", |b| {
            b.iter(|| black_box(Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap()))
        });
        for library in [Library::Cgal, Library::OpenMesh] {
            let reference =
                ReferenceMesh::new(library, mesh.positions(), mesh.triangles()).unwrap();
            group.bench_function(BenchmarkId::new(format!("{library:?}"), "assembly"), |b| {
                b.iter(|| black_box(reference.assemble(false).unwrap()))
            });
            group.bench_function(
                BenchmarkId::new(format!("{library:?}"), "mesh build"),
                |b| {
                    b.iter(|| {
                        black_box(
                            ReferenceMesh::new(library, mesh.positions(), mesh.triangles())
                                .unwrap(),
                        )
                    })
                },
            );
        }
        group.finish();
    }
}

criterion_group!(benches, cotan_assembly);
criterion_main!(benches);
