//! The II moments' two paths on the unit sphere (DGtal's radius `3·h^0.33`, inner and outer
//! balls): time of each, the planner's estimates and choice, and the check that both give the
//! same normals (the moments are the same integers, so the angle between them is exactly 0).
//!
//! ```sh
//! cargo run --release --example ii_methods -- 0.05 0.025 0.0078125 0.00390625
//! ```

use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, DigitalSurface, IiMethod, IntegralInvariant, NormalField};
use std::time::Instant;

fn main() {
    let steps: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let steps = if steps.is_empty() {
        vec![0.05, 0.025]
    } else {
        steps
    };
    println!(
        "cores: {}",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!("| h | surfels | r (voxels) | balls | exact | FFT | exact / FFT | estimate exact / FFT | planner | FFT grid, memory | mean angle error | angle between paths |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---|---|---:|---:|");
    for h in steps {
        let v = digitize(&Sphere::unit(), &digilap::Digitization::step(h)).expect("digitize");
        let s = DigitalSurface::extract(v, Adjacency::Interior).expect("extract");
        let exact_normals = NormalField::exact(&s, &Sphere::unit());
        let ii = IntegralInvariant::dgtal(h).expect("ii");
        let plan = ii.plan(&s).expect("plan");
        let mut fields = Vec::new();
        let mut seconds = Vec::new();
        for method in [IiMethod::Exact, IiMethod::Fft] {
            let ii = IntegralInvariant { method, ..ii };
            let t = Instant::now();
            let n = NormalField::integral_invariant(&s, &ii).expect("ii normals");
            seconds.push(t.elapsed().as_secs_f64());
            fields.push(n);
        }
        let (mean, _) = fields[0].angle_errors_deg(&exact_normals).expect("angles");
        let (_, between) = fields[1].angle_errors_deg(&fields[0]).expect("angles");
        let g = plan.fft_grid;
        println!(
            "| {h} | {} | {:.1} | {} | {:.2} s | {:.2} s | {:.1} | {:.2} s / {:.2} s | {:?} | {}×{}×{}, {:.2} GB | {mean:.4}° | {between:.1e}° |",
            s.len(),
            ii.radius / h,
            plan.balls,
            seconds[0],
            seconds[1],
            seconds[0] / seconds[1],
            plan.exact_seconds,
            plan.fft_seconds,
            plan.method,
            g[0],
            g[1],
            g[2],
            plan.fft_bytes as f64 / 1e9,
        );
    }
}
