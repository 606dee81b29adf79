//! The cotangent Laplacian of a triangle mesh, paper eq. 4.

use super::stiffness::{stiffness_form_methods, StiffnessForm};
use super::{CsrMatrix, LaplaceOperator};
use crate::dual_mesh::DualMesh;
use crate::error::{Error, Result};
use crate::mesh::{TriangleGeometry, VertexArea};
use rayon::prelude::*;

/// `(L u)_w = 1/(2A_w) Σ_{p ∈ link(w)} (cot α_wp + cot β_wp)(u_p − u_w)`.
///
/// Sparse (vertex + its neighbours), `L·1 = 0`, weights `A_w`: `diag(A)·L` is the symmetric
/// stiffness matrix `W` with `W_wp = ½(cot α + cot β)` — libigl's `cotmatrix`, half of CGAL 5.5's
/// `cotangent_weight` sum. Off-diagonals are negative across edges whose opposite angles sum to
/// more than π (no POS). Assembly `O(F log F)`, application `O(nnz)`.
#[derive(Clone, Debug)]
pub struct Cotan {
    /// Off-diagonal stiffness `W_wp` (symmetric, no diagonal entries) and the areas `A_w`.
    form: StiffnessForm,
    area_kind: VertexArea,
}

impl Cotan {
    /// The cotan Laplacian of the dual mesh.
    pub fn from_dual_mesh(mesh: &DualMesh, area: VertexArea) -> Result<Cotan> {
        Cotan::new(mesh.positions(), mesh.triangles(), area)
    }

    /// The cotan Laplacian of any triangle mesh; degenerate (zero-area) triangles and isolated
    /// vertices are errors.
    ///
    /// Assembly is `O(F)`: per-triangle cotangents and corner areas in parallel (beside a
    /// counting sort of the corners by vertex), then each row gathered from its incident
    /// triangles (in triangle order, so the sums are deterministic) and merged, in parallel
    /// blocks of rows. The result equals [`Cotan::new_reference`]'s bit for bit.
    pub fn new(positions: &[[f64; 3]], triangles: &[[u32; 3]], area: VertexArea) -> Result<Cotan> {
        let (stiffness, areas) = assemble_by_rows(positions, triangles, area)?;
        Cotan::finish(stiffness, areas, area)
    }

    /// The same operator assembled the straightforward way: triplets, a global sort, duplicates
    /// summed (`O(F log F)`). Kept as the reference the fast assembly is tested and benchmarked
    /// against.
    pub fn new_reference(
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        area: VertexArea,
    ) -> Result<Cotan> {
        check_indices(positions.len(), triangles)?;
        let geometry = triangle_geometry(positions, triangles, area)?;
        let (stiffness, areas) = assemble_by_triplets(positions.len(), triangles, &geometry)?;
        Cotan::finish(stiffness, areas, area)
    }

    fn finish(stiffness: CsrMatrix, areas: Vec<f64>, area_kind: VertexArea) -> Result<Cotan> {
        Ok(Cotan {
            form: StiffnessForm::new(stiffness, areas)?,
            area_kind,
        })
    }

    /// The symmetric stiffness `W` (off-diagonal `½(cot α + cot β)`), as stored.
    pub fn stiffness(&self) -> &CsrMatrix {
        &self.form.stiffness
    }
}

fn degenerate(i: usize, triangles: &[[u32; 3]]) -> Error {
    Error::InvalidArgument(format!("triangle {i} {:?} is degenerate", triangles[i]))
}

pub(crate) fn check_indices(n: usize, triangles: &[[u32; 3]]) -> Result<()> {
    if n > u32::MAX as usize {
        return Err(Error::TooLarge(format!("{n} vertices exceed u32 indices")));
    }
    if let Some(t) = triangles
        .par_iter()
        .find_any(|t| t.iter().any(|&v| v as usize >= n))
    {
        return Err(Error::InvalidArgument(format!(
            "triangle {t:?} out of range for {n} vertices"
        )));
    }
    Ok(())
}

/// Per-triangle geometry (indices must have been checked); degenerate triangles are errors.
fn triangle_geometry(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    area: VertexArea,
) -> Result<Vec<TriangleGeometry>> {
    let geometry: Vec<TriangleGeometry> = triangles
        .par_iter()
        .map(|t| {
            let p = [
                positions[t[0] as usize],
                positions[t[1] as usize],
                positions[t[2] as usize],
            ];
            TriangleGeometry {
                vertices: *t,
                ..TriangleGeometry::of(p, area)
            }
        })
        .collect();
    // Repeated vertices make a zero cross product, hence non-finite cotangents.
    if let Some(i) = geometry.par_iter().position_any(|g| !g.is_valid()) {
        return Err(degenerate(i, triangles));
    }
    Ok(geometry)
}

/// The reference assembly: triplets, global sort, duplicates summed.
fn assemble_by_triplets(
    n: usize,
    triangles: &[[u32; 3]],
    geometry: &[TriangleGeometry],
) -> Result<(CsrMatrix, Vec<f64>)> {
    let mut trip = Vec::with_capacity(6 * triangles.len());
    let mut areas = vec![0.0; n];
    for (t, g) in triangles.iter().zip(geometry) {
        for k in 0..3 {
            // The angle at corner k opposes edge (k+1, k+2).
            let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            let w = 0.5 * g.cots[k];
            trip.push((i, j, w));
            trip.push((j, i, w));
            areas[t[k] as usize] += g.corner_areas[k];
        }
    }
    Ok((CsrMatrix::from_triplets(n, trip)?, areas))
}

/// Rows per parallel block of the row assembly.
const ROW_BLOCK: usize = 2048;

/// Rows up to this many distinct neighbours merge by linear search; longer ones (fans around
/// pathological vertices) by sorting.
const LINEAR_MERGE: usize = 32;

/// Row `i` of the stiffness from its incident corners (in triangle order): the `(column, ½cot)`
/// pairs with equal columns summed in triangle order, sorted by column, into `row`; returns the
/// vertex area.
#[inline]
fn gather_row(corners: &[u32], geometry: &[TriangleGeometry], row: &mut Vec<(u32, f64)>) -> f64 {
    row.clear();
    let mut area = 0.0;
    let add = |row: &mut Vec<(u32, f64)>, j: u32, w: f64| {
        if row.len() <= LINEAR_MERGE {
            if let Some(e) = row.iter_mut().find(|e| e.0 == j) {
                e.1 += w;
                return;
            }
        }
        row.push((j, w));
    };
    for &c in corners {
        let (f, k) = (c as usize / 3, c as usize % 3);
        let g = &geometry[f];
        let t = &g.vertices;
        let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
        // Edge (k, k1) opposes corner k2; edge (k, k2) opposes corner k1.
        add(row, t[k1], 0.5 * g.cots[k2]);
        add(row, t[k2], 0.5 * g.cots[k1]);
        area += g.corner_areas[k];
    }
    if row.len() <= LINEAR_MERGE {
        for a in 1..row.len() {
            let mut b = a;
            while b > 0 && row[b - 1].0 > row[b].0 {
                row.swap(b - 1, b);
                b -= 1;
            }
        }
        return area;
    }
    // A long row may hold repeated columns past the linear-merge prefix: sort stably (keeps
    // triangle order within a column) and merge.
    row.sort_by_key(|e| e.0);
    let mut merged = 0;
    for r in 0..row.len() {
        if merged > 0 && row[merged - 1].0 == row[r].0 {
            row[merged - 1].1 += row[r].1;
        } else {
            row[merged] = row[r];
            merged += 1;
        }
    }
    row.truncate(merged);
    area
}

/// Vertex → incident corners (`triangle id · 3 + corner`), in triangle order, by a counting
/// sort: `(row pointers, corners)`. `O(n + F)`; indices must have been checked.
fn corners_by_vertex(n: usize, triangles: &[[u32; 3]]) -> (Vec<usize>, Vec<u32>) {
    let mut corner_ptr = vec![0usize; n + 1];
    for t in triangles {
        for &v in t {
            corner_ptr[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        corner_ptr[i + 1] += corner_ptr[i];
    }
    let mut corners = vec![0u32; 3 * triangles.len()];
    // corner_ptr[i] serves as row i's cursor, then is shifted back.
    for (f, t) in triangles.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            let c = &mut corner_ptr[v as usize];
            corners[*c] = (3 * f + k) as u32;
            *c += 1;
        }
    }
    for i in (1..=n).rev() {
        corner_ptr[i] = corner_ptr[i - 1];
    }
    corner_ptr[0] = 0;
    (corner_ptr, corners)
}

/// The fast assembly: corners counting-sorted by vertex, rows gathered and merged in parallel.
///
/// On a closed manifold every vertex has as many neighbours as incident triangles, so the
/// final CSR layout is the corner layout and each block writes its rows in place; any other
/// mesh (borders, non-manifold spots) takes the general path, which concatenates block outputs.
fn assemble_by_rows(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    area: VertexArea,
) -> Result<(CsrMatrix, Vec<f64>)> {
    let n = positions.len();
    check_indices(n, triangles)?;
    // The counting sort is sequential and independent of the geometry: run them side by side.
    let (geometry, (corner_ptr, corners)) = rayon::join(
        || triangle_geometry(positions, triangles, area),
        || corners_by_vertex(n, triangles),
    );
    let geometry = geometry?;
    let geometry = geometry.as_slice();
    let nnz = corners.len();
    let mut cols = vec![0u32; nnz];
    let mut vals = vec![0.0f64; nnz];
    let mut areas = vec![0.0f64; n];
    // Split the outputs into one disjoint piece per block of rows.
    let mut pieces = Vec::with_capacity(n.div_ceil(ROW_BLOCK));
    {
        let (mut c_rest, mut v_rest, mut a_rest) = (
            cols.as_mut_slice(),
            vals.as_mut_slice(),
            areas.as_mut_slice(),
        );
        for start in (0..n).step_by(ROW_BLOCK) {
            let end = (start + ROW_BLOCK).min(n);
            let len = corner_ptr[end] - corner_ptr[start];
            let (c, cr) = std::mem::take(&mut c_rest).split_at_mut(len);
            let (v, vr) = std::mem::take(&mut v_rest).split_at_mut(len);
            let (a, ar) = std::mem::take(&mut a_rest).split_at_mut(end - start);
            (c_rest, v_rest, a_rest) = (cr, vr, ar);
            pieces.push((start..end, c, v, a));
        }
    }
    let closed_manifold = pieces.into_par_iter().all(|(rows, c, v, a)| {
        let base = corner_ptr[rows.start];
        let mut row = Vec::with_capacity(32);
        for (local, i) in rows.enumerate() {
            let (lo, hi) = (corner_ptr[i], corner_ptr[i + 1]);
            a[local] = gather_row(&corners[lo..hi], geometry, &mut row);
            if row.len() != hi - lo {
                return false;
            }
            for (k, &(j, w)) in row.iter().enumerate() {
                c[lo - base + k] = j;
                v[lo - base + k] = w;
            }
        }
        true
    });
    if closed_manifold {
        let stiffness = CsrMatrix {
            n,
            row_ptr: corner_ptr,
            cols,
            vals,
        };
        return Ok((stiffness, areas));
    }
    // General path: rows of any length, block outputs concatenated (areas again too: the first
    // pass stops early).
    type Block = (Vec<u32>, Vec<f64>, Vec<usize>, Vec<f64>);
    let blocks: Vec<Block> = (0..n.div_ceil(ROW_BLOCK))
        .into_par_iter()
        .map(|b| {
            let rows = b * ROW_BLOCK..((b + 1) * ROW_BLOCK).min(n);
            let (mut c, mut v) = (Vec::new(), Vec::new());
            let (mut counts, mut a) = (
                Vec::with_capacity(rows.len()),
                Vec::with_capacity(rows.len()),
            );
            let mut row = Vec::with_capacity(32);
            for i in rows {
                let (lo, hi) = (corner_ptr[i], corner_ptr[i + 1]);
                a.push(gather_row(&corners[lo..hi], geometry, &mut row));
                counts.push(row.len());
                c.extend(row.iter().map(|e| e.0));
                v.extend(row.iter().map(|e| e.1));
            }
            (c, v, counts, a)
        })
        .collect();
    let mut row_ptr = Vec::with_capacity(n + 1);
    row_ptr.push(0usize);
    cols.clear();
    vals.clear();
    areas.clear();
    for (c, v, counts, a) in blocks {
        cols.extend_from_slice(&c);
        vals.extend_from_slice(&v);
        areas.extend_from_slice(&a);
        for k in counts {
            row_ptr.push(row_ptr[row_ptr.len() - 1] + k);
        }
    }
    let stiffness = CsrMatrix {
        n,
        row_ptr,
        cols,
        vals,
    };
    Ok((stiffness, areas))
}

impl LaplaceOperator for Cotan {
    stiffness_form_methods!();

    fn name(&self) -> &str {
        "cotan"
    }

    fn parameters(&self) -> String {
        match self.area_kind {
            VertexArea::Barycentric => "area=barycentric".into(),
            VertexArea::MixedVoronoi => "area=mixed-voronoi".into(),
        }
    }

    fn weights(&self) -> &[f64] {
        &self.form.row_scale
    }
}
