//! The C ABI contract: the committed header is what cbindgen generates from `crates/digilap-ffi/src/`, its
//! version macros match Cargo.toml, the shared library exports exactly the header's functions,
//! and a C program calling every function with NULL, wrong lengths and NaN gets statuses back.
//!
//! Regenerate the header with `DIGILAP_BLESS=1 cargo test -p digilap-capi --test abi`.

use digilap_core::Named;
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

/// The SONAME's version: `0.<minor>` for 0.x releases (each may change the ABI), `<major>` from
/// 1.0 on (build.rs, CMakeLists.txt).
fn soversion() -> String {
    match env!("CARGO_PKG_VERSION_MAJOR") {
        "0" => format!("0.{}", env!("CARGO_PKG_VERSION_MINOR")),
        major => major.to_string(),
    }
}

/// The cdylib next to this test executable, built (or brought up to date) first: the lib target
/// has no rlib for this test to link, so `cargo test` does not rebuild it by itself, and a stale
/// library would test old code. It is built with the test profile and the root's default members'
/// lib and test targets, the same selection (hence the same features) as `cargo test` at the
/// root, so that only the cdylib's link is new: `-p digilap-capi` alone would rebuild the core
/// library with another feature set.
fn shared_library() -> PathBuf {
    static BUILT: std::sync::Once = std::sync::Once::new();
    BUILT.call_once(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let status = Command::new(cargo)
            .args(["build", "--profile", "test", "--lib", "--tests"])
            .current_dir(root())
            .status()
            .expect("cargo");
        assert!(status.success(), "cargo build of the C library failed");
    });
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap();
    [dir.join("libdigilap.so"), dir.join("../libdigilap.so")]
        .into_iter()
        .find(|c| c.exists())
        .unwrap_or_else(|| panic!("libdigilap.so not found next to {}", exe.display()))
}

#[test]
fn the_shared_library_has_an_soname() {
    let out = Command::new("readelf")
        .arg("-d")
        .arg(shared_library())
        .output()
        .expect("readelf (binutils) must be installed");
    let text = String::from_utf8_lossy(&out.stdout);
    let soname = format!("[libdigilap.so.{}]", soversion());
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
    // Give the loader the library's SONAME (build.rs).
    let soname = format!("libdigilap.so.{}", soversion());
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

/// The C program's stdout, compiled and run once for the tests that read it.
fn c_program_output() -> &'static str {
    static OUTPUT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    OUTPUT.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = compile_and_run(&root().join("tests/c/abi_test.c"), dir.path());
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    })
}

#[test]
fn c_program_gets_statuses_for_bad_calls_and_runs_the_pipeline() {
    let stdout = c_program_output();
    assert!(stdout.contains("all checks passed"), "{stdout}");
}

/// Each function's declaration in the header with the comment above it: `(name, comment,
/// parameters)`.
fn header_declarations() -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(root().join("include/digilap.h")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.starts_with("//") || line.starts_with(' ') || line.contains("typedef") {
            continue;
        }
        let Some(open) = line.find('(') else { continue };
        let Some(name) = line[..open]
            .rsplit(|c: char| !(c.is_alphanumeric() || c == '_'))
            .next()
            .filter(|n| n.starts_with("digilap_"))
        else {
            continue;
        };
        let mut comment = Vec::new();
        let mut j = i;
        while j > 0 && lines[j - 1].starts_with("//") {
            j -= 1;
            comment.push(lines[j].trim_start_matches("//").trim());
        }
        comment.reverse();
        let mut params = String::new();
        for l in &lines[i..] {
            params.push_str(l);
            if l.contains(");") {
                break;
            }
        }
        out.push((name.to_string(), comment.join(" "), params));
    }
    out
}

/// Statuses a function may return without naming them: success, and the two every function
/// may return (the header's preamble says so): a caught panic and a failed allocation.
const UNIVERSAL_STATUSES: [&str; 3] = ["DIGILAP_OK", "DIGILAP_PANIC", "DIGILAP_OUT_OF_MEMORY"];

#[test]
fn every_status_a_function_returns_is_named_in_its_header_comment() {
    let declarations = header_declarations();
    let comment_of = |name: &str| -> &str {
        &declarations
            .iter()
            .find(|(n, _, _)| n == name)
            .unwrap_or_else(|| panic!("{name} is not declared in the header"))
            .1
    };
    let statuses: Vec<String> = header_enum("digilap_status")
        .into_iter()
        .map(|(k, _)| k)
        .collect();
    let mut missing = std::collections::BTreeSet::new();
    // 1. What the C program sees each function return (tests/c/abi_test.c's EXPECT lines).
    let mut checked = 0;
    for line in c_program_output().lines() {
        let Some(rest) = line.strip_prefix("status-check\t") else {
            continue;
        };
        let (call, status) = rest.rsplit_once('\t').unwrap();
        let name = call[..call.find('(').unwrap()].trim();
        assert!(statuses.iter().any(|s| s == status), "{line}");
        checked += 1;
        if !UNIVERSAL_STATUSES.contains(&status) && !comment_of(name).contains(status) {
            missing.insert(format!("{name}: {status} (returned in tests/c/abi_test.c)"));
        }
    }
    assert!(
        checked > 250,
        "only {checked} status checks in the C program"
    );
    // 2. What every function of a kind can return, whether the C program tries it or not.
    for (name, comment, params) in &declarations {
        let is_status = params.starts_with("digilap_status");
        if !is_status {
            continue;
        }
        let takes_context =
            params.contains("(digilap_context *ctx") && !name.starts_with("digilap_context_");
        if takes_context && !comment.contains("DIGILAP_CANCELLED") {
            missing.insert(format!("{name}: DIGILAP_CANCELLED (takes a context)"));
        }
        if params.contains('*') && !comment.contains("DIGILAP_NULL_POINTER") {
            missing.insert(format!("{name}: DIGILAP_NULL_POINTER (takes pointers)"));
        }
        if takes_context && !comment.contains("DIGILAP_TOO_LARGE") {
            missing.insert(format!(
                "{name}: DIGILAP_TOO_LARGE (a context's memory budget)"
            ));
        }
    }
    assert!(
        missing.is_empty(),
        "statuses not named in the header comment of their function:\n{}",
        missing.into_iter().collect::<Vec<_>>().join("\n")
    );
}

/// The exported ABI as the header declares it, one item per line, comments and layout
/// whitespace removed: every function's prototype and every enum and struct.
fn header_abi() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("include/digilap.h")).unwrap();
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .filter(|l| !l.trim_start().starts_with('#'))
        .collect::<Vec<_>>()
        .join(" ");
    let code = code[code.find("*/").unwrap() + 2..].to_string();
    let mut items: Vec<String> = code
        .split(';')
        .map(|item| item.split_whitespace().collect::<Vec<_>>().join(" "))
        .filter(|item| item.contains("digilap_") && !item.starts_with('}'))
        .map(|item| {
            item.replace("extern \"C\" {", "")
                .replace("} ", "")
                .trim()
                .to_string()
        })
        .collect();
    // A typedef struct/enum spans several ';': rebuild each from the header text instead.
    items.retain(|item| {
        !item.starts_with("typedef struct {") && !item.starts_with("typedef enum {")
    });
    for keyword in ["enum", "struct"] {
        let mut rest = text.as_str();
        while let Some(start) = rest.find(&format!("typedef {keyword} {{")) {
            let end = start + rest[start..].find("} ").unwrap();
            let name_end = end + rest[end..].find(';').unwrap();
            let body: String = rest[start..name_end]
                .lines()
                .map(|l| l.split("//").next().unwrap())
                .collect::<Vec<_>>()
                .join(" ");
            items.push(body.split_whitespace().collect::<Vec<_>>().join(" "));
            rest = &rest[name_end..];
        }
    }
    items.retain(|item| !item.is_empty());
    items.sort();
    items.dedup();
    items
}

#[test]
fn the_abi_changes_only_with_the_version() {
    let path = root().join("include/abi.txt");
    let version = env!("CARGO_PKG_VERSION");
    let current = header_abi();
    assert!(current.len() > 80, "{current:?}");
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    let (committed_version, committed_items) = match committed.split_once('\n') {
        Some((first, rest)) => (
            first
                .trim_start_matches("# digilap C ABI, version ")
                .to_string(),
            rest.lines().map(str::to_string).collect::<Vec<_>>(),
        ),
        None => (String::new(), Vec::new()),
    };
    let changed = committed_items != current;
    assert!(
        !(changed && committed_version == version),
        "the exported C ABI differs from include/abi.txt while the version is still {version}: \
         bump the version in Cargo.toml (the SONAME follows), then regenerate the list with \
         DIGILAP_BLESS=1 cargo test -p digilap-capi --test abi"
    );
    if std::env::var_os("DIGILAP_BLESS").is_some() {
        let text = format!(
            "# digilap C ABI, version {version}\n{}\n",
            current.join("\n")
        );
        std::fs::write(&path, text).unwrap();
        return;
    }
    assert!(
        committed_version == version && !changed,
        "include/abi.txt is for version {committed_version}, the crate is {version}: regenerate \
         it with DIGILAP_BLESS=1 cargo test -p digilap-capi --test abi"
    );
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

/// The Python package's sources (every module of `bindings/python/digilap`), concatenated.
fn python_binding() -> String {
    let dir = root().join("bindings/python/digilap");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "py"))
        .collect();
    files.sort();
    assert!(
        files.len() > 1,
        "the Python package's modules in {}",
        dir.display()
    );
    files
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// `"key": value` pairs of the Python binding's dict literal `var = {…}`.
fn python_table(var: &str) -> Vec<(String, i64)> {
    let text = python_binding();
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
    // The Python binding asks the library for its kinds (digilap_operator_kind_info): no table.
    let binding = python_binding();
    assert!(binding.contains("_KINDS = _operator_kinds()"));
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
    // Where the library has a name table, Python's names are the library's (the names Python
    // users type are the CLI's and the Rust API's).
    let names_of = |var: &str| -> Vec<String> {
        let mut v: Vec<String> = python_table(var).into_iter().map(|(k, _)| k).collect();
        v.sort();
        v
    };
    let library = |names: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        v.sort();
        v
    };
    assert_eq!(
        names_of("_EVALUATIONS"),
        library(&digilap_core::operators::EvaluationMethod::names())
    );
    assert_eq!(
        names_of("_DTYPES"),
        library(&digilap_core::image::ScalarType::names())
    );
    let components: Vec<(String, i64)> = header_enum("digilap_components")
        .into_iter()
        .map(|(k, v)| {
            (
                k.trim_start_matches("DIGILAP_COMPONENTS_").to_lowercase(),
                v,
            )
        })
        .collect();
    assert_eq!(sorted(python_table("_COMPONENTS")), sorted(components));
    let normalizations: Vec<(String, i64)> = header_enum("digilap_normalization")
        .into_iter()
        .map(|(k, v)| (k.trim_start_matches("DIGILAP_NORMALIZE_").to_lowercase(), v))
        .collect();
    assert_eq!(
        sorted(python_table("_NORMALIZATIONS")),
        sorted(normalizations)
    );
    let mass: Vec<(String, i64)> = header_enum("digilap_mass_matrix")
        .into_iter()
        .map(|(k, v)| (k.trim_start_matches("DIGILAP_MASS_").to_lowercase(), v))
        .collect();
    assert_eq!(sorted(python_table("_MASS")), sorted(mass));
    assert_eq!(
        names_of("_MASS"),
        library(&digilap_core::operators::MassMatrix::names())
    );
    assert_eq!(
        names_of("_COMPONENTS"),
        library(&digilap_core::shape_dna::Components::names())
    );
    assert_eq!(
        names_of("_NORMALIZATIONS"),
        library(&digilap_core::shape_dna::Normalization::names())
    );
    for preset in names_of("_TIMES").into_iter().filter(|p| p != "value") {
        let t: digilap_core::operators::KernelTime = preset.parse().unwrap();
        assert_eq!(t.to_string(), preset);
    }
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
    let text = python_binding();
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
        ("digilap_shape_dna_options", "_ShapeDnaOptions"),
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
