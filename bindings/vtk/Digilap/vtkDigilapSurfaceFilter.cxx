// vtkDigilapSurfaceFilter: VTK glue over digilap's C ABI (through digilap.hpp). The geometry
// is digilap's; this file only maps image indices to physical coordinates and back.
#include "vtkDigilapSurfaceFilter.h"

#include <digilap.hpp>

#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIdTypeArray.h>
#include <vtkImageData.h>
#include <vtkInformation.h>
#include <vtkInformationVector.h>
#include <vtkMatrix3x3.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSMPTools.h>
#include <vtkSmartPointer.h>
#include <vtkVersionMacros.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

vtkStandardNewMacro(vtkDigilapSurfaceFilter);

vtkDigilapSurfaceFilter::vtkDigilapSurfaceFilter()
    : UpperThreshold(std::numeric_limits<double>::infinity()) {
    this->SetNumberOfInputPorts(1);
    this->SetNumberOfOutputPorts(1);
    this->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS,
                                 vtkDataSetAttributes::SCALARS);
}

int vtkDigilapSurfaceFilter::FillInputPortInformation(int, vtkInformation *info) {
    info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
    return 1;
}

namespace {

/// A failure of the filter's own checks (digilap's failures are digilap::Error).
struct FilterError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Where an image's voxels are: index (i, j, k) of the extent at
/// origin + D·diag(spacing)·(i, j, k), D row-major. digilap computes with this grid itself
/// (anisotropic spacing, any orthonormal direction, reflections): positions, normals and
/// triangle orientation come back in physical coordinates.
struct Frame {
    std::array<double, 3> spacing{};
    /// Physical position of the first voxel of the extent.
    std::array<double, 3> first{};
    std::array<double, 9> direction{};
};

Frame image_frame(vtkImageData *image) {
    Frame f;
    const double *spacing = image->GetSpacing();
    const double *origin = image->GetOrigin();
    const int *extent = image->GetExtent();
    vtkMatrix3x3 *d = image->GetDirectionMatrix();
    for (int r = 0; r < 3; ++r) {
        f.spacing[r] = spacing[r];
        for (int a = 0; a < 3; ++a) f.direction[3 * r + a] = d->GetElement(r, a);
    }
    for (int r = 0; r < 3; ++r) {
        f.first[r] = origin[r];
        for (int a = 0; a < 3; ++a)
            f.first[r] += f.direction[3 * r + a] * spacing[a] * extent[2 * a];
    }
    return f;
}

/// The first component of every tuple, as doubles (exact for every VTK scalar type digilap
/// selects on).
std::vector<double> scalar_values(vtkDataArray *values) {
    const vtkIdType count = values->GetNumberOfTuples();
    std::vector<double> out(static_cast<std::size_t>(count));
    for (vtkIdType i = 0; i < count; ++i) out[static_cast<std::size_t>(i)] = values->GetComponent(i, 0);
    return out;
}

vtkSmartPointer<vtkDoubleArray> point_array(const char *name, int components,
                                            const std::vector<double> &values) {
    auto array = vtkSmartPointer<vtkDoubleArray>::New();
    array->SetName(name);
    array->SetNumberOfComponents(components);
    array->SetNumberOfTuples(static_cast<vtkIdType>(values.size() / components));
    std::copy(values.begin(), values.end(), array->GetPointer(0));
    return array;
}

// What a kind needs comes from the library, not from a copy of its rule.
bool is_heat(int kind) {
    int needs_measures = 0;
    return digilap_operator_kind_info(kind, &needs_measures, nullptr, nullptr, nullptr) ==
               DIGILAP_OK &&
           needs_measures != 0;
}

bool needs_shape(int kind) {
    int needs = 0;
    return digilap_operator_kind_info(kind, nullptr, &needs, nullptr, nullptr) == DIGILAP_OK &&
           needs != 0;
}

}  // namespace

int vtkDigilapSurfaceFilter::RequestData(vtkInformation *, vtkInformationVector **inputVector,
                                         vtkInformationVector *outputVector) {
    vtkImageData *image = vtkImageData::GetData(inputVector[0], 0);
    vtkPolyData *output = vtkPolyData::GetData(outputVector, 0);
    if (!image || !output) {
        vtkErrorMacro("vtkDigilapSurfaceFilter needs a vtkImageData input");
        return 0;
    }
    // Progress: each digilap call covers the part [lo, hi] of the filter's progress (kept
    // monotone across calls); an abort request cancels the running call, or the next one.
    double lo = 0.0, hi = 0.05, reported = 0.0;
    const auto aborted = [this] {
#if defined(VTK_VERSION_NUMBER) && VTK_VERSION_NUMBER >= VTK_VERSION_CHECK(9, 3, 0)
        return this->CheckAbort();
#else
        return this->GetAbortExecute() != 0;
#endif
    };
    const auto progress = [&](double value) {
        if (value > reported) {
            reported = value;
            this->UpdateProgress(value);
        }
    };
    const auto phase = [&](double from, double to) {
        progress(from);
        lo = from;
        hi = to;
        if (aborted()) throw digilap::Error(DIGILAP_CANCELLED, "aborted");
    };
    try {
        const std::size_t threads =
            this->NumberOfThreads > 0
                ? static_cast<std::size_t>(this->NumberOfThreads)
                : static_cast<std::size_t>(vtkSMPTools::GetEstimatedNumberOfThreads());
        digilap::Context context(threads, [&](double fraction, const std::string &) {
            progress(lo + (hi - lo) * fraction);
            return !aborted();
        });
        const digilap::Context::Use in_context(context);
        const Frame frame = image_frame(image);
        int dims[3];
        image->GetDimensions(dims);
        vtkDataArray *values = this->GetInputArrayToProcess(0, inputVector);
        if (!values || values->GetNumberOfTuples() != image->GetNumberOfPoints()) {
            throw FilterError("no point-data array to threshold (set the input's scalars or "
                              "SetInputArrayToProcess to a point array)");
        }
        if (std::isnan(this->LowerThreshold) || std::isnan(this->UpperThreshold)) {
            throw FilterError("the thresholds must not be NaN");
        }
        const std::size_t nx = static_cast<std::size_t>(dims[0]);
        const std::size_t ny = static_cast<std::size_t>(dims[1]);
        const std::size_t nz = static_cast<std::size_t>(dims[2]);
        // The library's selection (one definition of "inside"): [Lower, Upper], both closed,
        // NaN never inside; on the image's own grid (the library checks it: positive spacing,
        // orthonormal direction).
        const std::vector<double> scalars = scalar_values(values);
        const auto grey = digilap::Image::from_buffer(DIGILAP_DTYPE_F64, scalars.data(),
                                                      scalars.size(), {nx, ny, nz},
                                                      frame.spacing, frame.first,
                                                      frame.direction);
        phase(0.05, 0.2);

        if (this->SelectLabel &&
            !(std::isfinite(this->Label) && this->Label == std::round(this->Label) &&
              std::fabs(this->Label) < 9.0e15)) {
            throw FilterError("Label must be an integer (got " + std::to_string(this->Label) +
                              ")");
        }
        const auto selection =
            this->SelectLabel
                ? digilap::Selection::labels({static_cast<std::int64_t>(this->Label)})
                : digilap::Selection::threshold(this->LowerThreshold, this->UpperThreshold, true,
                                                true);
        const auto volume = digilap::Volume::from_image(grey, selection);
        const digilap::Surface surface(volume, this->Adjacency == 0 ? DIGILAP_ADJACENCY_INTERIOR
                                                                    : DIGILAP_ADJACENCY_EXTERIOR);
        const std::size_t n = surface.size();
        if (n == 0) {
            throw FilterError(this->SelectLabel
                                  ? "no voxel of the image has the label " +
                                        std::to_string(static_cast<std::int64_t>(this->Label))
                                  : "no voxel of the image is inside [" +
                                        std::to_string(this->LowerThreshold) + ", " +
                                        std::to_string(this->UpperThreshold) + "]");
        }
        const digilap::Mesh mesh(surface);
        phase(0.2, 0.5);
        if (this->NormalEstimator != TRIVIAL && this->NormalEstimator != INTEGRAL_INVARIANT) {
            throw FilterError("NormalEstimator must be TRIVIAL or INTEGRAL_INVARIANT");
        }
        const auto normals = digilap::Normals::estimate(
            surface, static_cast<digilap_estimator>(this->NormalEstimator),
            this->IntegralInvariantRadius);
        const digilap::Measures measures(surface, normals);
        phase(0.5, 0.6);

        // Geometry, physical from the library: points, normals, triangles counter-clockwise
        // from outside (also under a reflecting direction matrix).
        const std::vector<double> physical = mesh.vertices();
        auto points = vtkSmartPointer<vtkPoints>::New();
        points->SetDataTypeToDouble();
        points->SetNumberOfPoints(static_cast<vtkIdType>(n));
        for (std::size_t i = 0; i < n; ++i) {
            points->SetPoint(static_cast<vtkIdType>(i), &physical[3 * i]);
        }
        const std::vector<std::uint32_t> triangles = mesh.triangles();
        auto polys = vtkSmartPointer<vtkCellArray>::New();
        auto offsets = vtkSmartPointer<vtkIdTypeArray>::New();
        auto connectivity = vtkSmartPointer<vtkIdTypeArray>::New();
        const vtkIdType cells = static_cast<vtkIdType>(triangles.size() / 3);
        offsets->SetNumberOfValues(cells + 1);
        connectivity->SetNumberOfValues(static_cast<vtkIdType>(triangles.size()));
        for (vtkIdType c = 0; c < cells; ++c) {
            offsets->SetValue(c, 3 * c);
            const std::uint32_t *t = &triangles[static_cast<std::size_t>(3 * c)];
            connectivity->SetValue(3 * c, t[0]);
            connectivity->SetValue(3 * c + 1, t[1]);
            connectivity->SetValue(3 * c + 2, t[2]);
        }
        offsets->SetValue(cells, 3 * cells);
        polys->SetData(offsets, connectivity);

        const std::vector<double> normal_values = normals.values(n);

        auto result = vtkSmartPointer<vtkPolyData>::New();
        result->SetPoints(points);
        result->SetPolys(polys);
        vtkPointData *pd = result->GetPointData();
        pd->SetNormals(point_array("Normals", 3, normal_values));
        pd->AddArray(point_array("Mu", 1, measures.values(n)));

        // Operators, built only when an output needs them.
        const bool laplacian = this->LaplacianInput != NONE;
        const bool source = this->ComputeHeatDiffusion || this->ComputeGeodesicDistance;
        if (source && (this->SourcePointId < 0 ||
                       static_cast<std::size_t>(this->SourcePointId) >= n)) {
            throw FilterError("SourcePointId " + std::to_string(this->SourcePointId) +
                              " is not a point of the output (0 ≤ id < " + std::to_string(n) +
                              ")");
        }
        if (needs_shape(this->Operator)) {
            throw FilterError("MESH_PROJECTED needs an exact shape, which an image does not have");
        }
        auto params_for = [this](int kind) {
            digilap::OperatorParams params(static_cast<digilap_operator_kind>(kind));
            if (this->KernelTime > 0.0) {
                params.time = DIGILAP_TIME_VALUE;
                params.time_value = this->KernelTime;
            } else if (std::isnan(this->KernelTime)) {
                throw FilterError("KernelTime must not be NaN");
            }
            params.tolerance = this->KernelTolerance;
            return params;
        };
        std::optional<digilap::Operator> op;
        if (laplacian || this->ComputeHeatDiffusion) {
            op.emplace(surface, params_for(this->Operator), &mesh, &measures);
        }
        phase(0.6, 0.7);
        if (laplacian) {
            std::vector<double> u(n);
            if (this->LaplacianInput == COORDINATE) {
                for (std::size_t i = 0; i < n; ++i)
                    u[i] = physical[3 * i + static_cast<std::size_t>(this->LaplacianCoordinate)];
            } else {
                vtkDataArray *field =
                    image->GetPointData()->GetArray(this->LaplacianArrayName.c_str());
                if (!field) {
                    throw FilterError("the input has no point-data array named '" +
                                      this->LaplacianArrayName + "'");
                }
                // Surfel = (inside voxel p, outside voxel q): the mean of the two voxel values
                // (q outside the image: p's value). The library gives both as indices of the
                // image's extent.
                const auto [inner, outer] = surface.voxels();
                const std::int64_t extent[3] = {static_cast<std::int64_t>(nx),
                                                static_cast<std::int64_t>(ny),
                                                static_cast<std::int64_t>(nz)};
                auto voxel_id = [&](const std::int64_t *v) -> vtkIdType {
                    for (int a = 0; a < 3; ++a)
                        if (v[a] < 0 || v[a] >= extent[a]) return -1;
                    return static_cast<vtkIdType>(v[0] + extent[0] * (v[1] + extent[1] * v[2]));
                };
                for (std::size_t i = 0; i < n; ++i) {
                    const vtkIdType ip = voxel_id(&inner[3 * i]), iq = voxel_id(&outer[3 * i]);
                    const double vp = field->GetComponent(ip, 0);
                    u[i] = iq < 0 ? vp : 0.5 * (vp + field->GetComponent(iq, 0));
                }
            }
            pd->AddArray(point_array("Laplacian", 1, op->apply(u)));
        }
        phase(0.7, 0.8);
        if (this->ComputeHeatDiffusion) {
            double tau = this->DiffusionTime;
            if (std::isnan(tau)) throw FilterError("DiffusionTime must not be NaN");
            if (tau <= 0.0) {
                if (!is_heat(this->Operator)) {
                    throw FilterError("DiffusionTime ≤ 0 means the kernel time t, which only "
                                      "the heat operators have: set DiffusionTime > 0");
                }
                tau = op->time();
            }
            const std::vector<double> w = op->weights();
            std::vector<double> g0(n, 0.0);
            const auto s = static_cast<std::size_t>(this->SourcePointId);
            g0[s] = 1.0 / w[s];
            pd->AddArray(point_array("HeatDiffusion", 1, op->diffusion_step(g0, tau)));
        }
        phase(0.8, 1.0);
        std::optional<digilap::Operator> heat;
        if (this->ComputeGeodesicDistance) {
            const digilap::Operator *kernel = nullptr;
            if (op && this->Operator == DIGILAP_OP_HEAT) {
                kernel = &*op;
            } else {
                heat.emplace(surface, params_for(DIGILAP_OP_HEAT), &mesh, &measures);
                kernel = &*heat;
            }
            const std::vector<std::uint32_t> sources{
                static_cast<std::uint32_t>(this->SourcePointId)};
            pd->AddArray(point_array("GeodesicDistance", 1, kernel->geodesic(normals, sources)));
        }
        const digilap::Operator *timed =
            heat ? &*heat : (op && is_heat(this->Operator) ? &*op : nullptr);
        if (timed) {
            auto t = vtkSmartPointer<vtkDoubleArray>::New();
            t->SetName("KernelTime");
            t->InsertNextValue(timed->time());
            result->GetFieldData()->AddArray(t);
            auto length = vtkSmartPointer<vtkDoubleArray>::New();
            length->SetName("LengthScale");
            length->InsertNextValue(surface.length_scale());
            result->GetFieldData()->AddArray(length);
        }
        output->ShallowCopy(result);
        progress(1.0);
        return 1;
    } catch (const digilap::Error &e) {
        if (e.status() == DIGILAP_CANCELLED) {
            // Aborted by the host: an empty output, not an error (VTK's convention).
            output->Initialize();
            return 1;
        }
        vtkErrorMacro("digilap: " << e.what() << " (status " << e.status() << ")");
    } catch (const FilterError &e) {
        vtkErrorMacro(<< e.what());
    } catch (const std::bad_alloc &) {
        vtkErrorMacro("out of memory");
    }
    output->Initialize();
    return 0;
}

void vtkDigilapSurfaceFilter::PrintSelf(ostream &os, vtkIndent indent) {
    this->Superclass::PrintSelf(os, indent);
    os << indent << "Threshold: [" << this->LowerThreshold << ", " << this->UpperThreshold
       << "]\n"
       << indent << "SelectLabel: " << this->SelectLabel << " (label " << this->Label << ")\n"
       << indent << "Adjacency: " << (this->Adjacency == 0 ? "interior" : "exterior") << "\n"
       << indent << "NormalEstimator: " << this->NormalEstimator
       << " (radius " << this->IntegralInvariantRadius << ")\n"
       << indent << "Operator: " << this->Operator << " (t " << this->KernelTime << ", ε "
       << this->KernelTolerance << ")\n"
       << indent << "LaplacianInput: " << this->LaplacianInput << " (coordinate "
       << this->LaplacianCoordinate << ", array '" << this->LaplacianArrayName << "')\n"
       << indent << "SourcePointId: " << this->SourcePointId << " (diffusion "
       << this->ComputeHeatDiffusion << ", τ " << this->DiffusionTime << "; geodesic "
       << this->ComputeGeodesicDistance << ")\n"
       << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
}
