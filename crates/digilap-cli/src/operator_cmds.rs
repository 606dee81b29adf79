//! `digilap properties` (the paper's Table 1, measured) and `digilap matrix` (Matrix Market).

use crate::input::{InputArgs, InputDefaults};
use crate::operator_args::{describe_scales, named, scales_json, OperatorArgs};
use clap::Args;
use digilap::mesh_io::{write_mesh, MeshFormat, VertexAttributes};
use digilap::operators::{write_mass_matrix_market, OperatorKind};
use digilap::pipeline::{Input, NormalSource, Prepared};
use digilap::shape::{Aabb, ExpressionShape, ImplicitShape};
use digilap::{DigitalSurface, DualMesh, Error, Grid, Named, Recipe, Result};
use digilap_lab::properties::{linear_precision, measure, neighbourhoods, Properties};
use serde_json::json;
use std::collections::HashSet;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct PropertiesArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Operator flags (measures default to exact for shapes, ii for volumes)
    #[command(flatten)]
    pub operator_args: OperatorArgs,
}

#[derive(Args, Debug)]
pub struct MatrixArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Operator
    #[arg(long, value_parser = named::<OperatorKind>())]
    pub operator: OperatorKind,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
    /// Kernel entries with exp(−d²/4t) below this are dropped (the diagonal keeps rows at 0)
    #[arg(long, default_value_t = 0.0)]
    pub drop_tolerance: f64,
    /// Output Matrix Market file
    #[arg(long, value_name = "FILE.mtx")]
    pub out: PathBuf,
    /// Also write the dual mesh whose vertex order the matrix uses (--mesh is an input)
    #[arg(long, value_name = "FILE.ply")]
    pub dual_mesh: Option<PathBuf>,
    /// Also write the mass matrix M = diag(weights) of (−M·L)x = λMx (Matrix Market, exact)
    #[arg(long, value_name = "FILE.mtx")]
    pub mass: Option<PathBuf>,
}

/// The half-space `x + 2y + 3z ≤ 0.05` in the box [−2, 2]³, digitized at h = 0.2 with the
/// operator flags `operator` and exact normals: its tilted face is a digital plane. Returns the
/// prepared surface and the shape.
fn digital_plane(operator: &OperatorArgs) -> Result<(Prepared, ExpressionShape)> {
    let shape = ExpressionShape::parse("(x + 2*y + 3*z - 0.05) / sqrt(14)")?.with_bounds(Aabb {
        min: [-2.0; 3],
        max: [2.0; 3],
    })?;
    let mut recipe = operator.apply_to(Recipe::new(Input::Shape {
        shape: Box::new(shape.clone()),
        grid: Grid::with_spacing([0.2; 3])?,
    }));
    recipe.normals = NormalSource::Exact;
    Ok((recipe.prepare(&[])?, shape))
}

/// The points of the plane's tilted face far from the box (|coordinates| < 0.6).
fn plane_interior(points: &[[f64; 3]], shape: &dyn ImplicitShape) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            let c = points[i];
            c.iter().all(|v| v.abs() < 0.6) && shape.value(c).abs() < 0.2
        })
        .collect()
}

/// Neighbourhoods of the pointels: the pointels sharing a surfel.
fn pointel_neighbourhoods(surface: &DigitalSurface, mesh: &DualMesh) -> Result<Vec<HashSet<u32>>> {
    let mut nb: Vec<HashSet<u32>> = vec![HashSet::new(); mesh.polygon_count()];
    for c in mesh.surfel_corner_polygons(surface)? {
        for &a in &c {
            nb[a as usize].extend(c.iter().copied().filter(|&b| b != a));
        }
    }
    Ok(nb)
}

pub fn properties(args: &PropertiesArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let oa = &args.operator_args;
    let mut input_args_h = args.input.h;
    if args.input.source.shape.is_some() && input_args_h.is_none() {
        input_args_h = Some(0.2.into());
    }
    let mut recipe = oa.apply_to(args.input.recipe(InputDefaults::REQUIRED, input_args_h)?);
    let is_shape = matches!(recipe.input, Input::Shape { .. });
    recipe.normals = oa.measure.unwrap_or(if is_shape {
        NormalSource::Exact
    } else {
        NormalSource::Ii
    });
    let prepared = recipe.prepare(&[])?;
    let surface = &prepared.surface;
    let shape = prepared.shape.as_deref();
    let mesh = DualMesh::from_surface(surface)?;
    // Normals and measures for every kind that needs either.
    let estimates = prepared.estimates()?;
    let neighbours = neighbourhoods(surface, &mesh);

    // Linear precision on a digital plane.
    let (plane, plane_shape) = digital_plane(oa)?;
    let plane_mesh = DualMesh::from_surface(&plane.surface)?;
    let plane_estimates = plane.estimates()?;
    let plane_positions = plane.surface.positions();

    let mut rows: Vec<Properties> = Vec::new();
    for kind in OperatorKind::ALL {
        if kind.needs_shape() && shape.is_none() {
            continue;
        }
        let op = prepared.operator(kind, Some(&mesh), Some(&estimates))?;
        let own_neighbours;
        let neighbours = if op.points().is_some() {
            own_neighbours = pointel_neighbourhoods(surface, &mesh)?;
            &own_neighbours
        } else {
            &neighbours
        };
        let mut p = measure(op.as_ref(), neighbours)?;
        let plane_op = plane.operator(kind, Some(&plane_mesh), Some(&plane_estimates))?;
        let points = plane_op.points().unwrap_or(&plane_positions);
        let xi: Vec<[f64; 3]> = points.iter().map(|&p| plane_shape.project(p)).collect();
        // Tangent directions of the plane x + 2y + 3z = c.
        let linear: Vec<f64> = xi.iter().map(|p| 2.0 * p[0] - p[1] + 0.5).collect();
        let quadratic: Vec<f64> = xi.iter().map(|p| (2.0 * p[0] - p[1]).powi(2)).collect();
        p.linear_precision = Some(linear_precision(
            plane_op.as_ref(),
            &linear,
            &quadratic,
            &plane_interior(points, &plane_shape),
        )?);
        rows.push(p);
    }
    let seconds = start.elapsed().as_secs_f64();
    let yes = |b: bool| if b { "yes" } else { "no" };
    if json {
        let ops: Vec<_> = rows
            .iter()
            .map(|p| {
                json!({
                    "operator": p.name,
                    "sym": p.asymmetry <= 1e-12, "asymmetry": p.asymmetry,
                    "weighted_asymmetry": p.weighted_asymmetry,
                    "loc": p.local, "nonzeros_per_row": p.nonzeros_per_row,
                    "lin": p.linear_precision.map(|v| v <= 1e-9), "lin_ratio": p.linear_precision,
                    "pos": p.min_offdiagonal >= 0.0, "min_offdiagonal": p.min_offdiagonal,
                    "psd": p.lambda_min >= -1e-10, "lambda_min": p.lambda_min,
                    "psd_weighted": p.lambda_min_weighted >= -1e-10,
                    "lambda_min_weighted": p.lambda_min_weighted,
                    "row_sum": p.row_sum,
                })
            })
            .collect();
        println!(
            "{}",
            json!({ "n": surface.len(), "operators": ops, "seconds": seconds,
                    "scales": scales_json(&prepared.scales) })
        );
    } else {
        println!(
            "{} surfels; LIN on a digital plane x + 2y + 3z = 0.05 at h = 0.2",
            surface.len()
        );
        println!("{}", describe_scales(&prepared.scales));
        println!(
            "| operator | SYM (asym.) | LOC (nnz/row) | LIN (max|Lu|/max|Lq|) | POS (min off-diag) | PSD (λmin of −(L+Lᵀ)/2) | PSD w (λmin of −WL) | max |L·1| |"
        );
        println!("|---|---|---|---|---|---|---|---|");
        for p in &rows {
            let lin = p.linear_precision.unwrap_or(f64::NAN);
            println!(
                "| {} | {} ({:.1e}) | {} ({:.1}) | {} ({:.1e}) | {} ({:.1e}) | {} ({:.1e}) | {} ({:.1e}) | {:.1e} |",
                p.name,
                yes(p.asymmetry <= 1e-12),
                p.asymmetry,
                yes(p.local),
                p.nonzeros_per_row,
                yes(lin <= 1e-9),
                lin,
                yes(p.min_offdiagonal >= 0.0),
                p.min_offdiagonal,
                yes(p.lambda_min >= -1e-10),
                p.lambda_min,
                yes(p.lambda_min_weighted >= -1e-10),
                p.lambda_min_weighted,
                p.row_sum
            );
        }
    }
    Ok(())
}

pub fn matrix(args: &MatrixArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let kind = args.operator;
    let prepared = args.input.prepare(&args.operator_args, &[kind])?;
    let surface = &prepared.surface;
    let mesh = DualMesh::from_surface(surface)?;
    let op = prepared.operator(kind, Some(&mesh), None)?;
    let csr = op.to_csr(args.drop_tolerance)?;
    let file = std::fs::File::create(&args.out).map_err(|e| Error::io(args.out.display(), e))?;
    let mut w = std::io::BufWriter::new(file);
    csr.write_matrix_market(&mut w)?;
    std::io::Write::flush(&mut w).map_err(|e| Error::io(args.out.display(), e))?;
    if let Some(path) = &args.mass {
        let file = std::fs::File::create(path).map_err(|e| Error::io(path.display(), e))?;
        let mut w = std::io::BufWriter::new(file);
        write_mass_matrix_market(op.weights(), &mut w)?;
        std::io::Write::flush(&mut w).map_err(|e| Error::io(path.display(), e))?;
    }
    if let Some(path) = &args.dual_mesh {
        // The mesh whose vertex order the matrix uses: the dual mesh, or the pointels' quads.
        let (dof_positions, dof_triangles) =
            crate::operator_args::dof_mesh(op.as_ref(), surface, &mesh)?;
        let normals = surface.trivial_normals();
        let attrs = VertexAttributes {
            normals: dof_positions.is_none().then_some(normals.as_slice()),
            colors: None,
            scalars: vec![("weight", op.weights())],
            comment: None,
        };
        write_mesh(
            path,
            MeshFormat::from_path(path)?,
            dof_positions.as_deref().unwrap_or(mesh.positions()),
            dof_triangles.as_deref().unwrap_or(mesh.triangles()),
            &attrs,
        )?;
    }
    let seconds = start.elapsed().as_secs_f64();
    if json {
        println!(
            "{}",
            json!({"n": csr.n, "nnz": csr.nnz(), "operator": kind.name(), "out": args.out.display().to_string(),
                   "scales": scales_json(&prepared.scales),
                   "dual_mesh": args.dual_mesh.as_ref().map(|p| p.display().to_string()),
                   "mass": args.mass.as_ref().map(|p| p.display().to_string()), "seconds": seconds})
        );
    } else {
        println!(
            "wrote {} ({} × {}, {} entries) in {seconds:.3} s",
            args.out.display(),
            csr.n,
            csr.n,
            csr.nnz()
        );
        println!("{}", describe_scales(&prepared.scales));
    }
    Ok(())
}
