//! Gives the shared library an SONAME on ELF platforms, so that consumers record it rather than
//! the build path (docs/design.md, "C ABI rules"): `libdigilap.so.0.<minor>` for 0.x releases,
//! each of which may change the ABI, `libdigilap.so.<major>` from 1.0 on (CMakeLists.txt has
//! the same rule).
fn main() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if matches!(
        os.as_str(),
        "linux" | "freebsd" | "netbsd" | "openbsd" | "dragonfly"
    ) {
        let major = std::env::var("CARGO_PKG_VERSION_MAJOR").unwrap_or_else(|_| "0".into());
        let minor = std::env::var("CARGO_PKG_VERSION_MINOR").unwrap_or_else(|_| "0".into());
        let soversion = if major == "0" {
            format!("0.{minor}")
        } else {
            major
        };
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libdigilap.so.{soversion}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
