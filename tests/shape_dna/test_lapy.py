"""digilap's default spectral operator against LaPy (BrainPrint's route) on label maps written by
nibabel at 1 mm and at (1, 1, 1.5) mm: a ball of radius 20 mm against the sphere's exact
eigenvalues (accuracy.py); an ellipsoid, a torus and a concave peanut against LaPy on a fine mesh
of their implicit functions (shapes.py); and LaPy's own solver on the same cortical-surface mesh.
DIGILAP_REQUIRE_LAPY=1 (CI) turns a missing lapy/scikit-image into a failure."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
import accuracy  # noqa: E402

BIN = os.environ.get("DIGILAP_BIN", "target/release/digilap")


def require(module):
    try:
        return __import__(module)
    except ImportError:
        if os.environ.get("DIGILAP_REQUIRE_LAPY") == "1":
            raise
        pytest.skip(f"{module} is not installed")


@pytest.mark.parametrize("spacing, max_error", [((1.0, 1.0, 1.0), 0.01), ((1.0, 1.0, 1.5), 0.015)])
def test_the_default_operator_beats_lapy_on_the_ball(tmp_path, spacing, max_error):
    require("lapy")
    require("skimage")
    k, radius = 50, 20.0
    exact = accuracy.exact_sphere(radius, k)
    image = str(tmp_path / "ball.nii.gz")
    labels = accuracy.ball_map(radius, image, spacing)
    accuracy.STRUCTURES = str(tmp_path / "structures.tsv")
    with open(accuracy.STRUCTURES, "w") as f:
        f.write("ball\t17\n")
    # The shape-dna default operator (no --operator): polygonal.
    default, _ = accuracy.digilap_row(BIN, image, None, k)
    mean, worst = accuracy.errors(default, exact)
    lapy = accuracy.lapy_rows(labels, k, spacing)
    lapy_mean, _ = accuracy.errors(lapy["lapy (marching cubes)"][0], exact)
    smooth_mean, _ = accuracy.errors(lapy["lapy (marching cubes, smooth_(3))"][0], exact)
    assert mean <= 0.005, f"digilap mean error {mean:.4f}"
    assert worst <= max_error, f"digilap max error {worst:.4f}"
    assert mean < lapy_mean and mean < smooth_mean, (mean, lapy_mean, smooth_mean)


@pytest.mark.parametrize("shape", ["ellipsoid", "torus", "peanut"])
def test_the_default_operator_beats_lapy_on_shapes_without_closed_form(tmp_path, shape):
    """Against LaPy's FEM on a marching-cubes mesh of the implicit function at 1/3 mm (0.07 %
    from the exact spectrum on the ball), at 1 mm and at (1, 1, 1.5) mm (shapes.py)."""
    require("lapy")
    require("skimage")
    import shapes

    rows = shapes.compare(shape, [(1.0, 1.0, 1.0), (1.0, 1.0, 1.5)], 50, 3, BIN, str(tmp_path))
    for spacing in ["1,1,1", "1,1,1.5"]:
        by = {r["method"]: r for r in rows if r["spacing"] == spacing}
        ours = by["digilap default (polygonal)"]
        smoothed = by["lapy (marching cubes, smooth_(3))"]
        assert ours["mean"] <= 0.01 and ours["max"] <= 0.025, (spacing, ours)
        assert ours["mean"] < smoothed["mean"] / 3, (spacing, ours, smoothed)


def ellipsoid_mesh(a, b, c, rings=40, segments=64):
    """A latitude-longitude ellipsoid (irregular triangles, fans at the poles), outward."""
    import numpy as np
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    body = np.stack([a * np.sin(t) * np.cos(p), b * np.sin(t) * np.sin(p), c * np.cos(t)], -1)
    v = np.vstack([[0, 0, c], body.reshape(-1, 3), [0, 0, -c]])
    ring = lambda i, j: 1 + i * segments + j % segments  # noqa: E731
    f = [[0, ring(0, j), ring(0, j + 1)] for j in range(segments)]
    for i in range(rings - 2):
        for j in range(segments):
            f += [[ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)],
                  [ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]]
    last = len(v) - 1
    f += [[last, ring(rings - 2, j + 1), ring(rings - 2, j)] for j in range(segments)]
    return v, np.array(f, dtype=np.int32)


def torus_mesh(big, small, rings=48, segments=24):
    import numpy as np
    u = np.linspace(0, 2 * np.pi, rings, endpoint=False)
    w = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    uu, ww = np.meshgrid(u, w, indexing="ij")
    v = np.stack([(big + small * np.cos(ww)) * np.cos(uu), (big + small * np.cos(ww)) * np.sin(uu),
                  small * np.sin(ww)], -1).reshape(-1, 3)
    at = lambda i, j: (i % rings) * segments + j % segments  # noqa: E731
    f = []
    for i in range(rings):
        for j in range(segments):
            f += [[at(i, j), at(i + 1, j), at(i + 1, j + 1)], [at(i, j), at(i + 1, j + 1), at(i, j + 1)]]
    return v, np.array(f, dtype=np.int32)


@pytest.mark.parametrize("mass", ["consistent", "lumped"])
def test_cortical_surfaces_equal_lapy_on_the_same_mesh(tmp_path, mass):
    """FreeSurfer surfaces written by nibabel: digilap's linear FEM equals LaPy's eigenvalues on
    the same mesh to 1e-8 (LaPy's Solver, lump=False for the consistent mass), and its area and
    volume LaPy's TriaMesh's."""
    import json
    import subprocess

    import numpy as np
    nibabel = require("nibabel")
    lapy = require("lapy")
    from nibabel.freesurfer import read_geometry, write_geometry
    surf = tmp_path / "bert" / "surf"
    surf.mkdir(parents=True)
    meshes = {"lh.white": ellipsoid_mesh(40.0, 30.0, 22.0), "rh.white": torus_mesh(30.0, 11.0)}
    for name, (v, f) in meshes.items():
        write_geometry(str(surf / name), v, f)
    k = 50
    report = json.loads(subprocess.run(
        [BIN, "shape-dna", "--surfaces", str(tmp_path / "bert"), "--k", str(k), "--mass", mass,
         "--out", str(tmp_path / "out"), "--json"],
        check=True, capture_output=True, text=True).stdout)
    assert report["subject"] == "bert"
    rows = {r["name"]: r for r in report["structures"]}
    # lh.pial and rh.pial are absent: NaN rows with their messages, the command still succeeds.
    assert sorted(report["failed"]) == ["lh-pial-2d", "rh-pial-2d"]
    assert "not found" in rows["lh-pial-2d"]["error"]
    for name, label in [("lh.white", "lh-white-2d"), ("rh.white", "rh-white-2d")]:
        v, f = read_geometry(str(surf / name))  # the file's f32 coordinates
        tria = lapy.TriaMesh(v, f)
        reference = np.sort(lapy.Solver(tria, lump=(mass == "lumped")).eigs(k=k)[0])
        mine = np.array(rows[label]["eigenvalues"])
        scale = max(abs(reference[1]), 1e-12)
        error = np.abs(mine - reference) / np.maximum(np.abs(reference), scale)
        assert error.max() <= 1e-8, (label, error.max(), mine[:4], reference[:4])
        assert abs(rows[label]["area"] - tria.area()) <= 1e-10 * tria.area()
        assert abs(rows[label]["volume"] - abs(tria.volume())) <= 1e-9 * abs(tria.volume())
    # The table in BrainPrint's layout, its columns sorted, the asymmetry of the white pair.
    table = (tmp_path / "out" / "bert.brainprint.csv").read_text().splitlines()
    assert table[0].split(",") == ["", "lh-pial-2d", "lh-white-2d", "rh-pial-2d", "rh-white-2d"]
    assert len(table) == 1 + 2 + k
    left, right = (np.array(rows[n]["eigenvalues"]) for n in ("lh-white-2d", "rh-white-2d"))
    distance = report["asymmetry"]["lh-white-2d_rh-white-2d"]
    assert abs(distance - np.linalg.norm(left - right)) <= 1e-12 * distance
    assert report["asymmetry"]["lh-pial-2d_rh-pial-2d"] is None
