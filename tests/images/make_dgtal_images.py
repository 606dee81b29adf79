"""Writes the DGtal-format test files of data/images/ and has DGtal itself read and threshold them.

Run from the repository root with DGtal's Python package (pip install dgtal numpy; DGtal 2.2):
    python3 tests/images/make_dgtal_images.py

ramp-*.longvol and ramp-*.pgm3d hold the ramp of make_images.py (voxel (i, j, k) of a 6 x 5 x 4
image holds i + 6 j + 30 k) in the byte layouts DGtal's LongvolWriter and PGMWriter produce
(DGtal's Python package cannot write them from a grey image itself): a .longvol header with
Center-X/Y/Z = (3, 2, 1) (so voxel 0 is at index (1, 0, 0)), `Lvoxel-Size: 4` as DGtal writes it,
and one little-endian 64-bit word per voxel (Version 2 raw, Version 3 zlib); a P2-3D (ASCII) and
a P5-3D (binary) .pgm3d. ramp-u16.pgm3d holds 500 x the ramp with maxval 65535, two bytes per
voxel, most significant first (Netpbm's PGM convention; DGtal reads 8-bit PGM only).

DGtal then reads each 8-bit file, keeps ]lo, hi] (its thresholdMin/thresholdMax) and writes the
result as .vol: dgtal-select-*.vol. tests/images.rs checks that digilap's reader and selection
give the same voxels, dims and origin. spheres-dgtal.pgm3d and spheres-dgtal.vol are the two
spheres of make_images.py (labels 1 and 2 together) written by DGtal's own writers.
"""

import struct
import zlib

import dgtal

OUT = "data/images/"
DIMS = (6, 5, 4)
RAMP = [i + 6 * j + 30 * k for k in range(4) for j in range(5) for i in range(6)]
SH3 = dgtal.SH3


def longvol(name, values, version):
    header = (
        "Center-X: 3\nCenter-Y: 2\nCenter-Z: 1\nX: %d\nY: %d\nZ: %d\nLvoxel-Size: 4\n"
        "Alpha-Color: 0\nLvoxel-Endian: 0\nInt-Endian: 0123\nVersion: %d\n.\n"
        % (DIMS + (version,))
    )
    words = b"".join(struct.pack("<Q", v) for v in values)
    with open(OUT + name, "wb") as f:
        f.write(header.encode())
        f.write(zlib.compress(words) if version == 3 else words)


def pgm3d(name, values, binary, maxval=255):
    header = "%s\n#DGtal PNM Writer\n%d %d %d\n%d\n" % (
        ("P5-3D" if binary else "P2-3D",) + DIMS + (maxval,)
    )
    if not binary:
        data = "".join("%d " % v for v in values).encode()
    elif maxval <= 255:
        data = bytes(values)
    else:
        data = b"".join(struct.pack(">H", v) for v in values)
    with open(OUT + name, "wb") as f:
        f.write(header.encode() + data)


def dgtal_select(source, lo, hi):
    params = SH3.defaultParameters()
    params.set("thresholdMin", lo)
    params.set("thresholdMax", hi)
    image = SH3.makeBinaryImage(OUT + source, params)
    stem = source.replace(".", "-")
    assert SH3.saveBinaryImage(image, OUT + "dgtal-select-%s-%d-%d.vol" % (stem, lo, hi))


def spheres():
    lo, hi = (-12, -12, -12), (11, 11, 11)
    domain = dgtal.kernel.DomainZ3i(dgtal.kernel.Point3D(*lo), dgtal.kernel.Point3D(*hi))
    values = []
    for z in range(lo[2], hi[2] + 1):
        for y in range(lo[1], hi[1] + 1):
            for x in range(lo[0], hi[0] + 1):
                one = (x + 6) ** 2 + y**2 + z**2 <= 25
                two = (x - 6) ** 2 + (y - 1) ** 2 + z**2 <= 16
                values.append(1.0 if one or two else 0.0)
    image = SH3.makeBinaryImage(values, domain)
    for ext in ["pgm3d", "vol"]:
        assert SH3.saveBinaryImage(image, OUT + "spheres-dgtal." + ext)


def main():
    longvol("ramp-u32.longvol", RAMP, 2)
    longvol("ramp-u32-zlib.longvol", RAMP, 3)
    pgm3d("ramp-u8-ascii.pgm3d", RAMP, binary=False)
    pgm3d("ramp-u8.pgm3d", RAMP, binary=True)
    pgm3d("ramp-u16.pgm3d", [500 * v for v in RAMP], binary=True, maxval=65535)
    dgtal_select("ramp-u32.longvol", 50, 100)
    dgtal_select("ramp-u32-zlib.longvol", 16, 17)
    dgtal_select("ramp-u8-ascii.pgm3d", 0, 60)
    dgtal_select("ramp-u8.pgm3d", 29, 89)
    spheres()


if __name__ == "__main__":
    main()
