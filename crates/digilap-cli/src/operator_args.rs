//! The flags shared by the commands, declared once: normal estimation (`--ii-*`), operators
//! and their measures (`--measure`, `--t`, `--evaluation`, `--tolerance`, `--cotan-area`),
//! operator names (`--operator`) and render views (`--azimuth`, `--elevation`, `--size`).

use crate::render::View;
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;
use digilap::normals::integral_invariant::DGTAL_ALPHA;
use digilap::operators::{EvaluationMethod, KernelTime, OperatorOptions, VertexArea};
use digilap::pipeline::{IiRule, NormalSource};
use digilap::{BallCentering, DigitalSurface, Error, IiMethod, Named, Recipe, Result, Scales};

/// The clap parser of a library enumeration: its names (with their descriptions in `--help`)
/// are the library's own table ([`Named`]), so a new value needs no change here.
pub fn named<T: Named + Clone + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(
        T::TABLE
            .iter()
            .map(|(_, name, help)| PossibleValue::new(*name).help(*help)),
    )
    .try_map(|name: String| T::from_name(&name))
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
    #[arg(long, value_parser = named::<BallCentering>(), default_value = "inner-outer")]
    pub ii_center: BallCentering,
    /// How the II moments are computed
    #[arg(long, value_parser = named::<IiMethod>(), default_value = "auto")]
    pub ii_method: IiMethod,
}

impl NormalArgs {
    /// The library's II rule these flags give (radius resolved by [`digilap::Scales::resolve`]).
    pub fn rule(&self) -> IiRule {
        IiRule {
            k: self
                .ii_k
                .unwrap_or(digilap::normals::integral_invariant::SCALED_K),
            alpha: self.ii_alpha,
            radius: self.ii_radius,
            centering: self.ii_center,
            method: self.ii_method,
        }
    }
}

/// Operator, measure and normal flags.
#[derive(Args, Debug, Clone)]
pub struct OperatorArgs {
    /// Surfel measures of the heat operators (default: ii; convergence: the paper's set)
    #[arg(long, value_parser = named::<NormalSource>())]
    pub measure: Option<NormalSource>,
    #[command(flatten)]
    pub normal_args: NormalArgs,
    /// Kernel time: auto (0.1·ℓ²·(h/ℓ)^{1/3}, ℓ the object's length scale; the default, except
    /// for convergence: paper), paper (0.1·h^{1/3}), dgtal (0.1·h^{2/3}) or a value (length²)
    #[arg(long, value_name = "auto|paper|dgtal|VALUE")]
    pub t: Option<KernelTime>,
    /// Kernel sums
    #[arg(long, value_parser = named::<EvaluationMethod>(), default_value = "fast")]
    pub evaluation: EvaluationMethod,
    /// Relative tolerance ε of fast and truncated sums: max |L u − L_exact u| ≤ ε·max |L_exact u|
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
    /// Vertex areas of the cotan operator
    #[arg(long, value_parser = named::<VertexArea>(), default_value = "barycentric")]
    pub cotan_area: VertexArea,
    /// Regularisation weight λ of the polygonal operator (dimensionless, > 0)
    #[arg(long, default_value_t = digilap::operators::POLYGONAL_DEFAULT_LAMBDA)]
    pub polygonal_lambda: f64,
}

impl OperatorArgs {
    /// The measure kind: `--measure`, else ii.
    pub fn measure(&self) -> NormalSource {
        self.measure.unwrap_or(NormalSource::Ii)
    }

    /// The library options these flags select (`t` as a rule, resolved by the recipe).
    pub fn options(&self) -> OperatorOptions {
        OperatorOptions {
            t: self.t.unwrap_or(KernelTime::Auto),
            evaluation: self.evaluation.with_tolerance(self.tolerance),
            vertex_area: self.cotan_area,
            polygonal_lambda: self.polygonal_lambda,
        }
    }

    /// `recipe` with these flags' normals, II rule and operator options.
    pub fn apply_to(&self, mut recipe: Recipe) -> Recipe {
        recipe.normals = self.measure();
        recipe.ii = self.normal_args.rule();
        recipe.operator = self.options();
        recipe
    }
}

/// `{"length_scale", "t", "ii_radius"}` of a prepared surface, for `--json`.
pub fn scales_json(scales: &Scales) -> serde_json::Value {
    serde_json::json!({
        "length_scale": scales.length_scale, "t": scales.t, "ii_radius": scales.ii_radius,
    })
}

/// One line for the human-readable output.
pub fn describe_scales(scales: &Scales) -> String {
    format!(
        "length scale ℓ = {:.6}, kernel time t = {:.6}, II radius = {:.6} (length units)",
        scales.length_scale, scales.t, scales.ii_radius
    )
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
