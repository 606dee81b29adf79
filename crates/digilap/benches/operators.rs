//! Operator benchmarks on the unit sphere (paper's t, exact μ), each with its naive reference in
//! the same run: the heat operator's fast path (gridding + FFT, ε = 1e-9) against all-pairs sums
//! (on a subset of rows at h = 1/128), and the cotan CSR assembly of a 1.2 M-vertex dual mesh.
//!
//! `cargo bench --bench operators`

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::operators::{
    Cotan, KernelEvaluation, KernelOperator, KernelTime, LaplaceOperator, VertexArea,
};
use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, DigitalSurface, DualMesh, NormalField, SurfelMeasures};
use std::time::Duration;

fn sphere(h: f64) -> (DigitalSurface, SurfelMeasures, Vec<f64>) {
    let s = DigitalSurface::extract(
        digitize(&Sphere::unit(), &digilap::Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let mu = SurfelMeasures::new(&s, &NormalField::exact(&s, &Sphere::unit())).unwrap();
    let u = (0..s.len()).map(|i| s.centroid(i)[2].cos()).collect();
    (s, mu, u)
}

fn heat(c: &mut Criterion) {
    for (h, label, full_naive) in [(0.025, "h0.025", true), (1.0 / 128.0, "h1_128", false)] {
        let (s, mu, u) = sphere(h);
        let t = KernelTime::Paper.at(h, 1.0).unwrap();
        let fast = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
        let exact = KernelOperator::heat(&s, &mu, t, KernelEvaluation::Exact).unwrap();
        let mut out = vec![0.0; s.len()];
        let mut g = c.benchmark_group(format!("heat_apply_{label}_n{}", s.len()));
        g.sample_size(10).measurement_time(Duration::from_secs(15));
        g.bench_function("fast", |b| b.iter(|| fast.apply(&u, &mut out).unwrap()));
        if full_naive {
            g.bench_function("naive_all_pairs", |b| {
                b.iter(|| exact.apply(&u, &mut out).unwrap())
            });
        } else {
            // 1 % of the rows; the full naive product costs 100× this.
            let rows: Vec<usize> = (0..s.len()).step_by(100).collect();
            g.bench_function("naive_all_pairs_1_percent_of_rows", |b| {
                b.iter(|| exact.apply_rows_exact(&u, &rows).unwrap())
            });
        }
        g.finish();
    }
}

fn cotan_assembly(c: &mut Criterion) {
    let s = DigitalSurface::extract(
        digitize(&Sphere::unit(), &digilap::Digitization::step(1.0 / 256.0)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let mesh = DualMesh::from_surface(&s).unwrap();
    let mut g = c.benchmark_group(format!("cotan_assembly_n{}", mesh.vertex_count()));
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    g.bench_function("rows", |b| {
        b.iter(|| {
            Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric)
                .unwrap()
                .len()
        })
    });
    g.bench_function("triplets_reference", |b| {
        b.iter(|| {
            Cotan::new_reference(mesh.positions(), mesh.triangles(), VertexArea::Barycentric)
                .unwrap()
                .len()
        })
    });
    g.finish();
}

criterion_group!(benches, heat, cotan_assembly);
criterion_main!(benches);
