//! Development-only bridge (cxx) from Rust to CGAL 5.5 and OpenMesh 9, for digilap's validation
//! tests and side-by-side benchmarks. Not part of digilap's public API: C and C++ users go
//! through the stable C header (`include/digilap.h`) and its C++ wrapper.
//!
//! The C++ side is `validation/cpp/reference.{hpp,cpp}`, shared with the CTest validation
//! (`validation/validate_cotan.cpp`). Conventions are digilap's: the stiffness
//! `W_ij = ½(cot α_ij + cot β_ij)` (CGAL's `cotangent_weight` is `2(cot α + cot β)`, scaled by ¼
//! on the C++ side) and vertex areas `A_i`, with `L = diag(A)⁻¹ (W − diag(W·1))`.

use digilap::operators::CsrMatrix;

#[cxx::bridge(namespace = "digilap_validation")]
mod ffi {
    unsafe extern "C++" {
        include!("digilap-validation/cpp/bridge.hpp");

        /// A CGAL `Surface_mesh` over `Simple_cartesian<double>`.
        type CgalMesh;
        /// An OpenMesh `TriMesh_ArrayKernelT` with double points.
        type OpenMeshMesh;
        /// A cotan stiffness (CSR, off-diagonal) with vertex areas, held by C++.
        type CotanMatrix;

        /// Builds a CGAL mesh from `xyz[3n]` and `triangles[3f]` (errors on non-manifold input).
        fn cgal_mesh(xyz: &[f64], triangles: &[u32]) -> Result<UniquePtr<CgalMesh>>;
        /// CGAL's cotan stiffness and areas (barycentric or mixed Voronoi).
        fn cgal_cotan(mesh: &CgalMesh, mixed_voronoi: bool) -> Result<UniquePtr<CotanMatrix>>;
        /// `CGAL::Heat_method_3` distances from one vertex.
        fn cgal_heat_geodesic(
            mesh: &CgalMesh,
            source: u32,
            intrinsic_delaunay: bool,
        ) -> Result<Vec<f64>>;

        /// Builds an OpenMesh triangle mesh.
        fn openmesh_mesh(xyz: &[f64], triangles: &[u32]) -> Result<UniquePtr<OpenMeshMesh>>;
        /// OpenMesh's cotan stiffness and areas (halfedge traversal).
        fn openmesh_cotan(
            mesh: &OpenMeshMesh,
            mixed_voronoi: bool,
        ) -> Result<UniquePtr<CotanMatrix>>;

        fn cotan_nnz(m: &CotanMatrix) -> usize;
        fn cotan_row_ptr(m: &CotanMatrix) -> Vec<usize>;
        fn cotan_cols(m: &CotanMatrix) -> Vec<u32>;
        fn cotan_vals(m: &CotanMatrix) -> Vec<f64>;
        fn cotan_areas(m: &CotanMatrix) -> Vec<f64>;
    }
}

pub use ffi::{
    cgal_cotan, cgal_heat_geodesic, openmesh_cotan, CgalMesh, CotanMatrix, OpenMeshMesh,
};

/// Which reference library.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Library {
    /// CGAL 5.5 (`Surface_mesh`, `CGAL::Weights`).
    Cgal,
    /// OpenMesh 9 (halfedge traversal, sector helpers).
    OpenMesh,
}

/// A reference mesh built by one library, ready for repeated assembly.
pub enum ReferenceMesh {
    /// CGAL's.
    Cgal(cxx::UniquePtr<CgalMesh>),
    /// OpenMesh's.
    OpenMesh(cxx::UniquePtr<OpenMeshMesh>),
}

/// A cotan Laplacian assembled by a reference library, copied to Rust.
#[derive(Clone, Debug)]
pub struct ReferenceCotan {
    /// The off-diagonal stiffness `W` (CSR, rows sorted).
    pub stiffness: CsrMatrix,
    /// Vertex areas.
    pub areas: Vec<f64>,
}

impl ReferenceMesh {
    /// Builds `library`'s mesh from flat coordinates and triangles.
    pub fn new(
        library: Library,
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
    ) -> Result<Self, cxx::Exception> {
        let xyz = positions.as_flattened();
        let tri = triangles.as_flattened();
        Ok(match library {
            Library::Cgal => ReferenceMesh::Cgal(ffi::cgal_mesh(xyz, tri)?),
            Library::OpenMesh => ReferenceMesh::OpenMesh(ffi::openmesh_mesh(xyz, tri)?),
        })
    }

    /// Assembles the cotan Laplacian on the C++ side and leaves it there (what a benchmark
    /// times).
    pub fn assemble(
        &self,
        mixed_voronoi: bool,
    ) -> Result<cxx::UniquePtr<CotanMatrix>, cxx::Exception> {
        match self {
            ReferenceMesh::Cgal(m) => ffi::cgal_cotan(m, mixed_voronoi),
            ReferenceMesh::OpenMesh(m) => ffi::openmesh_cotan(m, mixed_voronoi),
        }
    }

    /// Assembles and copies the result to Rust.
    pub fn cotan(&self, mixed_voronoi: bool) -> Result<ReferenceCotan, cxx::Exception> {
        let m = self.assemble(mixed_voronoi)?;
        let stiffness = CsrMatrix {
            n: ffi::cotan_row_ptr(&m).len() - 1,
            row_ptr: ffi::cotan_row_ptr(&m),
            cols: ffi::cotan_cols(&m),
            vals: ffi::cotan_vals(&m),
        };
        debug_assert_eq!(stiffness.nnz(), ffi::cotan_nnz(&m));
        Ok(ReferenceCotan {
            stiffness,
            areas: ffi::cotan_areas(&m),
        })
    }
}
