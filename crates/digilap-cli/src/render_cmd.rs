//! `digilap render`: the dual mesh to PNG, optionally coloured by a function of position.

use crate::input::{write_file, InputArgs};
use crate::operator_args::ViewArgs;
use crate::render::{render_mesh, Colormap, View};
use clap::Args;
use digilap::expr::Expr;
use digilap::{DualMesh, Result};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Colour the surface by this function of x, y, z (evaluated at the surfel centroids)
    #[arg(long, value_name = "EXPR")]
    pub scalar: Option<String>,
    /// Colormap of the scalar (grey without --scalar)
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: Colormap,
    /// Number of iso-lines of the scalar
    #[arg(long, default_value_t = 0)]
    pub iso_lines: usize,
    /// Render view (default: azimuth 30, elevation 20, 512 px)
    #[command(flatten)]
    pub view: ViewArgs,
    /// Output PNG
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
}

pub fn render(args: &RenderArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let prepared = args
        .input
        .recipe(crate::input::InputDefaults::REQUIRED, args.input.h)?
        .prepare(&[])?;
    let mesh = DualMesh::from_surface(&prepared.surface)?;
    let values: Option<Vec<f64>> = match &args.scalar {
        Some(text) => {
            let f = Expr::parse(text)?;
            Some(mesh.positions().iter().map(|&p| f.value(p)).collect())
        }
        None => None,
    };
    let colormap = match values {
        None => Colormap::Grey,
        Some(_) => args.colormap,
    };
    let view = args.view.view(View {
        width: 512,
        height: 512,
        azimuth_deg: 30.0,
        elevation_deg: 20.0,
        iso_lines: args.iso_lines,
    })?;
    let png = render_mesh(
        mesh.positions(),
        mesh.triangles(),
        values.as_deref(),
        colormap,
        None,
        &view,
    )?;
    write_file(&args.out, png)?;
    let seconds = start.elapsed().as_secs_f64();
    if json {
        println!(
            "{}",
            json!({"out": args.out.display().to_string(), "vertices": mesh.vertex_count(),
                   "faces": mesh.triangles().len(), "seconds": seconds})
        );
    } else {
        println!(
            "wrote {} ({} triangles) in {seconds:.3} s",
            args.out.display(),
            mesh.triangles().len()
        );
    }
    Ok(())
}
