//! Compiles the cxx bridge and the CGAL/OpenMesh references (validation/cpp) and links
//! OpenMesh. Needs Debian's libcgal-dev, libeigen3-dev and libopenmesh-dev.
fn main() {
    let eigen = pkg_config::Config::new()
        .cargo_metadata(false)
        .probe("eigen3")
        .expect("Eigen 3 (libeigen3-dev) not found by pkg-config");
    let openmesh = pkg_config::Config::new()
        .probe("openmesh")
        .expect("OpenMesh (libopenmesh-dev) not found by pkg-config");
    let mut build = cxx_build::bridge("src/lib.rs");
    build
        .file("cpp/bridge.cpp")
        .file("../cpp/reference.cpp")
        .include("../cpp")
        .includes(&eigen.include_paths)
        .includes(&openmesh.include_paths)
        .std("c++17")
        // CGAL and Eigen are templates: an unoptimised reference would be a straw man.
        .opt_level(3)
        .define("NDEBUG", None)
        .define("CGAL_NDEBUG", None)
        .flag_if_supported("-Wno-unused-parameter")
        // GCC 12 false positive inside OpenMesh's property containers (uninitialised VectorT).
        .flag_if_supported("-Wno-maybe-uninitialized");
    build.compile("digilap_validation_cpp");
    for f in [
        "src/lib.rs",
        "cpp/bridge.cpp",
        "cpp/bridge.hpp",
        "../cpp/reference.cpp",
        "../cpp/reference.hpp",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
}
