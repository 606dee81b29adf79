//! A subject's ShapeDNA table: a synthetic 256³ 1 mm aseg (an ellipsoid per label BrainPrint's
//! structures use, at adult volumes), its 25 structures with k = 50 by the default operator,
//! against the naive route — each structure selected from the whole image and run through the
//! recipe on the whole box (no label pass, no crop). Target: the table ≤ 10 s on 2 cores.

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::pipeline::{Input, Recipe};
use digilap::shape_dna::{aseg_structures, shape_dna, ShapeDnaOptions};
use digilap::spectral::{first_eigenpairs, EigenOptions};
use digilap::{Grid, Image, ImageData, Selection};
use std::time::Duration;

/// (label, volume in mm³) of an adult's aseg structures.
const VOLUMES: [(i32, f64); 35] = [
    (4, 9000.0),
    (5, 400.0),
    (7, 14000.0),
    (8, 52000.0),
    (10, 7500.0),
    (11, 3600.0),
    (12, 5000.0),
    (13, 1800.0),
    (14, 900.0),
    (15, 1600.0),
    (16, 21000.0),
    (17, 4000.0),
    (18, 1600.0),
    (24, 1000.0),
    (26, 500.0),
    (28, 4000.0),
    (31, 600.0),
    (43, 9000.0),
    (44, 400.0),
    (46, 14000.0),
    (47, 52000.0),
    (49, 7500.0),
    (50, 3600.0),
    (51, 5000.0),
    (52, 1800.0),
    (53, 4000.0),
    (54, 1600.0),
    (58, 500.0),
    (60, 4000.0),
    (63, 600.0),
    (251, 500.0),
    (252, 250.0),
    (253, 250.0),
    (254, 250.0),
    (255, 600.0),
];

/// Each label an ellipsoid in its own 64³ cell of a 256³ image (axes from a fixed sequence).
fn synthetic_aseg() -> Image {
    let n = 256;
    let cell = 64;
    let mut data = vec![0i32; n * n * n];
    for (i, &(label, volume)) in VOLUMES.iter().enumerate() {
        let origin = [i % 4, (i / 4) % 4, i / 16].map(|c| (c * cell) as f64);
        let shape = [
            1.0 + 0.3 * ((i * 7) % 5) as f64 / 4.0,
            1.0,
            1.0 - 0.25 * ((i * 3) % 4) as f64 / 3.0,
        ];
        let scale =
            (3.0 * volume / (4.0 * std::f64::consts::PI * shape.iter().product::<f64>())).cbrt();
        let axes = shape.map(|a| (a * scale).min(cell as f64 / 2.0 - 2.0));
        let centre = origin.map(|o| o + cell as f64 / 2.0 + 0.3);
        for z in 0..cell {
            for y in 0..cell {
                for x in 0..cell {
                    let p = [x, y, z].map(|v| v as f64);
                    let q = [0, 1, 2].map(|a| (origin[a] + p[a] - centre[a]) / axes[a]);
                    if q.iter().map(|v| v * v).sum::<f64>() <= 1.0 {
                        let [gx, gy, gz] = [0, 1, 2].map(|a| origin[a] as usize + [x, y, z][a]);
                        data[(gz * n + gy) * n + gx] = label;
                    }
                }
            }
        }
    }
    Image::new([n; 3], ImageData::I32(data), Grid::default()).unwrap()
}

/// The naive route: each structure's selection over the whole image, its recipe on the whole box.
fn naive_table(image: &Image, k: usize) -> usize {
    let options = ShapeDnaOptions::default();
    let mut computed = 0;
    for s in aseg_structures() {
        let input = Input::Image {
            image: image.clone(),
            selection: Selection::Labels(s.labels.clone()),
            spacing: None,
        };
        let Ok(prepared) = Recipe::new(input).prepare(&[options.operator]) else {
            continue;
        };
        let estimates = prepared.estimates().unwrap();
        let op = prepared
            .operator(options.operator, None, Some(&estimates))
            .unwrap();
        computed += first_eigenpairs(op.as_ref(), k, &EigenOptions::default())
            .unwrap()
            .len();
    }
    computed
}

fn subject_table(c: &mut Criterion) {
    let image = synthetic_aseg();
    let structures = aseg_structures();
    let options = ShapeDnaOptions::default();
    let rows = shape_dna(&image, &structures, &options).unwrap();
    let surfels: usize = rows.iter().map(|r| r.surfels).sum();
    eprintln!(
        "synthetic aseg: {} structures, {surfels} surfels, k = {}",
        rows.len(),
        options.k
    );
    assert!(rows.iter().all(|r| r.error.is_none()));
    let mut g = c.benchmark_group("shape_dna_aseg_256");
    g.sample_size(10).measurement_time(Duration::from_secs(40));
    g.bench_function("shape_dna", |b| {
        b.iter(|| shape_dna(&image, &structures, &options).unwrap().len())
    });
    g.bench_function("naive_whole_box_per_structure", |b| {
        b.iter(|| naive_table(&image, options.k))
    });
    g.finish();
}

criterion_group!(benches, subject_table);
criterion_main!(benches);
