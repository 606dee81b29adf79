//! `digilap convergence`: the paper's Fig. 3, as CSV, a markdown table with fitted rates, and
//! log-log plots (PNG and SVG).

use crate::input::{create_dir, write_file, InputArgs, InputDefaults};
use crate::operator_args::OperatorArgs;
use crate::plot::{LogLogPlot, Series, PALETTE};
use clap::Args;
use digilap::expr::Expr;
use digilap::pipeline::{NormalSource, Positions};
use digilap::{Error, Named, Result};
use digilap_lab::convergence::{
    default_steps, fitted_rate, run, spectral_fidelity, Record, Setup, SpectralRecord, Variant,
    SPECTRAL_COUNT,
};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// The unit sphere, the paper's shape.
const DEFAULTS: InputDefaults = InputDefaults {
    shape: Some("sphere"),
    shape_h: 0.1,
};

#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// The shape, which needs ground truth (default: the unit sphere; --h gives a single step)
    #[command(flatten)]
    pub input: InputArgs,
    /// Functions, separated by ';'
    #[arg(long, default_value = "cos(z);x^2;exp(x)")]
    pub functions: String,
    /// Grid steps, separated by ','. Default: 0.2·2^(−k/2) down to 0.01
    #[arg(long, value_delimiter = ',')]
    pub steps: Option<Vec<f64>>,
    /// Add h = 1/128 and 1/256 to the default steps
    #[arg(long)]
    pub fine: bool,
    /// Grid steps of the spectral fidelity table (first 25 eigenvalues against the shape's
    /// exact spectrum, when it has one: the sphere's l(l+1)/r²); empty ("") skips it
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.05,0.025,0.0125")]
    pub spectral_steps: Vec<String>,
    /// Output directory
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
}

fn slug(text: &str) -> String {
    let s: String = text
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    s.trim_matches('_').to_string()
}

pub fn convergence(args: &ConvergenceArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    if !args.input.is_shape(DEFAULTS) {
        return Err(Error::InvalidArgument(
            "convergence needs an implicit shape with ground truth (--shape), not a volume file"
                .into(),
        ));
    }
    if args.input.rotate.is_some() {
        return Err(Error::InvalidArgument(
            "convergence sweeps axis-aligned grids; --rotate is for the single-grid commands"
                .into(),
        ));
    }
    if args.input.positions == Positions::Interpolated {
        return Err(Error::InvalidArgument(
            "interpolated positions need a grey image selected by a threshold".into(),
        ));
    }
    let shape = digilap::parse_shape(args.input.source.shape.as_deref().unwrap_or("sphere"))?;
    let functions: Vec<Expr> = args
        .functions
        .split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(Expr::parse)
        .collect::<Result<_>>()?;
    let steps = match (&args.steps, args.input.h) {
        (Some(s), _) => s.clone(),
        (None, Some(h)) => vec![h.isotropic()?],
        (None, None) => default_steps(args.fine),
    };
    if let Some(h) = steps.iter().find(|h| !(h.is_finite() && **h > 0.0)) {
        return Err(Error::InvalidArgument(format!("grid step {h} must be > 0")));
    }
    let oa = &args.operator_args;
    let setup = Setup {
        // The paper's experiment on unit-size shapes: its own t unless --t says otherwise.
        operators: digilap::operators::OperatorOptions {
            t: oa.t.unwrap_or(digilap::operators::KernelTime::Paper),
            ..oa.options()
        },
        adjacency: args.input.adjacency,
        ii: digilap::pipeline::IiRule {
            k: oa
                .normal_args
                .ii_k
                .unwrap_or(digilap::normals::integral_invariant::DEFAULT_K),
            ..oa.normal_args.rule()
        },
    };
    let variants = match oa.measure {
        None => Variant::full_set(),
        Some(m) => Variant::with_measure(
            &Variant::full_set(),
            match m {
                NormalSource::Gradient => {
                    return Err(Error::InvalidArgument(
                        "convergence runs on implicit shapes, which have no grey levels: \
                         --measure gradient needs a grey image"
                            .into(),
                    ))
                }
                m => m,
            },
        ),
    };
    create_dir(&args.out)?;

    // Progress on the command's bar (the context's), one step per (h, operator, function).
    let total = (steps.len() * variants.len() * functions.len()) as f64;
    let records = run(
        shape.as_ref(),
        &functions,
        &variants,
        &steps,
        &setup,
        |done, _, _| digilap::context::report(done as f64 / total),
    )?;

    // CSV.
    let mut csv = String::from("operator,measure,function,h,n,t,l2,linf,seconds\n");
    for r in &records {
        let _ = writeln!(
            csv,
            "{},{},\"{}\",{},{},{},{},{},{}",
            r.variant.kind.name(),
            r.variant.measure_name(),
            r.function,
            r.h,
            r.n,
            r.t,
            r.l2,
            r.linf,
            r.seconds
        );
    }
    let csv_path = args.out.join("convergence.csv");
    write_file(&csv_path, csv.as_bytes())?;

    // Markdown with fitted rates, and one plot per function.
    let mut md = format!(
        "# Convergence on `{}` ({} kernel time)\n\nErrors at the finest h = {} and least-squares rates \
         of l2 and linf against h over all steps.\n",
        shape.describe(),
        setup.operators.t,
        steps.iter().cloned().fold(f64::INFINITY, f64::min)
    );
    let mut rates = Vec::new();
    let mut plots = Vec::new();
    for f in &functions {
        let _ = writeln!(
            md,
            "\n## {}\n\n| operator | l2 | linf | rate l2 | rate linf |\n|---|---:|---:|---:|---:|",
            f.text()
        );
        let mut plot = LogLogPlot {
            title: format!("{}: l2 solid, linf dashed", f.text()),
            x_label: "h".into(),
            y_label: "error".into(),
            series: Vec::new(),
        };
        for (vi, v) in variants.iter().enumerate() {
            let rs: Vec<&Record> = records
                .iter()
                .filter(|r| r.variant == *v && r.function == f.text())
                .collect();
            let l2: Vec<(f64, f64)> = rs.iter().map(|r| (r.h, r.l2)).collect();
            let linf: Vec<(f64, f64)> = rs.iter().map(|r| (r.h, r.linf)).collect();
            let (r2, ri) = (fitted_rate(&l2), fitted_rate(&linf));
            let finest = rs.iter().min_by(|a, b| a.h.total_cmp(&b.h));
            if let Some(fr) = finest {
                let _ = writeln!(
                    md,
                    "| {} | {:.3e} | {:.3e} | {r2:.2} | {ri:.2} |",
                    v.label(),
                    fr.l2,
                    fr.linf
                );
            }
            rates.push(
                json!({"operator": v.kind.name(), "measure": v.measure_name(), "function": f.text(),
                              "rate_l2": r2, "rate_linf": ri,
                              "l2": finest.map(|r| r.l2), "linf": finest.map(|r| r.linf)}),
            );
            let color = PALETTE[vi % PALETTE.len()];
            plot.series.push(Series {
                label: v.label(),
                points: l2,
                color,
                dashed: false,
            });
            plot.series.push(Series {
                label: v.label(),
                points: linf,
                color,
                dashed: true,
            });
        }
        let base = args.out.join(format!("convergence-{}", slug(f.text())));
        let (svg, png) = (base.with_extension("svg"), base.with_extension("png"));
        write_file(&svg, plot.to_svg()?.as_bytes())?;
        write_file(&png, plot.to_png()?)?;
        plots.push(png.display().to_string());
        plots.push(svg.display().to_string());
    }
    // The spectral fidelity table, for shapes with a known spectrum.
    let spectral_steps: Vec<f64> = args
        .spectral_steps
        .iter()
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|h| h.is_finite() && *h > 0.0)
                .ok_or_else(|| Error::InvalidArgument(format!("spectral step '{s}' must be > 0")))
        })
        .collect::<Result<_>>()?;
    let mut spectral_json = Vec::new();
    let mut spectral_path = None;
    if !spectral_steps.is_empty() && shape.laplacian_spectrum(2).is_some() {
        let total = (spectral_steps.len() * variants.len()) as f64;
        let spectral = spectral_fidelity(
            shape.as_ref(),
            &variants,
            &spectral_steps,
            &setup,
            SPECTRAL_COUNT,
            |done, _, _| digilap::context::report(done as f64 / total),
        )?;
        let mut csv = String::from("operator,measure,h,n,index,lambda,exact,seconds\n");
        for r in &spectral {
            for (i, (l, e)) in r.eigenvalues.iter().zip(&r.exact).enumerate() {
                let _ = writeln!(
                    csv,
                    "{},{},{},{},{i},{l:.17e},{e},{}",
                    r.variant.kind.name(),
                    r.variant.measure_name(),
                    r.h,
                    r.n,
                    r.seconds
                );
            }
            spectral_json.push(json!({
                "operator": r.variant.kind.name(), "measure": r.variant.measure_name(),
                "h": r.h, "n": r.n, "mean_relative_error": r.mean_relative_error,
                "max_relative_error": r.max_relative_error, "note": r.note, "seconds": r.seconds,
            }));
        }
        let path = args.out.join("spectral.csv");
        write_file(&path, csv.as_bytes())?;
        spectral_path = Some(path.display().to_string());
        md.push_str(&spectral_table(&spectral, &variants, &spectral_steps));
    }
    let md_path = args.out.join("convergence.md");
    write_file(&md_path, md.as_bytes())?;
    let seconds = start.elapsed().as_secs_f64();
    if json {
        println!(
            "{}",
            json!({"records": records.len(), "csv": csv_path.display().to_string(),
                   "markdown": md_path.display().to_string(), "plots": plots, "rates": rates,
                   "spectral": spectral_json, "spectral_csv": spectral_path, "seconds": seconds})
        );
    } else {
        print!("{md}");
        println!(
            "\nwrote {}, {} and {} plots in {seconds:.1} s",
            csv_path.display(),
            md_path.display(),
            plots.len()
        );
    }
    Ok(())
}

/// The markdown table of the spectral fidelity: mean (max) relative error of the first
/// eigenvalues per operator (rows) and grid step (columns).
fn spectral_table(records: &[SpectralRecord], variants: &[Variant], steps: &[f64]) -> String {
    let mut md = format!(
        "\n## Spectral fidelity\n\nFirst {SPECTRAL_COUNT} eigenvalues of (−M·L)x = λMx against \
         the exact spectrum (l(l+1)/r² on a sphere): mean (max) relative error over the non-zero \
         ones.\n\n| operator |"
    );
    for h in steps {
        let n = records.iter().find(|r| r.h == *h).map_or(0, |r| r.n);
        let _ = write!(md, " h = {h} ({n}) |");
    }
    md.push_str("\n|---|");
    for _ in steps {
        md.push_str("---:|");
    }
    md.push('\n');
    for v in variants {
        let _ = write!(md, "| {} |", v.label());
        for h in steps {
            let cell = records
                .iter()
                .find(|r| r.variant == *v && r.h == *h)
                .map_or("–".to_string(), |r| {
                    match (r.mean_relative_error, r.max_relative_error) {
                        (Some(mean), Some(max)) => {
                            format!("{:.2} % ({:.1} %)", 100.0 * mean, 100.0 * max)
                        }
                        _ if r.variant.kind == digilap::operators::OperatorKind::MeanValue => {
                            "n/a (not self-adjoint)".to_string()
                        }
                        _ => "skipped (cost)".to_string(),
                    }
                });
            let _ = write!(md, " {cell} |");
        }
        md.push('\n');
    }
    md
}
