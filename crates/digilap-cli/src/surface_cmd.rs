//! `digilap surface` and `digilap export`.

use crate::input::{InputArgs, InputDefaults};
use crate::operator_args::{describe_scales, named, scales_json, OperatorArgs};
use crate::render::{color_range, vertex_colors, Colormap};
use clap::{Args, ValueEnum};
use digilap::diffusion::implicit_step;
use digilap::expr::Expr;
use digilap::geodesic::{heat_method, GeodesicOptions};
use digilap::mesh_io::{write_mesh, MeshFormat, PlyEncoding, VertexAttributes};
use digilap::operators::{apply_to_vec, KernelOperator, OperatorKind};
use digilap::pipeline::{NormalSource, Prepared};
use digilap::transfer::Transfer;
use digilap::{DigitalSurface, DualMesh, Error, Named, Result, SurfelMeasures};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct SurfaceArgs {
    #[command(flatten)]
    pub input: InputArgs,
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
    /// Per-vertex normals written to the file
    #[arg(long, value_parser = named::<NormalSource>(), default_value = "trivial")]
    pub normals: NormalSource,
    /// A per-vertex scalar (repeatable), written as a float property of its name: mu,
    /// component, f:EXPR (a function of x, y, z), laplacian:EXPR (L·f, --operator),
    /// geodesic (heat-method distance from --source), heat (one implicit step (I − τL)g = δ
    /// from --source, --operator)
    #[arg(long = "scalar", value_name = "SPEC")]
    pub scalars: Vec<String>,
    /// The scalar that becomes MeshLab's per-vertex quality and the colours (default: the
    /// first --scalar)
    #[arg(long, value_name = "NAME")]
    pub quality: Option<String>,
    /// Colormap of the per-vertex colours (none: no colours)
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: ExportColormap,
    /// Value range of the colormap (default: min..max; symmetric about 0 for blue-white-red)
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "LO,HI"
    )]
    pub range: Option<Vec<f64>>,
    /// Operator of laplacian: and heat: combi, cotan, mesh, mesh-projected, heat,
    /// heat-extrapolated
    #[arg(long, value_parser = named::<OperatorKind>(), default_value = "heat")]
    pub operator: OperatorKind,
    /// Source point of geodesic and heat (default: the surfel of largest z)
    #[command(flatten)]
    pub source_point: crate::input::SourcePoint,
    /// Time τ of heat and of the geodesic's heat step (default: the kernel time t)
    #[arg(long)]
    pub tau: Option<f64>,
    /// Also write the --mesh input itself, its vertices carrying the scalars, normals and
    /// quality transferred from the surfels (Gaussian transfer of width h/√2), to FILE (.ply,
    /// .obj or .off)
    #[arg(long, value_name = "FILE")]
    pub on_input: Option<PathBuf>,
    #[command(flatten)]
    pub operator_args: OperatorArgs,
}

/// Colormaps of `digilap export`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportColormap {
    /// dark blue → green → yellow
    Viridis,
    /// blue → white → red, centred on 0 (signed values: Laplacians, eigenfunctions)
    BlueWhiteRed,
    /// no colour property
    None,
}

pub fn surface(args: &SurfaceArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let prepared = args
        .input
        .recipe(InputDefaults::REQUIRED, args.input.h)?
        .prepare(&[])?;
    let surface = &prepared.surface;
    let volume = surface.voxels();
    let inside = volume.inside_count();
    let dims = volume.dims();
    let h = volume.h();
    let grid = *volume.grid();
    let storage = json!({
        "kind": if volume.dense().is_some() { "dense" } else { "sparse" },
        "bytes": volume.heap_bytes(),
    });
    let counts = surface.cell_counts();
    let (components, _) = surface.components();
    let mesh = DualMesh::from_surface(surface)?;
    let seconds = start.elapsed().as_secs_f64();
    let euler = counts.euler_characteristic();
    if json {
        let out = json!({
            "surfels": counts.surfels,
            "linels": counts.linels,
            "pointels": counts.pointels,
            "components": components,
            "euler": euler,
            "length_scale": prepared.scales.length_scale,
            "dual_vertices": mesh.vertex_count(),
            "dual_faces": mesh.triangles().len(),
            "dual_polygons": mesh.polygon_count(),
            "inside_voxels": inside,
            "dims": dims,
            "storage": storage,
            "h": h,
            "spacing": grid.spacing,
            "origin": grid.origin,
            "direction": grid.direction.concat(),
            "area": mesh.area(),
            "adjacency": args.input.adjacency.name(),
            "shape": prepared.shape.as_ref().map(|s| s.describe()),
            "selection": args.input.selection.selection()?.map(|s| s.describe()),
            "nan_voxels": prepared.selection.map(|r| r.nan),
            "seconds": seconds,
        });
        println!("{out}");
    } else {
        if let Some(s) = &prepared.shape {
            println!("shape           {}", s.describe());
        }
        if grid.is_isotropic() {
            println!(
                "grid            {} × {} × {} voxels, h = {h}",
                dims[0], dims[1], dims[2]
            );
        } else {
            println!(
                "grid            {} × {} × {} voxels, spacing {:?}",
                dims[0], dims[1], dims[2], grid.spacing
            );
        }
        if !grid.is_canonical() {
            println!(
                "placement       origin {:?}, direction {:?}",
                grid.origin, grid.direction
            );
        }
        println!("inside voxels   {inside}");
        println!(
            "storage         {} ({} bytes)",
            storage["kind"].as_str().unwrap_or(""),
            storage["bytes"]
        );
        println!("surfels         {}", counts.surfels);
        println!("length scale ℓ  {:.6}", prepared.scales.length_scale);
        println!("linels          {}", counts.linels);
        println!("pointels        {}", counts.pointels);
        println!(
            "components      {components} ({} adjacency)",
            args.input.adjacency.name()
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

/// One per-vertex scalar of `digilap export`, by spec.
enum ScalarSpec {
    Mu,
    Component,
    Function(Expr),
    Laplacian(Expr),
    Geodesic,
    Heat,
}

impl ScalarSpec {
    fn parse(spec: &str) -> Result<ScalarSpec> {
        let (head, rest) = match spec.split_once(':') {
            Some((h, r)) => (h, Some(r)),
            None => (spec, None),
        };
        let expr = |what: &str| -> Result<Expr> {
            Expr::parse(rest.ok_or_else(|| {
                Error::InvalidArgument(format!("--scalar {what}:EXPR needs a function"))
            })?)
        };
        Ok(match (head, rest) {
            ("mu", None) => ScalarSpec::Mu,
            ("component", None) => ScalarSpec::Component,
            ("f", _) => ScalarSpec::Function(expr("f")?),
            ("laplacian", _) => ScalarSpec::Laplacian(expr("laplacian")?),
            ("geodesic", None) => ScalarSpec::Geodesic,
            ("heat", None) => ScalarSpec::Heat,
            _ => {
                return Err(Error::InvalidArgument(format!(
                    "unknown --scalar '{spec}' (mu, component, f:EXPR, laplacian:EXPR, \
                     geodesic, heat)"
                )))
            }
        })
    }

    /// The PLY property name.
    fn name(&self) -> &'static str {
        match self {
            ScalarSpec::Mu => "mu",
            ScalarSpec::Component => "component",
            ScalarSpec::Function(_) => "f",
            ScalarSpec::Laplacian(_) => "laplacian",
            ScalarSpec::Geodesic => "geodesic",
            ScalarSpec::Heat => "heat",
        }
    }
}

/// What the scalars are computed from.
struct ScalarContext<'a> {
    args: &'a ExportArgs,
    /// The surface, the shape (exact normals, mesh-projected) and grey image the estimators
    /// may read, and the scales.
    prepared: &'a Prepared,
    surface: &'a DigitalSurface,
    mesh: &'a DualMesh,
    normals: &'a [[f64; 3]],
    /// The measures μ, estimated once for every scalar that reads them.
    measures: std::cell::OnceCell<SurfelMeasures>,
}

impl ScalarContext<'_> {
    fn measures(&self) -> Result<&SurfelMeasures> {
        if let Some(mu) = self.measures.get() {
            return Ok(mu);
        }
        let mu = SurfelMeasures::new(self.surface, &self.prepared.normals()?)?;
        Ok(self.measures.get_or_init(|| mu))
    }

    fn source(&self) -> Result<usize> {
        self.args.source_point.surfel(&self.surface.positions())
    }

    fn operator(&self, mu: &SurfelMeasures) -> Result<Box<dyn digilap::LaplaceOperator>> {
        let kind = self.args.operator;
        if kind.acts_on_pointels() {
            return Err(digilap::Error::InvalidArgument(format!(
                "operator '{}' acts on pointels, and these scalars are per surfel (use eval, \
                 matrix or spectral)",
                kind.name()
            )));
        }
        let mut inputs = self.prepared.inputs(Some(self.mesh), None);
        inputs.measures = Some(mu);
        digilap::operators::build_operator(kind, &inputs, &self.prepared.operator_options())
    }

    fn values(&self, spec: &ScalarSpec) -> Result<Vec<f64>> {
        let surface = self.surface;
        Ok(match spec {
            ScalarSpec::Mu => self.measures()?.values().to_vec(),
            ScalarSpec::Component => {
                let (_, labels) = surface.components();
                labels.iter().map(|&l| f64::from(l)).collect()
            }
            ScalarSpec::Function(f) => (0..surface.len())
                .map(|i| f.value(surface.position(i)))
                .collect(),
            ScalarSpec::Laplacian(f) => {
                let u: Vec<f64> = (0..surface.len())
                    .map(|i| f.value(surface.position(i)))
                    .collect();
                apply_to_vec(self.operator(self.measures()?)?.as_ref(), &u)?
            }
            ScalarSpec::Geodesic => {
                let mu = self.measures()?;
                let t = self.prepared.scales.t;
                let evaluation = self.prepared.operator_options().evaluation;
                let op = KernelOperator::heat(surface, mu, t, evaluation)?;
                let options = GeodesicOptions {
                    tau: self.args.tau,
                    ..GeodesicOptions::default()
                };
                heat_method(&op, self.normals, &[self.source()?], &options)?.distance
            }
            ScalarSpec::Heat => {
                let mu = self.measures()?;
                let op = self.operator(mu)?;
                let tau = self.args.tau.unwrap_or(self.prepared.scales.t);
                let source = self.source()?;
                let mut g0 = vec![0.0; surface.len()];
                g0[source] = 1.0 / op.weights()[source];
                implicit_step(op.as_ref(), &g0, tau, 1e-10, 10_000)?.0
            }
        })
    }
}

pub fn export(args: &ExportArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let mut format = MeshFormat::from_path(&args.out)?;
    if args.ascii {
        if let MeshFormat::Ply(_) = format {
            format = MeshFormat::Ply(PlyEncoding::Ascii);
        }
    }
    let specs: Vec<ScalarSpec> = args
        .scalars
        .iter()
        .map(|s| ScalarSpec::parse(s))
        .collect::<Result<_>>()?;
    for (i, s) in specs.iter().enumerate() {
        if specs[..i].iter().any(|o| o.name() == s.name()) {
            return Err(Error::InvalidArgument(format!(
                "--scalar {} given twice",
                s.name()
            )));
        }
    }
    let quality_name = match (&args.quality, specs.first()) {
        (Some(q), _) if specs.iter().any(|s| s.name() == q) => Some(q.as_str()),
        (Some(q), _) => {
            return Err(Error::InvalidArgument(format!(
                "--quality {q} is not one of the --scalar names"
            )))
        }
        (None, first) => first.map(|s| s.name()),
    };
    let range = match args.range.as_deref() {
        None => None,
        Some(&[lo, hi]) if lo.is_finite() && hi.is_finite() && lo < hi => Some((lo, hi)),
        Some(_) => {
            return Err(Error::InvalidArgument(
                "--range takes LO,HI, finite with LO < HI".into(),
            ))
        }
    };
    let on_input_format = match &args.on_input {
        Some(path) => {
            if args.input.source.mesh.is_none() {
                return Err(Error::InvalidArgument(
                    "--on-input writes the --mesh input: give --mesh".into(),
                ));
            }
            let mut f = MeshFormat::from_path(path)?;
            if let (true, MeshFormat::Ply(_)) = (args.ascii, f) {
                f = MeshFormat::Ply(PlyEncoding::Ascii);
            }
            Some(f)
        }
        None => None,
    };
    let prepared = args.input.prepare(&args.operator_args, &[])?;
    let input_mesh = prepared.mesh.as_ref();
    let surface = &prepared.surface;
    let mesh = DualMesh::from_surface(surface)?;
    let normal_field = prepared.normals_from(args.normals)?;
    let normals = normal_field.as_slice();
    let context = ScalarContext {
        args,
        prepared: &prepared,
        surface,
        mesh: &mesh,
        normals,
        measures: std::cell::OnceCell::new(),
    };
    let mut scalars: Vec<(&str, Vec<f64>)> = Vec::new();
    if specs.is_empty() {
        // The default file: trivial data MeshLab can select by (connected component).
        scalars.push(("component", context.values(&ScalarSpec::Component)?));
    }
    for spec in &specs {
        scalars.push((spec.name(), context.values(spec)?));
    }
    let quality = quality_name.and_then(|q| scalars.iter().find(|(n, _)| *n == q).cloned());
    let colormap = match args.colormap {
        ExportColormap::Viridis => Some(Colormap::Viridis),
        ExportColormap::BlueWhiteRed => Some(Colormap::BlueWhiteRed),
        ExportColormap::None => None,
    };
    let colors = match (&quality, colormap) {
        (Some((_, q)), Some(c)) => Some(vertex_colors(q, c, range)),
        _ => None,
    };
    let mut named: Vec<(&str, &[f64])> = scalars.iter().map(|(n, v)| (*n, v.as_slice())).collect();
    if let Some((_, q)) = &quality {
        named.push(("quality", q.as_slice()));
    }
    let attrs = VertexAttributes {
        normals: Some(normals),
        colors: colors.as_deref(),
        scalars: named,
        comment: None,
    };
    write_mesh(
        &args.out,
        format,
        mesh.positions(),
        mesh.triangles(),
        &attrs,
    )?;
    let on_input = match (&args.on_input, on_input_format, &input_mesh) {
        (Some(path), Some(format), Some(input_mesh)) => {
            let mu = context.measures()?;
            let transfer = Transfer::new(surface, Some(mu), input_mesh.positions(), None)?;
            let moved: Vec<(&str, Vec<f64>)> = scalars
                .iter()
                .map(|(n, v)| Ok((*n, transfer.apply(v)?)))
                .collect::<Result<_>>()?;
            let moved_quality = match &quality {
                Some((_, q)) => Some(transfer.apply(q)?),
                None => None,
            };
            let moved_normals = transfer.apply_unit_vectors(normals)?;
            let colors = match (&moved_quality, colormap) {
                (Some(q), Some(c)) => Some(vertex_colors(q, c, range)),
                _ => None,
            };
            let mut named: Vec<(&str, &[f64])> =
                moved.iter().map(|(n, v)| (*n, v.as_slice())).collect();
            if let Some(q) = &moved_quality {
                named.push(("quality", q.as_slice()));
            }
            let attrs = VertexAttributes {
                normals: Some(&moved_normals),
                colors: colors.as_deref(),
                scalars: named,
                comment: Some("digilap: the input mesh, values transferred from the surfels"),
            };
            write_mesh(
                path,
                format,
                input_mesh.positions(),
                input_mesh.triangles(),
                &attrs,
            )?;
            Some((
                path,
                input_mesh.vertex_count(),
                input_mesh.triangle_count(),
                transfer.width(),
            ))
        }
        _ => None,
    };
    let seconds = start.elapsed().as_secs_f64();
    let summary: serde_json::Map<String, serde_json::Value> = scalars
        .iter()
        .map(|(name, v)| {
            let (lo, hi) = color_range(Some(v), Colormap::Viridis, None);
            (name.to_string(), json!({"min": lo, "max": hi}))
        })
        .collect();
    let color_span = match (&quality, colormap) {
        (Some((_, q)), Some(c)) => Some(color_range(Some(q), c, range)),
        _ => None,
    };
    if json {
        let out = json!({
            "path": args.out.display().to_string(),
            "scales": scales_json(&prepared.scales),
            "vertices": mesh.vertex_count(),
            "faces": mesh.triangles().len(),
            "normals": args.normals.name(),
            "scalars": summary,
            "quality": quality.as_ref().map(|(n, _)| *n),
            "colormap": color_span.map(|_| args.colormap.to_possible_value().map(|v| v.get_name().to_string())),
            "color_range": color_span.map(|(a, b)| [a, b]),
            "on_input": on_input.map(|(p, v, f, w)| json!({
                "path": p.display().to_string(),
                "vertices": v,
                "faces": f,
                "transfer_width": w,
            })),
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
        println!("{}", describe_scales(&prepared.scales));
        for (name, v) in &scalars {
            let (lo, hi) = color_range(Some(v), Colormap::Viridis, None);
            println!("  {name:<10} [{lo:.6}, {hi:.6}]");
        }
        if let Some((p, v, f, w)) = &on_input {
            println!(
                "wrote {} (the input mesh: {v} vertices, {f} triangles; values transferred \
                 with width {w:.6})",
                p.display()
            );
        }
        if let Some((name, _)) = &quality {
            match color_span {
                Some((a, b)) => println!("  quality = {name}, colours over [{a:.6}, {b:.6}]"),
                None => println!("  quality = {name}, no colours"),
            }
        }
    }
    Ok(())
}
