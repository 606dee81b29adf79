//! The kernel-sum planner against measured times: for shapes of very different fill ratios,
//! every fast strategy (separable lattice passes, gridded FFT, truncated cells) is built and
//! applied once, next to the planner's estimates and its choice. The planner should never pick
//! a strategy more than 1.5× slower than the fastest (build + one application).
//!
//! ```sh
//! cargo run --release --features internals --example planner_strategies
//! ```
//!
//! Shapes (voxel units, h = 1, trivial measures): the unit sphere at h = 1/64 with t = 3 voxel²
//! and with the paper's t; torus-knot-256 (`data/`); a thin plate 240 × 240 × 3; 60 balls of
//! radius 5 scattered in a 256³ box.

use digilap::operators::{KernelEvaluation, KernelOperator, KernelTime};
use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, DigitalSurface, NormalField, SurfelMeasures, Volume};

fn plate() -> Volume {
    let dims = [250, 250, 13];
    let mut mask = vec![0u8; dims[0] * dims[1] * dims[2]];
    for z in 5..8 {
        for y in 5..245 {
            for x in 5..245 {
                mask[x + dims[0] * (y + dims[1] * z)] = 1;
            }
        }
    }
    Volume::from_mask(dims, [0; 3], 1.0, &mask).expect("plate volume")
}

fn blobs() -> Volume {
    let n = 256usize;
    let mut mask = vec![0u8; n * n * n];
    let mut state = 0x2545_f491_u64;
    let mut next = |m: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as usize % m
    };
    for _ in 0..60 {
        let c = [8 + next(n - 16), 8 + next(n - 16), 8 + next(n - 16)];
        for z in c[2] - 6..=c[2] + 6 {
            for y in c[1] - 6..=c[1] + 6 {
                for x in c[0] - 6..=c[0] + 6 {
                    let d2 = [x, y, z]
                        .iter()
                        .zip(c)
                        .map(|(&p, q)| (p as f64 - q as f64).powi(2))
                        .sum::<f64>();
                    if d2 <= 25.0 {
                        mask[x + n * (y + n * z)] = 1;
                    }
                }
            }
        }
    }
    Volume::from_mask([n; 3], [0; 3], 1.0, &mask).expect("blob volume")
}

fn report(name: &str, surface: &DigitalSurface, t: f64) {
    let mu = SurfelMeasures::new(surface, &NormalField::trivial(surface)).expect("measures");
    let op = KernelOperator::heat(surface, &mu, t, KernelEvaluation::DEFAULT).expect("operator");
    let u: Vec<f64> = (0..surface.len())
        .map(|i| {
            let p = surface.centroid(i);
            (p[0] / 10.0).sin() + (p[2] / 7.0).cos()
        })
        .collect();
    let (timings, chosen) = op.strategy_timings(&u).expect("timings");
    println!("{name}: n = {}, t = {t}, planner: {chosen}", surface.len());
    let best = timings
        .iter()
        .map(|s| s.build_seconds + s.apply_seconds)
        .fold(f64::INFINITY, f64::min);
    for s in &timings {
        let total = s.build_seconds + s.apply_seconds;
        println!(
            "  {:8} estimate {:10.3e}  build {:7.3} s  apply {:7.3} s  total/best {:5.2}  deviation {:.1e}",
            s.name, s.estimate, s.build_seconds, s.apply_seconds, total / best, s.deviation
        );
    }
}

fn main() {
    let h = 1.0 / 64.0;
    let sphere = DigitalSurface::extract(
        digitize(&Sphere::unit(), &digilap::Digitization::step(h)).expect("digitize"),
        Adjacency::Interior,
    )
    .expect("surface");
    report("unit sphere h = 1/64, t = 3 voxel²", &sphere, 3.0 * h * h);
    let paper = KernelTime::Paper.at(h, 1.0).expect("paper t");
    report("unit sphere h = 1/64, paper t", &sphere, paper);
    let knot = Volume::read_vol(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/torus-knot-256.vol"
    ))
    .expect("data/torus-knot-256.vol");
    let knot = DigitalSurface::extract(knot, Adjacency::Interior).expect("surface");
    report("torus-knot-256, t = 3", &knot, 3.0);
    let plate = DigitalSurface::extract(plate(), Adjacency::Interior).expect("surface");
    report("plate 240 × 240 × 3, t = 3", &plate, 3.0);
    let blobs = DigitalSurface::extract(blobs(), Adjacency::Interior).expect("surface");
    report("60 balls r = 5 in 256³, t = 3", &blobs, 3.0);
}
