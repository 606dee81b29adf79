//! Anisotropic grids keep the fast path: one heat application (t = 3, trivial μ) on bunny-128
//! resampled to spacing (1, 1, 2) (every other z slice) against the isotropic bunny-64, in the
//! same run, and the isotropic bunny-128 (the same object at the finer z sampling). Compare the
//! time per surfel (the group names carry the surfel counts; the strategies are printed).
//!
//! `cargo bench --bench geometry`

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::operators::{KernelEvaluation, KernelOperator, LaplaceOperator};
use digilap::{Adjacency, DigitalSurface, Grid, NormalField, SurfelMeasures, Volume};
use std::time::Duration;

fn data(name: &str) -> String {
    format!("{}/../../data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Every other z slice of `volume`, on spacing (1, 1, 2).
fn half_slices(volume: &Volume) -> Volume {
    let [nx, ny, nz] = volume.dims();
    let kept = nz.div_ceil(2);
    let mut mask = Vec::with_capacity(nx * ny * kept);
    for k in (0..nz).step_by(2) {
        mask.extend_from_slice(&volume.data()[nx * ny * k..nx * ny * (k + 1)]);
    }
    Volume::from_mask([nx, ny, kept], [0; 3], 2.0, &mask)
        .unwrap()
        .with_grid(Grid::with_spacing([1.0, 1.0, 2.0]).unwrap())
        .unwrap()
}

fn heat_apply(c: &mut Criterion) {
    let bunny64 = Volume::read_vol(data("bunny-64.vol")).unwrap();
    let full128 = Volume::read_vol(data("bunny-128.vol")).unwrap();
    let bunny128 = half_slices(&full128);
    for (label, volume) in [
        ("isotropic_bunny64", bunny64),
        ("spacing_1_1_2_bunny128", bunny128),
        ("isotropic_bunny128", full128),
    ] {
        let s = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
        let mu = SurfelMeasures::new(&s, &NormalField::trivial(&s)).unwrap();
        let op = KernelOperator::heat(&s, &mu, 3.0, KernelEvaluation::DEFAULT).unwrap();
        let u: Vec<f64> = s.centroids().iter().map(|p| (0.1 * p[2]).cos()).collect();
        let mut out = vec![0.0; s.len()];
        eprintln!("{label}: {} surfels, {}", s.len(), op.parameters());
        let mut g = c.benchmark_group(format!("heat_apply_t3_{label}_n{}", s.len()));
        g.sample_size(20).measurement_time(Duration::from_secs(10));
        g.bench_function("apply", |b| b.iter(|| op.apply(&u, &mut out).unwrap()));
        g.finish();
    }
}

criterion_group!(benches, heat_apply);
criterion_main!(benches);
