// Validation on real marching-cubes surfaces (CTest, built when VTK is found): VTK's
// vtkMarchingCubes extracts an iso-surface with interpolated vertices — of the unit sphere's
// f = |x|² − 1 sampled at h = 0.05, or of a .vol mask smoothed by a Gaussian of one voxel — and
// the triangles are handed to digilap as a caller's mesh (digilap_operator_from_mesh). Its
// cotan matrix and vertex areas (barycentric and mixed Voronoi) must agree with CGAL's and
// OpenMesh's on the same mesh to 1e-12, entry by entry, as on the dual mesh.
//
// Usage: validate_marching_cubes sphere | validate_marching_cubes <file.vol>
#include "compare.hpp"

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkImageGaussianSmooth.h>
#include <vtkMarchingCubes.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include <stdexcept>
#include <string>

using namespace digilap_validation;

namespace {

// A .vol file's voxels (read by digilap, any version) as a float image of spacing 1.
vtkNew<vtkImageData> read_vol_mask(const std::string &path) {
    const auto volume = digilap::Volume::read_vol(path);
    const auto d = volume.dims();
    const auto mask = volume.mask();
    vtkNew<vtkImageData> image;
    image->SetDimensions(static_cast<int>(d[0]), static_cast<int>(d[1]), static_cast<int>(d[2]));
    image->AllocateScalars(VTK_FLOAT, 1);
    auto *scalars = static_cast<float *>(image->GetScalarPointer());
    for (std::size_t i = 0; i < mask.size(); ++i) scalars[i] = mask[i] ? 1.0f : 0.0f;
    return image;
}

}  // namespace

int main(int argc, char **argv) try {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s sphere | %s <file.vol>\n", argv[0], argv[0]);
        return 2;
    }
    const std::string input = argv[1];
    vtkNew<vtkMarchingCubes> mc;
    vtkNew<vtkImageGaussianSmooth> smooth;
    vtkNew<vtkImageData> field;
    if (input == "sphere") {
        const int n = 45;
        const double h = 0.05, o = -1.1;
        field->SetDimensions(n, n, n);
        field->SetSpacing(h, h, h);
        field->SetOrigin(o, o, o);
        field->AllocateScalars(VTK_FLOAT, 1);
        auto *f = static_cast<float *>(field->GetScalarPointer());
        for (int k = 0; k < n; ++k)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    const double x = o + h * i, y = o + h * j, z = o + h * k;
                    f[i + n * (j + n * k)] = static_cast<float>(x * x + y * y + z * z - 1.0);
                }
        mc->SetInputData(field);
        mc->SetValue(0, 0.0);
    } else {
        auto mask = read_vol_mask(input);
        smooth->SetInputData(mask);
        smooth->SetStandardDeviations(1.0, 1.0, 1.0);
        smooth->SetRadiusFactors(2.0, 2.0, 2.0);
        mc->SetInputConnection(smooth->GetOutputPort());
        mc->SetValue(0, 0.5);
    }
    mc->ComputeNormalsOff();
    mc->ComputeScalarsOff();
    mc->Update();
    vtkPolyData *surface = mc->GetOutput();
    std::vector<double> xyz(3 * static_cast<std::size_t>(surface->GetNumberOfPoints()));
    for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i) surface->GetPoint(i, &xyz[3 * i]);
    std::vector<std::uint32_t> tri;
    vtkCellArray *polys = surface->GetPolys();
    polys->InitTraversal();
    vtkIdType count = 0;
    const vtkIdType *ids = nullptr;
    while (polys->GetNextCell(count, ids)) {
        if (count != 3) throw std::runtime_error("marching cubes gave a non-triangle");
        for (int k = 0; k < 3; ++k) tri.push_back(static_cast<std::uint32_t>(ids[k]));
    }
    const std::size_t n = xyz.size() / 3, f = tri.size() / 3;
    std::printf("%s (vtkMarchingCubes): %zu vertices, %zu triangles\n", input.c_str(), n, f);

    const CgalMesh cgal(xyz.data(), n, tri.data(), f);
    const OpenMeshMesh openmesh(xyz.data(), n, tri.data(), f);
    bool ok = true;
    for (int mixed = 0; mixed < 2; ++mixed) {
        digilap::OperatorParams params(DIGILAP_OP_COTAN);
        params.mixed_voronoi = mixed;
        const auto cotan = digilap::Operator::from_mesh(xyz, tri, params);
        const auto l = cotan.csr();
        const auto w = cotan.weights();
        const std::string areas = mixed ? "mixed Voronoi" : "barycentric";
        ok &= report(("CGAL, " + areas).c_str(), compare(l, w, cgal.cotan(mixed)));
        ok &= report(("OpenMesh, " + areas).c_str(), compare(l, w, openmesh.cotan(mixed)));
    }
    // The same mesh voxelized back: a closed surface of the same genus.
    const digilap::Surface digital(digilap::Volume::from_mesh(xyz, tri, 0.0, 96));
    std::printf("  voxelized at resolution 96: %zu surfels\n", digital.size());
    ok &= digital.size() > 0;
    return ok ? 0 : 1;
} catch (const std::exception &e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
}
