// vtkDigilapSurfaceFilter — digilap's digital surface, measures and Laplace–Beltrami operators
// as a VTK filter.
//
// Input: vtkImageData (a volume). A voxel is inside when component 0 of the selected point-data
// array (SetInputArrayToProcess, default: the active scalars) lies in
// [LowerThreshold, UpperThreshold] (default [0.5, +inf): any non-zero mask; SetInsideLabel(v)
// selects one label). Spacing (anisotropic too), origin, extent and any orthonormal direction
// matrix (reflections too) are computed with: distances are physical.
//
// Output: vtkPolyData, the dual (marching-cubes) mesh of the digital surface: point i is the
// centroid of surfel i in physical coordinates, triangles counter-clockwise seen from outside.
// Point data:
//   "Normals"          unit normals of the chosen estimator (active normals), physical frame;
//   "Mu"               surfel measure μ = area·|n·n_trivial| (area units; area = h² when
//                      isotropic, sy·sz for a face normal to x);
//   "Laplacian"        optional: L·u for the chosen operator (sign Δ = div ∇, L·1 = 0) of a
//                      coordinate function or of an input image array sampled at the surfels
//                      (mean of the inside and outside voxel = linear interpolation at the
//                      centroid); units of u per length²;
//   "HeatDiffusion"    optional: one implicit step (I − τL)g = δ_s/w_s from SourcePointId
//                      (unit mass: Σ w·g = 1);
//   "GeodesicDistance" optional: heat-method distance from SourcePointId (length units),
//                      always with the heat operator.
// Field data: "KernelTime" (t, length²) and "LengthScale" (ℓ) when a heat operator was built.
//
// Errors (bad spacing, no surface, an operator that needs a shape, …) are reported through
// vtkErrorMacro with digilap's message; the output is then empty and RequestData fails.
// Cost: surface and dual mesh O(#voxels); II normals O(n·r³/h³); heat operator O(n) per
// application (fast transforms); geodesic: a few CG solves.
#ifndef vtkDigilapSurfaceFilter_h
#define vtkDigilapSurfaceFilter_h

#include <vtkPolyDataAlgorithm.h>

#include <string>

class vtkDigilapSurfaceFilter : public vtkPolyDataAlgorithm {
public:
    static vtkDigilapSurfaceFilter *New();
    vtkTypeMacro(vtkDigilapSurfaceFilter, vtkPolyDataAlgorithm);
    void PrintSelf(ostream &os, vtkIndent indent) override;

    /// Normal estimators (values of digilap_estimator; exact normals need a digilap shape and
    /// are not offered on images).
    enum NormalEstimator { TRIVIAL = 0, INTEGRAL_INVARIANT = 2 };
    /// Operators (values of digilap_operator_kind).
    enum Operator { COMBI = 0, COTAN = 1, MESH = 2, HEAT = 4, HEAT_EXTRAPOLATED = 5 };
    /// What the "Laplacian" array is computed of.
    enum LaplacianInput { NONE = 0, COORDINATE = 1, IMAGE_ARRAY = 2 };

    /// Inside voxels: LowerThreshold ≤ value ≤ UpperThreshold.
    vtkSetMacro(LowerThreshold, double);
    vtkGetMacro(LowerThreshold, double);
    vtkSetMacro(UpperThreshold, double);
    vtkGetMacro(UpperThreshold, double);
    /// Inside voxels: value == label.
    void SetInsideLabel(double label) {
        this->SetLowerThreshold(label);
        this->SetUpperThreshold(label);
    }

    /// Surfel adjacency: 0 interior (default, DGtal's SurfelAdjacency(true)), 1 exterior.
    vtkSetClampMacro(Adjacency, int, 0, 1);
    vtkGetMacro(Adjacency, int);

    /// Normal estimator (default INTEGRAL_INVARIANT) and its ball radius in physical length
    /// units (≤ 0: DGtal's 3·h^0.33).
    vtkSetMacro(NormalEstimator, int);
    vtkGetMacro(NormalEstimator, int);
    vtkSetMacro(IntegralInvariantRadius, double);
    vtkGetMacro(IntegralInvariantRadius, double);

    /// Operator for "Laplacian" and "HeatDiffusion" (default HEAT).
    vtkSetMacro(Operator, int);
    vtkGetMacro(Operator, int);
    /// Kernel time t of the heat operators in length² (≤ 0: the scale-aware default
    /// 0.1·ℓ²·(h/ℓ)^(1/3), ℓ the object's length scale, reported as field data "LengthScale").
    vtkSetMacro(KernelTime, double);
    vtkGetMacro(KernelTime, double);
    /// Relative tolerance ε of the heat operators' fast kernel sums (default 1e-9).
    vtkSetMacro(KernelTolerance, double);
    vtkGetMacro(KernelTolerance, double);

    /// The "Laplacian" array: NONE (default), COORDINATE (x, y or z of the physical point,
    /// LaplacianCoordinate 0, 1, 2) or IMAGE_ARRAY (component 0 of the input point-data array
    /// LaplacianArrayName).
    vtkSetClampMacro(LaplacianInput, int, 0, 2);
    vtkGetMacro(LaplacianInput, int);
    vtkSetClampMacro(LaplacianCoordinate, int, 0, 2);
    vtkGetMacro(LaplacianCoordinate, int);
    void SetLaplacianArrayName(const std::string &name) {
        if (name != this->LaplacianArrayName) {
            this->LaplacianArrayName = name;
            this->Modified();
        }
    }
    const std::string &GetLaplacianArrayName() const { return this->LaplacianArrayName; }

    /// Source point (= surfel) id for "HeatDiffusion" and "GeodesicDistance" (-1: none).
    vtkSetMacro(SourcePointId, vtkIdType);
    vtkGetMacro(SourcePointId, vtkIdType);
    vtkSetMacro(ComputeHeatDiffusion, bool);
    vtkGetMacro(ComputeHeatDiffusion, bool);
    vtkBooleanMacro(ComputeHeatDiffusion, bool);
    /// Diffusion time τ in length² (≤ 0: the kernel time t, as for the geodesic's heat step).
    vtkSetMacro(DiffusionTime, double);
    vtkGetMacro(DiffusionTime, double);
    vtkSetMacro(ComputeGeodesicDistance, bool);
    vtkGetMacro(ComputeGeodesicDistance, bool);
    vtkBooleanMacro(ComputeGeodesicDistance, bool);

    /// Worker threads of digilap's calls (0, the default: VTK's SMP setting,
    /// vtkSMPTools::GetEstimatedNumberOfThreads()). Progress is reported through
    /// UpdateProgress (ProgressEvent); AbortExecute (CheckAbort() from VTK 9.3) cancels a run
    /// within about 0.1 s of work, leaving an empty output and no error.
    vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
    vtkGetMacro(NumberOfThreads, int);

protected:
    vtkDigilapSurfaceFilter();
    ~vtkDigilapSurfaceFilter() override = default;

    int FillInputPortInformation(int port, vtkInformation *info) override;
    int RequestData(vtkInformation *request, vtkInformationVector **inputVector,
                    vtkInformationVector *outputVector) override;

    double LowerThreshold = 0.5;
    double UpperThreshold;
    int Adjacency = 0;
    int NormalEstimator = INTEGRAL_INVARIANT;
    double IntegralInvariantRadius = 0.0;
    int Operator = HEAT;
    double KernelTime = 0.0;
    double KernelTolerance = 1e-9;
    int LaplacianInput = NONE;
    int LaplacianCoordinate = 2;
    std::string LaplacianArrayName;
    vtkIdType SourcePointId = -1;
    bool ComputeHeatDiffusion = false;
    double DiffusionTime = 0.0;
    int NumberOfThreads = 0;
    bool ComputeGeodesicDistance = false;

private:
    vtkDigilapSurfaceFilter(const vtkDigilapSurfaceFilter &) = delete;
    void operator=(const vtkDigilapSurfaceFilter &) = delete;
};

#endif
