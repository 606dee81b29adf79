//! Multigrid convergence of the surfel-measure area on the unit sphere, for exact, II and trivial
//! normals; prints the markdown table of docs/results.md with fitted rates.
//!
//! ```sh
//! cargo run --release --example area_convergence            # h = 0.2 … 1/64
//! cargo run --release --example area_convergence -- --fine  # … down to 1/128
//! ```

use digilap::shape::{ImplicitShape, Sphere};
use digilap::{
    digitize, Adjacency, DigitalSurface, IntegralInvariant, NormalField, SurfelMeasures,
};
use std::time::Instant;

/// Least-squares slope of log|e| against log h.
fn rate(h: &[f64], e: &[f64]) -> f64 {
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = e.iter().map(|v| v.abs().ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn main() {
    let fine = std::env::args().any(|a| a == "--fine");
    let mut steps = vec![0.2, 0.1, 0.05, 0.025, 1.0 / 64.0];
    if fine {
        steps.push(1.0 / 128.0);
    }
    let sphere = Sphere::unit();
    let exact_area = sphere.area().expect("sphere area");
    println!("| h | surfels | exact normals: rel. error | II normals: rel. error | II mean angle | II time | trivial: area / 4π |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let (mut e_exact, mut e_ii) = (Vec::new(), Vec::new());
    for &h in &steps {
        let v = digitize(&sphere, &digilap::Digitization::step(h)).expect("digitize");
        let s = DigitalSurface::extract(v, Adjacency::Interior).expect("extract");
        let exact = NormalField::exact(&s, &sphere);
        let t = Instant::now();
        let ii = NormalField::integral_invariant(&s, &IntegralInvariant::dgtal(h).expect("ii"))
            .expect("ii");
        let secs = t.elapsed().as_secs_f64();
        let (angle, _) = ii.angle_errors_deg(&exact).expect("angles");
        let area = |n: &NormalField| SurfelMeasures::new(&s, n).expect("mu").total_area();
        let (a_exact, a_ii) = (area(&exact), area(&ii));
        let a_trivial = area(&NormalField::trivial(&s));
        e_exact.push((a_exact - exact_area) / exact_area);
        e_ii.push((a_ii - exact_area) / exact_area);
        println!(
            "| {h:.5} | {} | {:+.3e} | {:+.3e} | {angle:.4}° | {secs:.2} s | {:.4} |",
            s.len(),
            e_exact.last().unwrap(),
            e_ii.last().unwrap(),
            a_trivial / exact_area
        );
    }
    println!(
        "| fitted rate | | h^{:.2} | h^{:.2} | | | (no convergence) |",
        rate(&steps, &e_exact),
        rate(&steps, &e_ii)
    );
}
