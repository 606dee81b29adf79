//! The cotan Laplacian of the intrinsic Delaunay triangulation (the paper's Table 1, row
//! INTRINSIC DEL [2]; Bobenko & Springborn 2007).

use super::stiffness::{stiffness_form_methods, StiffnessForm};
use super::{CsrMatrix, LaplaceOperator};
use crate::dual_mesh::DualMesh;
use crate::error::{Error, Result};
use crate::numeric::vec3::{norm, sub};
use std::collections::{HashMap, VecDeque};

/// An edge is flipped when the cotangents opposite to it sum below `−DELAUNAY_EPS`
/// (dimensionless). Digital surfaces' dual meshes are full of co-circular quads (cotangent sum 0
/// in exact arithmetic, ±1e-16 after rounding); the margin keeps the flip loop from cycling on
/// them.
pub(crate) const DELAUNAY_EPS: f64 = 1e-10;

/// No halfedge (a border edge's missing twin).
const NONE: u32 = u32::MAX;

/// `(L u)_i = (1/A_i)·Σ_j ½(cot α_ij + cot β_ij)(u_j − u_i)` on the *intrinsic Delaunay
/// triangulation* of a triangle mesh: the same surface (the same metric: edge lengths, flat
/// triangles), re-triangulated by edge flips until every interior edge is locally Delaunay
/// (opposite angles summing to at most π). The flips change only the connectivity and the edge
/// lengths (each new length comes from laying the two triangles out in the plane), never the
/// geometry, and terminate (Bobenko–Springborn). `α_ij`, `β_ij` are the intrinsic angles
/// opposite the edge, `A_i` one third of the intrinsic triangles' areas around `i` (their sum is
/// the mesh's area).
///
/// Symmetric in the `A`-inner product (`diag(A)·L` is the cotan stiffness), local (an
/// intrinsic edge joins vertices that are close on the surface, though not always neighbours in
/// the input mesh), `L·1 = 0`, **positive**: every interior weight is ≥ 0 by the Delaunay
/// property — weights in `[−DELAUNAY_EPS/2, 0)`, left by the flip margin on co-circular quads,
/// are set to 0 — hence `−diag(A)·L` is **PSD**. Border edges keep their single cotangent. The
/// Laplacian of a Delaunay triangulation does not depend on how co-circular ties are broken, so
/// the operator is unique. Needs an oriented, edge-manifold mesh (borders allowed). Flips are
/// typically a fraction of the edges; each is `O(1)`.
#[derive(Clone, Debug)]
pub struct IntrinsicDelaunay {
    form: StiffnessForm,
    flips: usize,
}

/// A triangulation by face-vertex lists and halfedges: halfedge `3f + k` runs from
/// `vertices[f][k]` to `vertices[f][(k + 1) % 3]`, has length `lengths[f][k]` and twin `twins`.
struct IntrinsicTriangulation {
    vertices: Vec<[u32; 3]>,
    lengths: Vec<[f64; 3]>,
    twins: Vec<u32>,
}

/// The area of a triangle with side lengths `a`, `b`, `c` (Kahan's stable Heron formula); 0 or
/// NaN when they violate the triangle inequality.
fn triangle_area(a: f64, b: f64, c: f64) -> f64 {
    let mut s = [a, b, c];
    s.sort_by(|x, y| y.total_cmp(x));
    let [a, b, c] = s;
    0.25 * ((a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))).sqrt()
}

/// The cotangent of the angle opposite side `opposite` in the triangle with the other sides
/// `b`, `c`.
fn opposite_cotangent(opposite: f64, b: f64, c: f64) -> f64 {
    (b * b + c * c - opposite * opposite) / (4.0 * triangle_area(opposite, b, c))
}

impl IntrinsicTriangulation {
    fn new(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<IntrinsicTriangulation> {
        super::check_triangle_indices(positions.len(), triangles)?;
        let mut by_edge: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * triangles.len());
        let mut lengths = Vec::with_capacity(triangles.len());
        for (f, t) in triangles.iter().enumerate() {
            let mut l = [0.0; 3];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                l[k] = norm(sub(positions[b as usize], positions[a as usize]));
                if by_edge.insert((a, b), (3 * f + k) as u32).is_some() {
                    return Err(Error::InvalidArgument(format!(
                        "edge ({a}, {b}) is used twice in the same direction: the intrinsic \
                         Delaunay Laplacian needs an oriented edge-manifold mesh (voxelize it \
                         first)"
                    )));
                }
            }
            let area = triangle_area(l[0], l[1], l[2]);
            if area.is_nan() || area <= 0.0 {
                return Err(Error::InvalidArgument(format!(
                    "triangle {f} {t:?} is degenerate"
                )));
            }
            lengths.push(l);
        }
        let mut twins = vec![NONE; 3 * triangles.len()];
        for (&(a, b), &he) in &by_edge {
            if let Some(&tw) = by_edge.get(&(b, a)) {
                twins[he as usize] = tw;
            }
        }
        Ok(IntrinsicTriangulation {
            vertices: triangles.to_vec(),
            lengths,
            twins,
        })
    }

    fn length(&self, he: u32) -> f64 {
        self.lengths[he as usize / 3][he as usize % 3]
    }

    /// The cotangent of the angle opposite halfedge `he` in its triangle.
    fn cotangent(&self, he: u32) -> f64 {
        let (f, k) = (he as usize / 3, he as usize % 3);
        let l = self.lengths[f];
        opposite_cotangent(l[k], l[(k + 1) % 3], l[(k + 2) % 3])
    }

    /// Whether the interior edge of `he` must be flipped.
    fn needs_flip(&self, he: u32) -> bool {
        let tw = self.twins[he as usize];
        tw != NONE && he / 3 != tw / 3 && self.cotangent(he) + self.cotangent(tw) < -DELAUNAY_EPS
    }

    /// Flips the edge of `he` (interior, between two distinct triangles) and returns the four
    /// halfedges around the new edge. Triangles `(a, b, c)` (with `he = a→b`) and `(b, a, d)`
    /// become `(d, b, c)` and `(c, a, d)`; the new edge `c–d` gets its length from the two
    /// triangles laid out in the plane on either side of `a–b`.
    fn flip(&mut self, he: u32) -> [u32; 4] {
        let tw = self.twins[he as usize];
        let (f0, k0) = (he as usize / 3, he as usize % 3);
        let (f1, k1) = (tw as usize / 3, tw as usize % 3);
        let (a, b, c) = (
            self.vertices[f0][k0],
            self.vertices[f0][(k0 + 1) % 3],
            self.vertices[f0][(k0 + 2) % 3],
        );
        let d = self.vertices[f1][(k1 + 2) % 3];
        let old = [
            (3 * f0 + (k0 + 1) % 3) as u32, // b→c
            (3 * f0 + (k0 + 2) % 3) as u32, // c→a
            (3 * f1 + (k1 + 1) % 3) as u32, // a→d
            (3 * f1 + (k1 + 2) % 3) as u32, // d→b
        ];
        let (l_ab, l_bc, l_ca, l_ad, l_db) = (
            self.length(he),
            self.length(old[0]),
            self.length(old[1]),
            self.length(old[2]),
            self.length(old[3]),
        );
        // a = (0, 0), b = (l_ab, 0), c above the axis, d below.
        let cx = (l_ab * l_ab + l_ca * l_ca - l_bc * l_bc) / (2.0 * l_ab);
        let cy = (l_ca * l_ca - cx * cx).max(0.0).sqrt();
        let dx = (l_ab * l_ab + l_ad * l_ad - l_db * l_db) / (2.0 * l_ab);
        let dy = -(l_ad * l_ad - dx * dx).max(0.0).sqrt();
        let l_cd = (cx - dx).hypot(cy - dy);
        // New halfedge ids of the four outer ones: d→b, b→c in f0; c→a, a→d in f1; c→d = f0·3+2
        // and d→c = f1·3+2.
        let new = [
            (3 * f0 + 1) as u32,
            (3 * f1) as u32,
            (3 * f1 + 1) as u32,
            (3 * f0) as u32,
        ];
        let remap = |h: u32| old.iter().position(|&o| o == h).map_or(h, |i| new[i]);
        let outer_twins = old.map(|h| {
            let t = self.twins[h as usize];
            if t == NONE {
                NONE
            } else {
                remap(t)
            }
        });
        self.vertices[f0] = [d, b, c];
        self.lengths[f0] = [l_db, l_bc, l_cd];
        self.vertices[f1] = [c, a, d];
        self.lengths[f1] = [l_ca, l_ad, l_cd];
        self.twins[3 * f0 + 2] = (3 * f1 + 2) as u32;
        self.twins[3 * f1 + 2] = (3 * f0 + 2) as u32;
        for i in 0..4 {
            self.twins[new[i] as usize] = outer_twins[i];
            let t = outer_twins[i];
            if t != NONE && t as usize / 3 != f0 && t as usize / 3 != f1 {
                self.twins[t as usize] = new[i];
            }
        }
        new
    }

    /// Flips until every interior edge is locally Delaunay; returns the number of flips.
    fn make_delaunay(&mut self) -> Result<usize> {
        let halfedges = self.twins.len();
        let mut queued = vec![false; halfedges];
        let mut queue: VecDeque<u32> = VecDeque::with_capacity(halfedges / 2);
        for he in 0..halfedges as u32 {
            let tw = self.twins[he as usize];
            if tw != NONE && he < tw {
                queue.push_back(he);
                queued[he as usize] = true;
                queued[tw as usize] = true;
            }
        }
        let mut flips = 0usize;
        // Flips terminate in exact arithmetic; the cap turns a rounding cycle into an error.
        let cap = 100 * halfedges + 1000;
        while let Some(he) = queue.pop_front() {
            let tw = self.twins[he as usize];
            queued[he as usize] = false;
            if tw != NONE {
                queued[tw as usize] = false;
            }
            if !self.needs_flip(he) {
                continue;
            }
            if flips == cap {
                return Err(Error::NotConverged(format!(
                    "intrinsic Delaunay flips did not terminate after {flips} flips"
                )));
            }
            flips += 1;
            for h in self.flip(he) {
                let t = self.twins[h as usize];
                if t != NONE && !queued[h as usize] {
                    queue.push_back(h);
                    queued[h as usize] = true;
                    queued[t as usize] = true;
                }
            }
        }
        Ok(flips)
    }

    /// The cotan stiffness (off-diagonal, symmetric) and the barycentric vertex areas.
    fn cotan_form(&self, n: usize) -> Result<StiffnessForm> {
        let mut triplets = Vec::with_capacity(2 * self.twins.len());
        let mut areas = vec![0.0; n];
        for (he, &tw) in self.twins.iter().enumerate() {
            let he = he as u32;
            if tw != NONE && tw < he {
                continue;
            }
            let mut w = 0.5 * self.cotangent(he);
            if tw != NONE {
                w += 0.5 * self.cotangent(tw);
                if (-0.5 * DELAUNAY_EPS..0.0).contains(&w) {
                    w = 0.0;
                }
            }
            let (f, k) = (he as usize / 3, he as usize % 3);
            let (i, j) = (self.vertices[f][k], self.vertices[f][(k + 1) % 3]);
            if i != j && w != 0.0 {
                triplets.push((i, j, w));
                triplets.push((j, i, w));
            }
        }
        for (t, l) in self.vertices.iter().zip(&self.lengths) {
            let third = triangle_area(l[0], l[1], l[2]) / 3.0;
            for &v in t {
                areas[v as usize] += third;
            }
        }
        StiffnessForm::new(CsrMatrix::from_triplets(n, triplets)?, areas)
    }
}

impl IntrinsicDelaunay {
    /// The intrinsic Delaunay Laplacian of the dual mesh.
    pub fn from_dual_mesh(mesh: &DualMesh) -> Result<IntrinsicDelaunay> {
        IntrinsicDelaunay::new(mesh.positions(), mesh.triangles())
    }

    /// The intrinsic Delaunay Laplacian of a triangle mesh (positions in length units):
    /// oriented and edge-manifold (an edge used twice in one direction is an error), no
    /// degenerate triangle, every vertex in a triangle.
    pub fn new(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<IntrinsicDelaunay> {
        let mut tri = IntrinsicTriangulation::new(positions, triangles)?;
        let flips = tri.make_delaunay()?;
        Ok(IntrinsicDelaunay {
            form: tri.cotan_form(positions.len())?,
            flips,
        })
    }

    /// The number of edge flips the triangulation took.
    pub fn flips(&self) -> usize {
        self.flips
    }

    /// The symmetric stiffness `W_ij = ½(cot α + cot β)` of the intrinsic triangulation (no
    /// diagonal; parallel intrinsic edges between the same two vertices summed).
    pub fn stiffness(&self) -> &CsrMatrix {
        &self.form.stiffness
    }
}

impl LaplaceOperator for IntrinsicDelaunay {
    stiffness_form_methods!();

    fn name(&self) -> &str {
        "intrinsic-delaunay"
    }

    fn parameters(&self) -> String {
        format!("flips={}", self.flips)
    }

    fn weights(&self) -> &[f64] {
        &self.form.row_scale
    }
}
