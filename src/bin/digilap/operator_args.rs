//! Operator options shared by `eval`, `matrix` and `convergence`.

use clap::{Args, ValueEnum};
use digilap::normals::integral_invariant::{DEFAULT_K, DGTAL_ALPHA};
use digilap::operators::{KernelEvaluation, KernelTime, OperatorOptions, VertexArea};
use digilap::{
    DigitalSurface, Error, ImplicitShape, IntegralInvariant, NormalField, Result, SurfelMeasures,
};

/// Surfel measures μ of the heat operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Measure {
    /// μ = h² (trivial normals)
    Trivial,
    /// μ from the exact normals (needs --shape)
    Exact,
    /// μ from integral-invariant normals
    Ii,
}

impl Measure {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Measure::Trivial => "trivial",
            Measure::Exact => "exact",
            Measure::Ii => "ii",
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct OperatorArgs {
    /// Surfel measures of the heat operators
    #[arg(long, value_enum, default_value = "ii")]
    pub measure: Measure,
    /// II radius factor k (r = k·h^α) for --measure ii
    #[arg(long, default_value_t = DEFAULT_K)]
    pub ii_k: f64,
    /// II radius exponent α for --measure ii
    #[arg(long, default_value_t = DGTAL_ALPHA)]
    pub ii_alpha: f64,
    /// II ball radius in length units (overrides --ii-k and --ii-alpha), e.g. 6 on a volume
    /// read with h = 1
    #[arg(long, value_name = "R")]
    pub ii_radius: Option<f64>,
    /// Kernel time: paper (0.1·h^{1/3}), dgtal (0.1·h^{2/3}) or a value
    #[arg(long, default_value = "paper")]
    pub t: String,
    /// Kernel sums: fast (gridding + FFT), truncated (cut-off radius) or exact (all pairs)
    #[arg(long, default_value = "fast", value_parser = ["fast", "truncated", "exact"])]
    pub evaluation: String,
    /// Relative tolerance ε of fast and truncated sums: max |L u − L_exact u| ≤ ε·max |L_exact u|
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
    /// Vertex areas of the cotan operator
    #[arg(long, default_value = "barycentric", value_parser = ["barycentric", "mixed-voronoi"])]
    pub cotan_area: String,
}

impl OperatorArgs {
    /// The kernel time preset.
    pub fn kernel_time(&self) -> Result<KernelTime> {
        self.t.parse()
    }

    /// The library options these flags select.
    pub fn options(&self) -> Result<OperatorOptions> {
        let evaluation = match self.evaluation.as_str() {
            "exact" => KernelEvaluation::Exact,
            "truncated" => KernelEvaluation::Truncated {
                tolerance: self.tolerance,
            },
            _ => KernelEvaluation::Fast {
                tolerance: self.tolerance,
            },
        };
        Ok(OperatorOptions {
            t: self.kernel_time()?,
            evaluation,
            vertex_area: if self.cotan_area == "mixed-voronoi" {
                VertexArea::MixedVoronoi
            } else {
                VertexArea::Barycentric
            },
        })
    }

    /// Surfel normals of kind `kind` with these flags' II radius (`exact` needs the shape).
    pub fn normals(
        &self,
        kind: Measure,
        surface: &DigitalSurface,
        shape: Option<&dyn ImplicitShape>,
    ) -> Result<NormalField> {
        Ok(match kind {
            Measure::Trivial => NormalField::trivial(surface),
            Measure::Exact => NormalField::exact(
                surface,
                shape.ok_or_else(|| {
                    Error::InvalidArgument("--measure exact needs --shape".into())
                })?,
            ),
            Measure::Ii => {
                let mut ii = IntegralInvariant::new(self.ii_k, self.ii_alpha, surface.h())?;
                if let Some(r) = self.ii_radius {
                    ii.radius = r;
                }
                NormalField::integral_invariant(surface, &ii)?
            }
        })
    }

    /// Surfel measures of kind `kind` with these flags' II radius.
    pub fn measures(
        &self,
        kind: Measure,
        surface: &DigitalSurface,
        shape: Option<&dyn ImplicitShape>,
    ) -> Result<SurfelMeasures> {
        SurfelMeasures::new(surface, &self.normals(kind, surface, shape)?)
    }
}
