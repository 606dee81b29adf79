// cxx glue over validation/cpp/reference.hpp (free functions over the reference classes).
#pragma once

#include "reference.hpp"
#include "rust/cxx.h"

#include <memory>

namespace digilap_validation {

std::unique_ptr<CgalMesh> cgal_mesh(rust::Slice<const double> xyz,
                                    rust::Slice<const std::uint32_t> triangles);
std::unique_ptr<CotanMatrix> cgal_cotan(const CgalMesh &mesh, bool mixed_voronoi);
rust::Vec<double> cgal_heat_geodesic(const CgalMesh &mesh, std::uint32_t source,
                                     bool intrinsic_delaunay);

std::unique_ptr<OpenMeshMesh> openmesh_mesh(rust::Slice<const double> xyz,
                                            rust::Slice<const std::uint32_t> triangles);
std::unique_ptr<CotanMatrix> openmesh_cotan(const OpenMeshMesh &mesh, bool mixed_voronoi);

std::size_t cotan_nnz(const CotanMatrix &m);
rust::Vec<std::size_t> cotan_row_ptr(const CotanMatrix &m);
rust::Vec<std::uint32_t> cotan_cols(const CotanMatrix &m);
rust::Vec<double> cotan_vals(const CotanMatrix &m);
rust::Vec<double> cotan_areas(const CotanMatrix &m);

}  // namespace digilap_validation
