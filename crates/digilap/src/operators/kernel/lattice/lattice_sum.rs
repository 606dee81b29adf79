//! The separable passes as a kernel-sum strategy: point groups no plan couples (union-find
//! over occupied cells), the degrees `S[w]`, and relaxed plans.

use super::*;

/// The separable lattice passes as a kernel-sum strategy, with the degrees `S[w]`.
pub(crate) struct LatticeSum {
    pub(super) transform: LatticeTransform,
    pub(super) degree: Vec<f64>,
    /// The groups of points no plan of the data couples ([`separate_groups`]), when several.
    pub(super) groups: Option<Arc<PointGroups>>,
    /// Per group (one entry without groups), the largest `|S[w]_i|` of its points.
    pub(super) degree_max: Vec<f64>,
}

/// The groups of `coords` for per-axis `reach` (lattice steps): two points closer than the
/// reach on every axis are in the same group (occupied cells of side `reach + 1`, joined with
/// their 26 neighbours), so passes of that reach never couple two groups. Groups are numbered
/// in the order of their first cell. `O(N log N)`, 20 bytes per point of working memory.
pub(crate) fn point_groups(coords: &[Vec<i32>; 3], reach: [i64; 3]) -> PointGroups {
    let n = coords[0].len();
    // Cells of side reach + 1 (fits i32: the coordinates do).
    let side = reach.map(|r| r.clamp(0, i64::from(i32::MAX) - 1) as i32 + 1);
    let mut keyed: Vec<([i32; 3], u32)> = (0..n)
        .into_par_iter()
        .map(|i| {
            (
                [0, 1, 2].map(|a| coords[a][i].div_euclid(side[a])),
                i as u32,
            )
        })
        .collect();
    keyed.par_sort_unstable();
    // The occupied cells in order, and each point's cell (reused as its label below).
    let mut occupied: Vec<[i32; 3]> = Vec::new();
    let mut label = vec![0u32; n];
    for &(cell, i) in &keyed {
        if occupied.last() != Some(&cell) {
            occupied.push(cell);
        }
        label[i as usize] = (occupied.len() - 1) as u32;
    }
    drop(keyed);
    let mut parent: Vec<u32> = (0..occupied.len() as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for (c, cell) in occupied.iter().enumerate() {
        // The 13 neighbours after this cell in the sorted order (the others see this one).
        for d in 0..27i32 {
            let offset = [d / 9, (d / 3) % 3, d % 3].map(|v| v - 1);
            let other = [0, 1, 2].map(|a| cell[a].saturating_add(offset[a]));
            if other <= *cell {
                continue;
            }
            if let Ok(o) = occupied.binary_search(&other) {
                let (a, b) = (root(&mut parent, c as u32), root(&mut parent, o as u32));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    let mut compact = vec![u32::MAX; occupied.len()];
    let mut count = 0u32;
    let mut cell_label = vec![0u32; occupied.len()];
    for c in 0..occupied.len() {
        let r = root(&mut parent, c as u32) as usize;
        if compact[r] == u32::MAX {
            compact[r] = count;
            count += 1;
        }
        cell_label[c] = compact[r];
    }
    label
        .par_iter_mut()
        .for_each(|l| *l = cell_label[*l as usize]);
    PointGroups {
        label,
        count: count as usize,
    }
}

/// The widest per-axis reach of any plan of `data`: that of the factor cut's floor.
pub(super) fn widest_reach(data: &crate::operators::kernel::points::KernelData) -> [i64; 3] {
    data.tables
        .each_ref()
        .map(|t| reach_of(t, FACTOR_CUT_FLOOR))
}

/// The groups of `data`'s lattice points at the widest reach, when there are several: no plan
/// of the data couples two of them. Computed once per data (the first call), then shared.
pub(crate) fn separate_groups(
    data: &crate::operators::kernel::points::KernelData,
) -> Option<Arc<PointGroups>> {
    data.groups
        .get_or_init(|| {
            let crate::operators::kernel::points::Geometry::Lattice { coords, .. } = &data.geometry
            else {
                return None;
            };
            let groups = point_groups(coords, widest_reach(data));
            (groups.count > 1).then(|| Arc::new(groups))
        })
        .clone()
}

impl LatticeSum {
    /// The strategy of `transform` for `data` (computes the degrees: one transform).
    pub(crate) fn new(
        data: &crate::operators::kernel::points::KernelData,
        transform: LatticeTransform,
    ) -> LatticeSum {
        let degree = transform.transform(&data.weights);
        LatticeSum::with_degree(data, transform, degree)
    }

    /// The strategy of `transform` whose degrees `S[w]` are `degree`, with the data's groups
    /// (valid for any reach up to the widest).
    fn with_degree(
        data: &crate::operators::kernel::points::KernelData,
        transform: LatticeTransform,
        degree: Vec<f64>,
    ) -> LatticeSum {
        let widest = widest_reach(data);
        let groups =
            separate_groups(data).filter(|_| (0..3).all(|a| transform.reach[a] <= widest[a]));
        let mut degree_max = vec![0.0f64; groups.as_ref().map_or(1, |g| g.count)];
        for (i, d) in degree.iter().enumerate() {
            let g = groups.as_ref().map_or(0, |g| g.label[i] as usize);
            degree_max[g] = degree_max[g].max(d.abs());
        }
        LatticeSum {
            transform,
            degree,
            groups,
            degree_max,
        }
    }
}

/// Plans [`LatticeSum::relaxed_plan`] tries before it gives up.
pub(super) const RELAXED_ATTEMPTS: usize = 4;

impl LatticeSum {
    /// A plan with a larger factor cut whose Laplacian `L̃` is within `accuracy·‖S‖₂` of this
    /// one's on the symmetric form, with the verified bound `β` (`‖S̃ − S‖₂ ≤ β·‖S‖₂`, `β ≤
    /// accuracy`); `None` when no plan within [`RELAXED_ATTEMPTS`] both verifies and drops
    /// more than this plan does. The first cut is the accuracy itself; a plan that fails
    /// scales the next cut by half the ratio of the accuracy to its bound (the bound is close
    /// to proportional to the cut: on bunny-128 at t = 3 voxel², about 9·cut near 1e-13).
    ///
    /// Both plans keep the pairs whose three axis factors pass their cut and balance their
    /// diagonal, so `S̃ − S` is the symmetric form of the weighted graph Laplacian of the pairs
    /// `D` the relaxed plan drops: off the diagonal `c·K_ij·√(w_i w_j)`, on it
    /// `−c·Σ_{j∈D} K_ij w_j`. Gershgorin bounds its norm by
    /// `max_i c·[(S[w] − S̃[w])_i + √w_i·(S[√w] − S̃[√w])_i]`: two transforms of each plan
    /// (the degrees `S[w]` are known; the relaxed plan's two in one block), plus this plan's own dropped mass (`2·cut·Σw` per
    /// vector) and the rounding of both (`2·len·ε_mach` of each sum). `‖S‖₂` is bounded below
    /// by the largest diagonal entry `c·(S[w]_i − w_i)`.
    pub(crate) fn relaxed_plan(
        &self,
        data: &crate::operators::kernel::points::KernelData,
        accuracy: f64,
    ) -> Option<(LatticeSum, f64)> {
        let crate::operators::kernel::points::Geometry::Lattice { coords, .. } = &data.geometry
        else {
            return None;
        };
        if !(accuracy.is_finite() && accuracy > 0.0) || data.len() == 0 {
            return None;
        }
        let w = &data.weights;
        let sqrt_w: Vec<f64> = w.iter().map(|v| v.sqrt()).collect();
        let norm_lower = (0..data.len())
            .map(|i| data.c * (self.degree[i] - w[i]))
            .fold(0.0f64, f64::max);
        if !(norm_lower > 0.0 && norm_lower.is_finite()) {
            return None;
        }
        let tight_sqrt = self.transform.transform(&sqrt_w);
        let interleaved: Vec<f64> = w.iter().zip(&sqrt_w).flat_map(|(a, r)| [*a, *r]).collect();
        let sqrt_w_max = sqrt_w.iter().copied().fold(0.0f64, f64::max);
        let total = data.total_weight();
        let total_sqrt: f64 = sqrt_w.iter().sum();
        let mut cut = accuracy;
        for _ in 0..RELAXED_ATTEMPTS {
            let candidate = LatticeTransform::plan(coords, &data.tables, cut)?;
            if candidate.reach() >= self.transform.reach() {
                return None;
            }
            // Both sums in one block transform (the same bits as two single ones).
            let both = candidate.transform_block(&interleaved, 2);
            let degree: Vec<f64> = both.iter().step_by(2).copied().collect();
            let relaxed_sqrt: Vec<f64> = both.iter().skip(1).step_by(2).copied().collect();
            let gamma = 2.0
                * (self.transform.summation_length() + candidate.summation_length()) as f64
                * f64::EPSILON;
            let dropped = (0..data.len())
                .map(|i| {
                    (self.degree[i] - degree[i]).abs()
                        + sqrt_w[i] * (tight_sqrt[i] - relaxed_sqrt[i]).abs()
                        + gamma * (self.degree[i] + sqrt_w[i] * tight_sqrt[i])
                })
                .fold(0.0f64, f64::max);
            let own = 2.0 * self.transform.cut * (total + sqrt_w_max * total_sqrt);
            let bound = data.c * (dropped + own) / norm_lower;
            if bound <= accuracy {
                return Some((LatticeSum::with_degree(data, candidate, degree), bound));
            }
            cut *= 0.5 * accuracy / bound;
        }
        None
    }
}

impl crate::operators::kernel::sum::KernelSum for LatticeSum {
    fn sums(&self, _data: &crate::operators::kernel::points::KernelData, q: &[f64]) -> Vec<f64> {
        self.transform.transform(q)
    }

    /// [`laplacian_block`](Self::laplacian_block) of one vector (the same bits).
    fn laplacian(
        &self,
        data: &crate::operators::kernel::points::KernelData,
        u: &[f64],
        out: &mut [f64],
    ) -> f64 {
        self.laplacian_block(data, u, out, 1)[0]
    }

    /// Through one block transform, each vector shifted per group of points. The bound per
    /// vector: dropped factors (< the plan's cut on some axis) over the whole oscillation and
    /// recursive-summation rounding over each group's,
    /// `c·(3·cut·Σw·osc(u) + 2·len·ε_mach·max_G osc_G(u)·max_G |S[w]|)`.
    fn laplacian_block(
        &self,
        data: &crate::operators::kernel::points::KernelData,
        u: &[f64],
        out: &mut [f64],
        count: usize,
    ) -> Vec<f64> {
        let ranges = crate::operators::kernel::sum::shifted_laplacian_block(
            data,
            |q, count| self.transform.transform_block(q, count),
            &self.degree,
            u,
            out,
            count,
            self.groups.as_deref(),
        );
        let dropped = 3.0 * self.transform.cut * data.total_weight();
        let gamma = 2.0 * self.transform.summation_length() as f64 * f64::EPSILON;
        ranges
            .chunks_exact(self.degree_max.len())
            .map(|per_group| {
                let lo = per_group.iter().fold(f64::INFINITY, |m, r| m.min(r.0));
                let hi = per_group.iter().fold(f64::NEG_INFINITY, |m, r| m.max(r.1));
                let rounding = per_group
                    .iter()
                    .zip(&self.degree_max)
                    .map(|(r, d)| (r.1 - r.0) * d)
                    .fold(0.0f64, f64::max);
                data.c * (dropped * (hi - lo) + gamma * rounding)
            })
            .collect()
    }

    fn diagonal(&self, data: &crate::operators::kernel::points::KernelData) -> Vec<f64> {
        crate::operators::kernel::sum::diagonal_from_degrees(data, &self.degree)
    }

    fn describe(&self) -> String {
        format!("fast,separable-lattice,reach={}", self.transform.reach())
    }

    fn relaxed(
        &self,
        data: &crate::operators::kernel::points::KernelData,
        accuracy: f64,
    ) -> Option<(Box<dyn crate::operators::kernel::sum::KernelSum>, f64)> {
        self.relaxed_plan(data, accuracy).map(|(plan, bound)| {
            (
                Box::new(plan) as Box<dyn crate::operators::kernel::sum::KernelSum>,
                bound,
            )
        })
    }

    fn is_transform(&self) -> bool {
        true
    }
}
