//! The fuzz targets' bodies, shared by the cargo-fuzz binaries (`fuzz/fuzz_targets/`) and by the
//! regression test that replays the committed corpus and crash reproducers under `cargo test`
//! (`tests/fuzz_regressions.rs`). Each body must return normally for every input: an error is
//! fine, a panic, abort, hang or unbounded allocation is a bug.
#![allow(dead_code)]

use digilap::{Adjacency, DigitalSurface, Volume};
use digilap_ffi::*;
use std::ffi::CString;
use std::ptr::{null, null_mut};

/// Largest surface (surfels) on which the bodies run the expensive operations.
const SMALL_SURFACE: usize = 2_000;

/// `.vol` bytes: parse; a valid small volume is re-encoded in both versions and must read back
/// equal, and its surface is extracted.
pub fn vol_reader(data: &[u8]) {
    if let Ok(image) = digilap::Image::parse_vol(data) {
        if small(&image) {
            select(&image);
        }
    }
    let Ok(volume) = Volume::parse_vol(data) else {
        return;
    };
    let d = volume.dims();
    if d[0] * d[1] * d[2] > 1 << 18 {
        return;
    }
    for version in [
        digilap::volume::VolVersion::Raw2,
        digilap::volume::VolVersion::Zlib3,
    ] {
        let bytes = volume
            .to_vol_bytes(version)
            .expect("encoding a parsed volume");
        let again = Volume::parse_vol(&bytes).expect("reading back an encoded volume");
        assert_eq!(again.dims(), volume.dims());
        assert_eq!(again.data(), volume.data());
        assert_eq!(again.origin(), volume.origin());
    }
    let _ = DigitalSurface::extract(volume, Adjacency::Interior);
}

/// NIfTI bytes (scaled and not): a valid small image is re-encoded and must read back with the
/// same dims and type, and its non-zero selection becomes a volume of the same count.
pub fn nifti_reader(data: &[u8]) {
    use digilap::image::{nifti_bytes, parse_nifti, NiftiOptions};
    for apply_scaling in [false, true] {
        let Ok(image) = parse_nifti(data, NiftiOptions { apply_scaling }) else {
            continue;
        };
        if small(&image) {
            if let Ok(bytes) = nifti_bytes(&image) {
                let again = parse_nifti(&bytes, NiftiOptions::default()).expect("own NIfTI");
                assert_eq!(again.dims(), image.dims());
                assert_eq!(again.scalar_type(), image.scalar_type());
            }
            select(&image);
        }
    }
}

/// DGtal `.longvol` bytes.
pub fn longvol_reader(data: &[u8]) {
    if let Ok(image) = digilap::Image::parse_longvol(data) {
        if small(&image) {
            select(&image);
        }
    }
}

/// DGtal `.pgm3d` bytes (ASCII and binary).
pub fn pgm3d_reader(data: &[u8]) {
    if let Ok(image) = digilap::Image::parse_pgm3d(data) {
        if small(&image) {
            select(&image);
        }
    }
}

/// NRRD bytes (attached data).
pub fn nrrd_reader(data: &[u8]) {
    if let Ok(image) = digilap::image::parse_nrrd(data) {
        if small(&image) {
            select(&image);
        }
    }
}

/// MetaImage bytes (`ElementDataFile = LOCAL`).
pub fn metaimage_reader(data: &[u8]) {
    if let Ok(image) = digilap::image::parse_metaimage(data) {
        if small(&image) {
            select(&image);
        }
    }
}

/// FreeSurfer MGH bytes (`.mgh`; `.mgz` is the same after gzip).
pub fn mgh_reader(data: &[u8]) {
    if let Ok(image) = digilap::image::parse_mgh(data) {
        if small(&image) {
            select(&image);
        }
    }
}

fn small(image: &digilap::Image) -> bool {
    let d = image.dims();
    d[0] * d[1] * d[2] <= 1 << 18
}

/// Range, labels and selections of a parsed image: a volume keeps exactly the count reported.
fn select(image: &digilap::Image) {
    use digilap::Selection;
    let _ = image.value_range();
    let _ = image.labels(1 << 16);
    for s in [
        Selection::NonZero,
        Selection::dgtal(0.0, 100.0),
        Selection::Labels(vec![1]),
    ] {
        let counted = image.count_selected(&s).expect("a valid selection");
        if let Ok((volume, report)) = image.to_volume(&s) {
            assert_eq!(volume.inside_count(), report.inside);
            assert_eq!(report, counted);
        }
    }
}

/// Text: as a shape spec (evaluated, and digitized when the grid is small) and as an
/// expression (evaluated at a few points).
pub fn shape_spec(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(expr) = digilap::expr::Expr::parse(text) {
        for p in [
            [0.0, 0.0, 0.0],
            [1.0, -2.0, 0.5],
            [f64::NAN, 1e308, -1e-308],
        ] {
            let _ = expr.value(p);
        }
    }
    let Ok(shape) = digilap::parse_shape(text) else {
        return;
    };
    for p in [[0.0, 0.0, 0.0], [0.3, -0.2, 0.9], [1e300, 0.0, 0.0]] {
        let _ = (shape.value(p), shape.gradient(p), shape.project(p));
    }
    let b = shape.bounds();
    for h in [0.5, 0.2] {
        let cells: f64 = (0..3).map(|a| (b.max[a] - b.min[a]) / h + 5.0).product();
        if cells.is_finite() && cells < 2e5 {
            if let Ok(v) = digilap::digitize(shape.as_ref(), &digilap::Digitization::step(h)) {
                let _ = DigitalSurface::extract(v, Adjacency::Interior);
            }
        }
    }
}

/// Reads fuzz bytes as typed values (zeros once exhausted).
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let (&b, rest) = self.0.split_first().unwrap_or((&0, &[]));
        self.0 = rest;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    /// Mostly interesting doubles: NaN, ±∞, 0, negatives, tiny, huge, ordinary.
    fn f64(&mut self) -> f64 {
        match self.u8() % 12 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => -1.0,
            5 => 1e-300,
            6 => 1e300,
            7 => f64::from_bits(u64::from(self.u32()) << 32 | u64::from(self.u32())),
            k => f64::from(k) * 0.25 * f64::from(self.u8()) / 255.0,
        }
    }
    fn int(&mut self) -> i32 {
        i32::from(self.u8() as i8) % 9
    }
    /// A buffer length around `need`: 0, exact, one short, one long, or arbitrary (small).
    fn len(&mut self, need: usize) -> usize {
        match self.u8() % 5 {
            0 => 0,
            1 | 2 => need,
            3 => need.saturating_sub(1),
            _ => need + 1,
        }
    }
}

/// The shape-descriptor and signature entry points on a small fuzzed label image: fuzzed
/// structures (absent labels, empty lists), options (k, operator, components, NaN tolerance),
/// indices and buffer lengths.
fn shape_dna_calls(
    b: &mut Bytes,
    ctx: *mut digilap_context,
    check: &dyn Fn(digilap_status) -> digilap_status,
) {
    let dims = [b.u8() % 12, b.u8() % 12, b.u8() % 12].map(usize::from);
    let n = dims[0] * dims[1] * dims[2];
    // Labels 0..3 in runs, so that structures have a few voxels.
    let run = usize::from(b.u8() % 7) + 1;
    let labels: Vec<i32> = (0..n)
        .map(|i| i32::from(b.0.get(i / run).copied().unwrap_or(0) % 4))
        .collect();
    let mut image: *mut digilap_image = null_mut();
    let ptr = if n == 0 {
        null()
    } else {
        labels.as_ptr().cast()
    };
    check(digilap_image_from_buffer(
        digilap_dtype::DIGILAP_DTYPE_I32 as std::ffi::c_int,
        ptr,
        n,
        dims.as_ptr(),
        null(),
        null(),
        null(),
        &mut image,
    ));
    let count = usize::from(b.u8() % 4);
    let names: Vec<CString> = (0..count)
        .map(|i| CString::new(format!("s{}", i % 3)).unwrap())
        .collect();
    let name_ptrs: Vec<*const std::ffi::c_char> = names.iter().map(|n| n.as_ptr()).collect();
    let label_counts: Vec<usize> = (0..count).map(|_| usize::from(b.u8() % 3)).collect();
    let ids: Vec<i64> = (0..label_counts.iter().sum::<usize>())
        .map(|_| i64::from(b.int()))
        .collect();
    let mut options = digilap_shape_dna_options {
        struct_size: 0,
        k: 0,
        tolerance: 0.0,
        operator_kind: 0,
        components: 0,
        eigenvectors: 0,
        mass: 0,
    };
    check(digilap_shape_dna_options_default(
        &mut options,
        std::mem::size_of_val(&options),
    ));
    options.k = usize::from(b.u8() % 12);
    options.operator_kind = b.int();
    options.components = b.int() % 3;
    options.eigenvectors = b.int();
    options.mass = b.int() % 3;
    if b.u8().is_multiple_of(4) {
        options.tolerance = b.f64();
    }
    let mut dna: *mut digilap_shape_dna = null_mut();
    check(digilap_shape_dna_compute(
        ctx,
        image,
        count,
        if count == 0 {
            null()
        } else {
            name_ptrs.as_ptr()
        },
        if ids.is_empty() { null() } else { ids.as_ptr() },
        if count == 0 {
            null()
        } else {
            label_counts.as_ptr()
        },
        if b.u8().is_multiple_of(5) {
            null()
        } else {
            &options
        },
        &mut dna,
    ));
    let (mut rows, mut k) = (0usize, 0usize);
    check(digilap_shape_dna_info(dna, &mut rows, &mut k));
    for _ in 0..usize::from(b.u8() % 4) {
        let index = usize::from(b.u8() % 4);
        let (mut name, mut error) = (null(), null());
        check(digilap_shape_dna_name(dna, index, &mut name, &mut error));
        let (mut v, mut c, mut s) = (0usize, 0usize, 0usize);
        let (mut area, mut volume) = (0.0f64, 0.0f64);
        check(digilap_shape_dna_measures(
            dna,
            index,
            &mut v,
            &mut c,
            &mut s,
            &mut area,
            &mut volume,
        ));
        with_buffer::<f64, _>(b.len(k), true, |p, l| {
            check(digilap_shape_dna_eigenvalues(dna, index, p, l));
        });
        let mut pairs: *mut digilap_eigenpairs = null_mut();
        if check(digilap_shape_dna_eigenpairs(dna, index, &mut pairs)) == digilap_status::DIGILAP_OK
        {
            let (mut pk, mut pn, mut residual) = (0usize, 0usize, 0.0f64);
            check(digilap_eigenpairs_info(
                pairs,
                &mut pk,
                &mut pn,
                &mut residual,
            ));
            let samples = usize::from(b.u8() % 4);
            let mut times = vec![0.0f64; samples];
            check(digilap_heat_times_default(
                pairs,
                samples,
                times.as_mut_ptr(),
                b.len(samples),
            ));
            if b.u8().is_multiple_of(3) {
                times.iter_mut().for_each(|t| *t = b.f64());
            }
            with_buffer::<f64, _>(b.len(samples * pn), true, |p, l| {
                check(digilap_heat_kernel_signature(
                    ctx,
                    pairs,
                    times.as_ptr(),
                    samples,
                    b.int(),
                    p,
                    l,
                ));
            });
            let mut energies = vec![0.0f64; samples];
            let mut sigma = 0.0f64;
            check(digilap_wave_energies_default(
                pairs,
                samples,
                energies.as_mut_ptr(),
                samples,
                &mut sigma,
            ));
            if b.u8().is_multiple_of(3) {
                sigma = b.f64();
            }
            with_buffer::<f64, _>(b.len(samples * pn), true, |p, l| {
                check(digilap_wave_kernel_signature(
                    ctx,
                    pairs,
                    energies.as_ptr(),
                    samples,
                    sigma,
                    p,
                    l,
                ));
            });
            digilap_eigenpairs_free(pairs);
        }
    }
    // A caller's mesh (fuzzed vertices, indices possibly out of range) after those rows.
    let vertex_count = usize::from(b.u8() % 8);
    let vertices: Vec<f64> = (0..3 * vertex_count).map(|_| b.f64()).collect();
    let triangle_count = usize::from(b.u8() % 6);
    let triangles: Vec<u32> = (0..3 * triangle_count).map(|_| b.u32() % 9).collect();
    let mesh_name = CString::new(format!("s{}", b.u8() % 4)).unwrap();
    let (names, vp, tp) = (
        [mesh_name.as_ptr()],
        [vertices.as_ptr()],
        [triangles.as_ptr()],
    );
    let mut with_mesh: *mut digilap_shape_dna = null_mut();
    check(digilap_shape_dna_compute_meshes(
        ctx,
        dna,
        usize::from(b.u8() % 2),
        names.as_ptr(),
        vp.as_ptr(),
        &vertex_count,
        tp.as_ptr(),
        &triangle_count,
        &options,
        &mut with_mesh,
    ));
    digilap_shape_dna_free(with_mesh);
    digilap_shape_dna_free(dna);
    digilap_image_free(image);
}

/// Calls `f` with a pointer to a buffer of `len` elements (NULL when `len` is 0 and `null_ok`).
fn with_buffer<T: Clone + Default, R>(
    len: usize,
    null_ok: bool,
    f: impl FnOnce(*mut T, usize) -> R,
) -> R {
    let mut v = vec![T::default(); len];
    let p = if len == 0 && null_ok {
        null_mut()
    } else {
        v.as_mut_ptr()
    };
    f(p, len)
}

/// C ABI entry points with fuzzed arguments: NULL or valid handles, honest buffer lengths that
/// may be wrong for the call, NaN/∞ parameters and out-of-range enum values. Every call must
/// return a status (none may crash), and a failed call must leave a message.
pub fn c_abi(data: &[u8]) {
    let mut b = Bytes(data);
    let check = |status: digilap_status| {
        if status != digilap_status::DIGILAP_OK {
            // SAFETY: digilap_last_error never returns NULL and stays valid until the next call.
            let message = unsafe { std::ffi::CStr::from_ptr(digilap_last_error()) };
            assert!(
                !message.to_bytes().is_empty(),
                "{status:?} without a message"
            );
        }
        status
    };
    // A third of the inputs (chosen by length, so that the corpus keeps its meaning) run in a
    // context of their own, the others without one (NULL).
    let mut ctx: *mut digilap_context = null_mut();
    if data.len() % 3 == 1 {
        check(digilap_context_new(null(), &mut ctx));
    }
    // A volume: from a mask (small dims) or from a shape spec taken from the input.
    let mut shape: *mut digilap_shape = null_mut();
    let mut volume: *mut digilap_volume = null_mut();
    // The grid step, to keep II balls at most 64 voxels wide (the library allows 4096: a
    // second of work per ball table, over the fuzzer's per-input timeout under ASan).
    let mut step = 1.0f64;
    if b.u8() % 2 == 0 {
        let dims = [b.u8() % 10, b.u8() % 10, b.u8() % 10].map(usize::from);
        let n = dims[0] * dims[1] * dims[2];
        let mask: Vec<u8> = (0..n).map(|_| b.u8() % 3).collect();
        let len = b.len(n);
        let h = b.f64();
        step = h.abs();
        let ptr = if len == 0 { null() } else { mask.as_ptr() };
        check(digilap_volume_from_mask(
            ptr,
            len.min(n),
            dims[0],
            dims[1],
            dims[2],
            h,
            &mut volume,
        ));
    } else {
        let spec_len = usize::from(b.u8() % 24);
        let spec: Vec<u8> = (0..spec_len).map(|_| b.u8().max(1)).collect();
        let spec = CString::new(spec).expect("no NUL bytes");
        if check(digilap_shape_from_spec(spec.as_ptr(), &mut shape)) == digilap_status::DIGILAP_OK {
            let h = [0.5, 0.3, f64::NAN, -0.1, 0.0][usize::from(b.u8() % 5)];
            step = h.abs();
            // Keep the grid small: bounds checked through the Rust API first.
            let parsed = digilap::parse_shape(spec.to_str().unwrap_or("")).ok();
            let small = parsed.is_some_and(|s| {
                let bb = s.bounds();
                let cells: f64 = (0..3)
                    .map(|a| (bb.max[a] - bb.min[a]) / h.abs().max(0.1) + 5.0)
                    .product();
                cells.is_finite() && cells < 1e5
            });
            // Invalid steps (NaN, ≤ 0) must be refused whatever the shape.
            if small || h.is_nan() || h <= 0.0 {
                check(digilap_volume_from_shape(ctx, shape, h, &mut volume));
            }
        }
    }
    let mut surface: *mut digilap_surface = null_mut();
    check(digilap_surface_extract(ctx, volume, b.int(), &mut surface));
    let mut n = 0usize;
    check(digilap_surface_size(
        surface,
        if b.u8() % 8 == 0 { null_mut() } else { &mut n },
    ));
    let mut mesh: *mut digilap_mesh = null_mut();
    let mut normals: *mut digilap_normals = null_mut();
    let mut measures: *mut digilap_measures = null_mut();
    let mut op: *mut digilap_operator = null_mut();
    let mut pairs: *mut digilap_eigenpairs = null_mut();
    let small = n <= SMALL_SURFACE;
    for _ in 0..usize::from(b.u8() % 16) {
        match b.u8() % 16 {
            0 => with_buffer::<f64, _>(b.len(3 * n), true, |p, l| {
                check(digilap_surface_centroids(surface, p, l));
            }),
            1 => with_buffer::<f64, _>(b.len(3 * n), true, |p, l| {
                check(digilap_surface_trivial_normals(surface, p, l));
            }),
            2 => with_buffer::<u32, _>(b.len(4 * n), true, |p, l| {
                check(digilap_surface_adjacency(surface, p, l));
            }),
            3 => {
                digilap_mesh_free(mesh);
                mesh = null_mut();
                check(digilap_mesh_from_surface(ctx, surface, &mut mesh));
                let (mut v, mut t) = (0, 0);
                check(digilap_mesh_size(mesh, &mut v, &mut t));
                with_buffer::<u32, _>(b.len(3 * t), true, |p, l| {
                    check(digilap_mesh_triangles(mesh, p, l));
                });
                with_buffer::<f64, _>(b.len(3 * v), true, |p, l| {
                    check(digilap_mesh_vertices(mesh, p, l));
                });
            }
            4 if small => {
                digilap_normals_free(normals);
                normals = null_mut();
                let (estimator, radius) = (b.int(), b.f64());
                let cap = (64.0 * step).min(8.0);
                let radius = if radius > cap { cap } else { radius };
                let s = if b.u8() % 2 == 0 { shape } else { null_mut() };
                check(digilap_normals_estimate(
                    ctx,
                    surface,
                    estimator,
                    radius,
                    s,
                    &mut normals,
                ));
            }
            5 => {
                let len = b.len(3 * n);
                let values: Vec<f64> = (0..len).map(|_| b.f64()).collect();
                let mut other: *mut digilap_normals = null_mut();
                let p = if len == 0 { null() } else { values.as_ptr() };
                check(digilap_normals_from_array(surface, p, len, &mut other));
                digilap_normals_free(other);
            }
            6 => {
                digilap_measures_free(measures);
                measures = null_mut();
                check(digilap_measures_new(ctx, surface, normals, &mut measures));
                with_buffer::<f64, _>(b.len(n), true, |p, l| {
                    check(digilap_measures_copy(measures, p, l));
                });
            }
            7 if small => {
                digilap_operator_free(op);
                op = null_mut();
                let mut params = digilap_operator_params {
                    struct_size: 0,
                    kind: 0,
                    time: 0,
                    time_value: 0.0,
                    evaluation: 0,
                    tolerance: 0.0,
                    mixed_voronoi: 0,
                    polygonal_lambda: 0.0,
                };
                let size = std::mem::size_of::<digilap_operator_params>();
                check(digilap_operator_params_default(&mut params, size));
                if b.u8() % 8 == 0 {
                    // Honest sizes only (a caller lying about its struct's size is undefined
                    // behaviour, as a wrong array length is): unset, too short, exact.
                    params.struct_size = [0, 4, size][b.u8() as usize % 3];
                }
                if b.u8() % 2 == 0 {
                    params.kind = b.int();
                    params.time = b.int();
                    params.time_value = b.f64();
                    params.evaluation = b.int();
                    params.tolerance = b.f64();
                    params.polygonal_lambda = b.f64();
                    params.mixed_voronoi = b.int();
                }
                if params.time_value > 4.0 {
                    params.time_value = 4.0; // keep kernel supports (and fuzz runs) short
                }
                let (mut needs_measures, mut name) = (0, std::ptr::null());
                check(digilap_operator_kind_info(
                    params.kind,
                    if b.u8() % 4 == 0 {
                        null_mut()
                    } else {
                        &mut needs_measures
                    },
                    null_mut(),
                    null_mut(),
                    &mut name,
                ));
                let s = if b.u8() % 2 == 0 { shape } else { null_mut() };
                let m = if b.u8() % 2 == 0 { mesh } else { null_mut() };
                check(digilap_operator_new(
                    ctx, surface, m, measures, s, &params, &mut op,
                ));
            }
            8 => {
                let mut size = 0;
                check(digilap_operator_size(op, &mut size));
                with_buffer::<f64, _>(b.len(size), true, |p, l| {
                    check(digilap_operator_weights(op, p, l));
                });
                let mut t = 0.0;
                check(digilap_operator_time(
                    op,
                    if b.u8() % 4 == 0 { null_mut() } else { &mut t },
                ));
                let u: Vec<f64> = (0..b.len(size)).map(|_| b.f64()).collect();
                with_buffer::<f64, _>(b.len(size), true, |p, l| {
                    check(digilap_operator_apply(ctx, op, u.as_ptr(), u.len(), p, l));
                });
            }
            9 => {
                let mut nnz = 0;
                let drop = b.f64();
                check(digilap_operator_csr(
                    ctx,
                    op,
                    drop,
                    &mut nnz,
                    null_mut(),
                    0,
                    null_mut(),
                    null_mut(),
                    0,
                ));
                if nnz < 1 << 20 {
                    let mut size = 0;
                    check(digilap_operator_size(op, &mut size));
                    let capacity = b.len(nnz);
                    let mut row_ptr = vec![0usize; b.len(size + 1)];
                    let mut cols = vec![0u32; capacity];
                    let mut vals = vec![0f64; capacity];
                    check(digilap_operator_csr(
                        ctx,
                        op,
                        drop,
                        &mut nnz,
                        row_ptr.as_mut_ptr(),
                        row_ptr.len(),
                        cols.as_mut_ptr(),
                        vals.as_mut_ptr(),
                        capacity,
                    ));
                }
            }
            10 if small => {
                let mut size = 0;
                check(digilap_operator_size(op, &mut size));
                let g0: Vec<f64> = (0..b.len(size)).map(|_| b.f64()).collect();
                let (tau, tolerance, iterations) = (b.f64(), b.f64(), usize::from(b.u8() % 40));
                let mut done = 0;
                with_buffer::<f64, _>(b.len(size), true, |p, l| {
                    check(digilap_diffusion_step(
                        ctx,
                        op,
                        g0.as_ptr(),
                        g0.len(),
                        tau,
                        tolerance,
                        iterations,
                        p,
                        l,
                        &mut done,
                    ));
                });
            }
            11 if small => {
                let sources: Vec<u32> = (0..usize::from(b.u8() % 3))
                    .map(|_| b.u32() % (n as u32 + 2))
                    .collect();
                let tau = if b.u8() % 2 == 0 { 0.0 } else { b.f64() };
                with_buffer::<f64, _>(b.len(n), true, |p, l| {
                    let src = if sources.is_empty() {
                        null()
                    } else {
                        sources.as_ptr()
                    };
                    check(digilap_geodesic_distance(
                        ctx,
                        op,
                        normals,
                        src,
                        sources.len(),
                        tau,
                        p,
                        l,
                    ));
                });
            }
            12 if n <= 300 => {
                digilap_eigenpairs_free(pairs);
                pairs = null_mut();
                let k = usize::from(b.u8() % 6);
                check(digilap_eigenpairs_compute(
                    ctx,
                    op,
                    k,
                    b.int(),
                    b.f64(),
                    &mut pairs,
                ));
                let (mut k, mut dim, mut residual) = (0, 0, 0.0);
                check(digilap_eigenpairs_info(
                    pairs,
                    &mut k,
                    &mut dim,
                    &mut residual,
                ));
                with_buffer::<f64, _>(b.len(k), true, |p, l| {
                    check(digilap_eigenpairs_values(pairs, p, l));
                });
                let index = usize::from(b.u8() % 8);
                with_buffer::<f64, _>(b.len(dim), true, |p, l| {
                    check(digilap_eigenpairs_vector(pairs, index, p, l));
                });
            }
            14 => shape_dna_calls(&mut b, ctx, &check),
            13 => {
                let mut dims = [0usize; 3];
                let mut inside = 0;
                check(digilap_volume_info(
                    volume,
                    if b.u8() % 4 == 0 {
                        null_mut()
                    } else {
                        dims.as_mut_ptr()
                    },
                    &mut inside,
                ));
            }
            _ => {}
        }
    }
    digilap_eigenpairs_free(pairs);
    digilap_operator_free(op);
    digilap_measures_free(measures);
    digilap_normals_free(normals);
    digilap_mesh_free(mesh);
    digilap_surface_free(surface);
    digilap_volume_free(volume);
    digilap_shape_free(shape);
    digilap_context_free(ctx);
}

/// Mesh bytes: the first byte picks the format (PLY, OBJ, OFF, STL), the rest is the file; a
/// parsed mesh of at most 2000 triangles is checked and voxelized on a tiny grid.
pub fn mesh_reader(data: &[u8]) {
    use digilap::mesh_io::{parse_mesh, MeshFormat, PlyEncoding};
    let Some((&which, bytes)) = data.split_first() else {
        return;
    };
    let format = match which % 5 {
        0 => MeshFormat::Ply(PlyEncoding::Binary),
        1 => MeshFormat::Obj,
        2 => MeshFormat::Off,
        3 => MeshFormat::Stl,
        _ => MeshFormat::FreeSurfer,
    };
    if let Ok(mesh) = parse_mesh(bytes, format) {
        if mesh.triangle_count() <= 2000 {
            let _ = mesh.topology();
            let _ = digilap::voxelize::voxelize(&mesh, digilap::voxelize::MeshGrid::Resolution(8));
        }
    }
}
