//! Sub-voxel positions, measured: a sphere and a torus sampled as grey images (a signed distance
//! stored as `f32`, and an 8-bit partial-volume image `u8 = clamp(128 − 64·d/h)`), thresholded at
//! the surface, with surfels at their centroids or at the interpolated iso-surface crossings.
//! For every operator, the l2 and l∞ errors of `L(cos z)` against the exact Laplace–Beltrami
//! operator (II normals and measures, the paper's `t`; II radius `3·h^0.33`, `0.6·h^0.33` on the
//! torus), and the mean angle errors of the II normals and of the grey levels' gradient
//! (`subvoxel::gradient_normals`) against the exact normal at the surfel's position.
//!
//! `cargo run --release --example subvoxel_table` prints the markdown table of docs/guide.md (sub-voxel positions).

use digilap::ground_truth::GroundTruth;
use digilap::image::{Bound, Grid, ImageData};
use digilap::operators::{apply_to_vec, build_operator, OperatorInputs, OperatorKind};
use digilap::subvoxel::{gradient_normals, place, PositionMode};
use digilap::Named;
use digilap::{
    parse_shape, Adjacency, DigitalSurface, Image, IntegralInvariant, LatticeBox, NormalField,
    Selection, SurfelMeasures,
};

/// Signed distance to the unit sphere or to the torus `R = 1, r = 0.4`.
fn sdf(shape: &str, p: [f64; 3]) -> f64 {
    match shape {
        "sphere" => (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0,
        _ => {
            let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0;
            (q * q + p[2] * p[2]).sqrt() - 0.4
        }
    }
}

/// The sampled image (`f32` distance or `u8` partial volume) and the selection of its inside.
fn image(shape: &str, spec: &str, h: f64, bytes: bool) -> (Image, Selection) {
    let bounds = parse_shape(spec).unwrap().bounds();
    let domain = LatticeBox::covering(bounds, h, 3).unwrap();
    let dims = domain.dims().unwrap();
    let mut values = Vec::with_capacity(dims[0] * dims[1] * dims[2]);
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let p = [i, j, k].map(|v| v as i64);
                let x = [0, 1, 2].map(|a| h * (domain.min[a] + p[a]) as f64);
                values.push(sdf(shape, x));
            }
        }
    }
    let grid = Grid {
        spacing: [h; 3],
        origin: domain.min.map(|v| v as f64 * h),
        ..Grid::default()
    };
    if bytes {
        let data = values
            .iter()
            .map(|d| (128.0 - 64.0 * d / h).round().clamp(0.0, 255.0) as u8)
            .collect();
        let image = Image::new(dims, ImageData::U8(data), grid).unwrap();
        (image, Selection::dgtal(128.0, 255.0))
    } else {
        let data = values.iter().map(|&d| d as f32).collect();
        let image = Image::new(dims, ImageData::F32(data), grid).unwrap();
        let inside = Selection::Threshold {
            lo: Bound::Unbounded,
            hi: Bound::Closed(0.0),
        };
        (image, inside)
    }
}

/// Every operator kind (`mesh-projected` projects onto the exact shape, which is known here).
const OPERATORS: &[OperatorKind] = &OperatorKind::ALL;

fn main() {
    let function = digilap::expr::Expr::parse("cos(z)").unwrap();
    println!(
        "| shape | image | h | n | positions | II angle ° | gradient angle ° | {} |",
        {
            let names: Vec<String> = OPERATORS
                .iter()
                .map(|k| format!("{} l2 / l∞", k.name()))
                .collect();
            names.join(" | ")
        }
    );
    println!(
        "|---|---|---|---:|---|---:|---:|{}",
        "---:|".repeat(OPERATORS.len())
    );
    for (shape, spec) in [("sphere", "sphere"), ("torus", "torus:R=1,r=0.4")] {
        let exact_shape = parse_shape(spec).unwrap();
        for h in [0.1, 0.05, 0.025] {
            for bytes in [false, true] {
                let (image, selection) = image(shape, spec, h, bytes);
                let (volume, _) = image.to_volume(&selection).unwrap();
                let base = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
                // DGtal's radius 3·h^0.33 assumes an object of unit size; the torus' tube has
                // radius 0.4, so its balls are 5 times smaller.
                let k = if shape == "torus" { 0.6 } else { 3.0 };
                let ii = IntegralInvariant::new(k, 0.33, h).unwrap();
                let normals = NormalField::integral_invariant(&base, &ii).unwrap();
                let mu = SurfelMeasures::new(&base, &normals).unwrap();
                for mode in [PositionMode::Centroid, PositionMode::Interpolated] {
                    let s = place(base.clone(), &image, &selection, mode).unwrap();
                    let exact = NormalField::exact(&s, exact_shape.as_ref());
                    let (angle, _) = normals.angle_errors_deg(&exact).unwrap();
                    let (gradient_angle, _) = gradient_normals(&s, &image)
                        .unwrap()
                        .angle_errors_deg(&exact)
                        .unwrap();
                    let truth = GroundTruth::new(&s, exact_shape.as_ref(), &function).unwrap();
                    let inputs = OperatorInputs {
                        surface: &s,
                        mesh: None,
                        measures: Some(&mu),
                        shape: Some(exact_shape.as_ref()),
                        normals: None,
                    };
                    let errors: Vec<String> = OPERATORS
                        .iter()
                        .map(|&k| {
                            let op = build_operator(k, &inputs, &Default::default()).unwrap();
                            let lu = apply_to_vec(op.as_ref(), &truth.values).unwrap();
                            let (l2, linf) = truth.errors(&lu).unwrap();
                            format!("{l2:.4} / {linf:.3}")
                        })
                        .collect();
                    println!(
                        "| {shape} | {} | {h} | {} | {} | {angle:.3} | {gradient_angle:.3} | {} |",
                        if bytes { "u8" } else { "f32" },
                        s.len(),
                        mode.name(),
                        errors.join(" | ")
                    );
                }
            }
        }
    }
}
