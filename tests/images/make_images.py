"""Writes the small image files of data/images/ with independent writers: NIfTI and FreeSurfer
MGH/MGZ with nibabel,
MetaImage and NRRD with SimpleITK, NRRD encodings SimpleITK does not write with pynrrd.

Run from the repository root: python3 tests/images/make_images.py (nibabel 5, SimpleITK 2,
pynrrd 1). The Rust tests
(src/image/ and tests/images.rs) know the formulas below and check every value, dims, spacing,
origin and direction read back.

ramp-*: voxel (i, j, k) of a 6 x 5 x 4 image holds i + 6 j + 30 k (minus 40 for signed types),
spacing (0.5, 0.75, 1.25), direction a 90 degree rotation about z, origin (-10, 20.5, 3).
spheres-u8.nii.gz: a 24^3 label map, label 1 for |p - c1|^2 <= 25 and 2 for |p - c2|^2 <= 16
(integer voxel coordinates p = origin + index, origin (-12, -12, -12), c1 = (-6, 0, 0),
c2 = (6, 1, 0)), unit spacing: Gauss digitizations of two disjoint spheres.
"""

import numpy as np
import nibabel as nib
import nrrd
import SimpleITK as sitk

OUT = "data/images/"
DIMS = (6, 5, 4)
SPACING = np.array([0.5, 0.75, 1.25])
ROTATION = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
ORIGIN = np.array([-10.0, 20.5, 3.0])


def ramp(dtype):
    i, j, k = np.meshgrid(*[np.arange(d) for d in DIMS], indexing="ij")
    v = i + 6 * j + 30 * k
    if np.dtype(dtype).kind == "i":
        v = v - 40
    return v.astype(dtype)


def affine():
    a = np.eye(4)
    a[:3, :3] = ROTATION * SPACING  # column c = direction of index axis c times its spacing
    a[:3, 3] = ORIGIN
    return a


def main():
    for name, dtype in [("u8", "u1"), ("i8", "i1"), ("u16", "<u2"), ("i16", "<i2"),
                        ("u32", "<u4"), ("i32", "<i4"), ("f32", "<f4"), ("f64", "<f8")]:
        img = nib.Nifti1Image(ramp(dtype), affine())
        img.header.set_data_dtype(dtype)
        nib.save(img, OUT + f"ramp-{name}.nii")
    i16 = ramp("<i2")
    nib.save(nib.Nifti1Image(i16, affine()), OUT + "ramp-i16.nii.gz")
    nib.save(nib.Nifti1Pair(i16, affine()), OUT + "ramp-i16-pair.img")
    big_header = nib.Nifti1Header(endianness=">")
    big_header.set_data_dtype(">i2")
    big = nib.Nifti1Image(ramp(">i2"), affine(), header=big_header)
    nib.save(big, OUT + "ramp-i16-big-endian.nii")
    nib.save(nib.Nifti2Image(ramp("<f4"), affine()), OUT + "ramp-f32-nifti2.nii")
    # The qform alone (sform code 0): the quaternion path.
    q = nib.Nifti1Image(i16, None)
    q.set_qform(affine(), code=1)
    q.set_sform(None, code=0)
    nib.save(q, OUT + "ramp-i16-qform.nii")
    # Scaled: float values stored as int16 with the slope and intercept nibabel chooses; the
    # values nibabel itself reads back (get_fdata) go to a text file, one per line, x fastest.
    values = ramp("<f8") * 0.37 + 12.5
    s = nib.Nifti1Image(values, affine())
    s.set_data_dtype(np.int16)
    nib.save(s, OUT + "ramp-i16-scaled.nii")
    back = nib.load(OUT + "ramp-i16-scaled.nii").get_fdata()
    with open(OUT + "ramp-i16-scaled.txt", "w") as f:
        for v in back.ravel(order="F"):
            f.write(repr(float(v)) + "\n")
    # Two spheres, labels 1 and 2.
    idx = np.meshgrid(*[np.arange(24)] * 3, indexing="ij")
    p = [x - 12 for x in idx]
    labels = np.zeros((24, 24, 24), dtype=np.uint8)
    labels[(p[0] + 6) ** 2 + p[1] ** 2 + p[2] ** 2 <= 25] = 1
    labels[(p[0] - 6) ** 2 + (p[1] - 1) ** 2 + p[2] ** 2 <= 16] = 2
    a = np.eye(4)
    a[:3, 3] = -12.0
    nib.save(nib.Nifti1Image(labels, a), OUT + "spheres-u8.nii.gz")
    # FreeSurfer MGH (the four voxel types; gzipped as .mgz) and the spheres as an aseg-like .mgz.
    for name, dtype in [("u8", "u1"), ("i16", ">i2"), ("i32", ">i4"), ("f32", ">f4")]:
        nib.save(nib.MGHImage(ramp(dtype), affine()), OUT + f"ramp-{name}.mgz")
    nib.save(nib.MGHImage(ramp(">i2"), affine()), OUT + "ramp-i16.mgh")
    nib.save(nib.MGHImage(labels.astype(">i4"), a), OUT + "spheres-i32.mgz")
    # SimpleITK: MetaImage (raw, zlib, detached) and NRRD (raw, gzip) of the i16 ramp and the
    # spheres, with the same numbers for spacing, origin and direction.
    def itk(array_xyz, spacing, origin, direction):
        img = sitk.GetImageFromArray(np.ascontiguousarray(array_xyz.transpose(2, 1, 0)))
        img.SetSpacing(tuple(float(v) for v in spacing))
        img.SetOrigin(tuple(float(v) for v in origin))
        img.SetDirection(tuple(float(v) for v in direction.ravel()))
        return img

    ramp_itk = itk(i16, SPACING, ORIGIN, ROTATION)
    sitk.WriteImage(ramp_itk, OUT + "ramp-i16-raw.mha", useCompression=False)
    sitk.WriteImage(ramp_itk, OUT + "ramp-i16-zlib.mha", useCompression=True)
    sitk.WriteImage(ramp_itk, OUT + "ramp-i16-detached.mhd", useCompression=False)
    for name, dtype in [("u8", "u1"), ("i8", "i1"), ("u16", "<u2"), ("i16", "<i2"),
                        ("u32", "<u4"), ("i32", "<i4"), ("f32", "<f4"), ("f64", "<f8")]:
        typed = itk(ramp(dtype), SPACING, ORIGIN, ROTATION)
        sitk.WriteImage(typed, OUT + f"ramp-{name}.mha", useCompression=True)
        sitk.WriteImage(typed, OUT + f"ramp-{name}.nrrd", useCompression=False)
    sitk.WriteImage(ramp_itk, OUT + "ramp-i16-gzip.nrrd", useCompression=True)
    spheres = itk(labels, [1.0] * 3, [-12.0] * 3, np.eye(3))
    sitk.WriteImage(spheres, OUT + "spheres-u8.mha", useCompression=True)
    sitk.WriteImage(spheres, OUT + "spheres-u8.nrrd", useCompression=True)
    # pynrrd: ASCII, big-endian raw, and a detached header.
    header = {
        "space": "left-posterior-superior",
        "space directions": (ROTATION * SPACING).T,  # one row per index axis
        "space origin": ORIGIN,
    }
    nrrd.write(OUT + "ramp-i16-ascii.nrrd", i16, dict(header, encoding="ascii"), index_order="F")
    nrrd.write(OUT + "ramp-i16-big-endian.nrrd", i16.astype(">i2"),
               dict(header, encoding="raw", endian="big"), index_order="F")
    nrrd.write(OUT + "ramp-i16-detached-nrrd.nhdr", i16, dict(header, encoding="raw"),
               detached_header=True, index_order="F")


if __name__ == "__main__":
    main()
