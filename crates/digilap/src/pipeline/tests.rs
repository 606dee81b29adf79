//! The recipe's documented scale rules, refusals and storages.

use super::*;
use crate::shape::parse_shape;

fn sphere(h: f64) -> Recipe {
    Recipe::new(Input::Shape {
        shape: parse_shape("sphere").unwrap(),
        grid: Grid::with_spacing([h; 3]).unwrap(),
    })
}

#[test]
fn scales_follow_the_documented_rules() {
    let p = sphere(0.1).prepare(&[OperatorKind::Heat]).unwrap();
    let (h, l) = (p.scales.h, p.scales.length_scale);
    assert_eq!(h, 0.1);
    assert!((p.scales.t - 0.1 * l * l * (h / l).powf(1.0 / 3.0)).abs() < 1e-15);
    assert!((p.scales.ii_radius - l * (h / l).powf(0.33)).abs() < 1e-15);
    assert_eq!(p.operator_options().t, KernelTime::Value(p.scales.t));
    assert_eq!(p.integral_invariant().radius, p.scales.ii_radius);
}

#[test]
fn fixed_radius_and_time_are_kept() {
    let mut recipe = sphere(0.1);
    recipe.ii.radius = Some(0.3);
    recipe.operator.t = KernelTime::Value(0.02);
    let p = recipe.prepare(&[]).unwrap();
    assert_eq!((p.scales.ii_radius, p.scales.t), (0.3, 0.02));
    let mut recipe = sphere(0.1);
    recipe.ii.radius = Some(f64::NAN);
    assert!(matches!(
        recipe.prepare(&[]),
        Err(Error::InvalidArgument(_))
    ));
}

#[test]
fn the_operator_has_the_prepared_scale_and_the_laplacian_of_the_sphere() {
    let p = sphere(0.1).prepare(&[OperatorKind::Heat]).unwrap();
    let op = p.operator(OperatorKind::Heat, None, None).unwrap();
    assert!(
        op.parameters().starts_with(&format!("t={},", p.scales.t)),
        "{}",
        op.parameters()
    );
    // L·1 = 0.
    let ones = vec![1.0; op.len()];
    let mut out = vec![0.0; op.len()];
    op.apply(&ones, &mut out).unwrap();
    assert!(out.iter().all(|v| v.abs() < 1e-8), "{:?}", &out[..4]);
}

#[test]
fn inputs_without_what_a_choice_needs_are_refused_before_any_work() {
    let mask = || {
        let mut v = Volume::new([4, 4, 4], [0; 3], 1.0).unwrap();
        v.set_local(1, 1, 1, true).unwrap();
        Input::Voxels(Voxels::from(v))
    };
    let mut recipe = Recipe::new(mask());
    recipe.positions = Positions::Interpolated;
    assert!(recipe.prepare(&[]).is_err());
    let mut recipe = Recipe::new(mask());
    recipe.normals = NormalSource::Exact;
    assert!(recipe.prepare(&[]).is_err());
    let mut recipe = Recipe::new(mask());
    recipe.normals = NormalSource::Gradient;
    assert!(recipe.prepare(&[]).is_err());
    let p = Recipe::new(mask()).prepare(&[]).unwrap();
    assert_eq!(p.surface.len(), 6);
    assert_eq!(p.position_mode(), PositionMode::Centroid);
}

#[test]
fn a_sparse_storage_gives_the_same_surface() {
    let dense = sphere(0.1).prepare(&[]).unwrap();
    let mut recipe = sphere(0.1);
    recipe.storage = Storage::Sparse;
    let sparse = recipe.prepare(&[]).unwrap();
    assert!(sparse.surface.voxels().dense().is_none());
    assert_eq!(dense.surface.len(), sparse.surface.len());
    assert_eq!(dense.scales, sparse.scales);
}
