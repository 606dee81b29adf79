//! Shape descriptors of segmented structures: ShapeDNA spectra (Reuter et al.) of every structure
//! of a label map, with each structure's area and enclosed volume, in BrainPrint's layout
//! (Wachinger et al.; its `aseg` structures are [`aseg_structures`]).
//!
//! A [`Structure`] is a name and the label ids it merges. [`shape_dna`] finds every structure's
//! voxels in one pass over the image, crops each to its bounding box, keeps the largest
//! connected component (by default, as BrainPrint does: the component with the most surfels,
//! its cavities filled, so that one closed surface remains) and computes, through the
//! [`Recipe`](crate::Recipe) with its defaults, the digital surface, its area `Σμ`, the enclosed
//! volume and the first `k` eigenvalues of the operator (default [`OperatorKind::Polygonal`],
//! the most accurate for spectra: docs/results.md, "Spectra"). Units are the image's (mm for
//! FreeSurfer): area mm², volume mm³, eigenvalues mm⁻² (of `−Δ`, ascending, the first ≈ 0, as
//! LaPy and BrainPrint list them).
//!
//! A structure that cannot be described (absent labels, too small a surface, no convergence)
//! gives NaN values and its message; the others are unaffected. Only a cancellation fails the
//! whole call.

use crate::context::{self, Counter};
use crate::error::{Error, Result};
use crate::image::Image;
use crate::operators::{MassMatrix, OperatorKind};
use crate::pipeline::{Input, Recipe};
use crate::spectral::{first_eigenpairs, EigenOptions, Eigenpairs};
use crate::volume::Voxels;
use rayon::prelude::*;

mod brainprint;
mod mask;
mod surfaces;
pub use brainprint::{
    asymmetry, brainprint_table, processed, write_brainprint, BrainPrintFiles, PostProcessing,
};
use mask::{
    crop, face_count, fill_cavities, keep_largest, label_components, lattice_volume,
    shrink_to_inside,
};
pub use surfaces::{shape_dna_cortical_surfaces, shape_dna_meshes, CORTICAL_SURFACES};

/// A named structure of a label map: the union of the voxels holding any of `labels`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Structure {
    /// Its name (BrainPrint's column name, e.g. `Left-Hippocampus`).
    pub name: String,
    /// The label ids it merges.
    pub labels: Vec<i64>,
}

impl Structure {
    /// A structure named `name` merging `labels`.
    pub fn new(name: impl Into<String>, labels: &[i64]) -> Structure {
        Structure {
            name: name.into(),
            labels: labels.to_vec(),
        }
    }
}

/// BrainPrint's structures of a FreeSurfer `aseg` segmentation (its current source, in its
/// order): CorpusCallosum 251–255, Cerebellum (both hemispheres' cortex and white matter and
/// the brain stem), the ventricles (the lateral ones with their inferior horn and choroid
/// plexus), the brain stem, and the Left/Right subcortical pairs.
pub fn aseg_structures() -> Vec<Structure> {
    let table: [(&str, &[i64]); 25] = [
        ("CorpusCallosum", &[251, 252, 253, 254, 255]),
        ("Cerebellum", &[7, 8, 16, 46, 47]),
        ("3rd-Ventricle", &[14, 24]),
        ("4th-Ventricle", &[15]),
        ("Brain-Stem", &[16]),
        ("Left-Lateral-Ventricle", &[4, 5, 31]),
        ("Left-Cerebellum", &[7, 8]),
        ("Left-Thalamus-Proper", &[10]),
        ("Left-Caudate", &[11]),
        ("Left-Putamen", &[12]),
        ("Left-Pallidum", &[13]),
        ("Left-Hippocampus", &[17]),
        ("Left-Amygdala", &[18]),
        ("Left-Accumbens-area", &[26]),
        ("Left-VentralDC", &[28]),
        ("Right-Lateral-Ventricle", &[43, 44, 63]),
        ("Right-Cerebellum", &[46, 47]),
        ("Right-Thalamus-Proper", &[49]),
        ("Right-Caudate", &[50]),
        ("Right-Putamen", &[51]),
        ("Right-Pallidum", &[52]),
        ("Right-Hippocampus", &[53]),
        ("Right-Amygdala", &[54]),
        ("Right-Accumbens-area", &[58]),
        ("Right-VentralDC", &[60]),
    ];
    table
        .iter()
        .map(|(name, labels)| Structure::new(*name, labels))
        .collect()
}

/// Structures from a table, one per line: a name, then its label ids (separated by tabs,
/// commas or spaces; e.g. `Left-Hippocampus\t17`). Blank lines and lines starting with `#`
/// are skipped. Errors: [`Error::Parse`] naming the line for a missing or non-integer label,
/// a repeated name, or no structure at all.
pub fn parse_structures(text: &str) -> Result<Vec<Structure>> {
    let mut structures: Vec<Structure> = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut fields = line.split(['\t', ',', ' ']).filter(|f| !f.is_empty());
        let name = fields.next().unwrap_or_default();
        let labels: Vec<i64> = fields
            .map(|f| {
                f.parse().map_err(|_| {
                    Error::Parse(format!(
                        "structure table line {}: label '{f}' of {name} is not an integer",
                        number + 1
                    ))
                })
            })
            .collect::<Result<_>>()?;
        if labels.is_empty() {
            return Err(Error::Parse(format!(
                "structure table line {}: {name} has no label ids",
                number + 1
            )));
        }
        if structures.iter().any(|s| s.name == name) {
            return Err(Error::Parse(format!(
                "structure table line {}: {name} is listed twice",
                number + 1
            )));
        }
        structures.push(Structure::new(name, &labels));
    }
    if structures.is_empty() {
        return Err(Error::Parse(
            "the structure table lists no structure".into(),
        ));
    }
    Ok(structures)
}

/// Which connected components of a structure are described.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Components {
    /// The component whose surface has the most surfels, its cavities filled (BrainPrint keeps
    /// the largest component of its mesh).
    #[default]
    Largest,
    /// Every component as selected (the spectrum then has one zero eigenvalue per surface
    /// component).
    All,
}

crate::named!(
    Components,
    "components",
    [
        (
            Components::Largest,
            "largest",
            "the component with the most surfels, cavities filled (BrainPrint's rule)"
        ),
        (
            Components::All,
            "all",
            "every component (one zero eigenvalue each)"
        ),
    ]
);

/// Eigenvalue normalization, as LaPy's `normalize_ev` defines it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Normalization {
    /// The eigenvalues as computed (length⁻²).
    #[default]
    None,
    /// `λ·A` (dimensionless; `A` the area).
    Surface,
    /// `λ·V^(2/3)` (dimensionless; `V` the enclosed volume).
    Volume,
    /// LaPy's and BrainPrint's `geometry`: [`Surface`](Self::Surface) for a surface.
    Geometry,
}

crate::named!(
    Normalization,
    "normalization",
    [
        (Normalization::None, "none", "the eigenvalues as computed"),
        (Normalization::Surface, "surface", "λ·area"),
        (Normalization::Volume, "volume", "λ·volume^(2/3)"),
        (
            Normalization::Geometry,
            "geometry",
            "surface normalization (LaPy's choice for a surface)"
        ),
    ]
);

/// Options of [`shape_dna`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeDnaOptions {
    /// Eigenvalues per structure (BrainPrint's 50, the first ≈ 0).
    pub k: usize,
    /// The operator (default [`OperatorKind::Polygonal`]).
    pub operator: OperatorKind,
    /// Which components are described.
    pub components: Components,
    /// The mass matrix of the linear FEM on meshes ([`shape_dna_meshes`]; default
    /// consistent, as LaPy and BrainPrint); unused on label maps.
    pub mass: MassMatrix,
    /// Keep the eigenvectors (M-orthonormal, on the operator's degrees of freedom).
    pub eigenvectors: bool,
    /// The eigensolver's options.
    pub eigen: EigenOptions,
}

impl Default for ShapeDnaOptions {
    fn default() -> Self {
        ShapeDnaOptions {
            k: 50,
            operator: OperatorKind::Polygonal,
            components: Components::Largest,
            mass: MassMatrix::Consistent,
            eigenvectors: false,
            eigen: EigenOptions::default(),
        }
    }
}

/// One structure's descriptor; NaN values and `error` set when it could not be computed.
#[derive(Clone, Debug)]
pub struct Descriptor {
    /// The structure's name.
    pub name: String,
    /// Its label ids.
    pub labels: Vec<i64>,
    /// Voxels selected (all components).
    pub voxels: usize,
    /// Connected components of the selected voxels (6-connected, as the surface separates
    /// them).
    pub components: usize,
    /// Surfels of the described surface (vertices, for a mesh).
    pub surfels: usize,
    /// Area `Σμ` of the described surface (length²).
    pub area: f64,
    /// Volume it encloses: its voxels times the voxel volume (length³).
    pub volume: f64,
    /// The first `k` eigenvalues of `−Δ`, ascending (length⁻²); NaN when it failed.
    pub eigenvalues: Vec<f64>,
    /// The eigenpairs, when asked.
    pub eigenpairs: Option<Eigenpairs>,
    /// Why it failed (naming the structure and the cause).
    pub error: Option<String>,
}

/// Bounding box and count of one label's voxels.
#[derive(Clone, Copy, Debug)]
struct LabelBox {
    lo: [usize; 3],
    hi: [usize; 3],
    count: usize,
}

impl LabelBox {
    const EMPTY: LabelBox = LabelBox {
        lo: [usize::MAX; 3],
        hi: [0; 3],
        count: 0,
    };

    fn add(&mut self, p: [usize; 3]) {
        for a in 0..3 {
            self.lo[a] = self.lo[a].min(p[a]);
            self.hi[a] = self.hi[a].max(p[a]);
        }
        self.count += 1;
    }

    fn union(&self, other: &LabelBox) -> LabelBox {
        LabelBox {
            lo: [0, 1, 2].map(|a| self.lo[a].min(other.lo[a])),
            hi: [0, 1, 2].map(|a| self.hi[a].max(other.hi[a])),
            count: self.count + other.count,
        }
    }
}

/// The descriptors of `structures` in `image` (a label map; voxel values are compared with the
/// label ids as integers), in the order given. Structures run in parallel on the current
/// context's threads; progress is the share of structures done.
///
/// Errors (of the whole call): [`Error::InvalidArgument`] for `k = 0`, no structure, or a
/// repeated name; [`Error::Cancelled`]. A structure's own failure is in its [`Descriptor`].
/// Cost: one pass over the image, then per structure its bounding box and its surface's
/// pipeline (`O(n·k)` Krylov work for `n` surfels).
pub fn shape_dna(
    image: &Image,
    structures: &[Structure],
    options: &ShapeDnaOptions,
) -> Result<Vec<Descriptor>> {
    if options.k == 0 {
        return Err(Error::InvalidArgument(
            "k must be ≥ 1 eigenvalue per structure".into(),
        ));
    }
    if structures.is_empty() {
        return Err(Error::InvalidArgument("no structure to describe".into()));
    }
    for (i, s) in structures.iter().enumerate() {
        if structures[..i].iter().any(|t| t.name == s.name) {
            return Err(Error::InvalidArgument(format!(
                "structure {} is listed twice",
                s.name
            )));
        }
    }
    let mut labels: Vec<i64> = structures.iter().flat_map(|s| s.labels.clone()).collect();
    labels.sort_unstable();
    labels.dedup();
    let boxes = context::stage("labels", 0.0, 0.05, || label_boxes(image, &labels))?;
    let counter = Counter::new(structures.len());
    let described = context::stage("structures", 0.05, 1.0, || {
        structures
            .par_iter()
            .map(|structure| {
                if counter.cancelled() {
                    return Err(Error::Cancelled);
                }
                let found =
                    context::quietly(|| describe(image, &labels, &boxes, structure, options));
                counter.add(1);
                row_or_failure(&structure.name, &structure.labels, options.k, found)
            })
            .collect::<Result<Vec<Descriptor>>>()
    })?;
    context::check()?;
    Ok(described)
}

/// A structure's row: its descriptor, or NaN values and the cause when it could not be
/// described (its own refusals read as causes: "Left-Hippocampus: label 17 absent");
/// cancellation stops the table.
pub(crate) fn row_or_failure(
    name: &str,
    labels: &[i64],
    k: usize,
    found: Result<Descriptor>,
) -> Result<Descriptor> {
    match found {
        Err(Error::Cancelled) => Err(Error::Cancelled),
        Err(Error::InvalidArgument(cause)) => {
            Ok(failed(name, labels, k, format!("{name}: {cause}")))
        }
        Err(e) => Ok(failed(name, labels, k, format!("{name}: {e}"))),
        Ok(d) => Ok(d),
    }
}

/// A failed structure's row.
fn failed(name: &str, labels: &[i64], k: usize, error: String) -> Descriptor {
    Descriptor {
        name: name.to_string(),
        labels: labels.to_vec(),
        voxels: 0,
        components: 0,
        surfels: 0,
        area: f64::NAN,
        volume: f64::NAN,
        eigenvalues: vec![f64::NAN; k],
        eigenpairs: None,
        error: Some(error),
    }
}

/// The bounding box of each of `labels` (sorted) in `image`: one pass, `O(N·log L)`.
fn label_boxes(image: &Image, labels: &[i64]) -> Result<Vec<LabelBox>> {
    let [nx, ny, nz] = image.dims();
    let data = image.data();
    // Planes in parallel, merged.
    let per_plane: Vec<Vec<LabelBox>> = (0..nz)
        .into_par_iter()
        .map(|z| {
            let mut boxes = vec![LabelBox::EMPTY; labels.len()];
            if context::cancelled() {
                return boxes;
            }
            for y in 0..ny {
                let row = (z * ny + y) * nx;
                for x in 0..nx {
                    if let Some(l) = label_index(data.value(row + x), labels) {
                        boxes[l].add([x, y, z]);
                    }
                }
            }
            boxes
        })
        .collect();
    context::check()?;
    let mut boxes = vec![LabelBox::EMPTY; labels.len()];
    for plane in per_plane {
        for (b, p) in boxes.iter_mut().zip(plane) {
            if p.count > 0 {
                *b = b.union(&p);
            }
        }
    }
    Ok(boxes)
}

/// The index of `value` in the sorted `labels` when it is one of them.
fn label_index(value: f64, labels: &[i64]) -> Option<usize> {
    if value.fract() != 0.0 || !value.is_finite() {
        return None;
    }
    labels.binary_search(&(value as i64)).ok()
}

/// One structure's descriptor (its errors are the caller's to record).
fn describe(
    image: &Image,
    labels: &[i64],
    boxes: &[LabelBox],
    structure: &Structure,
    options: &ShapeDnaOptions,
) -> Result<Descriptor> {
    let mine: Vec<usize> = structure
        .labels
        .iter()
        .filter_map(|l| labels.binary_search(l).ok())
        .collect();
    let absent: Vec<String> = mine
        .iter()
        .filter(|&&l| boxes[l].count == 0)
        .map(|&l| labels[l].to_string())
        .collect();
    if absent.len() == mine.len() {
        return Err(Error::InvalidArgument(format!(
            "label{} {} absent",
            if absent.len() > 1 { "s" } else { "" },
            absent.join(", ")
        )));
    }
    let bbox = mine
        .iter()
        .map(|&l| boxes[l])
        .filter(|b| b.count > 0)
        .reduce(|a, b| a.union(&b))
        .expect("a present label");
    let (mut mask, mut dims, mut first) = crop(image, labels, &mine, &bbox)?;
    let voxels = mask.iter().filter(|&&v| v != 0).count();
    let components = label_components(&mut mask, dims);
    if options.components == Components::Largest {
        keep_largest(&mut mask, dims, &components);
        // The kept component's own box: the labels of a structure may be far apart (the
        // cerebellum's five, the corpus callosum's), and the cavity fill walks the whole box.
        (mask, dims, first) = shrink_to_inside(mask, dims, first)?;
        fill_cavities(&mut mask, dims);
    }
    for v in mask.iter_mut() {
        *v = u8::from(*v != 0);
    }
    let inside = mask.iter().filter(|&&v| v != 0).count();
    // Refused before the pipeline: a surface of fewer surfels than k has fewer degrees of
    // freedom than k (a pointel operator has two more on a sphere), and its scales would be
    // below a voxel.
    let surfels = face_count(&mask, dims);
    if surfels < options.k {
        return Err(Error::InvalidArgument(format!(
            "{} eigenvalues asked of a surface of {surfels} surfels: too small",
            options.k
        )));
    }
    let grid = image.geometry();
    let volume_units = grid.spacing.iter().product::<f64>();
    let volume = lattice_volume(image, dims, first, mask)?;
    let prepared = Recipe::new(Input::Voxels(Voxels::from(volume))).prepare(&[options.operator])?;
    let estimates = prepared.estimates()?;
    let op = prepared.operator(options.operator, None, Some(&estimates))?;
    if op.len() < options.k {
        return Err(Error::InvalidArgument(format!(
            "{} eigenvalues asked of an operator of {} degrees of freedom: too small",
            options.k,
            op.len()
        )));
    }
    let pairs = first_eigenpairs(op.as_ref(), options.k, &options.eigen)?;
    Ok(Descriptor {
        name: structure.name.clone(),
        labels: structure.labels.clone(),
        voxels,
        components: components.len(),
        surfels: prepared.surface.len(),
        area: estimates.measures.total_area(),
        volume: inside as f64 * volume_units,
        eigenvalues: pairs.values().to_vec(),
        eigenpairs: options.eigenvectors.then_some(pairs),
        error: None,
    })
}

/// `eigenvalues` normalized as LaPy's `normalize_ev`: `λ·A` (surface) or `λ·V^(2/3)` (volume).
pub fn normalized(eigenvalues: &[f64], area: f64, volume: f64, how: Normalization) -> Vec<f64> {
    let factor = match how {
        Normalization::None => 1.0,
        Normalization::Surface | Normalization::Geometry => area,
        Normalization::Volume => volume.powf(2.0 / 3.0),
    };
    eigenvalues.iter().map(|l| l * factor).collect()
}

/// `λᵢ/(i + 1)` for the 0-based index `i` (LaPy's `reweight_ev`).
pub fn reweighted(eigenvalues: &[f64]) -> Vec<f64> {
    eigenvalues
        .iter()
        .enumerate()
        .map(|(i, l)| l / (i + 1) as f64)
        .collect()
}

/// The Euclidean distance between two spectra of the same length (LaPy's `compute_distance`,
/// `euc`); NaN when either has a NaN. Errors: lengths differ.
pub fn spectral_distance(a: &[f64], b: &[f64]) -> Result<f64> {
    if a.len() != b.len() {
        return Err(Error::InvalidArgument(format!(
            "spectra of {} and {} eigenvalues",
            a.len(),
            b.len()
        )));
    }
    Ok(a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt())
}

/// The Left/Right pairs among `names` (BrainPrint's asymmetry pairs): `Left-X` with `Right-X`
/// and `lh-X` with `rh-X`, in the order of the left names.
pub fn lateral_pairs<'a>(names: &[&'a str]) -> Vec<(&'a str, &'a str)> {
    let mut pairs = Vec::new();
    for &left in names {
        let right = if let Some(rest) = left.strip_prefix("Left-") {
            format!("Right-{rest}")
        } else if let Some(rest) = left.strip_prefix("lh-") {
            format!("rh-{rest}")
        } else {
            continue;
        };
        if let Some(&r) = names.iter().find(|n| **n == right) {
            pairs.push((left, r));
        }
    }
    pairs
}
