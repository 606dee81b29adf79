// Validation against CGAL 5.5 and OpenMesh 9 (CTest): the dual (marching-cubes) mesh of a
// digital surface comes from digilap's C ABI; its cotan Laplacian is computed by digilap, by
// CGAL (Surface_mesh + CGAL::Weights) and by OpenMesh (halfedge traversal), and every matrix entry
// and vertex area must agree to 1e-12 (relative). Then digilap's heat-method geodesics (heat
// kernel operator on the digital surface) are compared with CGAL's Heat_method_3 on the dual mesh;
// the difference is reported and bounded, not expected to vanish (different discretisations).
//
// Usage: validate_cotan <shape spec> <h> | validate_cotan <file.vol>
#include "digilap.hpp"
#include "reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

namespace {

constexpr double kTolerance = 1e-12;

struct Comparison {
    double entry = 0.0;  // max |a − b| / |b| over entries not dominated by cancellation
    double row = 0.0;    // max |a − b| / |L_ii|: every entry, relative to its row's scale
    double area = 0.0;   // max |a − b| / |b| over vertex areas
};

// digilap's L (CSR from the C ABI) against a reference stiffness W and areas A:
// L_ij = W_ij / A_i, L_ii = −Σ_j W_ij / A_i.
Comparison compare(const digilap::Csr &l, const std::vector<double> &weights,
                   const digilap_validation::CotanMatrix &matrix) {
    struct {
        std::vector<std::size_t> row_ptr;
        std::vector<std::uint32_t> cols;
        std::vector<double> vals, areas;
    } ref{matrix.row_ptr(), matrix.cols(), matrix.vals(), matrix.areas()};
    Comparison c;
    const std::size_t n = weights.size();
    for (std::size_t i = 0; i < n; ++i) {
        c.area = std::max(c.area, std::abs(weights[i] - ref.areas[i]) / ref.areas[i]);
        std::map<std::uint32_t, double> expected;
        double diagonal = 0.0;
        for (std::size_t k = ref.row_ptr[i]; k < ref.row_ptr[i + 1]; ++k) {
            expected[ref.cols[k]] += ref.vals[k] / ref.areas[i];
            diagonal -= ref.vals[k];
        }
        expected[static_cast<std::uint32_t>(i)] += diagonal / ref.areas[i];
        std::map<std::uint32_t, double> got;
        for (std::size_t k = l.row_ptr[i]; k < l.row_ptr[i + 1]; ++k) got[l.cols[k]] += l.vals[k];
        const double scale = std::abs(expected[static_cast<std::uint32_t>(i)]);
        for (const auto &[j, b] : expected) {
            const double a = got.count(j) ? got[j] : 0.0;
            c.row = std::max(c.row, std::abs(a - b) / scale);
            if (std::abs(b) > 1e-6 * scale) c.entry = std::max(c.entry, std::abs(a - b) / std::abs(b));
        }
        for (const auto &[j, a] : got) {
            if (!expected.count(j)) c.row = std::max(c.row, std::abs(a) / scale);
        }
    }
    return c;
}

bool report(const char *what, const Comparison &c) {
    const bool ok = c.entry <= kTolerance && c.row <= kTolerance && c.area <= kTolerance;
    std::printf("  %-28s entries %.2e  rows %.2e  areas %.2e  %s\n", what, c.entry, c.row,
                c.area, ok ? "ok" : "FAIL");
    return ok;
}

double mean(const std::vector<double> &v) {
    double s = 0.0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
}

// Mean |a − b| over the mean of b.
double mean_relative_difference(const std::vector<double> &a, const std::vector<double> &b) {
    double s = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
    return s / (static_cast<double>(a.size()) * mean(b));
}

}  // namespace

int main(int argc, char **argv) try {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s <shape spec> <h> | %s <file.vol>\n", argv[0], argv[0]);
        return 2;
    }
    const std::string input = argv[1];
    const bool is_vol = input.size() > 4 && input.compare(input.size() - 4, 4, ".vol") == 0;
    std::unique_ptr<digilap::Shape> shape;
    std::unique_ptr<digilap::Volume> volume;
    if (is_vol) {
        volume.reset(new digilap::Volume(digilap::Volume::read_vol(input)));
    } else {
        if (argc < 3) throw std::invalid_argument("a shape needs a grid step h");
        shape.reset(new digilap::Shape(input));
        volume.reset(new digilap::Volume(digilap::Volume::from_shape(*shape, std::stod(argv[2]))));
    }
    digilap::Surface surface(*volume);
    digilap::Mesh mesh(surface);
    const auto xyz = mesh.vertices();
    const auto tri = mesh.triangles();
    const std::size_t n = mesh.vertex_count(), f = mesh.triangle_count();
    std::printf("%s: %zu vertices, %zu triangles\n", input.c_str(), n, f);

    const digilap_validation::CgalMesh cgal(xyz.data(), n, tri.data(), f);
    const digilap_validation::OpenMeshMesh openmesh(xyz.data(), n, tri.data(), f);
    bool ok = true;
    for (int mixed = 0; mixed < 2; ++mixed) {
        digilap::OperatorParams params(DIGILAP_OP_COTAN);
        params.mixed_voronoi = mixed;
        const digilap::Operator cotan(surface, params, &mesh);
        const auto l = cotan.csr();
        const auto w = cotan.weights();
        const std::string areas = mixed ? "mixed Voronoi" : "barycentric";
        ok &= report(("CGAL, " + areas).c_str(), compare(l, w, cgal.cotan(mixed)));
        ok &= report(("OpenMesh, " + areas).c_str(), compare(l, w, openmesh.cotan(mixed)));
    }

    // Geodesics from vertex (= surfel) 0: digilap's heat operator (paper's t, normals exact on a
    // shape, II otherwise) against CGAL's heat method on the dual mesh.
    const auto normals = shape ? digilap::Normals::estimate(surface, DIGILAP_NORMALS_EXACT, 0.0,
                                                            shape.get())
                               : digilap::Normals::estimate(surface, DIGILAP_NORMALS_II, 0.0);
    const digilap::Measures measures(surface, normals);
    digilap::OperatorParams heat_params(DIGILAP_OP_HEAT);
    if (is_vol) {  // grid units: the paper's t_h = 3 for volumes
        heat_params.time = DIGILAP_TIME_VALUE;
        heat_params.time_value = 3.0;
    }
    const digilap::Operator heat(surface, heat_params, nullptr, &measures);
    const auto ours = heat.geodesic(normals, std::vector<std::uint32_t>{0});
    const auto idt = cgal.heat_geodesic(0, true);
    const auto direct = cgal.heat_geodesic(0, false);
    const double vs_idt = mean_relative_difference(ours, idt);
    const double vs_direct = mean_relative_difference(ours, direct);
    std::printf("  geodesic: digilap vs CGAL heat method (intrinsic Delaunay) %.2f %%, (direct) "
                "%.2f %%\n",
                100 * vs_idt, 100 * vs_direct);
    if (input.rfind("sphere", 0) == 0) {
        // Great-circle distance on a sphere centred at the origin.
        std::vector<double> exact(n);
        const double r = std::sqrt(xyz[0] * xyz[0] + xyz[1] * xyz[1] + xyz[2] * xyz[2]);
        for (std::size_t i = 0; i < n; ++i) {
            const double *p = &xyz[3 * i];
            const double c = (p[0] * xyz[0] + p[1] * xyz[1] + p[2] * xyz[2]) /
                             (r * std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]));
            exact[i] = std::acos(std::max(-1.0, std::min(1.0, c)));
        }
        std::printf("  geodesic vs great circle: digilap %.2f %%, CGAL (iDT) %.2f %%, CGAL "
                    "(direct) %.2f %%\n",
                    100 * mean_relative_difference(ours, exact),
                    100 * mean_relative_difference(idt, exact),
                    100 * mean_relative_difference(direct, exact));
    }
    // Two heat methods on two discretisations of one surface: a few percent apart, not 1e-12.
    // A gap beyond 10 % would mean a unit, source or scaling error, not discretisation.
    if (!(vs_idt < 0.10)) {
        std::printf("  geodesic difference too large\n");
        ok = false;
    }
    return ok ? 0 : 1;
} catch (const std::exception &e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
}
