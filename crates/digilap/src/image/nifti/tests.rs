use super::*;

fn sample() -> Vec<u8> {
    let image = Image::new(
        [3, 2, 2],
        ImageData::I16((0..12).collect()),
        Grid {
            spacing: [0.5, 1.0, 2.0],
            origin: [1.0, -2.0, 3.5],
            ..Grid::default()
        },
    )
    .unwrap();
    nifti_bytes(&image).unwrap()
}

#[test]
fn bytes_round_trip() {
    let bytes = sample();
    let image = parse_nifti(&bytes, NiftiOptions::default()).unwrap();
    assert_eq!(image.dims(), [3, 2, 2]);
    assert_eq!(image.geometry().spacing, [0.5, 1.0, 2.0]);
    assert_eq!(image.geometry().origin, [1.0, -2.0, 3.5]);
    assert!((0..12).all(|i| image.data().value(i) == i as f64));
}

#[test]
fn malformed_headers_are_errors_naming_the_field() {
    let good = sample();
    let with = |offset: usize, patch: &[u8]| {
        let mut b = good.clone();
        b[offset..offset + patch.len()].copy_from_slice(patch);
        b
    };
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (Vec::new(), "348 or 540"),
        (good[..200].to_vec(), "348 or 540"),
        (good[..good.len() - 1].to_vec(), "truncated"),
        (with(0, &100i32.to_le_bytes()), "sizeof_hdr"),
        (with(344, b"abc\0"), "magic"),
        (with(40, &0i16.to_le_bytes()), "dim[0]"),
        (with(42, &(-3i16).to_le_bytes()), "dim[1]"),
        (with(40, &4i16.to_le_bytes()), ""),
        (
            {
                let mut b = with(40, &4i16.to_le_bytes());
                b[48..50].copy_from_slice(&3i16.to_le_bytes());
                b
            },
            "dim[4]",
        ),
        (with(70, &128i16.to_le_bytes()), "datatype"),
        (with(108, &100.0f32.to_le_bytes()), "vox_offset"),
        (with(108, &f32::NAN.to_le_bytes()), "vox_offset"),
        (with(284, &1.0f32.to_le_bytes()), "sheared"),
        (with(280, &0.0f32.to_le_bytes()), "spacing"),
    ];
    for (i, (bytes, needle)) in cases.iter().enumerate() {
        match parse_nifti(bytes, NiftiOptions::default()) {
            Err(e) => assert!(e.to_string().contains(needle), "case {i}: {e}"),
            // dim[0] = 4 with dim[4] = 1 is a valid 3-D image.
            Ok(_) => assert_eq!(i, 7, "case {i} should fail"),
        }
    }
    // Absurd dimensions are refused before any allocation.
    let mut absurd = with(42, &32767i16.to_le_bytes());
    absurd[44..46].copy_from_slice(&32767i16.to_le_bytes());
    absurd[46..48].copy_from_slice(&32767i16.to_le_bytes());
    let e = parse_nifti(&absurd, NiftiOptions::default()).unwrap_err();
    assert!(matches!(e, Error::TooLarge(_)), "{e}");
}
