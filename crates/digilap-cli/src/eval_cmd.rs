//! `digilap eval`: apply a Laplace–Beltrami operator to a function and compare with the exact
//! Laplacian.

use crate::input::InputArgs;
use crate::operator_args::{describe_scales, named, scales_json, OperatorArgs};
use clap::Args;
use digilap::expr::Expr;
use digilap::ground_truth::GroundTruth;
use digilap::operators::{apply_to_vec, OperatorKind};
use digilap::{Named, Result};
use serde_json::json;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct EvalArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Operator
    #[arg(long, value_parser = named::<OperatorKind>())]
    pub operator: OperatorKind,
    /// Function of x, y, z, e.g. cos(z), x^2, exp(x)
    #[arg(long)]
    pub function: String,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
}

pub fn eval(args: &EvalArgs, json: bool) -> Result<()> {
    let kind = args.operator;
    let function = Expr::parse(&args.function)?;
    let prepared = args.input.prepare(&args.operator_args, &[kind])?;
    let shape = prepared.shape.as_deref();
    let surface = &prepared.surface;
    let start = Instant::now();
    let needs_measures = kind.needs_measures() || kind.needs_normals();
    let estimates = needs_measures.then(|| prepared.estimates()).transpose()?;
    let measures_seconds = start.elapsed().as_secs_f64();
    let op = prepared.operator(kind, None, estimates.as_ref())?;
    let build_seconds = start.elapsed().as_secs_f64() - measures_seconds;
    // The function is sampled at the operator's degrees of freedom (surfels, or pointels).
    let surfel_points;
    let points: &[[f64; 3]] = match op.points() {
        Some(p) => p,
        None => {
            surfel_points = surface.positions();
            &surfel_points
        }
    };
    let truth = match shape {
        Some(s) => Some(GroundTruth::at_points(points, s, &function)?),
        None => None,
    };
    let values: Vec<f64> = match &truth {
        Some(g) => g.values.clone(),
        None => points.iter().map(|&p| function.value(p)).collect(),
    };
    let apply_start = Instant::now();
    let lu = apply_to_vec(op.as_ref(), &values)?;
    let apply_seconds = apply_start.elapsed().as_secs_f64();
    let seconds = measures_seconds + build_seconds + apply_seconds;
    let scales = prepared.scales;
    let t_value = scales.t;
    let mut out = json!({
        "scales": scales_json(&scales),
        "n": surface.len(),
        "dofs": { "kind": if kind.acts_on_pointels() { "pointels" } else { "surfels" }, "count": op.len() },
        "t": t_value,
        "seconds": seconds,
        "phases": {
            "measures": measures_seconds,
            "build": build_seconds,
            "apply": apply_seconds,
        },
        "operator": kind.name(),
        "measure": needs_measures.then(|| prepared.normal_source().name()),
        "function": function.text(),
        "h": surface.h(),
        "positions": if surface.crossings().is_some() { "interpolated" } else { "centroid" },
        "parameters": op.parameters(),
        "threads": rayon::current_num_threads(),
    });
    if let Some(g) = &truth {
        let (l2, linf) = g.errors(&lu)?;
        out["l2"] = json!(l2);
        out["linf"] = json!(linf);
    }
    if json {
        println!("{out}");
    } else {
        println!("operator        {} ({})", kind.name(), op.parameters());
        println!("surfels         {}", surface.len());
        if kind.acts_on_pointels() {
            println!(
                "pointels        {} (the operator's degrees of freedom)",
                op.len()
            );
        }
        println!("function        {}", function.text());
        println!("scales          {}", describe_scales(&scales));
        if let (Some(l2), Some(linf)) = (out.get("l2"), out.get("linf")) {
            println!("l2 (RMS) error  {:.6e}", l2.as_f64().unwrap_or(f64::NAN));
            println!("linf error      {:.6e}", linf.as_f64().unwrap_or(f64::NAN));
        } else {
            println!("(no exact Laplacian for a volume file)");
        }
        println!("time            {seconds:.3} s (operator construction and one application)");
        println!(
            "                measures {measures_seconds:.3} s, build {build_seconds:.3} s, apply {apply_seconds:.3} s"
        );
    }
    Ok(())
}
