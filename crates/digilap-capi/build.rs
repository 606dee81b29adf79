//! Gives the shared library an SONAME on ELF platforms, so that consumers record
//! `libdigilap.so.<major>` rather than the build path (docs/design.md §7).
fn main() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if matches!(
        os.as_str(),
        "linux" | "freebsd" | "netbsd" | "openbsd" | "dragonfly"
    ) {
        let major = std::env::var("CARGO_PKG_VERSION_MAJOR").unwrap_or_else(|_| "0".into());
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libdigilap.so.{major}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
