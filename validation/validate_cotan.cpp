// Validation against CGAL 5.5 and OpenMesh 9 (CTest): the dual (marching-cubes) mesh of a
// digital surface comes from digilap's C ABI; its cotan Laplacian is computed by digilap, by
// CGAL (Surface_mesh + CGAL::Weights) and by OpenMesh (halfedge traversal), and every matrix entry
// and vertex area must agree to 1e-12 (relative). Then digilap's heat-method geodesics (heat
// kernel operator on the digital surface) are compared with CGAL's Heat_method_3 on the dual mesh;
// the difference is reported and bounded, not expected to vanish (different discretisations).
//
// Usage: validate_cotan <shape spec> <h> | validate_cotan <file.vol>
#include "digilap.hpp"
#include "compare.hpp"
#include "reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <string>


using namespace digilap_validation;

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
    // The paper's t on the unit-size shapes (the scale-aware default follows ℓ = sqrt(A/4π),
    // 1.12 on this torus, whose tube radius 0.4 makes the larger kernel's bias visible).
    heat_params.time = DIGILAP_TIME_PAPER;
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
