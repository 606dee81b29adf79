//! Digitizes the unit sphere and extracts its digital surface, nothing else: the workload of the
//! foundation's performance target. Run under `/usr/bin/time -v` to read the peak memory:
//!
//! ```sh
//! cargo run --release --example digitize_extract -- 256
//! ```

use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, DigitalSurface};
use std::time::Instant;

fn main() {
    let inv_h: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(256.0);
    let start = Instant::now();
    let volume =
        digitize(&Sphere::unit(), &digilap::Digitization::step(1.0 / inv_h)).expect("digitize");
    let t_digitize = start.elapsed().as_secs_f64();
    let surface = DigitalSurface::extract(volume, Adjacency::Interior).expect("extract");
    let total = start.elapsed().as_secs_f64();
    println!(
        "h = 1/{inv_h}: {} surfels; digitize {t_digitize:.3} s, extract {:.3} s, total {total:.3} s ({} threads)",
        surface.len(),
        total - t_digitize,
        rayon::current_num_threads()
    );
}
