// Reference implementations from CGAL 5.5 and OpenMesh 9, used to validate digilap's cotan
// Laplacian and heat-method geodesics on the same triangle meshes. Development only: the CTest
// validation (validate_cotan.cpp) and the Rust cxx bridge (validation/bridge) both call these.
//
// Conventions (digilap's, docs/design.md §3): the stiffness W_ij = ½(cot α_ij + cot β_ij) for every
// edge ij (both directions listed), vertex areas A_i (barycentric: a third of each incident
// triangle; mixed Voronoi: Meyer et al.), and L = diag(A)^{-1} (W − diag(W·1)).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace digilap_validation {

struct CotanMatrixBuilder;

/// A cotan Laplacian as assembled by a reference library: the symmetric off-diagonal
/// stiffness as an Eigen row-major sparse matrix (rows sorted, one entry per directed edge; the
/// natural product of a CGAL or OpenMesh pipeline) and the vertex areas. CSR copies on request.
class CotanMatrix {
public:
    CotanMatrix();
    ~CotanMatrix();
    CotanMatrix(CotanMatrix &&) noexcept;
    CotanMatrix &operator=(CotanMatrix &&) noexcept;
    std::size_t size() const;
    std::size_t nnz() const;
    std::vector<std::size_t> row_ptr() const;
    std::vector<std::uint32_t> cols() const;
    std::vector<double> vals() const;
    const std::vector<double> &areas() const;

private:
    friend struct CotanMatrixBuilder;
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// A CGAL `Surface_mesh<Simple_cartesian<double>::Point_3>` built from an indexed triangle soup.
class CgalMesh {
public:
    /// Throws std::invalid_argument when a face cannot be added (non-manifold input).
    CgalMesh(const double *xyz, std::size_t vertices, const std::uint32_t *triangles,
             std::size_t triangle_count);
    ~CgalMesh();
    CgalMesh(const CgalMesh &) = delete;
    CgalMesh &operator=(const CgalMesh &) = delete;
    /// Cotan stiffness from `CGAL::Weights::cotangent_weight` (which returns 2(cot α + cot β)
    /// on interior edges, hence the factor ¼) and areas from `CGAL::Weights::barycentric_area`
    /// or `mixed_voronoi_area`, assembled through an Eigen sparse matrix (the usual CGAL route).
    CotanMatrix cotan(bool mixed_voronoi) const;
    /// Geodesic distances from vertex `source` by `CGAL::Heat_method_3` (`intrinsic_delaunay`:
    /// on the intrinsic Delaunay triangulation, CGAL's advice for poor meshes; else direct).
    std::vector<double> heat_geodesic(std::uint32_t source, bool intrinsic_delaunay) const;
    std::size_t vertex_count() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// An OpenMesh `TriMesh_ArrayKernelT` with double-precision points.
class OpenMeshMesh {
public:
    OpenMeshMesh(const double *xyz, std::size_t vertices, const std::uint32_t *triangles,
                 std::size_t triangle_count);
    ~OpenMeshMesh();
    OpenMeshMesh(const OpenMeshMesh &) = delete;
    OpenMeshMesh &operator=(const OpenMeshMesh &) = delete;
    /// Cotan stiffness by halfedge traversal with OpenMesh's sector helpers
    /// (`calc_sector_vectors`, `calc_sector_area`), assembled through an Eigen sparse matrix.
    CotanMatrix cotan(bool mixed_voronoi) const;
    std::size_t vertex_count() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace digilap_validation
