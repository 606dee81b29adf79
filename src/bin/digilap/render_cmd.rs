//! `digilap render`: the dual mesh to PNG, optionally coloured by a function of position.

use crate::input::InputArgs;
use clap::Args;
use digilap::expr::Expr;
use digilap::render::{render_mesh, Colormap, View};
use digilap::{DigitalSurface, DualMesh, Error, Result};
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
    /// Colormap: viridis, blue-white-red (centred on 0) or grey
    #[arg(long, default_value = "viridis", value_parser = ["viridis", "blue-white-red", "grey"])]
    pub colormap: String,
    /// Number of iso-lines of the scalar
    #[arg(long, default_value_t = 0)]
    pub iso_lines: usize,
    /// Rotation about the vertical axis, degrees
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub azimuth: f64,
    /// Elevation, degrees
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub elevation: f64,
    /// Image size in pixels (square)
    #[arg(long, default_value_t = 512)]
    pub size: usize,
    /// Output PNG
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Print one JSON object on stdout
    #[arg(long)]
    pub json: bool,
}

pub fn render(args: &RenderArgs) -> Result<()> {
    let start = Instant::now();
    let input = args.input.load()?;
    let surface = DigitalSurface::extract(input.volume, input.adjacency)?;
    let mesh = DualMesh::from_surface(&surface)?;
    let values: Option<Vec<f64>> = match &args.scalar {
        Some(text) => {
            let f = Expr::parse(text)?;
            Some(mesh.positions().iter().map(|&p| f.value(p)).collect())
        }
        None => None,
    };
    if !args.azimuth.is_finite() || !args.elevation.is_finite() {
        return Err(Error::InvalidArgument(
            "camera angles must be finite".into(),
        ));
    }
    let colormap = match (args.colormap.as_str(), &values) {
        (_, None) | ("grey", _) => Colormap::Grey,
        ("blue-white-red", _) => Colormap::BlueWhiteRed,
        _ => Colormap::Viridis,
    };
    let view = View {
        width: args.size,
        height: args.size,
        azimuth_deg: args.azimuth,
        elevation_deg: args.elevation,
        iso_lines: args.iso_lines,
    };
    let png = render_mesh(
        mesh.positions(),
        mesh.triangles(),
        values.as_deref(),
        colormap,
        None,
        &view,
    )?;
    std::fs::write(&args.out, png).map_err(|e| Error::io(args.out.display(), e))?;
    let seconds = start.elapsed().as_secs_f64();
    if args.json {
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
