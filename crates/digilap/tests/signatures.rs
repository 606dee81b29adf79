//! Heat and wave kernel signatures on a digital sphere: the heat kernel's diagonal against the
//! sphere's (constant over the surface, Σ_l (2l+1)/(4πr²)·e^(−l(l+1)t/r²) truncated at the same
//! pairs), the scaling law, and the wave kernel's unit mass at every energy.

use digilap::shape_dna::{shape_dna, ShapeDnaOptions, Structure};
use digilap::signatures::{
    default_heat_times, default_wave_energies, heat_kernel_signature, wave_kernel_signature,
};
use digilap::spectral::Eigenpairs;
use digilap::{Grid, Image, ImageData};

const N: usize = 28;
const RADIUS: f64 = 9.0;

/// The first `k` eigenpairs of a digitized ball of radius 9 voxels at the given spacing.
fn ball_pairs(spacing: f64, k: usize) -> Eigenpairs {
    let c = [13.6, 14.2, 13.9];
    let mut data = Vec::new();
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                let d2 = [x, y, z]
                    .iter()
                    .zip(c)
                    .map(|(&p, c)| (p as f64 - c).powi(2))
                    .sum::<f64>();
                data.push(i32::from(d2 <= RADIUS * RADIUS));
            }
        }
    }
    let image = Image::new(
        [N; 3],
        ImageData::I32(data),
        Grid::isotropic(spacing).unwrap(),
    )
    .unwrap();
    let options = ShapeDnaOptions {
        k,
        eigenvectors: true,
        ..ShapeDnaOptions::default()
    };
    let rows = shape_dna(&image, &[Structure::new("ball", &[1])], &options).unwrap();
    rows[0].eigenpairs.clone().unwrap()
}

/// The sphere's heat kernel diagonal truncated at degree `l_max`.
fn sphere_hks(r: f64, t: f64, l_max: usize) -> f64 {
    (0..=l_max)
        .map(|l| {
            let l = l as f64;
            (2.0 * l + 1.0) / (4.0 * std::f64::consts::PI * r * r)
                * (-l * (l + 1.0) * t / (r * r)).exp()
        })
        .sum()
}

#[test]
fn the_sphere_s_heat_kernel_signature_is_constant_and_exact() {
    // 16 pairs: the complete eigenspaces of degrees 0 to 3 (1 + 3 + 5 + 7).
    let pairs = ball_pairs(1.0, 16);
    let times: Vec<f64> = [0.05, 0.2, 1.0]
        .iter()
        .map(|f| f * RADIUS * RADIUS)
        .collect();
    let hks = heat_kernel_signature(&pairs, &times, false).unwrap();
    let weights = pairs.weights();
    for (t, values) in times.iter().zip(&hks) {
        let exact = sphere_hks(RADIUS, *t, 3);
        let worst = values
            .iter()
            .map(|v| (v - exact).abs() / exact)
            .fold(0.0, f64::max);
        assert!(worst < 0.04, "t = {t}: worst relative deviation {worst}");
        // Its M-weighted sum is the heat trace Σ e^(−λt) exactly (M-orthonormal φ).
        let mass: f64 = values.iter().zip(weights).map(|(v, w)| v * w).sum();
        let trace: f64 = pairs.values().iter().map(|l| (-l * t).exp()).sum();
        assert!((mass - trace).abs() < 1e-9 * trace, "{mass} vs {trace}");
    }
    let scaled = heat_kernel_signature(&pairs, &times, true).unwrap();
    for values in &scaled {
        let mass: f64 = values.iter().zip(weights).map(|(v, w)| v * w).sum();
        assert!((mass - 1.0).abs() < 1e-9, "scaled HKS mass {mass}");
    }
}

/// Scaling the shape by s: HKS_s(x, s²t) = HKS(x, t)/s², point by point.
#[test]
fn the_heat_kernel_signature_scales_as_the_theory_says() {
    let s = 0.5;
    let (unit, small) = (ball_pairs(1.0, 16), ball_pairs(s, 16));
    let times = [2.0, 10.0, 40.0];
    let scaled_times: Vec<f64> = times.iter().map(|t| s * s * t).collect();
    let a = heat_kernel_signature(&unit, &times, false).unwrap();
    let b = heat_kernel_signature(&small, &scaled_times, false).unwrap();
    for (a, b) in a.iter().zip(&b) {
        for (x, y) in a.iter().zip(b) {
            assert!((y * s * s - x).abs() <= 1e-6 * x, "{x} vs {}", y * s * s);
        }
    }
}

#[test]
fn the_wave_kernel_signature_has_unit_mass_at_every_energy_and_samplings_are_standard() {
    let pairs = ball_pairs(1.0, 30);
    let (energies, sigma) = default_wave_energies(&pairs, 100).unwrap();
    let values = pairs.values();
    let (first, max) = (values[1], values[29]);
    assert!((sigma - 7.0 * (max.ln() - first.ln()) / 100.0).abs() < 1e-12);
    assert!((energies[0] - (first.ln() + 2.0 * sigma)).abs() < 1e-12);
    assert!((energies[99] - (max.ln() - 2.0 * sigma)).abs() < 1e-12);
    // Few energies: the shrink is capped at a quarter of the range, the energies increase.
    let (few, _) = default_wave_energies(&pairs, 3).unwrap();
    let quarter = (max.ln() - first.ln()) / 4.0;
    assert!((few[0] - (first.ln() + quarter)).abs() < 1e-12 && few[0] < few[1] && few[1] < few[2]);
    let wks = wave_kernel_signature(&pairs, &energies, sigma).unwrap();
    assert_eq!((wks.len(), wks[0].len()), (100, pairs.dimension()));
    for (e, w) in energies.iter().zip(&wks) {
        let mass: f64 = w.iter().zip(pairs.weights()).map(|(v, m)| v * m).sum();
        assert!((mass - 1.0).abs() < 1e-10, "energy {e}: mass {mass}");
        assert!(w.iter().all(|v| *v >= 0.0));
    }
    let times = default_heat_times(&pairs, 5).unwrap();
    let c = 4.0 * std::f64::consts::LN_10;
    assert!((times[0] - c / max).abs() < 1e-12 * times[0]);
    assert!((times[4] - c / first).abs() < 1e-12 * times[4]);
    assert!((times[2] - (times[0] * times[4]).sqrt()).abs() < 1e-9 * times[2]);
    // Refusals.
    assert!(heat_kernel_signature(&pairs, &[0.0], false).is_err());
    assert!(heat_kernel_signature(&pairs, &[f64::NAN], false).is_err());
    assert!(wave_kernel_signature(&pairs, &[1.0], 0.0).is_err());
    assert!(wave_kernel_signature(&pairs, &[f64::INFINITY], 1.0).is_err());
    assert!(wave_kernel_signature(&pairs, &[1e6], 0.01).is_err());
    assert!(default_wave_energies(&pairs, 0).is_err());
}
