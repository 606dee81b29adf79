"""pytest for meshes in and out: trimesh and pyvista objects as inputs, the dual mesh as a
trimesh / pyvista mesh with per-vertex values. trimesh is required when
``DIGILAP_REQUIRE_TRIMESH=1`` (CI), pyvista when ``DIGILAP_REQUIRE_PYVISTA=1``."""

import os

import numpy as np
import pytest

import digilap


def optional(module, flag):
    if os.environ.get(flag) == "1":
        return __import__(module)
    return pytest.importorskip(module)


def octahedron():
    V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                  [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return V, F


@pytest.fixture(scope="module")
def dual():
    surface = digilap.Surface(digilap.Volume.from_shape(digilap.Shape("sphere"), 0.2))
    return surface, digilap.Mesh(surface)


def test_a_trimesh_goes_in_like_its_arrays():
    trimesh = optional("trimesh", "DIGILAP_REQUIRE_TRIMESH")
    V, F = octahedron()
    mesh = trimesh.Trimesh(V, F, process=False)
    a, count_a = digilap.Volume.from_mesh(V, F, resolution=24).info()
    b, count_b = digilap.Volume.from_mesh(mesh, resolution=24).info()
    assert a == b and count_a == count_b > 0
    op = digilap.Operator.from_mesh(mesh, kind="cotan")
    ref = digilap.Operator.from_mesh(V, F, kind="cotan")
    u = V[:, 2]
    assert np.array_equal(op.apply(u), ref.apply(u))


def test_the_dual_mesh_goes_out_as_a_trimesh_with_its_values(dual):
    trimesh = optional("trimesh", "DIGILAP_REQUIRE_TRIMESH")
    surface, mesh = dual
    z = surface.centroids()[:, 2]
    out = mesh.to_trimesh({"z": z})
    assert isinstance(out, trimesh.Trimesh)
    assert np.array_equal(out.vertices, mesh.vertices())
    assert np.array_equal(out.faces, mesh.triangles())
    assert np.array_equal(out.vertex_attributes["z"], z)
    # Closed and outward (a positive volume): the dual mesh of the unit sphere at h = 0.2
    # joins the surfel centroids, a little inside the sphere (3.85 of 4π/3 = 4.19).
    assert out.is_watertight and 0.85 * 4 * np.pi / 3 < out.volume < 4 * np.pi / 3
    with pytest.raises(digilap.DigilapError):
        mesh.to_trimesh({"bad": z[:-1]})


def test_the_dual_mesh_goes_out_as_pyvista_point_data(dual):
    pyvista = optional("pyvista", "DIGILAP_REQUIRE_PYVISTA")
    surface, mesh = dual
    z = surface.centroids()[:, 2]
    out = mesh.to_pyvista({"z": z})
    assert isinstance(out, pyvista.PolyData)
    assert out.n_points == mesh.vertex_count and out.n_cells == mesh.triangle_count
    assert np.array_equal(out.point_data["z"], z)
    # And back in: the same voxelization as from the arrays.
    a = digilap.Volume.from_mesh(mesh.vertices(), mesh.triangles(), resolution=32).info()
    b = digilap.Volume.from_mesh(out, resolution=32).info()
    assert a == b


def test_other_objects_are_refused():
    with pytest.raises(digilap.DigilapError, match="trimesh.Trimesh or a pyvista.PolyData"):
        digilap.Volume.from_mesh(object())
