//! `digilap`: the command-line front end of the library.
//!
//! Every command accepts `--json` and then prints exactly one JSON object on stdout; otherwise it
//! prints human-readable text. Logs go to stderr; errors are a message on stderr and exit code 1.

// Index loops over fixed-size coordinate arrays read better than zipped iterators (as in the
// library).
#![allow(clippy::needless_range_loop)]

mod convergence_cmd;
mod diffusion_cmd;
mod eval_cmd;
mod geodesic_cmd;
mod info_cmd;
mod input;
mod normals_cmd;
mod operator_args;
mod operator_cmds;
mod plot;
mod render;
mod render_cmd;
mod spectral_cmd;
mod surface_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "digilap",
    version,
    about = "Laplace–Beltrami operators on digital surfaces",
    long_about = "Laplace–Beltrami operators on digital surfaces (boundaries of voxel sets).\n\
                  Inputs are implicit shapes (--shape) digitized at grid step --h, or volumes (--vol)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Print exactly one JSON object on stdout (human-readable text otherwise)
    #[arg(long, global = true)]
    json: bool,
    /// Worker threads of the whole run (0: all cores; 1: one core)
    #[arg(long, global = true, value_name = "N", default_value_t = 0)]
    threads: usize,
}

/// Sizes the thread pools the library works in (rayon's, and faer's dense kernels) to
/// `threads` (0 keeps all cores).
fn set_threads(threads: usize) -> Result<(), String> {
    if threads == 0 {
        return Ok(());
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .map_err(|e| format!("--threads {threads}: {e}"))?;
    faer::set_global_parallelism(if threads == 1 {
        faer::Par::Seq
    } else {
        faer::Par::rayon(threads)
    });
    Ok(())
}

#[derive(Subcommand)]
enum Command {
    /// What an image file holds: format, type, geometry, value range, labels, selections.
    Info(info_cmd::InfoArgs),
    /// Digitize or load a volume, extract its digital surface and print cell counts.
    Surface(surface_cmd::SurfaceArgs),
    /// Write the dual (marching-cubes) mesh of a digital surface as PLY, OBJ or OFF.
    Export(surface_cmd::ExportArgs),
    /// Estimate surfel normals (trivial, exact, integral invariant) and measures μ.
    Normals(normals_cmd::NormalsArgs),
    /// Apply a Laplace–Beltrami operator to a function and compare with the exact Laplacian.
    Eval(eval_cmd::EvalArgs),
    /// The paper's convergence experiment (Fig. 3): CSV, markdown with rates, PNG/SVG plots.
    Convergence(convergence_cmd::ConvergenceArgs),
    /// Heat diffusion of a Dirac (Fig. 6): COMBI, heat operator, heat kernel; renders, isotropy.
    Diffusion(diffusion_cmd::DiffusionArgs),
    /// Eigenpairs of (−M·L)x = λMx (Figs. 4, 5): reconstructions, eigenfunction renders.
    Spectral(spectral_cmd::SpectralArgs),
    /// Geodesic distance by the heat method; error table against great circles on spheres.
    Geodesic(geodesic_cmd::GeodesicArgs),
    /// Render the dual mesh to PNG (offscreen), optionally coloured by a function.
    Render(render_cmd::RenderArgs),
    /// Measure the paper's Table 1 (SYM, LOC, LIN, POS, PSD, row sums) for every operator.
    Properties(operator_cmds::PropertiesArgs),
    /// Write an operator's matrix in Matrix Market format (and the dual mesh it indexes).
    Matrix(operator_cmds::MatrixArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let json = cli.json;
    if let Err(e) = set_threads(cli.threads) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::Info(a) => info_cmd::info(&a, json),
        Command::Surface(a) => surface_cmd::surface(&a, json),
        Command::Export(a) => surface_cmd::export(&a, json),
        Command::Normals(a) => normals_cmd::normals(&a, json),
        Command::Eval(a) => eval_cmd::eval(&a, json),
        Command::Convergence(a) => convergence_cmd::convergence(&a, json),
        Command::Render(a) => render_cmd::render(&a, json),
        Command::Spectral(a) => spectral_cmd::spectral(&a, json),
        Command::Geodesic(a) => geodesic_cmd::geodesic(&a, json),
        Command::Diffusion(a) => diffusion_cmd::diffusion(&a, json),
        Command::Properties(a) => operator_cmds::properties(&a, json),
        Command::Matrix(a) => operator_cmds::matrix(&a, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
