//! Surfels as cells of the Khalimsky grid, and the counts of a surface's cells.

/// One surfel: the inside voxel `p`, the axis `k` of its normal and the normal's sign.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Surfel {
    /// Lattice coordinates of the inside voxel `p`.
    pub inner: [i64; 3],
    /// Axis `k` (0, 1, 2) of the trivial normal.
    pub axis: usize,
    /// Whether the trivial normal is `+e_k` (else `−e_k`).
    pub positive: bool,
}

impl Surfel {
    /// The trivial (outward) normal `q − p` as integers.
    pub fn normal(&self) -> [i64; 3] {
        let mut n = [0; 3];
        n[self.axis] = if self.positive { 1 } else { -1 };
        n
    }

    /// The outside voxel `q = p + n`.
    pub fn outer(&self) -> [i64; 3] {
        add(self.inner, self.normal())
    }

    /// Khalimsky coordinates `p + q + 1`.
    pub fn khalimsky(&self) -> [i64; 3] {
        let q = self.outer();
        [0, 1, 2].map(|a| self.inner[a] + q[a] + 1)
    }

    /// The four edge sides `d_m` (unit vectors), counter-clockwise around the normal.
    pub fn edge_directions(&self) -> [[i64; 3]; 4] {
        let (i, j) = ((self.axis + 1) % 3, (self.axis + 2) % 3);
        let e = |a: usize, s: i64| {
            let mut v = [0; 3];
            v[a] = s;
            v
        };
        if self.positive {
            [e(i, 1), e(j, 1), e(i, -1), e(j, -1)]
        } else {
            [e(i, 1), e(j, -1), e(i, -1), e(j, 1)]
        }
    }

    /// Khalimsky coordinates of corner `m` (the pointel shared by edges `m` and `m + 1`).
    pub fn corner(&self, m: usize) -> [i64; 3] {
        let d = self.edge_directions();
        let k = self.khalimsky();
        [0, 1, 2].map(|a| k[a] + d[m % 4][a] + d[(m + 1) % 4][a])
    }

    /// Khalimsky coordinates of the four corners, in order (see [`corner`](Self::corner)).
    pub fn corners(&self) -> [[i64; 3]; 4] {
        let d = self.edge_directions();
        let k = self.khalimsky();
        [0, 1, 2, 3].map(|m| [0, 1, 2].map(|a| k[a] + d[m][a] + d[(m + 1) % 4][a]))
    }

    /// Khalimsky coordinates of edge `m` (a linel).
    pub fn edge(&self, m: usize) -> [i64; 3] {
        add(self.khalimsky(), self.edge_directions()[m % 4])
    }
}

pub(super) fn add(a: [i64; 3], b: [i64; 3]) -> [i64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Counts of the cells of the surface as a cubical complex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellCounts {
    /// 2-cells.
    pub surfels: usize,
    /// Distinct 1-cells (a linel where two inside voxels touch along an edge only is one cell
    /// shared by four surfels).
    pub linels: usize,
    /// Distinct 0-cells.
    pub pointels: usize,
}

impl CellCounts {
    /// `χ = pointels − linels + surfels`.
    pub fn euler_characteristic(&self) -> i64 {
        self.pointels as i64 - self.linels as i64 + self.surfels as i64
    }
}
