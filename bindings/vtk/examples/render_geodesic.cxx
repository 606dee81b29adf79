// digilap in a VTK pipeline: a volume sampled from an implicit function (three overlapping
// balls), vtkDigilapSurfaceFilter for the dual mesh with the heat-method geodesic distance from
// the tip of the smallest ball, iso-lines of the distance, rendered offscreen to a PNG.
//
//   digilap_vtk_render [out.png]       (default: vtk-geodesic.png)
//
// Debian's VTK renders through GLX: without a display, run it under xvfb-run.
#include "vtkDigilapSurfaceFilter.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkContourFilter.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkImplicitBoolean.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSampleFunction.h>
#include <vtkSphere.h>
#include <vtkSphereSource.h>
#include <vtkWindowToImageFilter.h>

#include <cstdio>
#include <string>

int main(int argc, char **argv) {
    const std::string out = argc > 1 ? argv[1] : "vtk-geodesic.png";

    // Three balls; vtkSphere evaluates |x − c|² − r², so their minimum is ≤ 0 inside the union.
    vtkNew<vtkImplicitBoolean> blob;
    blob->SetOperationTypeToUnion();
    const double balls[3][4] = {{0, 0, 0, 1.0}, {1.15, 0, 0, 0.65}, {0, 1.0, 0.35, 0.55}};
    for (const auto &b : balls) {
        vtkNew<vtkSphere> s;
        s->SetCenter(b[0], b[1], b[2]);
        s->SetRadius(b[3]);
        blob->AddFunction(s);
    }
    // Isotropic grid step h = 0.03 over the box (bounds and sample counts agree exactly).
    const double h = 0.03;
    const double lo[3] = {-1.2, -1.2, -1.2};
    const int dims[3] = {106, 103, 81};
    vtkNew<vtkSampleFunction> sample;
    sample->SetImplicitFunction(blob);
    sample->SetModelBounds(lo[0], lo[0] + h * (dims[0] - 1), lo[1], lo[1] + h * (dims[1] - 1),
                           lo[2], lo[2] + h * (dims[2] - 1));
    sample->SetSampleDimensions(dims[0], dims[1], dims[2]);
    sample->ComputeNormalsOff();
    sample->SetOutputScalarTypeToDouble();

    vtkNew<vtkDigilapSurfaceFilter> digilap;
    digilap->SetInputConnection(sample->GetOutputPort());
    digilap->SetLowerThreshold(-1e300);  // inside: f ≤ 0
    digilap->SetUpperThreshold(0.0);
    digilap->SetIntegralInvariantRadius(0.15);  // 5 voxels (the default 3·h^(1/3) is 31 here)
    // First pass: the surface alone, to pick the source (the tip of the small ball, largest x);
    // second pass: the geodesic distance from it.
    digilap->Update();
    vtkPolyData *surface = digilap->GetOutput();
    if (surface->GetNumberOfPoints() == 0) {
        std::fprintf(stderr, "digilap_vtk_render: the filter failed\n");
        return 1;
    }
    vtkIdType tip = 0;
    for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i)
        if (surface->GetPoint(i)[0] > surface->GetPoint(tip)[0]) tip = i;
    digilap->SetSourcePointId(tip);
    digilap->ComputeGeodesicDistanceOn();
    digilap->Update();
    surface = digilap->GetOutput();
    surface->GetPointData()->SetActiveScalars("GeodesicDistance");
    double range[2];
    surface->GetPointData()->GetScalars()->GetRange(range);
    std::printf("%lld surfels, geodesic distance from point %lld in [%.3f, %.3f]\n",
                static_cast<long long>(surface->GetNumberOfPoints()),
                static_cast<long long>(tip), range[0], range[1]);

    vtkNew<vtkLookupTable> colors;
    colors->SetHueRange(0.667, 0.0);  // blue (near) to red (far)
    colors->SetTableRange(range);
    colors->Build();
    vtkNew<vtkPolyDataMapper> surface_mapper;
    surface_mapper->SetInputData(surface);
    surface_mapper->SetLookupTable(colors);
    surface_mapper->SetScalarRange(range);
    // The iso-lines lie on the surface: push the surface back so they win the depth test.
    surface_mapper->SetResolveCoincidentTopologyToPolygonOffset();
    surface_mapper->SetRelativeCoincidentTopologyPolygonOffsetParameters(1.0, 2.0);
    vtkNew<vtkActor> surface_actor;
    surface_actor->SetMapper(surface_mapper);

    vtkNew<vtkContourFilter> isolines;
    isolines->SetInputData(surface);
    isolines->GenerateValues(16, range[0], range[1]);
    vtkNew<vtkPolyDataMapper> line_mapper;
    line_mapper->SetInputConnection(isolines->GetOutputPort());
    line_mapper->ScalarVisibilityOff();
    vtkNew<vtkActor> line_actor;
    line_actor->SetMapper(line_mapper);
    line_actor->GetProperty()->SetColor(0.05, 0.05, 0.05);
    line_actor->GetProperty()->SetLineWidth(2.0);

    vtkNew<vtkSphereSource> marker;
    marker->SetCenter(surface->GetPoint(tip));
    marker->SetRadius(0.06);
    vtkNew<vtkPolyDataMapper> marker_mapper;
    marker_mapper->SetInputConnection(marker->GetOutputPort());
    vtkNew<vtkActor> marker_actor;
    marker_actor->SetMapper(marker_mapper);
    marker_actor->GetProperty()->SetColor(1.0, 1.0, 1.0);

    vtkNew<vtkRenderer> renderer;
    renderer->AddActor(surface_actor);
    renderer->AddActor(line_actor);
    renderer->AddActor(marker_actor);
    renderer->SetBackground(1.0, 1.0, 1.0);
    renderer->ResetCamera();
    renderer->GetActiveCamera()->Elevation(30);
    renderer->GetActiveCamera()->Azimuth(50);
    renderer->GetActiveCamera()->Zoom(1.35);
    renderer->ResetCameraClippingRange();
    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    window->AddRenderer(renderer);
    window->SetSize(480, 360);
    window->Render();

    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->ReadFrontBufferOff();
    grab->Update();
    // A render that drew nothing (no GL context, a broken pipeline) is a failure, not a PNG.
    vtkDataArray *pixels = grab->GetOutput()->GetPointData()->GetScalars();
    vtkIdType drawn = 0;
    for (vtkIdType i = 0; i < pixels->GetNumberOfTuples(); ++i)
        if (pixels->GetComponent(i, 0) < 250 || pixels->GetComponent(i, 1) < 250 ||
            pixels->GetComponent(i, 2) < 250)
            ++drawn;
    const double coverage = static_cast<double>(drawn) / pixels->GetNumberOfTuples();
    std::printf("the surface covers %.0f %% of the image\n", 100.0 * coverage);
    if (coverage < 0.1 || coverage > 0.95) {
        std::fprintf(stderr, "digilap_vtk_render: implausible render (%.3f covered)\n", coverage);
        return 1;
    }
    vtkNew<vtkPNGWriter> png;
    png->SetFileName(out.c_str());
    png->SetInputConnection(grab->GetOutputPort());
    png->Write();
    std::printf("wrote %s\n", out.c_str());
    return 0;
}
