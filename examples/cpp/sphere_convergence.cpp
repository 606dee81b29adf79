// The heat operator L_h^* converges on the unit sphere (C++ wrapper): Δz = −2z.
#include "digilap.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

int main() try {
    digilap::Shape sphere("sphere");
    std::printf("digilap %s: heat operator on the unit sphere, u = z\n", digilap::version().c_str());
    double previous = std::numeric_limits<double>::infinity();
    bool ok = true;
    for (double h = 0.2; h > 0.04; h /= 2) {
        digilap::Surface surface(digilap::Volume::from_shape(sphere, h));
        auto normals = digilap::Normals::estimate(surface, DIGILAP_NORMALS_EXACT, 0.0, &sphere);
        digilap::Measures measures(surface, normals);
        digilap::Operator heat(surface, digilap::OperatorParams(DIGILAP_OP_HEAT), nullptr,
                               &measures, &sphere);
        auto xyz = surface.centroids();
        std::vector<double> u(surface.size());
        for (std::size_t i = 0; i < u.size(); i++) {
            u[i] = xyz[3 * i + 2] / std::hypot(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        }
        auto lu = heat.apply(u);
        double err = 0, ref = 0;
        for (std::size_t i = 0; i < u.size(); i++) {
            err += (lu[i] + 2 * u[i]) * (lu[i] + 2 * u[i]);
            ref += 4 * u[i] * u[i];
        }
        double e = std::sqrt(err / ref);
        std::printf("h = %.4f  surfels = %6zu  relative l2 error = %.4f\n", h, u.size(), e);
        ok = ok && e < previous;
        previous = e;
    }
    // The polygonal corrected-normal operator acts on the pointels, at their own points.
    {
        digilap::Surface surface(digilap::Volume::from_shape(sphere, 0.1));
        auto normals = digilap::Normals::estimate(surface, DIGILAP_NORMALS_EXACT, 0.0, &sphere);
        digilap::Measures measures(surface, normals);
        digilap::OperatorParams params(DIGILAP_OP_POLYGONAL);
        params.polygonal_lambda = 0.01;
        digilap::Operator polygonal(surface, params, nullptr, &measures);
        auto xyz = polygonal.points();
        ok = ok && std::fabs(surface.length_scale() - 1.0) < 0.02;
        std::vector<double> u(polygonal.size());
        ok = ok && xyz.size() == 3 * u.size() && u.size() == surface.size() + 2;
        for (std::size_t i = 0; i < u.size(); i++) {
            u[i] = xyz[3 * i + 2] / std::hypot(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        }
        auto lu = polygonal.apply(u);
        double err = 0, ref = 0;
        for (std::size_t i = 0; i < u.size(); i++) {
            err += (lu[i] + 2 * u[i]) * (lu[i] + 2 * u[i]);
            ref += 4 * u[i] * u[i];
        }
        std::printf("polygonal (lambda = 0.01), h = 0.1: %zu pointels, relative l2 error = %.4f\n",
                    u.size(), std::sqrt(err / ref));
        ok = ok && std::sqrt(err / ref) < 0.2;
    }
    return ok ? 0 : 1;
} catch (const digilap::Error &e) {
    std::fprintf(stderr, "digilap error %d: %s\n", static_cast<int>(e.status()), e.what());
    return 1;
}
