//! Kernel operators against the all-pairs reference, their properties and bounds.

use super::cells::Truncated;
use super::grid::{GridSum, GridTransform};
use super::lattice::{LatticeSum, LatticeTransform};
use super::*;
use crate::numeric::vec3::bounding_box;
use crate::{parse_shape, Adjacency, Digitization, NormalField};

/// The heat operator's data on the unit sphere at h = 0.1 with exact measures.
fn sphere_data(t: f64) -> (KernelData, Vec<f64>) {
    sphere_data_on(t, crate::Grid::isotropic(0.1).unwrap())
}

/// The same on any grid.
fn sphere_data_on(t: f64, grid: crate::Grid) -> (KernelData, Vec<f64>) {
    let shape = parse_shape("sphere").unwrap();
    let surface = DigitalSurface::extract(
        crate::digitize(shape.as_ref(), &Digitization::on(grid)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    let mu = SurfelMeasures::new(&surface, &NormalField::exact(&surface, shape.as_ref())).unwrap();
    let data = KernelData::new(centroid_lattice(&surface), mu.values().to_vec(), t);
    let u = surface
        .centroids()
        .iter()
        .map(|p| (p[2]).cos() + p[0] * p[0])
        .collect();
    (data, u)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn separate_surfaces_are_shifted_per_group_and_meet_the_tolerance() {
    // 12 small balls far apart: u = x oscillates over [−1, 1] while each ball sees 0.1, so
    // a global shift would put the passes' rounding bound above ε·max|Lu|.
    let shape = parse_shape("spheres:n=12,r=0.05,seed=3").unwrap();
    let h = 0.01;
    let surface = DigitalSurface::extract(
        crate::digitize(shape.as_ref(), &Digitization::step(h).by_bricks()).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    assert_eq!(surface.components().0, 12);
    let mu = SurfelMeasures::new(&surface, &NormalField::exact(&surface, shape.as_ref())).unwrap();
    let t = 3.0 * h * h;
    let data = KernelData::new(centroid_lattice(&surface), mu.values().to_vec(), t);
    let Geometry::Lattice { coords, .. } = &data.geometry else {
        unreachable!()
    };
    // Separate groups put the cut at its floor; the groups are the balls.
    assert_eq!(lattice::factor_cut(&data), lattice::FACTOR_CUT_FLOOR);
    let plan = LatticeTransform::plan(coords, &data.tables, lattice::FACTOR_CUT_FLOOR).unwrap();
    let groups = lattice::point_groups(coords, [plan.reach(); 3]);
    let (label, count) = (groups.label, groups.count);
    // Balls closer than the reach share a group; each ball is in one group.
    assert!((2..=12).contains(&count), "{count}");
    let (_, components) = surface.components();
    let mut group_of = [u32::MAX; 12];
    for (c, l) in components.iter().zip(&label) {
        let g = &mut group_of[*c as usize];
        assert!(*g == u32::MAX || *g == *l);
        *g = *l;
    }
    // Groups are separated by more than the reach on some axis.
    for i in (0..surface.len()).step_by(97) {
        for j in (0..surface.len()).step_by(89) {
            if label[i] != label[j] {
                let far = (0..3).any(|a| (coords[a][i] - coords[a][j]).abs() > plan.reach() as i32);
                assert!(far, "{i} {j}");
            }
        }
    }
    let strategy = LatticeSum::new(&data, plan);
    let u: Vec<f64> = surface.centroids().iter().map(|p| p[0]).collect();
    let mut fast = vec![0.0; data.len()];
    let bound = strategy.laplacian(&data, &u, &mut fast);
    let mut exact = vec![0.0; data.len()];
    AllPairs.laplacian(&data, &u, &mut exact);
    let error = max_diff(&fast, &exact);
    let tolerance = 1e-9;
    assert!(error <= bound, "{error:e} > bound {bound:e}");
    assert!(meets_tolerance(bound, &fast, tolerance), "{bound:e}");
    // The same vector in a block of three (the others scaled) gives the same bound.
    let block: Vec<f64> = [1.0, -2.0, 0.5]
        .iter()
        .flat_map(|s| u.iter().map(move |x| s * x))
        .collect();
    let mut out = vec![0.0; 3 * data.len()];
    let bounds = strategy.laplacian_block(&data, &block, &mut out, 3);
    assert_eq!(bounds[0], bound);
    assert!((bounds[1] - 2.0 * bound).abs() <= 1e-12 * bound);
    assert!(max_diff(&out[..data.len()], &fast) == 0.0);
}

#[test]
fn every_strategy_matches_all_pairs_within_its_bound() {
    // A narrow kernel (truncation skips most pairs) and the paper's width.
    let anisotropic = crate::Grid::with_spacing([0.08, 0.1, 0.13]).unwrap();
    for (t, grid) in [
        (0.004, crate::Grid::isotropic(0.1).unwrap()),
        (0.1 * 0.1f64.cbrt(), crate::Grid::isotropic(0.1).unwrap()),
        (0.004, anisotropic),
        (0.1 * 0.13f64.cbrt(), anisotropic),
    ] {
        let (data, u) = sphere_data_on(t, grid);
        let n = data.len();
        let mut exact = vec![0.0; n];
        assert_eq!(AllPairs.laplacian(&data, &u, &mut exact), 0.0);
        let scale = sum::max_abs(&exact);
        let exact_sums = AllPairs.sums(&data, &data.weights);
        let exact_diagonal = AllPairs.diagonal(&data);
        let (lo, hi) = bounding_box(&data.points());
        let grid = GridTransform::plan(n, lo, hi, t, 1e-13, true)
            .unwrap()
            .unwrap();
        let Geometry::Lattice { coords, .. } = &data.geometry else {
            unreachable!()
        };
        let lattice =
            LatticeTransform::plan(coords, &data.tables, lattice::factor_cut(&data)).unwrap();
        let strategies: Vec<(&str, Box<dyn KernelSum>)> = vec![
            ("truncated", Box::new(Truncated::new(1e-10))),
            ("grid", Box::new(GridSum::new(&data, grid))),
            ("lattice", Box::new(LatticeSum::new(&data, lattice))),
        ];
        for (name, s) in strategies {
            let mut out = vec![0.0; n];
            let bound = s.laplacian(&data, &u, &mut out);
            let err = max_diff(&out, &exact);
            assert!(
                err <= bound.max(1e-12 * scale),
                "{name} t {t}: {err} > {bound}"
            );
            assert!(err <= 1e-9 * scale, "{name} t {t}: {err} vs {scale}");
            let sums = s.sums(&data, &data.weights);
            assert!(
                max_diff(&sums, &exact_sums) <= 1e-9 * sum::max_abs(&exact_sums),
                "{name} t {t}: sums"
            );
            let diagonal = s.diagonal(&data);
            assert!(
                max_diff(&diagonal, &exact_diagonal) <= 1e-9 * sum::max_abs(&exact_diagonal),
                "{name} t {t}: diagonal"
            );
        }
    }
}

/// The tolerance-free factor cut of the lattice passes shortens their reach and at most
/// doubles their a-posteriori bound; both results agree within the bounds.
#[test]
fn the_factor_cut_at_most_doubles_the_lattice_bound() {
    for t in [0.005, 0.02] {
        let (data, u) = sphere_data(t);
        let Geometry::Lattice { coords, .. } = &data.geometry else {
            unreachable!("centroids are on the lattice")
        };
        let cut = lattice::factor_cut(&data);
        assert!(
            cut > lattice::FACTOR_CUT_FLOOR && cut <= 1e-14,
            "cut {cut:e}"
        );
        let plan = |cut| LatticeTransform::plan(coords, &data.tables, cut).unwrap();
        let (floor, derived) = (plan(lattice::FACTOR_CUT_FLOOR), plan(cut));
        assert!(derived.reach() < floor.reach(), "t = {t}");
        let (floor, derived) = (
            LatticeSum::new(&data, floor),
            LatticeSum::new(&data, derived),
        );
        let n = data.len();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        let bound_floor = floor.laplacian(&data, &u, &mut a);
        let bound_derived = derived.laplacian(&data, &u, &mut b);
        assert!(
            bound_derived <= 2.0 * bound_floor,
            "{bound_derived:e} vs {bound_floor:e}"
        );
        assert!(max_diff(&a, &b) <= bound_floor + bound_derived, "t = {t}");
    }
}

#[test]
fn truncation_keeps_one_cell_index_per_radius() {
    let (data, u) = sphere_data(0.004);
    let truncated = Truncated::new(1e-10);
    let r1 = sum::radius(data.t, sum::laplacian_exponent(&data, 1e-10));
    let r2 = sum::radius(data.t, sum::laplacian_exponent(&data, 1e-10) + 7.0);
    assert!(r2 < data.diameter, "the test needs truncating radii");
    let (a, b) = (truncated.cells(&data, r1), truncated.cells(&data, r2));
    assert!(!Arc::ptr_eq(&a, &b));
    // Alternating radii (threads applying different vectors) find their own index again.
    assert!(Arc::ptr_eq(&a, &truncated.cells(&data, r1)));
    assert!(Arc::ptr_eq(&b, &truncated.cells(&data, r2)));
    // Applications from two threads at once agree with a sequential one.
    let mut seq = vec![0.0; data.len()];
    truncated.laplacian(&data, &u, &mut seq);
    let (x, y) = rayon::join(
        || {
            let mut o = vec![0.0; data.len()];
            truncated.laplacian(&data, &u, &mut o);
            o
        },
        || {
            let mut o = vec![0.0; data.len()];
            truncated.laplacian(&data, &u, &mut o);
            o
        },
    );
    assert_eq!(x, seq);
    assert_eq!(y, seq);
}

#[test]
fn one_truncation_formula() {
    // R² = 4t·max(1, ln(mass/target)): e^{−R²/4t}·mass = target when the log exceeds 1.
    let (t, mass, target) = (0.02, 3.0e4, 1e-9);
    let r = sum::radius(t, sum::tail_exponent(mass, target));
    assert!((mass * (-r * r / (4.0 * t)).exp() / target - 1.0).abs() < 1e-12);
    assert_eq!(sum::tail_exponent(1.0, 0.9), 1.0);
}

#[test]
fn csr_rows_sum_to_zero_and_match_apply() {
    let (data, u) = sphere_data(0.01);
    let op = KernelOperator {
        name: "heat".into(),
        evaluation: KernelEvaluation::Exact,
        plan: Arc::new(AllPairs),
        data: Arc::new(data),
        approximation: None,
    };
    let csr = op.to_csr(0.0).unwrap();
    assert_eq!(csr.nnz(), op.len() * op.len());
    let mut by_csr = vec![0.0; op.len()];
    csr.mul_vec(&u, &mut by_csr).unwrap();
    let mut by_apply = vec![0.0; op.len()];
    op.apply(&u, &mut by_apply).unwrap();
    assert!(max_diff(&by_csr, &by_apply) <= 1e-10 * sum::max_abs(&by_apply));
    let ones = vec![1.0; op.len()];
    csr.mul_vec(&ones, &mut by_csr).unwrap();
    assert!(sum::max_abs(&by_csr) < 1e-9);
    // Dropping small kernel factors keeps the rows at zero and fewer entries.
    let dropped = op.to_csr(1e-3).unwrap();
    assert!(dropped.nnz() < csr.nnz());
    dropped.mul_vec(&ones, &mut by_csr).unwrap();
    assert!(sum::max_abs(&by_csr) < 1e-9);
}

#[test]
fn the_cell_indexed_csr_equals_the_all_pairs_one_bit_for_bit() {
    // Lattice and general points, drop tolerances from keeping most pairs to keeping none
    // (drop > 1 leaves the zero diagonal alone).
    for geometry in ["lattice", "points"] {
        let (mut data, _) = sphere_data(0.01);
        if geometry == "points" {
            let p = data.points();
            data.geometry = Geometry::Points {
                coords: [0, 1, 2].map(|a| p.iter().map(|x| x[a]).collect()),
            };
        }
        let op = KernelOperator {
            name: "heat".into(),
            evaluation: KernelEvaluation::Exact,
            plan: Arc::new(AllPairs),
            data: Arc::new(data),
            approximation: None,
        };
        for drop in [1e-300, 1e-12, 1e-3, 0.5, 2.0] {
            let fast = op.truncated_csr(drop, true).unwrap();
            let reference = op.truncated_csr(drop, false).unwrap();
            assert_eq!(fast.row_ptr, reference.row_ptr, "{geometry} {drop}");
            assert_eq!(fast.cols, reference.cols, "{geometry} {drop}");
            assert_eq!(
                fast.vals.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                reference
                    .vals
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>(),
                "{geometry} {drop}"
            );
            if drop == 2.0 {
                assert_eq!(fast.nnz(), op.len());
            }
        }
    }
}
