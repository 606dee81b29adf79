//! Spectral benchmarks on the paper's bunny setting (`bunny-64.vol`, h = 1, t = 3, II radius 6):
//! one heat-operator application by the separable lattice transform against the all-pairs
//! reference, and the first 100 eigenpairs by the block Krylov method; on `bunny-32.vol` the
//! Krylov method against dense diagonalisation (the reference) for 100 pairs. The dense
//! eigensolver alone is benched in its own crate (`cargo bench -p digilap-dense-eigen`);
//! `examples/dense_eigen_phases` measures it on the 13 236-surfel bunny-64's heat matrix.
//!
//! `cargo bench --bench spectral` (about 10 minutes: each Krylov sample on bunny-64 is ~30 s).

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::operators::{KernelEvaluation, KernelOperator, LaplaceOperator};
use digilap::spectral::{dense_eigenpairs, smallest_eigenpairs, EigenOptions};
use digilap::{Adjacency, DigitalSurface, IntegralInvariant, NormalField, SurfelMeasures, Volume};
use std::time::Duration;

fn bunny(file: &str, evaluation: KernelEvaluation) -> KernelOperator {
    let path = format!("{}/../../data/{file}", env!("CARGO_MANIFEST_DIR"));
    let s = DigitalSurface::extract(Volume::read_vol(&path).unwrap(), Adjacency::Interior).unwrap();
    let ii = IntegralInvariant {
        radius: 6.0,
        ..IntegralInvariant::dgtal(1.0).unwrap()
    };
    let mu = SurfelMeasures::new(&s, &NormalField::integral_invariant(&s, &ii).unwrap()).unwrap();
    KernelOperator::heat(&s, &mu, 3.0, evaluation).unwrap()
}

fn apply(c: &mut Criterion) {
    let fast = bunny("bunny-64.vol", KernelEvaluation::DEFAULT);
    let exact = bunny("bunny-64.vol", KernelEvaluation::Exact);
    let u: Vec<f64> = fast.points().iter().map(|p| (0.1 * p[1]).sin()).collect();
    let mut out = vec![0.0; u.len()];
    let mut g = c.benchmark_group(format!("bunny64_heat_t3_apply_n{}", u.len()));
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("separable_lattice", |b| {
        b.iter(|| fast.apply(&u, &mut out).unwrap())
    });
    g.bench_function("naive_all_pairs", |b| {
        b.iter(|| exact.apply(&u, &mut out).unwrap())
    });
    g.finish();
}

fn eigenpairs(c: &mut Criterion) {
    let small = bunny("bunny-32.vol", KernelEvaluation::DEFAULT);
    let mut g = c.benchmark_group(format!("bunny32_heat_t3_100_pairs_n{}", small.len()));
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    g.bench_function("krylov", |b| {
        b.iter(|| smallest_eigenpairs(&small, 100, &EigenOptions::default()).unwrap())
    });
    g.bench_function("dense_reference", |b| {
        b.iter(|| dense_eigenpairs(&small, Some(100), 0.0, 0).unwrap())
    });
    g.finish();
    let op = bunny("bunny-64.vol", KernelEvaluation::DEFAULT);
    let mut g = c.benchmark_group(format!("bunny64_heat_t3_100_pairs_n{}", op.len()));
    g.sample_size(10).measurement_time(Duration::from_secs(300));
    g.bench_function("krylov", |b| {
        b.iter(|| smallest_eigenpairs(&op, 100, &EigenOptions::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, apply, eigenpairs);
criterion_main!(benches);
