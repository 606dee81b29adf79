//! `digilap geodesic`: geodesic distance by the heat method with the heat operator; on spheres,
//! the error table against the great-circle distance.

use crate::input::{create_dir, write_file, InputArgs};
use crate::operator_args::{OperatorArgs, ViewArgs};
use crate::render::{render_mesh, Colormap, View};
use clap::Args;
use digilap::geodesic::{
    distance_errors, extrapolated_heat_method, far_field_accuracy, heat_method, GeodesicOptions,
};
use digilap::operators::KernelOperator;
use digilap::pipeline::Estimates;
use digilap::shape::ImplicitShape;
use digilap::{DualMesh, Error, Result};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct GeodesicArgs {
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
    /// Render view of the finest run (default: azimuth 30, elevation 35)
    #[command(flatten)]
    pub view: ViewArgs,
    /// Grid steps of an error table (implicit shapes only; overrides --h)
    #[arg(long, value_delimiter = ',', value_name = "H1,H2,...")]
    pub h_list: Vec<f64>,
    /// Source point (default: the surfel of largest z)
    #[command(flatten)]
    pub source_point: crate::input::SourcePoint,
    /// Heat-flow time τ (default: the kernel time t)
    #[arg(long)]
    pub tau: Option<f64>,
    /// Heat method of the heat operator at t, or extrapolated from t and t/2 (removes the O(t)
    /// bias; twice the cost)
    #[arg(long, value_enum, default_value = "heat-extrapolated")]
    pub method: GeodesicMethod,
    /// Output directory (CSV of distances, render of the finest run)
    #[arg(long, default_value = "results/geodesic")]
    pub out: PathBuf,
}

/// How the distance is computed.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GeodesicMethod {
    /// The heat operator at t.
    Heat,
    /// `2·d_{t/2} − d_t`, blended into `d_{t/2}` near the source.
    HeatExtrapolated,
}

/// Centre and radius of a `sphere:` shape (the ground truth is the great-circle distance).
fn sphere_of(shape: &dyn ImplicitShape) -> Option<([f64; 3], f64)> {
    let text = shape.describe();
    let rest = text.strip_prefix("sphere:")?;
    let mut radius = None;
    let mut center = [0.0; 3];
    for kv in rest.split(',') {
        let (k, v) = kv.split_once('=')?;
        let v: f64 = v.parse().ok()?;
        match k {
            "radius" => radius = Some(v),
            "cx" => center[0] = v,
            "cy" => center[1] = v,
            "cz" => center[2] = v,
            _ => return None,
        }
    }
    Some((center, radius?))
}

pub fn geodesic(args: &GeodesicArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    if args
        .source_point
        .point
        .as_ref()
        .is_some_and(|s| s.len() != 3)
    {
        return Err(Error::InvalidArgument("--source takes X,Y,Z".into()));
    }
    let steps: Vec<Option<crate::input::Spacing>> = if args.h_list.is_empty() {
        vec![args.input.h]
    } else {
        if args.input.source.shape.is_none() {
            return Err(Error::InvalidArgument(
                "--h-list needs an implicit --shape".into(),
            ));
        }
        args.h_list.iter().map(|&h| Some(h.into())).collect()
    };
    create_dir(&args.out)?;
    let view = args.view.view(View {
        iso_lines: 20,
        azimuth_deg: 30.0,
        elevation_deg: 35.0,
        ..View::default()
    })?;
    let mut rows = Vec::new();
    let mut table = String::from(
        "| h | n | t | τ | mean error | max error | relative | by distance quarter (beyond 2√t) | min d/chord |\n",
    );
    table.push_str("|---|---|---|---|---|---|---|---|---|\n");
    let mut files = Vec::new();
    let last = steps.len() - 1;
    for (index, &h) in steps.iter().enumerate() {
        let run_start = Instant::now();
        let prepared = args.input.prepare_with(
            crate::input::InputDefaults::REQUIRED,
            h,
            &args.operator_args,
            &[digilap::operators::OperatorKind::Heat],
        )?;
        let shape = prepared.shape.as_deref();
        let surface = &prepared.surface;
        let h = surface.h();
        let n = surface.len();
        let centroids = surface.positions();
        let Estimates { normals, measures } = prepared.estimates()?;
        let t = prepared.scales.t;
        let op = KernelOperator::heat(
            surface,
            &measures,
            t,
            prepared.operator_options().evaluation,
        )?;
        let source = args.source_point.surfel(&centroids)?;
        let options = GeodesicOptions {
            tau: args.tau,
            ..GeodesicOptions::default()
        };
        let result = match args.method {
            GeodesicMethod::Heat => heat_method(&op, normals.as_slice(), &[source], &options)?,
            GeodesicMethod::HeatExtrapolated => extrapolated_heat_method(
                &op,
                &op.with_time(0.5 * t)?,
                normals.as_slice(),
                &[source],
                &options,
            )?,
        };
        let seconds = run_start.elapsed().as_secs_f64();
        let errors = match shape.and_then(sphere_of) {
            Some((center, radius)) => {
                let unit = |p: [f64; 3]| {
                    let v = [0, 1, 2].map(|a| p[a] - center[a]);
                    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    v.map(|c| c / l)
                };
                let s0 = unit(centroids[source]);
                let exact: Vec<f64> = centroids
                    .iter()
                    .map(|&p| {
                        let q = unit(p);
                        radius
                            * (q[0] * s0[0] + q[1] * s0[1] + q[2] * s0[2])
                                .clamp(-1.0, 1.0)
                                .acos()
                    })
                    .collect();
                let far = far_field_accuracy(
                    &result.distance,
                    &exact,
                    &centroids,
                    source,
                    2.0 * t.sqrt(),
                )?;
                Some((distance_errors(&result.distance, &exact)?, far))
            }
            None => None,
        };
        let far = errors.map(|e| e.1);
        let errors = errors.map(|e| e.0);
        if let (Some((mean, max, rel)), Some(far)) = (errors, far) {
            let quarters: Vec<String> = far
                .quarters
                .iter()
                .map(|e| format!("{:.2}", 100.0 * e))
                .collect();
            let _ = writeln!(
                table,
                "| {h:.4} | {n} | {t:.4} | {:.4} | {mean:.4} | {max:.4} | {:.2} % | {} % | {:.4} |",
                result.tau,
                100.0 * rel,
                quarters.join(", "),
                far.min_chord_ratio
            );
        }
        if index == last {
            let mut csv = String::from("surfel,x,y,z,distance\n");
            for (i, c) in centroids.iter().enumerate() {
                let _ = writeln!(
                    csv,
                    "{i},{},{},{},{:.9e}",
                    c[0], c[1], c[2], result.distance[i]
                );
            }
            let path = args.out.join("geodesic.csv");
            write_file(&path, csv)?;
            files.push(path.display().to_string());
            let mesh = DualMesh::from_surface(surface)?;
            let png = render_mesh(
                mesh.positions(),
                mesh.triangles(),
                Some(&result.distance),
                Colormap::Viridis,
                None,
                &view,
            )?;
            let path = args.out.join("geodesic.png");
            write_file(&path, png)?;
            files.push(path.display().to_string());
        }
        let max_distance = result.distance.iter().fold(0.0f64, |m, v| m.max(*v));
        rows.push(json!({
            "h": h, "n": n, "t": t, "tau": result.tau, "source": source,
            "flow_times": result.flow_times, "unresolved": result.unresolved,
            "method": match args.method { GeodesicMethod::Heat => "heat", GeodesicMethod::HeatExtrapolated => "heat-extrapolated" },
            "scales": crate::operator_args::scales_json(&prepared.scales),
            "max_distance": max_distance,
            "mean_error": errors.map(|e| e.0), "max_error": errors.map(|e| e.1),
            "relative_error": errors.map(|e| e.2),
            "quarter_errors": far.map(|f| f.quarters.to_vec()),
            "min_chord_ratio": far.map(|f| f.min_chord_ratio),
            "heat_iterations": result.heat.iterations,
            "poisson_iterations": result.poisson.iterations,
            "seconds": seconds,
        }));
    }
    let has_truth = rows.iter().any(|r| !r["mean_error"].is_null());
    if has_truth {
        let path = args.out.join("geodesic-errors.md");
        write_file(&path, &table)?;
        files.push(path.display().to_string());
    }
    let seconds = start.elapsed().as_secs_f64();
    if json {
        println!(
            "{}",
            json!({"runs": rows, "files": files, "seconds": seconds})
        );
    } else {
        for r in &rows {
            println!(
                "h = {:.4}: {} surfels, t = {:.4}, τ = {:.4}, CG {}+{} iterations, {:.2} s, max distance {:.4}",
                r["h"].as_f64().unwrap_or(f64::NAN),
                r["n"],
                r["t"].as_f64().unwrap_or(f64::NAN),
                r["tau"].as_f64().unwrap_or(f64::NAN),
                r["heat_iterations"],
                r["poisson_iterations"],
                r["seconds"].as_f64().unwrap_or(f64::NAN),
                r["max_distance"].as_f64().unwrap_or(f64::NAN),
            );
        }
        if has_truth {
            println!("\nerror against the great-circle distance:\n{table}");
        }
        println!("files: {}", files.join(", "));
        println!("time {seconds:.2} s");
    }
    Ok(())
}
