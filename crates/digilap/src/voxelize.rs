//! Robust voxelization of any triangle mesh by the generalized winding number.
//!
//! **Rule.** The winding number of a point `q` is `w(q) = Σ_f Ω_f(q) / 4π`, the signed solid
//! angles of the triangles seen from `q` (Jacobson et al. 2013). A voxel is inside when
//! `s·w(h·p) ≥ ½` at its centre, where `s = ±1` is the sign of the mesh's signed volume, so that
//! a consistently inward-oriented mesh voxelizes like its outward twin. For a closed,
//! consistently oriented mesh `w` is the integer number of times the surface wraps around `q`
//! (1 inside, 0 outside, the exact ray parity for a surface without self-intersections); holes,
//! flipped or duplicated faces and self-intersections move `w` smoothly, so the ½ level set
//! closes holes along the minimal-ish surface spanning them and ignores stray faces.
//!
//! **Speed.** `w` is evaluated by a bounding-volume hierarchy over the triangles with a
//! far-field expansion (Barill et al. 2018, "fast winding numbers"): a node seen from farther
//! than `β = 1.5` times its radius contributes its moments `∫n`, `∫n⊗δ` and `∫n⊗δ⊗δ` (the
//! Taylor expansion of the solid-angle kernel to third order; measured within `2.6·10⁻²` of the
//! exact sum anywhere, far below the ½ margin of a closed mesh's integer values); nearer nodes
//! are opened, leaves (8 triangles) summed exactly. The volume is processed in blocks of `4³`
//! voxels: a block that no triangle reaches (bounding box and plane test) is filled from the
//! winding numbers at its eight corners when all agree with a margin of 0.2 (`w` is harmonic,
//! hence smooth, away from the surface); other blocks are refined once into `2³` sub-blocks
//! decided the same way, and only the voxels of reached sub-blocks are evaluated one by one.
//! `O(F log F)` to build, about `O((A/h² + V/64) log F)` evaluations for a surface of area `A`
//! in a box of `V` voxels. The fill is a heuristic only where a block's corners agree but its
//! interior does not, which a harmonic function without a surface inside the block cannot do by
//! more than its variation between corners.
//!
//! [`voxelize_brute_force`] evaluates the exact sum over all triangles at every voxel: the
//! reference the fast path is tested and benchmarked against.

use crate::digitize::lattice_point;
use crate::error::{Error, Result};
use crate::mesh::TriangleMesh;
use crate::numeric::vec3::{cross, dot, norm, sub};
use crate::volume::Volume;
use rayon::prelude::*;

#[cfg(test)]
mod tests;

/// How the voxel grid of a mesh is chosen: the voxel size `h` (length units) or the number of
/// voxels along the bounding box's longest side. The box is the mesh's bounding box on the
/// lattice `h·Z³`, grown by `MARGIN` voxels on every side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeshGrid {
    /// `h = longest side / n` (n ≥ 1).
    Resolution(usize),
    /// An explicit voxel size `h > 0`.
    Step(f64),
}

impl Default for MeshGrid {
    /// 256 voxels along the longest side.
    fn default() -> MeshGrid {
        MeshGrid::Resolution(256)
    }
}

/// Outside voxels added around the mesh's bounding box on every side.
pub(crate) const MARGIN: i64 = 2;

/// Opening criterion of the far-field expansion: a node is expanded when the query is within
/// `BETA` times its radius.
const BETA: f64 = 1.5;
/// Triangles per BVH leaf.
const LEAF: usize = 8;
/// Block edge (voxels) of the fill-by-corners pass.
const BLOCK: usize = 4;
/// A block is filled from its corners only when all corner values are this far from ½.
const CORNER_MARGIN: f64 = 0.2;

#[derive(Clone, Copy, Debug)]
struct Node {
    /// Children (inner node) or `[first, end)` triangle range (leaf).
    a: u32,
    b: u32,
    leaf: bool,
    /// Expansion centre (area-weighted centroid), radius of the ball around it holding the node.
    center: [f64; 3],
    radius: f64,
    /// `Σ N_t` (vector areas, ½ (b−a)×(c−a)).
    dipole: [f64; 3],
    /// `Σ N_t ⊗ (c_t − center)` (row: normal component, column: offset component).
    quadrupole: [[f64; 3]; 3],
    /// `Σ_t n_t ⊗ ∫_t δ ⊗ δ dA`, `δ = x − center` (normal, offset, offset).
    octupole: [[[f64; 3]; 3]; 3],
}

/// The generalized winding number of a triangle mesh, with a fast hierarchical evaluation.
#[derive(Clone, Debug)]
pub struct WindingNumber {
    /// Triangle corners, in BVH order.
    triangles: Vec<[[f64; 3]; 3]>,
    nodes: Vec<Node>,
}

/// Signed solid angle of triangle `t` seen from `q`, over 4π (Van Oosterom & Strackee).
#[inline]
fn triangle_winding(t: &[[f64; 3]; 3], q: [f64; 3]) -> f64 {
    let (a, b, c) = (sub(t[0], q), sub(t[1], q), sub(t[2], q));
    let (la, lb, lc) = (norm(a), norm(b), norm(c));
    let det = dot(a, cross(b, c));
    let den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    // atan2(0, 0) = 0 when q is a corner.
    det.atan2(den) / (2.0 * std::f64::consts::PI)
}

impl WindingNumber {
    /// Builds the hierarchy over the mesh's triangles. `O(F log F)`.
    pub fn new(mesh: &TriangleMesh) -> WindingNumber {
        let mut triangles: Vec<[[f64; 3]; 3]> = (0..mesh.triangle_count())
            .map(|f| mesh.corners(f))
            .collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF + 1);
        if !triangles.is_empty() {
            let n = triangles.len();
            build(&mut triangles, 0, n, &mut nodes);
        }
        WindingNumber { triangles, nodes }
    }

    /// The winding number at `q` by exact summation over all triangles (`O(F)`).
    pub fn exact(&self, q: [f64; 3]) -> f64 {
        self.triangles.iter().map(|t| triangle_winding(t, q)).sum()
    }

    /// The winding number at `q` through the hierarchy (`O(log F)` typical). Within about
    /// `10⁻³` of [`exact`](Self::exact) away from the surface; exact contributions from the
    /// triangles near `q`.
    pub fn at(&self, q: [f64; 3]) -> f64 {
        if self.nodes.is_empty() {
            return 0.0;
        }
        let mut stack = [0u32; 64];
        let mut top = 1;
        let mut w = 0.0;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let r = sub(node.center, q);
            let d2 = dot(r, r);
            if d2 > (BETA * node.radius) * (BETA * node.radius) {
                // Far field of (x − q)·n/|x − q|³ around the centre: g(P)·N + Σ ∂g_i/∂x_j M_ij.
                let d = d2.sqrt();
                let inv3 = 1.0 / (d2 * d);
                let m = &node.quadrupole;
                let trace = m[0][0] + m[1][1] + m[2][2];
                let mut rmr = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        rmr += r[i] * m[i][j] * r[j];
                    }
                }
                // Third order: ½ Σ ∂²g_i/∂x_j∂x_k T_ijk, T symmetric in (j, k).
                let t = &node.octupole;
                let (mut t_iik, mut r_tr, mut rrr) = (0.0, 0.0, 0.0);
                for i in 0..3 {
                    let mut trace_i = 0.0;
                    for j in 0..3 {
                        t_iik += t[i][i][j] * r[j];
                        trace_i += t[i][j][j];
                        for k in 0..3 {
                            rrr += r[i] * r[j] * r[k] * t[i][j][k];
                        }
                    }
                    r_tr += r[i] * trace_i;
                }
                let inv5 = inv3 / d2;
                let third =
                    0.5 * (-6.0 * inv5 * t_iik - 3.0 * inv5 * r_tr + 15.0 * inv5 * rrr / d2);
                w += (dot(r, node.dipole) * inv3 + trace * inv3 - 3.0 * rmr * inv5 + third)
                    / (4.0 * std::f64::consts::PI);
            } else if node.leaf {
                for t in &self.triangles[node.a as usize..node.b as usize] {
                    w += triangle_winding(t, q);
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.a;
                stack[top + 1] = node.b;
                top += 2;
            } else {
                // Deeper than the stack (a degenerate hierarchy): sum the subtree exactly.
                w += self.subtree_exact(stack[top], q);
            }
        }
        w
    }

    fn subtree_exact(&self, node: u32, q: [f64; 3]) -> f64 {
        let n = &self.nodes[node as usize];
        if n.leaf {
            self.triangles[n.a as usize..n.b as usize]
                .iter()
                .map(|t| triangle_winding(t, q))
                .sum()
        } else {
            self.subtree_exact(n.a, q) + self.subtree_exact(n.b, q)
        }
    }

    /// The triangles' corners, in BVH order.
    fn triangles(&self) -> &[[[f64; 3]; 3]] {
        &self.triangles
    }
}

/// Recursive median split on the longest axis of the centroids' box; returns the node index.
fn build(tris: &mut [[[f64; 3]; 3]], first: usize, end: usize, nodes: &mut Vec<Node>) -> u32 {
    let slice = &mut tris[first..end];
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut clo = [f64::INFINITY; 3];
    let mut chi = [f64::NEG_INFINITY; 3];
    let mut dipole = [0.0; 3];
    let mut weighted = [0.0; 3];
    let mut area_sum = 0.0;
    for t in slice.iter() {
        let c = centroid(t);
        for a in 0..3 {
            for v in t {
                lo[a] = lo[a].min(v[a]);
                hi[a] = hi[a].max(v[a]);
            }
            clo[a] = clo[a].min(c[a]);
            chi[a] = chi[a].max(c[a]);
        }
        let n = vector_area(t);
        let area = norm(n);
        for a in 0..3 {
            dipole[a] += n[a];
            weighted[a] += area * c[a];
        }
        area_sum += area;
    }
    let center = if area_sum > 0.0 {
        weighted.map(|v| v / area_sum)
    } else {
        [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]))
    };
    let mut quadrupole = [[0.0; 3]; 3];
    let mut octupole = [[[0.0; 3]; 3]; 3];
    let mut radius: f64 = 0.0;
    for t in slice.iter() {
        let n = vector_area(t);
        let off = sub(centroid(t), center);
        // ∫_t δ δᵀ dA = (A/12)(Σ_v d_v d_vᵀ + s sᵀ), d_v = v − center, s = Σ_v d_v; with
        // N = A·n the area cancels.
        let d = t.map(|v| sub(v, center));
        let s3 = [0, 1, 2].map(|a| d[0][a] + d[1][a] + d[2][a]);
        for i in 0..3 {
            for j in 0..3 {
                quadrupole[i][j] += n[i] * off[j];
                for k in 0..3 {
                    let second = d.iter().map(|v| v[j] * v[k]).sum::<f64>() + s3[j] * s3[k];
                    octupole[i][j][k] += n[i] * second / 12.0;
                }
            }
        }
        for v in t {
            radius = radius.max(norm(sub(*v, center)));
        }
    }
    let index = nodes.len() as u32;
    nodes.push(Node {
        a: first as u32,
        b: end as u32,
        leaf: true,
        center,
        radius,
        dipole,
        quadrupole,
        octupole,
    });
    if end - first > LEAF {
        let axis = (0..3)
            .max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b])))
            .unwrap_or(0);
        let mid = (end - first) / 2;
        slice.select_nth_unstable_by(mid, |s, t| centroid(s)[axis].total_cmp(&centroid(t)[axis]));
        let left = build(tris, first, first + mid, nodes);
        let right = build(tris, first + mid, end, nodes);
        let node = &mut nodes[index as usize];
        node.a = left;
        node.b = right;
        node.leaf = false;
    }
    index
}

#[inline]
fn centroid(t: &[[f64; 3]; 3]) -> [f64; 3] {
    [0, 1, 2].map(|a| (t[0][a] + t[1][a] + t[2][a]) / 3.0)
}

#[inline]
fn vector_area(t: &[[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(t[1], t[0]), sub(t[2], t[0])).map(|v| 0.5 * v)
}

/// The lattice box and step of a mesh's voxelization: `(h, lattice origin, dims)`.
fn mesh_lattice(mesh: &TriangleMesh, grid: MeshGrid) -> Result<(f64, [i64; 3], [usize; 3])> {
    let (lo, hi) = mesh
        .bounds()
        .ok_or_else(|| Error::InvalidArgument("the mesh has no triangles".into()))?;
    let longest = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    let h = match grid {
        MeshGrid::Step(h) => crate::error::ensure_positive("voxel size h", h)?,
        MeshGrid::Resolution(0) => {
            return Err(Error::InvalidArgument("resolution must be ≥ 1".into()))
        }
        MeshGrid::Resolution(n) => {
            if longest <= 0.0 {
                return Err(Error::InvalidArgument(
                    "the mesh's bounding box is a point: give the voxel size h".into(),
                ));
            }
            longest / n as f64
        }
    };
    if !(h.is_finite() && h > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "voxel size {h} is not usable"
        )));
    }
    let mut origin = [0i64; 3];
    let mut dims = [0usize; 3];
    for a in 0..3 {
        let (l, u) = ((lo[a] / h).floor(), (hi[a] / h).ceil());
        // Far beyond the volume limits: refuse before any integer conversion can overflow.
        if !(l.abs() < 1e12 && u.abs() < 1e12 && u - l < 1e9) {
            return Err(Error::TooLarge(format!(
                "voxel size {h} gives a lattice box of {} voxels along axis {a}",
                u - l
            )));
        }
        origin[a] = l as i64 - MARGIN;
        dims[a] = (u as i64 + MARGIN - origin[a] + 1) as usize;
    }
    crate::volume::checked_voxel_count(dims.map(|d| d as u64))?;
    Ok((h, origin, dims))
}

/// Orientation sign `s`: +1 unless the mesh encloses a negative signed volume.
fn orientation(mesh: &TriangleMesh) -> f64 {
    if mesh.signed_volume() < 0.0 {
        -1.0
    } else {
        1.0
    }
}

fn finish(mesh_h: f64, origin: [i64; 3], dims: [usize; 3], data: Vec<u8>) -> Result<Volume> {
    if !data.contains(&1) {
        return Err(Error::InvalidArgument(format!(
            "the mesh encloses no voxel centre at voxel size {mesh_h} (winding number < ½ \
             everywhere: an open patch, or a finer grid is needed)"
        )));
    }
    Volume::from_binary(dims, origin, mesh_h, data)
}

/// Voxelizes `mesh` by the winding-number rule (module documentation), on the grid `grid`.
/// The volume's voxel `p` (lattice coordinates) is centred at `h·p` in the mesh's coordinates.
/// Parallel, cancellable; fails when no voxel is inside.
pub fn voxelize(mesh: &TriangleMesh, grid: MeshGrid) -> Result<Volume> {
    let (h, origin, dims) = mesh_lattice(mesh, grid)?;
    let winding = crate::context::stage("voxelize: hierarchy", 0.0, 0.05, || {
        WindingNumber::new(mesh)
    });
    let sign = orientation(mesh);
    let [nx, ny, nz] = dims;
    let blocks = [nx, ny, nz].map(|d| d.div_ceil(BLOCK));
    let [bx, by, bz] = blocks;
    // The whole working set, refused at once against the memory budget: the voxels, the block
    // and sub-block flags and the block-corner winding numbers (about 1.3 bytes per voxel).
    let block_count = (bx * by * bz) as u64;
    let corner_count = ((bx + 1) * (by + 1) * (bz + 1)) as u64;
    crate::context::reserve(
        (nx * ny * nz) as u64 + 9 * block_count + 8 * corner_count,
        "the voxelization (voxels, block flags, corner winding numbers)",
    )?;
    let touched = touched_blocks(&winding, h, origin, BLOCK, blocks);
    // Sub-blocks of 2³ voxels (two per block edge, so indices stay in range at the far side).
    let [tx, ty, tz] = blocks.map(|b| 2 * b);
    let touched2 = touched_blocks(&winding, h, origin, 2, [tx, ty, tz]);
    crate::context::check()?;
    // Winding numbers at block corners (local voxel (BLOCK·i, BLOCK·j, BLOCK·k)).
    let (cx, cy) = (bx + 1, by + 1);
    let position = |i: usize, j: usize, k: usize| {
        lattice_point(
            h,
            [
                origin[0] + i as i64,
                origin[1] + j as i64,
                origin[2] + k as i64,
            ],
        )
    };
    let winding = &winding;
    let corners: Vec<f64> = crate::context::stage("voxelize: block corners", 0.05, 0.15, || {
        let progress = crate::context::Counter::new(bz + 1);
        (0..=bz)
            .into_par_iter()
            .flat_map_iter(|k| {
                let go = progress.add(1);
                (0..cx * cy).map(move |ij| {
                    if !go {
                        return 0.0;
                    }
                    let (i, j) = (ij % cx, ij / cx);
                    sign * winding.at(position(BLOCK * i, BLOCK * j, BLOCK * k))
                })
            })
            .collect()
    });
    crate::context::check()?;
    let mut data = crate::context::try_zeroed_bytes(nx * ny * nz)?;
    let layer = nx * ny * BLOCK;
    crate::context::stage("voxelize: winding numbers", 0.15, 1.0, || {
        let progress = crate::context::Counter::new(bz);
        data.par_chunks_mut(layer)
            .enumerate()
            .for_each(|(bk, slab)| {
                if !progress.add(1) {
                    return;
                }
                let corner = |i: usize, j: usize, k: usize| corners[i + cx * (j + cy * k)];
                let eval = |i: usize, j: usize, k: usize| sign * winding.at(position(i, j, k));
                let k0 = bk * BLOCK;
                let kz = slab.len() / (nx * ny);
                for bj in 0..by {
                    for bi in 0..bx {
                        let (i0, j0) = (bi * BLOCK, bj * BLOCK);
                        let (i1, j1) = ((i0 + BLOCK).min(nx), (j0 + BLOCK).min(ny));
                        let corners4 = [0, 1].map(|dk| {
                            [0, 1].map(|dj| [0, 1].map(|di| corner(bi + di, bj + dj, bk + dk)))
                        });
                        let block_touched = touched[bi + bx * (bj + by * bk)];
                        if let Some(v) = decided(block_touched, &corners4) {
                            for dk in 0..kz {
                                for j in j0..j1 {
                                    let row = nx * (j + ny * dk);
                                    slab[row + i0..row + i1].fill(v);
                                }
                            }
                            continue;
                        }
                        // Refine: winding numbers on the 3³ lattice of step 2 in the block
                        // (its 8 corners known), then 2³ sub-blocks filled from their corners
                        // or evaluated voxel by voxel.
                        let mut fine = [[[0.0f64; 3]; 3]; 3];
                        for (c, plane) in fine.iter_mut().enumerate() {
                            for (b, row) in plane.iter_mut().enumerate() {
                                for (a, value) in row.iter_mut().enumerate() {
                                    *value = if a % 2 == 0 && b % 2 == 0 && c % 2 == 0 {
                                        corners4[c / 2][b / 2][a / 2]
                                    } else {
                                        eval(i0 + 2 * a, j0 + 2 * b, k0 + 2 * c)
                                    };
                                }
                            }
                        }
                        for sc in 0..2 {
                            for sb in 0..2 {
                                for sa in 0..2 {
                                    let (fi, fj, fk) = (i0 / 2 + sa, j0 / 2 + sb, k0 / 2 + sc);
                                    let sub_touched = touched2[fi + tx * (fj + ty * fk)];
                                    let sub = [0, 1].map(|dc| {
                                        [0, 1].map(|db| {
                                            [0, 1].map(|da| fine[sc + dc][sb + db][sa + da])
                                        })
                                    });
                                    let fill = decided(sub_touched, &sub);
                                    for dz in 0..2 {
                                        let dk = 2 * sc + dz;
                                        if dk >= kz {
                                            continue;
                                        }
                                        for dy in 0..2 {
                                            let j = j0 + 2 * sb + dy;
                                            if j >= ny {
                                                continue;
                                            }
                                            for dx in 0..2 {
                                                let i = i0 + 2 * sa + dx;
                                                if i >= nx {
                                                    continue;
                                                }
                                                let w = match fill {
                                                    Some(v) => v,
                                                    None if dx + dy + dz == 0 => {
                                                        u8::from(sub[0][0][0] >= 0.5)
                                                    }
                                                    None => u8::from(eval(i, j, k0 + dk) >= 0.5),
                                                };
                                                slab[i + nx * (j + ny * dk)] = w;
                                            }
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            });
    });
    crate::context::check()?;
    finish(h, origin, dims, data)
}

/// The value of a block no triangle reaches whose corner winding numbers all agree (with the
/// margin); `None` when it must be refined.
fn decided(touched: bool, corners: &[[[f64; 2]; 2]; 2]) -> Option<u8> {
    if touched {
        return None;
    }
    let all = corners.iter().flatten().flatten();
    if all.clone().all(|&w| w >= 0.5 + CORNER_MARGIN) {
        Some(1)
    } else if all.clone().all(|&w| w <= 0.5 - CORNER_MARGIN) {
        Some(0)
    } else {
        None
    }
}

/// Marks the blocks some triangle may cross (conservatively): the triangle's bounding box
/// overlaps the block's closed box (corners included) and, for triangles spanning several
/// blocks, its plane passes through the box.
fn touched_blocks(
    winding: &WindingNumber,
    h: f64,
    origin: [i64; 3],
    block: usize,
    blocks: [usize; 3],
) -> Vec<bool> {
    let [bx, by, bz] = blocks;
    let mut touched = vec![false; bx * by * bz];
    let b = block as f64;
    for t in winding.triangles() {
        // Local voxel coordinates (voxel centres at integers).
        let local = t.map(|v| [0, 1, 2].map(|a| v[a] / h - origin[a] as f64));
        let range = |a: usize, n: usize| {
            let lo = local.iter().map(|v| v[a]).fold(f64::INFINITY, f64::min);
            let hi = local.iter().map(|v| v[a]).fold(f64::NEG_INFINITY, f64::max);
            // Block i spans [b·i, b·(i+1)]; a small slack absorbs rounding.
            let first = ((lo - 1e-6) / b).ceil() - 1.0;
            let last = ((hi + 1e-6) / b).floor();
            (first.max(0.0) as usize, (last.max(0.0) as usize).min(n - 1))
        };
        let (x0, x1) = range(0, bx);
        let (y0, y1) = range(1, by);
        let (z0, z1) = range(2, bz);
        let normal = cross(sub(local[1], local[0]), sub(local[2], local[0]));
        let offset = dot(normal, local[0]);
        let small = (x1 - x0) + (y1 - y0) + (z1 - z0) == 0;
        for k in z0..=z1 {
            for j in y0..=y1 {
                for i in x0..=x1 {
                    let cell = i + bx * (j + by * k);
                    if touched[cell] {
                        continue;
                    }
                    // Large triangles: skip blocks their plane does not cross.
                    if !small {
                        let mut below = false;
                        let mut above = false;
                        for c in 0..8 {
                            let p = [
                                b * (i + (c & 1)) as f64,
                                b * (j + ((c >> 1) & 1)) as f64,
                                b * (k + ((c >> 2) & 1)) as f64,
                            ];
                            let s = dot(normal, p) - offset;
                            below |= s <= 0.0;
                            above |= s >= 0.0;
                        }
                        if !(below && above) {
                            continue;
                        }
                    }
                    touched[cell] = true;
                }
            }
        }
    }
    touched
}

/// The reference voxelization: the exact winding number (all triangles) at every voxel centre.
/// `O(V·F)`: small grids only.
pub fn voxelize_brute_force(mesh: &TriangleMesh, grid: MeshGrid) -> Result<Volume> {
    let (h, origin, dims) = mesh_lattice(mesh, grid)?;
    let winding = WindingNumber::new(mesh);
    let sign = orientation(mesh);
    let [nx, ny, _] = dims;
    let mut data = crate::context::try_zeroed_bytes(dims.iter().product())?;
    data.par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, slab)| {
            for (ij, v) in slab.iter_mut().enumerate() {
                let (i, j) = (ij % nx, ij / nx);
                let q = lattice_point(
                    h,
                    [
                        origin[0] + i as i64,
                        origin[1] + j as i64,
                        origin[2] + k as i64,
                    ],
                );
                *v = u8::from(sign * winding.exact(q) >= 0.5);
            }
        });
    finish(h, origin, dims, data)
}

impl Volume {
    /// The voxelization of a triangle mesh by the generalized winding number ([`voxelize`]):
    /// robust to holes, flipped or duplicated faces and self-intersections.
    pub fn from_mesh(mesh: &TriangleMesh, grid: MeshGrid) -> Result<Volume> {
        voxelize(mesh, grid)
    }
}
