//! A caller's triangle mesh: positions and index triples, as read from PLY/OBJ/OFF/STL or
//! handed over through the C ABI, with the checks and measures the mesh routes need.
//!
//! The mesh is taken as it is: holes, duplicated or flipped faces, non-manifold edges and
//! unreferenced vertices are allowed here (the voxelization route is made for them, see
//! [`crate::voxelize`]); only what no route can use is refused at construction (non-finite
//! coordinates, indices out of range). [`TriangleMesh::topology`] reports the defects, and
//! [`TriangleMesh::check_manifold`] refuses them where an operator needs a manifold (cotan).

use crate::error::{Error, Result};
use crate::numeric::vec3::{cross, dot, norm, sub};

/// An indexed triangle mesh (world coordinates, length units). Vertex `i` is `positions[i]`;
/// triangles are listed counter-clockwise seen from outside when the mesh is oriented (the
/// voxelization does not rely on it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

/// What [`TriangleMesh::topology`] found. Counts, not errors: a broken mesh is still a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshTopology {
    /// Vertices referenced by at least one triangle.
    pub used_vertices: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges in exactly one triangle (hole rims).
    pub boundary_edges: usize,
    /// Edges in more than two triangles (fins, duplicated faces).
    pub non_manifold_edges: usize,
    /// Edges in two triangles that traverse them in the same direction (a flipped neighbour).
    pub inconsistent_edges: usize,
    /// Vertices whose incident triangles form more than one fan (pinched vertices).
    pub non_manifold_vertices: usize,
    /// Triangles of zero area (repeated or collinear corners).
    pub degenerate_triangles: usize,
    /// `V − E + F` over the used vertices.
    pub euler_characteristic: i64,
}

impl MeshTopology {
    /// Whether every edge has one or two triangles, consistently oriented, every vertex one fan,
    /// and no triangle is degenerate (an oriented 2-manifold, possibly with boundary).
    pub fn is_manifold(&self) -> bool {
        self.non_manifold_edges == 0
            && self.inconsistent_edges == 0
            && self.non_manifold_vertices == 0
            && self.degenerate_triangles == 0
    }

    /// Whether the mesh is a manifold without boundary.
    pub fn is_closed_manifold(&self) -> bool {
        self.is_manifold() && self.boundary_edges == 0
    }
}

impl TriangleMesh {
    /// A mesh from positions and triangles; refuses non-finite coordinates, out-of-range
    /// indices and more than `u32::MAX` vertices. `O(V + F)`.
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<TriangleMesh> {
        if positions.len() > u32::MAX as usize {
            return Err(Error::TooLarge(format!(
                "{} vertices exceed u32 indices",
                positions.len()
            )));
        }
        if let Some(i) = positions
            .iter()
            .position(|p| p.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::InvalidArgument(format!(
                "vertex {i} {:?} is not finite",
                positions[i]
            )));
        }
        let n = positions.len();
        if let Some(i) = triangles
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= n))
        {
            return Err(Error::InvalidArgument(format!(
                "triangle {i} {:?} is out of range for {n} vertices",
                triangles[i]
            )));
        }
        Ok(TriangleMesh {
            positions,
            triangles,
        })
    }

    /// A mesh from flat arrays (`3·V` coordinates, `3·F` indices), as the C ABI passes them.
    pub fn from_flat(coordinates: &[f64], indices: &[u32]) -> Result<TriangleMesh> {
        if !coordinates.len().is_multiple_of(3) || !indices.len().is_multiple_of(3) {
            return Err(Error::InvalidArgument(format!(
                "{} coordinates and {} indices: both must be multiples of 3",
                coordinates.len(),
                indices.len()
            )));
        }
        let positions = coordinates
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let triangles = indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        TriangleMesh::new(positions, triangles)
    }

    /// Vertex positions (length units).
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Triangles (vertex indices).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Corners of triangle `f`.
    #[inline]
    pub fn corners(&self, f: usize) -> [[f64; 3]; 3] {
        self.triangles[f].map(|v| self.positions[v as usize])
    }

    /// The bounding box `(min, max)` of the vertices used by triangles, `None` without
    /// triangles.
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in self.triangles.iter().flatten() {
            let p = self.positions[*p as usize];
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        (!self.triangles.is_empty()).then_some((lo, hi))
    }

    /// Total triangle area (length²).
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|f| {
                let [a, b, c] = self.corners(f);
                0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    /// Signed enclosed volume `Σ v₀·(v₁ × v₂)/6` (positive for a closed outward mesh).
    pub fn signed_volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|f| {
                let [a, b, c] = self.corners(f);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// The lumped mass: each vertex's area (length²), barycentric (⅓ of the incident triangle
    /// areas) or mixed Voronoi (Meyer et al.). Degenerate triangles add nothing; unreferenced
    /// vertices get 0. The areas sum to [`area`](Self::area). `O(V + F)`.
    pub fn vertex_areas(&self, kind: VertexArea) -> Vec<f64> {
        vertex_areas(&self.positions, &self.triangles, kind)
    }

    /// Counts the mesh's defects and its Euler characteristic. `O(F log F)`.
    pub fn topology(&self) -> MeshTopology {
        let mut half: Vec<(u32, u32)> = Vec::with_capacity(3 * self.triangles.len());
        let mut top = MeshTopology::default();
        for (f, t) in self.triangles.iter().enumerate() {
            let [a, b, c] = self.corners(f);
            if norm(cross(sub(b, a), sub(c, a))) == 0.0 {
                top.degenerate_triangles += 1;
            }
            for k in 0..3 {
                half.push((t[k], t[(k + 1) % 3]));
            }
        }
        // Group the half-edges by undirected edge.
        let mut undirected: Vec<(u32, u32, bool)> = half
            .iter()
            .map(|&(a, b)| (a.min(b), a.max(b), a < b))
            .collect();
        undirected.sort_unstable();
        let mut i = 0;
        while i < undirected.len() {
            let mut j = i;
            while j < undirected.len()
                && undirected[j].0 == undirected[i].0
                && undirected[j].1 == undirected[i].1
            {
                j += 1;
            }
            top.edges += 1;
            match j - i {
                1 => top.boundary_edges += 1,
                2 if undirected[i].2 == undirected[i + 1].2 => top.inconsistent_edges += 1,
                2 => {}
                _ => top.non_manifold_edges += 1,
            }
            i = j;
        }
        // Vertex fans: union the triangles around each vertex through shared edges (a,b): the
        // triangles at vertex v are one fan when they are connected through edges at v.
        let n = self.positions.len();
        let mut used = vec![false; n];
        for t in &self.triangles {
            for &v in t {
                used[v as usize] = true;
            }
        }
        top.used_vertices = used.iter().filter(|&&u| u).count();
        // corner list per vertex (counting sort)
        let mut start = vec![0u32; n + 1];
        for t in &self.triangles {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut corners = vec![0u32; 3 * self.triangles.len()];
        for (f, t) in self.triangles.iter().enumerate() {
            for &v in t {
                corners[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        let mut parent: Vec<usize> = Vec::new();
        let mut link: Vec<(u32, usize)> = Vec::new();
        for v in 0..n {
            let fan = &corners[start[v] as usize..start[v + 1] as usize];
            if fan.len() < 2 {
                continue;
            }
            parent.clear();
            parent.extend(0..fan.len());
            // Each triangle at v has two other vertices; triangles sharing one are joined.
            link.clear();
            for (k, &f) in fan.iter().enumerate() {
                for &w in &self.triangles[f as usize] {
                    if w as usize != v {
                        link.push((w, k));
                    }
                }
            }
            link.sort_unstable();
            for pair in link.windows(2) {
                if pair[0].0 == pair[1].0 {
                    let (ra, rb) = (find(&mut parent, pair[0].1), find(&mut parent, pair[1].1));
                    parent[ra] = rb;
                }
            }
            let roots = (0..fan.len())
                .filter(|&k| find(&mut parent, k) == k)
                .count();
            if roots > 1 {
                top.non_manifold_vertices += 1;
            }
        }
        top.euler_characteristic =
            top.used_vertices as i64 - top.edges as i64 + self.triangles.len() as i64;
        top
    }

    /// Refuses a mesh that is not an oriented 2-manifold (boundaries allowed), naming the
    /// defects and pointing to the voxelization route, which accepts any mesh.
    pub fn check_manifold(&self) -> Result<MeshTopology> {
        let top = self.topology();
        if top.is_manifold() {
            return Ok(top);
        }
        Err(Error::InvalidArgument(format!(
            "the mesh is not an oriented manifold ({} edges in more than two triangles, {} \
             inconsistently oriented edges, {} pinched vertices, {} degenerate triangles): \
             voxelize it instead (Volume::from_mesh, digilap_volume_from_mesh, `--mesh`), \
             which accepts any triangle soup",
            top.non_manifold_edges,
            top.inconsistent_edges,
            top.non_manifold_vertices,
            top.degenerate_triangles
        )))
    }
}

impl TriangleMesh {
    /// The icosphere of `radius` centred at the origin: the icosahedron with every triangle
    /// split in four `subdivisions` times, vertices pushed onto the sphere (`20·4^s` triangles,
    /// `10·4^s + 2` vertices, outward). Test and benchmark input with a known surface.
    pub fn icosphere(radius: f64, subdivisions: u32) -> Result<TriangleMesh> {
        if subdivisions > 10 {
            return Err(Error::TooLarge(format!(
                "icosphere of {subdivisions} subdivisions (at most 10)"
            )));
        }
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        let mut positions: Vec<[f64; 3]> = [
            [-1.0, phi, 0.0],
            [1.0, phi, 0.0],
            [-1.0, -phi, 0.0],
            [1.0, -phi, 0.0],
            [0.0, -1.0, phi],
            [0.0, 1.0, phi],
            [0.0, -1.0, -phi],
            [0.0, 1.0, -phi],
            [phi, 0.0, -1.0],
            [phi, 0.0, 1.0],
            [-phi, 0.0, -1.0],
            [-phi, 0.0, 1.0],
        ]
        .to_vec();
        let mut triangles: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..subdivisions {
            let mut midpoint: std::collections::HashMap<(u32, u32), u32> = Default::default();
            let mut next = Vec::with_capacity(4 * triangles.len());
            for t in &triangles {
                let mut mid = [0u32; 3];
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    mid[k] = *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                        let (p, q) = (positions[a as usize], positions[b as usize]);
                        positions.push([0, 1, 2].map(|i| 0.5 * (p[i] + q[i])));
                        positions.len() as u32 - 1
                    });
                }
                next.push([t[0], mid[0], mid[2]]);
                next.push([t[1], mid[1], mid[0]]);
                next.push([t[2], mid[2], mid[1]]);
                next.push(mid);
            }
            triangles = next;
        }
        for p in &mut positions {
            let n = norm(*p);
            *p = p.map(|v| radius * v / n);
        }
        TriangleMesh::new(positions, triangles)
    }
}

impl TriangleMesh {
    /// The torus of radii `major` > `minor` > 0 about the z axis, as a closed grid of
    /// `around × tube` quads split into two triangles each (`2·around·tube` triangles,
    /// outward). Test and benchmark input of genus 1.
    pub fn torus(major: f64, minor: f64, around: u32, tube: u32) -> Result<TriangleMesh> {
        if !(minor > 0.0 && major > minor && major.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "torus radii {major} > {minor} > 0 required"
            )));
        }
        if around < 3 || tube < 3 || (around as u64) * (tube as u64) > 1 << 26 {
            return Err(Error::InvalidArgument(format!(
                "torus grid {around} × {tube}: each at least 3, at most 2^26 quads"
            )));
        }
        let mut positions = Vec::with_capacity((around * tube) as usize);
        for i in 0..around {
            for j in 0..tube {
                let u = std::f64::consts::TAU * i as f64 / around as f64;
                let v = std::f64::consts::TAU * j as f64 / tube as f64;
                let r = major + minor * v.cos();
                positions.push([r * u.cos(), r * u.sin(), minor * v.sin()]);
            }
        }
        let id = |i: u32, j: u32| (i % around) * tube + (j % tube);
        let mut triangles = Vec::with_capacity(2 * (around * tube) as usize);
        for i in 0..around {
            for j in 0..tube {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        TriangleMesh::new(positions, triangles)
    }
}

fn find(parent: &mut [usize], mut k: usize) -> usize {
    while parent[k] != k {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    k
}

/// The area `A_w` attached to each vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VertexArea {
    /// One third of the incident triangle areas (the paper's choice).
    #[default]
    Barycentric,
    /// Meyer et al.'s mixed Voronoi area (Voronoi cell for non-obtuse triangles, area/2 at an
    /// obtuse vertex and area/4 at the others).
    MixedVoronoi,
}

crate::named!(
    VertexArea,
    "vertex area",
    [
        (
            VertexArea::Barycentric,
            "barycentric",
            "one third of the incident triangle areas"
        ),
        (
            VertexArea::MixedVoronoi,
            "mixed-voronoi",
            "Meyer et al.'s mixed Voronoi areas"
        ),
    ]
);

/// Per triangle: the cotangent at each corner and each corner's share of the vertex area, with
/// the vertex ids, so that a row's gather reads one 64-byte line per incident triangle.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct TriangleGeometry {
    pub(crate) cots: [f64; 3],
    pub(crate) corner_areas: [f64; 3],
    pub(crate) vertices: [u32; 3],
}

impl TriangleGeometry {
    // Written out corner by corner: `array::map` closures were not inlined here and cost ~5×.
    #[inline]
    pub(crate) fn of(p: [[f64; 3]; 3], area: VertexArea) -> TriangleGeometry {
        let (e01, e02, e12) = (sub(p[1], p[0]), sub(p[2], p[0]), sub(p[2], p[1]));
        // One cross product gives twice the area; cot at a corner = (u·v)/|u×v| for the two
        // edges leaving it, and |u×v| is the same at every corner.
        let twice_area = norm(cross(e01, e02));
        let inverse = 1.0 / twice_area;
        let cots = [
            dot(e01, e02) * inverse,
            -dot(e01, e12) * inverse,
            dot(e02, e12) * inverse,
        ];
        let a = 0.5 * twice_area;
        let corner_areas = match area {
            VertexArea::Barycentric => {
                let third = a / 3.0;
                [third, third, third]
            }
            VertexArea::MixedVoronoi => {
                if cots[0] < 0.0 || cots[1] < 0.0 || cots[2] < 0.0 {
                    let share = |k: usize| if cots[k] < 0.0 { a / 2.0 } else { a / 4.0 };
                    [share(0), share(1), share(2)]
                } else {
                    // Meyer et al.: (|e|² · cot of the corner opposite e) / 8 for both edges.
                    let (l01, l02, l12) = (dot(e01, e01), dot(e02, e02), dot(e12, e12));
                    [
                        (l01 * cots[2] + l02 * cots[1]) / 8.0,
                        (l01 * cots[2] + l12 * cots[0]) / 8.0,
                        (l02 * cots[1] + l12 * cots[0]) / 8.0,
                    ]
                }
            }
        };
        TriangleGeometry {
            cots,
            corner_areas,
            vertices: [0; 3],
        }
    }

    /// Repeated or collinear vertices make a zero cross product, hence non-finite cotangents.
    pub(crate) fn is_valid(&self) -> bool {
        self.corner_areas.iter().sum::<f64>() > 0.0 && self.cots.iter().all(|v| v.is_finite())
    }
}

/// Each corner's share of a triangle's vertex area (`p`: its corners, length units): ⅓ of the
/// area (barycentric) or Meyer et al.'s mixed Voronoi share; zeros for a degenerate triangle.
pub(crate) fn corner_areas(p: [[f64; 3]; 3], area: VertexArea) -> [f64; 3] {
    let g = TriangleGeometry::of(p, area);
    if g.is_valid() {
        g.corner_areas
    } else {
        [0.0; 3]
    }
}

/// Per-vertex areas (the lumped mass): the corner shares of [`corner_areas`] summed over the
/// triangles (indices must be in range). Degenerate triangles add nothing; vertices without a
/// triangle get 0. `O(V + F)`.
pub(crate) fn vertex_areas(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    area: VertexArea,
) -> Vec<f64> {
    let mut areas = vec![0.0; positions.len()];
    for t in triangles {
        let shares = corner_areas(t.map(|v| positions[v as usize]), area);
        for k in 0..3 {
            areas[t[k] as usize] += shares[k];
        }
    }
    areas
}

#[cfg(test)]
mod tests;
