//! `digilap signatures`: heat and wave kernel signatures of a digital surface from its first k
//! eigenpairs, per degree of freedom of the operator (surfels, or pointels for `polygonal`),
//! written as a CSV table and as point data of a PLY and a VTK mesh of those degrees of
//! freedom; with `--on-input`, carried to the `--mesh` input's own vertices.

use crate::input::{create_dir, write_file, InputArgs};
use crate::operator_args::{dof_mesh, named, OperatorArgs};
use clap::Args;
use digilap::mesh_io::{write_mesh, MeshFormat, PlyEncoding, VertexAttributes};
use digilap::operators::OperatorKind;
use digilap::signatures::{
    default_heat_times, default_wave_energies, heat_kernel_signature, wave_kernel_signature,
};
use digilap::spectral::{first_eigenpairs, EigenOptions};
use digilap::transfer::Transfer;
use digilap::{DualMesh, Error, Named, Result};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct SignaturesArgs {
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
    /// The operator (default: the most accurate for spectra)
    #[arg(long, value_parser = named::<OperatorKind>(), default_value = "polygonal")]
    pub operator: OperatorKind,
    /// Eigenpairs the signatures sum over
    #[arg(long, default_value_t = 100)]
    pub k: usize,
    /// Heat kernel times: geometric from 4 ln10/λ_max to 4 ln10/λ_1 (0: no HKS)
    #[arg(long, default_value_t = 16)]
    pub hks: usize,
    /// Divide the HKS by the heat trace Σ e^(−λt) (the scaled HKS)
    #[arg(long)]
    pub scaled: bool,
    /// Wave kernel energies: linear in log λ, σ = 7·(log λ_max − log λ_1)/N (0: no WKS)
    #[arg(long, default_value_t = 16)]
    pub wks: usize,
    /// Output directory (signatures.csv, samples.csv, signatures.ply, signatures.vtk)
    #[arg(long, default_value = "results/signatures")]
    pub out: PathBuf,
    /// Also write the --mesh input itself with the signatures at its vertices (pointel values
    /// averaged to the surfels, then the Gaussian transfer of width h/√2), to FILE (.ply, .vtk,
    /// .obj or .off)
    #[arg(long, value_name = "FILE")]
    pub on_input: Option<PathBuf>,
}

pub fn signatures(args: &SignaturesArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    if args.hks == 0 && args.wks == 0 {
        return Err(Error::InvalidArgument(
            "nothing to compute: --hks 0 and --wks 0".into(),
        ));
    }
    let on_input_format = match &args.on_input {
        Some(_) if args.input.source.mesh.is_none() => {
            return Err(Error::InvalidArgument(
                "--on-input writes the --mesh input: give --mesh".into(),
            ))
        }
        Some(path) => Some(MeshFormat::from_path(path)?),
        None => None,
    };
    let prepared = args.input.prepare(&args.operator_args, &[args.operator])?;
    let surface = &prepared.surface;
    let mesh = DualMesh::from_surface(surface)?;
    // Normals and measures once: for the operator when it needs them, for the transfer to
    // the --mesh input when it is asked.
    let kind = args.operator;
    let estimates = if args.on_input.is_some() || kind.needs_measures() || kind.needs_normals() {
        Some(prepared.estimates()?)
    } else {
        None
    };
    let op = prepared.operator(kind, Some(&mesh), estimates.as_ref())?;
    if args.k < 2 || args.k > op.len() {
        return Err(Error::InvalidArgument(format!(
            "--k {} must be within 2..{} (the operator's degrees of freedom)",
            args.k,
            op.len()
        )));
    }
    eprintln!(
        "{}: {} eigenpairs of a size-{} operator",
        args.operator.name(),
        args.k,
        op.len()
    );
    let pairs = first_eigenpairs(op.as_ref(), args.k, &EigenOptions::default())?;
    let times = match args.hks {
        0 => Vec::new(),
        count => default_heat_times(&pairs, count)?,
    };
    let hks = heat_kernel_signature(&pairs, &times, args.scaled)?;
    let (energies, sigma) = match args.wks {
        0 => (Vec::new(), f64::NAN),
        count => default_wave_energies(&pairs, count)?,
    };
    let wks = if energies.is_empty() {
        Vec::new()
    } else {
        wave_kernel_signature(&pairs, &energies, sigma)?
    };

    let mut names: Vec<String> = (0..hks.len()).map(|i| format!("hks_{i:03}")).collect();
    names.extend((0..wks.len()).map(|i| format!("wks_{i:03}")));
    let columns: Vec<&Vec<f64>> = hks.iter().chain(&wks).collect();
    let (dof_positions, dof_triangles) = dof_mesh(op.as_ref(), surface, &mesh)?;
    let positions = dof_positions.unwrap_or_else(|| surface.positions());
    let triangles = dof_triangles.unwrap_or_else(|| mesh.triangles().to_vec());

    create_dir(&args.out)?;
    let mut csv = String::from("x,y,z");
    for n in &names {
        let _ = write!(csv, ",{n}");
    }
    csv.push('\n');
    for (v, p) in positions.iter().enumerate() {
        let _ = write!(csv, "{:?},{:?},{:?}", p[0], p[1], p[2]);
        for c in &columns {
            let _ = write!(csv, ",{:?}", c[v]);
        }
        csv.push('\n');
    }
    let csv_path = args.out.join("signatures.csv");
    write_file(&csv_path, csv.as_bytes())?;
    let mut samples = String::from("signature,index,parameter\n");
    for (i, t) in times.iter().enumerate() {
        let _ = writeln!(samples, "hks,{i},{t:?}");
    }
    for (i, e) in energies.iter().enumerate() {
        let _ = writeln!(samples, "wks,{i},{e:?}");
    }
    let samples_path = args.out.join("samples.csv");
    write_file(&samples_path, samples.as_bytes())?;
    let ply_path = args.out.join("signatures.ply");
    let attributes = VertexAttributes {
        scalars: names
            .iter()
            .zip(&columns)
            .map(|(n, c)| (n.as_str(), c.as_slice()))
            .collect(),
        comment: Some("digilap kernel signatures: vertices are the operator's degrees of freedom"),
        ..VertexAttributes::default()
    };
    write_mesh(
        &ply_path,
        MeshFormat::Ply(PlyEncoding::Binary),
        &positions,
        &triangles,
        &attributes,
    )?;
    let vtk_path = args.out.join("signatures.vtk");
    write_mesh(
        &vtk_path,
        MeshFormat::Vtk,
        &positions,
        &triangles,
        &attributes,
    )?;
    let mut files: Vec<String> = [&csv_path, &samples_path, &ply_path, &vtk_path]
        .map(|p| p.display().to_string())
        .to_vec();
    if let (Some(path), Some(format), Some(input_mesh), Some(estimates)) = (
        &args.on_input,
        on_input_format,
        prepared.mesh.as_ref(),
        &estimates,
    ) {
        let measures = &estimates.measures;
        let transfer = Transfer::new(surface, Some(measures), input_mesh.positions(), None)?;
        let moved: Vec<Vec<f64>> = columns
            .iter()
            .map(|c| {
                let at_surfels = match op.points() {
                    Some(_) => mesh.pointel_values_at_surfels(surface, c)?,
                    None => c.to_vec(),
                };
                transfer.apply(&at_surfels)
            })
            .collect::<Result<_>>()?;
        let attributes = VertexAttributes {
            scalars: names
                .iter()
                .zip(&moved)
                .map(|(n, c)| (n.as_str(), c.as_slice()))
                .collect(),
            comment: Some("digilap kernel signatures on the input mesh"),
            ..VertexAttributes::default()
        };
        write_mesh(
            path,
            format,
            input_mesh.positions(),
            input_mesh.triangles(),
            &attributes,
        )?;
        files.push(path.display().to_string());
    }
    let seconds = start.elapsed().as_secs_f64();
    if json {
        println!(
            "{}",
            json!({
                "operator": args.operator.name(),
                "k": args.k,
                "degrees_of_freedom": op.len(),
                "eigenvalues": pairs.values(),
                "hks_times": times,
                "scaled": args.scaled,
                "wks_energies": energies,
                "wks_sigma": if energies.is_empty() { None } else { Some(sigma) },
                "files": files,
                "seconds": seconds,
            })
        );
    } else {
        println!(
            "{} HKS times, {} WKS energies on {} degrees of freedom ({} pairs) in {seconds:.2} s; wrote {}",
            times.len(),
            energies.len(),
            op.len(),
            args.k,
            files.join(", ")
        );
    }
    Ok(())
}
