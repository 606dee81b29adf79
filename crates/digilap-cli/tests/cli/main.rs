//! The command line: JSON contract and error handling, one module per area.

mod experiments;
mod inputs;
mod meshes;
mod operators;
mod runs;
mod shape_dna;
mod signatures;

pub use std::process::Command;

/// The repository root: the command runs there, as a user following the README does (the
/// default inputs are paths under `data/`).
pub fn repository_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn digilap(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_digilap"))
        .current_dir(repository_root())
        .args(args)
        .output()
        .expect("run digilap")
}

/// Width and height of a PNG file (from its IHDR chunk), after checking the signature.
pub fn png_size(path: impl AsRef<std::path::Path>) -> (u32, u32) {
    let bytes = std::fs::read(path.as_ref()).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{:?}", path.as_ref());
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

pub fn json(args: &[&str]) -> serde_json::Value {
    let out = digilap(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text.trim().lines().count(),
        1,
        "exactly one JSON object: {text}"
    );
    serde_json::from_str(&text).unwrap()
}
