// A bunny pipeline with the C++ wrapper: .vol → surface → II normals → heat operator (t = 3)
// → diffusion, geodesic distance, eigenvalues; the file as a grey-level image with a selection;
// and the error a bad call throws.
#include "digilap.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

int main(int argc, char **argv) try {
    const char *path = argc > 1 ? argv[1] : "data/bunny-64.vol";
    digilap::Surface surface(digilap::Volume::read_vol(path));
    auto normals = digilap::Normals::estimate(surface, DIGILAP_NORMALS_II, 6.0);
    digilap::Measures measures(surface, normals);
    digilap::OperatorParams params(DIGILAP_OP_HEAT);
    params.time = DIGILAP_TIME_VALUE;
    params.time_value = 3.0;
    digilap::Operator heat(surface, params, nullptr, &measures);
    const std::size_t n = surface.size();
    auto mu = measures.values(n);
    std::vector<double> g0(n, 0.0);
    g0[0] = 1.0 / mu[0];
    std::size_t iterations = 0;
    auto g = heat.diffusion_step(g0, 30.0, 1e-10, 1000, &iterations);
    double mass = std::inner_product(g.begin(), g.end(), mu.begin(), 0.0);
    auto d = heat.geodesic(normals, std::vector<std::uint32_t>{0});
    double far = *std::max_element(d.begin(), d.end());
    digilap::Eigenpairs pairs(heat, 10);
    std::printf("%s: %zu surfels, %zu CG iterations, mass %.12f, farthest %.2f voxels, "
                "λ1 = %.5f, residual %.1e\n",
                path, n, iterations, mass, far, pairs.values()[1], pairs.residual_max());
    // The same file as a grey-level image: ]0, 255] selects the non-zero voxels, the same surface.
    const auto image = digilap::Image::read(path);
    std::size_t selected = 0;
    const digilap::Surface from_image(
        digilap::Volume::from_image(image, digilap::Selection::threshold(0.0, 255.0), &selected));
    if (from_image.size() != n || image.dtype() != DIGILAP_DTYPE_U8 || selected == 0) return 1;
    // A caller's 16-bit buffer and a label selection.
    const std::vector<std::uint16_t> ramp = {0, 1, 2, 3, 4, 5, 6, 7};
    std::size_t kept = 0;
    digilap::Volume::from_image(
        digilap::Image::from_buffer(DIGILAP_DTYPE_U16, ramp.data(), ramp.size(), {2, 2, 2}),
        digilap::Selection::labels({2, 7}), &kept);
    if (kept != 2) return 1;
    // A mask on an anisotropic, mirrored grid: world centroids, the caller's voxel indices back.
    const std::vector<std::uint8_t> pair = {1, 1};
    const auto placed = digilap::Volume::from_mask(pair, {2, 1, 1}, {0.5, 1.0, 2.0},
                                                   {10.0, 0.0, 0.0}, {-1, 0, 0, 0, 1, 0, 0, 0, 1});
    const digilap::Surface slab(placed);
    const auto [inner, outer] = slab.voxels();
    // Surfel 0 is the −x face of voxel (0, 0, 0): grid frame x = −0.25, mirrored to 10.25.
    if (slab.size() != 10 || placed.spacing()[2] != 2.0 || placed.direction()[0] != -1.0 ||
        slab.centroids()[0] != 10.25 || inner[0] != 0 || outer[0] != -1)
        return 1;
    // The grey ramp at its 3.5 crossings, with gradient normals (+z: the ramp grows by 4 per z).
    const auto grey =
        digilap::Image::from_buffer(DIGILAP_DTYPE_U16, ramp.data(), ramp.size(), {2, 2, 2});
    const auto above = digilap::Selection::threshold(3.5, 1e300);
    const digilap::Surface upper(digilap::Volume::from_image(grey, above));
    const digilap::Surface crossing = upper.at_crossings(grey, above);
    const auto gradient = digilap::Normals::from_image_gradient(crossing, grey).values(crossing.size());
    if (crossing.size() != upper.size() || digilap::Mesh(crossing).vertices() == digilap::Mesh(upper).vertices())
        return 1;
    for (std::size_t i = 0; i < crossing.size(); ++i)
        if (std::abs(gradient[3 * i] * gradient[3 * i] + gradient[3 * i + 1] * gradient[3 * i + 1] +
                     gradient[3 * i + 2] * gradient[3 * i + 2] - 1.0) > 1e-12)
            return 1;
    // Meshes in: the bunny's dual mesh handed back as a caller's mesh — voxelized again at the
    // voxel size (one voxel per lattice point: the same solid up to the staircase's corners),
    // cotan on it equal to the dual-mesh cotan, and values carried to its vertices.
    const digilap::Mesh dual(surface);
    const auto dual_xyz = dual.vertices();
    const auto dual_tri = dual.triangles();
    const digilap::Surface again(digilap::Volume::from_mesh(dual_xyz, dual_tri, 1.0));
    if (again.size() < n / 2 || again.size() > 2 * n) return 1;
    digilap::OperatorParams cot(DIGILAP_OP_COTAN);
    if (digilap::Operator::from_mesh(dual_xyz, dual_tri, cot).weights() !=
        digilap::Operator(surface, cot, &dual).weights())
        return 1;
    const auto back = digilap::transfer_to_points(surface, &measures, dual_xyz,
                                                  std::vector<double>(2 * n, 1.0), 2);
    for (double v : back)
        if (std::abs(v - 1.0) > 1e-12) return 1;
    try {
        digilap::transfer_to_points(surface, nullptr, dual_xyz, std::vector<double>(n + 1, 0.0));
        return 1;  // a wrong length must throw
    } catch (const digilap::Error &e) {
        if (e.status() != DIGILAP_WRONG_LENGTH) return 1;
    }
    {
        // A block of two vectors equals their single applications, to the bit.
        std::vector<double> two(2 * n);
        for (std::size_t i = 0; i < n; ++i) {
            two[i] = static_cast<double>(i % 7);
            two[n + i] = static_cast<double>(i % 5) - 2.0;
        }
        const auto block = heat.apply_block(two, 2);
        const auto first = heat.apply(std::vector<double>(two.begin(), two.begin() + n));
        const auto second = heat.apply(std::vector<double>(two.begin() + n, two.end()));
        for (std::size_t i = 0; i < n; ++i)
            if (block[i] != first[i] || block[n + i] != second[i]) return 1;
    }
    try {
        heat.apply(std::vector<double>(n + 1, 0.0));
        return 1;  // a wrong length must throw
    } catch (const digilap::Error &e) {
        if (e.status() != DIGILAP_WRONG_LENGTH) return 1;
    }
    return (mass > 0.999999 && mass < 1.000001 && far > 10) ? 0 : 1;
} catch (const digilap::Error &e) {
    std::fprintf(stderr, "digilap error %d: %s\n", static_cast<int>(e.status()), e.what());
    return 1;
}
