//! `digilap diffusion` (the paper's Fig. 6): heat diffusion of a Dirac on a rotated cube face
//! with COMBI, the heat operator and the direct heat kernel; renders and isotropy numbers.

use crate::input::{create_dir, nearest_surfel, write_file, InputArgs, InputDefaults};
use crate::operator_args::{describe_scales, scales_json, OperatorArgs, ViewArgs};
use crate::render::{render_mesh, Colormap, View};
use clap::Args;
use digilap::diffusion::{heat_kernel_from_point, implicit_step, radial_residual};
use digilap::operators::{Combinatorial, LaplaceOperator, OperatorKind, Scaled};
use digilap::pipeline::NormalSource;
use digilap::{DualMesh, Error, Named, Result};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// The paper's Fig. 6 setting: a rotated cube at h = 0.05.
const DEFAULTS: InputDefaults = InputDefaults {
    shape: Some("cube:a=1,rx=20,ry=30,rz=10"),
    shape_h: 0.05,
};

#[derive(Args, Debug)]
pub struct DiffusionArgs {
    /// The surface (default: the rotated cube cube:a=1,rx=20,ry=30,rz=10 at h = 0.05)
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    /// Source point (default for shapes: the centre of the (rotated) cube's +z face; for
    /// volumes: the surfel of largest z)
    #[command(flatten)]
    pub source_point: crate::input::SourcePoint,
    /// Implicit time step τ
    #[arg(long, default_value_t = 0.01)]
    pub tau: f64,
    /// Number of implicit steps
    #[arg(long, default_value_t = 1)]
    pub steps: usize,
    /// Ring of distances from the source for the isotropy number (min,max)
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.25,0.35",
        value_name = "MIN,MAX"
    )]
    pub ring: Vec<f64>,
    /// Output directory for the renders
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
}

pub fn diffusion(args: &DiffusionArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let prepared = args.input.prepare_with(
        DEFAULTS,
        args.input.h,
        &args.operator_args,
        &[OperatorKind::Heat],
    )?;
    let shape = prepared.shape.as_deref();
    let surface = &prepared.surface;
    let h = surface.h();
    let mesh = DualMesh::from_surface(surface)?;
    let centroids = surface.positions();
    if args.ring.len() != 2 {
        return Err(Error::InvalidArgument("--ring takes MIN,MAX".into()));
    }
    let source = match (&args.source_point.point, shape) {
        (Some(_), _) | (None, None) => args.source_point.surfel(&centroids)?,
        (None, Some(shape)) => {
            // The +z face centre of a (rotated) cube: the surface point farthest along R·e_z.
            let g = shape.unit_normal(shape.project([0.0, 0.0, 10.0]));
            let p = shape.project([10.0 * g[0], 10.0 * g[1], 10.0 * g[2]]);
            if p.iter().any(|v| !v.is_finite()) {
                return Err(Error::InvalidArgument("source must be finite".into()));
            }
            nearest_surfel(&centroids, p)?
        }
    };
    let measure = prepared.normal_source();
    let estimates = prepared.estimates()?;
    let t = prepared.scales.t;
    // Ring on the source's face: equal distance, same normal as the source (the exact normals
    // of a shape, else the estimated ones of the measures).
    let exact;
    let normals = match shape {
        Some(_) => {
            exact = prepared.normals_from(NormalSource::Exact)?;
            &exact
        }
        None => &estimates.normals,
    };
    let n0 = normals.as_slice()[source];
    let (r1, r2) = (args.ring[0], args.ring[1]);
    let ring: Vec<usize> = (0..surface.len())
        .filter(|&i| {
            let d = dist_between(centroids[i], centroids[source]);
            let n = normals.as_slice()[i];
            d >= r1 && d <= r2 && n[0] * n0[0] + n[1] * n0[1] + n[2] * n0[2] > 0.985
        })
        .collect();
    if ring.is_empty() {
        return Err(Error::InvalidArgument(format!(
            "no surfel in the ring [{r1}, {r2}] of the source face"
        )));
    }
    let distances: Vec<f64> = centroids
        .iter()
        .map(|&c| dist_between(c, centroids[source]))
        .collect();
    create_dir(&args.out)?;
    let view = args.view.view(View {
        iso_lines: 16,
        azimuth_deg: 25.0,
        elevation_deg: 25.0,
        ..View::default()
    })?;

    let combi = Scaled::new(Combinatorial::new(surface), 1.0 / (h * h))?;
    let heat = prepared.operator(OperatorKind::Heat, None, Some(&estimates))?;
    let ops: [(&str, &dyn LaplaceOperator); 2] = [("combi", &combi), ("heat", heat.as_ref())];
    let mut isotropy = serde_json::Map::new();
    let mut iterations = serde_json::Map::new();
    let mut renders = Vec::new();
    let mut results: Vec<(String, Vec<f64>)> = Vec::new();
    for (name, op) in ops {
        // A unit mass at the source: M g₀ = e_source.
        let w = op.weights();
        let mut g = vec![0.0; surface.len()];
        g[source] = 1.0 / w[source];
        let mut its = Vec::new();
        for _ in 0..args.steps.max(1) {
            let (next, rep) = implicit_step(op, &g, args.tau, 1e-10, 5000)?;
            its.push(rep.iterations);
            g = next;
        }
        iterations.insert(name.into(), json!(its));
        results.push((name.to_string(), g));
    }
    let kernel = heat_kernel_from_point(
        &centroids,
        centroids[source],
        args.tau * args.steps.max(1) as f64,
    )?;
    results.push(("heat-kernel".into(), kernel));
    for (name, g) in &results {
        isotropy.insert(name.clone(), json!(radial_residual(g, &distances, &ring)?));
        // |ln g|, with g clipped at 1e-12·max g so that far, underflowing values do not
        // swamp the colormap.
        let gmax = g.iter().fold(0.0f64, |m, v| m.max(*v));
        let floor = (1e-12 * gmax).max(f64::MIN_POSITIVE);
        let values: Vec<f64> = g.iter().map(|v| v.max(floor).ln().abs()).collect();
        let png = render_mesh(
            mesh.positions(),
            mesh.triangles(),
            Some(&values),
            Colormap::Viridis,
            None,
            &view,
        )?;
        let path = args.out.join(format!("diffusion-{name}.png"));
        write_file(&path, png)?;
        renders.push(path.display().to_string());
    }
    let seconds = start.elapsed().as_secs_f64();
    let scales = prepared.scales;
    let out = json!({"n": surface.len(), "source": source, "ring_surfels": ring.len(), "t": t,
                     "scales": scales_json(&scales),
                     "measure": measure.name(), "parameters": heat.parameters(),
                     "tau": args.tau, "steps": args.steps, "isotropy": isotropy,
                     "cg_iterations": iterations, "renders": renders, "seconds": seconds});
    if json {
        println!("{out}");
    } else {
        println!(
            "{} surfels, source surfel {source}, ring of {} surfels at distance {r1}–{r2}",
            surface.len(),
            ring.len()
        );
        println!("{}", describe_scales(&scales));
        for (name, _) in &results {
            println!(
                "isotropy (radial residual of ln g on the ring) {name:12} {:.4}",
                isotropy[name].as_f64().unwrap_or(f64::NAN)
            );
        }
        println!("renders: {}", renders.join(", "));
        println!("time {seconds:.2} s");
    }
    Ok(())
}

fn dist_between(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>()).sqrt()
}
