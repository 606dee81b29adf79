"""MeshLab reads digilap's PLY export: per-vertex quality, colours and normals, loaded through
pymeshlab (MeshLab's own I/O, vcglib) and compared with the values digilap wrote.

Run: DIGILAP_BIN=target/debug/digilap python3 -m pytest tests/meshlab
(skipped without pymeshlab unless DIGILAP_REQUIRE_MESHLAB=1, as in CI)."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

if os.environ.get("DIGILAP_REQUIRE_MESHLAB") == "1":
    import pymeshlab
else:
    pymeshlab = pytest.importorskip("pymeshlab")

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("DIGILAP_BIN", str(ROOT / "target" / "debug" / "digilap"))
BUNNY = ROOT / "data" / "bunny-32.vol"


def export(out, *extra):
    subprocess.run([BIN, "export", "--vol", str(BUNNY), "--out", str(out), "--normals", "ii",
                    "--ii-radius", "3", "--scalar", "geodesic", "--scalar", "laplacian:y",
                    *extra], check=True, capture_output=True)


def ascii_columns(path):
    text = path.read_text()
    header, body = text.split("end_header\n", 1)
    names, count, in_vertex = [], 0, False
    for line in header.splitlines():
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            in_vertex, count = True, int(words[2])
        elif words[:1] == ["element"]:
            in_vertex = False
        elif words[:1] == ["property"] and in_vertex:
            names.append(words[-1])
    rows = np.array([[float(w) for w in l.split()] for l in body.splitlines()[:count]])
    return {n: rows[:, i] for i, n in enumerate(names)}


def test_meshlab_reads_quality_colours_and_normals(tmp_path):
    binary, text = tmp_path / "bunny.ply", tmp_path / "bunny-ascii.ply"
    export(binary, "--quality", "geodesic")
    export(text, "--quality", "geodesic", "--ascii")
    ref = ascii_columns(text)
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(binary))
    m = ms.current_mesh()
    assert m.vertex_number() == len(ref["x"]) > 1000
    assert m.has_vertex_scalar() and m.has_vertex_color()
    # Positions are doubles in the file; MeshLab keeps them.
    xyz = np.stack([ref["x"], ref["y"], ref["z"]], axis=1)
    assert np.abs(m.vertex_matrix() - xyz).max() < 1e-5
    # Quality = the geodesic distance (float in the file).
    assert np.abs(m.vertex_scalar_array() - ref["geodesic"]).max() <= 1e-6 * ref["geodesic"].max()
    assert ref["geodesic"].min() >= 0
    # Colours: the viridis ramp over the quality, 8 bits per channel.
    rgb = np.rint(m.vertex_color_matrix()[:, :3] * 255)
    assert np.array_equal(rgb, np.stack([ref["red"], ref["green"], ref["blue"]], axis=1))
    near = ref["geodesic"] < np.quantile(ref["geodesic"], 0.02)
    assert rgb[near, 2].mean() > rgb[near, 1].mean()  # viridis starts dark blue-violet
    # Normals: unit, as written (MeshLab does not recompute them on load).
    n = m.vertex_normal_matrix()
    assert np.abs(n - np.stack([ref["nx"], ref["ny"], ref["nz"]], axis=1)).max() < 1e-6
    assert np.abs(np.linalg.norm(n, axis=1) - 1).max() < 1e-6
    # The triangles are the dual mesh's.
    assert m.face_number() > m.vertex_number()


def test_quality_can_be_any_scalar(tmp_path):
    out = tmp_path / "lap.ply"
    export(out, "--quality", "laplacian", "--colormap", "blue-white-red")
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(out))
    q = ms.current_mesh().vertex_scalar_array()
    assert q.min() < 0 < q.max()  # a Laplacian of a coordinate changes sign
