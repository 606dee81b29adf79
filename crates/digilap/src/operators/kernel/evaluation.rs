//! How kernel sums are evaluated: exact, truncated, fast (the tolerance each guarantees).

use super::*;

/// How kernel sums are evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KernelEvaluation {
    /// All pairs, no approximation (the reference).
    Exact,
    /// Pairs within a tolerance-derived radius, with `max |Lu − L_exact u| ≤ ε·max |L_exact u|`
    /// guaranteed for every applied vector.
    Truncated {
        /// The relative tolerance ε (finite, > 0).
        tolerance: f64,
    },
    /// Gaussian gridding with FFT (near-linear in N), with the same guarantee
    /// `max |Lu − L_exact u| ≤ ε·max |L_exact u|`, verified a posteriori; small problems and
    /// grids too large for memory are summed directly (exactly).
    Fast {
        /// The relative tolerance ε (finite, > 0).
        tolerance: f64,
    },
    /// Like [`Fast`](Self::Fast) but always gridded when the grid fits, even where direct
    /// summation would be cheaper (for tests and benchmarks of the gridding itself).
    Gridded {
        /// The relative tolerance ε (finite, > 0).
        tolerance: f64,
    },
}

/// The method of a [`KernelEvaluation`] without its tolerance: what a front end names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EvaluationMethod {
    /// [`KernelEvaluation::Fast`].
    #[default]
    Fast,
    /// [`KernelEvaluation::Truncated`].
    Truncated,
    /// [`KernelEvaluation::Exact`].
    Exact,
}

crate::named!(
    EvaluationMethod,
    "kernel evaluation",
    [
        (
            EvaluationMethod::Fast,
            "fast",
            "fast transforms (gridding + FFT, separable lattice passes), tolerance verified"
        ),
        (
            EvaluationMethod::Truncated,
            "truncated",
            "cut-off radius from the tolerance, verified"
        ),
        (
            EvaluationMethod::Exact,
            "exact",
            "all pairs (the reference)"
        ),
    ]
);

impl EvaluationMethod {
    /// The evaluation by this method at relative tolerance `tolerance` (ignored by `Exact`;
    /// checked when an operator is built).
    pub fn with_tolerance(self, tolerance: f64) -> KernelEvaluation {
        match self {
            EvaluationMethod::Fast => KernelEvaluation::Fast { tolerance },
            EvaluationMethod::Truncated => KernelEvaluation::Truncated { tolerance },
            EvaluationMethod::Exact => KernelEvaluation::Exact,
        }
    }
}

impl KernelEvaluation {
    /// The default of the library and the command line: fast, ε = 1e-9.
    pub const DEFAULT: KernelEvaluation = KernelEvaluation::Fast { tolerance: 1e-9 };

    pub(super) fn check(self) -> Result<()> {
        match self {
            KernelEvaluation::Exact => Ok(()),
            KernelEvaluation::Truncated { tolerance }
            | KernelEvaluation::Fast { tolerance }
            | KernelEvaluation::Gridded { tolerance } => {
                ensure_positive("kernel tolerance", tolerance)?;
                if tolerance >= 1.0 {
                    return Err(Error::InvalidArgument(format!(
                        "kernel tolerance must be < 1, got {tolerance}"
                    )));
                }
                Ok(())
            }
        }
    }
}
