//! A sparse set of small, disjoint balls: the test case of sparse volumes (a few surfels in a
//! huge box).

use super::{norm, square_range, sub, Aabb, ImplicitShape};
use crate::error::{ensure_positive, Error, Result};
use crate::numeric::{Interval, SplitMix};
use std::collections::HashMap;

/// Largest number of balls of a [`SphereSet`].
pub const MAX_SPHERES: usize = 1_000_000;
/// Largest number of registration cells per axis.
const MAX_CELLS: usize = 256;
/// Interval queries over more cells than this return the global range `[−r², 3r²]`.
const MAX_QUERY_CELLS: usize = 512;

/// `n` disjoint balls of radius `r`, centred uniformly at random in `[−1 + r, 1 − r]³` with
/// centres at least `4r` apart (dart throwing with a seeded generator, so the same parameters
/// give the same balls on every machine).
///
/// `f(x) = min(3r², minᵢ |x − cᵢ|² − r²)`: exactly the distance form of the nearest ball where
/// any ball is within `2r`, the constant `3r²` elsewhere (continuous, since `|x − c|² − r² = 3r²`
/// at distance `2r`). Balls are registered in a uniform grid of cells by their `2r`
/// neighbourhoods, so values cost `O(balls per cell)` and interval enclosures over small boxes
/// are tight (large boxes get `[−r², 3r²]`); the projection is onto the nearest ball (closed
/// form), exact because the balls are disjoint and `2r` apart.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereSet {
    centres: Vec<[f64; 3]>,
    radius: f64,
    seed: u64,
    grid: CellGrid,
    cell_start: Vec<u32>,
    cell_balls: Vec<u32>,
}

/// The registration cells: a cube of `cells³` cells of side `cell` from `low` on every axis.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CellGrid {
    low: f64,
    cell: f64,
    cells: usize,
}

impl CellGrid {
    /// The cell index of coordinate `v` along an axis, clamped to the grid.
    fn index(&self, v: f64) -> usize {
        (((v - self.low) / self.cell).floor().max(0.0) as usize).min(self.cells - 1)
    }

    /// Whether the box `[a, b]` misses the grid.
    fn misses(&self, a: [f64; 3], b: [f64; 3]) -> bool {
        let top = self.low + self.cell * self.cells as f64;
        (0..3).any(|k| b[k] < self.low || a[k] > top)
    }

    /// The linear index of cell `c`.
    fn linear(&self, c: [usize; 3]) -> usize {
        c[0] + self.cells * (c[1] + self.cells * c[2])
    }
}

impl SphereSet {
    /// `count` balls (1 ≤ count ≤ [`MAX_SPHERES`]) of radius `radius` (0 < r ≤ 0.25) from
    /// `seed`. Fails when the balls cannot be placed `4r` apart (after `100·count` tries).
    pub fn new(count: usize, radius: f64, seed: u64) -> Result<SphereSet> {
        let r = ensure_positive("radius", radius)?;
        if !(1..=MAX_SPHERES).contains(&count) || r > 0.25 {
            return Err(Error::InvalidArgument(format!(
                "a sphere set needs 1 ≤ n ≤ {MAX_SPHERES} and 0 < r ≤ 0.25, got n = {count}, \
                 r = {r}"
            )));
        }
        let min_distance = 4.0 * r;
        let mut placed: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let key = |c: [f64; 3]| c.map(|v| (v / min_distance).floor() as i64);
        let mut centres: Vec<[f64; 3]> = Vec::with_capacity(count);
        let mut rng = SplitMix(seed);
        let mut tries = 0usize;
        while centres.len() < count {
            tries += 1;
            if tries > 100 * count {
                return Err(Error::InvalidArgument(format!(
                    "cannot place {count} balls of radius {r} 4r apart in [−1, 1]³"
                )));
            }
            let c = [0; 3].map(|_| -1.0 + r + (2.0 - 2.0 * r) * rng.next_f64());
            let k = key(c);
            let near = (-1..=1).any(|dz| {
                (-1..=1).any(|dy| {
                    (-1..=1).any(|dx| {
                        placed
                            .get(&[k[0] + dx, k[1] + dy, k[2] + dz])
                            .is_some_and(|list| {
                                list.iter()
                                    .any(|&i| norm(sub(centres[i as usize], c)) < min_distance)
                            })
                    })
                })
            });
            if !near {
                placed.entry(k).or_default().push(centres.len() as u32);
                centres.push(c);
            }
        }
        // Registration cells: about one ball per cell, no smaller than a 2r neighbourhood.
        let low = -1.0 - r;
        let span = 2.0 + 2.0 * r;
        let target = (count as f64).cbrt().ceil().max(1.0);
        let cell = (span / target).max(4.0 * r);
        let cells = ((span / cell).ceil() as usize).clamp(1, MAX_CELLS);
        let grid = CellGrid {
            low,
            cell: cell.max(span / cells as f64),
            cells,
        };
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); cells * cells * cells];
        for (i, c) in centres.iter().enumerate() {
            let lo = c.map(|v| grid.index(v - 2.0 * r));
            let hi = c.map(|v| grid.index(v + 2.0 * r));
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        lists[grid.linear([x, y, z])].push(i as u32);
                    }
                }
            }
        }
        let mut cell_start = Vec::with_capacity(lists.len() + 1);
        let mut cell_balls = Vec::new();
        cell_start.push(0u32);
        for l in lists {
            cell_balls.extend_from_slice(&l);
            cell_start.push(cell_balls.len() as u32);
        }
        Ok(SphereSet {
            centres,
            radius: r,
            seed,
            grid,
            cell_start,
            cell_balls,
        })
    }

    /// `3r²`, the value far from every ball.
    fn cap(&self) -> f64 {
        3.0 * (self.radius * self.radius)
    }

    /// The balls' centres.
    pub fn centres(&self) -> &[[f64; 3]] {
        &self.centres
    }

    /// The balls' common radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The cell index range `[lo, hi]` per axis of the box `[a, b]`, or `None` when the box
    /// misses the grid.
    fn cell_range(&self, a: [f64; 3], b: [f64; 3]) -> Option<([usize; 3], [usize; 3])> {
        if self.grid.misses(a, b) {
            return None;
        }
        Some((a.map(|v| self.grid.index(v)), b.map(|v| self.grid.index(v))))
    }

    fn balls_in(&self, cell: [usize; 3]) -> &[u32] {
        let c = self.grid.linear(cell);
        &self.cell_balls[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }

    /// The ball nearest to `x` among those registered at `x`, with its `|x − c|² − r²`.
    fn nearest(&self, x: [f64; 3]) -> Option<(usize, f64)> {
        let (cell, _) = self.cell_range(x, x)?;
        let r2 = self.radius * self.radius;
        self.balls_in(cell)
            .iter()
            .map(|&i| {
                let d = sub(x, self.centres[i as usize]);
                (i as usize, d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - r2)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

impl ImplicitShape for SphereSet {
    fn describe(&self) -> String {
        format!(
            "spheres:n={},r={},seed={}",
            self.centres.len(),
            self.radius,
            self.seed
        )
    }

    fn value(&self, x: [f64; 3]) -> f64 {
        let cap = self.cap();
        self.nearest(x).map_or(cap, |(_, v)| v.min(cap))
    }

    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let cap = self.cap();
        match self.nearest(x) {
            Some((i, v)) if v < cap => sub(x, self.centres[i]).map(|d| 2.0 * d),
            _ => [0.0; 3],
        }
    }

    fn hessian(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        let cap = self.cap();
        let s = match self.nearest(x) {
            Some((_, v)) if v < cap => 2.0,
            _ => 0.0,
        };
        [[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]]
    }

    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        // The nearest ball: registered here, or (far from every ball) the nearest of all.
        let i = match self.nearest(x) {
            Some((i, _)) => i,
            None => (0..self.centres.len())
                .min_by(|&a, &b| {
                    norm(sub(x, self.centres[a])).total_cmp(&norm(sub(x, self.centres[b])))
                })
                .unwrap_or(0),
        };
        let c = self.centres[i];
        let d = sub(x, c);
        let n = norm(d);
        if n == 0.0 {
            return [c[0], c[1], c[2] + self.radius];
        }
        let s = self.radius / n;
        [c[0] + s * d[0], c[1] + s * d[1], c[2] + s * d[2]]
    }

    fn bounds(&self) -> Aabb {
        let r = self.radius;
        let mut b = Aabb {
            min: [f64::INFINITY; 3],
            max: [f64::NEG_INFINITY; 3],
        };
        for c in &self.centres {
            for a in 0..3 {
                b.min[a] = b.min[a].min(c[a] - r);
                b.max[a] = b.max[a].max(c[a] + r);
            }
        }
        b
    }

    fn area(&self) -> Option<f64> {
        Some(4.0 * std::f64::consts::PI * self.radius * self.radius * self.centres.len() as f64)
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        let r2 = self.radius * self.radius;
        let cap = self.cap();
        let Some((a, b)) = self.cell_range(lo, hi) else {
            return Interval::new(cap, cap);
        };
        let cells: usize = (0..3).map(|k| b[k] - a[k] + 1).product();
        if cells > MAX_QUERY_CELLS {
            return Interval::new(-r2, cap);
        }
        // Balls whose 2r neighbourhood misses the box exceed 3r² on it: they change nothing.
        let (mut low, mut high) = (cap, cap);
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    for &i in self.balls_in([x, y, z]) {
                        let c = self.centres[i as usize];
                        let mut acc = Interval::new(-r2, -r2);
                        for k in 0..3 {
                            acc = acc + square_range(lo[k] - c[k], hi[k] - c[k]);
                        }
                        low = low.min(acc.lo);
                        high = high.min(acc.hi);
                    }
                }
            }
        }
        Interval::new(low, high)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::parse_shape;

    /// `min(3r², minᵢ |x − cᵢ|² − r²)` over every ball, without the cells.
    fn brute_force(set: &SphereSet, x: [f64; 3]) -> f64 {
        let r2 = set.radius() * set.radius();
        set.centres()
            .iter()
            .map(|&c| {
                let d = sub(x, c);
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - r2
            })
            .fold(3.0 * r2, f64::min) // r2 = r·r, as the shape's cap
    }

    #[test]
    fn values_are_the_nearest_balls_distance_form_exactly() {
        let set = SphereSet::new(500, 0.02, 9).unwrap();
        assert_eq!(set.centres().len(), 500);
        let mut rng = SplitMix(77);
        for (i, &c) in set.centres().iter().enumerate() {
            assert!(c.iter().all(|v| v.abs() <= 1.0 - 0.02));
            for &d in &set.centres()[..i] {
                assert!(norm(sub(c, d)) >= 4.0 * 0.02);
            }
        }
        let mut inside = 0;
        for k in 0..20_000 {
            let x = if k % 2 == 0 {
                [0; 3].map(|_| -1.1 + 2.2 * rng.next_f64())
            } else {
                // Near a ball, where the sign changes.
                let c = set.centres()[k % 500];
                [0, 1, 2].map(|a| c[a] + 0.05 * (rng.next_f64() - 0.5))
            };
            let v = set.value(x);
            assert_eq!(v, brute_force(&set, x), "{x:?}");
            inside += usize::from(v <= 0.0);
        }
        assert!(inside > 1000, "{inside}");
        // Deterministic, and its description is its spec.
        let again = parse_shape(&set.describe()).unwrap();
        assert_eq!(again.describe(), set.describe());
        assert_eq!(again.value([0.1, 0.2, 0.3]), set.value([0.1, 0.2, 0.3]));
        assert_ne!(
            SphereSet::new(500, 0.02, 10).unwrap().centres(),
            set.centres()
        );
    }

    #[test]
    fn small_boxes_are_decided_and_crowded_sets_are_refused() {
        let set = SphereSet::new(200, 0.03, 2).unwrap();
        let c = set.centres()[17];
        let h = 0.002;
        // A voxel box at the centre is inside, one far from every ball outside.
        let inner = set.interval(c.map(|v| v - h), c.map(|v| v + h));
        assert!(inner.hi < 0.0, "{inner:?}");
        let far = set.interval([1.2; 3], [1.3; 3]);
        assert!(far.lo > 0.0, "{far:?}");
        assert!(SphereSet::new(100_000, 0.2, 1).is_err());
        assert!(SphereSet::new(0, 0.01, 1).is_err());
        assert!(SphereSet::new(10, f64::NAN, 1).is_err());
    }
}
