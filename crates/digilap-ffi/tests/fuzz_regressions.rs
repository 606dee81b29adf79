//! Replays the committed fuzz inputs through the fuzz targets' bodies under `cargo test`: the
//! minimised corpus (`fuzz/corpus/<target>/`) and every crash reproducer ever found
//! (`fuzz/regressions/<target>/`). The bodies are the very code the cargo-fuzz binaries run
//! (`fuzz/src/bodies.rs`), so a fixed crash stays fixed without a fuzzer or a nightly toolchain.

#[path = "../../../fuzz/src/bodies.rs"]
mod bodies;

use std::path::Path;

fn replay(target: &str, body: fn(&[u8])) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut replayed = 0;
    for dir in ["corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir).join(target)) else {
            continue;
        };
        let mut paths: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
        paths.sort();
        for path in paths.iter().filter(|p| p.is_file()) {
            let data = std::fs::read(path).unwrap();
            // A panic names the input that caused it.
            let result = std::panic::catch_unwind(|| body(&data));
            assert!(result.is_ok(), "{target}: {} panicked", path.display());
            replayed += 1;
        }
    }
    assert!(replayed >= 5, "{target}: only {replayed} committed inputs");
}

#[test]
fn vol_reader_corpus() {
    replay("vol_reader", bodies::vol_reader);
}

#[test]
fn longvol_reader_corpus() {
    replay("longvol_reader", bodies::longvol_reader);
}

#[test]
fn pgm3d_reader_corpus() {
    replay("pgm3d_reader", bodies::pgm3d_reader);
}

#[test]
fn nifti_reader_corpus() {
    replay("nifti_reader", bodies::nifti_reader);
}

#[test]
fn nrrd_reader_corpus() {
    replay("nrrd_reader", bodies::nrrd_reader);
}

#[test]
fn mesh_reader_corpus() {
    replay("mesh_reader", bodies::mesh_reader);
}

#[test]
fn metaimage_reader_corpus() {
    replay("metaimage_reader", bodies::metaimage_reader);
}

#[test]
fn mgh_reader_corpus() {
    replay("mgh_reader", bodies::mgh_reader);
}

#[test]
fn shape_spec_corpus() {
    replay("shape_spec", bodies::shape_spec);
}

#[test]
fn c_abi_corpus() {
    replay("c_abi", bodies::c_abi);
}
