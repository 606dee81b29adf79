//! Separable sums against direct sums.

use super::*;

/// Pseudo-random lattice points (with repeated columns and rows) against direct sums.
fn check(t: f64, step: [f64; 3], count: usize, extent: i32) {
    let coords = crate::operators::kernel::points::random_lattice(
        0x1234_5678,
        count,
        [extent, extent, extent / 3 + 1],
    );
    let span = extent as usize + 2;
    let tables: [Vec<f64>; 3] = step.map(|h| {
        (0..=span)
            .map(|d| (-(d as f64 * h).powi(2) / (4.0 * t)).exp())
            .collect()
    });
    let q: Vec<f64> = (0..count).map(|i| ((i * 7 % 13) as f64) - 6.0).collect();
    let scale: f64 = q.iter().map(|v| v.abs()).sum();
    let direct: Vec<f64> = (0..count)
        .map(|i| {
            (0..count)
                .map(|j| {
                    let d = |a: usize| (coords[a][i] - coords[a][j]).unsigned_abs() as usize;
                    tables[0][d(0)] * tables[1][d(1)] * tables[2][d(2)] * q[j]
                })
                .sum()
        })
        .collect();
    // The per-axis counts are the exact entry counts of every order's plan.
    let reach = tables.each_ref().map(|t| reach_of(t, FACTOR_CUT_FLOOR));
    for order in AXIS_ORDERS {
        let plan = LatticeTransform::plan_order(&coords, &tables, order, FACTOR_CUT_FLOOR).unwrap();
        let first = AxisCounts::new(&coords, order[2], reach[order[2]]);
        let last = AxisCounts::new(&coords, order[0], reach[order[0]]);
        assert_eq!(first.entries as usize, plan.active_y.len(), "{order:?}");
        let second: usize = plan
            .intervals
            .iter()
            .map(|&(a, b, _)| (b - a) as usize)
            .sum();
        assert_eq!(last.entries as usize, second, "{order:?}");
        let last_adds: usize = plan
            .ordered_x_range
            .iter()
            .map(|&(a, b)| (b - a) as usize)
            .sum();
        assert_eq!(last.window_adds as usize, last_adds, "{order:?}");
    }
    // Every axis order (each has its own sparse supports), and the planned one.
    let best = LatticeTransform::plan(&coords, &tables, FACTOR_CUT_FLOOR).unwrap();
    for plan in AXIS_ORDERS
        .iter()
        .map(|&o| LatticeTransform::plan_order(&coords, &tables, o, FACTOR_CUT_FLOOR).unwrap())
        .chain([best])
    {
        let fast = plan.transform(&q);
        let worst = (0..count).fold(0.0f64, |m, i| m.max((fast[i] - direct[i]).abs() / scale));
        assert!(worst < 1e-14, "t = {t}, reach {:?}: {worst:e}", plan.reach);
        // A block of 15 vectors (groups of 8, 4, 2 and 1 lanes: q, its reverse, q², …) is
        // 15 single transforms, bit for bit.
        let vectors: Vec<Vec<f64>> = (0..15)
            .map(|j| {
                (0..count)
                    .map(|i| match j % 3 {
                        0 => q[i] * (j + 1) as f64,
                        1 => q[count - 1 - i] - j as f64,
                        _ => q[i] * q[(i + j) % count],
                    })
                    .collect()
            })
            .collect();
        let width = vectors.len();
        let mut interleaved = vec![0.0; width * count];
        for (j, v) in vectors.iter().enumerate() {
            for (i, x) in v.iter().enumerate() {
                interleaved[width * i + j] = *x;
            }
        }
        let block = plan.transform_block(&interleaved, width);
        for (j, v) in vectors.iter().enumerate() {
            let single = plan.transform(v);
            for (i, x) in single.iter().enumerate() {
                assert_eq!(
                    block[width * i + j].to_bits(),
                    x.to_bits(),
                    "vector {j}, point {i}"
                );
            }
        }
    }
}

#[test]
fn separable_sums_equal_direct_sums() {
    // Wide kernel (no cut) and a narrow one (the cut at FACTOR_CUT_FLOOR is active).
    check(0.5, [0.1; 3], 700, 40);
    check(0.002, [0.1; 3], 700, 40);
    // Anisotropic steps: each pass uses its own axis' table (whatever the axis order).
    check(0.5, [0.05, 0.1, 0.2], 700, 40);
    check(0.004, [0.1, 0.03, 0.07], 700, 40);
    // A sparse shell: a narrow kernel in a wide box, where most columns are inactive at a
    // level and rows need several disjoint x intervals.
    check(0.01, [0.1; 3], 1500, 240);
    check(0.01, [0.1, 0.2, 0.05], 1500, 240);
    let table: Vec<f64> = (0..=60).map(|d| (-(d as f64).powi(2)).exp()).collect();
    let narrow = LatticeTransform::plan(
        &[vec![0, 50], vec![0, 0], vec![0, 0]],
        &[table.clone(), table.clone(), table],
        FACTOR_CUT_FLOOR,
    )
    .unwrap();
    assert_eq!(narrow.reach(), 7, "exp(−49) ≥ 1e-24 > exp(−64)");
    assert_eq!(narrow.transform(&[1.0, 2.0]), vec![1.0, 2.0]);
}
