//! `digilap surface` and `digilap export`.

use crate::input::InputArgs;
use clap::Args;
use digilap::mesh_io::{write_mesh, MeshFormat, PlyEncoding, VertexAttributes};
use digilap::{DigitalSurface, DualMesh, Result};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct SurfaceArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Print one JSON object on stdout
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Output mesh: .ply (binary unless --ascii), .obj or .off
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Write PLY as ASCII
    #[arg(long)]
    pub ascii: bool,
    /// Print one JSON object on stdout
    #[arg(long)]
    pub json: bool,
}

pub fn surface(args: &SurfaceArgs) -> Result<()> {
    let start = Instant::now();
    let input = args.input.load()?;
    let inside = input.volume.inside_count();
    let dims = input.volume.dims();
    let h = input.volume.h();
    let surface = DigitalSurface::extract(input.volume, input.adjacency)?;
    let counts = surface.cell_counts();
    let (components, _) = surface.components();
    let mesh = DualMesh::from_surface(&surface)?;
    let seconds = start.elapsed().as_secs_f64();
    let euler = counts.euler_characteristic();
    if args.json {
        let out = json!({
            "surfels": counts.surfels,
            "linels": counts.linels,
            "pointels": counts.pointels,
            "components": components,
            "euler": euler,
            "dual_vertices": mesh.vertex_count(),
            "dual_faces": mesh.triangles().len(),
            "dual_polygons": mesh.polygon_count(),
            "inside_voxels": inside,
            "dims": dims,
            "h": h,
            "adjacency": args.input.adjacency,
            "shape": input.shape.as_ref().map(|s| s.describe()),
            "seconds": seconds,
        });
        println!("{out}");
    } else {
        if let Some(s) = &input.shape {
            println!("shape           {}", s.describe());
        }
        println!(
            "grid            {} × {} × {} voxels, h = {h}",
            dims[0], dims[1], dims[2]
        );
        println!("inside voxels   {inside}");
        println!("surfels         {}", counts.surfels);
        println!("linels          {}", counts.linels);
        println!("pointels        {}", counts.pointels);
        println!(
            "components      {components} ({} adjacency)",
            args.input.adjacency
        );
        println!("euler           {euler}");
        println!(
            "dual mesh       {} vertices, {} triangles ({} pointel rings)",
            mesh.vertex_count(),
            mesh.triangles().len(),
            mesh.polygon_count()
        );
        println!("time            {seconds:.3} s");
    }
    Ok(())
}

pub fn export(args: &ExportArgs) -> Result<()> {
    let start = Instant::now();
    let mut format = MeshFormat::from_path(&args.out)?;
    if args.ascii {
        if let MeshFormat::Ply(_) = format {
            format = MeshFormat::Ply(PlyEncoding::Ascii);
        }
    }
    let input = args.input.load()?;
    let surface = DigitalSurface::extract(input.volume, input.adjacency)?;
    let mesh = DualMesh::from_surface(&surface)?;
    let normals = surface.trivial_normals();
    let (_, labels) = surface.components();
    let component: Vec<f64> = labels.iter().map(|&l| f64::from(l)).collect();
    let attrs = VertexAttributes {
        normals: Some(&normals),
        colors: None,
        scalars: vec![("component", &component)],
    };
    write_mesh(
        &args.out,
        format,
        mesh.positions(),
        mesh.triangles(),
        &attrs,
    )?;
    let seconds = start.elapsed().as_secs_f64();
    if args.json {
        let out = json!({
            "path": args.out.display().to_string(),
            "vertices": mesh.vertex_count(),
            "faces": mesh.triangles().len(),
            "seconds": seconds,
        });
        println!("{out}");
    } else {
        println!(
            "wrote {} ({} vertices, {} triangles) in {seconds:.3} s",
            args.out.display(),
            mesh.vertex_count(),
            mesh.triangles().len()
        );
    }
    Ok(())
}
