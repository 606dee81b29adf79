//! The dual mesh of a digital surface — the paper's marching-cubes mesh.
//!
//! One vertex per surfel, at its centroid or sub-voxel position (vertex `i` is surfel `i`); one polygon per *pointel
//! ring*: the cycle of surfels met when turning around a pointel from edge to edge through the
//! surface adjacency. Polygons are listed counter-clockwise seen from outside, so the mesh is
//! oriented outward, and triangulated **without adding vertices** by repeatedly cutting the ear
//! whose new diagonal is shortest (ties: lowest position in the ring), skipping diagonals that
//! would duplicate an existing edge (possible only next to a linel shared by four surfels). All
//! centroids around a pointel lie on a sphere of radius `h/√2` around it (an ellipsoid on an
//! anisotropic grid), so no triangle is degenerate.
//!
//! The triangulation is chosen in the grid frame (so that it does not depend on the grid's
//! rotation: exact ties stay exact); the positions are then placed in the world, and on a
//! reflecting grid (`det D < 0`) every polygon and triangle is listed in reverse, so that the
//! mesh stays counter-clockwise seen from outside.
//!
//! Because the adjacency pairs the surfels at every linel, every dual edge lies in exactly two
//! polygons with opposite orientations, and every vertex has exactly four incident polygons: the
//! mesh is always a closed oriented 2-manifold. At non-manifold spots of the voxel set the
//! adjacency decides: where two inside voxels share only an edge, [`Adjacency::Interior`]
//! (default) keeps their dual surfaces apart and [`Adjacency::Exterior`] joins them; where
//! voxels touch at a pointel only, the pointel has several rings and yields several polygons.
//!
//! [`Adjacency::Interior`]: crate::surface::Adjacency::Interior
//! [`Adjacency::Exterior`]: crate::surface::Adjacency::Exterior

use crate::error::{Error, Result};
use crate::numeric::vec3::{cross, dot, norm, sub};
use crate::surface::DigitalSurface;
use std::collections::HashSet;

/// An indexed triangle mesh whose vertices are the surfel centroids.
#[derive(Clone, Debug)]
pub struct DualMesh {
    positions: Vec<[f64; 3]>,
    ring_offsets: Vec<u32>,
    ring_vertices: Vec<u32>,
    ring_pointels: Vec<[i64; 3]>,
    triangles: Vec<[u32; 3]>,
    triangle_ring: Vec<u32>,
}

/// Longest possible pointel ring (a pointel has at most 12 incident surfels).
const MAX_RING: usize = 12;

impl DualMesh {
    /// Builds the dual mesh of `surface`. `O(N)`.
    pub fn from_surface(surface: &DigitalSurface) -> Result<DualMesh> {
        let n = surface.len();
        let positions = surface.frame_positions();
        let mut visited = vec![0u8; n]; // bit m: corner m of the surfel already in a ring
        let mut ring_offsets = vec![0u32];
        let mut ring_vertices: Vec<u32> = Vec::with_capacity(n);
        let mut ring_pointels = Vec::with_capacity(n);
        let mut triangles = Vec::with_capacity(2 * n);
        let mut triangle_ring = Vec::with_capacity(2 * n);
        let mut ring: Vec<u32> = Vec::with_capacity(MAX_RING);
        // Diagonals between surfels sharing a linel: only these can recur in another ring (at the
        // linel's other end), where they would duplicate an edge.
        let mut shared_linel_diagonals: HashSet<(u32, u32)> = HashSet::new();
        // Surfels sharing a linel have centroids at most the largest spacing apart; longer
        // diagonals need no check.
        let near2 = 1.01 * surface.grid().h_max() * surface.grid().h_max();
        for start in 0..n {
            for m0 in 0..4 {
                if visited[start] & (1 << m0) != 0 {
                    continue;
                }
                let pointel = surface.surfel(start).corner(m0);
                ring.clear();
                let (mut s, mut m) = (start, m0);
                loop {
                    if ring.len() == MAX_RING || visited[s] & (1 << m) != 0 {
                        return Err(Error::InvalidArgument(format!(
                            "inconsistent pointel ring at {pointel:?}"
                        )));
                    }
                    visited[s] |= 1 << m;
                    ring.push(s as u32);
                    // Leave through edge m (which ends at the pointel), enter the neighbour.
                    let next = surface.neighbors(s)[m] as usize;
                    let corners = surface.surfel(next).corners();
                    let Some(mn) = (0..4).find(|&k| corners[k] == pointel) else {
                        return Err(Error::InvalidArgument(format!(
                            "neighbour {next} of surfel {s} misses pointel {pointel:?}"
                        )));
                    };
                    if (next, mn) == (start, m0) {
                        break;
                    }
                    (s, m) = (next, mn);
                }
                let ring_id = ring_pointels.len() as u32;
                let allowed = |u: u32, w: u32, len2: f64| {
                    diagonal_allowed(surface, &shared_linel_diagonals, u, w, len2 <= near2)
                };
                let chosen = triangulate(&ring, &positions, allowed, |t| {
                    triangles.push(t);
                    triangle_ring.push(ring_id);
                });
                for (u, w, len2) in chosen {
                    if len2 <= near2 && shares_linel(surface, u, w) {
                        shared_linel_diagonals.insert((u.min(w), u.max(w)));
                    }
                }
                ring_vertices.extend_from_slice(&ring);
                ring_offsets.push(ring_vertices.len() as u32);
                ring_pointels.push(pointel);
            }
        }
        let grid = surface.grid();
        let positions = if grid.is_canonical() {
            positions
        } else {
            positions.iter().map(|&y| grid.frame_to_world(y)).collect()
        };
        if grid.is_reflection() {
            for t in &mut triangles {
                t.swap(1, 2);
            }
            for r in 0..ring_pointels.len() {
                ring_vertices[ring_offsets[r] as usize..ring_offsets[r + 1] as usize].reverse();
            }
        }
        Ok(DualMesh {
            positions,
            ring_offsets,
            ring_vertices,
            ring_pointels,
            triangles,
            triangle_ring,
        })
    }

    /// Vertex positions (world surfel centroids, length units), vertex `i` = surfel `i`.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Number of vertices (= surfels).
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Triangles, counter-clockwise seen from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// For each triangle, the polygon (pointel ring) it comes from.
    pub fn triangle_polygons(&self) -> &[u32] {
        &self.triangle_ring
    }

    /// Number of polygons (pointel rings).
    pub fn polygon_count(&self) -> usize {
        self.ring_pointels.len()
    }

    /// Vertices of polygon `i`, counter-clockwise seen from outside.
    pub fn polygon(&self, i: usize) -> &[u32] {
        &self.ring_vertices[self.ring_offsets[i] as usize..self.ring_offsets[i + 1] as usize]
    }

    /// Khalimsky coordinates of the pointel of polygon `i`.
    pub fn polygon_pointel(&self, i: usize) -> [i64; 3] {
        self.ring_pointels[i]
    }

    /// Values on the pointels (one per polygon, the degrees of freedom of the pointel
    /// operators such as `polygonal`) carried to the surfels: each surfel gets the mean of its
    /// four corners, the bilinear interpolant at its centre (exact for functions linear on the
    /// quad). `O(N)`.
    pub fn pointel_values_at_surfels(
        &self,
        surface: &DigitalSurface,
        values: &[f64],
    ) -> Result<Vec<f64>> {
        if values.len() != self.polygon_count() {
            return Err(Error::InvalidArgument(format!(
                "{} values for {} pointels",
                values.len(),
                self.polygon_count()
            )));
        }
        Ok(self
            .surfel_corner_polygons(surface)?
            .iter()
            .map(|c| c.iter().map(|&r| values[r as usize]).sum::<f64>() / 4.0)
            .collect())
    }

    /// For each surfel, the polygon (pointel ring) of each of its four corners, in
    /// [`Surfel::corner`](crate::surface::Surfel::corner) order: the pointel numbering of the
    /// operators whose degrees of freedom are pointels. `O(N)`.
    pub fn surfel_corner_polygons(&self, surface: &DigitalSurface) -> Result<Vec<[u32; 4]>> {
        if surface.len() != self.vertex_count() {
            return Err(Error::InvalidArgument(format!(
                "a dual mesh of {} vertices for {} surfels",
                self.vertex_count(),
                surface.len()
            )));
        }
        let mut corners = vec![[u32::MAX; 4]; surface.len()];
        for r in 0..self.polygon_count() {
            let pointel = self.polygon_pointel(r);
            for &s in self.polygon(r) {
                let surfel = surface.surfel(s as usize);
                let m = (0..4)
                    .find(|&m| surfel.corner(m) == pointel)
                    .ok_or_else(|| {
                        Error::InvalidArgument(format!(
                            "surfel {s} of polygon {r} misses its pointel {pointel:?}"
                        ))
                    })?;
                corners[s as usize][m] = r as u32;
            }
        }
        if let Some(s) = corners.iter().position(|c| c.contains(&u32::MAX)) {
            return Err(Error::InvalidArgument(format!(
                "surfel {s} has a corner in no polygon (not this surface's dual mesh)"
            )));
        }
        Ok(corners)
    }

    /// Signed enclosed volume `Σ v₀·(v₁ × v₂)/6` (positive for an outward-oriented closed mesh).
    pub fn enclosed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize]);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Total triangle area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize]);
                0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    /// Checks that the triangles form a closed oriented 2-manifold: every edge in exactly two
    /// triangles, traversed in opposite directions, and the triangles around every vertex forming
    /// a single cycle. Returns `V − E + F` on success.
    pub fn check_closed_manifold(&self) -> Result<i64> {
        let mut half: Vec<(u32, u32)> = Vec::with_capacity(3 * self.triangles.len());
        for t in &self.triangles {
            for k in 0..3 {
                half.push((t[k], t[(k + 1) % 3]));
            }
        }
        half.sort_unstable();
        if let Some(w) = half.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::InvalidArgument(format!(
                "edge {:?} is used twice in the same direction",
                w[0]
            )));
        }
        for &(a, b) in &half {
            if half.binary_search(&(b, a)).is_err() {
                return Err(Error::InvalidArgument(format!(
                    "edge ({a}, {b}) has no opposite half-edge"
                )));
            }
        }
        // Vertex links: following "next outgoing half-edge around the vertex" must visit all.
        let mut out_degree = vec![0u32; self.positions.len()];
        for &(a, _) in &half {
            out_degree[a as usize] += 1;
        }
        let mut next_out: std::collections::HashMap<(u32, u32), u32> =
            std::collections::HashMap::with_capacity(half.len());
        for t in &self.triangles {
            for k in 0..3 {
                // In triangle (a, b, c): around a, the half-edge a→b is followed by a→c.
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                next_out.insert((a, c), b);
            }
        }
        for (v, &deg) in out_degree.iter().enumerate() {
            if deg == 0 {
                return Err(Error::InvalidArgument(format!("vertex {v} is isolated")));
            }
        }
        let mut seen = vec![false; self.positions.len()];
        for &(a, b) in &half {
            if seen[a as usize] {
                continue;
            }
            seen[a as usize] = true;
            let mut cur = b;
            let mut steps = 1;
            loop {
                let Some(&nb) = next_out.get(&(a, cur)) else {
                    return Err(Error::InvalidArgument(format!("vertex {a}: open fan")));
                };
                if nb == b {
                    break;
                }
                cur = nb;
                steps += 1;
                if steps > out_degree[a as usize] {
                    break;
                }
            }
            if steps != out_degree[a as usize] {
                return Err(Error::InvalidArgument(format!(
                    "vertex {a}: {steps} of {} incident triangles in its fan",
                    out_degree[a as usize]
                )));
            }
        }
        let edges = half.len() / 2;
        Ok(self.positions.len() as i64 - edges as i64 + self.triangles.len() as i64)
    }
}

/// Whether surfels `u` and `w` share a linel (they may then already be joined by a dual edge,
/// or by a diagonal of the ring at the linel's other end).
fn shares_linel(surface: &DigitalSurface, u: u32, w: u32) -> bool {
    let (a, b) = (surface.surfel(u as usize), surface.surfel(w as usize));
    (0..4).any(|i| (0..4).any(|j| a.edge(i) == b.edge(j)))
}

/// A diagonal may be added unless it duplicates a dual edge or an earlier diagonal (which can
/// only join surfels whose centroids are `near`).
fn diagonal_allowed(
    surface: &DigitalSurface,
    used: &HashSet<(u32, u32)>,
    u: u32,
    w: u32,
    near: bool,
) -> bool {
    let duplicate = near && used.contains(&(u.min(w), u.max(w)));
    !duplicate && !surface.neighbors(u as usize).contains(&w)
}

/// Ear-cutting triangulation of one ring: the ear whose new diagonal is shortest among the
/// allowed ones (ties: lowest ring position). Returns the diagonals created, with their squared
/// lengths.
fn triangulate(
    ring: &[u32],
    pos: &[[f64; 3]],
    allowed: impl Fn(u32, u32, f64) -> bool,
    mut emit: impl FnMut([u32; 3]),
) -> Vec<(u32, u32, f64)> {
    let mut poly: Vec<u32> = ring.to_vec();
    let mut diagonals = Vec::new();
    while poly.len() > 3 {
        let k = poly.len();
        let mut best = None;
        let mut best_len = f64::INFINITY;
        for i in 0..k {
            let (a, c) = (poly[(i + k - 1) % k], poly[(i + 1) % k]);
            let d = sub(pos[a as usize], pos[c as usize]);
            let len = dot(d, d);
            if len < best_len && allowed(a, c, len) {
                best_len = len;
                best = Some(i);
            }
        }
        // Some ear is always allowed on digital surfaces; fall back to the first otherwise (the
        // manifold check then reports the defect).
        let best = best.unwrap_or(0);
        let (a, c) = (poly[(best + k - 1) % k], poly[(best + 1) % k]);
        emit([a, poly[best], c]);
        let d = sub(pos[a as usize], pos[c as usize]);
        diagonals.push((a, c, dot(d, d)));
        poly.remove(best);
    }
    if poly.len() == 3 {
        emit([poly[0], poly[1], poly[2]]);
    }
    diagonals
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::Adjacency;
    use crate::volume::Volume;

    fn mesh_of(points: &[[usize; 3]], dims: [usize; 3], adj: Adjacency) -> DualMesh {
        let mut v = Volume::new(dims, [0; 3], 1.0).unwrap();
        for p in points {
            v.set_local(p[0], p[1], p[2], true).unwrap();
        }
        DualMesh::from_surface(&DigitalSurface::extract(v, adj).unwrap()).unwrap()
    }

    #[test]
    fn single_voxel_gives_an_outward_octahedron() {
        let m = mesh_of(&[[1, 1, 1]], [3, 3, 3], Adjacency::Interior);
        assert_eq!(m.vertex_count(), 6);
        assert_eq!(m.polygon_count(), 8);
        assert_eq!(m.triangles().len(), 8);
        assert_eq!(m.check_closed_manifold().unwrap(), 2);
        // Octahedron with vertices at distance 1/2 from the centre: volume (4/3)·(1/2)³.
        assert!((m.enclosed_volume() - 1.0 / 6.0).abs() < 1e-15);
    }

    /// Pointel values linear in the Khalimsky coordinates reach each surfel's centre exactly;
    /// a wrong length is refused.
    #[test]
    fn pointel_values_reach_the_surfels_exactly_for_linear_functions() {
        let points = [[1, 1, 1], [2, 1, 1], [2, 2, 1]];
        let mut v = Volume::new([4, 4, 3], [0; 3], 1.0).unwrap();
        for p in points {
            v.set_local(p[0], p[1], p[2], true).unwrap();
        }
        let surface = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        let m = DualMesh::from_surface(&surface).unwrap();
        let f = |k: [i64; 3]| 0.5 * k[0] as f64 - 2.0 * k[1] as f64 + 0.25 * k[2] as f64 + 3.0;
        let at_pointels: Vec<f64> = (0..m.polygon_count())
            .map(|r| f(m.polygon_pointel(r)))
            .collect();
        let at_surfels = m.pointel_values_at_surfels(&surface, &at_pointels).unwrap();
        assert_eq!(at_surfels.len(), surface.len());
        for (i, value) in at_surfels.iter().enumerate() {
            assert!((value - f(surface.surfel(i).khalimsky())).abs() < 1e-12);
        }
        assert!(m
            .pointel_values_at_surfels(&surface, &at_pointels[1..])
            .is_err());
    }

    #[test]
    fn non_manifold_spots_follow_the_adjacency() {
        let edge = [[1, 1, 1], [2, 2, 1]];
        let interior = mesh_of(&edge, [4, 4, 3], Adjacency::Interior);
        assert_eq!(interior.polygon_count(), 16);
        assert_eq!(interior.check_closed_manifold().unwrap(), 4); // two octahedra
        let exterior = mesh_of(&edge, [4, 4, 3], Adjacency::Exterior);
        assert_eq!(exterior.polygon_count(), 14);
        assert_eq!(exterior.triangles().len(), 20);
        assert_eq!(exterior.check_closed_manifold().unwrap(), 2); // one sphere
        let corner = mesh_of(&[[1, 1, 1], [2, 2, 2]], [4, 4, 4], Adjacency::Exterior);
        assert_eq!(corner.polygon_count(), 16); // the shared pointel has two rings
        assert_eq!(corner.check_closed_manifold().unwrap(), 4);
    }
}
