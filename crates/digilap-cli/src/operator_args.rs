//! The flags shared by the commands, declared once: normal estimation (`--ii-*`), operators
//! and their measures (`--measure`, `--t`, `--evaluation`, `--tolerance`, `--cotan-area`),
//! operator names (`--operator`) and render views (`--azimuth`, `--elevation`, `--size`).

use crate::render::View;
use clap::builder::PossibleValue;
use clap::{Args, ValueEnum};
use digilap::normals::integral_invariant::DGTAL_ALPHA;
use digilap::operators::{KernelEvaluation, KernelTime, OperatorKind, OperatorOptions, VertexArea};
use digilap::{
    subvoxel, BallCentering, DigitalSurface, Error, IiMethod, Image, ImplicitShape,
    IntegralInvariant, NormalField, Result, SurfelMeasures,
};
use std::sync::LazyLock;

/// Where normals (and the measures μ derived from them) come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Measure {
    /// q − p of each surfel (μ = h²)
    Trivial,
    /// Gradient of the implicit shape at the projected centroid (needs --shape)
    Exact,
    /// Integral-invariant covariance estimator
    Ii,
    /// Gradient of the grey levels at the surfel (needs a grey --input selected by --threshold)
    Gradient,
}

/// What a normal estimator may read besides the surface: the implicit shape (exact normals)
/// and the thresholded grey image the surface came from (gradient normals).
#[derive(Clone, Copy, Default)]
pub struct Known<'a> {
    pub shape: Option<&'a dyn ImplicitShape>,
    pub grey: Option<&'a Image>,
}

impl Measure {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Measure::Trivial => "trivial",
            Measure::Exact => "exact",
            Measure::Ii => "ii",
            Measure::Gradient => "gradient",
        }
    }
}

/// Kernel-sum evaluation of the kernel operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Evaluation {
    /// Fast transforms (gridding + FFT, separable lattice passes), tolerance verified
    Fast,
    /// Cut-off radius from the tolerance, verified
    Truncated,
    /// All pairs (the reference)
    Exact,
}

/// Vertex areas of the cotan operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CotanArea {
    /// ⅓ of the incident triangle areas
    Barycentric,
    /// Meyer et al.'s mixed Voronoi areas
    MixedVoronoi,
}

/// Centre of the II balls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum IiCenter {
    /// Average of the balls at the inner and outer voxels (DGtal)
    InnerOuter,
    /// One ball at the surfel centroid
    Centroid,
}

/// How the II moments are computed (the same integers either way).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum IiMethodArg {
    /// The cheaper of the two by the measured cost model
    Auto,
    /// Row sums over the volume's runs, O((r/h)²) per ball
    Exact,
    /// Correlations by FFT over the padded box, rounded to the exact integers
    Fft,
}

impl From<IiMethodArg> for IiMethod {
    fn from(m: IiMethodArg) -> IiMethod {
        match m {
            IiMethodArg::Auto => IiMethod::Auto,
            IiMethodArg::Exact => IiMethod::Exact,
            IiMethodArg::Fft => IiMethod::Fft,
        }
    }
}

/// Surfel adjacency where two inside voxels share only an edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AdjacencyArg {
    /// Surfaces stay apart (DGtal's interior adjacency)
    Interior,
    /// Surfaces join
    Exterior,
}

impl AdjacencyArg {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            AdjacencyArg::Interior => "interior",
            AdjacencyArg::Exterior => "exterior",
        }
    }
}

impl From<AdjacencyArg> for digilap::Adjacency {
    fn from(a: AdjacencyArg) -> Self {
        match a {
            AdjacencyArg::Interior => digilap::Adjacency::Interior,
            AdjacencyArg::Exterior => digilap::Adjacency::Exterior,
        }
    }
}

/// An operator name on the command line: the library's [`OperatorKind`] with its names, so a
/// new kind is a new value here with no change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OperatorArg(pub OperatorKind);

static OPERATOR_ARGS: LazyLock<Vec<OperatorArg>> =
    LazyLock::new(|| OperatorKind::ALL.into_iter().map(OperatorArg).collect());

impl ValueEnum for OperatorArg {
    fn value_variants<'a>() -> &'a [Self] {
        &OPERATOR_ARGS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()))
    }
}

/// Integral-invariant normal flags.
#[derive(Args, Debug, Clone)]
pub struct NormalArgs {
    /// II radius factor k in r = k·ℓ·(h/ℓ)^α (ℓ the object's length scale; default 1), or in
    /// DGtal's r = k·h^α for convergence (default 3)
    #[arg(long)]
    pub ii_k: Option<f64>,
    /// II radius exponent α in r = k·h^α (DGtal: 0.33; theory: 1/3)
    #[arg(long, default_value_t = DGTAL_ALPHA)]
    pub ii_alpha: f64,
    /// II ball radius in length units (overrides --ii-k and --ii-alpha), e.g. 6 on a volume
    /// read with h = 1
    #[arg(long, value_name = "R")]
    pub ii_radius: Option<f64>,
    /// II ball centre
    #[arg(long, value_enum, default_value = "inner-outer")]
    pub ii_center: IiCenter,
    /// How the II moments are computed
    #[arg(long, value_enum, default_value = "auto")]
    pub ii_method: IiMethodArg,
}

impl NormalArgs {
    /// The II estimator these flags select on `surface`: the radius `k·ℓ·(h/ℓ)^α` with the
    /// object's length scale ℓ (DGtal's `k·h^α` for an object of unit size), or `--ii-radius`.
    pub fn integral_invariant(&self, surface: &DigitalSurface) -> Result<IntegralInvariant> {
        let mut ii = IntegralInvariant::scaled(
            self.ii_k
                .unwrap_or(digilap::normals::integral_invariant::SCALED_K),
            self.ii_alpha,
            surface.h(),
            surface.length_scale(),
        )?;
        if let Some(r) = self.ii_radius {
            ii.radius = r;
        }
        ii.centering = match self.ii_center {
            IiCenter::InnerOuter => BallCentering::InnerOuter,
            IiCenter::Centroid => BallCentering::Centroid,
        };
        ii.method = self.ii_method.into();
        Ok(ii)
    }

    /// Surfel normals of kind `kind` (`exact` needs the shape, `gradient` the grey image).
    pub fn normals(
        &self,
        kind: Measure,
        surface: &DigitalSurface,
        known: Known<'_>,
    ) -> Result<NormalField> {
        Ok(match kind {
            Measure::Trivial => NormalField::trivial(surface),
            Measure::Exact => NormalField::exact(
                surface,
                known.shape.ok_or_else(|| {
                    Error::InvalidArgument("exact normals need an implicit --shape".into())
                })?,
            ),
            Measure::Ii => {
                NormalField::integral_invariant(surface, &self.integral_invariant(surface)?)?
            }
            Measure::Gradient => subvoxel::gradient_normals(
                surface,
                known.grey.ok_or_else(|| {
                    Error::InvalidArgument(
                        "gradient normals need a grey --input selected by --threshold".into(),
                    )
                })?,
            )?,
        })
    }
}

/// Operator, measure and normal flags.
#[derive(Args, Debug, Clone)]
pub struct OperatorArgs {
    /// Surfel measures of the heat operators (default: ii; convergence: the paper's set)
    #[arg(long, value_enum)]
    pub measure: Option<Measure>,
    #[command(flatten)]
    pub normal_args: NormalArgs,
    /// Kernel time: auto (0.1·ℓ²·(h/ℓ)^{1/3}, ℓ the object's length scale; the default, except
    /// for convergence: paper), paper (0.1·h^{1/3}), dgtal (0.1·h^{2/3}) or a value (length²)
    #[arg(long, value_name = "auto|paper|dgtal|VALUE")]
    pub t: Option<KernelTime>,
    /// Kernel sums
    #[arg(long, value_enum, default_value = "fast")]
    pub evaluation: Evaluation,
    /// Relative tolerance ε of fast and truncated sums: max |L u − L_exact u| ≤ ε·max |L_exact u|
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
    /// Vertex areas of the cotan operator
    #[arg(long, value_enum, default_value = "barycentric")]
    pub cotan_area: CotanArea,
    /// Regularisation weight λ of the polygonal operator (dimensionless, > 0)
    #[arg(long, default_value_t = digilap::operators::POLYGONAL_DEFAULT_LAMBDA)]
    pub polygonal_lambda: f64,
}

impl OperatorArgs {
    /// The measure kind: `--measure`, else ii.
    pub fn measure(&self) -> Measure {
        self.measure.unwrap_or(Measure::Ii)
    }

    /// The library options these flags select.
    pub fn options(&self) -> OperatorOptions {
        let tolerance = self.tolerance;
        OperatorOptions {
            t: self.t.unwrap_or(KernelTime::Auto),
            evaluation: match self.evaluation {
                Evaluation::Exact => KernelEvaluation::Exact,
                Evaluation::Truncated => KernelEvaluation::Truncated { tolerance },
                Evaluation::Fast => KernelEvaluation::Fast { tolerance },
            },
            vertex_area: match self.cotan_area {
                CotanArea::Barycentric => VertexArea::Barycentric,
                CotanArea::MixedVoronoi => VertexArea::MixedVoronoi,
            },
            polygonal_lambda: self.polygonal_lambda,
        }
    }

    /// Surfel measures of kind `kind` with these flags' II radius.
    pub fn measures(
        &self,
        kind: Measure,
        surface: &DigitalSurface,
        known: Known<'_>,
    ) -> Result<SurfelMeasures> {
        SurfelMeasures::new(surface, &self.normal_args.normals(kind, surface, known)?)
    }

    /// The normals of kind `kind` and their measures, when operator `op` needs them (the heat
    /// operators' μ, the polygonal operator's corrected normals); `None` otherwise.
    pub fn estimates(
        &self,
        op: OperatorKind,
        kind: Measure,
        surface: &DigitalSurface,
        known: Known<'_>,
    ) -> Result<Option<Estimates>> {
        if !(op.needs_measures() || op.needs_normals()) {
            return Ok(None);
        }
        let normals = self.normal_args.normals(kind, surface, known)?;
        let measures = SurfelMeasures::new(surface, &normals)?;
        Ok(Some(Estimates { normals, measures }))
    }
}

/// Estimated normals and the measures μ made from them.
pub struct Estimates {
    /// The normals.
    pub normals: NormalField,
    /// Their measures.
    pub measures: SurfelMeasures,
}

impl Estimates {
    /// The operator inputs with these estimates (`None`: neither).
    pub fn inputs<'a>(
        estimates: Option<&'a Estimates>,
        surface: &'a DigitalSurface,
        mesh: Option<&'a digilap::DualMesh>,
        shape: Option<&'a dyn digilap::shape::ImplicitShape>,
    ) -> digilap::operators::OperatorInputs<'a> {
        digilap::operators::OperatorInputs {
            surface,
            mesh,
            measures: estimates.map(|e| &e.measures),
            shape,
            normals: estimates.map(|e| &e.normals),
        }
    }
}

/// View of the offscreen renders; each command has its own defaults.
#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    /// Rotation about the vertical axis of the renders, degrees
    #[arg(long, allow_negative_numbers = true)]
    pub azimuth: Option<f64>,
    /// Elevation of the renders, degrees
    #[arg(long, allow_negative_numbers = true)]
    pub elevation: Option<f64>,
    /// Pixel size of each (square) render
    #[arg(long)]
    pub size: Option<usize>,
}

impl ViewArgs {
    /// `defaults` with the flags given applied (angles must be finite).
    pub fn view(&self, defaults: View) -> Result<View> {
        let view = View {
            azimuth_deg: self.azimuth.unwrap_or(defaults.azimuth_deg),
            elevation_deg: self.elevation.unwrap_or(defaults.elevation_deg),
            width: self.size.unwrap_or(defaults.width),
            height: self.size.unwrap_or(defaults.height),
            ..defaults
        };
        if !(view.azimuth_deg.is_finite() && view.elevation_deg.is_finite()) {
            return Err(Error::InvalidArgument(
                "--azimuth and --elevation must be finite".into(),
            ));
        }
        Ok(view)
    }
}

/// The mesh of an operator's own degrees of freedom, for renders and exports: `(None, None)`
/// when they are the surfels (the dual mesh serves); for `polygonal`, its pointels and the
/// surfels' quads split into two triangles each.
pub type DofMesh = (Option<Vec<[f64; 3]>>, Option<Vec<[u32; 3]>>);

/// See [`DofMesh`].
pub fn dof_mesh(
    op: &dyn digilap::operators::LaplaceOperator,
    surface: &DigitalSurface,
    mesh: &digilap::DualMesh,
) -> Result<DofMesh> {
    let Some(points) = op.points() else {
        return Ok((None, None));
    };
    let corners = mesh.surfel_corner_polygons(surface)?;
    let triangles = corners
        .iter()
        .flat_map(|c| [[c[0], c[1], c[2]], [c[0], c[2], c[3]]])
        .collect();
    Ok((Some(points.to_vec()), Some(triangles)))
}

/// The scale-dependent parameters a command used, which every command reports: the object's
/// length scale ℓ, the kernel time t and the II radius (both in length units).
pub struct Scales {
    pub length_scale: f64,
    pub t: f64,
    pub ii_radius: f64,
}

impl Scales {
    /// The values these flags give on `surface`.
    pub fn of(args: &OperatorArgs, surface: &DigitalSurface) -> Result<Scales> {
        let length_scale = surface.length_scale();
        Ok(Scales {
            length_scale,
            t: args.options().t.at(surface.h(), length_scale)?,
            ii_radius: args.normal_args.integral_invariant(surface)?.radius,
        })
    }

    /// `{"length_scale", "t", "ii_radius"}` for `--json`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "length_scale": self.length_scale, "t": self.t, "ii_radius": self.ii_radius,
        })
    }

    /// One line for the human-readable output.
    pub fn describe(&self) -> String {
        format!(
            "length scale ℓ = {:.6}, kernel time t = {:.6}, II radius = {:.6} (length units)",
            self.length_scale, self.t, self.ii_radius
        )
    }
}
