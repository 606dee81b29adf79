//! `digilap shape-dna IMAGE`: the ShapeDNA spectrum, area and volume of every structure of a
//! label map, written in BrainPrint's layout (`<subject>.brainprint.csv`, the asymmetry CSV,
//! eigenvectors on request), with a FreeSurfer subject's cortical surfaces (`--surfaces DIR`:
//! `lh-white-2d` … by the linear FEM, consistent mass as LaPy's). A structure that fails is a
//! NaN column and a message on stderr; only an unreadable image or a usage error fails the
//! command.

use crate::input::{read_image, RawArgs};
use crate::operator_args::named;
use clap::Args;
use digilap::operators::{MassMatrix, OperatorKind};
use digilap::shape_dna::{
    aseg_structures, asymmetry, parse_structures, shape_dna, shape_dna_cortical_surfaces,
    write_brainprint, Components, Descriptor, Normalization, PostProcessing, ShapeDnaOptions,
    Structure,
};
use digilap::{Error, Named, Result};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct ShapeDnaArgs {
    /// The label map (aseg.mgz, .nii.gz, .nrrd, .mha, … or .raw with --dims and --dtype);
    /// optional with --surfaces
    pub image: Option<PathBuf>,
    /// A FreeSurfer subject directory (or its surf/ folder): lh.white, rh.white, lh.pial and
    /// rh.pial are described too, as BrainPrint's lh-white-2d, rh-white-2d, lh-pial-2d, rh-pial-2d
    #[arg(long, value_name = "DIR")]
    pub surfaces: Option<PathBuf>,
    /// The linear FEM's mass matrix on the surfaces (consistent: LaPy's and BrainPrint's)
    #[arg(long, value_parser = named::<MassMatrix>(), default_value = "consistent")]
    pub mass: MassMatrix,
    /// A named list of structures: `aseg` (BrainPrint's 25 structures of a FreeSurfer aseg)
    #[arg(long, value_parser = ["aseg"], conflicts_with = "structures")]
    pub preset: Option<String>,
    /// The structures: a table (one per line: name, then its label ids, tab/comma/space
    /// separated) or a JSON object {"name": [labels], …}
    #[arg(long, value_name = "FILE")]
    pub structures: Option<PathBuf>,
    /// Eigenvalues per structure (the first ≈ 0, as BrainPrint lists them)
    #[arg(long, default_value_t = 50)]
    pub k: usize,
    /// The operator (default: the most accurate for spectra)
    #[arg(long, value_parser = named::<OperatorKind>(), default_value = "polygonal")]
    pub operator: OperatorKind,
    /// Which connected components of each structure
    #[arg(long, value_parser = named::<Components>(), default_value = "largest")]
    pub components: Components,
    /// Eigenvalue normalization (LaPy's): none, surface (λ·area), volume (λ·volume^(2/3)),
    /// geometry (surface, for surfaces)
    #[arg(long, value_parser = named::<Normalization>(), default_value = "none")]
    pub normalize: Normalization,
    /// Divide eigenvalue i (0-based) by i + 1
    #[arg(long)]
    pub reweight: bool,
    /// Also write each structure's eigenvectors (eigenvectors/<subject>.brainprint.evecs-<name>.csv)
    #[arg(long)]
    pub eigenvectors: bool,
    /// The subject's name in the file names (default: the image's name without extensions)
    #[arg(long)]
    pub subject: Option<String>,
    /// Output directory
    #[arg(long, default_value = "shape-dna")]
    pub out: PathBuf,
    #[command(flatten)]
    pub raw: RawArgs,
}

/// The structures the flags name.
fn structures(args: &ShapeDnaArgs) -> Result<Vec<Structure>> {
    match (&args.preset, &args.structures) {
        (Some(_), _) => Ok(aseg_structures()),
        (None, Some(path)) => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path.display(), e))?;
            let in_file = |e: Error| e.in_file(path.display());
            if text.trim_start().starts_with('{') {
                structures_from_json(&text).map_err(in_file)
            } else {
                parse_structures(&text).map_err(in_file)
            }
        }
        (None, None) => Err(Error::InvalidArgument(
            "which structures? --preset aseg or --structures FILE".into(),
        )),
    }
}

/// `{"name": [labels], …}` in the file's order.
fn structures_from_json(text: &str) -> Result<Vec<Structure>> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| Error::Parse(format!("JSON: {e}")))?;
    let object = value
        .as_object()
        .ok_or_else(|| Error::Parse("a JSON object {\"name\": [labels], …} expected".into()))?;
    let structures: Vec<Structure> = object
        .iter()
        .map(|(name, labels)| {
            let labels: Option<Vec<i64>> = match labels {
                serde_json::Value::Array(a) => a.iter().map(|l| l.as_i64()).collect(),
                l => l.as_i64().map(|l| vec![l]),
            };
            match labels {
                Some(l) if !l.is_empty() => Ok(Structure::new(name.clone(), &l)),
                _ => Err(Error::Parse(format!(
                    "{name}: a label id or a list of label ids expected"
                ))),
            }
        })
        .collect::<Result<_>>()?;
    if structures.is_empty() {
        return Err(Error::Parse("the JSON object lists no structure".into()));
    }
    Ok(structures)
}

/// The subject name: the flag, else the image's file name without its extensions (`aseg.mgz`
/// → `aseg`), else the surfaces' subject directory's name (`…/bert/surf` → `bert`).
fn subject_name(args: &ShapeDnaArgs) -> String {
    if let Some(s) = &args.subject {
        return s.clone();
    }
    let named = match (&args.image, &args.surfaces) {
        (Some(image), _) => image.clone(),
        (None, Some(dir)) => {
            let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.clone());
            match dir.file_name() {
                Some(n) if n == "surf" => dir.parent().map(|p| p.to_path_buf()).unwrap_or(dir),
                _ => dir,
            }
        }
        (None, None) => PathBuf::from("subject"),
    };
    let name = named
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "subject".into());
    name.split('.').next().unwrap_or("subject").to_string()
}

pub fn shape_dna_command(args: &ShapeDnaArgs, json: bool) -> Result<()> {
    let start = Instant::now();
    let subject = subject_name(args);
    let options = ShapeDnaOptions {
        k: args.k,
        operator: args.operator,
        components: args.components,
        mass: args.mass,
        eigenvectors: args.eigenvectors,
        ..ShapeDnaOptions::default()
    };
    if args.image.is_none() && args.surfaces.is_none() {
        return Err(Error::InvalidArgument(
            "nothing to describe: give a label map IMAGE, --surfaces DIR, or both".into(),
        ));
    }
    let mut rows = Vec::new();
    if let Some(path) = &args.image {
        let structures = structures(args)?;
        let (_, image) = read_image(path, &args.raw)?;
        eprintln!(
            "{subject}: {} structures, {} eigenvalues each ({})",
            structures.len(),
            args.k,
            args.operator.name()
        );
        rows = shape_dna(&image, &structures, &options)?;
    } else if args.preset.is_some() || args.structures.is_some() {
        return Err(Error::InvalidArgument(
            "--preset and --structures select structures of an IMAGE: give one".into(),
        ));
    }
    if let Some(dir) = &args.surfaces {
        eprintln!(
            "{subject}: cortical surfaces of {}, {} eigenvalues each (linear FEM, {} mass)",
            dir.display(),
            args.k,
            args.mass.name()
        );
        rows.extend(shape_dna_cortical_surfaces(dir, &options)?);
    }
    let post = PostProcessing {
        normalization: args.normalize,
        reweight: args.reweight,
    };
    let written = write_brainprint(&rows, &args.out, &subject, &post)?;
    let files: Vec<String> = written
        .all()
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let asymmetry = asymmetry(&rows, &post)?;
    let failed: Vec<&Descriptor> = rows.iter().filter(|d| d.error.is_some()).collect();
    for d in &failed {
        eprintln!("failed: {}", d.error.as_deref().unwrap_or_default());
    }
    let seconds = start.elapsed().as_secs_f64();
    if json {
        let structures: Vec<_> = rows
            .iter()
            .map(|d| {
                json!({
                    "name": d.name,
                    "labels": d.labels,
                    "voxels": d.voxels,
                    "components": d.components,
                    "surfels": d.surfels,
                    "area": finite(d.area),
                    "volume": finite(d.volume),
                    "eigenvalues": d.eigenvalues.iter().map(|l| finite(*l)).collect::<Vec<_>>(),
                    "error": d.error,
                })
            })
            .collect();
        let asymmetry: serde_json::Map<String, serde_json::Value> = asymmetry
            .iter()
            .map(|(n, d)| (n.clone(), finite(*d)))
            .collect();
        println!(
            "{}",
            json!({
                "subject": subject,
                "image": args.image.as_ref().map(|p| p.display().to_string()),
                "surfaces": args.surfaces.as_ref().map(|p| p.display().to_string()),
                "operator": args.operator.name(),
                "mass": args.mass.name(),
                "k": args.k,
                "normalize": args.normalize.name(),
                "reweight": args.reweight,
                "components": args.components.name(),
                "structures": structures,
                "failed": failed.iter().map(|d| d.name.as_str()).collect::<Vec<_>>(),
                "asymmetry": asymmetry,
                "files": files,
                "seconds": seconds,
            })
        );
        return Ok(());
    }
    println!(
        "{:<26} {:>8} {:>12} {:>12} {:>12}",
        "structure", "surfels", "area", "volume", "ev1"
    );
    let mut sorted: Vec<&Descriptor> = rows.iter().collect();
    sorted.sort_by(|a, b| a.name.cmp(&b.name));
    for d in &sorted {
        match &d.error {
            None => println!(
                "{:<26} {:>8} {:>12.2} {:>12.2} {:>12.6}",
                d.name,
                d.surfels,
                d.area,
                d.volume,
                d.eigenvalues.get(1).copied().unwrap_or(f64::NAN)
            ),
            Some(_) => println!("{:<26} failed", d.name),
        }
    }
    println!(
        "{} of {} structures in {seconds:.2} s; wrote {}",
        rows.len() - failed.len(),
        rows.len(),
        files.join(", ")
    );
    Ok(())
}

/// A number for JSON: NaN as null.
fn finite(v: f64) -> serde_json::Value {
    if v.is_finite() {
        json!(v)
    } else {
        serde_json::Value::Null
    }
}
