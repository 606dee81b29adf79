//! `digilap`: the command-line front end of the library.
//!
//! Every command accepts `--json` and then prints exactly one JSON object on stdout; otherwise it
//! prints human-readable text. Logs and the progress bar go to stderr; errors are a message on
//! stderr and exit code 1; Ctrl-C cancels the running command cleanly (exit code 130).
//!
//! The whole command runs in one [`digilap::Context`] of `--threads` threads, whose progress
//! callback draws the bar (when stderr is a terminal) and reports Ctrl-C as a cancellation.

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
mod shape_dna_cmd;
mod signatures_cmd;
mod spectral_cmd;
mod surface_cmd;

use clap::{Parser, Subcommand};
use digilap::{Context, Error};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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

/// The exit code of a command cancelled by Ctrl-C (128 + SIGINT, as shells report it).
const INTERRUPTED: u8 = 130;

/// A progress bar on stderr (drawn only when stderr is a terminal), in thousandths.
fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {percent:>3}% {msg}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// A flag raised by the first Ctrl-C (the second one exits at once).
fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let raised = flag.clone();
    let installed = ctrlc::set_handler(move || {
        if raised.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(INTERRUPTED));
        }
    });
    if let Err(e) = installed {
        eprintln!("warning: Ctrl-C will not cancel cleanly: {e}");
    }
    flag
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
    /// ShapeDNA spectra, area and volume of every structure of a label map (BrainPrint's layout).
    ShapeDna(shape_dna_cmd::ShapeDnaArgs),
    /// Heat and wave kernel signatures from the first k eigenpairs (CSV and PLY).
    Signatures(signatures_cmd::SignaturesArgs),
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
    let context = match Context::new(cli.threads) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: --threads {}: {e}", cli.threads);
            return ExitCode::FAILURE;
        }
    };
    if cli.threads == 1 {
        // faer's dense kernels outside digilap's own (the Krylov solver's small products).
        faer::set_global_parallelism(faer::Par::Seq);
    }
    let interrupted = interrupt_flag();
    let bar = progress_bar();
    let name = command_name(&cli.command);
    let result = context.run(
        name,
        &mut |fraction, stage| {
            bar.set_position((fraction * 1000.0) as u64);
            bar.set_message(stage.to_string());
            !interrupted.load(Ordering::SeqCst)
        },
        || run(cli.command, cli.json),
    );
    bar.finish_and_clear();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Error::Cancelled) => {
            eprintln!("interrupted: {name} cancelled");
            ExitCode::from(INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The command's name (as typed), the progress bar's first stage.
fn command_name(command: &Command) -> &'static str {
    match command {
        Command::Info(_) => "info",
        Command::Surface(_) => "surface",
        Command::Export(_) => "export",
        Command::Normals(_) => "normals",
        Command::Eval(_) => "eval",
        Command::Convergence(_) => "convergence",
        Command::Render(_) => "render",
        Command::Spectral(_) => "spectral",
        Command::ShapeDna(_) => "shape-dna",
        Command::Signatures(_) => "signatures",
        Command::Geodesic(_) => "geodesic",
        Command::Diffusion(_) => "diffusion",
        Command::Properties(_) => "properties",
        Command::Matrix(_) => "matrix",
    }
}

/// Runs one command (on the context's pool).
fn run(command: Command, json: bool) -> digilap::Result<()> {
    match command {
        Command::Info(a) => info_cmd::info(&a, json),
        Command::Surface(a) => surface_cmd::surface(&a, json),
        Command::Export(a) => surface_cmd::export(&a, json),
        Command::Normals(a) => normals_cmd::normals(&a, json),
        Command::Eval(a) => eval_cmd::eval(&a, json),
        Command::Convergence(a) => convergence_cmd::convergence(&a, json),
        Command::Render(a) => render_cmd::render(&a, json),
        Command::Spectral(a) => spectral_cmd::spectral(&a, json),
        Command::ShapeDna(a) => shape_dna_cmd::shape_dna_command(&a, json),
        Command::Signatures(a) => signatures_cmd::signatures(&a, json),
        Command::Geodesic(a) => geodesic_cmd::geodesic(&a, json),
        Command::Diffusion(a) => diffusion_cmd::diffusion(&a, json),
        Command::Properties(a) => operator_cmds::properties(&a, json),
        Command::Matrix(a) => operator_cmds::matrix(&a, json),
    }
}
