//! `digilap eval`: apply a Laplace–Beltrami operator to a function and compare with the exact
//! Laplacian.

use crate::input::InputArgs;
use clap::{Args, ValueEnum};
use digilap::expr::Expr;
use digilap::ground_truth::GroundTruth;
use digilap::normals::integral_invariant::{DEFAULT_K, DGTAL_ALPHA};
use digilap::operators::{
    apply_to_vec, build_operator, KernelEvaluation, KernelTime, OperatorInputs, OperatorKind,
    OperatorOptions, VertexArea,
};
use digilap::{DigitalSurface, Error, IntegralInvariant, NormalField, Result, SurfelMeasures};
use serde_json::json;
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Measure {
    /// μ = h² (trivial normals)
    Trivial,
    /// μ from the exact normals (needs --shape)
    Exact,
    /// μ from integral-invariant normals
    Ii,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Operator: combi, cotan, mesh, mesh-projected, heat, heat-extrapolated
    #[arg(long)]
    pub operator: String,
    /// Surfel measures of the heat operators
    #[arg(long, value_enum, default_value = "ii")]
    pub measure: Measure,
    /// II radius factor k (r = k·h^α) for --measure ii
    #[arg(long, default_value_t = DEFAULT_K)]
    pub ii_k: f64,
    /// II radius exponent α for --measure ii
    #[arg(long, default_value_t = DGTAL_ALPHA)]
    pub ii_alpha: f64,
    /// Kernel time: paper (0.1·h^{1/3}), dgtal (0.1·h^{2/3}) or a value
    #[arg(long, default_value = "paper")]
    pub t: String,
    /// Function of x, y, z, e.g. cos(z), x^2, exp(x)
    #[arg(long)]
    pub function: String,
    /// Kernel sums: fast (gridding + FFT), truncated (cut-off radius) or exact (all pairs)
    #[arg(long, default_value = "fast", value_parser = ["fast", "truncated", "exact"])]
    pub evaluation: String,
    /// Relative tolerance ε of fast and truncated sums: max |L u − L_exact u| ≤ ε·max |L_exact u|
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
    /// Vertex areas of the cotan operator
    #[arg(long, default_value = "barycentric", value_parser = ["barycentric", "mixed-voronoi"])]
    pub cotan_area: String,
    /// Print one JSON object on stdout
    #[arg(long)]
    pub json: bool,
}

/// Surfel measures of the requested kind.
pub fn measures(
    kind: Measure,
    surface: &DigitalSurface,
    shape: Option<&dyn digilap::ImplicitShape>,
    ii_k: f64,
    ii_alpha: f64,
) -> Result<SurfelMeasures> {
    let normals = match kind {
        Measure::Trivial => NormalField::trivial(surface),
        Measure::Exact => NormalField::exact(
            surface,
            shape.ok_or_else(|| Error::InvalidArgument("--measure exact needs --shape".into()))?,
        ),
        Measure::Ii => NormalField::integral_invariant(
            surface,
            &IntegralInvariant::new(ii_k, ii_alpha, surface.h())?,
        )?,
    };
    SurfelMeasures::new(surface, &normals)
}

pub fn eval(args: &EvalArgs) -> Result<()> {
    let kind: OperatorKind = args.operator.parse()?;
    let t: KernelTime = args.t.parse()?;
    let function = Expr::parse(&args.function)?;
    let evaluation = match args.evaluation.as_str() {
        "exact" => KernelEvaluation::Exact,
        "truncated" => KernelEvaluation::Truncated {
            tolerance: args.tolerance,
        },
        _ => KernelEvaluation::Fast {
            tolerance: args.tolerance,
        },
    };
    let input = args.input.load()?;
    let shape = input.shape.as_deref();
    let surface = DigitalSurface::extract(input.volume, input.adjacency)?;
    let truth = match shape {
        Some(s) => Some(GroundTruth::new(&surface, s, &function)?),
        None => None,
    };
    let values: Vec<f64> = match &truth {
        Some(g) => g.values.clone(),
        None => (0..surface.len())
            .map(|i| function.value(surface.centroid(i)))
            .collect(),
    };
    let start = Instant::now();
    let needs_measures = matches!(kind, OperatorKind::Heat | OperatorKind::HeatExtrapolated);
    let mu = if needs_measures {
        Some(measures(
            args.measure,
            &surface,
            shape,
            args.ii_k,
            args.ii_alpha,
        )?)
    } else {
        None
    };
    let inputs = OperatorInputs {
        surface: &surface,
        mesh: None,
        measures: mu.as_ref(),
        shape,
    };
    let options = OperatorOptions {
        t,
        evaluation,
        vertex_area: if args.cotan_area == "mixed-voronoi" {
            VertexArea::MixedVoronoi
        } else {
            VertexArea::Barycentric
        },
    };
    let op = build_operator(kind, &inputs, &options)?;
    let lu = apply_to_vec(op.as_ref(), &values)?;
    let seconds = start.elapsed().as_secs_f64();
    let t_value = t.at(surface.h())?;
    let mut out = json!({
        "n": surface.len(),
        "t": t_value,
        "seconds": seconds,
        "operator": kind.name(),
        "measure": if needs_measures { Some(format!("{:?}", args.measure).to_lowercase()) } else { None },
        "function": function.text(),
        "h": surface.h(),
        "parameters": op.parameters(),
    });
    if let Some(g) = &truth {
        let (l2, linf) = g.errors(&lu)?;
        out["l2"] = json!(l2);
        out["linf"] = json!(linf);
    }
    if args.json {
        println!("{out}");
    } else {
        println!("operator        {} ({})", kind.name(), op.parameters());
        println!("surfels         {}", surface.len());
        println!("function        {}", function.text());
        if let (Some(l2), Some(linf)) = (out.get("l2"), out.get("linf")) {
            println!("l2 (RMS) error  {:.6e}", l2.as_f64().unwrap_or(f64::NAN));
            println!("linf error      {:.6e}", linf.as_f64().unwrap_or(f64::NAN));
        } else {
            println!("(no exact Laplacian for a volume file)");
        }
        println!("time            {seconds:.3} s (operator construction and one application)");
    }
    Ok(())
}
