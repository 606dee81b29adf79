"""pytest for a caller's implicit function from Python: vectorized (numpy arrays of points),
with an optional certified enclosure, giving the voxels and surfels the built-in shape gives."""

import numpy as np
import pytest

import digilap

H = 0.1
LO, HI = [-1, -1, -1], [1, 1, 1]


def sphere(points):
    return (points ** 2).sum(axis=1) - 1.0


def sphere_interval(lo, hi):
    """Certain bounds of |x|² − 1 over the box lo..hi."""
    near = np.clip(0.0, lo, hi)
    far = np.maximum(np.abs(lo), np.abs(hi))
    return (near ** 2).sum() - 1.0, (far ** 2).sum() - 1.0


@pytest.fixture(scope="module")
def reference():
    shape = digilap.Shape("sphere")
    return digilap.Surface.from_shape(shape, H), digilap.Volume.from_shape(shape, H)


def test_a_vectorized_function_gives_the_shapes_surfels_in_batches(reference):
    surface, _ = reference
    batches = []

    def f(points):
        assert points.dtype == np.float64 and points.shape[1] == 3
        assert not points.flags.writeable
        batches.append(len(points))
        return sphere(points)

    plain = digilap.Surface.from_function(f, LO, HI, H)
    assert np.array_equal(plain.centroids(), surface.centroids())
    assert max(batches) <= 64 and np.mean(batches) > 8
    everywhere = sum(batches)
    batches.clear()
    bounded = digilap.Surface.from_function(f, LO, HI, H, interval=sphere_interval)
    assert np.array_equal(bounded.centroids(), surface.centroids())
    # With the enclosure only boxes near the surface are evaluated.
    assert sum(batches) * 2 < everywhere


def test_a_dense_volume_from_a_function_is_the_shapes(reference):
    surface, volume = reference
    rows = []

    def f(points):
        rows.append(len(points))
        return sphere(points)

    v = digilap.Volume.from_function(f, LO, HI, H)
    assert v.info()[1] == volume.info()[1]
    assert len(set(rows)) == 1 and rows[0] == v.info()[0][0]  # one row of x per call
    assert np.array_equal(digilap.Surface(v).centroids(), surface.centroids())


def test_errors_in_the_callbacks_are_raised_as_they_were():
    def failing(points):
        raise ValueError("no values here")

    with pytest.raises(ValueError, match="no values here"):
        digilap.Surface.from_function(failing, LO, HI, H)
    with pytest.raises(ValueError, match="returned 1 values"):
        digilap.Surface.from_function(lambda p: [1.0], LO, HI, H)
    with pytest.raises(ZeroDivisionError):
        digilap.Surface.from_function(sphere, LO, HI, H, interval=lambda lo, hi: 1 / 0)
    with pytest.raises(digilap.DigilapError, match="NaN"):
        digilap.Volume.from_function(lambda p: np.full(len(p), np.nan), LO, HI, H)
    # The next call works.
    assert digilap.Surface.from_function(sphere, LO, HI, 0.2).size == 438


def test_surfel_voxels_are_inside_and_outside_the_mask(reference):
    _, volume = reference
    surface = digilap.Surface(volume)
    inner, outer = surface.voxels()
    mask = volume.mask()
    assert inner.shape == outer.shape == (surface.size, 3)
    assert mask[tuple(inner.T)].all()
    # Each outer voxel is a face neighbour of its inner one, outside the solid.
    assert (np.abs(outer - inner).sum(axis=1) == 1).all()
    padded = np.pad(mask, 1)
    assert not padded[tuple((outer + 1).T)].any()
