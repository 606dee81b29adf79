//! II normal accuracy and timing on the unit sphere, for both ball centrings.
//!
//! ```sh
//! cargo run --release --example ii_accuracy -- 0.05 0.025
//! ```

use digilap::shape::Sphere;
use digilap::{digitize, Adjacency, BallCentering, DigitalSurface, IntegralInvariant, NormalField};
use std::time::Instant;

fn main() {
    let steps: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let steps = if steps.is_empty() {
        vec![0.1, 0.05, 0.025]
    } else {
        steps
    };
    for h in steps {
        let v = digitize(&Sphere::unit(), &digilap::Digitization::step(h)).expect("digitize");
        let s = DigitalSurface::extract(v, Adjacency::Interior).expect("extract");
        let exact = NormalField::exact(&s, &Sphere::unit());
        for centering in [BallCentering::InnerOuter, BallCentering::Centroid] {
            let ii = IntegralInvariant {
                centering,
                ..IntegralInvariant::dgtal(h).expect("ii")
            };
            let t = Instant::now();
            let n = NormalField::integral_invariant(&s, &ii).expect("ii");
            let secs = t.elapsed().as_secs_f64();
            let (mean, max) = n.angle_errors_deg(&exact).expect("angles");
            println!(
                "h = {h}: N = {}, r = {:.4} ({:.1} voxels), {centering:?}: mean {mean:.4}°, max {max:.4}°, {secs:.3} s",
                s.len(),
                ii.radius,
                ii.radius / h
            );
        }
    }
}
