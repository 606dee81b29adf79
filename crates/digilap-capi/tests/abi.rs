//! The C ABI contract: the committed header is what cbindgen generates from `crates/digilap-ffi/src/`, its
//! version macros match Cargo.toml, the shared library exports exactly the header's functions,
//! and a C program calling every function with NULL, wrong lengths and NaN gets statuses back.
//!
//! Regenerate the header with `DIGILAP_BLESS=1 cargo test -p digilap-capi --test abi`.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root (this crate lives in `crates/digilap-capi`).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn generate_header() -> String {
    let mut config = cbindgen::Config::from_file(root().join("cbindgen.toml")).unwrap();
    config.after_includes = Some(format!(
        "\n#define DIGILAP_VERSION_MAJOR {}\n#define DIGILAP_VERSION_MINOR {}\n#define DIGILAP_VERSION_PATCH {}\n#define DIGILAP_VERSION_STRING \"{}\"\n",
        env!("CARGO_PKG_VERSION_MAJOR"),
        env!("CARGO_PKG_VERSION_MINOR"),
        env!("CARGO_PKG_VERSION_PATCH"),
        env!("CARGO_PKG_VERSION"),
    ));
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_crate(root().join("crates/digilap-ffi"))
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut out);
    String::from_utf8(out).unwrap()
}

#[test]
fn header_is_fresh_and_versioned() {
    let generated = generate_header();
    let path = root().join("include/digilap.h");
    if std::env::var_os("DIGILAP_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/digilap.h is stale: run DIGILAP_BLESS=1 cargo test -p digilap-capi --test abi"
    );
    for (macro_name, value) in [
        ("DIGILAP_VERSION_MAJOR", env!("CARGO_PKG_VERSION_MAJOR")),
        ("DIGILAP_VERSION_MINOR", env!("CARGO_PKG_VERSION_MINOR")),
        ("DIGILAP_VERSION_PATCH", env!("CARGO_PKG_VERSION_PATCH")),
    ] {
        assert!(
            committed.contains(&format!("#define {macro_name} {value}\n")),
            "{macro_name} must be {value}"
        );
    }
}

/// Function names declared in the header.
fn header_functions() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("include/digilap.h")).unwrap();
    let mut names: Vec<String> = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("//") && !l.contains("typedef"))
        .filter_map(|l| {
            let open = l.find('(')?;
            let name = l[..open]
                .rsplit(|c: char| !(c.is_alphanumeric() || c == '_'))
                .next()?;
            name.starts_with("digilap_").then(|| name.to_string())
        })
        .collect();
    names.sort();
    names.dedup();
    names
}

/// The cdylib `cargo test` builds next to this test executable.
fn shared_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap();
    for candidate in [dir.join("libdigilap.so"), dir.join("../libdigilap.so")] {
        if candidate.exists() {
            return candidate;
        }
    }
    panic!("libdigilap.so not found next to {}", exe.display());
}

#[test]
fn the_shared_library_has_an_soname() {
    let out = Command::new("readelf")
        .arg("-d")
        .arg(shared_library())
        .output()
        .expect("readelf (binutils) must be installed");
    let text = String::from_utf8_lossy(&out.stdout);
    let soname = format!("[libdigilap.so.{}]", env!("CARGO_PKG_VERSION_MAJOR"));
    assert!(
        text.lines()
            .any(|l| l.contains("SONAME") && l.contains(&soname)),
        "{text}"
    );
}

#[test]
fn exported_symbols_match_the_header() {
    let lib = shared_library();
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&lib)
        .output()
        .expect("nm (binutils) must be installed");
    assert!(out.status.success());
    let mut exported: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            let mut parts = l.split_whitespace();
            let (_, kind, name) = (parts.next()?, parts.next()?, parts.next()?);
            (kind == "T" && name.starts_with("digilap_")).then(|| name.to_string())
        })
        .collect();
    exported.sort();
    let declared = header_functions();
    assert!(declared.len() >= 30, "{declared:?}");
    assert_eq!(exported, declared, "exports of {} vs header", lib.display());
}

fn compile_and_run(source: &Path, dir: &Path) -> std::process::Output {
    let lib = shared_library();
    let libdir = lib.parent().unwrap();
    let exe = dir.join("abi_test");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O1"])
        .arg("-I")
        .arg(root().join("include"))
        .arg(source)
        .arg("-o")
        .arg(&exe)
        .arg("-L")
        .arg(libdir)
        .arg("-ldigilap")
        .arg("-lm")
        .status()
        .expect("a C compiler (cc) must be installed");
    assert!(status.success(), "C compilation failed");
    // The library's SONAME is libdigilap.so.<major> (build.rs): give the loader that name.
    let soname = format!("libdigilap.so.{}", env!("CARGO_PKG_VERSION_MAJOR"));
    std::os::unix::fs::symlink(&lib, dir.join(&soname)).unwrap();
    Command::new(&exe)
        .env("LD_LIBRARY_PATH", dir)
        .env("DIGILAP_DATA", root().join("data"))
        .output()
        .unwrap()
}

#[test]
fn the_c_program_calls_every_function() {
    let program = std::fs::read_to_string(root().join("tests/c/abi_test.c")).unwrap();
    let missing: Vec<String> = header_functions()
        .into_iter()
        .filter(|f| !program.contains(&format!("{f}(")))
        .collect();
    assert!(
        missing.is_empty(),
        "not exercised by tests/c/abi_test.c: {missing:?}"
    );
}

#[test]
fn c_program_gets_statuses_for_bad_calls_and_runs_the_pipeline() {
    let dir = tempfile::tempdir().unwrap();
    let out = compile_and_run(&root().join("tests/c/abi_test.c"), dir.path());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("all checks passed"), "{stdout}");
}

/// The body of the header's `typedef {keyword} { … } name;` block (`keyword`: enum, struct).
fn header_typedef(keyword: &str, name: &str) -> String {
    let text = std::fs::read_to_string(root().join("include/digilap.h")).unwrap();
    let end = text
        .find(&format!("}} {name};"))
        .unwrap_or_else(|| panic!("{keyword} {name} not in the header"));
    let open = format!("typedef {keyword} {{");
    let start = text[..end].rfind(&open).unwrap() + open.len();
    text[start..end].to_string()
}

/// `NAME = value` pairs of the header's `typedef enum { … } name;` block.
fn header_enum(name: &str) -> Vec<(String, i64)> {
    header_typedef("enum", name)
        .lines()
        .filter_map(|l| {
            let (k, v) = l.trim().trim_end_matches(',').split_once(" = ")?;
            Some((k.to_string(), v.parse().ok()?))
        })
        .collect()
}

/// `"key": value` pairs of the Python binding's dict literal `var = {…}`.
fn python_table(var: &str) -> Vec<(String, i64)> {
    let text = std::fs::read_to_string(root().join("bindings/python/digilap/__init__.py")).unwrap();
    let start = text
        .find(&format!("{var} = {{"))
        .unwrap_or_else(|| panic!("{var} not in the Python binding"));
    let body = &text[start + var.len() + 4..];
    let body = &body[..body.find('}').unwrap()];
    body.split(',')
        .filter_map(|item| {
            let (k, v) = item.split_once(':')?;
            let k = k.trim().trim_matches('"');
            let v = v.trim().trim_matches('"');
            // Either {"name": value} or {value: "NAME"}.
            match (k.parse::<i64>(), v.parse::<i64>()) {
                (Ok(n), _) => Some((v.to_string(), n)),
                (_, Ok(n)) => Some((k.to_string(), n)),
                _ => None,
            }
        })
        .collect()
}

fn sorted(mut v: Vec<(String, i64)>) -> Vec<(String, i64)> {
    v.sort();
    v
}

#[test]
fn python_tables_match_the_header_enumerations() {
    let kinds: Vec<(String, i64)> = header_enum("digilap_operator_kind")
        .into_iter()
        .map(|(k, v)| {
            let name = k.trim_start_matches("DIGILAP_OP_").to_lowercase();
            (name.replace('_', "-"), v)
        })
        .collect();
    assert_eq!(sorted(python_table("_KINDS")), sorted(kinds.clone()));
    // The header's kinds are the library's operator names, in order.
    let names: Vec<String> = digilap_core::operators::OperatorKind::ALL
        .iter()
        .map(|k| k.name().to_string())
        .collect();
    let mut by_value = kinds.clone();
    by_value.sort_by_key(|(_, v)| *v);
    let by_value: Vec<String> = by_value.into_iter().map(|(k, _)| k).collect();
    assert_eq!(by_value, names);
    let statuses: Vec<(String, i64)> = header_enum("digilap_status")
        .into_iter()
        .map(|(k, v)| (k.trim_start_matches("DIGILAP_").to_string(), v))
        .collect();
    assert_eq!(sorted(python_table("_STATUS")), sorted(statuses));
    let evaluations: Vec<(String, i64)> = header_enum("digilap_evaluation")
        .into_iter()
        .map(|(k, v)| (k.trim_start_matches("DIGILAP_EVAL_").to_lowercase(), v))
        .collect();
    assert_eq!(sorted(python_table("_EVALUATIONS")), sorted(evaluations));
    let times: Vec<(String, i64)> = header_enum("digilap_time")
        .into_iter()
        .map(|(k, v)| (k.trim_start_matches("DIGILAP_TIME_").to_lowercase(), v))
        .collect();
    assert_eq!(sorted(python_table("_TIMES")), sorted(times));
    let dtypes: Vec<(String, i64)> = header_enum("digilap_dtype")
        .into_iter()
        .map(|(k, v)| (k.trim_start_matches("DIGILAP_DTYPE_").to_lowercase(), v))
        .collect();
    assert_eq!(sorted(python_table("_DTYPES")), sorted(dtypes));
    let selections: Vec<(String, i64)> = header_enum("digilap_selection_kind")
        .into_iter()
        .map(|(k, v)| (k.trim_start_matches("DIGILAP_SELECT_").to_lowercase(), v))
        .collect();
    assert_eq!(sorted(python_table("_SELECTIONS")), sorted(selections));
}

/// `(C type, name)` of the fields of the header's `typedef struct { … } name;`.
fn header_struct(name: &str) -> Vec<(String, String)> {
    header_typedef("struct", name)
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("//"))
        .map(|l| {
            let l = l.trim_end_matches(';');
            let split = l.rfind([' ', '*']).unwrap() + 1;
            (l[..split].trim().to_string(), l[split..].to_string())
        })
        .collect()
}

/// `(ctypes type, name)` of the Python binding's `class {class}(_c.Structure)`.
fn python_struct(class: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(root().join("bindings/python/digilap/__init__.py")).unwrap();
    let start = text
        .find(&format!("class {class}(_c.Structure):"))
        .unwrap_or_else(|| panic!("{class} not in the Python binding"));
    let body = &text[start..];
    let body = &body[body.find("_fields_ = [").unwrap() + 12..];
    let body = &body[..body.find(']').unwrap() + 1];
    body.split("),")
        .filter_map(|item| {
            let item = item
                .trim()
                .trim_start_matches(',')
                .trim()
                .trim_start_matches('(');
            let (name, ty) = item.split_once(',')?;
            let ty = ty.trim().trim_end_matches(']').trim_end_matches(')').trim();
            Some((ty.to_string(), name.trim().trim_matches('"').to_string()))
        })
        .collect()
}

#[test]
fn python_structs_match_the_header_structs() {
    let ctypes = |c: &str| -> String {
        match c {
            "size_t" => "_c.c_size_t".into(),
            "double" => "_c.c_double".into(),
            "int" => "_c.c_int".into(),
            "const int64_t *" => "_c.POINTER(_c.c_int64".into(),
            "uint64_t" => "_c.c_uint64".into(),
            "digilap_progress_fn" => "_PROGRESS".into(),
            "void *" => "_c.c_void_p".into(),
            other => panic!("no ctypes mapping for {other}"),
        }
    };
    for (c_name, class) in [
        ("digilap_operator_params", "_OperatorParams"),
        ("digilap_selection", "_Selection"),
        ("digilap_context_options", "_ContextOptions"),
    ] {
        let header: Vec<(String, String)> = header_struct(c_name)
            .into_iter()
            .map(|(ty, name)| (ctypes(&ty), name))
            .collect();
        assert_eq!(header[0].1, "struct_size", "{c_name} starts with its size");
        assert_eq!(python_struct(class), header, "{class} vs {c_name}");
    }
}
