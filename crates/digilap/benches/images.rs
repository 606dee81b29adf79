//! Reading images: a 512³ `u16` NIfTI, gzipped, read and thresholded, against decompressing the
//! same file with flate2 alone (the floor any reader has to pay). Target: ≤ 1.5×.

use criterion::{criterion_group, criterion_main, Criterion};
use digilap::image::{read_nifti, write_nifti, NiftiOptions};
use digilap::{Grid, Image, ImageData, Selection};
use std::io::Read;
use std::time::Duration;

/// A CT-like 512³ volume: a ball of "bone" (1200 + texture) in soft tissue (a gradient below 200).
fn ct_like(n: usize) -> Image {
    let c = n as i64 / 2;
    let r2 = (n as i64 / 3).pow(2);
    let mut v = Vec::with_capacity(n * n * n);
    for z in 0..n as i64 {
        for y in 0..n as i64 {
            for x in 0..n as i64 {
                let d2 = (x - c).pow(2) + (y - c).pow(2) + (z - c).pow(2);
                v.push(if d2 <= r2 {
                    1200 + (x % 16) as u16
                } else {
                    ((y + z) % 200) as u16
                });
            }
        }
    }
    Image::new([n; 3], ImageData::U16(v), Grid::default()).unwrap()
}

fn nifti_gzip_512(c: &mut Criterion) {
    let n = 512;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ct.nii.gz");
    write_nifti(&ct_like(n), &path).unwrap();
    let compressed = std::fs::read(&path).unwrap();
    eprintln!(
        "512³ u16 NIfTI: {} MB raw, {:.1} MB gzipped",
        2 * n * n * n / 1_000_000,
        compressed.len() as f64 / 1e6
    );
    let mut g = c.benchmark_group("nifti_u16_512_gzip");
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    g.bench_function("flate2_decompress_only", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(2 * n * n * n + 400);
            flate2::read::MultiGzDecoder::new(&compressed[..])
                .read_to_end(&mut out)
                .unwrap();
            out.len()
        })
    });
    g.bench_function("read_nifti_and_threshold", |b| {
        b.iter(|| {
            let image = read_nifti(&path, NiftiOptions::default()).unwrap();
            let (volume, _) = image.to_volume(&Selection::dgtal(1000.0, 65535.0)).unwrap();
            volume.inside_count()
        })
    });
    g.finish();
}

criterion_group!(benches, nifti_gzip_512);
criterion_main!(benches);
