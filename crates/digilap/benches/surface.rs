//! Foundation benchmarks: digitization (fast vs brute-force reference) and surface extraction.
//!
//! Run with `cargo bench --bench surface`; each group prints the time of the fast path and of the
//! naive reference measured in the same run.

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, DigitalSurface, DualMesh, Volume};
use std::time::Duration;

fn sphere_256(c: &mut Criterion) {
    let h = 1.0 / 256.0;
    let mut g = c.benchmark_group("unit_sphere_h1_256");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("digitize_and_extract", |b| {
        b.iter(|| {
            let v = digitize(&Sphere::unit(), &digilap::Digitization::step(h)).unwrap();
            DigitalSurface::extract(v, Adjacency::Interior)
                .unwrap()
                .len()
        })
    });
    g.bench_function("digitize", |b| {
        b.iter(|| {
            digitize(&Sphere::unit(), &digilap::Digitization::step(h))
                .unwrap()
                .inside_count()
        })
    });
    g.bench_function("digitize_brute_force_reference", |b| {
        b.iter(|| {
            digitize(
                &Sphere::unit(),
                &digilap::Digitization::step(h).by_brute_force(),
            )
            .unwrap()
            .inside_count()
        })
    });
    g.finish();
}

fn bunny_128(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/bunny-128.vol");
    let Ok(vol) = Volume::read_vol(path) else {
        eprintln!("skipping bunny-128: {path} not found");
        return;
    };
    let vol = std::sync::Arc::new(vol);
    let mut g = c.benchmark_group("bunny_128");
    g.bench_function("extract", |b| {
        b.iter(|| {
            DigitalSurface::extract(vol.clone(), Adjacency::Interior)
                .unwrap()
                .len()
        })
    });
    let s = DigitalSurface::extract(vol.clone(), Adjacency::Interior).unwrap();
    g.bench_function("dual_mesh", |b| {
        b.iter(|| DualMesh::from_surface(&s).unwrap().triangles().len())
    });
    g.finish();
}

criterion_group!(benches, sphere_256, bunny_128);
criterion_main!(benches);
