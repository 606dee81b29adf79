"""ParaView loads digilap's plugin and its filter gives the C ABI's numbers (run by pvpython).

The plugin is loaded from its install prefix (DIGILAP_PARAVIEW_PLUGIN), the "Digilap Surface"
filter runs through ParaView's server manager on an anisotropic sphere image with an offset
origin, and every output array is compared with digilap's C ABI (the Python binding,
DIGILAP_LIBRARY) on the same voxels: points, Normals, Mu, Laplacian of z, HeatDiffusion and
GeodesicDistance to 1e-9 relative, and a label volume selected by the label property. Then
progress (ProgressEvent values, monotone to 1) and abort (an empty output without error, and a
clean re-run) through the filter's host-context callback.
Exit status 0 on success; the first failed check raises.
"""
import os
import sys

import numpy as np
from paraview import servermanager
from paraview.simple import LoadPlugin, TrivialProducer
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import vtkImageData

import digilap as dl

PLUGIN = os.environ["DIGILAP_PARAVIEW_PLUGIN"]
assert os.path.isfile(PLUGIN), f"the plugin is not installed at {PLUGIN}"
LoadPlugin(PLUGIN, remote=False, ns=globals())  # raises when ParaView cannot load it
assert "DigilapSurface" in globals(), "the plugin defines no 'Digilap Surface' filter"

# An ellipsoid-ish sphere of radius 7 (physical units) on an anisotropic grid.
spacing = np.array([0.5, 0.5, 0.7])
origin = np.array([-9.0, -8.5, -10.0])
dims = (37, 35, 30)
x, y, z = (origin[a] + spacing[a] * np.arange(dims[a]) for a in range(3))
X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
mask = ((X - 0.3) ** 2 + Y ** 2 + (Z + 0.2) ** 2 <= 49.0).astype(np.float64)  # [x, y, z]

image = vtkImageData()
image.SetDimensions(*dims)
image.SetSpacing(*spacing)
image.SetOrigin(*origin)
scalars = numpy_to_vtk(np.ascontiguousarray(mask.transpose(2, 1, 0)).ravel(), deep=True)
scalars.SetName("mask")
image.GetPointData().SetScalars(scalars)

producer = TrivialProducer()
producer.GetClientSideObject().SetOutput(image)
source = 0
f = DigilapSurface(Input=producer)
f.Scalars = ["POINTS", "mask"]  # the SelectInputScalars property (label "Scalars")
f.LowerThreshold = 0.5
f.Operator = 4  # heat
f.LaplacianInput = 1
f.LaplacianCoordinate = 2
f.SourcePointId = source
f.ComputeHeatDiffusion = 1
f.ComputeGeodesicDistance = 1
f.UpdatePipeline()
out = servermanager.Fetch(f)
n = out.GetNumberOfPoints()
pd = out.GetPointData()


def array(name):
    a = pd.GetArray(name)
    assert a is not None, f"no output array {name}"
    return vtk_to_numpy(a).astype(np.float64)


# The C ABI on the same voxels.
img = dl.Image.from_array(mask, spacing=spacing, origin=origin)
volume, inside = dl.Volume.from_image(img, threshold=(0.5, None))
surface = dl.Surface(volume)
normals = dl.Normals.estimate(surface, "ii", 0.0)
measures = dl.Measures(surface, normals)
op = dl.Operator(surface, "heat", measures=measures)
points = dl.Mesh(surface).vertices()
assert n == surface.size, (n, surface.size)
assert inside == int(mask.sum())

w = op.weights()
g0 = np.zeros(n)
g0[source] = 1.0 / w[source]
heat, _ = op.diffusion_step(g0, op.time, 1e-10, 10000)
expected = {
    "Normals": normals.values(),
    "Mu": measures.values(),
    "Laplacian": op.apply(points[:, 2]),
    "HeatDiffusion": heat,
    "GeodesicDistance": op.geodesic(normals, [source]),
}
worst = {}
got_points = vtk_to_numpy(out.GetPoints().GetData()).astype(np.float64)
assert np.abs(got_points - points).max() <= 1e-12 * np.abs(points).max()
for name, ref in expected.items():
    got = array(name).reshape(ref.shape)
    err = np.abs(got - ref).max() / np.abs(ref).max()
    worst[name] = err
    assert err <= 1e-9, f"{name}: max relative difference {err:.3g}"
t = vtk_to_numpy(out.GetFieldData().GetArray("KernelTime"))[0]
assert abs(t - op.time) <= 1e-15 * op.time
# Physical sanity, loose at this resolution (radius 7 = 10–14 voxels): Δz = −2z/R², and the
# geodesic is the great-circle arc away from the source and its antipode.
lap = array("Laplacian")
truth = -2 * (points[:, 2] + 0.2) / 49.0
centre = np.array([0.3, 0.0, -0.2])
u = (points - centre) / np.linalg.norm(points - centre, axis=1, keepdims=True)
arc = 7.0 * np.arccos(np.clip(u @ u[source], -1, 1))
d = array("GeodesicDistance")
ring = (arc > 3 * np.sqrt(op.time)) & (arc < 0.8 * np.pi * 7.0)
geodesic_error = np.mean(np.abs(d[ring] / arc[ring] - 1))
laplacian_error = np.sqrt(np.mean((lap - truth) ** 2)) / np.sqrt(np.mean(truth ** 2))
print(f"geodesic mean relative error {geodesic_error:.3f}, Laplacian rms {laplacian_error:.3f}")
assert geodesic_error < 0.05 and laplacian_error < 0.2

# Progress and abort through the filter's context callback.
algorithm = f.GetClientSideObject()
values, abort_at = [], [0]


def on_progress(caller, _event):
    values.append(caller.GetProgress())
    if abort_at[0] and len(values) == abort_at[0]:
        caller.SetAbortExecute(1)


def rerun():
    """Runs the filter again through the server manager (the proxy marked modified)."""
    algorithm.Modified()
    f.SMProxy.MarkModified(f.SMProxy)
    f.UpdatePipeline()


algorithm.AddObserver(vtkCommand.ProgressEvent, on_progress)
rerun()
events = len(values)
assert events >= 5 and values[-1] == 1.0, values
assert all(b >= a for a, b in zip(values, values[1:])), values
values.clear()
abort_at[0] = 3
rerun()
assert servermanager.Fetch(f).GetNumberOfPoints() == 0
assert len(values) < events
abort_at[0] = 0
algorithm.SetAbortExecute(0)
rerun()
assert servermanager.Fetch(f).GetNumberOfPoints() == n

# A label volume: the same ball labelled 2 inside a box of label 1; the label property selects
# the ball's voxels exactly as the C ABI's label selection does.
labels = np.where(mask > 0, 2.0, 1.0)
labelled = vtkImageData()
labelled.DeepCopy(image)
values_array = numpy_to_vtk(np.ascontiguousarray(labels.transpose(2, 1, 0)).ravel(), deep=True)
values_array.SetName("labels")
labelled.GetPointData().SetScalars(values_array)
label_source = TrivialProducer()
label_source.GetClientSideObject().SetOutput(labelled)
g = DigilapSurface(Input=label_source)
g.Scalars = ["POINTS", "labels"]
g.SelectLabel = 1
g.Label = 2
g.ComputeGeodesicDistance = 1
g.SourcePointId = source
g.UpdatePipeline()
by_label = servermanager.Fetch(g)
label_volume, _ = dl.Volume.from_image(dl.Image.from_array(labels, spacing=spacing, origin=origin),
                                       labels=[2])
label_surface = dl.Surface(label_volume)
assert by_label.GetNumberOfPoints() == label_surface.size == n
label_normals = dl.Normals.estimate(label_surface, "ii", 0.0)
label_op = dl.Operator(label_surface, "heat", measures=dl.Measures(label_surface, label_normals))
ref = label_op.geodesic(label_normals, [source])
got = vtk_to_numpy(by_label.GetPointData().GetArray("GeodesicDistance")).astype(np.float64)
assert np.abs(got - ref).max() <= 1e-9 * np.abs(ref).max()

print(f"ParaView plugin: {n} surfels; max relative difference from the C ABI: "
      + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
      + f"; {events} progress events; abort at event 3 gave an empty output")
sys.exit(0)
