//! One implicit diffusion step of the heat operator on bunny-128 (the issue's target: ≤ 5 s).
//!
//! ```sh
//! cargo run --release --example bunny_diffusion
//! ```

use digilap::diffusion::implicit_step;
use digilap::operators::{KernelEvaluation, KernelOperator, KernelTime};
use digilap::{Adjacency, DigitalSurface, IntegralInvariant, NormalField, SurfelMeasures, Volume};
use std::time::Instant;

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/bunny-128.vol");
    let s = DigitalSurface::extract(
        Volume::read_vol(path).expect("bunny-128"),
        Adjacency::Interior,
    )
    .unwrap();
    let start = Instant::now();
    let mu = SurfelMeasures::new(
        &s,
        &NormalField::integral_invariant(&s, &IntegralInvariant::dgtal(1.0).unwrap()).unwrap(),
    )
    .unwrap();
    let t_mu = start.elapsed().as_secs_f64();
    // `--t3` adds the paper's bunny setting t = 3 (voxel units), much slower: there the
    // truncation radius is ~20 voxels and the FFT grid ~280³.
    let mut times = vec![("paper", KernelTime::Paper.at(1.0, 1.0).unwrap())];
    if std::env::args().any(|a| a == "--t3") {
        times.push(("t = 3", 3.0));
    }
    for (name, t) in times {
        let start = Instant::now();
        let op = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
        let build = start.elapsed().as_secs_f64();
        let mut g0 = vec![0.0; s.len()];
        g0[s.len() / 2] = 1.0 / mu.values()[s.len() / 2];
        let start = Instant::now();
        let (_, rep) = implicit_step(&op, &g0, 10.0 * t, 1e-10, 1000).unwrap();
        println!(
            "bunny-128 ({} surfels), {name}: measures {t_mu:.2} s, operator {build:.2} s, one implicit step (τ = 10t) {:.2} s in {} CG iterations",
            s.len(),
            start.elapsed().as_secs_f64(),
            rep.iterations
        );
    }
}
