//! `digilap spectral` (the paper's Figs. 4 and 5): eigenpairs of `(−M·L) x = λ M x`,
//! reconstructions of the surface from the first k eigenvectors, eigenfunction renders.

use crate::input::{create_dir, write_file, InputArgs};
use crate::operator_args::{describe_scales, named, scales_json, OperatorArgs, ViewArgs};
use crate::plot::{LogLogPlot, Series, PALETTE};
use crate::render::{mosaic, render_mesh_rgb, Colormap, View};
use clap::{Args, ValueEnum};
use digilap::operators::{LaplaceOperator, OperatorKind};
use digilap::spectral::{
    dense_eigenpairs, heat_eigenvalue_bias, prefers_dense, smallest_eigenpairs, EigenOptions,
    Eigenpairs, SpectralTransform,
};
use digilap::{DualMesh, Error, Named, Result};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct SpectralArgs {
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
    /// Operators, comma-separated (default: the most accurate for spectra, docs/results.md)
    #[arg(long, value_parser = named::<OperatorKind>(), value_delimiter = ',', default_value = "polygonal")]
    pub operator: Vec<OperatorKind>,
    /// Number of eigenpairs (smallest eigenvalues)
    #[arg(long, default_value_t = 100)]
    pub k: usize,
    /// All eigenpairs, by dense diagonalisation (implies --method dense)
    #[arg(long)]
    pub all: bool,
    /// Eigensolver
    #[arg(long, value_enum, default_value = "auto")]
    pub method: Method,
    /// Block size of the Krylov method (default: clamp(k/8, 4, 32), rounded down to a multiple of 8 from 8 on)
    #[arg(long)]
    pub block: Option<usize>,
    /// Convergence tolerance of the Krylov method (relative residual)
    #[arg(long, default_value_t = 1e-10)]
    pub eig_tolerance: f64,
    /// Spectral transformation of the Krylov method
    #[arg(long, value_enum, default_value = "auto")]
    pub transform: Transform,
    /// Reconstruct the surfel positions from the first k eigenvectors, for each k listed
    #[arg(long, value_delimiter = ',', value_name = "K1,K2,...")]
    pub reconstruct: Vec<usize>,
    /// Render the first N eigenfunctions (blue–white–red mosaic)
    #[arg(long, default_value_t = 0)]
    pub modes: usize,
    /// Render view (default: azimuth 30, elevation 20, 256 px)
    #[command(flatten)]
    pub view: ViewArgs,
    /// Output directory (CSV, plots, renders)
    #[arg(long, default_value = "results/spectral")]
    pub out: PathBuf,
}

/// Eigensolver of `digilap spectral`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Dense when k is more than 9 % of the spectrum (measured faster there), Krylov otherwise
    Auto,
    /// Thick-restart block Krylov: the first k pairs
    Krylov,
    /// Dense diagonalisation: all pairs, keeps k
    Dense,
}

/// Spectral transformation of the Krylov method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Transform {
    /// Shift-invert for sparse operators, none for dense ones
    Auto,
    /// Plain Krylov on the operator
    None,
    /// Shift-invert by sparse Cholesky (sparse operators)
    ShiftInvert,
}

/// Expected underestimation of the largest eigenvalue (above this, the heat operator warns).
const HEAT_BIAS_WARNING: f64 = 0.01;

/// The warning for a heat operator whose time is too large for the eigenvalues asked: its
/// expected relative error on the largest ([`heat_eigenvalue_bias`]).
fn heat_bias_warning(kind: OperatorKind, pairs: &Eigenpairs, t: f64) -> Option<String> {
    if kind != OperatorKind::Heat {
        return None;
    }
    let last = *pairs.values().last()?;
    let bias = heat_eigenvalue_bias(last, t);
    (bias > HEAT_BIAS_WARNING).then(|| {
        format!(
            "heat at t = {t:.4}: λ{} = {last:.6} is expected {:.1} % too low (on a plane the \
             heat operator gives (1 − e^(−λt))/t); --operator polygonal is accurate for \
             spectra, or lower --t",
            pairs.len() - 1,
            100.0 * bias
        )
    })
}

/// M-weighted RMS and max distance between positions and their reconstruction.
fn reconstruction_error(pairs: &Eigenpairs, positions: &[[f64; 3]], k: usize) -> Result<Recon> {
    let coords: Vec<Vec<f64>> = (0..3)
        .map(|a| positions.iter().map(|p| p[a]).collect())
        .collect();
    let rec: Vec<Vec<f64>> = coords
        .iter()
        .map(|c| pairs.reconstruct(c, k))
        .collect::<Result<_>>()?;
    let w = pairs.weights();
    let mut sum = 0.0;
    let mut max = 0.0f64;
    let mut points = Vec::with_capacity(positions.len());
    for i in 0..positions.len() {
        let d2: f64 = (0..3).map(|a| (coords[a][i] - rec[a][i]).powi(2)).sum();
        sum += w[i] * d2;
        max = max.max(d2.sqrt());
        points.push([rec[0][i], rec[1][i], rec[2][i]]);
    }
    let total: f64 = w.iter().sum();
    Ok(Recon {
        k,
        rms: (sum / total).sqrt(),
        max,
        points,
    })
}

struct Recon {
    k: usize,
    rms: f64,
    max: f64,
    points: Vec<[f64; 3]>,
}

pub fn spectral(args: &SpectralArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let view = args.view.view(View {
        width: 256,
        height: 256,
        azimuth_deg: 30.0,
        elevation_deg: 20.0,
        iso_lines: 0,
    })?;
    let prepared = args.input.prepare(&args.operator_args, &args.operator)?;
    let surface = &prepared.surface;
    let n = surface.len();
    // Each connected component adds a zero eigenvalue: say so before the user reads them.
    let components = surface.components().0;
    if components > 1 {
        eprintln!(
            "warning: the surface has {components} connected components: the first \
             {components} eigenvalues are 0 (one constant mode each); select one structure, or \
             use `digilap shape-dna`, which keeps the largest component"
        );
    }
    let k = if args.all { n } else { args.k };
    let dense = args.all
        || args.method == Method::Dense
        || (args.method == Method::Auto && prefers_dense(n, k));
    if k == 0 || k > n {
        return Err(Error::InvalidArgument(format!(
            "--k {k} must be within 1..{n} (the number of surfels)"
        )));
    }
    if let Some(&bad) = args.reconstruct.iter().find(|&&r| r == 0 || r > k) {
        return Err(Error::InvalidArgument(format!(
            "--reconstruct {bad}: each k must be within 1..{k} (the computed pairs)"
        )));
    }
    if args.modes > k {
        return Err(Error::InvalidArgument(format!(
            "--modes {} exceeds the {k} computed pairs",
            args.modes
        )));
    }
    let kinds = &args.operator;
    let mesh = DualMesh::from_surface(surface)?;
    let estimates = match kinds
        .iter()
        .any(|k| k.needs_measures() || k.needs_normals())
    {
        true => {
            eprintln!(
                "estimating normals and measures ({})",
                prepared.normal_source().name()
            );
            Some(prepared.estimates()?)
        }
        false => None,
    };
    let options = EigenOptions {
        block: args.block,
        tolerance: args.eig_tolerance,
        transform: match args.transform {
            Transform::None => SpectralTransform::None,
            Transform::ShiftInvert => SpectralTransform::ShiftInvert { shift: None },
            Transform::Auto => SpectralTransform::Auto,
        },
        ..EigenOptions::default()
    };
    create_dir(&args.out)?;
    let centroids = surface.positions();
    let mut files = Vec::new();
    let mut reports = Vec::new();
    let mut errors_csv = String::from("operator,k,rms,max\n");
    let mut plot = LogLogPlot {
        title: "Reconstruction error of the surfel positions".into(),
        x_label: "k (eigenvectors)".into(),
        y_label: "error (length units)".into(),
        series: Vec::new(),
    };
    let mut residual_max = 0.0f64;
    for (index, &kind) in kinds.iter().enumerate() {
        let op_start = Instant::now();
        let op: Box<dyn LaplaceOperator> =
            prepared.operator(kind, Some(&mesh), estimates.as_ref())?;
        // The positions and triangles of the operator's degrees of freedom (the dual mesh, or
        // the surfels' quads on the pointels).
        let (dof_positions, dof_triangles) =
            crate::operator_args::dof_mesh(op.as_ref(), surface, &mesh)?;
        let (dof_positions, dof_triangles) = (
            dof_positions.as_deref().unwrap_or(&centroids),
            dof_triangles.as_deref().unwrap_or(mesh.triangles()),
        );
        eprintln!(
            "{}: {} eigenpairs of a size-{n} operator ({})",
            kind.name(),
            k,
            if dense { "dense" } else { "krylov" }
        );
        let pairs = if dense {
            dense_eigenpairs(op.as_ref(), Some(k), 0.0, k.min(512))?
        } else {
            smallest_eigenpairs(op.as_ref(), k, &options)?
        };
        let seconds = op_start.elapsed().as_secs_f64();
        if !pairs.phases().is_empty() {
            let phases: Vec<String> = pairs
                .phases()
                .iter()
                .map(|(name, s)| format!("{name} {s:.1} s"))
                .collect();
            eprintln!("  {}", phases.join(", "));
        }
        residual_max = residual_max.max(pairs.residual_max());
        let bias = heat_bias_warning(kind, &pairs, prepared.scales.t);
        if let Some(warning) = &bias {
            eprintln!("warning: {warning}");
        }
        let mut eig_csv = String::from("index,lambda,residual\n");
        for (i, l) in pairs.values().iter().enumerate() {
            let r = pairs.residuals().get(i).copied().unwrap_or(f64::NAN);
            let _ = writeln!(eig_csv, "{i},{l:.17e},{r:.3e}");
        }
        let path = args.out.join(format!("eigenvalues-{}.csv", kind.name()));
        write_file(&path, eig_csv.as_bytes())?;
        files.push(path.display().to_string());

        let mut recon_json = Vec::new();
        let mut images = Vec::new();
        let mut rms_points = Vec::new();
        let mut max_points = Vec::new();
        for &kr in &args.reconstruct {
            let rec = reconstruction_error(&pairs, dof_positions, kr)?;
            let _ = writeln!(
                errors_csv,
                "{},{},{:.6e},{:.6e}",
                kind.name(),
                rec.k,
                rec.rms,
                rec.max
            );
            rms_points.push((kr as f64, rec.rms));
            max_points.push((kr as f64, rec.max));
            let image = render_mesh_rgb(
                &rec.points,
                dof_triangles,
                None,
                Colormap::Grey,
                None,
                &view,
            )?;
            let path = args
                .out
                .join(format!("reconstruction-{}-k{kr}.png", kind.name()));
            write_file(&path, &image.to_png()?)?;
            files.push(path.display().to_string());
            images.push(image);
            recon_json.push(json!({"k": kr, "rms": rec.rms, "max": rec.max}));
        }
        if !images.is_empty() {
            let path = args
                .out
                .join(format!("reconstructions-{}.png", kind.name()));
            write_file(&path, &mosaic(&images, images.len().min(6))?.to_png()?)?;
            files.push(path.display().to_string());
            let color = PALETTE[index % PALETTE.len()];
            plot.series.push(Series {
                label: format!("{} rms", kind.name()),
                points: rms_points,
                color,
                dashed: false,
            });
            plot.series.push(Series {
                label: format!("{} max", kind.name()),
                points: max_points,
                color,
                dashed: true,
            });
        }
        if args.modes > 0 {
            let modes: Vec<_> = (0..args.modes)
                .map(|i| {
                    render_mesh_rgb(
                        dof_positions,
                        dof_triangles,
                        Some(pairs.vector(i)),
                        Colormap::BlueWhiteRed,
                        None,
                        &view,
                    )
                })
                .collect::<Result<_>>()?;
            let path = args.out.join(format!("modes-{}.png", kind.name()));
            write_file(&path, &mosaic(&modes, 5)?.to_png()?)?;
            files.push(path.display().to_string());
        }
        reports.push(json!({
            "operator": kind.name(),
            "parameters": op.parameters(),
            "method": pairs.method(),
            "eigenvalues": pairs.values(),
            "residual_max": pairs.residual_max(),
            "residuals_checked": pairs.residuals().len(),
            "applications": pairs.applications(),
            "approximation": pairs.approximation(),
            "seconds": seconds,
            "phases": pairs.phases().iter().map(|(name, s)| json!({"phase": name, "seconds": s})).collect::<Vec<_>>(),
            "reconstruction": recon_json,
            "warning": bias,
        }));
    }
    if !args.reconstruct.is_empty() {
        let path = args.out.join("reconstruction-errors.csv");
        write_file(&path, errors_csv.as_bytes())?;
        files.push(path.display().to_string());
        let png = args.out.join("reconstruction-errors.png");
        write_file(&png, &plot.to_png()?)?;
        let svg = args.out.join("reconstruction-errors.svg");
        write_file(&svg, plot.to_svg()?.as_bytes())?;
        files.push(png.display().to_string());
        files.push(svg.display().to_string());
    }
    let seconds = start.elapsed().as_secs_f64();
    let scales = prepared.scales;
    let first = &reports[0];
    if json {
        println!(
            "{}",
            json!({"n": n, "k": k, "components": components, "eigenvalues": first["eigenvalues"], "residual_max": residual_max,
                   "scales": scales_json(&scales),
                   "seconds": seconds, "operators": reports, "files": files})
        );
    } else {
        println!("{n} surfels, {k} eigenpairs of (−M·L) x = λ M x (M-orthonormal vectors)");
        println!("{}", describe_scales(&scales));
        for r in &reports {
            let values: Vec<String> = r["eigenvalues"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .take(8)
                        .map(|v| format!("{:.6}", v.as_f64().unwrap_or(f64::NAN)))
                        .collect()
                })
                .unwrap_or_default();
            println!(
                "{:18} {:20} λ = {} …  residual max {:.2e}  {} applications  {:.2} s",
                r["operator"].as_str().unwrap_or(""),
                r["method"].as_str().unwrap_or(""),
                values.join(", "),
                r["residual_max"].as_f64().unwrap_or(f64::NAN),
                r["applications"],
                r["seconds"].as_f64().unwrap_or(f64::NAN)
            );
            for rec in r["reconstruction"].as_array().into_iter().flatten() {
                println!(
                    "    k = {:4}  rms {:.4}  max {:.4}",
                    rec["k"],
                    rec["rms"].as_f64().unwrap_or(f64::NAN),
                    rec["max"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
        println!("files: {}", files.join(", "));
        println!("time {seconds:.2} s");
    }
    Ok(())
}
