// CTest for vtkDigilapSurfaceFilter: a digital unit sphere built in VTK (h = 0.1), the filter's
// output against digilap's C ABI run on the same voxels, against the sphere's exact values, under
// rotated, translated and reflected image frames, and on bad input.
#include "vtkDigilapSurfaceFilter.h"

#include <digilap.hpp>

#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkImageData.h>
#include <vtkImageEllipsoidSource.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <string>
#include <vector>

namespace {

int failures = 0;

#define CHECK(cond)                                                                   \
    do {                                                                              \
        if (!(cond)) {                                                                \
            std::printf("FAILED %s:%d: %s\n", __FILE__, __LINE__, #cond);            \
            ++failures;                                                               \
        }                                                                             \
    } while (0)

constexpr double kPi = 3.14159265358979323846;
constexpr double kH = 0.1;
constexpr int kSize = 27;  // indices 0…26, centre 13: the unit sphere at h = 0.1

/// Counts the error events of an object (and keeps them off the terminal).
class ErrorCounter : public vtkCommand {
public:
    static ErrorCounter *New() { return new ErrorCounter; }
    void Execute(vtkObject *, unsigned long, void *data) override {
        ++count;
        last = data ? static_cast<const char *>(data) : "";
    }
    int count = 0;
    std::string last;
};

/// The digital unit sphere: value `in` inside, `out` outside (vtkImageEllipsoidSource), grid
/// step h, centred at the origin.
vtkSmartPointer<vtkImageData> sphere_image(double in = 1.0, double out = 0.0) {
    vtkNew<vtkImageEllipsoidSource> source;
    source->SetWholeExtent(0, kSize - 1, 0, kSize - 1, 0, kSize - 1);
    source->SetCenter(13, 13, 13);
    source->SetRadius(10, 10, 10);
    source->SetInValue(in);
    source->SetOutValue(out);
    source->SetOutputScalarTypeToUnsignedChar();
    source->Update();
    auto image = vtkSmartPointer<vtkImageData>::New();
    image->DeepCopy(source->GetOutput());
    image->SetSpacing(kH, kH, kH);
    image->SetOrigin(-13 * kH, -13 * kH, -13 * kH);
    return image;
}

std::vector<std::uint8_t> mask_of(vtkImageData *image, double lo, double hi) {
    vtkDataArray *s = image->GetPointData()->GetScalars();
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(s->GetNumberOfTuples()));
    for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i) {
        const double v = s->GetComponent(i, 0);
        mask[static_cast<std::size_t>(i)] = v >= lo && v <= hi;
    }
    return mask;
}

std::vector<double> values(vtkPolyData *mesh, const char *name) {
    vtkDataArray *a = mesh->GetPointData()->GetArray(name);
    std::vector<double> v;
    if (!a) return v;
    for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
        for (int c = 0; c < a->GetNumberOfComponents(); ++c) v.push_back(a->GetComponent(i, c));
    return v;
}

double max_abs(const std::vector<double> &v) {
    double m = 0.0;
    for (double x : v) m = std::max(m, std::abs(x));
    return m;
}

/// Volume enclosed by a closed triangle mesh (divergence theorem; > 0 when the triangles are
/// counter-clockwise from outside).
double enclosed_volume(vtkPolyData *mesh) {
    double volume = 0.0;
    vtkCellArray *polys = mesh->GetPolys();
    polys->InitTraversal();
    vtkIdType count;
    const vtkIdType *ids;
    while (polys->GetNextCell(count, ids)) {
        double a[3], b[3], c[3];
        mesh->GetPoint(ids[0], a);
        mesh->GetPoint(ids[1], b);
        mesh->GetPoint(ids[2], c);
        volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                   a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
    }
    return volume;
}

/// Records the ProgressEvent values of an algorithm; sets AbortExecute at the `abort_at`-th
/// event (0: never).
class ProgressRecorder : public vtkCommand {
public:
    static ProgressRecorder *New() { return new ProgressRecorder; }
    void Execute(vtkObject *caller, unsigned long, void *data) override {
        values.push_back(*static_cast<double *>(data));
        if (abort_at > 0 && static_cast<int>(values.size()) == abort_at) {
            static_cast<vtkAlgorithm *>(caller)->SetAbortExecute(1);
        }
    }
    std::vector<double> values;
    int abort_at = 0;
};

vtkSmartPointer<vtkPolyData> run(vtkDigilapSurfaceFilter *filter, vtkImageData *image) {
    filter->SetInputData(image);
    filter->Update();
    auto out = vtkSmartPointer<vtkPolyData>::New();
    out->DeepCopy(filter->GetOutput());
    return out;
}

}  // namespace

int main() {
    // --- The sphere, with every output on.
    auto image = sphere_image();
    vtkNew<vtkDigilapSurfaceFilter> filter;
    filter->SetLaplacianInput(vtkDigilapSurfaceFilter::COORDINATE);
    filter->SetLaplacianCoordinate(2);
    auto plain = run(filter, image);
    const vtkIdType n = plain->GetNumberOfPoints();

    // The C ABI on the same voxels on the same grid (spacing h, origin −13h).
    const std::vector<std::uint8_t> sphere_mask = mask_of(image, 0.5, 1e300);
    const auto volume = digilap::Volume::from_image(digilap::Image::from_buffer(
        DIGILAP_DTYPE_U8, sphere_mask.data(), sphere_mask.size(),
        {std::size_t{kSize}, std::size_t{kSize}, std::size_t{kSize}}, {kH, kH, kH},
        {-13 * kH, -13 * kH, -13 * kH}));
    const digilap::Surface surface(volume);
    const digilap::Mesh mesh(surface);
    const auto normals = digilap::Normals::estimate(surface, DIGILAP_NORMALS_II);
    const digilap::Measures measures(surface, normals);
    const digilap::Operator heat(surface, digilap::OperatorParams(DIGILAP_OP_HEAT), &mesh,
                                 &measures);
    std::printf("sphere h = %g: %lld points, %lld triangles\n", kH, static_cast<long long>(n),
                static_cast<long long>(plain->GetNumberOfPolys()));
    CHECK(static_cast<std::size_t>(n) == surface.size());
    CHECK(static_cast<std::size_t>(plain->GetNumberOfPolys()) == mesh.triangle_count());
    const std::vector<double> centroids = surface.centroids();
    double position_error = 0.0;
    for (vtkIdType i = 0; i < n; ++i) {
        double p[3];
        plain->GetPoint(i, p);
        for (int a = 0; a < 3; ++a)
            position_error = std::max(position_error, std::abs(p[a] - centroids[3 * i + a]));
    }
    CHECK(position_error < 1e-14);

    std::vector<double> z(static_cast<std::size_t>(n));
    for (vtkIdType i = 0; i < n; ++i) z[i] = centroids[3 * i + 2];
    const std::vector<double> lz_abi = heat.apply(z);
    const std::vector<double> lz = values(plain, "Laplacian");
    CHECK(lz.size() == lz_abi.size());
    double abi_difference = 0.0;
    for (std::size_t i = 0; i < lz.size() && i < lz_abi.size(); ++i)
        abi_difference = std::max(abi_difference, std::abs(lz[i] - lz_abi[i]));
    std::printf("Laplacian of z: max |filter − C ABI| = %.3g (max |L z| = %.3g)\n",
                abi_difference, max_abs(lz_abi));
    CHECK(abi_difference <= 1e-12 * max_abs(lz_abi));

    // Against the sphere: Δz = −2z (the centroids are O(h) off the sphere, which the heat
    // operator's 1/t amplifies; the projected z below is the paper's setting), μ sums to 4π,
    // normals point outward.
    const std::vector<double> nrm = values(plain, "Normals");
    const std::vector<double> mu = values(plain, "Mu");
    double err2 = 0.0, ref2 = 0.0, area = 0.0, worst_alignment = 1.0;
    for (vtkIdType i = 0; i < n; ++i) {
        double p[3];
        plain->GetPoint(i, p);
        const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        const double exact = -2.0 * p[2] / r;
        err2 += (lz[i] - exact) * (lz[i] - exact);
        ref2 += exact * exact;
        area += mu[i];
        const double *v = &nrm[3 * i];
        worst_alignment = std::min(worst_alignment, (v[0] * p[0] + v[1] * p[1] + v[2] * p[2]) / r);
    }
    const double relative = std::sqrt(err2 / ref2);
    std::printf("Laplacian of z against −2z: relative l2 %.4f; Σμ / 4π = %.4f; min n·x/|x| = %.3f\n",
                relative, area / (4 * kPi), worst_alignment);
    CHECK(relative < 0.25);
    CHECK(std::abs(area / (4 * kPi) - 1.0) < 0.02);
    CHECK(worst_alignment > 0.9);
    CHECK(enclosed_volume(plain) > 0.9 * 4.0 / 3.0 * kPi);
    vtkDataArray *t = plain->GetFieldData()->GetArray("KernelTime");
    vtkDataArray *ell = plain->GetFieldData()->GetArray("LengthScale");
    CHECK(ell && std::abs(ell->GetComponent(0, 0) - 1.0) < 0.05);
    const double l = ell ? ell->GetComponent(0, 0) : 1.0;
    CHECK(t && std::abs(t->GetComponent(0, 0) - 0.1 * l * l * std::cbrt(kH / l)) < 1e-15);

    // --- Geodesic distance and heat diffusion from the north pole.
    vtkIdType top = 0;
    for (vtkIdType i = 0; i < n; ++i)
        if (plain->GetPoint(i)[2] > plain->GetPoint(top)[2]) top = i;
    filter->SetSourcePointId(top);
    filter->ComputeGeodesicDistanceOn();
    filter->ComputeHeatDiffusionOn();
    auto sourced = run(filter, image);
    const std::vector<double> d = values(sourced, "GeodesicDistance");
    const std::vector<double> g = values(sourced, "HeatDiffusion");
    CHECK(d.size() == static_cast<std::size_t>(n) && g.size() == static_cast<std::size_t>(n));
    double d_err = 0.0, mass = 0.0;
    for (vtkIdType i = 0; i < n && d.size() == static_cast<std::size_t>(n); ++i) {
        double p[3];
        sourced->GetPoint(i, p);
        const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        d_err += std::abs(d[i] - std::acos(std::max(-1.0, std::min(1.0, p[2] / r)))) / n;
        mass += mu[i] * g[i];
    }
    std::printf("geodesic: mean |d − great circle| = %.4f (π = antipode); heat mass Σμg = %.12f\n",
                d_err, mass);
    CHECK(d_err < 0.1);
    CHECK(std::abs(mass - 1.0) < 1e-8);
    const std::vector<double> d_abi = heat.geodesic(normals, std::vector<std::uint32_t>{
                                                                  static_cast<std::uint32_t>(top)});
    double d_difference = 0.0;
    for (std::size_t i = 0; i < d.size() && i < d_abi.size(); ++i)
        d_difference = std::max(d_difference, std::abs(d[i] - d_abi[i]));
    CHECK(d_difference < 1e-12);
    filter->ComputeGeodesicDistanceOff();
    filter->ComputeHeatDiffusionOff();

    // --- A rotated and translated frame: D = rotation by 90° about x, origin (5, −2, 1).
    // Physical points are D·(p − o₁) + o₂, normals D·n, μ unchanged, and Δ(world y) = −Δz.
    auto rotated = sphere_image();
    rotated->SetDirectionMatrix(1, 0, 0, 0, 0, -1, 0, 1, 0);
    rotated->SetOrigin(5.0 - 13 * kH, -2.0 + 13 * kH, 1.0 - 13 * kH);
    filter->SetLaplacianCoordinate(1);
    auto turned = run(filter, rotated);
    CHECK(turned->GetNumberOfPoints() == n);
    double frame_error = 0.0, lap_error = 0.0;
    const std::vector<double> nrm_turned = values(turned, "Normals");
    const std::vector<double> mu_turned = values(turned, "Mu");
    const std::vector<double> ly_turned = values(turned, "Laplacian");
    for (vtkIdType i = 0; i < n && turned->GetNumberOfPoints() == n; ++i) {
        double p[3], q[3];
        plain->GetPoint(i, p);
        turned->GetPoint(i, q);
        const double expected[3] = {p[0] + 5.0, -p[2] - 2.0, p[1] + 1.0};
        const double *a = &nrm[3 * i], *b = &nrm_turned[3 * i];
        const double expected_normal[3] = {a[0], -a[2], a[1]};
        for (int k = 0; k < 3; ++k) {
            frame_error = std::max(frame_error, std::abs(q[k] - expected[k]));
            frame_error = std::max(frame_error, std::abs(b[k] - expected_normal[k]));
        }
        frame_error = std::max(frame_error, std::abs(mu_turned[i] - mu[i]));
        lap_error = std::max(lap_error, std::abs(ly_turned[i] + lz[i]));
    }
    std::printf("rotated frame: max point/normal/μ error %.3g, max |Δy + Δz| %.3g\n", frame_error,
                lap_error);
    CHECK(frame_error < 1e-12);
    CHECK(lap_error < 1e-9 * max_abs(lz));

    // --- A reflecting frame keeps the triangles counter-clockwise from outside: the enclosed
    // volume stays positive, equal to the C ABI's on the same grid. (The plain image's origin
    // is a whole number of voxels, so its lattice starts at −13 while the reflected one starts
    // at 0: dual-mesh diagonals of equal length may then be chosen differently, whence the
    // looser comparison with the plain mesh.)
    auto mirrored = sphere_image();
    mirrored->SetDirectionMatrix(1, 0, 0, 0, 1, 0, 0, 0, -1);
    auto reflected = run(filter, mirrored);
    const digilap::Mesh mirrored_abi(digilap::Surface(digilap::Volume::from_image(
        digilap::Image::from_buffer(DIGILAP_DTYPE_U8, sphere_mask.data(), sphere_mask.size(),
                                    {std::size_t{kSize}, std::size_t{kSize}, std::size_t{kSize}},
                                    {kH, kH, kH}, {-13 * kH, -13 * kH, -13 * kH},
                                    {1, 0, 0, 0, 1, 0, 0, 0, -1}))));
    double abi_volume = 0.0;
    {
        const std::vector<double> xyz = mirrored_abi.vertices();
        const std::vector<std::uint32_t> tri = mirrored_abi.triangles();
        for (std::size_t c = 0; c + 2 < tri.size(); c += 3) {
            const double *a = &xyz[3 * tri[c]], *b = &xyz[3 * tri[c + 1]], *d = &xyz[3 * tri[c + 2]];
            abi_volume += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
                           a[2] * (b[0] * d[1] - b[1] * d[0])) / 6.0;
        }
    }
    std::printf("enclosed volume: %.6f (plain), %.6f (reflected frame), %.6f (C ABI, reflected), "
                "4π/3 = %.4f\n",
                enclosed_volume(plain), enclosed_volume(reflected), abi_volume, 4.0 / 3.0 * kPi);
    CHECK(std::abs(enclosed_volume(reflected) - abi_volume) < 1e-12 * abi_volume);
    CHECK(std::abs(enclosed_volume(reflected) - enclosed_volume(plain)) <
          1e-3 * enclosed_volume(plain));

    // --- The Laplacian of an image array: voxel z sampled at the surfels (linear, so the
    // mean of the two voxels is the centroid's z) equals the coordinate Laplacian.
    auto with_field = sphere_image();
    vtkNew<vtkDoubleArray> field;
    field->SetName("height");
    field->SetNumberOfTuples(with_field->GetNumberOfPoints());
    for (vtkIdType i = 0; i < with_field->GetNumberOfPoints(); ++i)
        field->SetValue(i, with_field->GetPoint(i)[2]);
    with_field->GetPointData()->AddArray(field);
    filter->SetLaplacianInput(vtkDigilapSurfaceFilter::IMAGE_ARRAY);
    filter->SetLaplacianArrayName("height");
    const std::vector<double> l_field = values(run(filter, with_field), "Laplacian");
    double field_error = l_field.size() == lz.size() ? 0.0 : 1.0;
    for (std::size_t i = 0; i < l_field.size() && i < lz.size(); ++i)
        field_error = std::max(field_error, std::abs(l_field[i] - lz[i]));
    std::printf("Laplacian of the image array 'height' vs of z: max difference %.3g\n",
                field_error);
    CHECK(field_error < 1e-9 * max_abs(lz));

    // The paper's extension ũ = u∘ξ: the voxel field z/|x| (z of the closest point on the
    // sphere) against Δ = −2z/|x|.
    vtkNew<vtkDoubleArray> projected;
    projected->SetName("projected_z");
    projected->SetNumberOfTuples(with_field->GetNumberOfPoints());
    for (vtkIdType i = 0; i < with_field->GetNumberOfPoints(); ++i) {
        const double *p = with_field->GetPoint(i);
        const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        projected->SetValue(i, r > 0 ? p[2] / r : 0.0);
    }
    with_field->GetPointData()->AddArray(projected);
    filter->SetLaplacianArrayName("projected_z");
    auto on_sphere = run(filter, with_field);
    const std::vector<double> l_projected = values(on_sphere, "Laplacian");
    double perr2 = 0.0, pref2 = 0.0;
    for (vtkIdType i = 0; i < n && l_projected.size() == static_cast<std::size_t>(n); ++i) {
        double p[3];
        on_sphere->GetPoint(i, p);
        const double exact = -2.0 * p[2] / std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        perr2 += (l_projected[i] - exact) * (l_projected[i] - exact);
        pref2 += exact * exact;
    }
    std::printf("Laplacian of the image array z/|x| against −2z/|x|: relative l2 %.4f\n",
                std::sqrt(perr2 / pref2));
    CHECK(pref2 > 0 && std::sqrt(perr2 / pref2) < 0.08);

    // --- Label selection: label 1 is the box minus the ball (outer box faces and the ball's
    // inner face), as the C ABI counts it; other operators run too.
    auto labels = sphere_image(2.0, 1.0);
    vtkNew<vtkDigilapSurfaceFilter> by_label;
    by_label->SetInsideLabel(1.0);
    by_label->SetNormalEstimator(vtkDigilapSurfaceFilter::TRIVIAL);
    by_label->SetOperator(vtkDigilapSurfaceFilter::COTAN);
    by_label->SetLaplacianInput(vtkDigilapSurfaceFilter::COORDINATE);
    auto shell = run(by_label, labels);
    const digilap::Surface complement(
        digilap::Volume::from_mask(mask_of(labels, 1.0, 1.0), kSize, kSize, kSize, kH));
    std::printf("label 1 (box minus ball): %lld points, C ABI %zu surfels\n",
                static_cast<long long>(shell->GetNumberOfPoints()), complement.size());
    CHECK(static_cast<std::size_t>(shell->GetNumberOfPoints()) == complement.size());
    CHECK(static_cast<std::size_t>(shell->GetNumberOfPoints()) ==
          6 * (kSize * kSize) + surface.size());
    CHECK(values(shell, "Laplacian").size() == complement.size());
    CHECK(!shell->GetFieldData()->GetArray("KernelTime"));
    // The label mode selects a label whatever the thresholds (1: the shell, 2: the ball); label
    // 3 has no voxel and a non-integral label is refused, each an error and an empty output.
    {
        vtkNew<vtkDigilapSurfaceFilter> f;
        f->SetNormalEstimator(vtkDigilapSurfaceFilter::TRIVIAL);
        f->SetLowerThreshold(5.0);  // ignored in label mode
        f->SetSelectLabel(true);
        f->SetLabel(1.0);
        CHECK(static_cast<std::size_t>(run(f, labels)->GetNumberOfPoints()) == complement.size());
        f->SetLabel(2.0);
        CHECK(static_cast<std::size_t>(run(f, labels)->GetNumberOfPoints()) == surface.size());
        vtkNew<ErrorCounter> errors;
        f->AddObserver(vtkCommand::ErrorEvent, errors);
        f->SetLabel(3.0);
        CHECK(run(f, labels)->GetNumberOfPoints() == 0 && errors->count == 1);
        f->SetLabel(1.5);
        CHECK(run(f, labels)->GetNumberOfPoints() == 0 && errors->count == 2);
    }

    // --- Anisotropic spacing (0.5, 0.5, 1.0) and a rotated direction: the filter gives the
    // same points and Laplacian as the C ABI on the same voxels on the same grid.
    {
        auto slanted = sphere_image();
        const double c = std::cos(0.6), s = std::sin(0.6);
        const std::array<double, 9> turn = {c, 0, s, 0, 1, 0, -s, 0, c};
        slanted->SetSpacing(0.5, 0.5, 1.0);
        slanted->SetOrigin(2.0, -1.0, 0.5);
        slanted->SetDirectionMatrix(turn.data());
        vtkNew<vtkDigilapSurfaceFilter> f;
        f->SetLaplacianInput(vtkDigilapSurfaceFilter::COORDINATE);
        f->SetLaplacianCoordinate(2);
        auto out = run(f, slanted);
        const std::size_t size = kSize;
        const auto v = digilap::Volume::from_mask(mask_of(slanted, 0.5, 1e300),
                                                  {size, size, size}, {0.5, 0.5, 1.0},
                                                  {2.0, -1.0, 0.5}, turn);
        const digilap::Surface sv(v);
        const digilap::Mesh mv(sv);
        const auto nv = digilap::Normals::estimate(sv, DIGILAP_NORMALS_II);
        const digilap::Measures muv(sv, nv);
        const digilap::Operator hv(sv, digilap::OperatorParams(DIGILAP_OP_HEAT), &mv, &muv);
        const std::vector<double> xyz = mv.vertices();
        CHECK(static_cast<std::size_t>(out->GetNumberOfPoints()) == sv.size());
        double point_error = 0.0;
        std::vector<double> zv(sv.size());
        for (std::size_t i = 0; i < sv.size() && i < static_cast<std::size_t>(out->GetNumberOfPoints()); ++i) {
            double p[3];
            out->GetPoint(static_cast<vtkIdType>(i), p);
            for (int a = 0; a < 3; ++a)
                point_error = std::max(point_error, std::abs(p[a] - xyz[3 * i + a]));
            zv[i] = xyz[3 * i + 2];
        }
        const std::vector<double> lz_filter = values(out, "Laplacian");
        const std::vector<double> lz_c = hv.apply(zv);
        double lap_error = 0.0;
        for (std::size_t i = 0; i < lz_filter.size() && i < lz_c.size(); ++i)
            lap_error = std::max(lap_error, std::abs(lz_filter[i] - lz_c[i]));
        std::printf("anisotropic, rotated: %zu points, max |Δpoint| = %.3g, max |ΔL z| = %.3g "
                    "(max |L z| = %.3g), volume %.4f\n",
                    sv.size(), point_error, lap_error, max_abs(lz_c), enclosed_volume(out));
        CHECK(point_error <= 1e-12);
        CHECK(lz_filter.size() == lz_c.size() && lap_error <= 1e-12 * max_abs(lz_c));
        // The ellipsoid of semi-axes (5, 5, 10): volume 4/3·π·250, outward triangles.
        const double ratio = enclosed_volume(out) / (4.0 / 3.0 * kPi * 250.0);
        CHECK(ratio > 0.9 && ratio < 1.02);
    }

    // --- Bad input: an error event with a message, an empty output, no crash.
    auto expect_error = [](vtkDigilapSurfaceFilter *f, vtkImageData *input, const char *what) {
        vtkNew<ErrorCounter> errors;
        const unsigned long tag = f->AddObserver(vtkCommand::ErrorEvent, errors);
        f->SetInputData(input);
        f->Modified();
        f->Update();
        f->RemoveObserver(tag);
        const bool ok = errors->count == 1 && f->GetOutput()->GetNumberOfPoints() == 0;
        std::printf("%s: %s\n", what, errors->last.c_str());
        if (!ok) {
            std::printf("FAILED: %s (%d errors, %lld points)\n", what, errors->count,
                        static_cast<long long>(f->GetOutput()->GetNumberOfPoints()));
            ++failures;
        }
    };
    vtkNew<vtkDigilapSurfaceFilter> bad;
    auto skewed = sphere_image();
    skewed->SetDirectionMatrix(1, 0.5, 0, 0, 1, 0, 0, 0, 1);
    expect_error(bad, skewed, "non-orthonormal direction");
    bad->SetLowerThreshold(5.0);
    expect_error(bad, image, "nothing inside");
    bad->SetLowerThreshold(std::nan(""));
    expect_error(bad, image, "NaN threshold");
    bad->SetLowerThreshold(0.5);
    bad->SetComputeGeodesicDistance(true);
    bad->SetSourcePointId(n);
    expect_error(bad, image, "source out of range");
    bad->SetComputeGeodesicDistance(false);
    bad->SetOperator(3);  // MESH_PROJECTED
    bad->SetLaplacianInput(vtkDigilapSurfaceFilter::COORDINATE);
    expect_error(bad, image, "operator needing a shape");
    bad->SetOperator(vtkDigilapSurfaceFilter::HEAT);
    bad->SetKernelTolerance(2.0);
    expect_error(bad, image, "kernel tolerance out of range");
    bad->SetKernelTolerance(1e-9);
    bad->SetLaplacianInput(vtkDigilapSurfaceFilter::IMAGE_ARRAY);
    bad->SetLaplacianArrayName("missing");
    expect_error(bad, image, "missing array");
    bad->SetLaplacianInput(vtkDigilapSurfaceFilter::NONE);
    bad->Update();  // and it recovers
    CHECK(static_cast<std::size_t>(bad->GetOutput()->GetNumberOfPoints()) == surface.size());

    // --- Progress, abort and threads.
    {
        vtkNew<vtkDigilapSurfaceFilter> f;
        f->SetLaplacianInput(vtkDigilapSurfaceFilter::COORDINATE);
        f->SetComputeGeodesicDistance(true);
        f->SetSourcePointId(0);
        vtkNew<ProgressRecorder> progress;
        vtkNew<ErrorCounter> errors;
        f->AddObserver(vtkCommand::ProgressEvent, progress);
        f->AddObserver(vtkCommand::ErrorEvent, errors);
        f->SetNumberOfThreads(1);
        const auto one = run(f, image);
        const auto &v = progress->values;
        CHECK(v.size() >= 7 && v.back() == 1.0);
        CHECK(std::is_sorted(v.begin(), v.end()));
        const std::size_t events = v.size();
        std::printf("progress: %zu events, last %g\n", events, v.back());
        // Aborted at several points of the run: an empty output, no error, and a re-run works.
        for (int at : {2, 4, 6}) {
            progress->values.clear();
            progress->abort_at = at;
            f->Modified();
            const auto aborted = run(f, image);
            CHECK(aborted->GetNumberOfPoints() == 0);
            CHECK(errors->count == 0);
            CHECK(progress->values.size() < events);
            progress->abort_at = 0;
            f->Modified();  // VTK < 9.3 does not mark an aborted output for re-execution
            const auto again = run(f, image);
            CHECK(again->GetNumberOfPoints() == n);
        }
        f->SetNumberOfThreads(2);
        const auto two = run(f, image);
        CHECK(values(two, "Laplacian") == values(one, "Laplacian"));
        CHECK(values(two, "GeodesicDistance") == values(one, "GeodesicDistance"));
    }

    // --- digilap::Context from C++: threads, progress, cancellation, a throwing callback.
    {
        std::vector<double> seen;
        digilap::Context context(2, [&](double fraction, const std::string &) {
            seen.push_back(fraction);
            return true;
        });
        CHECK(context.threads() == 2);
        {
            const digilap::Context::Use use(context);
            const digilap::Operator in_context(surface, digilap::OperatorParams(DIGILAP_OP_HEAT),
                                               &mesh, &measures);
            CHECK(in_context.apply(z) == lz_abi);
        }
        CHECK(seen.size() >= 2 && seen.front() == 0.0 && seen.back() == 1.0);
        digilap::Context cancelling(1, [](double, const std::string &) { return false; });
        const digilap::Context::Use use(cancelling);
        try {
            digilap::Eigenpairs pairs(heat, 4);
            CHECK(false);
        } catch (const digilap::Error &e) {
            CHECK(e.status() == DIGILAP_CANCELLED);
            CHECK(cancelling.last_error().find("cancelled") != std::string::npos);
        }
        struct Stop {};
        digilap::Context throwing(1, [](double, const std::string &) -> bool { throw Stop(); });
        const digilap::Context::Use inner(throwing);
        bool rethrown = false;
        try {
            digilap::Eigenpairs pairs(heat, 4);
        } catch (const Stop &) {
            rethrown = true;
        }
        CHECK(rethrown);
    }

    if (failures) {
        std::printf("%d checks failed\n", failures);
        return 1;
    }
    std::printf("vtkDigilapSurfaceFilter: all checks passed\n");
    return 0;
}
