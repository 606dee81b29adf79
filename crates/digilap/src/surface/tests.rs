//! Extraction against DGtal's counts, adjacency, components and pointels.

use super::*;

fn surface_of(points: &[[usize; 3]], dims: [usize; 3], adj: Adjacency) -> DigitalSurface {
    let mut v = Volume::new(dims, [0; 3], 1.0).unwrap();
    for p in points {
        v.set_local(p[0], p[1], p[2], true).unwrap();
    }
    DigitalSurface::extract(v, adj).unwrap()
}

#[test]
fn single_voxel() {
    let s = surface_of(&[[1, 1, 1]], [3, 3, 3], Adjacency::Interior);
    assert_eq!(s.len(), 6);
    let c = s.cell_counts();
    assert_eq!((c.surfels, c.linels, c.pointels), (6, 12, 8));
    assert_eq!(s.euler_characteristic(), 2);
    assert_eq!(s.components().0, 1);
    // Order: −x, +x, −y, +y, −z, +z of the voxel.
    let normals: Vec<_> = (0..6).map(|i| s.surfel(i).normal()).collect();
    assert_eq!(
        normals,
        vec![
            [-1, 0, 0],
            [1, 0, 0],
            [0, -1, 0],
            [0, 1, 0],
            [0, 0, -1],
            [0, 0, 1]
        ]
    );
    assert_eq!(s.centroid(1), [1.5, 1.0, 1.0]);
    // Each surfel's neighbours are the four surfels of the other axes.
    for id in 0..6 {
        let axis = s.surfel(id).axis;
        for nb in s.neighbors(id) {
            assert_ne!(s.surfel(nb as usize).axis, axis);
        }
    }
}

#[test]
fn voxel_touching_the_border_is_closed_by_the_outside() {
    let s = surface_of(&[[0, 0, 0]], [1, 1, 1], Adjacency::Interior);
    assert_eq!(s.len(), 6);
    assert_eq!(s.euler_characteristic(), 2);
    let full = surface_of(
        &[
            [0, 0, 0],
            [1, 0, 0],
            [0, 1, 0],
            [1, 1, 0],
            [0, 0, 1],
            [1, 0, 1],
            [0, 1, 1],
            [1, 1, 1],
        ],
        [2, 2, 2],
        Adjacency::Interior,
    );
    assert_eq!(full.len(), 24);
    let c = full.cell_counts();
    assert_eq!((c.linels, c.pointels), (48, 26));
    assert_eq!(full.euler_characteristic(), 2);
}

#[test]
fn two_voxels_sharing_an_edge() {
    for adj in [Adjacency::Interior, Adjacency::Exterior] {
        let s = surface_of(&[[1, 1, 1], [2, 2, 1]], [4, 4, 3], adj);
        assert_eq!(s.len(), 12);
        let c = s.cell_counts();
        assert_eq!((c.linels, c.pointels), (23, 14));
        assert_eq!(s.euler_characteristic(), 3);
        let expected = if adj == Adjacency::Interior { 2 } else { 1 };
        assert_eq!(s.components().0, expected, "{adj:?}");
    }
}

#[test]
fn two_voxels_sharing_a_corner() {
    for adj in [Adjacency::Interior, Adjacency::Exterior] {
        let s = surface_of(&[[1, 1, 1], [2, 2, 2]], [4, 4, 4], adj);
        assert_eq!(s.len(), 12);
        let c = s.cell_counts();
        assert_eq!((c.linels, c.pointels), (24, 15));
        assert_eq!(s.euler_characteristic(), 3);
        assert_eq!(s.components().0, 2);
    }
}

#[test]
fn adjacency_is_symmetric_and_index_round_trips() {
    let pts: Vec<[usize; 3]> = (0..60)
        .map(|i| [(i * 7) % 5 + 1, (i * 3) % 4 + 1, (i * 11) % 6 + 1])
        .collect();
    for adj in [Adjacency::Interior, Adjacency::Exterior] {
        let s = surface_of(&pts, [8, 7, 9], adj);
        for id in 0..s.len() {
            let sf = s.surfel(id);
            assert_eq!(s.find(sf.inner, sf.normal()), Some(id as u32));
            assert_eq!(s.find_khalimsky(sf.khalimsky()), Some(id as u32));
            for (m, nb) in s.neighbors(id).into_iter().enumerate() {
                let other = s.neighbors(nb as usize);
                assert!(other.contains(&(id as u32)), "{adj:?}: {id} ↔ {nb}");
                // They share the linel.
                let o = s.surfel(nb as usize);
                assert!((0..4).any(|k| o.edge(k) == sf.edge(m)));
            }
        }
    }
}

#[test]
fn pointel_face_table() {
    assert_eq!(POINTEL_FACES[0], 0);
    assert_eq!(POINTEL_FACES[255], 0);
    assert_eq!(POINTEL_FACES[1], 3);
    assert_eq!(POINTEL_FACES[0b1000_0001], 6);
    assert_eq!(POINTEL_FACES[0b0000_1111], 4);
    assert_eq!(POINTEL_FACES[0b0110_1001], 12);
}
