//! Where the time of the dense eigendecomposition goes: faer's three phases (tridiagonalisation,
//! tridiagonal divide and conquer, back-transformation) on the leading `N × N` block of the
//! symmetric heat matrix of bunny-64 (t = 3, II radius 6), with the parameters given, and
//! digilap's blocked tridiagonalisation (`dense_eigen`) against faer's.
//!
//! ```sh
//! cargo run --release --example dense_eigen_phases -- N [RECURSION_THRESHOLD]
//! cargo run --release --example dense_eigen_phases -- N 0 one-stage|band[B]|csr
//! ```

use digilap::operators::{KernelEvaluation, KernelOperator, LaplaceOperator};
use digilap::{Adjacency, DigitalSurface, IntegralInvariant, NormalField, SurfelMeasures, Volume};
use digilap_dense_eigen::Reduction;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, tridiag, ComputeEigenvectors, SelfAdjointEvdParams};
use faer::{Auto, Conj, Mat};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let size: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(4000);
    let threshold: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(128);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/bunny-64.vol");
    let s = DigitalSurface::extract(Volume::read_vol(path).unwrap(), Adjacency::Interior).unwrap();
    let mut ii = IntegralInvariant::dgtal(1.0).unwrap();
    ii.radius = 6.0;
    let mu = SurfelMeasures::new(&s, &NormalField::integral_invariant(&s, &ii).unwrap()).unwrap();
    let op = KernelOperator::heat(&s, &mu, 3.0, KernelEvaluation::DEFAULT).unwrap();
    let n = size.min(op.len());
    let w = op.weights().to_vec();
    let start = Instant::now();
    let csr = op.to_csr(0.0).unwrap();
    println!(
        "to_csr: {:.2} s ({} entries)",
        start.elapsed().as_secs_f64(),
        csr.vals.len()
    );
    if args.get(3).map(String::as_str) == Some("csr") {
        let start = Instant::now();
        let pairs = digilap::spectral::dense_eigenpairs(&op, Some(1), 0.0, 0);
        println!(
            "(dense_eigenpairs, k = 1: {:.2} s)",
            start.elapsed().as_secs_f64()
        );
        drop(pairs);
        return;
    }
    let mut a = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        for p in csr.row_ptr[i]..csr.row_ptr[i + 1] {
            let j = csr.cols[p] as usize;
            if j < n && j <= i {
                a[(i, j)] = -(w[i] / w[j]).sqrt() * csr.vals[p];
            }
        }
    }
    let par = faer::get_global_parallelism();
    let mode = args.get(3).map(String::as_str);
    if let Some(reduction) = match mode {
        Some("one-stage") => Some(Reduction::OneStage),
        Some(m) if m.starts_with("band") => Some(Reduction::TwoStage {
            band: m[4..].parse().unwrap_or(digilap_dense_eigen::BAND),
        }),
        _ => None,
    } {
        // digilap's pipeline alone.
        let lower: Vec<f64> = (0..n * n).map(|k| a[(k % n, k / n)]).collect();
        let e = digilap_dense_eigen::symmetric_eigen_with(lower, n, reduction).unwrap();
        let total: f64 = e.phases.iter().map(|p| p.1).sum();
        let phases: Vec<String> = e
            .phases
            .iter()
            .map(|(name, s)| format!("{name} {s:.2} s"))
            .collect();
        println!(
            "n = {n}, {reduction:?}: {}; total {total:.2} s",
            phases.join(", ")
        );
        return;
    }
    let copy: Vec<f64> = (0..n * n).map(|k| a[(k % n, k / n)]).collect();
    println!("n = {n}, parallelism {par:?}, recursion threshold {threshold}");

    // Phase 1: tridiagonalisation (Householder, blocked).
    let start = Instant::now();
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n, n);
    let mut householder = Mat::<f64>::zeros(bs, n - 1);
    let mut mem = MemBuffer::new(tridiag::tridiag_in_place_scratch::<f64>(
        n,
        par,
        Default::default(),
    ));
    tridiag::tridiag_in_place(
        a.as_mut(),
        householder.as_mut(),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    );
    let t1 = start.elapsed().as_secs_f64();

    // Phase 1 again with digilap's blocked reduction (what `dense_eigenpairs` uses).
    let start = Instant::now();
    let mut blocked = copy;
    let mut taus = vec![0.0; n - 1];
    digilap_dense_eigen::tridiagonalize(&mut blocked, n, &mut taus, par);
    let t1_blocked = start.elapsed().as_secs_f64();
    let agree = (0..n)
        .map(|k| (blocked[k * n + k] - a[(k, k)]).abs())
        .fold(0.0f64, f64::max);
    println!(
        "tridiagonalisation: faer {t1:.2} s, digilap (blocked, panel {}) {t1_blocked:.2} s; \
         max |diagonal difference| {agree:.2e}",
        digilap_dense_eigen::PANEL
    );

    // Phase 2: divide and conquer on the tridiagonal matrix.
    let start = Instant::now();
    let diag: Vec<f64> = (0..n).map(|i| a[(i, i)]).collect();
    let sub: Vec<f64> = (0..n)
        .map(|i| if i + 1 < n { a[(i + 1, i)] } else { 0.0 })
        .collect();
    let mut values = vec![0.0; n];
    let mut u = Mat::<f64>::zeros(n, n);
    let params = SelfAdjointEvdParams {
        recursion_threshold: threshold,
        ..Auto::<f64>::auto()
    };
    let mut mem = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(
        n,
        ComputeEigenvectors::Yes,
        par,
        params.into(),
    ));
    evd::tridiagonal_self_adjoint_evd(
        faer::ColRef::from_slice(&diag).as_diagonal(),
        faer::ColRef::from_slice(&sub).as_diagonal(),
        faer::ColMut::from_slice_mut(&mut values).as_diagonal_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut mem),
        params.into(),
    )
    .unwrap();
    let t2 = start.elapsed().as_secs_f64();

    // Phase 3: back-transformation U ← Q·U.
    let start = Instant::now();
    faer::linalg::householder::apply_block_householder_sequence_on_the_left_in_place_with_conj(
        a.as_ref().submatrix(1, 0, n - 1, n - 1),
        householder.as_ref(),
        Conj::No,
        u.as_mut().subrows_mut(1, n - 1),
        par,
        MemStack::new(&mut mem),
    );
    let t3 = start.elapsed().as_secs_f64();
    let nf = n as f64;
    println!(
        "tridiagonalisation {t1:.2} s ({:.1} GFLOP/s), divide and conquer {t2:.2} s, \
         back-transformation {t3:.2} s ({:.1} GFLOP/s); λ ∈ [{:.3e}, {:.3e}]",
        4.0 / 3.0 * nf.powi(3) / t1 / 1e9,
        2.0 * nf.powi(3) / t3 / 1e9,
        values[0],
        values[n - 1]
    );
}
