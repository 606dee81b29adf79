//! `digilap info FILE`: what an image file holds — format, type, geometry, value range, labels —
//! and how many voxels a selection would keep.

use crate::input::{read_image, RawArgs, SelectionArgs};
use clap::Args;
use digilap::Named;
use digilap::{Result, Selection};
use serde_json::json;
use std::path::PathBuf;

/// Label lists are given for integer images with at most this many distinct values.
const MAX_LABELS: usize = 65_536;

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// The image file (.vol, .nii, .nii.gz, .hdr/.img, or .raw with --dims and --dtype)
    pub file: PathBuf,
    #[command(flatten)]
    pub raw: RawArgs,
    #[command(flatten)]
    pub selection: SelectionArgs,
}

pub fn info(args: &InfoArgs, json: bool) -> Result<()> {
    let (format, image) = read_image(&args.file, &args.raw)?;
    let g = image.geometry();
    let range = image.value_range();
    let labels = image.labels(MAX_LABELS);
    let selection = args.selection.selection()?;
    let selected = match &selection {
        Some(s) => Some(image.count_selected(s)?.inside),
        None => None,
    };
    let non_zero = image.count_selected(&Selection::NonZero)?.inside;
    let direction: Vec<f64> = g.direction.iter().flatten().copied().collect();
    if json {
        println!(
            "{}",
            json!({
                "file": args.file.display().to_string(),
                "format": format,
                "datatype": image.scalar_type().name(),
                "dims": image.dims(),
                "spacing": g.spacing,
                "origin": g.origin,
                "direction": direction,
                "min": range.map(|r| r.0),
                "max": range.map(|r| r.1),
                "nan_count": image.nan_count(),
                "labels": labels.as_ref().map(|l| l.iter().map(|&(v, c)| json!([v, c])).collect::<Vec<_>>()),
                "non_zero": non_zero,
                "selection": selection.as_ref().map(|s| s.describe()),
                "selected": selected,
            })
        );
        return Ok(());
    }
    let d = image.dims();
    println!("file        {} ({format})", args.file.display());
    println!("datatype    {}", image.scalar_type().name());
    println!("dims        {} × {} × {}", d[0], d[1], d[2]);
    println!("spacing     {:?}", g.spacing);
    println!("origin      {:?}", g.origin);
    println!("direction   {:?}", g.direction);
    match range {
        Some((lo, hi)) => println!("values      [{lo}, {hi}]"),
        None => println!("values      all NaN"),
    }
    if image.nan_count() > 0 {
        println!("NaN voxels  {}", image.nan_count());
    }
    println!("non-zero    {non_zero} voxels (the default selection)");
    if let (Some(s), Some(n)) = (&selection, selected) {
        println!("selected    {n} voxels in {}", s.describe());
    }
    match &labels {
        Some(l) if l.len() <= 32 => {
            let text: Vec<String> = l.iter().map(|(v, c)| format!("{v}: {c}")).collect();
            println!("labels      {}", text.join(", "));
        }
        Some(l) => println!("labels      {} distinct values", l.len()),
        None => {}
    }
    Ok(())
}
