"""pytest for images from the imaging packages: ``Image.from_nibabel`` and ``Image.from_sitk``
give what the library's own readers give for the same file (NIfTI and MGZ through nibabel, in
its RAS+ frame; MetaImage through SimpleITK, in ITK's LPS+ frame).

Skipped without nibabel (SimpleITK), unless ``DIGILAP_REQUIRE_NIBABEL=1``
(``DIGILAP_REQUIRE_SITK=1``), as in CI."""

import os

import numpy as np
import pytest

import digilap

if os.environ.get("DIGILAP_REQUIRE_NIBABEL") == "1":
    import nibabel as nib
else:
    nib = pytest.importorskip("nibabel")


def rotated_affine():
    """An oblique voxel-to-RAS map: spacing (0.8, 1.0, 1.3) mm, a rotation about z then x,
    an origin away from 0."""
    a, b = np.radians(30.0), np.radians(-20.0)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    affine = np.eye(4)
    affine[:3, :3] = rx @ rz @ np.diag([0.8, 1.0, 1.3])
    affine[:3, 3] = [-12.5, 30.0, 7.25]
    return affine


def label_ball(shape=(24, 22, 20)):
    """Labels 17 (a ball) and 4 (a slab) in int16, indexed [i, j, k]."""
    i, j, k = np.indices(shape)
    labels = np.zeros(shape, dtype=np.int16)
    labels[(i - 11) ** 2 + (j - 10) ** 2 + (k - 9) ** 2 <= 36] = 17
    labels[2:6, 3:18, 4:15] = 4
    return labels


def same_image(a, b, atol=1e-6):
    ia, ib = a.info(), b.info()
    assert ia["dims"] == ib["dims"] and ia["dtype"] == ib["dtype"]
    for key in ("spacing", "origin", "direction"):
        assert np.allclose(ia[key], ib[key], rtol=0, atol=atol), (key, ia[key], ib[key])
    # The same voxels: the same surfaces of each label, at the same world positions.
    for label in (4, 17):
        va, na = digilap.Volume.from_image(a, labels=[label])
        vb, nb = digilap.Volume.from_image(b, labels=[label])
        assert na == nb > 0
        ca = digilap.Surface(va).centroids()
        cb = digilap.Surface(vb).centroids()
        assert np.allclose(ca, cb, rtol=0, atol=10 * atol)


def test_nifti_through_nibabel_is_the_nifti_reader(tmp_path):
    path = tmp_path / "labels.nii.gz"
    img = nib.Nifti1Image(label_ball(), rotated_affine())
    img.set_sform(rotated_affine(), code=1)
    nib.save(img, str(path))
    read = digilap.Image.read(path)
    given = digilap.Image.from_nibabel(nib.load(str(path)))
    same_image(read, given)
    info = given.info()
    assert np.allclose(info["spacing"], [0.8, 1.0, 1.3])
    assert np.allclose(info["origin"], [-12.5, 30.0, 7.25])
    # RAS+: voxel (i, j, k) is at origin + D·(s ∘ (i, j, k)), the affine's own map.
    c = digilap.Surface(digilap.Volume.from_image(given, labels=[17])[0]).centroids()
    centre = rotated_affine() @ np.array([11, 10, 9, 1.0])
    assert np.linalg.norm(c.mean(axis=0) - centre[:3]) < 0.05


def test_mgz_through_nibabel_matches_the_same_voxels_as_nifti(tmp_path):
    # FreeSurfer's format (aseg.mgz): the same voxels and vox2ras as a NIfTI file.
    labels = label_ball().astype(np.int32)
    affine = rotated_affine()
    nii, mgz = tmp_path / "aseg.nii.gz", tmp_path / "aseg.mgz"
    nib.save(nib.Nifti1Image(labels, affine), str(nii))
    nib.save(nib.MGHImage(labels, affine), str(mgz))
    from_mgz = digilap.Image.from_nibabel(nib.load(str(mgz)))
    # MGH keeps its geometry in float32 (voxel sizes, c_ras): 1e-5 mm of a 30 mm origin.
    same_image(digilap.Image.read(nii), from_mgz, atol=1e-5)


def test_scaling_is_applied_only_when_asked(tmp_path):
    path = tmp_path / "scaled.nii"
    data = np.arange(24 * 22 * 20, dtype=np.int16).reshape(24, 22, 20) % 100
    img = nib.Nifti1Image(data, np.eye(4))
    img.header.set_slope_inter(0.5, 10.0)
    nib.save(img, str(path))
    loaded = nib.load(str(path))
    raw = digilap.Image.from_nibabel(loaded)
    scaled = digilap.Image.from_nibabel(loaded, apply_scaling=True)
    assert raw.info()["dtype"] == "i16" and raw.range()[:2] == (0.0, 99.0)
    assert scaled.info()["dtype"] == "f64" and scaled.range()[:2] == (10.0, 59.5)
    assert digilap.Image.read(path, apply_scaling=True).range()[:2] == (10.0, 59.5)


def test_sheared_affines_are_refused():
    affine = np.eye(4)
    affine[0, 1] = 0.3
    with pytest.raises(digilap.DigilapError):
        digilap.Image.from_nibabel(nib.Nifti1Image(label_ball(), affine))


def test_simpleitk_images_are_the_metaimage_reader_s(tmp_path):
    if os.environ.get("DIGILAP_REQUIRE_SITK") == "1":
        import SimpleITK as sitk
    else:
        sitk = pytest.importorskip("SimpleITK")
    labels = label_ball()
    img = sitk.GetImageFromArray(labels.transpose(2, 1, 0).copy())  # SimpleITK's [z, y, x]
    affine = rotated_affine()
    spacing = np.linalg.norm(affine[:3, :3], axis=0)
    img.SetSpacing(spacing.tolist())
    img.SetOrigin(affine[:3, 3].tolist())
    img.SetDirection((affine[:3, :3] / spacing).ravel().tolist())
    path = tmp_path / "labels.mha"
    sitk.WriteImage(img, str(path))
    given = digilap.Image.from_sitk(sitk.ReadImage(str(path)))
    same_image(digilap.Image.read(path), given)
    assert np.allclose(given.info()["direction"], affine[:3, :3] / spacing)
    # The same array and geometry through nibabel's RAS: the same world positions.
    same_image(digilap.Image.from_nibabel(nib.Nifti1Image(labels, affine)), given)
