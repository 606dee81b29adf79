"""pytest for the Python binding: values, properties and errors through the C ABI."""

import os
from pathlib import Path

import numpy as np
import pytest

import digilap

DATA = Path(__file__).resolve().parents[3] / "data"  # the repository's sample volumes


@pytest.fixture(scope="module")
def sphere():
    shape = digilap.Shape("sphere")
    surface = digilap.Surface(digilap.Volume.from_shape(shape, 0.1))
    normals = digilap.Normals.estimate(surface, "exact", shape=shape)
    return shape, surface, normals, digilap.Measures(surface, normals)


def test_version_and_counts(sphere):
    _, surface, _, measures = sphere
    assert digilap.version().count(".") == 2
    assert surface.size == 1854  # the README's count at h = 0.1
    assert surface.centroids().shape == (1854, 3)
    assert surface.adjacency().max() < 1854
    area = measures.values().sum()
    assert abs(area - 4 * np.pi) < 0.02 * 4 * np.pi


def test_surface_from_shape_by_bricks(sphere):
    shape, surface, _, _ = sphere
    bricked = digilap.Surface.from_shape(shape, 0.1)
    assert bricked.size == surface.size
    assert np.array_equal(bricked.centroids(), surface.centroids())
    assert np.array_equal(bricked.adjacency(), surface.adjacency())
    # A 2048³ box (8 GiB of bytes) of 20 small balls, straight into bricks.
    balls = digilap.Surface.from_shape(digilap.Shape("spheres:n=20,r=0.01,seed=1"), 1 / 1024)
    assert 20 * 1500 < balls.size < 20 * 2500


def test_heat_operator_on_the_sphere(sphere):
    shape, surface, _, measures = sphere
    heat = digilap.Operator(surface, "heat", measures=measures, shape=shape)
    x = surface.centroids()
    z = x[:, 2] / np.linalg.norm(x, axis=1)
    lz = heat.apply(z)
    assert np.linalg.norm(lz + 2 * z) / np.linalg.norm(2 * z) < 0.15  # Δz = −2z
    assert np.abs(heat.apply(np.ones(surface.size))).max() < 1e-9  # L·1 = 0
    # A block of rows is each row's single application, to the bit.
    block = heat.apply_block(np.stack([z, 2 * z, x[:, 0]]))
    assert np.array_equal(block[0], lz) and np.array_equal(block[2], heat.apply(x[:, 0]))
    assert np.array_equal(block[1], heat.apply(2 * z))
    with pytest.raises(digilap.DigilapError):
        heat.apply_block(z)
    ell = surface.length_scale()
    assert abs(ell - 1) < 0.02  # the unit sphere
    # The default t: the paper's 0.1·h^(1/3) made dimensionless, 0.1·ℓ²·(h/ℓ)^(1/3).
    assert abs(heat.time - 0.1 * ell**2 * (0.1 / ell) ** (1 / 3)) < 1e-15
    paper = digilap.Operator(surface, "heat", t="paper", measures=measures)
    assert abs(paper.time - 0.1 * 0.1 ** (1 / 3)) < 1e-15
    with pytest.raises(digilap.DigilapError):
        digilap.Operator(surface, "combi").time
    # M·L is symmetric: the CSR with the weights.
    row_ptr, cols, vals = heat.csr(1e-12)
    w = heat.weights()
    dense = np.zeros((surface.size, surface.size))
    for i in range(surface.size):
        dense[i, cols[row_ptr[i]:row_ptr[i + 1]]] = vals[row_ptr[i]:row_ptr[i + 1]]
    ml = w[:, None] * dense
    assert np.abs(ml - ml.T).max() < 1e-12 * np.abs(ml).max()


def test_table1_operators_and_pointels(sphere):
    shape, surface, _, measures = sphere
    mv = digilap.Operator(surface, "mean-value")
    idel = digilap.Operator(surface, "intrinsic-delaunay")
    assert mv.points() is None and mv.size == surface.size
    row_ptr, cols, vals = idel.csr(0.0)
    off = np.repeat(np.arange(surface.size), np.diff(row_ptr).astype(np.int64)) != cols
    assert (vals[off] >= 0).all()  # POS on the dual mesh (cotan is not)
    with pytest.raises(digilap.DigilapError):
        digilap.eigenpairs(mv, 3)  # not self-adjoint
    poly = digilap.Operator(surface, "polygonal", measures=measures, polygonal_lambda=0.01)
    p = poly.points()
    assert p.shape == (surface.size + 2, 3) and poly.size == surface.size + 2
    z = p[:, 2] / np.linalg.norm(p, axis=1)
    assert np.linalg.norm(poly.apply(z) + 2 * z) / np.linalg.norm(2 * z) < 0.2
    assert abs(poly.weights().sum() - measures.values().sum()) < 1e-12 * poly.weights().sum()
    with pytest.raises(digilap.DigilapError):
        digilap.Operator(surface, "polygonal")  # no measures, hence no normals
    # Pointel values to the surfels (then to a caller's points): constants exact, a linear
    # function at the pointels within a voxel of its value at the centroids.
    both = digilap.Surface.pointel_values_at_surfels(surface, np.stack([np.ones(len(p)), p[:, 0]], 1))
    assert both.shape == (surface.size, 2) and np.all(both[:, 0] == 1.0)
    assert np.abs(both[:, 1] - surface.centroids()[:, 0]).max() < 0.1
    assert np.array_equal(surface.pointel_values_at_surfels(p[:, 0]), both[:, 1])
    with pytest.raises(digilap.DigilapError):
        surface.pointel_values_at_surfels(np.ones(surface.size))


def test_eigenpairs_are_m_orthonormal(sphere):
    shape, surface, _, measures = sphere
    heat = digilap.Operator(surface, "heat", t=0.05, measures=measures, shape=shape)
    # t = 0.05 against λ ≈ 2: about λt/2 = 5 % too low, and said so.
    with pytest.warns(digilap.AccuracyWarning, match=r"expected [45]\.\d % too low"):
        values, vectors, residual = digilap.eigenpairs(heat, 4)
    assert heat.time == 0.05
    assert abs(values[0]) < 1e-9 and residual < 1e-7
    assert abs(values[3] - values[1]) < 1e-8 * values[1]  # the l = 1 triple
    gram = vectors.T @ (heat.weights()[:, None] * vectors)
    assert np.abs(gram - np.eye(4)).max() < 1e-9


def test_diffusion_and_geodesic(sphere):
    shape, surface, normals, measures = sphere
    heat = digilap.Operator(surface, "heat", measures=measures, shape=shape)
    mu = measures.values()
    g0 = np.zeros(surface.size)
    g0[0] = 1 / mu[0]
    g, its = heat.diffusion_step(g0, 0.01)
    assert abs(g @ mu - 1) < 1e-9 and its > 0 and (g > 0).all()
    top = int(np.argmax(surface.centroids()[:, 2]))
    d = heat.geodesic(normals, [top])
    assert abs(d.max() - np.pi) < 0.4


def test_masks_and_files():
    mask = np.zeros((3, 4, 5), dtype=bool)
    mask[1, 2, 3] = True
    volume = digilap.Volume.from_mask(mask)
    dims, inside = volume.info()
    assert dims == (3, 4, 5) and inside == 1
    assert digilap.Surface(volume).size == 6
    assert digilap.Surface(digilap.Volume.read_vol(DATA / "bunny-64.vol")).size == 13236


def test_errors_carry_the_status():
    with pytest.raises(digilap.DigilapError) as e:
        digilap.Shape("no-such-shape")
    assert e.value.name == "PARSE_ERROR"
    shape = digilap.Shape("sphere")
    with pytest.raises(digilap.DigilapError) as e:
        digilap.Volume.from_shape(shape, float("nan"))
    assert e.value.name == "INVALID_ARGUMENT"
    surface = digilap.Surface(digilap.Volume.from_shape(shape, 0.3))
    combi = digilap.Operator(surface, "combi")
    with pytest.raises(digilap.DigilapError) as e:
        combi.apply(np.zeros(surface.size + 1))
    assert e.value.name == "WRONG_LENGTH"  # an input of the wrong length
    with pytest.raises(digilap.DigilapError):
        digilap.Operator(surface, "heat")  # needs measures
    with pytest.raises(digilap.DigilapError) as e:
        digilap.Volume.read_vol("/nonexistent.vol")
    assert e.value.name == "IO_ERROR"


def test_images_and_selections():
    # A ramp indexed [x, y, z]; DGtal's ]10, 20] keeps 10 voxels, labels {3, 5} two.
    ramp = np.arange(24, dtype=np.uint16).reshape((2, 3, 4)).transpose(2, 1, 0)
    image = digilap.Image.from_array(ramp, spacing=(0.5, 0.5, 0.5), origin=(1, 0, -0.5))
    info = image.info()
    assert info["dims"] == (4, 3, 2) and info["dtype"] == "u16"
    assert (info["origin"] == [1, 0, -0.5]).all() and (info["direction"] == np.eye(3)).all()
    assert image.range() == (0.0, 23.0, 0)
    volume, selected = digilap.Volume.from_image(image, threshold=(10, 20))
    assert selected == 10 and volume.info()[1] == 10
    assert digilap.Volume.from_image(image, labels=[3, 5])[1] == 2
    assert digilap.Volume.from_image(image, threshold=(None, 0))[1] == 1  # ]-inf, 0]
    # Anisotropic, rotated images pass their grid on; a mask can be placed the same way.
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    anisotropic = digilap.Image.from_array(ramp, spacing=(0.5, 0.5, 1.0), direction=turn)
    assert (anisotropic.info()["spacing"] == [0.5, 0.5, 1.0]).all()
    volume, selected = digilap.Volume.from_image(anisotropic)
    assert selected == 23 and (volume.grid()["direction"] == turn).all()
    block = digilap.Volume.from_mask(np.ones((2, 1, 1)), spacing=(0.5, 1, 2), origin=(1, 2, 3),
                                     direction=turn)
    assert (block.grid()["spacing"] == [0.5, 1, 2]).all()
    centroids = digilap.Surface(block).centroids()
    # The -x face of voxel 0 is at grid-frame (-0.25, 0, 0): world (1, 2, 3) + turn @ that.
    assert np.allclose(centroids[0], [1, 2 - 0.25, 3])
    # Sub-voxel crossings of the grey ramp and its gradient normals.
    grey = digilap.Image.from_array(ramp)
    upper = digilap.Surface(digilap.Volume.from_image(grey, threshold=(10.5, None))[0])
    crossing = upper.at_crossings(grey, (10.5, None))
    moved = digilap.Mesh(crossing).vertices() - digilap.Mesh(upper).vertices()
    assert np.abs(moved).max() > 0 and np.abs(moved).max() <= 0.5
    g = digilap.Normals.from_image_gradient(crossing, grey).values()
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)
    with pytest.raises(digilap.DigilapError) as e:
        digilap.Volume.from_mask(np.ones((1, 1, 1)), direction=np.eye(3) * 2)
    assert e.value.name == "INVALID_ARGUMENT" and "orthonormal" in str(e.value)
    # A NIfTI label map written by nibabel: label 2 has 257 voxels.
    labels = digilap.Image.read(DATA / "images" / "spheres-u8.nii.gz")
    assert labels.info()["dims"] == (24, 24, 24)
    surface = digilap.Surface(digilap.Volume.from_image(labels, labels=[2])[0])
    assert surface.size == 294
    # DGtal's .longvol (64-bit words, kept as u32) and .pgm3d (16-bit binary).
    longvol = digilap.Image.read(DATA / "images" / "ramp-u32-zlib.longvol")
    assert longvol.info()["dtype"] == "u32" and (longvol.info()["origin"] == [1, 0, 0]).all()
    assert digilap.Volume.from_image(longvol, threshold=(50, 100))[1] == 50
    pgm = digilap.Image.read(DATA / "images" / "ramp-u16.pgm3d")
    assert pgm.info()["dtype"] == "u16" and pgm.range() == (0.0, 59500.0, 0)


def test_context_threads_progress_and_cancellation(sphere):
    shape, surface, _, measures = sphere
    reports = []

    def record(fraction, stage):
        reports.append((fraction, stage))

    ctx = digilap.Context(threads=1, progress=record)
    assert ctx.threads == 1
    plain = digilap.Operator(surface, "heat", measures=measures, shape=shape)
    with ctx:
        heat = digilap.Operator(surface, "heat", measures=measures, shape=shape)
    fractions = [f for f, _ in reports]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    assert fractions == sorted(fractions)
    assert reports[-1][1] == "operator"
    z = surface.centroids()[:, 2]
    assert np.array_equal(heat.apply(z), plain.apply(z))

    # False from the callback cancels; the context stays usable.
    with digilap.Context(progress=lambda f, s: False):
        with pytest.raises(digilap.DigilapError) as cancelled:
            digilap.eigenpairs(heat, 4)
    assert cancelled.value.name == "CANCELLED"

    # An exception in the callback (KeyboardInterrupt included) cancels and is re-raised.
    def interrupt(fraction, stage):
        raise KeyboardInterrupt

    with digilap.Context(progress=interrupt):
        with pytest.raises(KeyboardInterrupt):
            digilap.eigenpairs(heat, 4)
    with ctx:
        values, _, _ = digilap.eigenpairs(heat, 4)
    assert values[0] == pytest.approx(0.0, abs=1e-8)

    # A memory budget refuses the dense problem before allocating.
    with digilap.Context(memory_budget=1 << 20):
        with pytest.raises(digilap.DigilapError) as refused:
            digilap.eigenpairs(heat, 4, dense=True)
    assert refused.value.name == "TOO_LARGE" and "budget" in str(refused.value)


def _octahedron():
    V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                  [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return V, F


def test_meshes_in_and_values_back(sphere):
    _, surface, _, measures = sphere
    V, F = _octahedron()
    volume = digilap.Volume.from_mesh(V, F, h=0.1)
    dims, inside = volume.info()
    assert dims == (25, 25, 25) and 1159 <= inside <= 1159 + 402
    mask = volume.mask()
    assert mask.shape == dims and mask.sum() == inside and mask[12, 12, 12] == 1
    # An inward-oriented copy and one with a hole give the same solid away from the faces.
    flipped = digilap.Volume.from_mesh(V, F[:, ::-1], h=0.1)
    assert flipped.info()[0] == dims
    holed = digilap.Surface(digilap.Volume.from_mesh(V, F[1:], resolution=20))
    assert holed.size > 0
    with pytest.raises(digilap.DigilapError) as e:
        digilap.Volume.from_mesh(V, F, h=-1)
    assert e.value.name == "INVALID_ARGUMENT"
    with pytest.raises(digilap.DigilapError):
        digilap.Volume.from_mesh(V[:, :2], F)
    # The dual mesh as a caller's mesh: the same cotan operator.
    dual = digilap.Mesh(surface)
    ours = digilap.Operator.from_mesh(dual.vertices(), dual.triangles(), kind="cotan")
    theirs = digilap.Operator(surface, kind="cotan", mesh=dual)
    assert np.array_equal(ours.weights(), theirs.weights())
    # A fin on edge (0, 2): cotan refused, the kernel operator accepted.
    Vf = np.vstack([V, [0.7, 0.7, 0.5]])
    Ff = np.vstack([F, [0, 2, 6]])
    with pytest.raises(digilap.DigilapError) as e:
        digilap.Operator.from_mesh(Vf, Ff, kind="cotan")
    assert "voxelize" in str(e.value)
    assert digilap.Operator.from_mesh(Vf, Ff, kind="mesh", t=0.05).size == 7
    # Values back: constants exactly, two fields at once, a smooth field closely.
    points = dual.vertices()[:50]
    z = surface.centroids()[:, 2]
    fields = np.stack([np.ones(surface.size), z], axis=1)
    back = digilap.transfer_to_points(surface, points, fields, measures=measures)
    assert back.shape == (50, 2)
    assert np.allclose(back[:, 0], 1.0, atol=1e-12)
    assert np.max(np.abs(back[:, 1] - points[:, 2])) < 0.05
    single = digilap.transfer_to_points(surface, points, z)
    assert single.shape == (50,)
    with pytest.raises(digilap.DigilapError):
        digilap.transfer_to_points(surface, points, z[:-1])


def test_values_from_points_to_the_surface_and_nearest_surfels():
    surface = digilap.Surface.from_shape(digilap.Shape("sphere"), 0.1)
    c = surface.centroids()
    # Nearest surfels of the centroids themselves are the surfels.
    assert np.array_equal(surface.nearest(c[::50]), np.arange(0, surface.size, 50))
    # A Fibonacci cloud on the sphere carried to the surfels: constants exactly, z closely.
    n = 1500
    z = 1 - 2 * (np.arange(n) + 0.5) / n
    a = np.pi * (3 - 5 ** 0.5) * np.arange(n)
    P = np.stack([np.sqrt(1 - z * z) * np.cos(a), np.sqrt(1 - z * z) * np.sin(a), z], axis=1)
    both = digilap.transfer_to_surface(surface, P, np.stack([np.full(n, 4.0), z], axis=1))
    assert both.shape == (surface.size, 2)
    assert np.abs(both[:, 0] - 4.0).max() < 1e-12
    assert np.abs(both[:, 1] - c[:, 2] / np.linalg.norm(c, axis=1)).max() < 0.02
    with pytest.raises(digilap.DigilapError):
        digilap.transfer_to_surface(surface, P, np.zeros(n - 1))


def test_normals_at_a_callers_vertices_drive_the_heat_method_on_its_mesh():
    surface = digilap.Surface.from_shape(digilap.Shape("sphere"), 0.1)
    mesh = digilap.Mesh(surface)
    V, F = mesh.vertices(), mesh.triangles()
    op = digilap.Operator.from_mesh(V, F, kind="heat")
    normals = digilap.Normals.from_array(None, V / np.linalg.norm(V, axis=1, keepdims=True))
    assert normals.values().shape == V.shape
    top = int(np.argmax(V[:, 2]))
    d = op.geodesic(normals, [top])
    u = V / np.linalg.norm(V, axis=1, keepdims=True)
    arc = np.arccos(np.clip(u @ u[top], -1, 1))
    far = arc > 0.5
    assert np.abs(d[far] / arc[far] - 1).mean() < 0.05
    with pytest.raises(digilap.DigilapError):
        digilap.Normals.from_array(None, np.zeros(0))


def test_heat_eigenvalue_bias_inverts_the_heat_operator_s_map():
    # On a plane the heat operator computes (1 − e^(−λt))/t for λ.
    for lam, t in [(2.0, 0.05), (30.0, 0.01), (1e-3, 1.0)]:
        computed = -np.expm1(-lam * t) / t
        assert abs(digilap.heat_eigenvalue_bias(computed, t) - (1 - computed / lam)) < 1e-12
    assert digilap.heat_eigenvalue_bias(0.0, 1.0) == 0.0
    assert digilap.heat_eigenvalue_bias(2.0, 0.5) == 1.0


def test_polygonal_spectra_do_not_warn(sphere, recwarn):
    _, surface, _, measures = sphere
    poly = digilap.Operator(surface, "polygonal", measures=measures)
    digilap.eigenpairs(poly, 4)
    assert not [w for w in recwarn if issubclass(w.category, digilap.AccuracyWarning)]
