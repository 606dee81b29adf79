//! Every operator kind once, with its needs.

use super::OperatorKind;
use crate::names::Named;

#[test]
fn all_lists_every_kind_once_with_its_needs() {
    assert_eq!(OperatorKind::ALL.len(), 9);
    for (i, k) in OperatorKind::ALL.into_iter().enumerate() {
        assert_eq!(k.name().parse::<OperatorKind>().ok(), Some(k));
        assert!(!OperatorKind::ALL[..i].contains(&k), "{k:?} twice");
    }
    // The heat kinds need measures, mesh-projected the shape, the mesh kinds the mesh.
    let needs: Vec<(bool, bool, bool)> = OperatorKind::ALL
        .iter()
        .map(|k| (k.needs_measures(), k.needs_shape(), k.needs_mesh()))
        .collect();
    assert_eq!(
        needs,
        [
            (false, false, false),
            (false, false, true),
            (false, false, true),
            (false, true, true),
            (true, false, false),
            (true, false, false),
            (false, false, true),
            (false, false, true),
            (false, false, true)
        ]
    );
    let pointels: Vec<OperatorKind> = OperatorKind::ALL
        .into_iter()
        .filter(|k| k.acts_on_pointels())
        .collect();
    assert_eq!(pointels, [OperatorKind::Polygonal]);
    assert!(OperatorKind::Polygonal.needs_normals());
}
