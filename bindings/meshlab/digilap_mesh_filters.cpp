// The plugin's computations over digilap's C++ header (see digilap_mesh_filters.h).
#include "digilap_mesh_filters.h"

#include <digilap.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace digilap_meshlab {

const std::vector<OperatorChoice> &operator_choices() {
    static const std::vector<OperatorChoice> choices = {
        {DIGILAP_OP_HEAT, "heat (the paper's L_h)"},
        {DIGILAP_OP_HEAT_EXTRAPOLATED, "heat, Richardson-extrapolated"},
        {DIGILAP_OP_COTAN, "cotan"},
        {DIGILAP_OP_INTRINSIC_DELAUNAY, "intrinsic Delaunay cotan"},
        {DIGILAP_OP_MESH, "Belkin's mesh Laplacian"},
        {DIGILAP_OP_COMBI, "combinatorial"},
        {DIGILAP_OP_POLYGONAL, "polygonal, corrected normals (the most accurate spectrum)"},
    };
    return choices;
}

std::vector<double> Result::field(std::size_t i) const {
    std::size_t n = fields ? values.size() / fields : 0;
    return std::vector<double>(values.begin() + i * n, values.begin() + (i + 1) * n);
}

namespace {

bool is_heat(int kind) { return kind == DIGILAP_OP_HEAT || kind == DIGILAP_OP_HEAT_EXTRAPOLATED; }

/// The polygonal operator's values live on the pointels: offered where values only come out
/// (eigenfunctions), not where they go in at the surfels or the sources.
void refuse_pointel_operator(const Settings &s, const char *what) {
    if (s.kind == DIGILAP_OP_POLYGONAL) {
        throw std::invalid_argument(std::string("the polygonal operator gives eigenfunctions; ") +
                                    "for " + what + " choose another operator");
    }
}

/// Splits the host's progress into `steps` equal parts, one per digilap call.
class Steps {
public:
    Steps(const Progress &host, int steps) : host_(host), steps_(steps) {}
    /// Starts the next step (named `stage` unless digilap names its own).
    void next() { ++done_; }
    bool report(double fraction, const std::string &stage) const {
        double overall = (std::max(0, done_ - 1) + std::clamp(fraction, 0.0, 1.0)) / steps_;
        return host_ ? host_(std::min(overall, 1.0), stage) : true;
    }

private:
    const Progress &host_;
    int steps_;
    int done_ = 0;
};

void check_mesh(const TriangleMesh &mesh) {
    if (mesh.xyz.empty() || mesh.triangles.empty()) {
        throw std::invalid_argument("the mesh is empty (" + std::to_string(mesh.vertex_count()) +
                                    " vertices, " + std::to_string(mesh.triangles.size() / 3) +
                                    " triangles): digilap needs a triangle mesh");
    }
    for (std::size_t i = 0; i < mesh.xyz.size(); ++i) {
        if (!std::isfinite(mesh.xyz[i])) {
            throw std::invalid_argument("vertex " + std::to_string(i / 3) +
                                        " has a coordinate that is not finite");
        }
    }
    std::size_t n = mesh.vertex_count();
    for (std::uint32_t v : mesh.triangles) {
        if (v >= n) throw std::invalid_argument("a triangle refers to a missing vertex");
    }
}

void check_settings(const Settings &s) {
    if (s.domain == Domain::Voxels && (s.resolution < 8 || s.resolution > 1024)) {
        throw std::invalid_argument("the resolution must be between 8 and 1024 voxels (got " +
                                    std::to_string(s.resolution) + ")");
    }
    if (!std::isfinite(s.time) || !std::isfinite(s.normal_radius)) {
        throw std::invalid_argument("the kernel time and the normal radius must be finite");
    }
    bool known = std::any_of(operator_choices().begin(), operator_choices().end(),
                             [&](const OperatorChoice &c) { return c.kind == s.kind; });
    if (!known) throw std::invalid_argument("unknown operator " + std::to_string(s.kind));
    if (s.domain == Domain::Mesh && !(is_heat(s.kind) || s.kind == DIGILAP_OP_COTAN ||
                                      s.kind == DIGILAP_OP_MESH)) {
        throw std::invalid_argument(
            "on the mesh itself digilap offers the heat, heat-extrapolated, cotan and Belkin "
            "operators; choose one of them or the voxelized surface");
    }
}

digilap::OperatorParams params_of(const Settings &s) {
    digilap::OperatorParams p(static_cast<digilap_operator_kind>(s.kind));
    if (s.time > 0) {
        p.time = DIGILAP_TIME_VALUE;
        p.time_value = s.time;
    }
    return p;
}

/// The pipeline's objects: a voxelized surface with its normals and measures, or nothing but
/// the operator on the caller's mesh. Built inside a digilap::Context::Use.
struct Built {
    std::optional<digilap::Volume> volume;
    std::optional<digilap::Surface> surface;
    std::optional<digilap::Normals> normals;
    std::optional<digilap::Measures> measures;
    std::optional<digilap::Operator> op;
    double h = 0.0;
    bool on_pointels = false;  ///< the operator's values are on the pointels (polygonal)

    std::size_t size() const { return op->size(); }

    /// Values on the operator's points carried to the mesh vertices (identity on the mesh):
    /// pointel values (polygonal) are averaged to the surfels first.
    std::vector<double> to_vertices(const TriangleMesh &mesh, const std::vector<double> &v,
                                    std::size_t fields, Steps &steps) const {
        if (!surface) return v;
        steps.next();
        if (on_pointels) {
            std::vector<double> at_surfels = surface->pointel_values_at_surfels(v, fields);
            return digilap::transfer_to_points(*surface, &*measures, mesh.xyz, at_surfels,
                                               fields);
        }
        return digilap::transfer_to_points(*surface, &*measures, mesh.xyz, v, fields);
    }

    /// Vertex ids → the operator's point ids.
    std::vector<std::uint32_t> sources_of(const TriangleMesh &mesh,
                                          const std::vector<std::uint32_t> &vertices,
                                          Steps &steps) const {
        if (vertices.empty()) {
            throw std::invalid_argument("no vertex is selected: select the source vertices first");
        }
        for (std::uint32_t v : vertices) {
            if (v >= mesh.vertex_count()) throw std::invalid_argument("a source vertex is missing");
        }
        if (!surface) return vertices;
        std::vector<double> at;
        at.reserve(3 * vertices.size());
        for (std::uint32_t v : vertices) {
            at.insert(at.end(), mesh.xyz.begin() + 3 * v, mesh.xyz.begin() + 3 * v + 3);
        }
        steps.next();
        std::vector<std::uint32_t> ids = digilap::nearest_surfels(*surface, at);
        std::sort(ids.begin(), ids.end());
        ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
        return ids;
    }
};

/// Steps of `build`: voxelize, extract, normals, measures, operator (Voxels) or the operator.
int build_steps(const Settings &s) { return s.domain == Domain::Voxels ? 5 : 1; }

Built build(const TriangleMesh &mesh, const Settings &s, Steps &steps) {
    Built b;
    digilap::OperatorParams params = params_of(s);
    if (s.domain == Domain::Mesh) {
        steps.next();
        b.op.emplace(digilap::Operator::from_mesh(mesh.xyz, mesh.triangles, params));
        return b;
    }
    steps.next();
    b.volume.emplace(digilap::Volume::from_mesh(mesh.xyz, mesh.triangles, 0.0,
                                                static_cast<std::size_t>(s.resolution)));
    b.h = b.volume->spacing()[0];
    steps.next();
    b.surface.emplace(*b.volume);
    steps.next();
    b.normals.emplace(digilap::Normals::estimate(*b.surface, DIGILAP_NORMALS_II,
                                                 s.normal_radius));
    steps.next();
    b.measures.emplace(*b.surface, *b.normals);
    steps.next();
    b.op.emplace(*b.surface, params, nullptr, &*b.measures);
    b.on_pointels = s.kind == DIGILAP_OP_POLYGONAL;
    return b;
}

/// Runs `body(steps)` in a context of `settings.threads` threads reporting to `progress`.
template <class Body>
Result run(const Settings &settings, const Progress &progress, int steps_total, Body body) {
    Steps steps(progress, steps_total);
    digilap::Context context(settings.threads, [&](double f, const std::string &stage) {
        return steps.report(f, stage);
    });
    digilap::Context::Use use(context);
    return body(steps);
}

void describe(Result &r, const Built &b, const Settings &s) {
    if (b.surface) {
        r.surfels = b.surface->size();
        r.voxel_size = b.h;
    }
    r.kernel_time = is_heat(s.kind) ? b.op->time() : 0.0;
}

}  // namespace

Result eigenfunctions(const TriangleMesh &mesh, const Settings &settings, std::size_t modes,
                      const Progress &progress) {
    check_mesh(mesh);
    check_settings(settings);
    if (modes < 1 || modes > 200) {
        throw std::invalid_argument("the number of modes must be between 1 and 200");
    }
    int total = build_steps(settings) + 1 + (settings.domain == Domain::Voxels);
    return run(settings, progress, total, [&](Steps &steps) {
        Built b = build(mesh, settings, steps);
        steps.next();
        digilap::Eigenpairs pairs(*b.op, modes);
        std::size_t n = b.size();
        std::vector<double> all;
        all.reserve(n * modes);
        for (std::size_t i = 0; i < modes; ++i) {
            std::vector<double> v = pairs.vector(i);
            std::size_t at = 0;
            for (std::size_t j = 1; j < n; ++j) {
                if (std::fabs(v[j]) > std::fabs(v[at])) at = j;
            }
            if (v[at] < 0) {
                for (double &x : v) x = -x;
            }
            all.insert(all.end(), v.begin(), v.end());
        }
        Result r;
        r.values = b.to_vertices(mesh, all, modes, steps);
        r.fields = modes;
        r.eigenvalues = pairs.values();
        describe(r, b, settings);
        return r;
    });
}

Result heat_diffusion(const TriangleMesh &mesh, const Settings &settings,
                      const std::vector<std::uint32_t> &sources, double tau,
                      const Progress &progress) {
    check_mesh(mesh);
    check_settings(settings);
    refuse_pointel_operator(settings, "heat diffusion");
    if (!std::isfinite(tau)) throw std::invalid_argument("the diffusion time must be finite");
    bool voxels = settings.domain == Domain::Voxels;
    int total = build_steps(settings) + 1 + 2 * voxels;
    return run(settings, progress, total, [&](Steps &steps) {
        Built b = build(mesh, settings, steps);
        std::vector<std::uint32_t> ids = b.sources_of(mesh, sources, steps);
        std::vector<double> w = b.op->weights();
        std::vector<double> g0(b.size(), 0.0);
        for (std::uint32_t s : ids) {
            if (!(w[s] > 0)) throw std::invalid_argument("a source has no area");
            g0[s] += 1.0 / (static_cast<double>(ids.size()) * w[s]);
        }
        double step = tau;
        if (!(step > 0)) {
            if (is_heat(settings.kind)) {
                step = b.op->time();
            } else {
                double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
                for (std::size_t i = 0; i < mesh.xyz.size(); ++i) {
                    lo[i % 3] = std::min(lo[i % 3], mesh.xyz[i]);
                    hi[i % 3] = std::max(hi[i % 3], mesh.xyz[i]);
                }
                double d2 = 0;
                for (int a = 0; a < 3; ++a) d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
                step = 1e-3 * d2;
            }
        }
        steps.next();
        std::vector<double> g = b.op->diffusion_step(g0, step, 1e-10, 10000);
        Result r;
        r.values = b.to_vertices(mesh, g, 1, steps);
        r.fields = 1;
        describe(r, b, settings);
        return r;
    });
}

Result geodesic_distance(const TriangleMesh &mesh, const Settings &settings,
                         const std::vector<std::uint32_t> &sources,
                         const std::vector<double> &vertex_normals, const Progress &progress) {
    check_mesh(mesh);
    check_settings(settings);
    if (!is_heat(settings.kind)) {
        throw std::invalid_argument(
            "the geodesic distance uses digilap's heat method: choose the heat or the "
            "heat-extrapolated operator");
    }
    bool voxels = settings.domain == Domain::Voxels;
    if (!voxels && vertex_normals.size() != mesh.xyz.size()) {
        throw std::invalid_argument("one normal per vertex is needed on the mesh itself");
    }
    int total = build_steps(settings) + 1 + 2 * voxels;
    return run(settings, progress, total, [&](Steps &steps) {
        Built b = build(mesh, settings, steps);
        std::vector<std::uint32_t> ids = b.sources_of(mesh, sources, steps);
        std::optional<digilap::Normals> at_vertices;
        if (!voxels) at_vertices.emplace(digilap::Normals::at_vertices(vertex_normals));
        const digilap::Normals &normals = voxels ? *b.normals : *at_vertices;
        steps.next();
        // digilap's distances are unbiased away from the sources; at a source the value is
        // the kernel-smoothed cone's (about 1.29·√t), which is left as it is: shifting it to 0
        // would take that much from every other vertex.
        std::vector<double> d = b.op->geodesic(normals, ids);
        Result r;
        r.values = b.to_vertices(mesh, d, 1, steps);
        r.fields = 1;
        describe(r, b, settings);
        return r;
    });
}

Result laplacian(const TriangleMesh &mesh, const Settings &settings, Attribute attribute,
                 const std::vector<double> &quality, const Progress &progress) {
    check_mesh(mesh);
    check_settings(settings);
    refuse_pointel_operator(settings, "the Laplacian of an attribute");
    std::size_t nv = mesh.vertex_count();
    if (attribute == Attribute::Quality) {
        if (quality.size() != nv) throw std::invalid_argument("the mesh has no vertex quality");
        for (double q : quality) {
            if (!std::isfinite(q)) throw std::invalid_argument("a vertex quality is not finite");
        }
    }
    bool voxels = settings.domain == Domain::Voxels;
    bool carried_in = voxels && attribute == Attribute::Quality;
    int total = build_steps(settings) + 1 + voxels + carried_in;
    return run(settings, progress, total, [&](Steps &steps) {
        Built b = build(mesh, settings, steps);
        std::vector<double> u;
        if (attribute == Attribute::Quality) {
            if (voxels) {
                steps.next();
                u = digilap::transfer_to_surface(*b.surface, mesh.xyz, quality);
            } else {
                u = quality;
            }
        } else {
            int axis = static_cast<int>(attribute) - 1;
            std::vector<double> points = voxels ? b.surface->centroids() : mesh.xyz;
            u.resize(points.size() / 3);
            for (std::size_t i = 0; i < u.size(); ++i) u[i] = points[3 * i + axis];
        }
        steps.next();
        std::vector<double> lu = b.op->apply(u);
        Result r;
        r.values = b.to_vertices(mesh, lu, 1, steps);
        r.fields = 1;
        describe(r, b, settings);
        return r;
    });
}

}  // namespace digilap_meshlab
