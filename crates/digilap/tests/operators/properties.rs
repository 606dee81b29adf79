//! Properties every operator has (the paper's Table 1), errors, dense and block forms.

use super::*;

/// L·1 = 0, diag(w)·L symmetric, diagonal consistent with the CSR, POS where promised.
#[test]
fn property_table_on_the_sphere() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.2);
    let mu = exact_measures(&s, &sphere);
    for op in all_operators(&s, &sphere, &mu) {
        let name = op.name().to_string();
        let n = op.len();
        match op.points() {
            None => assert_eq!(n, s.len(), "{name}"),
            // The pointels of a sphere's quads: V − E + F = 2 with E = 2F.
            Some(p) => assert_eq!((n, p.len()), (s.len() + 2, s.len() + 2), "{name}"),
        }
        let ones = vec![1.0; n];
        let l1 = apply_to_vec(op.as_ref(), &ones).unwrap();
        let scale = op.diagonal().iter().fold(0.0f64, |m, d| m.max(d.abs()));
        assert!(
            l1.iter().all(|v| v.abs() < 1e-12 * scale),
            "{name}: L·1 ≠ 0"
        );
        let csr = op.to_csr(0.0).unwrap();
        let w = op.weights();
        let diag = op.diagonal();
        let mut max_asym = 0.0f64;
        let mut negative_offdiag = 0;
        for i in 0..n {
            assert!(
                (csr.get(i, i) - diag[i]).abs() <= 1e-12 * scale,
                "{name}: diagonal"
            );
            for k in csr.row_ptr[i]..csr.row_ptr[i + 1] {
                let j = csr.cols[k] as usize;
                if j != i && csr.vals[k] < 0.0 {
                    negative_offdiag += 1;
                }
                let a = w[i] * csr.vals[k];
                let b = w[j] * csr.get(j, i);
                max_asym = max_asym.max((a - b).abs());
            }
        }
        let wscale = w.iter().fold(0.0f64, |m, v| m.max(*v)) * scale;
        if op.is_self_adjoint() {
            assert!(
                max_asym <= 1e-12 * wscale,
                "{name}: diag(w)·L not symmetric ({max_asym})"
            );
        } else {
            assert!(max_asym > 1e-3 * wscale, "{name} claims no symmetry");
        }
        // CSR and apply agree on a non-trivial vector.
        let points = op
            .points()
            .map(|p| p.to_vec())
            .unwrap_or_else(|| s.centroids());
        let u: Vec<f64> = (0..n)
            .map(|i| points[i][2].cos() + 0.1 * i as f64 / n as f64)
            .collect();
        let mut a = vec![0.0; n];
        csr.mul_vec(&u, &mut a).unwrap();
        let b = apply_to_vec(op.as_ref(), &u).unwrap();
        let d = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(d <= 1e-11 * scale, "{name}: CSR ≠ apply ({d})");
        match name.as_str() {
            "combi" | "mesh" | "mesh-projected" | "heat" | "mean-value" | "intrinsic-delaunay" => {
                assert_eq!(negative_offdiag, 0, "{name}: POS")
            }
            "heat-extrapolated" | "polygonal" => {
                assert!(negative_offdiag > 0, "{name} is not POS")
            }
            "cotan" => {}
            other => panic!("{other}: no POS expectation"),
        }
    }
}

#[test]
fn combinatorial_counts_neighbours() {
    let s = surface(&Sphere::unit(), 0.2);
    let op = Combinatorial::new(&s);
    let mut e = vec![0.0; s.len()];
    e[5] = 1.0;
    let out = apply_to_vec(&op, &e).unwrap();
    assert_eq!(out[5], -4.0);
    for j in s.neighbors(5) {
        assert_eq!(out[j as usize], 1.0);
    }
    assert_eq!(out.iter().filter(|v| **v != 0.0).count(), 5);
}

#[test]
fn bad_arguments_are_errors() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.2);
    let mu = exact_measures(&s, &sphere);
    let op = KernelOperator::heat(&s, &mu, 0.05, KernelEvaluation::Exact).unwrap();
    let mut out = vec![0.0; s.len()];
    assert!(op.apply(&vec![0.0; s.len() - 1], &mut out).is_err());
    let mut bad = vec![0.0; s.len()];
    bad[3] = f64::NAN;
    assert!(op.apply(&bad, &mut out).is_err());
    assert!(KernelOperator::heat(&s, &mu, f64::NAN, KernelEvaluation::Exact).is_err());
    assert!(KernelOperator::heat(&s, &mu, -1.0, KernelEvaluation::Exact).is_err());
    assert!(KernelOperator::heat(
        &s,
        &mu,
        0.05,
        KernelEvaluation::Truncated { tolerance: 0.0 }
    )
    .is_err());
    assert!("heat-x".parse::<OperatorKind>().is_err());
    assert!("-3".parse::<KernelTime>().is_err());
    let inputs = OperatorInputs {
        surface: &s,
        mesh: None,
        measures: None,
        shape: None,
        normals: None,
    };
    assert!(build_operator(OperatorKind::Heat, &inputs, &OperatorOptions::default()).is_err());
    assert!(build_operator(
        OperatorKind::MeshProjected,
        &inputs,
        &OperatorOptions::default()
    )
    .is_err());
}

/// The symmetric dense form `S = −W^{1/2} L W^{−1/2}` (lower triangle) of every operator equals
/// the one built from its CSR, for the kernel operators' direct fill too, with and without a
/// drop tolerance; `S` is symmetric PSD-consistent (`S·√w = 0`).
#[test]
fn symmetric_dense_form_matches_the_csr() {
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.25);
    let mu = exact_measures(&s, &sphere);
    for op in all_operators(&s, &sphere, &mu) {
        if !op.is_self_adjoint() {
            let e = op.symmetric_dense_lower(0.0).unwrap_err().to_string();
            assert!(e.contains("not self-adjoint"), "{e}");
            continue;
        }
        for drop in [0.0, 1e-3] {
            let n = op.len();
            let dense = op.symmetric_dense_lower(drop).unwrap();
            let csr = op.to_csr(drop).unwrap();
            let w = op.weights();
            let mut reference = vec![0.0; n * n];
            for i in 0..n {
                for p in csr.row_ptr[i]..csr.row_ptr[i + 1] {
                    let j = csr.cols[p] as usize;
                    if j <= i {
                        reference[j * n + i] = -(w[i] / w[j]).sqrt() * csr.vals[p];
                    }
                }
            }
            let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (k, (a, b)) in dense.iter().zip(&reference).enumerate() {
                let (r, c) = (k % n, k / n);
                assert!(
                    (a - b).abs() <= 1e-12 * scale,
                    "{} drop {drop}: S[{r},{c}] = {a} vs {b}",
                    op.name()
                );
                if r < c {
                    assert_eq!(*a, 0.0);
                }
            }
            // S·√w = 0 (L·1 = 0).
            let sw: Vec<f64> = w.iter().map(|v| v.sqrt()).collect();
            for r in 0..n {
                let row: f64 = (0..n).map(|c| dense[r.min(c) * n + r.max(c)] * sw[c]).sum();
                assert!(
                    row.abs() <= 1e-10 * scale,
                    "{}: (S√w)_{r} = {row}",
                    op.name()
                );
            }
        }
    }
}

#[test]
fn block_application_equals_single_applications() {
    // Every operator kind (the kernel ones on their lattice passes or grid, the sparse ones by
    // the default loop): a block of three vectors gives each vector's single application.
    let sphere = Sphere::unit();
    let s = surface(&sphere, 0.2);
    let mu = exact_measures(&s, &sphere);
    let n = s.len();
    let columns: Vec<Vec<f64>> = (0..3)
        .map(|j| {
            (0..n)
                .map(|i| {
                    let p = s.position(i);
                    (p[0] * (j + 1) as f64).sin() + p[1] * p[2] - 0.1 * j as f64
                })
                .collect()
        })
        .collect();
    let block: Vec<f64> = columns.concat();
    let operators = all_operators(&s, &sphere, &mu);
    assert!(
        operators
            .iter()
            .any(|op| op.parameters().contains("separable-lattice")),
        "the lattice passes' block path is exercised"
    );
    // The surfel operators (polygonal's pointels are another size).
    for op in operators.into_iter().filter(|op| op.points().is_none()) {
        let mut out = vec![0.0; 3 * n];
        op.apply_block(&block, &mut out).unwrap();
        for (j, u) in columns.iter().enumerate() {
            let single = apply_to_vec(op.as_ref(), u).unwrap();
            let got = &out[j * n..(j + 1) * n];
            assert!(
                single
                    .iter()
                    .zip(got)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{}: vector {j} differs from its single application",
                op.name()
            );
        }
        // An empty block is nothing to do; a length that is not a multiple of n, mismatched
        // outputs and NaN are errors.
        op.apply_block(&[], &mut []).unwrap();
        assert!(op
            .apply_block(&block[..3 * n - 1], &mut out[..3 * n - 1])
            .is_err());
        assert!(op.apply_block(&block, &mut out[..2 * n]).is_err());
        let mut bad = block.clone();
        bad[n + 5] = f64::NAN;
        let err = op.apply_block(&bad, &mut out).unwrap_err().to_string();
        assert!(err.contains("vector 1"), "{err}");
    }
}
