//! BrainPrint's output layout for a subject's descriptors: the table
//! `<subject>.brainprint.csv` (structures as columns sorted by name; rows `area`, `volume`,
//! `ev0` … `ev{k−1}`; `NaN` for a failed structure), the asymmetry table
//! `<subject>.brainprint.asymmetry.csv` (one row: the distance between each Left/Right pair's
//! spectra) and, for descriptors that kept them, one eigenvector table per structure
//! `eigenvectors/<subject>.brainprint.evecs-<name>.csv` (a row per degree of freedom, a column
//! per pair). Numbers are written as Python's `repr` writes them (shortest round trip), as
//! pandas does. Every file is written under a temporary name and renamed: a file that exists
//! is whole.

use super::{lateral_pairs, normalized, reweighted, spectral_distance, Descriptor, Normalization};
use crate::error::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How the table's eigenvalues are processed (LaPy's definitions; the asymmetry uses the
/// processed values, as BrainPrint does).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PostProcessing {
    /// Normalization by area or volume.
    pub normalization: Normalization,
    /// Divide eigenvalue `i` (0-based) by `i + 1`, after the normalization.
    pub reweight: bool,
}

/// A descriptor's eigenvalues as the table lists them.
pub fn processed(descriptor: &Descriptor, post: &PostProcessing) -> Vec<f64> {
    let values = normalized(
        &descriptor.eigenvalues,
        descriptor.area,
        descriptor.volume,
        post.normalization,
    );
    if post.reweight {
        reweighted(&values)
    } else {
        values
    }
}

/// The distance between the processed spectra of each Left/Right pair among `rows`
/// ([`lateral_pairs`]), named `Left-X_Right-X`; NaN when either failed.
pub fn asymmetry(rows: &[Descriptor], post: &PostProcessing) -> Result<Vec<(String, f64)>> {
    let names: Vec<&str> = rows.iter().map(|d| d.name.as_str()).collect();
    let spectrum = |name: &str| {
        rows.iter()
            .find(|d| d.name == name)
            .map(|d| processed(d, post))
            .unwrap_or_default()
    };
    lateral_pairs(&names)
        .into_iter()
        .map(|(left, right)| {
            let distance = spectral_distance(&spectrum(left), &spectrum(right))?;
            Ok((format!("{left}_{right}"), distance))
        })
        .collect()
}

/// A number as pandas writes it: Python's `repr` (shortest round trip), `NaN` for NaN.
fn number(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else {
        format!("{v:?}")
    }
}

/// The subject table's text (see the module documentation).
pub fn brainprint_table(rows: &[Descriptor], post: &PostProcessing) -> String {
    let mut sorted: Vec<&Descriptor> = rows.iter().collect();
    sorted.sort_by(|a, b| a.name.cmp(&b.name));
    let columns: Vec<Vec<f64>> = sorted
        .iter()
        .map(|d| [vec![d.area, d.volume], processed(d, post)].concat())
        .collect();
    let k = rows.iter().map(|d| d.eigenvalues.len()).max().unwrap_or(0);
    let mut csv = String::new();
    for d in &sorted {
        let _ = write!(csv, ",{}", d.name);
    }
    csv.push('\n');
    let row_names = ["area".to_string(), "volume".to_string()]
        .into_iter()
        .chain((0..k).map(|i| format!("ev{i}")));
    for (r, row_name) in row_names.enumerate() {
        csv.push_str(&row_name);
        for c in &columns {
            let _ = write!(csv, ",{}", number(c.get(r).copied().unwrap_or(f64::NAN)));
        }
        csv.push('\n');
    }
    csv
}

/// The files [`write_brainprint`] wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BrainPrintFiles {
    /// `<subject>.brainprint.csv`.
    pub table: PathBuf,
    /// `<subject>.brainprint.asymmetry.csv`, when `rows` hold a Left/Right pair.
    pub asymmetry: Option<PathBuf>,
    /// The eigenvector tables, in the order of `rows`.
    pub eigenvectors: Vec<PathBuf>,
}

impl BrainPrintFiles {
    /// Every path written, the table first.
    pub fn all(&self) -> Vec<&Path> {
        let mut all = vec![self.table.as_path()];
        all.extend(self.asymmetry.as_deref());
        all.extend(self.eigenvectors.iter().map(PathBuf::as_path));
        all
    }
}

/// Writes the subject's BrainPrint files into `folder` (created with its parents). `subject`
/// and the structure names must be usable as file-name parts (no path separator, not empty).
/// Errors: [`Error::InvalidArgument`] for such a name, [`Error::Io`] naming the file.
pub fn write_brainprint(
    rows: &[Descriptor],
    folder: &Path,
    subject: &str,
    post: &PostProcessing,
) -> Result<BrainPrintFiles> {
    let check = |what: &str, name: &str| {
        if name.is_empty() || name.contains(['/', '\\', '\0']) || name == "." || name == ".." {
            Err(Error::InvalidArgument(format!(
                "{what} '{name}' cannot be part of a file name"
            )))
        } else {
            Ok(())
        }
    };
    check("subject", subject)?;
    for d in rows {
        check("structure name", &d.name)?;
    }
    create_dir(folder)?;
    let table = folder.join(format!("{subject}.brainprint.csv"));
    write_whole(&table, brainprint_table(rows, post).as_bytes())?;
    let pairs = asymmetry(rows, post)?;
    let asymmetry = if pairs.is_empty() {
        None
    } else {
        let header: Vec<&str> = pairs.iter().map(|(n, _)| n.as_str()).collect();
        let values: Vec<String> = pairs.iter().map(|(_, d)| number(*d)).collect();
        let path = folder.join(format!("{subject}.brainprint.asymmetry.csv"));
        write_whole(
            &path,
            format!("{}\n{}\n", header.join(","), values.join(",")).as_bytes(),
        )?;
        Some(path)
    };
    let mut eigenvectors = Vec::new();
    for d in rows {
        let Some(pairs) = &d.eigenpairs else {
            continue;
        };
        let folder = folder.join("eigenvectors");
        create_dir(&folder)?;
        let mut text = String::new();
        for i in 0..pairs.len() {
            let _ = write!(text, ",{i}");
        }
        text.push('\n');
        for v in 0..pairs.dimension() {
            text.push_str(&v.to_string());
            for i in 0..pairs.len() {
                let _ = write!(text, ",{}", number(pairs.vector(i)[v]));
            }
            text.push('\n');
        }
        let path = folder.join(format!("{subject}.brainprint.evecs-{}.csv", d.name));
        write_whole(&path, text.as_bytes())?;
        eigenvectors.push(path);
    }
    Ok(BrainPrintFiles {
        table,
        asymmetry,
        eigenvectors,
    })
}

fn create_dir(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(|e| Error::io(path.display(), e))
}

/// Writes `bytes` under a temporary name beside `path` and renames it over `path`.
fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(".partial");
    let temporary = PathBuf::from(temporary);
    std::fs::write(&temporary, bytes).map_err(|e| Error::io(temporary.display(), e))?;
    std::fs::rename(&temporary, path).map_err(|e| Error::io(path.display(), e))
}
