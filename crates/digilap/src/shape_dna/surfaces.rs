//! ShapeDNA of triangle surfaces: a subject's cortical surfaces (FreeSurfer's `lh.white`,
//! `rh.white`, `lh.pial`, `rh.pial`, under BrainPrint's names `lh-white-2d`, …) or any caller's
//! meshes, by the linear finite element method with the consistent mass matrix (LaPy's
//! default, `lump=False`) or the lumped one.

use super::{Descriptor, ShapeDnaOptions};
use crate::context::{self, Counter};
use crate::error::{Error, Result};
use crate::mesh::TriangleMesh;
use crate::operators::LinearFem;
use crate::spectral::fem_eigenpairs;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// BrainPrint's cortical surfaces: its structure name and FreeSurfer's file name.
pub const CORTICAL_SURFACES: [(&str, &str); 4] = [
    ("lh-white-2d", "lh.white"),
    ("rh-white-2d", "rh.white"),
    ("lh-pial-2d", "lh.pial"),
    ("rh-pial-2d", "rh.pial"),
];

/// The descriptors of named meshes, in the order given, in parallel on the context's threads:
/// area (length²), enclosed volume (length³; NaN unless the mesh is a closed manifold) and the
/// first `options.k` eigenvalues of `K x = λ B x` (length⁻², ascending, the first ≈ 0), with
/// `B` the mass matrix `options.mass`. `options.operator` and `options.components` do not
/// apply (a mesh is described whole; `components` counts its connected pieces). A mesh that
/// cannot be described (fewer vertices than `k`, degenerate triangles, no convergence) gives
/// NaN values and its message naming it.
///
/// Errors (of the whole call): [`Error::InvalidArgument`] for `k = 0` or a repeated name;
/// [`Error::Cancelled`]. Cost per mesh: one sparse Cholesky factorization and `O(n·k)`
/// Krylov work for `n` vertices.
pub fn shape_dna_meshes(
    meshes: &[(&str, &TriangleMesh)],
    options: &ShapeDnaOptions,
) -> Result<Vec<Descriptor>> {
    let inputs: Vec<(&str, Readable)> = meshes
        .iter()
        .map(|&(name, mesh)| (name, Ok(mesh)))
        .collect();
    describe_all(&inputs, options)
}

/// The cortical surfaces of a FreeSurfer subject: `dir/surf/lh.white` … when `dir` has a
/// `surf` folder (a subject directory), else `dir/lh.white` …, described by
/// [`shape_dna_meshes`] under BrainPrint's names. A file that is missing or unreadable gives
/// that surface's failed row; the others are unaffected.
///
/// Errors: [`Error::InvalidArgument`] when `dir` holds none of the four files (or as
/// [`shape_dna_meshes`]); [`Error::Cancelled`].
pub fn shape_dna_cortical_surfaces(
    dir: &Path,
    options: &ShapeDnaOptions,
) -> Result<Vec<Descriptor>> {
    let folder = if dir.join("surf").is_dir() {
        dir.join("surf")
    } else {
        dir.to_path_buf()
    };
    let paths: Vec<(&str, PathBuf)> = CORTICAL_SURFACES
        .iter()
        .map(|&(name, file)| (name, folder.join(file)))
        .collect();
    if !paths.iter().any(|(_, p)| p.is_file()) {
        return Err(Error::InvalidArgument(format!(
            "{} holds none of lh.white, rh.white, lh.pial, rh.pial (nor does its surf/ folder)",
            dir.display()
        )));
    }
    let read: Vec<Result<TriangleMesh>> = paths
        .par_iter()
        .map(|(_, path)| {
            if !path.is_file() {
                return Err(Error::InvalidArgument(format!(
                    "{} not found",
                    path.display()
                )));
            }
            crate::mesh_io::read_mesh(path)
        })
        .collect();
    if read.iter().any(|r| matches!(r, Err(Error::Cancelled))) {
        return Err(Error::Cancelled);
    }
    let inputs: Vec<(&str, Readable)> = paths
        .iter()
        .zip(&read)
        .map(|((name, _), mesh)| (*name, mesh.as_ref().map_err(|e| e.to_string())))
        .collect();
    describe_all(&inputs, options)
}

/// A mesh, or why it could not be read.
type Readable<'a> = std::result::Result<&'a TriangleMesh, String>;

/// Describes every input; an input that could not be read becomes its failed row.
fn describe_all(inputs: &[(&str, Readable)], options: &ShapeDnaOptions) -> Result<Vec<Descriptor>> {
    if options.k == 0 {
        return Err(Error::InvalidArgument(
            "k must be ≥ 1 eigenvalue per surface".into(),
        ));
    }
    for (i, (name, _)) in inputs.iter().enumerate() {
        if inputs[..i].iter().any(|(other, _)| other == name) {
            return Err(Error::InvalidArgument(format!(
                "surface {name} is listed twice"
            )));
        }
    }
    let counter = Counter::new(inputs.len());
    let rows = context::stage("surfaces", 0.0, 1.0, || {
        inputs
            .par_iter()
            .map(|(name, mesh)| {
                if counter.cancelled() {
                    return Err(Error::Cancelled);
                }
                let found = match mesh {
                    Ok(mesh) => context::quietly(|| describe_mesh(name, mesh, options)),
                    Err(cause) => Err(Error::InvalidArgument(cause.clone())),
                };
                counter.add(1);
                super::row_or_failure(name, &[], options.k, found)
            })
            .collect::<Result<Vec<Descriptor>>>()
    })?;
    context::check()?;
    Ok(rows)
}

fn describe_mesh(name: &str, mesh: &TriangleMesh, options: &ShapeDnaOptions) -> Result<Descriptor> {
    let n = mesh.vertex_count();
    if n < options.k {
        return Err(Error::InvalidArgument(format!(
            "{} eigenvalues asked of a mesh of {n} vertices: too small",
            options.k
        )));
    }
    let fem = LinearFem::new(mesh)?;
    let pairs = fem_eigenpairs(&fem, options.mass, options.k, &options.eigen)?;
    let volume = if mesh.topology().is_closed_manifold() {
        mesh.signed_volume().abs()
    } else {
        f64::NAN
    };
    Ok(Descriptor {
        name: name.to_string(),
        labels: Vec::new(),
        voxels: 0,
        components: mesh_components(mesh),
        surfels: n,
        area: mesh.area(),
        volume,
        eigenvalues: pairs.values().to_vec(),
        eigenpairs: options.eigenvectors.then_some(pairs),
        error: None,
    })
}

/// Connected pieces of the mesh (vertices joined by triangle edges; unreferenced vertices
/// not counted). Union–find, `O(F α(V))`.
fn mesh_components(mesh: &TriangleMesh) -> usize {
    let n = mesh.vertex_count();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            let up = parent[parent[v as usize] as usize];
            parent[v as usize] = up;
            v = up;
        }
        v
    }
    let mut used = vec![false; n];
    for t in mesh.triangles() {
        for &v in t {
            used[v as usize] = true;
        }
        for (a, b) in [(t[0], t[1]), (t[1], t[2])] {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    (0..n as u32)
        .filter(|&v| used[v as usize] && root(&mut parent, v) == v)
        .count()
}
