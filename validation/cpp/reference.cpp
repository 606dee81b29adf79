// CGAL 5.5 and OpenMesh 9 references for digilap's cotan Laplacian and geodesics (see
// reference.hpp for the conventions).
#include "reference.hpp"

#include <CGAL/Heat_method_3/Surface_mesh_geodesic_distances_3.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Weights/barycentric_region_weights.h>
#include <CGAL/Weights/cotangent_weights.h>
#include <CGAL/Weights/mixed_voronoi_region_weights.h>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <Eigen/SparseCore>

#include <cmath>
#include <stdexcept>
#include <string>

namespace digilap_validation {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Triplet = Eigen::Triplet<double, int>;
using RowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

}  // namespace

struct CotanMatrix::Impl {
    RowMatrix stiffness;
    std::vector<double> areas;
};

CotanMatrix::CotanMatrix() : impl_(new Impl) {}
CotanMatrix::~CotanMatrix() = default;
CotanMatrix::CotanMatrix(CotanMatrix &&) noexcept = default;
CotanMatrix &CotanMatrix::operator=(CotanMatrix &&) noexcept = default;
std::size_t CotanMatrix::size() const { return impl_->areas.size(); }
std::size_t CotanMatrix::nnz() const { return impl_->stiffness.nonZeros(); }
std::vector<std::size_t> CotanMatrix::row_ptr() const {
    const int *p = impl_->stiffness.outerIndexPtr();
    return std::vector<std::size_t>(p, p + size() + 1);
}
std::vector<std::uint32_t> CotanMatrix::cols() const {
    const int *p = impl_->stiffness.innerIndexPtr();
    return std::vector<std::uint32_t>(p, p + nnz());
}
std::vector<double> CotanMatrix::vals() const {
    const double *p = impl_->stiffness.valuePtr();
    return std::vector<double>(p, p + nnz());
}
const std::vector<double> &CotanMatrix::areas() const { return impl_->areas; }

// Eigen's setFromTriplets (duplicates summed, rows sorted), kept as the product.
struct CotanMatrixBuilder {
    static CotanMatrix build(std::size_t n, const std::vector<Triplet> &triplets,
                             std::vector<double> areas) {
        CotanMatrix m;
        m.impl_->stiffness.resize(static_cast<int>(n), static_cast<int>(n));
        m.impl_->stiffness.setFromTriplets(triplets.begin(), triplets.end());
        m.impl_->areas = std::move(areas);
        return m;
    }
};

namespace {

void check_indices(std::size_t vertices, const std::uint32_t *triangles, std::size_t count) {
    for (std::size_t k = 0; k < 3 * count; ++k) {
        if (triangles[k] >= vertices) {
            throw std::invalid_argument("triangle index out of range");
        }
    }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// CGAL

struct CgalMesh::Impl {
    // Mutable: the heat method works through a temporary vertex property.
    mutable SurfaceMesh mesh;
};

CgalMesh::CgalMesh(const double *xyz, std::size_t vertices, const std::uint32_t *triangles,
                   std::size_t triangle_count)
    : impl_(new Impl) {
    check_indices(vertices, triangles, triangle_count);
    SurfaceMesh &m = impl_->mesh;
    m.reserve(vertices, 3 * triangle_count / 2, triangle_count);
    for (std::size_t i = 0; i < vertices; ++i) {
        m.add_vertex(Point(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
    }
    for (std::size_t f = 0; f < triangle_count; ++f) {
        const auto v = [&](int k) { return SurfaceMesh::Vertex_index(triangles[3 * f + k]); };
        if (m.add_face(v(0), v(1), v(2)) == SurfaceMesh::null_face()) {
            throw std::invalid_argument("CGAL Surface_mesh rejected triangle " + std::to_string(f));
        }
    }
}

CgalMesh::~CgalMesh() = default;

std::size_t CgalMesh::vertex_count() const { return impl_->mesh.number_of_vertices(); }

CotanMatrix CgalMesh::cotan(bool mixed_voronoi) const {
    const SurfaceMesh &m = impl_->mesh;
    const std::size_t n = m.number_of_vertices();
    std::vector<Triplet> triplets;
    triplets.reserve(2 * m.number_of_edges());
    for (const auto e : m.edges()) {
        const auto h = m.halfedge(e);
        if (m.is_border(e)) {
            // CGAL's border convention is a single cotangent (Edge_cotangent_weight); digilap's
            // dual meshes are closed, so an open input is a caller error here.
            throw std::invalid_argument("the reference expects a closed mesh");
        }
        const Point &p0 = m.point(m.target(h));
        const Point &p1 = m.point(m.source(h));
        const Point &p2 = m.point(m.target(m.next(h)));
        const Point &p3 = m.point(m.source(m.prev(m.opposite(h))));
        // cotangent_weight(t, r, p, q) = 2(cot∠(q,t,r) + cot∠(r,p,q)): the angles at p2 and p3.
        const double w = CGAL::Weights::cotangent_weight(p2, p1, p3, p0) / 4.0;
        const int i = static_cast<int>(m.source(h)), j = static_cast<int>(m.target(h));
        triplets.emplace_back(i, j, w);
        triplets.emplace_back(j, i, w);
    }
    std::vector<double> areas(n, 0.0);
    for (const auto f : m.faces()) {
        const auto h0 = m.halfedge(f);
        const SurfaceMesh::Halfedge_index hs[3] = {h0, m.next(h0), m.prev(h0)};
        // Corner k is target(hs[k]), between source(hs[k]) and target(next(hs[k])).
        const auto corner = [&](int k, int offset) -> const Point & {
            const auto h = hs[k];
            return m.point(offset < 0 ? m.source(h) : offset == 0 ? m.target(h)
                                                                  : m.target(m.next(h)));
        };
        int obtuse = -1;
        for (int k = 0; k < 3; ++k) {
            if (CGAL::angle(corner(k, -1), corner(k, 0), corner(k, 1)) == CGAL::OBTUSE) obtuse = k;
        }
        for (int k = 0; k < 3; ++k) {
            const auto v = m.target(hs[k]);
            if (!mixed_voronoi) {
                // CGAL's region functions measure the region of their middle argument.
                areas[v] += CGAL::Weights::barycentric_area(corner(k, -1), corner(k, 0),
                                                            corner(k, 1));
            } else if (obtuse < 0) {
                areas[v] += CGAL::Weights::mixed_voronoi_area(corner(k, -1), corner(k, 0),
                                                              corner(k, 1));
            } else {
                // CGAL 5.5's mixed_voronoi_area gives A/2 to *every* corner of an obtuse
                // triangle (its region is cut at the midpoint of the edge opposite the corner
                // asked for, so the three regions sum to 3A/2). Meyer et al., digilap, and CGAL's
                // own Secure_cotangent_weight_with_voronoi_area give A/2 to the obtuse corner
                // and A/4 to the others.
                const double area =
                    std::sqrt(CGAL::squared_area(corner(k, -1), corner(k, 0), corner(k, 1)));
                areas[v] += obtuse == k ? area / 2.0 : area / 4.0;
            }
        }
    }
    return CotanMatrixBuilder::build(n, triplets, std::move(areas));
}

std::vector<double> CgalMesh::heat_geodesic(std::uint32_t source, bool intrinsic_delaunay) const {
    SurfaceMesh &m = impl_->mesh;
    if (source >= m.number_of_vertices()) {
        throw std::invalid_argument("source vertex out of range");
    }
    // The distances live in a temporary vertex property of the mesh.
    auto dmap = m.add_property_map<SurfaceMesh::Vertex_index, double>("v:heat_distance", 0.0)
                    .first;
    const SurfaceMesh::Vertex_index s(source);
    if (intrinsic_delaunay) {
        CGAL::Heat_method_3::estimate_geodesic_distances(
            m, dmap, s, CGAL::Heat_method_3::Intrinsic_Delaunay());
    } else {
        CGAL::Heat_method_3::estimate_geodesic_distances(m, dmap, s,
                                                         CGAL::Heat_method_3::Direct());
    }
    std::vector<double> d(m.number_of_vertices());
    for (const auto v : m.vertices()) {
        d[v] = dmap[v];
    }
    m.remove_property_map(dmap);
    return d;
}

// ---------------------------------------------------------------------------------------------
// OpenMesh

namespace {
struct DoubleTraits : public OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

// cot of the angle at the centre of the sector of `in` (the vertex `in` points to).
double sector_cot(const TriMesh &m, TriMesh::HalfedgeHandle in) {
    TriMesh::Normal v0, v1;
    m.calc_sector_vectors(in, v0, v1);
    return OpenMesh::dot(v0, v1) / OpenMesh::cross(v0, v1).norm();
}
}  // namespace

struct OpenMeshMesh::Impl {
    TriMesh mesh;
};

OpenMeshMesh::OpenMeshMesh(const double *xyz, std::size_t vertices,
                           const std::uint32_t *triangles, std::size_t triangle_count)
    : impl_(new Impl) {
    check_indices(vertices, triangles, triangle_count);
    TriMesh &m = impl_->mesh;
    m.reserve(vertices, 3 * triangle_count / 2, triangle_count);
    std::vector<TriMesh::VertexHandle> handles(vertices);
    for (std::size_t i = 0; i < vertices; ++i) {
        handles[i] = m.add_vertex(TriMesh::Point(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
    }
    for (std::size_t f = 0; f < triangle_count; ++f) {
        const auto fh = m.add_face(handles[triangles[3 * f]], handles[triangles[3 * f + 1]],
                                   handles[triangles[3 * f + 2]]);
        if (!fh.is_valid()) {
            throw std::invalid_argument("OpenMesh rejected triangle " + std::to_string(f));
        }
    }
}

OpenMeshMesh::~OpenMeshMesh() = default;

std::size_t OpenMeshMesh::vertex_count() const { return impl_->mesh.n_vertices(); }

CotanMatrix OpenMeshMesh::cotan(bool mixed_voronoi) const {
    const TriMesh &m = impl_->mesh;
    const std::size_t n = m.n_vertices();
    std::vector<Triplet> triplets;
    triplets.reserve(4 * m.n_edges());
    std::vector<double> areas(n, 0.0);
    for (const auto h : m.halfedges()) {
        if (m.is_boundary(h)) {
            continue;
        }
        // The corner opposite h is the centre of the sector of next(h): the angle between
        // next(next(h)) and opposite(next(h)).
        const double cot = sector_cot(m, m.next_halfedge_handle(h));
        const int i = m.from_vertex_handle(h).idx(), j = m.to_vertex_handle(h).idx();
        // Each halfedge adds its face's ½ cot to both directions of its edge.
        triplets.emplace_back(i, j, 0.5 * cot);
        triplets.emplace_back(j, i, 0.5 * cot);
    }
    for (const auto f : m.faces()) {
        const auto h0 = m.halfedge_handle(f);
        const double area = m.calc_sector_area(h0);
        if (!mixed_voronoi) {
            for (const auto v : m.fv_range(f)) {
                areas[v.idx()] += area / 3.0;
            }
            continue;
        }
        // Meyer et al.: Voronoi region in non-obtuse triangles, else area/2 at the obtuse
        // corner and area/4 at the others. Corner of sector `in` = to_vertex(in).
        TriMesh::HalfedgeHandle corners[3] = {h0, m.next_halfedge_handle(h0),
                                              m.prev_halfedge_handle(h0)};
        double cots[3];
        for (int k = 0; k < 3; ++k) cots[k] = sector_cot(m, corners[k]);
        int obtuse = -1;
        for (int k = 0; k < 3; ++k) {
            if (cots[k] < 0.0) obtuse = k;
        }
        for (int k = 0; k < 3; ++k) {
            const int v = m.to_vertex_handle(corners[k]).idx();
            if (obtuse >= 0) {
                areas[v] += obtuse == k ? area / 2.0 : area / 4.0;
                continue;
            }
            // Edges from the corner: next(in) (opposite the corner before it) and opposite(in).
            TriMesh::Normal e_out, e_in;
            m.calc_sector_vectors(corners[k], e_out, e_in);
            // e_out = to(next(in)) − corner joins the corner to the next corner, so it is
            // opposite the previous corner; e_in = from(in) − corner is opposite the next one.
            const double cot_next = cots[(k + 1) % 3];
            const double cot_prev = cots[(k + 2) % 3];
            areas[v] += (e_out.sqrnorm() * cot_prev + e_in.sqrnorm() * cot_next) / 8.0;
        }
    }
    return CotanMatrixBuilder::build(n, triplets, std::move(areas));
}

}  // namespace digilap_validation
