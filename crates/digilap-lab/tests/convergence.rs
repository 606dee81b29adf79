//! The paper's convergence behaviour (Fig. 3) as numbers: on the unit sphere from h = 0.1 to
//! 0.025, the Richardson-extrapolated heat operator converges at least linearly, the heat
//! operator at the rate of its O(t) = O(h^{1/3}) bias, and COMBI does not converge.

use digilap::expr::Expr;
use digilap::operators::OperatorKind;
use digilap::parse_shape;
use digilap::pipeline::NormalSource;
use digilap_lab::convergence::{fitted_rate, run, Record, Setup, Variant};

fn rate(records: &[Record], variant: Variant, function: &str) -> (f64, f64) {
    let points: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| r.variant == variant && r.function == function)
        .map(|r| (r.h, r.l2))
        .collect();
    assert_eq!(points.len(), 5, "{variant:?} {function}");
    let finest = points
        .iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|p| p.1)
        .unwrap();
    (fitted_rate(&points), finest)
}

#[test]
fn heat_operators_converge_at_their_rates_and_combi_does_not() {
    let sphere = parse_shape("sphere").unwrap();
    let functions: Vec<Expr> = ["cos(z)", "x^2", "exp(x)"]
        .iter()
        .map(|f| Expr::parse(f).unwrap())
        .collect();
    let steps: Vec<f64> = (2..=6).map(|k| 0.2 * 0.5f64.powf(k as f64 / 2.0)).collect();
    assert!((steps[0] - 0.1).abs() < 1e-12 && (steps[4] - 0.025).abs() < 1e-12);
    let combi = Variant {
        kind: OperatorKind::Combi,
        measure: None,
    };
    let heat = Variant {
        kind: OperatorKind::Heat,
        measure: Some(NormalSource::Exact),
    };
    let extrapolated = Variant {
        kind: OperatorKind::HeatExtrapolated,
        measure: Some(NormalSource::Ii),
    };
    let records = run(
        sphere.as_ref(),
        &functions,
        &[combi, heat, extrapolated],
        &steps,
        &Setup::default(),
        |_, _, _| {},
    )
    .unwrap();
    assert_eq!(records.len(), 5 * 3 * 3);
    for f in ["cos(z)", "x^2", "exp(x)"] {
        let (r_ext, e_ext) = rate(&records, extrapolated, f);
        let (r_heat, e_heat) = rate(&records, heat, f);
        let (r_combi, e_combi) = rate(&records, combi, f);
        println!("{f}: heat-extrapolated {r_ext:.3}, heat {r_heat:.3}, combi {r_combi:.3}");
        assert!(r_ext >= 0.9, "{f}: heat-extrapolated (ii) rate {r_ext}");
        assert!(
            (0.2..=0.5).contains(&r_heat),
            "{f}: heat (exact) rate {r_heat}"
        );
        // COMBI: no convergence (a flat or negative rate) and an O(1) error at h = 0.025.
        assert!(r_combi < 0.1, "{f}: combi rate {r_combi}");
        assert!(e_combi > 0.5, "{f}: combi error {e_combi}");
        // The errors are ordered as in the paper's figure at the finest step.
        assert!(
            e_ext < e_heat && e_heat < e_combi,
            "{f}: {e_ext} {e_heat} {e_combi}"
        );
    }
}

/// The spectral fidelity table's claims on the unit sphere at h = 0.025 (30 102 surfels): the
/// extrapolated heat operator's first 25 eigenvalues are closer to l(l+1) than the cotan
/// operator's, the polygonal operator's closer still; mean-value has none (not self-adjoint),
/// mesh-projected is left out above its size limit, and a shape without a known spectrum is an
/// error.
#[test]
fn spectral_fidelity_on_the_unit_sphere() {
    use digilap_lab::convergence::{spectral_fidelity, SPECTRAL_COUNT, SPECTRAL_OFF_LATTICE_LIMIT};
    let sphere = parse_shape("sphere").unwrap();
    let v = |kind, measure| Variant { kind, measure };
    let variants = [
        v(OperatorKind::Cotan, None),
        v(OperatorKind::HeatExtrapolated, Some(NormalSource::Ii)),
        v(OperatorKind::Polygonal, Some(NormalSource::Ii)),
        v(OperatorKind::MeanValue, None),
        v(OperatorKind::MeshProjected, None),
    ];
    let records = spectral_fidelity(
        sphere.as_ref(),
        &variants,
        &[0.025],
        &Setup::default(),
        SPECTRAL_COUNT,
        |_, _, _| {},
    )
    .unwrap();
    assert_eq!(records.len(), variants.len());
    let mean = |i: usize| records[i].mean_relative_error.unwrap();
    let (cotan, extrapolated, polygonal) = (mean(0), mean(1), mean(2));
    assert!(
        extrapolated < cotan && polygonal < extrapolated,
        "cotan {cotan}, heat-extrapolated {extrapolated}, polygonal {polygonal}"
    );
    assert!(
        cotan > 0.05 && extrapolated < 0.015,
        "{cotan} {extrapolated}"
    );
    assert_eq!(records[0].exact[..4], [0.0, 2.0, 2.0, 2.0]);
    assert_eq!(records[0].exact[24], 20.0);
    assert!(records[0].eigenvalues[0].abs() < 1e-8);
    assert!(records[3].mean_relative_error.is_none() && records[3].note.is_some());
    assert!(records[4].n > SPECTRAL_OFF_LATTICE_LIMIT && records[4].eigenvalues.is_empty());
    let torus = parse_shape("torus").unwrap();
    assert!(spectral_fidelity(
        torus.as_ref(),
        &variants[..1],
        &[0.1],
        &Setup::default(),
        SPECTRAL_COUNT,
        |_, _, _| {}
    )
    .is_err());
}
