//! Normal estimation benchmarks: the integral-invariant estimator (fast path) against its naive
//! `O((r/h)³)` reference in the same run, on the unit sphere with DGtal's parameters.
//!
//! `cargo bench --bench normals`

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, DigitalSurface, IntegralInvariant, NormalField};
use std::time::Duration;

fn sphere_surface(h: f64) -> DigitalSurface {
    DigitalSurface::extract(
        digitize(&Sphere::unit(), &digilap::Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap()
}

fn integral_invariant(c: &mut Criterion) {
    for (h, naive) in [(0.1, true), (0.05, true), (0.025, false)] {
        let s = sphere_surface(h);
        let ii = IntegralInvariant::dgtal(h).unwrap();
        let mut g = c.benchmark_group(format!("ii_unit_sphere_h{h}"));
        g.sample_size(10).measurement_time(Duration::from_secs(10));
        g.bench_function("fast", |b| {
            b.iter(|| NormalField::integral_invariant(&s, &ii).unwrap().len())
        });
        if naive {
            g.bench_function("naive_reference", |b| {
                b.iter(|| ii.moments_naive(&s).unwrap().len())
            });
        }
        g.finish();
    }
}

criterion_group!(benches, integral_invariant);
criterion_main!(benches);
