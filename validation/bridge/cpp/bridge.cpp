#include "digilap-validation/src/lib.rs.h"

#include <stdexcept>

namespace digilap_validation {
namespace {

void check_soup(rust::Slice<const double> xyz, rust::Slice<const std::uint32_t> triangles) {
    if (xyz.size() % 3 != 0 || triangles.size() % 3 != 0) {
        throw std::invalid_argument("coordinates and triangles come in threes");
    }
}

template <class T> rust::Vec<T> to_vec(const std::vector<T> &v) {
    rust::Vec<T> out;
    out.reserve(v.size());
    for (const T &x : v) out.push_back(x);
    return out;
}

}  // namespace

std::unique_ptr<CgalMesh> cgal_mesh(rust::Slice<const double> xyz,
                                    rust::Slice<const std::uint32_t> triangles) {
    check_soup(xyz, triangles);
    return std::make_unique<CgalMesh>(xyz.data(), xyz.size() / 3, triangles.data(),
                                      triangles.size() / 3);
}

std::unique_ptr<CotanMatrix> cgal_cotan(const CgalMesh &mesh, bool mixed_voronoi) {
    return std::make_unique<CotanMatrix>(mesh.cotan(mixed_voronoi));
}

rust::Vec<double> cgal_heat_geodesic(const CgalMesh &mesh, std::uint32_t source,
                                     bool intrinsic_delaunay) {
    return to_vec(mesh.heat_geodesic(source, intrinsic_delaunay));
}

std::unique_ptr<OpenMeshMesh> openmesh_mesh(rust::Slice<const double> xyz,
                                            rust::Slice<const std::uint32_t> triangles) {
    check_soup(xyz, triangles);
    return std::make_unique<OpenMeshMesh>(xyz.data(), xyz.size() / 3, triangles.data(),
                                          triangles.size() / 3);
}

std::unique_ptr<CotanMatrix> openmesh_cotan(const OpenMeshMesh &mesh, bool mixed_voronoi) {
    return std::make_unique<CotanMatrix>(mesh.cotan(mixed_voronoi));
}

std::size_t cotan_nnz(const CotanMatrix &m) { return m.nnz(); }
rust::Vec<std::size_t> cotan_row_ptr(const CotanMatrix &m) { return to_vec(m.row_ptr()); }
rust::Vec<std::uint32_t> cotan_cols(const CotanMatrix &m) { return to_vec(m.cols()); }
rust::Vec<double> cotan_vals(const CotanMatrix &m) { return to_vec(m.vals()); }
rust::Vec<double> cotan_areas(const CotanMatrix &m) { return to_vec(m.areas()); }

}  // namespace digilap_validation
