//! The paper's convergence experiment (Fig. 3): operators applied to functions extended from a
//! shape to its digital surfaces at decreasing grid steps, errors against the exact
//! Laplace–Beltrami operator.

use digilap::dual_mesh::DualMesh;
use digilap::error::{Error, Result};
use digilap::expr::Expr;
use digilap::ground_truth::GroundTruth;
use digilap::measures::SurfelMeasures;
use digilap::normals::{IntegralInvariant, NormalField};
use digilap::operators::{
    apply_to_vec, build_operator, LaplaceOperator, OperatorInputs, OperatorKind, OperatorOptions,
};
use digilap::pipeline::{IiRule, NormalSource};
use digilap::shape::ImplicitShape;
use digilap::surface::{Adjacency, DigitalSurface};
use digilap::Named;
use digilap::{digitize, Digitization};
use std::time::Instant;

/// How each grid step's surface, normals and operators are built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// Operator options (kernel time, evaluation, cotan areas).
    pub operators: OperatorOptions,
    /// Surfel adjacency.
    pub adjacency: Adjacency,
    /// The II ball, its radius `k·h^α` taken at length scale ℓ = 1 (the experiment's shapes
    /// are of unit size: DGtal's rule).
    pub ii: IiRule,
}

impl Default for Setup {
    /// The paper's: its kernel time `0.1·h^{1/3}` (the experiment's shapes are of unit size, so
    /// the scale-aware default would differ only by ℓ ≈ 1), interior adjacency, DGtal's II
    /// radius `3·h^0.33`.
    fn default() -> Setup {
        Setup {
            operators: OperatorOptions {
                t: digilap::operators::KernelTime::Paper,
                ..OperatorOptions::default()
            },
            adjacency: Adjacency::Interior,
            ii: IiRule {
                k: digilap::normals::integral_invariant::DEFAULT_K,
                ..IiRule::default()
            },
        }
    }
}

impl Setup {
    /// The II estimator at grid step `h`.
    pub fn integral_invariant(&self, h: f64) -> Result<IntegralInvariant> {
        Ok(self.ii.estimator(self.ii.radius_at(h, 1.0)?))
    }
}

/// One curve of the experiment: an operator with its measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    /// The operator.
    pub kind: OperatorKind,
    /// Its normals: the heat operators' measures, `polygonal`'s corrected normals (`None`: the
    /// kind needs none).
    pub measure: Option<NormalSource>,
}

impl Variant {
    /// The paper's Fig. 3 set plus the extrapolated heat operator: COMBI, COT, MESH, MESH^P,
    /// heat (II μ), heat (exact μ), heat-extrapolated (II μ).
    pub fn paper_set() -> Vec<Variant> {
        use NormalSource as M;
        use OperatorKind as K;
        vec![
            Variant {
                kind: K::Combi,
                measure: None,
            },
            Variant {
                kind: K::Cotan,
                measure: None,
            },
            Variant {
                kind: K::Mesh,
                measure: None,
            },
            Variant {
                kind: K::MeshProjected,
                measure: None,
            },
            Variant {
                kind: K::Heat,
                measure: Some(M::Ii),
            },
            Variant {
                kind: K::Heat,
                measure: Some(M::Exact),
            },
            Variant {
                kind: K::HeatExtrapolated,
                measure: Some(M::Ii),
            },
        ]
    }

    /// [`paper_set`](Self::paper_set) and the rest of Table 1 with DGtal's polygonal operator:
    /// mean-value, intrinsic-delaunay, polygonal (II normals). The default of the main job.
    pub fn full_set() -> Vec<Variant> {
        use NormalSource as M;
        use OperatorKind as K;
        let mut all = Variant::paper_set();
        all.extend([
            Variant {
                kind: K::MeanValue,
                measure: None,
            },
            Variant {
                kind: K::IntrinsicDelaunay,
                measure: None,
            },
            Variant {
                kind: K::Polygonal,
                measure: Some(M::Ii),
            },
        ]);
        all
    }

    /// `variants` with the measures of every operator that has some replaced by `measure`
    /// (duplicates removed, order kept).
    pub fn with_measure(variants: &[Variant], measure: NormalSource) -> Vec<Variant> {
        let mut out: Vec<Variant> = Vec::new();
        for v in variants {
            let v = match v.measure {
                None => *v,
                Some(_) => Variant {
                    measure: Some(measure),
                    ..*v
                },
            };
            if !out.contains(&v) {
                out.push(v);
            }
        }
        out
    }

    /// Label for legends: `heat (ii)`, `cotan`, ….
    pub fn label(&self) -> String {
        match self.measure {
            None => self.kind.name().to_string(),
            Some(m) => format!("{} ({})", self.kind.name(), m.name()),
        }
    }

    /// The measure's name in the CSV (`-` when the kind needs none).
    pub fn measure_name(&self) -> &'static str {
        self.measure.map_or("-", Named::name)
    }
}

/// One measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The operator and measures.
    pub variant: Variant,
    /// The function's text.
    pub function: String,
    /// Grid step.
    pub h: f64,
    /// Degrees of freedom: surfels, or pointels for `polygonal`.
    pub n: usize,
    /// Kernel time used by the kernel operators (reported for all).
    pub t: f64,
    /// RMS error over surfels.
    pub l2: f64,
    /// Maximum error over surfels.
    pub linf: f64,
    /// Operator construction (measures included) plus one application, seconds.
    pub seconds: f64,
}

/// The grid steps of the default run: `0.2·2^{−k/2}` down to about 0.01.
pub fn default_steps(fine: bool) -> Vec<f64> {
    let mut steps: Vec<f64> = (0..=8).map(|k| 0.2 * 0.5f64.powf(k as f64 / 2.0)).collect();
    steps.push(0.01);
    if fine {
        steps.push(1.0 / 128.0);
        steps.push(1.0 / 256.0);
    }
    steps
}

/// Runs the experiment; `progress(done, total, message)` is called after each measurement.
pub fn run(
    shape: &dyn ImplicitShape,
    functions: &[Expr],
    variants: &[Variant],
    steps: &[f64],
    setup: &Setup,
    mut progress: impl FnMut(usize, usize, &str),
) -> Result<Vec<Record>> {
    if functions.is_empty() || variants.is_empty() || steps.is_empty() {
        return Err(Error::InvalidArgument("nothing to run".into()));
    }
    let total = steps.len() * variants.len() * functions.len();
    let mut done = 0;
    let mut records = Vec::with_capacity(total);
    for &h in steps {
        let volume = digitize(shape, &Digitization::step(h))?;
        let surface = DigitalSurface::extract(volume, setup.adjacency)?;
        let mesh = DualMesh::from_surface(&surface)?;
        let truths: Vec<GroundTruth> = functions
            .iter()
            .map(|f| GroundTruth::new(&surface, shape, f))
            .collect::<Result<_>>()?;
        let options = &setup.operators;
        let t = options.t.at(h, surface.length_scale())?;
        for variant in variants {
            digilap::context::check()?;
            let start = Instant::now();
            let op = variant_operator(variant, &surface, &mesh, shape, setup, h)?;
            let setup = start.elapsed().as_secs_f64();
            // An operator on its own points (polygonal: pointels) is measured there.
            let own_truths: Option<Vec<GroundTruth>> = match op.points() {
                Some(points) => Some(
                    functions
                        .iter()
                        .map(|f| GroundTruth::at_points(points, shape, f))
                        .collect::<Result<_>>()?,
                ),
                None => None,
            };
            let truths = own_truths.as_ref().unwrap_or(&truths);
            for (f, truth) in functions.iter().zip(truths) {
                let start = Instant::now();
                let lu = apply_to_vec(op.as_ref(), &truth.values)?;
                let (l2, linf) = truth.errors(&lu)?;
                records.push(Record {
                    variant: *variant,
                    function: f.text().to_string(),
                    h,
                    n: op.len(),
                    t,
                    l2,
                    linf,
                    seconds: setup + start.elapsed().as_secs_f64(),
                });
                done += 1;
                progress(
                    done,
                    total,
                    &format!("h = {h:.4}, {}, {}", variant.label(), f.text()),
                );
            }
        }
    }
    Ok(records)
}

/// Builds `variant`'s operator on `surface` (with its dual mesh) digitized from `shape` at `h`:
/// the normals of its measure source, and the measures μ from them when the kind needs them.
fn variant_operator(
    variant: &Variant,
    surface: &DigitalSurface,
    mesh: &DualMesh,
    shape: &dyn ImplicitShape,
    setup: &Setup,
    h: f64,
) -> Result<Box<dyn LaplaceOperator>> {
    let normals = match variant.measure {
        None => None,
        Some(NormalSource::Exact) => Some(NormalField::exact(surface, shape)),
        Some(NormalSource::Trivial) => Some(NormalField::trivial(surface)),
        Some(NormalSource::Ii) => Some(NormalField::integral_invariant(
            surface,
            &setup.integral_invariant(h)?,
        )?),
        Some(NormalSource::Gradient) => {
            return Err(Error::InvalidArgument(
                "gradient normals need a grey image; the experiment digitizes shapes".into(),
            ))
        }
    };
    let measures = match &normals {
        Some(n) if variant.kind.needs_measures() => Some(SurfelMeasures::new(surface, n)?),
        _ => None,
    };
    let inputs = OperatorInputs {
        surface,
        mesh: Some(mesh),
        measures: measures.as_ref(),
        shape: Some(shape),
        normals: normals.as_ref(),
    };
    build_operator(variant.kind, &inputs, &setup.operators)
}

/// How many eigenvalues the spectral fidelity table compares: `l ≤ 4` on a sphere.
pub const SPECTRAL_COUNT: usize = 25;

/// Above this many points, `mesh-projected` is left out of the spectral table: its points are
/// off the lattice, so each application is a Gaussian-gridding FFT, one vector at a time, and
/// the eigensolver's hundreds of applications took 107 s at N = 7494 (2 cores) and grow with
/// the grid (about 8× per halving of h).
pub const SPECTRAL_OFF_LATTICE_LIMIT: usize = 5_000;

/// The grid steps of the spectral fidelity table: 0.1, 0.05, 0.025, 0.0125.
pub fn spectral_steps() -> Vec<f64> {
    vec![0.1, 0.05, 0.025, 0.0125]
}

/// One row of the spectral fidelity table: an operator's smallest eigenvalues of
/// `(−M·L)x = λMx` against the shape's exact spectrum.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectralRecord {
    /// The operator and its normals.
    pub variant: Variant,
    /// Grid step.
    pub h: f64,
    /// Degrees of freedom.
    pub n: usize,
    /// The computed eigenvalues, ascending (length⁻²); empty when not computed.
    pub eigenvalues: Vec<f64>,
    /// The exact ones.
    pub exact: Vec<f64>,
    /// Mean of `|λ_i − λ*_i| / λ*_i` over the non-zero exact eigenvalues (`None`: not computed).
    pub mean_relative_error: Option<f64>,
    /// Largest of the same.
    pub max_relative_error: Option<f64>,
    /// Why nothing was computed (an operator that is not self-adjoint has no such eigenpairs).
    pub note: Option<String>,
    /// Construction and eigensolver, seconds.
    pub seconds: f64,
}

/// The spectral fidelity table: for each step and variant, the first `count` eigenvalues
/// against `shape.laplacian_spectrum(count)` (the sphere's `l(l+1)/r²`). Dense below the dense
/// solver's threshold, block Krylov otherwise (relative residual 1e-10). Fails for a shape
/// whose spectrum is not known.
pub fn spectral_fidelity(
    shape: &dyn ImplicitShape,
    variants: &[Variant],
    steps: &[f64],
    setup: &Setup,
    count: usize,
    mut progress: impl FnMut(usize, usize, &str),
) -> Result<Vec<SpectralRecord>> {
    let exact = shape.laplacian_spectrum(count).ok_or_else(|| {
        Error::InvalidArgument(format!(
            "the spectrum of '{}' is not known in closed form",
            shape.describe()
        ))
    })?;
    if count < 2 || variants.is_empty() || steps.is_empty() {
        return Err(Error::InvalidArgument("nothing to run".into()));
    }
    let total = steps.len() * variants.len();
    let mut records = Vec::with_capacity(total);
    for &h in steps {
        let surface =
            DigitalSurface::extract(digitize(shape, &Digitization::step(h))?, setup.adjacency)?;
        let mesh = DualMesh::from_surface(&surface)?;
        for variant in variants {
            digilap::context::check()?;
            let start = Instant::now();
            if variant.kind == OperatorKind::MeshProjected
                && surface.len() > SPECTRAL_OFF_LATTICE_LIMIT
            {
                records.push(SpectralRecord {
                    variant: *variant,
                    h,
                    n: surface.len(),
                    eigenvalues: Vec::new(),
                    exact: exact.clone(),
                    mean_relative_error: None,
                    max_relative_error: None,
                    note: Some(format!(
                        "skipped: off-lattice kernel sums above {SPECTRAL_OFF_LATTICE_LIMIT} points"
                    )),
                    seconds: 0.0,
                });
                continue;
            }
            let op = variant_operator(variant, &surface, &mesh, shape, setup, h)?;
            let mut record = SpectralRecord {
                variant: *variant,
                h,
                n: op.len(),
                eigenvalues: Vec::new(),
                exact: exact.clone(),
                mean_relative_error: None,
                max_relative_error: None,
                note: None,
                seconds: 0.0,
            };
            if op.is_self_adjoint() {
                let pairs = if digilap::spectral::prefers_dense(op.len(), count) {
                    digilap::spectral::dense_eigenpairs(op.as_ref(), Some(count), 0.0, count)?
                } else {
                    digilap::spectral::smallest_eigenpairs(
                        op.as_ref(),
                        count,
                        &digilap::spectral::EigenOptions::default(),
                    )?
                };
                let errors: Vec<f64> = pairs
                    .values()
                    .iter()
                    .zip(&exact)
                    .filter(|(_, &e)| e > 0.0)
                    .map(|(&l, &e)| (l - e).abs() / e)
                    .collect();
                record.mean_relative_error =
                    Some(errors.iter().sum::<f64>() / errors.len().max(1) as f64);
                record.max_relative_error = Some(errors.iter().copied().fold(0.0, f64::max));
                record.eigenvalues = pairs.values().to_vec();
            } else {
                record.note = Some("not self-adjoint: no eigenpairs of (−ML)x = λMx".into());
            }
            record.seconds = start.elapsed().as_secs_f64();
            records.push(record);
            progress(
                records.len(),
                total,
                &format!("spectrum h = {h:.4}, {}", variant.label()),
            );
        }
    }
    Ok(records)
}

/// Least-squares slope of `log e` against `log h` (the convergence order; NaN with < 2 points).
pub fn fitted_rate(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(h, e)| *h > 0.0 && *e > 0.0)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;
    use digilap::shape::Sphere;

    #[test]
    fn rates_of_exact_powers() {
        let pts: Vec<(f64, f64)> = [0.2, 0.1, 0.05].iter().map(|&h| (h, 3.0 * h * h)).collect();
        assert!((fitted_rate(&pts) - 2.0).abs() < 1e-12);
        assert!(fitted_rate(&pts[..1]).is_nan());
    }

    #[test]
    fn small_run_produces_every_record() {
        let f = vec![Expr::parse("cos(z)").unwrap(), Expr::parse("x^2").unwrap()];
        let variants = Variant::paper_set();
        let mut calls = 0;
        let r = run(
            &Sphere::unit(),
            &f,
            &variants,
            &[0.2, 0.15],
            &Setup::default(),
            |d, t, _| {
                calls += 1;
                assert!(d <= t);
            },
        )
        .unwrap();
        assert_eq!(r.len(), 2 * variants.len() * 2);
        assert_eq!(calls, r.len());
        assert!(r.iter().all(|x| x.l2 > 0.0 && x.linf >= x.l2 && x.n > 0));
    }
}
