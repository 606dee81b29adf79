"""ShapeDNA descriptors of label maps and kernel signatures through the C ABI: values against
the sphere's, failures kept per structure, BrainPrint's files, numpy in and out."""

import csv
from pathlib import Path

import numpy as np
import pytest

import digilap

DATA = Path(__file__).resolve().parents[3] / "data"


def two_balls(n=40):
    """Label 17: a ball of radius 8 at (12.3, 20.1, 19.8); label 53: radius 6 at (29.2, 19.7, 20.4)."""
    idx = np.indices((n, n, n)).astype(float)
    d1 = (idx[0] - 12.3) ** 2 + (idx[1] - 20.1) ** 2 + (idx[2] - 19.8) ** 2
    d2 = (idx[0] - 29.2) ** 2 + (idx[1] - 19.7) ** 2 + (idx[2] - 20.4) ** 2
    labels = np.zeros((n, n, n), dtype=np.int32)
    labels[d1 <= 64] = 17
    labels[d2 <= 36] = 53
    return labels


@pytest.fixture(scope="module")
def dna():
    image = digilap.Image.from_array(two_balls(), spacing=(0.9, 0.9, 0.9))
    structures = {"Left-Hippocampus": 17, "Right-Hippocampus": [53], "Missing": (99, 98)}
    return digilap.shape_dna(image, structures, k=9, eigenvectors=True)


def test_spectra_area_and_volume_in_physical_units(dna):
    left = dna["Left-Hippocampus"]
    r = 8 * 0.9
    assert left.error is None and left.components == 1
    assert left.eigenvalues.shape == (9,) and left.eigenvalues.dtype == np.float64
    assert abs(left.eigenvalues[0]) < 1e-8
    exact = np.array([2.0] * 3 + [6.0] * 5) / r**2
    assert np.max(np.abs(left.eigenvalues[1:] - exact) / exact) < 0.03
    assert abs(left.area - 4 * np.pi * r * r) < 0.03 * 4 * np.pi * r * r
    assert left.volume == pytest.approx(left.voxels * 0.9**3)


def test_failures_are_rows_with_their_cause(dna):
    assert dna.failed == ["Missing"]
    missing = dna["Missing"]
    assert missing.error == "Missing: labels 99, 98 absent"
    assert np.isnan(missing.eigenvalues).all() and np.isnan(missing.area)
    assert missing.eigenpairs is None
    with pytest.raises(KeyError):
        dna["Nope"]


def test_brainprint_files_match_the_table(dna, tmp_path):
    paths = dna.write_brainprint(tmp_path, "sub-01", normalize="volume", reweight=True)
    assert [p.name for p in paths[:2]] == ["sub-01.brainprint.csv",
                                          "sub-01.brainprint.asymmetry.csv"]
    assert all(p.exists() for p in paths) and len(paths) == 4
    rows = list(csv.reader(open(paths[0])))
    assert rows[0] == ["", "Left-Hippocampus", "Missing", "Right-Hippocampus"]
    assert [r[0] for r in rows[1:]] == ["area", "volume"] + [f"ev{i}" for i in range(9)]
    table = dna.table(normalize="volume", reweight=True)
    assert list(table) == ["Left-Hippocampus", "Missing", "Right-Hippocampus"]
    for column, name in enumerate(table, start=1):
        written = np.array([float(r[column]) for r in rows[1:]])
        np.testing.assert_allclose(written, table[name], rtol=1e-15, atol=0)
    asym = list(csv.reader(open(paths[1])))
    assert asym[0] == ["Left-Hippocampus_Right-Hippocampus"]
    d = np.linalg.norm(table["Left-Hippocampus"][2:] - table["Right-Hippocampus"][2:])
    assert float(asym[1][0]) == pytest.approx(d, rel=1e-14)
    with pytest.raises(ValueError):
        dna.table(normalize="area")
    with pytest.raises(digilap.DigilapError):
        dna.write_brainprint(tmp_path, "a/b")


def test_inputs_paths_presets_and_refusals():
    aseg = digilap.aseg_structures()
    assert len(aseg) == 25 and aseg["CorpusCallosum"] == (251, 252, 253, 254, 255)
    # A FreeSurfer .mgz by path, BrainPrint's preset: nothing of it is there, every row fails.
    path = DATA / "images" / "spheres-i32.mgz"
    result = digilap.shape_dna(path, k=5)
    assert len(result.failed) == 25
    both = digilap.shape_dna(str(path), [("a", 1), ("b", 2)], k=5, components="all")
    assert both.failed == [] and both["a"].surfels > 0
    with pytest.raises(ValueError):
        digilap.shape_dna(path, {"a": 1}, operator="nope")
    with pytest.raises(ValueError):
        digilap.shape_dna(path, {"a": 1}, components="some")
    with pytest.raises(digilap.DigilapError, match="k must be"):
        digilap.shape_dna(path, {"a": 1}, k=0)
    with pytest.raises(digilap.DigilapError, match="listed twice"):
        digilap.shape_dna(path, [("a", 1), ("a", 2)], k=5)


def test_kernel_signatures_have_their_invariants():
    shape = digilap.Shape("sphere")
    surface = digilap.Surface(digilap.Volume.from_shape(shape, 0.1))
    normals = digilap.Normals.estimate(surface, "exact", shape=shape)
    op = digilap.Operator(surface, "cotan", measures=digilap.Measures(surface, normals))
    pairs = digilap.Eigenpairs.compute(op, 16)
    values, vectors = pairs.values, pairs.vectors
    assert vectors.shape == (surface.size, 16)
    w = op.weights()
    np.testing.assert_allclose(vectors.T @ (w[:, None] * vectors), np.eye(16), atol=1e-9)
    times, hks = pairs.heat_kernel_signature(5)
    assert hks.shape == (surface.size, 5)
    c = 4 * np.log(10)
    assert times[0] == pytest.approx(c / values[-1]) and times[-1] == pytest.approx(c / values[1])
    np.testing.assert_allclose(w @ hks, np.exp(-np.outer(values, times)).sum(axis=0), rtol=1e-9)
    _, scaled = pairs.heat_kernel_signature(times, scaled=True)
    np.testing.assert_allclose(w @ scaled, 1.0, rtol=1e-9)
    energies, sigma, wks = pairs.wave_kernel_signature(7)
    assert wks.shape == (surface.size, 7) and sigma > 0
    np.testing.assert_allclose(w @ wks, 1.0, rtol=1e-9)
    with pytest.raises(ValueError):
        pairs.wave_kernel_signature([1.0, 2.0])
    with pytest.raises(digilap.DigilapError):
        pairs.heat_kernel_signature([-1.0])


def icosphere(r, levels=4):
    """An octahedron subdivided ``levels`` times, projected on the sphere of radius ``r``:
    ``(V, F)`` with outward triangles."""
    v = [np.array(p, float) for p in
         [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]]
    f = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    for _ in range(levels):
        mid, out = {}, []

        def middle(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                m = v[a] + v[b]
                v.append(m / np.linalg.norm(m))
                mid[key] = len(v) - 1
            return mid[key]

        for a, b, c in f:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        f = out
    return r * np.array(v), np.array(f, dtype=np.int64)


def write_freesurfer_surface(path, V, F):
    """FreeSurfer's binary triangle surface (big-endian: magic FF FF FE, a comment line,
    vertex and face counts, float32 coordinates, int32 indices), as nibabel writes it."""
    with open(path, "wb") as out:
        out.write(b"\xff\xff\xfe" + b"created by test_descriptors\n\n")
        out.write(np.array([len(V), len(F)], dtype=">i4").tobytes())
        out.write(np.asarray(V, dtype=">f4").tobytes())
        out.write(np.asarray(F, dtype=">i4").tobytes())


def test_meshes_and_cortical_surfaces_by_linear_fem(tmp_path):
    r = 5.0
    V, F = icosphere(r)
    sphere = {"sphere": (V, F)}
    consistent = digilap.shape_dna(meshes=sphere, k=9)["sphere"]
    lumped = digilap.shape_dna(meshes=sphere, k=9, mass="lumped")["sphere"]
    assert consistent.error is None and consistent.eigenvalues.shape == (9,)
    assert abs(consistent.area - 4 * np.pi * r**2) < 0.02 * 4 * np.pi * r**2
    assert abs(consistent.volume - 4 / 3 * np.pi * r**3) < 0.04 * 4 / 3 * np.pi * r**3
    exact = np.array([2.0] * 3 + [6.0] * 5) / r**2
    for row in (consistent, lumped):
        assert abs(row.eigenvalues[0]) < 1e-8
        assert np.max(np.abs(row.eigenvalues[1:] - exact) / exact) < 0.015
    # The consistent mass is a Rayleigh–Ritz bound from above; lumping lowers the spectrum.
    assert np.all(consistent.eigenvalues[1:] > lumped.eigenvalues[1:])

    write_freesurfer_surface(tmp_path / "lh.white", V, F)
    subject = digilap.shape_dna(surfaces=tmp_path, k=9)
    assert [s.name for s in subject.structures] == [
        "lh-white-2d", "rh-white-2d", "lh-pial-2d", "rh-pial-2d"]
    # float32 coordinates in the file: the spectrum to float32's precision.
    lh = subject["lh-white-2d"]
    assert lh.error is None
    assert np.max(np.abs(lh.eigenvalues[1:] - consistent.eigenvalues[1:])
                  / consistent.eigenvalues[1:]) < 1e-6
    assert "rh.white" in subject["rh-white-2d"].error
    assert np.all(np.isnan(subject["rh-white-2d"].eigenvalues))
    assert subject.failed == ["rh-white-2d", "lh-pial-2d", "rh-pial-2d"]

    # One table: the label map's structures, then the surfaces, then the caller's meshes.
    image = digilap.Image.from_array(two_balls(), spacing=(0.9, 0.9, 0.9))
    both = digilap.shape_dna(image, {"Left-Hippocampus": 17}, k=9, surfaces=tmp_path,
                             meshes={"ico": (V.tolist(), F.astype(np.uint32))})
    assert [s.name for s in both.structures] == [
        "Left-Hippocampus", "lh-white-2d", "rh-white-2d", "lh-pial-2d", "rh-pial-2d", "ico"]
    paths = both.write_brainprint(tmp_path / "out", "subj")
    with open(paths[0]) as f:
        assert next(csv.reader(f))[1:] == sorted(s.name for s in both.structures)

    with pytest.raises(ValueError, match="nothing to describe"):
        digilap.shape_dna()
    with pytest.raises(ValueError, match="mass"):
        digilap.shape_dna(meshes=sphere, mass="diagonal")
    with pytest.raises(digilap.DigilapError, match="none of"):
        digilap.shape_dna(surfaces=tmp_path / "out", k=9)
    with pytest.raises(digilap.DigilapError, match="in base already"):
        digilap.shape_dna(image, {"ico": 17}, k=9, meshes={"ico": (V, F)})
    with pytest.raises(digilap.DigilapError, match="out of range|outside"):
        digilap.shape_dna(meshes={"bad": (V, F + len(V))}, k=9)
