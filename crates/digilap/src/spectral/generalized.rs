//! The generalized eigenproblem `K x = λ B x` with a sparse, non-diagonal mass matrix `B` (the
//! linear finite element method with the consistent mass, [`LinearFem`]).
//!
//! Shift-invert in symmetric form: with `P(K + σB)Pᵀ = R Rᵀ` (sparse supernodal Cholesky, `P`
//! the fill-reducing permutation), the operator `T = R⁻¹ P B Pᵀ R⁻ᵀ` is symmetric positive
//! definite and `T z = θ z` exactly when `K x = λ B x` with `λ = 1/θ − σ`, `x = Pᵀ R⁻ᵀ z`. Its
//! largest eigenvalues are the wanted smallest `λ`, found by the same block Krylov method as
//! the diagonal-mass problems. Each application is one forward and one backward triangular
//! solve and one product with `B`; no factorisation of `B` is needed.

use super::krylov::largest_eigenpairs;
use super::{default_block, finish_order, EigenOptions, Eigenpairs, SpectralTransform};
use crate::error::{ensure_positive, Error, Result};
use crate::operators::{LaplaceOperator, LinearFem, MassMatrix};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::SparseColMat;
use faer::{Conj, MatMut, Par, Side};

/// The first `k` eigenpairs of the linear finite element method on `fem`'s mesh with the
/// `mass` matrix: `λ ≥ 0` increasing (length⁻²), vectors `B`-orthonormal
/// (`xᵢᵀ B xⱼ = δᵢⱼ`), each vector's largest entry positive.
///
/// [`MassMatrix::Lumped`] is the cotan operator with barycentric areas and goes through
/// [`super::first_eigenpairs`]; [`MassMatrix::Consistent`] is solved in symmetric form (module
/// doc), with `options.transform`'s shift when one is given (else a hundredth of Weyl's
/// estimate of `λ_k`, as for the sparse operators). The returned
/// [`weights`](Eigenpairs::weights) are then the lumped masses (`B`'s row sums, for the
/// signatures' area sums) and the residuals are `‖K x − λ B x‖_{D⁻¹}` (`D` the lumped mass:
/// for a diagonal `B` the `‖L x + λ x‖_M` of the other methods).
///
/// Cost: one sparse Cholesky of `K + σB`, then per application two triangular solves and one
/// `O(nnz)` product, plus the Krylov method's orthogonalisation ([`super::smallest_eigenpairs`]).
pub fn fem_eigenpairs(
    fem: &LinearFem,
    mass: MassMatrix,
    k: usize,
    options: &EigenOptions,
) -> Result<Eigenpairs> {
    if mass == MassMatrix::Lumped {
        return super::first_eigenpairs(fem.lumped_operator(), k, options);
    }
    let n = fem.len();
    if k > n {
        return Err(Error::InvalidArgument(format!(
            "{k} eigenpairs asked of a mesh of {n} vertices"
        )));
    }
    let tolerance = ensure_positive("eigensolver tolerance", options.tolerance)?;
    let weights = fem.lumped_mass();
    if k == 0 {
        return Ok(finish_order(
            n,
            Vec::new(),
            Vec::new(),
            Vec::new(),
            weights,
            0,
            METHOD,
        ));
    }
    let mut clock = crate::numeric::timing::PhaseClock::start();
    let shift = match options.transform {
        SpectralTransform::ShiftInvert { shift: Some(s) } => ensure_positive("shift", s)?,
        _ => {
            // Weyl's estimate through the operator's own diagonal (see DEFAULT_SHIFT_FRACTION).
            let csr = fem.lumped_operator().to_csr(0.0)?;
            let trace_s: f64 = (0..n).map(|i| -csr.get(i, i)).sum();
            let estimate = std::f64::consts::PI * k as f64 * trace_s / (n as f64).powi(2);
            (super::DEFAULT_SHIFT_FRACTION * estimate).max(f64::MIN_POSITIVE)
        }
    };
    let block = options.block.unwrap_or(default_block(k)).clamp(1, n);
    let factor = crate::context::stage("eigenpairs: factorisation", 0.0, 0.1, || {
        ShiftedFactor::new(fem, shift)
    })?;
    clock.lap("eigenpairs: factorisation");
    let mut apply = |x: &[f64], out: &mut [f64]| factor.apply(fem, x, out);
    let found = crate::context::stage("eigenpairs", 0.1, 0.95, || {
        largest_eigenpairs(n, k, block, tolerance, options, true, &mut apply)
    })?;
    clock.extend(&found.phases);
    let values: Vec<f64> = found.values.iter().map(|t| 1.0 / t - shift).collect();
    let mut vectors = found.vectors;
    factor.back_transform(&mut vectors)?;
    // B-normalise, fix signs, measure the residuals.
    let mut residuals = Vec::with_capacity(k);
    let mut bx = vec![0.0; n];
    let mut kx = vec![0.0; n];
    for (col, &lambda) in vectors.chunks_exact_mut(n).zip(&values) {
        fem.apply_mass(col, &mut bx)?;
        let norm: f64 = col.iter().zip(&bx).map(|(a, b)| a * b).sum::<f64>().sqrt();
        let big = col
            .iter()
            .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
        let scale = if big < 0.0 { -1.0 / norm } else { 1.0 / norm };
        col.iter_mut().for_each(|v| *v *= scale);
        bx.iter_mut().for_each(|v| *v *= scale);
        fem.apply_stiffness(col, &mut kx)?;
        let r: f64 = kx
            .iter()
            .zip(&bx)
            .zip(weights)
            .map(|((a, b), w)| (a - lambda * b).powi(2) / w)
            .sum();
        residuals.push(r.sqrt());
    }
    clock.lap("normalisation and checks");
    let mut pairs = finish_order(
        n,
        values,
        vectors,
        residuals,
        weights,
        found.applications,
        METHOD,
    );
    pairs.phases = clock.into_phases();
    Ok(pairs)
}

const METHOD: &str = "krylov-shift-invert-consistent-mass";

/// `P(K + σB)Pᵀ = R Rᵀ`, supernodal (for its separate triangular solves).
struct ShiftedFactor {
    n: usize,
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    /// `perm[i]`: the original index of permuted row `i` (identity when faer did not permute).
    perm: Vec<usize>,
}

impl ShiftedFactor {
    fn new(fem: &LinearFem, shift: f64) -> Result<ShiftedFactor> {
        let n = fem.len();
        let triplets = fem.shifted_lower_triplets(shift)?;
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
            .map_err(|e| Error::InvalidArgument(format!("sparse matrix: {e:?}")))?;
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| Error::InvalidArgument(format!("symbolic Cholesky: {e:?}")))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let par = crate::context::faer_parallelism();
        let mut buffer = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
        )
        .map_err(|_| Error::TooLarge("the Cholesky factorisation's workspace".into()))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut buffer),
                Default::default(),
            )
            .map_err(|e| {
                Error::InvalidArgument(format!(
                    "sparse Cholesky of K + σB failed ({e:?}): the stiffness is not positive \
                     semi-definite"
                ))
            })?;
        let perm = match symbolic.perm() {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        Ok(ShiftedFactor {
            n,
            symbolic,
            values,
            perm,
        })
    }

    fn factor(&self) -> Result<SupernodalLltRef<'_, usize, f64>> {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => Ok(SupernodalLltRef::new(s, &self.values)),
            SymbolicCholeskyRaw::Simplicial(_) => Err(Error::InvalidArgument(
                "the Cholesky factorisation is not supernodal".into(),
            )),
        }
    }

    fn scratch(&self, cols: usize) -> Result<MemBuffer> {
        let req = match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => s.solve_in_place_scratch::<f64>(cols, Par::Seq),
            SymbolicCholeskyRaw::Simplicial(_) => faer::dyn_stack::StackReq::EMPTY,
        };
        MemBuffer::try_new(req)
            .map_err(|_| Error::TooLarge("a triangular solve's workspace".into()))
    }

    /// `out = T·y = R⁻¹ P B Pᵀ R⁻ᵀ y` for a column-major block `y`.
    fn apply(&self, fem: &LinearFem, y: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.n;
        let cols = y.len() / n;
        let factor = self.factor()?;
        let mut buffer = self.scratch(cols)?;
        let mut w = y.to_vec();
        factor.l_transpose_solve_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut w, n, cols),
            Par::Seq,
            MemStack::new(&mut buffer),
        );
        let mut u = vec![0.0; n];
        let mut v = vec![0.0; n];
        for (wc, oc) in w.chunks_exact(n).zip(out.chunks_exact_mut(n)) {
            for (i, &p) in self.perm.iter().enumerate() {
                u[p] = wc[i];
            }
            fem.apply_mass(&u, &mut v)?;
            for (i, &p) in self.perm.iter().enumerate() {
                oc[i] = v[p];
            }
        }
        factor.l_solve_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(out, n, cols),
            Par::Seq,
            MemStack::new(&mut buffer),
        );
        Ok(())
    }

    /// `z ← Pᵀ R⁻ᵀ z` for each column of a column-major block.
    fn back_transform(&self, z: &mut [f64]) -> Result<()> {
        let n = self.n;
        if n == 0 {
            return Ok(());
        }
        let cols = z.len() / n;
        let factor = self.factor()?;
        let mut buffer = self.scratch(cols)?;
        factor.l_transpose_solve_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(z, n, cols),
            Par::Seq,
            MemStack::new(&mut buffer),
        );
        let mut tmp = vec![0.0; n];
        for col in z.chunks_exact_mut(n) {
            for (i, &p) in self.perm.iter().enumerate() {
                tmp[p] = col[i];
            }
            col.copy_from_slice(&tmp);
        }
        Ok(())
    }
}
