//! Readers against files written by independent tools, selections, limits.

use super::*;

/// A grey ramp: voxel `(i, j, k)` holds `i + 10·j + 100·k` in type `t`.
fn ramp(t: ScalarType) -> Image {
    let dims = [10, 10, 3];
    let values: Vec<f64> = (0..300).map(f64::from).collect();
    let data = match t {
        ScalarType::U8 => ImageData::U8(values.iter().map(|&v| v as u8).collect()),
        ScalarType::I8 => ImageData::I8(values.iter().map(|&v| (v - 128.0) as i8).collect()),
        ScalarType::U16 => ImageData::U16(values.iter().map(|&v| v as u16).collect()),
        ScalarType::I16 => ImageData::I16(values.iter().map(|&v| v as i16).collect()),
        ScalarType::U32 => ImageData::U32(values.iter().map(|&v| v as u32).collect()),
        ScalarType::I32 => ImageData::I32(values.iter().map(|&v| v as i32).collect()),
        ScalarType::F32 => ImageData::F32(values.iter().map(|&v| v as f32).collect()),
        ScalarType::F64 => ImageData::F64(values.clone()),
    };
    Image::new(dims, data, Grid::default()).unwrap()
}

#[test]
fn dgtal_thresholds_count_like_a_direct_count() {
    for t in [
        ScalarType::U16,
        ScalarType::I32,
        ScalarType::F32,
        ScalarType::F64,
    ] {
        let image = ramp(t);
        for (lo, hi) in [
            (0.0, 299.0),
            (-1.0, 0.0),
            (128.0, 255.0),
            (17.0, 17.0),
            (17.5, 18.0),
        ] {
            let direct = (0..300)
                .filter(|&v| f64::from(v) > lo && f64::from(v) <= hi)
                .count();
            let s = Selection::dgtal(lo, hi);
            assert_eq!(
                image.count_selected(&s).unwrap().inside,
                direct,
                "{t:?} ]{lo},{hi}]"
            );
            let (volume, report) = image.to_volume(&s).unwrap();
            assert_eq!(volume.inside_count(), direct);
            assert_eq!(report.inside, direct);
        }
    }
}

#[test]
fn nan_is_never_inside_and_is_counted() {
    let mut v = vec![1.0f32; 8];
    v[3] = f32::NAN;
    v[5] = f32::NAN;
    let image = Image::new([2, 2, 2], ImageData::F32(v), Grid::default()).unwrap();
    assert_eq!(image.nan_count(), 2);
    assert_eq!(image.value_range(), Some((1.0, 1.0)));
    let (volume, report) = image.to_volume(&Selection::at_least(-1e30)).unwrap();
    assert_eq!((report.inside, report.nan), (6, 2));
    assert_eq!(volume.inside_count(), 6);
    assert!(image.labels(100).is_none());
}

#[test]
fn labels_are_counted_and_selected() {
    let v: Vec<u16> = (0..27).map(|i| [0, 3, 7][i % 3]).collect();
    let image = Image::new([3, 3, 3], ImageData::U16(v), Grid::default()).unwrap();
    assert_eq!(image.labels(10), Some(vec![(0, 9), (3, 9), (7, 9)]));
    assert_eq!(image.labels(2), None);
    let (one, _) = image.to_volume(&Selection::Labels(vec![7])).unwrap();
    let (both, _) = image.to_volume(&Selection::Labels(vec![3, 7])).unwrap();
    assert_eq!((one.inside_count(), both.inside_count()), (9, 18));
    // The union is the voxels of either label.
    let (three, _) = image.to_volume(&Selection::Labels(vec![3])).unwrap();
    for i in 0..27 {
        let d = |v: &Volume| v.data()[i] != 0;
        assert_eq!(d(&both), d(&one) || d(&three));
    }
}

#[test]
fn every_geometry_is_carried_to_the_volume() {
    let base = ramp(ScalarType::U8);
    let with = |g: Grid| Image::new(base.dims(), base.data().clone(), g).unwrap();
    // Anisotropic, rotated and off-lattice images keep their grid (lattice origin 0, the
    // grid carries the origin) and round-trip through `from_volume`.
    for g in [
        Grid {
            spacing: [0.5, 0.5, 1.25],
            ..Grid::default()
        },
        Grid {
            direction: [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            origin: [1.0, 2.0, 3.0],
            ..Grid::default()
        },
        Grid {
            spacing: [0.5; 3],
            origin: [0.25, 0.0, 0.0],
            ..Grid::default()
        },
    ] {
        let (v, report) = with(g).to_volume(&Selection::NonZero).unwrap();
        assert_eq!((v.grid(), v.origin()), (&g, [0; 3]));
        assert_eq!(report.inside, 299);
        assert_eq!(Image::from_volume(&v).geometry(), &g);
    }
    // On the lattice: h = spacing, lattice origin = origin / spacing.
    let on = with(Grid {
        spacing: [0.5; 3],
        origin: [-1.0, 2.0, 0.5],
        ..Grid::default()
    });
    let (v, _) = on.to_volume(&Selection::NonZero).unwrap();
    assert_eq!((v.h(), v.origin()), (0.5, [-2, 4, 1]));
    assert_eq!(Image::from_volume(&v).geometry().origin, [-1.0, 2.0, 0.5]);
    // Invalid geometries do not make an image.
    let bad = Grid {
        spacing: [1.0, f64::NAN, 1.0],
        ..Grid::default()
    };
    assert!(Image::new(base.dims(), base.data().clone(), bad).is_err());
    let skew = Grid {
        direction: [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ..Grid::default()
    };
    assert!(Image::new(base.dims(), base.data().clone(), skew).is_err());
}

#[test]
fn vol_files_keep_their_grey_values_and_select_like_volumes() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/bunny-32.vol");
    let image = Image::read_vol(path).unwrap();
    let volume = Volume::read_vol(path).unwrap();
    // Several grey levels; "non-zero" is exactly the volume's inside.
    let labels = image.labels(256).unwrap();
    assert!(labels.len() > 2, "{labels:?}");
    let (selected, report) = image.to_volume(&Selection::NonZero).unwrap();
    assert_eq!(selected, volume);
    assert_eq!(report.inside, 6808);
    let zero = labels.iter().find(|l| l.0 == 0).map_or(0, |l| l.1);
    assert_eq!(zero + report.inside, 35 * 35 * 35);
    // DGtal's default threshold ]128, 255] keeps the voxels above 128 only.
    let above: usize = labels.iter().filter(|l| l.0 > 128).map(|l| l.1).sum();
    assert_eq!(
        image
            .count_selected(&Selection::dgtal(128.0, 255.0))
            .unwrap()
            .inside,
        above
    );
}

#[test]
fn raw_files_in_every_type_and_endianness() {
    let dir = tempfile::tempdir().unwrap();
    for t in ScalarType::ALL {
        let image = ramp(t);
        for big in [false, true] {
            let mut bytes = Vec::new();
            for i in 0..image.data().len() {
                macro_rules! put {
                    ($v:expr) => {
                        bytes.extend(if big {
                            $v.to_be_bytes().to_vec()
                        } else {
                            $v.to_le_bytes().to_vec()
                        })
                    };
                }
                match image.data() {
                    ImageData::U8(v) => put!(v[i]),
                    ImageData::I8(v) => put!(v[i]),
                    ImageData::U16(v) => put!(v[i]),
                    ImageData::I16(v) => put!(v[i]),
                    ImageData::U32(v) => put!(v[i]),
                    ImageData::I32(v) => put!(v[i]),
                    ImageData::F32(v) => put!(v[i]),
                    ImageData::F64(v) => put!(v[i]),
                }
            }
            let path = dir.path().join(format!("{}-{big}.raw", t.name()));
            std::fs::write(&path, &bytes).unwrap();
            let back = Image::read_raw(&path, image.dims(), t, big).unwrap();
            assert_eq!(back, image, "{t:?} big-endian {big}");
            assert!(Image::read_raw(&path, [10, 10, 4], t, big).is_err());
        }
        assert_eq!(t.name().parse::<ScalarType>().unwrap(), t);
    }
}
