// The MeshLab plugin's computations on a plain triangle mesh, independent of MeshLab's types:
// voxelize the mesh (digilap's winding-number voxelization, so broken meshes work), build the
// operator on its digital surface, compute, and carry the values back to the mesh's own
// vertices; or build a mesh operator on the caller's mesh directly. Everything goes through
// digilap's C++ header (digilap.hpp) over the C ABI; errors are thrown as digilap::Error (or
// std::invalid_argument for parameters), never anything else.
#ifndef DIGILAP_MESH_FILTERS_H
#define DIGILAP_MESH_FILTERS_H

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace digilap_meshlab {

/// A triangle mesh in double precision: `xyz[3·vertices]`, `triangles[3·faces]` (indices).
struct TriangleMesh {
    std::vector<double> xyz;
    std::vector<std::uint32_t> triangles;
    std::size_t vertex_count() const { return xyz.size() / 3; }
};

/// Where the operator lives.
enum class Domain {
    /// The digital surface of the mesh's voxelization (any mesh: holes, flips, duplicates and
    /// self-intersections are resolved by the generalized winding number).
    Voxels = 0,
    /// The caller's mesh itself (cotan, Belkin and the heat kinds; cotan needs an oriented
    /// manifold).
    Mesh = 1,
};

/// Operators offered to MeshLab users, in the order of the filters' enumeration.
struct OperatorChoice {
    int kind;          ///< a digilap_operator_kind value
    const char *label; ///< shown in MeshLab's dialog
};
const std::vector<OperatorChoice> &operator_choices();

/// What every filter needs besides its own inputs.
struct Settings {
    Domain domain = Domain::Voxels;
    /// Voxels along the bounding box's longest side (Voxels domain; 8 … 1024).
    int resolution = 128;
    /// A digilap_operator_kind value.
    int kind = 4;  // DIGILAP_OP_HEAT
    /// Kernel time t (length², the mesh's units); ≤ 0: digilap's scale-aware default.
    double time = 0.0;
    /// Integral-invariant normal radius (length units; ≤ 0: digilap's default, 3·h^0.33 in
    /// voxels). Voxels domain only.
    double normal_radius = 0.0;
    /// Worker threads (0: one per core).
    std::size_t threads = 0;
};

/// Values per vertex of the input mesh: `fields` fields of `vertex_count` values, one after
/// the other, plus what the computation measured (for MeshLab's log).
struct Result {
    std::vector<double> values;
    std::size_t fields = 0;
    std::vector<double> eigenvalues;  ///< eigenfunctions only
    double kernel_time = 0.0;         ///< t of a heat operator (0 for the others)
    std::size_t surfels = 0;          ///< digital surface size (Voxels domain)
    double voxel_size = 0.0;          ///< h (Voxels domain)
    std::vector<double> field(std::size_t i) const;
};

/// Progress in [0, 1] over the whole computation with the stage's name; return false to cancel
/// (the computation then throws digilap::Error with DIGILAP_CANCELLED).
using Progress = std::function<bool(double fraction, const std::string &stage)>;

/// The first `modes` eigenfunctions of −L (M-orthonormal on the operator's points, then carried
/// to the vertices), each with the sign that makes its entry of largest magnitude positive (the
/// lowest index among ties), and their eigenvalues (length⁻²).
Result eigenfunctions(const TriangleMesh &mesh, const Settings &settings, std::size_t modes,
                      const Progress &progress);

/// One implicit heat step `(I − τL) g = g0` from the `sources` (vertex ids), `g0` a unit total
/// mass shared equally by the sources (at their nearest surfels in the Voxels domain); `tau`
/// ≤ 0 takes the operator's kernel time (heat kinds) or 1e-3 of the squared bounding-box
/// diagonal (the others).
Result heat_diffusion(const TriangleMesh &mesh, const Settings &settings,
                      const std::vector<std::uint32_t> &sources, double tau,
                      const Progress &progress);

/// Geodesic distance (length units) from the `sources` by digilap's heat method (heat or
/// heat-extrapolated operators): unbiased away from the sources, the kernel-smoothed cone's
/// value (about 1.29·√t) at a source. `vertex_normals[3·vertices]` are
/// used in the Mesh domain (digilap's integral-invariant normals in the Voxels domain).
Result geodesic_distance(const TriangleMesh &mesh, const Settings &settings,
                         const std::vector<std::uint32_t> &sources,
                         const std::vector<double> &vertex_normals, const Progress &progress);

/// What the Laplacian is applied to.
enum class Attribute { Quality = 0, X = 1, Y = 2, Z = 3 };

/// `L·u` (sign Δ = div ∇; units of u per length²) of a per-vertex attribute: `quality` (one
/// value per vertex) or a coordinate (sampled exactly at the surfels in the Voxels domain).
Result laplacian(const TriangleMesh &mesh, const Settings &settings, Attribute attribute,
                 const std::vector<double> &quality, const Progress &progress);

}  // namespace digilap_meshlab

#endif
