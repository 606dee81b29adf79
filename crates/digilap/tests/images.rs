//! Images written by an independent writer (nibabel 5, `tests/images/make_images.py`) read back
//! with their values, dims, spacing, origin and direction; selections turn them into the same
//! surfaces and operators as the other inputs.

use digilap::image::{read_nifti, write_nifti, NiftiOptions};
use digilap::operators::{apply_to_vec, KernelEvaluation, KernelOperator};
use digilap::Named;
use digilap::{
    digitize, parse_shape, Adjacency, DigitalSurface, Image, ImageData, NormalField, ScalarType,
    Selection, SurfelMeasures, Volume,
};

fn data(name: &str) -> String {
    format!("{}/../../data/images/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The ramp's value at linear index `n` (x fastest over 6 × 5 × 4).
fn ramp(n: usize, signed: bool) -> f64 {
    let (i, j, k) = (n % 6, (n / 6) % 5, n / 30);
    (i + 6 * j + 30 * k) as f64 - if signed { 40.0 } else { 0.0 }
}

fn check_ramp_geometry(image: &Image, what: &str, tolerance: f64) {
    assert_eq!(image.dims(), [6, 5, 4], "{what}");
    let g = image.geometry();
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tolerance);
    assert!(
        close(&g.spacing, &[0.5, 0.75, 1.25]),
        "{what}: spacing {:?}",
        g.spacing
    );
    assert!(
        close(&g.origin, &[-10.0, 20.5, 3.0]),
        "{what}: origin {:?}",
        g.origin
    );
    let rotation = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let d: Vec<f64> = g.direction.iter().flatten().copied().collect();
    assert!(close(&d, &rotation), "{what}: direction {d:?}");
}

#[test]
fn every_datatype_reads_back_exactly() {
    for (name, t) in [
        ("u8", ScalarType::U8),
        ("i8", ScalarType::I8),
        ("u16", ScalarType::U16),
        ("i16", ScalarType::I16),
        ("u32", ScalarType::U32),
        ("i32", ScalarType::I32),
        ("f32", ScalarType::F32),
        ("f64", ScalarType::F64),
    ] {
        let image = read_nifti(data(&format!("ramp-{name}.nii")), NiftiOptions::default()).unwrap();
        assert_eq!(image.scalar_type(), t, "{name}");
        check_ramp_geometry(&image, name, 0.0);
        let signed = name.starts_with('i');
        for n in 0..120 {
            assert_eq!(image.data().value(n), ramp(n, signed), "{name} voxel {n}");
        }
    }
}

#[test]
fn every_encoding_and_layout_reads_the_same_image() {
    let reference = read_nifti(data("ramp-i16.nii"), NiftiOptions::default()).unwrap();
    for (file, tolerance) in [
        ("ramp-i16.nii.gz", 0.0),
        ("ramp-i16-pair.hdr", 0.0),
        ("ramp-i16-pair.img", 0.0),
        ("ramp-i16-big-endian.nii", 0.0),
        // The quaternion's float32 components: rotation to ~1e-7.
        ("ramp-i16-qform.nii", 1e-6),
    ] {
        let image = read_nifti(data(file), NiftiOptions::default()).unwrap();
        assert_eq!(image.data(), reference.data(), "{file}");
        check_ramp_geometry(&image, file, tolerance);
    }
    let v2 = read_nifti(data("ramp-f32-nifti2.nii"), NiftiOptions::default()).unwrap();
    assert_eq!(v2.scalar_type(), ScalarType::F32);
    check_ramp_geometry(&v2, "nifti2", 0.0);
    assert!((0..120).all(|n| v2.data().value(n) == ramp(n, false)));
    // Image::read picks the reader by extension.
    let (format, by_extension) = Image::read(data("ramp-i16.nii.gz")).unwrap();
    assert_eq!((format.name(), &by_extension), ("nifti", &reference));
}

#[test]
fn scaling_is_applied_when_asked_as_nibabel_does() {
    let raw = read_nifti(data("ramp-i16-scaled.nii"), NiftiOptions::default()).unwrap();
    assert_eq!(raw.scalar_type(), ScalarType::I16);
    let scaled = read_nifti(
        data("ramp-i16-scaled.nii"),
        NiftiOptions {
            apply_scaling: true,
        },
    )
    .unwrap();
    assert_eq!(scaled.scalar_type(), ScalarType::F32);
    let expected: Vec<f64> = std::fs::read_to_string(data("ramp-i16-scaled.txt"))
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(expected.len(), 120);
    for (n, e) in expected.iter().enumerate() {
        assert_eq!(scaled.data().value(n), f64::from(*e as f32), "voxel {n}");
        // And close to the float values the file was made from.
        assert!(
            (e - (ramp(n, false) * 0.37 + 12.5)).abs() < 0.02,
            "voxel {n}"
        );
    }
}

/// Surfels of the Gauss digitization of `spec` at h = 1, as sorted centroids.
fn digitized(spec: &str) -> Vec<[i64; 3]> {
    let shape = parse_shape(spec).unwrap();
    let s = DigitalSurface::extract(
        digitize(shape.as_ref(), &digilap::Digitization::step(1.0)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap();
    sorted_centroids(&s)
}

fn sorted_centroids(s: &DigitalSurface) -> Vec<[i64; 3]> {
    let mut c: Vec<[i64; 3]> = s
        .centroids()
        .iter()
        .map(|p| p.map(|v| (2.0 * v).round() as i64))
        .collect();
    c.sort_unstable();
    c
}

/// nibabel's MGH writer: the four voxel types, gzipped (`.mgz`) or not, the geometry from
/// nibabel's affine (stored as f32 voxel sizes, direction cosines and centre: 1e-5).
#[test]
fn freesurfer_mgh_and_mgz_read_back_exactly() {
    for (name, t) in [
        ("u8.mgz", ScalarType::U8),
        ("i16.mgz", ScalarType::I16),
        ("i16.mgh", ScalarType::I16),
        ("i32.mgz", ScalarType::I32),
        ("f32.mgz", ScalarType::F32),
    ] {
        let (format, image) = Image::read(data(&format!("ramp-{name}"))).unwrap();
        assert_eq!(format, digilap::image::ImageFormat::Mgh);
        assert_eq!(image.scalar_type(), t, "{name}");
        check_ramp_geometry(&image, name, 1e-5);
        let signed = name.starts_with('i');
        for n in 0..120 {
            assert_eq!(image.data().value(n), ramp(n, signed), "{name} voxel {n}");
        }
    }
    // The same label map as NIfTI and as an aseg-like int32 .mgz: the same surface.
    let (_, nifti) = Image::read(data("spheres-u8.nii.gz")).unwrap();
    let (_, mgz) = Image::read(data("spheres-i32.mgz")).unwrap();
    assert_eq!(mgz.dims(), nifti.dims());
    let centroids = |image: &Image| {
        let (volume, _) = image.to_volume(&Selection::Labels(vec![1])).unwrap();
        sorted_centroids(&DigitalSurface::extract(volume, Adjacency::Interior).unwrap())
    };
    assert_eq!(centroids(&mgz), centroids(&nifti));
}

/// Written MGH bytes read back (values and geometry); malformed headers are errors naming the
/// field.
#[test]
fn mgh_bytes_round_trip_and_malformed_headers_are_errors() {
    use digilap::image::{mgh_bytes, parse_mgh};
    let (_, ramp_image) = Image::read(data("ramp-i16.mgh")).unwrap();
    let bytes = mgh_bytes(&ramp_image).unwrap();
    let back = parse_mgh(&bytes).unwrap();
    check_ramp_geometry(&back, "written", 1e-5);
    assert_eq!(back.data(), ramp_image.data());
    let with = |offset: usize, patch: &[u8]| {
        let mut b = bytes.clone();
        b[offset..offset + patch.len()].copy_from_slice(patch);
        b
    };
    for (bytes, needle) in [
        (bytes[..100].to_vec(), "284 bytes"),
        (bytes[..bytes.len() - 1].to_vec(), "truncated"),
        (with(0, &2i32.to_be_bytes()), "version 2"),
        (with(4, &0i32.to_be_bytes()), "width 0"),
        (with(16, &3i32.to_be_bytes()), "3 frames"),
        (with(20, &2i32.to_be_bytes()), "voxel type 2"),
        (with(30, &(-1f32).to_be_bytes()), "spacing"),
        (with(42, &2f32.to_be_bytes()), "rotation"),
    ] {
        let e = parse_mgh(&bytes).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
    // Without the RAS flag: FreeSurfer's defaults (1 mm, LIA, centred on 0).
    let plain = parse_mgh(&with(28, &0i16.to_be_bytes())).unwrap();
    let g = plain.geometry();
    assert_eq!(g.spacing, [1.0; 3]);
    assert_eq!(
        g.direction,
        [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
    );
    assert_eq!(g.origin, [3.0, -2.0, 2.5]);
}

#[test]
fn label_maps_give_each_label_and_the_union() {
    let (_, image) = Image::read(data("spheres-u8.nii.gz")).unwrap();
    assert_eq!(image.dims(), [24, 24, 24]);
    assert_eq!(image.geometry().origin, [-12.0; 3]);
    let labels = image.labels(16).unwrap();
    assert_eq!(labels.len(), 3, "{labels:?}");
    let surface = |selection: Selection| {
        let (volume, _) = image.to_volume(&selection).unwrap();
        DigitalSurface::extract(volume, Adjacency::Interior).unwrap()
    };
    // Each label is the Gauss digitization of its sphere (same surfels, same places).
    let one = surface(Selection::Labels(vec![1]));
    let two = surface(Selection::Labels(vec![2]));
    assert_eq!(sorted_centroids(&one), digitized("sphere:radius=5,cx=-6"));
    assert_eq!(
        sorted_centroids(&two),
        digitized("sphere:radius=4,cx=6,cy=1")
    );
    // The union of the two disjoint spheres: both surfaces, two components.
    let union = surface(Selection::Labels(vec![1, 2]));
    assert_eq!(union.components().0, 2);
    assert_eq!(union.len(), one.len() + two.len());
    let mut both = [sorted_centroids(&one), sorted_centroids(&two)].concat();
    both.sort_unstable();
    assert_eq!(sorted_centroids(&union), both);
    assert_eq!(
        surface(Selection::dgtal(0.0, 2.0)).len(),
        union.len(),
        "]0, 2] is the union"
    );
}

#[test]
fn the_same_object_in_nifti_and_vol_gives_the_same_operator_bit_for_bit() {
    let (_, image) = Image::read(data("spheres-u8.nii.gz")).unwrap();
    let (from_nifti, _) = image.to_volume(&Selection::Labels(vec![1])).unwrap();
    let vol_bytes = from_nifti
        .to_vol_bytes(digilap::volume::VolVersion::Zlib3)
        .unwrap();
    let from_vol = Volume::parse_vol(&vol_bytes).unwrap();
    assert_eq!(from_vol, from_nifti);
    let apply = |v: Volume| {
        let s = DigitalSurface::extract(v, Adjacency::Interior).unwrap();
        let mu = SurfelMeasures::new(&s, &NormalField::trivial(&s)).unwrap();
        let op = KernelOperator::heat(&s, &mu, 3.0, KernelEvaluation::DEFAULT).unwrap();
        let u: Vec<f64> = s.centroids().iter().map(|p| p[0] * p[1] + p[2]).collect();
        apply_to_vec(&op, &u).unwrap()
    };
    let (a, b) = (apply(from_nifti), apply(from_vol));
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn written_nifti_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    for file in ["ramp-f64.nii", "ramp-u16.nii", "spheres-u8.nii.gz"] {
        let (_, image) = Image::read(data(file)).unwrap();
        for out in ["a.nii", "a.nii.gz"] {
            let path = dir.path().join(out);
            write_nifti(&image, &path).unwrap();
            let back = read_nifti(&path, NiftiOptions::default()).unwrap();
            assert_eq!(back, image, "{file} → {out}");
        }
    }
    // A float image keeps its NaN voxels.
    let mut v = vec![1.5f32; 8];
    v[2] = f32::NAN;
    let nan = Image::new([2, 2, 2], ImageData::F32(v), Default::default()).unwrap();
    let path = dir.path().join("nan.nii");
    write_nifti(&nan, &path).unwrap();
    assert_eq!(
        read_nifti(&path, NiftiOptions::default())
            .unwrap()
            .nan_count(),
        1
    );
}

#[test]
fn nrrd_and_metaimage_in_every_encoding_read_the_same_image() {
    let reference = read_nifti(data("ramp-i16.nii"), NiftiOptions::default()).unwrap();
    for file in [
        "ramp-i16-raw.mha",
        "ramp-i16-zlib.mha",
        "ramp-i16-detached.mhd",
        "ramp-i16.nrrd",
        "ramp-i16-gzip.nrrd",
        "ramp-i16-ascii.nrrd",
        "ramp-i16-big-endian.nrrd",
        "ramp-i16-detached-nrrd.nhdr",
    ] {
        let (_, image) = Image::read(data(file)).unwrap();
        assert_eq!(image.scalar_type(), ScalarType::I16, "{file}");
        assert_eq!(image.data(), reference.data(), "{file}");
        check_ramp_geometry(&image, file, 0.0);
    }
    // Every datatype, written by SimpleITK as MetaImage (zlib) and NRRD (raw), equals the
    // NIfTI nibabel wrote.
    for name in ["u8", "i8", "u16", "i16", "u32", "i32", "f32", "f64"] {
        let nifti = read_nifti(data(&format!("ramp-{name}.nii")), NiftiOptions::default()).unwrap();
        for ext in ["mha", "nrrd"] {
            let file = format!("ramp-{name}.{ext}");
            let (_, image) = Image::read(data(&file)).unwrap();
            assert_eq!(image.data(), nifti.data(), "{file}");
            check_ramp_geometry(&image, &file, 0.0);
        }
    }
}

#[test]
fn the_same_label_map_in_every_format_gives_the_same_operator_bit_for_bit() {
    let apply = |file: &str| {
        let (_, image) = Image::read(data(file)).unwrap();
        let (volume, _) = image.to_volume(&Selection::Labels(vec![2])).unwrap();
        let s = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
        let mu = SurfelMeasures::new(&s, &NormalField::trivial(&s)).unwrap();
        let op = KernelOperator::heat(&s, &mu, 2.0, KernelEvaluation::DEFAULT).unwrap();
        let u: Vec<f64> = s.centroids().iter().map(|p| p[0] - 2.0 * p[2]).collect();
        (s.len(), apply_to_vec(&op, &u).unwrap())
    };
    let (n, reference) = apply("spheres-u8.nii.gz");
    assert_eq!(n, digitized("sphere:radius=4,cx=6,cy=1").len());
    for file in ["spheres-u8.mha", "spheres-u8.nrrd"] {
        let (m, values) = apply(file);
        assert_eq!(m, n, "{file}");
        assert!(
            values
                .iter()
                .zip(&reference)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{file}"
        );
    }
}

#[test]
fn dgtal_longvol_and_pgm3d_read_the_ramp() {
    for (file, t, scale, origin) in [
        ("ramp-u32.longvol", ScalarType::U32, 1.0, [1.0, 0.0, 0.0]),
        (
            "ramp-u32-zlib.longvol",
            ScalarType::U32,
            1.0,
            [1.0, 0.0, 0.0],
        ),
        ("ramp-u8-ascii.pgm3d", ScalarType::U8, 1.0, [0.0; 3]),
        ("ramp-u8.pgm3d", ScalarType::U8, 1.0, [0.0; 3]),
        ("ramp-u16.pgm3d", ScalarType::U16, 500.0, [0.0; 3]),
    ] {
        let (_, image) = Image::read(data(file)).unwrap();
        assert_eq!(image.dims(), [6, 5, 4], "{file}");
        assert_eq!(image.scalar_type(), t, "{file}");
        assert_eq!(image.geometry().origin, origin, "{file}");
        assert_eq!(image.geometry().spacing, [1.0; 3], "{file}");
        for n in 0..120 {
            assert_eq!(
                image.data().value(n),
                scale * ramp(n, false),
                "{file} voxel {n}"
            );
        }
    }
}

/// DGtal read each file, kept `]lo, hi]` and wrote the result as `.vol`
/// (`tests/images/make_dgtal_images.py`): digilap's reader and selection keep the same voxels.
#[test]
fn dgtal_thresholds_select_what_dgtal_selects() {
    for (source, lo, hi) in [
        ("ramp-u32.longvol", 50, 100),
        ("ramp-u32-zlib.longvol", 16, 17),
        ("ramp-u8-ascii.pgm3d", 0, 60),
        ("ramp-u8.pgm3d", 29, 89),
    ] {
        let (_, image) = Image::read(data(source)).unwrap();
        let (ours, report) = image
            .to_volume(&Selection::dgtal(f64::from(lo), f64::from(hi)))
            .unwrap();
        let stem = source.replace('.', "-");
        let theirs = Volume::read_vol(data(&format!("dgtal-select-{stem}-{lo}-{hi}.vol"))).unwrap();
        assert_eq!(ours.dims(), theirs.dims(), "{source}");
        assert_eq!(ours.origin(), theirs.origin(), "{source}");
        assert_eq!(ours.data(), theirs.data(), "{source}");
        let direct = (0..120)
            .filter(|&n| ramp(n, false) > f64::from(lo) && ramp(n, false) <= f64::from(hi))
            .count();
        assert_eq!(report.inside, direct, "{source}");
    }
}

/// The two spheres written by DGtal's own `.pgm3d` and `.vol` writers give the surface of the
/// NIfTI label map's union (`.vol` keeps the origin: the same operator bit for bit).
#[test]
fn dgtal_written_spheres_match_the_label_map() {
    let heat = |volume: Volume| {
        let s = DigitalSurface::extract(volume, Adjacency::Interior).unwrap();
        let mu = SurfelMeasures::new(&s, &NormalField::trivial(&s)).unwrap();
        let op = KernelOperator::heat(&s, &mu, 2.0, KernelEvaluation::DEFAULT).unwrap();
        let u: Vec<f64> = s.centroids().iter().map(|p| p[0] - 2.0 * p[2]).collect();
        (sorted_centroids(&s), apply_to_vec(&op, &u).unwrap())
    };
    let union = Selection::Labels(vec![1, 2]);
    let (_, labels) = Image::read(data("spheres-u8.nii.gz")).unwrap();
    let (reference, values) = heat(labels.to_volume(&union).unwrap().0);
    let (_, vol) = Image::read(data("spheres-dgtal.vol")).unwrap();
    let (centroids, vol_values) = heat(vol.to_volume(&Selection::NonZero).unwrap().0);
    assert_eq!(centroids, reference);
    assert!(values
        .iter()
        .zip(&vol_values)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    let (_, pgm) = Image::read(data("spheres-dgtal.pgm3d")).unwrap();
    assert_eq!(pgm.dims(), [24; 3]);
    let (centroids, _) = heat(pgm.to_volume(&Selection::dgtal(128.0, 255.0)).unwrap().0);
    // `.pgm3d` has no origin: the same surface, 12 voxels up each axis.
    let shifted: Vec<[i64; 3]> = reference.iter().map(|c| c.map(|x| x + 24)).collect();
    assert_eq!(centroids, shifted);
}

#[test]
fn malformed_text_headers_are_errors() {
    use digilap::image::{parse_metaimage, parse_nrrd};
    let nrrd = std::fs::read(data("ramp-i16.nrrd")).unwrap();
    let text = String::from_utf8_lossy(&nrrd).to_string();
    let header_end = text.find("\n\n").unwrap();
    let header = &text[..header_end];
    let payload = &nrrd[header_end + 2..];
    let with = |from: &str, to: &str| {
        let mut b = header.replace(from, to).into_bytes();
        b.extend_from_slice(b"\n\n");
        b.extend_from_slice(payload);
        b
    };
    for (bytes, needle) in [
        (with("type: short", "type: long long"), "type"),
        (with("dimension: 3", "dimension: 4"), "dimension"),
        (with("sizes: 6 5 4", "sizes: 6 5"), "sizes"),
        (with("sizes: 6 5 4", "sizes: 6 5 40"), "truncated"),
        (with("encoding: raw", "encoding: bzip2"), "encoding"),
        (with("endian: little\n", ""), "endian"),
        (with("(0,0.5,0)", "(0,0.5,0.5)"), "sheared"),
        (b"NRRX0004\n".to_vec(), "magic"),
    ] {
        let e = parse_nrrd(&bytes).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
    let mha = std::fs::read(data("ramp-i16-raw.mha")).unwrap();
    let cut = mha
        .windows(15)
        .position(|w| w == b"ElementDataFile")
        .unwrap();
    let (head, rest) = mha.split_at(cut);
    let head = String::from_utf8_lossy(head).to_string();
    let with = |from: &str, to: &str| [head.replace(from, to).as_bytes(), rest].concat();
    for (bytes, needle) in [
        (with("NDims = 3", "NDims = 2"), "NDims"),
        (
            with("ElementType = MET_SHORT", "ElementType = MET_LONG"),
            "ElementType",
        ),
        (with("DimSize = 6 5 4", "DimSize = 6 5 400"), "truncated"),
        (with("DimSize = 6 5 4", "DimSize = 6 0 4"), "DimSize"),
        (
            with("CompressedData = False", "CompressedData = True"),
            "zlib",
        ),
        (
            with("ObjectType = Image", "ObjectType = Mesh"),
            "ObjectType",
        ),
    ] {
        let e = parse_metaimage(&bytes).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
}

/// A header promising 10¹³ voxels or more is a size error (`TooLarge`, the C ABI's `DIGILAP_TOO_LARGE`)
/// in every format, raised before anything is allocated, and names the file.
#[test]
fn absurd_dimensions_are_too_large_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let mut nifti = vec![0u8; 352];
    nifti[0..4].copy_from_slice(&348i32.to_le_bytes());
    // dim[0] = 3, then three extents (i16 in NIfTI-1): 30000³ = 2.7·10¹³ voxels.
    for (k, d) in [3i16, 30_000, 30_000, 30_000].into_iter().enumerate() {
        nifti[40 + 2 * k..42 + 2 * k].copy_from_slice(&d.to_le_bytes());
    }
    nifti[70..72].copy_from_slice(&2i16.to_le_bytes()); // datatype: uint8
    nifti[72..74].copy_from_slice(&8i16.to_le_bytes()); // bitpix
    for k in 0..4 {
        nifti[76 + 4 * k..80 + 4 * k].copy_from_slice(&1f32.to_le_bytes()); // qfac, spacing
    }
    nifti[108..112].copy_from_slice(&352f32.to_le_bytes()); // vox_offset
    nifti[344..348].copy_from_slice(b"n+1\0");
    nifti.extend_from_slice(b"abcd");
    let mut mgh = vec![0u8; 284];
    for (k, v) in [1i32, 100_000, 100_000, 100_000, 1, 0]
        .into_iter()
        .enumerate()
    {
        mgh[4 * k..4 * k + 4].copy_from_slice(&v.to_be_bytes()); // version, dims, frames, uchar
    }
    mgh.extend_from_slice(b"abcd");
    let files: [(&str, Vec<u8>); 6] = [
        (
            "absurd.vol",
            b"X: 100000\nY: 100000\nZ: 100000\nVoxel-Size: 1\nInt-Endian: 0123\nVoxel-Endian: 0\nAlpha-Color: 0\nVersion: 2\n.\nabcd".to_vec(),
        ),
        (
            "absurd.mha",
            b"ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nabcd".to_vec(),
        ),
        (
            "absurd.nrrd",
            b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\nabcd".to_vec(),
        ),
        (
            "absurd-gzip.nrrd",
            b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100000 100000 100000\nencoding: gzip\n\nabcd".to_vec(),
        ),
        ("absurd.nii", nifti),
        ("absurd.mgh", mgh),
    ];
    for (name, bytes) in files {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let e = Image::read(&path).unwrap_err();
        assert!(matches!(e, digilap::Error::TooLarge(_)), "{name}: {e}");
        assert!(e.to_string().contains(name), "{name}: {e}");
        if name.ends_with(".vol") {
            let e = Volume::read_vol(&path).unwrap_err();
            assert!(matches!(e, digilap::Error::TooLarge(_)), "{name}: {e}");
        }
    }
}
