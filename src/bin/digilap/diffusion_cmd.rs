//! `digilap diffusion` (the paper's Fig. 6): heat diffusion of a Dirac on a rotated cube face
//! with COMBI, the heat operator and the direct heat kernel; renders and isotropy numbers.

use clap::Args;
use digilap::diffusion::{heat_kernel_from_point, implicit_step, radial_residual};
use digilap::operators::{
    Combinatorial, KernelEvaluation, KernelOperator, KernelTime, LaplaceOperator, Scaled,
};
use digilap::render::{render_mesh, Colormap, View};
use digilap::{
    digitize, parse_shape, Adjacency, DigitalSurface, DualMesh, Error, IntegralInvariant,
    NormalField, Result, SurfelMeasures,
};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct DiffusionArgs {
    /// Implicit shape
    #[arg(long, default_value = "cube:a=1,rx=20,ry=30,rz=10")]
    pub shape: String,
    /// Grid step
    #[arg(long, default_value_t = 0.05)]
    pub h: f64,
    /// Source point (default: the centre of the cube's +z face, rotated)
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "X,Y,Z"
    )]
    pub source: Option<Vec<f64>>,
    /// Implicit time step τ
    #[arg(long, default_value_t = 0.01)]
    pub tau: f64,
    /// Number of implicit steps
    #[arg(long, default_value_t = 1)]
    pub steps: usize,
    /// Kernel time of the heat operator: paper, dgtal or a value
    #[arg(long, default_value = "paper")]
    pub t: String,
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
    /// Print one JSON object on stdout
    #[arg(long)]
    pub json: bool,
}

pub fn diffusion(args: &DiffusionArgs) -> Result<()> {
    let start = Instant::now();
    let shape = parse_shape(&args.shape)?;
    let h = args.h;
    let surface = DigitalSurface::extract(digitize(shape.as_ref(), h, None)?, Adjacency::Interior)?;
    let mesh = DualMesh::from_surface(&surface)?;
    let centroids = surface.centroids();
    if args.ring.len() != 2 || args.source.as_ref().is_some_and(|v| v.len() != 3) {
        return Err(Error::InvalidArgument(
            "--ring takes MIN,MAX and --source X,Y,Z".into(),
        ));
    }
    let source_point = match &args.source {
        Some(v) => [v[0], v[1], v[2]],
        None => {
            // The +z face centre of a (rotated) cube: the surface point farthest along R·e_z.
            let g = shape.unit_normal(shape.project([0.0, 0.0, 10.0]));
            shape.project([10.0 * g[0], 10.0 * g[1], 10.0 * g[2]])
        }
    };
    if source_point.iter().any(|v| !v.is_finite()) {
        return Err(Error::InvalidArgument("source must be finite".into()));
    }
    let dist = |p: [f64; 3]| {
        ((0..3)
            .map(|a| (p[a] - source_point[a]).powi(2))
            .sum::<f64>())
        .sqrt()
    };
    let source = (0..surface.len())
        .min_by(|&a, &b| dist(centroids[a]).total_cmp(&dist(centroids[b])))
        .ok_or_else(|| Error::InvalidArgument("empty surface".into()))?;
    let mu = SurfelMeasures::new(
        &surface,
        &NormalField::integral_invariant(&surface, &IntegralInvariant::dgtal(h)?)?,
    )?;
    let t = args.t.parse::<KernelTime>()?.at(h)?;
    // Ring on the source's face: equal distance, same exact normal as the source.
    let exact = NormalField::exact(&surface, shape.as_ref());
    let n0 = exact.as_slice()[source];
    let (r1, r2) = (args.ring[0], args.ring[1]);
    let ring: Vec<usize> = (0..surface.len())
        .filter(|&i| {
            let d = dist_between(centroids[i], centroids[source]);
            let n = exact.as_slice()[i];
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
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(args.out.display(), e))?;

    let combi = Scaled::new(Combinatorial::new(&surface), 1.0 / (h * h))?;
    let heat = KernelOperator::heat(&surface, &mu, t, KernelEvaluation::DEFAULT)?;
    let ops: [(&str, &dyn LaplaceOperator); 2] = [("combi", &combi), ("heat", &heat)];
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
        let view = View {
            iso_lines: 16,
            azimuth_deg: 25.0,
            elevation_deg: 25.0,
            ..View::default()
        };
        let png = render_mesh(
            mesh.positions(),
            mesh.triangles(),
            Some(&values),
            Colormap::Viridis,
            None,
            &view,
        )?;
        let path = args.out.join(format!("diffusion-{name}.png"));
        std::fs::write(&path, png).map_err(|e| Error::io(path.display(), e))?;
        renders.push(path.display().to_string());
    }
    let seconds = start.elapsed().as_secs_f64();
    let out = json!({"n": surface.len(), "source": source, "ring_surfels": ring.len(), "t": t,
                     "tau": args.tau, "steps": args.steps, "isotropy": isotropy,
                     "cg_iterations": iterations, "renders": renders, "seconds": seconds});
    if args.json {
        println!("{out}");
    } else {
        println!(
            "{} surfels, source surfel {source}, ring of {} surfels at distance {r1}–{r2}",
            surface.len(),
            ring.len()
        );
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
