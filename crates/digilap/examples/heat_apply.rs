//! Times one application of the heat operator (fast path vs exact) on the unit sphere.
//!
//! ```sh
//! cargo run --release --example heat_apply -- 0.025
//! ```

use digilap::operators::{apply_to_vec, KernelEvaluation, KernelOperator, KernelTime};
use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, DigitalSurface, Digitization, NormalField, SurfelMeasures};
use std::time::Instant;

fn main() {
    let h: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.025);
    let exact_too = !std::env::args().any(|a| a == "--no-exact");
    let sphere = Sphere::unit();
    let s = DigitalSurface::extract(
        digitize(&sphere, &Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let mu = SurfelMeasures::new(&s, &NormalField::exact(&s, &sphere)).unwrap();
    let t = KernelTime::Paper.at(h, 1.0).unwrap();
    let u: Vec<f64> = (0..s.len()).map(|i| s.centroid(i)[2].cos()).collect();
    let start = Instant::now();
    let fast = KernelOperator::heat(&s, &mu, t, KernelEvaluation::DEFAULT).unwrap();
    let build = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let a = apply_to_vec(&fast, &u).unwrap();
    let apply = start.elapsed().as_secs_f64();
    use digilap::LaplaceOperator;
    println!(
        "N = {}, t = {t:.5}: fast build {build:.3} s, apply {apply:.3} s [{}]",
        s.len(),
        fast.parameters()
    );
    // Exact rows (1 % of them) as the reference where the full naive product is too slow.
    let rows: Vec<usize> = (0..s.len()).step_by(100).collect();
    let exact_rows = KernelOperator::heat(&s, &mu, t, KernelEvaluation::Exact)
        .unwrap()
        .apply_rows_exact(&u, &rows)
        .unwrap();
    let max = exact_rows.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = rows
        .iter()
        .zip(&exact_rows)
        .fold(0.0f64, |m, (&r, e)| m.max((a[r] - e).abs()));
    println!(
        "on {} exact rows: max |fast − exact| / max |exact| = {:.2e}",
        rows.len(),
        err / max
    );
    if exact_too {
        let exact = KernelOperator::heat(&s, &mu, t, KernelEvaluation::Exact).unwrap();
        let start = Instant::now();
        let b = apply_to_vec(&exact, &u).unwrap();
        let ex = start.elapsed().as_secs_f64();
        let max = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        println!(
            "exact apply {ex:.3} s; max |fast − exact| / max |exact| = {:.2e}",
            err / max
        );
    }
}
