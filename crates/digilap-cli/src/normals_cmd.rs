//! `digilap normals`: normal estimation and surfel measures.

use crate::input::InputArgs;
use crate::input::InputDefaults;
use crate::operator_args::{named, NormalArgs};
use clap::Args;
use digilap::mesh_io::{write_mesh, MeshFormat, VertexAttributes};
use digilap::pipeline::NormalSource;
use digilap::{DigitalSurface, DualMesh, Named, NormalField, Result, SurfelMeasures};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct NormalsArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Normal estimator
    #[arg(long, value_parser = named::<NormalSource>(), default_value = "ii")]
    pub estimator: NormalSource,
    #[command(flatten)]
    pub normal_args: NormalArgs,
    /// Write the dual mesh with per-vertex normals, μ ("mu") and μ/area ("quality", μ/h² on an isotropic grid) as PLY
    #[arg(long, value_name = "FILE.ply")]
    pub out: Option<PathBuf>,
}

pub fn normals(args: &NormalsArgs, json: bool) -> Result<()> {
    let mut recipe = args.input.recipe(InputDefaults::REQUIRED, args.input.h)?;
    recipe.normals = args.estimator;
    recipe.ii = args.normal_args.rule();
    let prepared = recipe.prepare(&[])?;
    let surface = &prepared.surface;
    let h = surface.h();
    let start = Instant::now();
    let mut ii_radius = None;
    let mut ii_plan = None;
    if args.estimator == NormalSource::Ii {
        let ii = prepared.integral_invariant();
        ii_radius = Some(ii.radius);
        ii_plan = Some(ii.plan(surface)?);
    }
    let field = prepared.normals()?;
    let measures = SurfelMeasures::new(surface, &field)?;
    let seconds = start.elapsed().as_secs_f64();
    let area = measures.total_area();

    let mut out = json!({
        "n": surface.len(),
        "area": area,
        "seconds": seconds,
        "estimator": args.estimator.name(),
        "h": h,
        "length_scale": prepared.scales.length_scale,
    });
    if let Some(r) = ii_radius {
        out["ii_radius"] = json!(r);
        out["ii_radius_voxels"] = json!(r / h);
    }
    if let Some(plan) = &ii_plan {
        out["ii_method"] = json!(plan.method.name());
        out["ii_estimates"] = json!({
            "exact_seconds": plan.exact_seconds,
            "fft_seconds": plan.fft_seconds,
            "fft_bytes": plan.fft_bytes,
            "balls": plan.balls,
        });
    }
    if let Some(shape) = prepared.shape.as_deref() {
        if let Some(exact) = shape.area() {
            out["area_exact"] = json!(exact);
            out["area_error"] = json!((area - exact) / exact);
        }
        let reference = NormalField::exact(surface, shape);
        let (mean, max) = field.angle_errors_deg(&reference)?;
        out["angle_mean_deg"] = json!(mean);
        out["angle_max_deg"] = json!(max);
    }
    if let Some(path) = &args.out {
        write_normals_ply(path, surface, &field, &measures)?;
        out["out"] = json!(path.display().to_string());
    }

    if json {
        println!("{out}");
    } else {
        println!("surfels         {}", surface.len());
        println!("estimator       {}", args.estimator.name());
        println!("length scale ℓ  {:.6}", prepared.scales.length_scale);
        if let Some(r) = ii_radius {
            println!("II radius       {r:.6} ({:.2} voxels)", r / h);
        }
        if let Some(plan) = &ii_plan {
            println!(
                "II moments      {} (estimates: exact {:.2} s, FFT {:.2} s and {:.2} GB)",
                plan.method.name(),
                plan.exact_seconds,
                plan.fft_seconds,
                plan.fft_bytes as f64 / 1e9
            );
        }
        println!("area            {area:.10}");
        if let Some(e) = out.get("area_exact") {
            println!(
                "exact area      {:.10} (relative error {:+.3e})",
                e.as_f64().unwrap_or(f64::NAN),
                out["area_error"].as_f64().unwrap_or(f64::NAN)
            );
        }
        if let Some(m) = out.get("angle_mean_deg") {
            println!(
                "angle error     mean {:.5}°, max {:.5}° (against exact normals)",
                m.as_f64().unwrap_or(f64::NAN),
                out["angle_max_deg"].as_f64().unwrap_or(f64::NAN)
            );
        }
        println!("time            {seconds:.3} s");
        if let Some(path) = &args.out {
            println!("wrote           {}", path.display());
        }
    }
    Ok(())
}

/// The dual mesh with the normals (also as RGB = (n + 1)/2), μ and μ/area (μ/h² on an isotropic
/// grid) per vertex.
fn write_normals_ply(
    path: &std::path::Path,
    surface: &DigitalSurface,
    field: &NormalField,
    measures: &SurfelMeasures,
) -> Result<()> {
    let format = MeshFormat::from_path(path)?;
    let mesh = DualMesh::from_surface(surface)?;
    // μ over the face's area (h² on an isotropic grid): |n·n_trivial|.
    let grid = surface.grid();
    let quality: Vec<f64> = measures
        .values()
        .iter()
        .enumerate()
        .map(|(i, m)| m / grid.face_area(surface.surfel(i).axis))
        .collect();
    let colors: Vec<[u8; 3]> = field
        .as_slice()
        .iter()
        .map(|n| n.map(|c| ((c + 1.0) * 127.5).round().clamp(0.0, 255.0) as u8))
        .collect();
    let attrs = VertexAttributes {
        normals: Some(field.as_slice()),
        colors: Some(&colors),
        scalars: vec![("mu", measures.values()), ("quality", &quality)],
        comment: None,
    };
    write_mesh(path, format, mesh.positions(), mesh.triangles(), &attrs)
}
