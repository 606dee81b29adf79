"""MeshLab itself runs digilap's filter plugin.

A private MeshLab host is laid out around the installed plugin (meshlabserver looks for its
plugins next to its executable: a copy of Debian's meshlabserver beside a plugins/ directory with
MeshLab's own plugins and digilap's), then meshlabserver runs .mlx filter scripts on an icosphere
and on a damaged icosphere (holes, flipped, duplicated and degenerate faces). Every output is
checked against digilap's C ABI (through the Python binding) on the same float32 input: the
plugin's full-precision values file to 1e-9 relative, the PLY's single-precision quality to float
rounding. A failing filter (an empty mesh, a NaN vertex) must end meshlabserver normally with
digilap's message.

Environment (set by the plugin's CTest): DIGILAP_MESHLAB_PLUGIN (the installed .so),
MESHLABSERVER, MESHLAB_LIBRARY_DIR (libmeshlab-common.so and Debian's plugins/), XVFB_RUN,
DIGILAP_LIBRARY and PYTHONPATH (the binding), DIGILAP_MESHLAB_WORK (scratch directory).
"""
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import digilap as dl

PLUGIN = Path(os.environ["DIGILAP_MESHLAB_PLUGIN"])
SERVER = Path(os.environ.get("MESHLABSERVER", "/usr/bin/meshlabserver"))
LIBDIR = Path(os.environ.get("MESHLAB_LIBRARY_DIR", "/usr/lib/x86_64-linux-gnu/meshlab"))
XVFB = os.environ.get("XVFB_RUN") or shutil.which("xvfb-run")
WORK = Path(os.environ.get("DIGILAP_MESHLAB_WORK", "/tmp/digilap-meshlab-test"))

RESOLUTION = 48  # voxels along the longest side: ~9 000 surfels, a few seconds a filter
OPERATORS = ["heat", "heat-extrapolated", "cotan", "intrinsic-delaunay", "mesh", "combi", "polygonal"]


# ---------------------------------------------------------------------------------------------
# Meshes and PLY files


def icosphere(subdivisions=3):
    t = (1 + 5 ** 0.5) / 2
    V = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t],
         [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    F = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    V = [np.array(v, float) / np.linalg.norm(v) for v in V]
    for _ in range(subdivisions):
        mid = {}
        def middle(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                m = V[a] + V[b]
                V.append(m / np.linalg.norm(m))
                mid[key] = len(V) - 1
            return mid[key]
        G = []
        for a, b, c in F:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            G += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        F = G
    return np.array(V, dtype=np.float32), np.array(F, dtype=np.int32)


def damaged(V, F):
    """Holes (40 faces removed), 60 flipped faces, 20 duplicated, one degenerate."""
    rng = np.random.default_rng(7)
    keep = np.ones(len(F), bool)
    keep[rng.choice(len(F), 40, replace=False)] = False
    G = F[keep].copy()
    flip = rng.choice(len(G), 60, replace=False)
    G[flip] = G[flip][:, ::-1]
    G = np.vstack([G, G[rng.choice(len(G), 20, replace=False)], [[0, 0, 1]]])
    return V, G.astype(np.int32)


def write_ply(path, V, F, quality=None):
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(V)}",
              "property float x", "property float y", "property float z"]
    if quality is not None:
        header.append("property float quality")
    header += [f"element face {len(F)}", "property list uchar int vertex_indices", "end_header"]
    with open(path, "wb") as out:
        out.write(("\n".join(header) + "\n").encode())
        cols = [V.astype("<f4")]
        if quality is not None:
            cols.append(np.asarray(quality, "<f4").reshape(-1, 1))
        out.write(np.hstack(cols).astype("<f4").tobytes())
        faces = np.zeros(len(F), dtype=[("n", "u1"), ("v", "<i4", 3)])
        faces["n"] = 3
        faces["v"] = F
        out.write(faces.tobytes())


def read_ply_quality(path):
    """Vertex positions and quality of a binary little-endian PLY written by MeshLab."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header, header
    props, count, in_vertex = [], 0, False
    sizes = {"float": "<f4", "double": "<f8", "uchar": "u1", "int": "<i4", "uint": "<u4"}
    for line in header:
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            count, in_vertex = int(words[2]), True
        elif words[:1] == ["element"]:
            in_vertex = False
        elif words[:1] == ["property"] and in_vertex:
            props.append((words[2], sizes[words[1]]))
    vertices = np.frombuffer(data, dtype=np.dtype(props), count=count, offset=end)
    xyz = np.stack([vertices["x"], vertices["y"], vertices["z"]], axis=1)
    return xyz, vertices["quality"].astype(np.float64)


# ---------------------------------------------------------------------------------------------
# The private MeshLab host and meshlabserver runs


@pytest.fixture(scope="session")
def host():
    assert PLUGIN.is_file(), f"the plugin is not installed at {PLUGIN}"
    root = WORK / "host"
    shutil.rmtree(root, ignore_errors=True)
    (root / "plugins").mkdir(parents=True)
    shutil.copy2(SERVER, root / "meshlabserver")
    for plugin in sorted((LIBDIR / "plugins").glob("*.so")):
        if plugin.name != PLUGIN.name:
            (root / "plugins" / plugin.name).symlink_to(plugin)
    (root / "plugins" / PLUGIN.name).symlink_to(PLUGIN.resolve())
    return root


def mlx(filters):
    """An .mlx script: [(filter name, {param: (type, value)})]."""
    lines = ["<!DOCTYPE FilterScript>", "<FilterScript>"]
    for name, params in filters:
        lines.append(f' <filter name="{name}">')
        for key, (kind, value) in params.items():
            if kind == "RichEnum":
                value, choices = value
                extra = f' enum_cardinality="{len(choices)}"' + "".join(
                    f' enum_val{i}="{c}"' for i, c in enumerate(choices))
            else:
                extra = ""
            lines.append(f'  <Param type="{kind}" value="{value}" name="{key}"{extra}/>')
        lines.append(" </filter>")
    lines.append("</FilterScript>")
    return "\n".join(lines) + "\n"


def run_server(host, name, mesh_ply, filters, want_output=True):
    work = WORK / name
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    script = work / "script.mlx"
    script.write_text(mlx(filters))
    out = work / "out.ply"
    cmd = [str(host / "meshlabserver"), "-i", str(mesh_ply), "-o", str(out), "-m", "vq",
           "-s", str(script)]
    if XVFB:
        cmd = [XVFB, "-a", "-s", "-screen 0 640x480x24"] + cmd
    env = dict(os.environ, LD_LIBRARY_PATH=str(LIBDIR), QT_QPA_PLATFORM="xcb")
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    log = done.stdout + done.stderr
    # Normal termination, never a signal (a crash of the host).
    assert done.returncode >= 0, f"meshlabserver died by signal {-done.returncode}:\n{log}"
    if want_output:
        assert done.returncode == 0, log
        assert out.is_file(), log
    return done.returncode, log, out, work


def select_first(count):
    return ("Conditional Vertex Selection",
            {"condSelect": ("RichString", f"(vi &lt; {count})")})


def params(specific=(), operator="heat", domain=0, time=0.0, values_file=None):
    """Every parameter of a digilap filter, in the plugin's order (meshlabserver 2020.09 asserts
    that a script gives all of them): the filter's own, then the common ones."""
    p = dict(specific)
    p.update({
        "domain": ("RichEnum", (domain, ["voxelized surface", "the mesh itself"])),
        "resolution": ("RichInt", RESOLUTION),
        "operator": ("RichEnum", (OPERATORS.index(operator), OPERATORS)),
        "kernelTime": ("RichFloat", time),
        "normalRadius": ("RichFloat", 0.0),
        "threads": ("RichInt", 0),
        "valuesFile": ("RichString", values_file or ""),
    })
    return p


def attribute(which):
    names = ["vertex quality", "x", "y", "z"]
    return {"attribute": ("RichEnum", (names.index(which), names))}


# ---------------------------------------------------------------------------------------------
# The C ABI's values (the same pipeline written against the binding)


class Voxelized:
    def __init__(self, V, F, operator="heat"):
        self.V = V.astype(np.float64)
        volume = dl.Volume.from_mesh(self.V, F, h=0.0, resolution=RESOLUTION)
        self.surface = dl.Surface(volume)
        self.normals = dl.Normals.estimate(self.surface, "ii", 0.0)
        self.measures = dl.Measures(self.surface, self.normals)
        self.op = dl.Operator(self.surface, operator, measures=self.measures)

    def back(self, values):
        if self.op.points() is not None:  # polygonal: pointel values, averaged to the surfels
            values = self.surface.pointel_values_at_surfels(values)
        return dl.transfer_to_points(self.surface, self.V, values, measures=self.measures)

    def sources(self, vertices):
        return np.unique(self.surface.nearest(self.V[vertices]))


def vertex_normals(V, F):
    V = V.astype(np.float64)
    c = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n = np.zeros_like(V)
    for k in range(3):
        np.add.at(n, F[:, k], c)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def fixed_sign(vectors):
    at = np.argmax(np.abs(vectors), axis=0)
    signs = np.sign(vectors[at, np.arange(vectors.shape[1])])
    return vectors * signs


def check(work, out, reference):
    """The values file to 1e-9, the PLY's float quality to float rounding."""
    values = np.loadtxt(work / "values.txt", ndmin=2)
    ref = np.asarray(reference, float).reshape(len(values), -1)
    assert values.shape == ref.shape
    scale = np.abs(ref).max()
    assert scale > 0
    err = np.abs(values - ref).max() / scale
    assert err <= 1e-9, f"max relative difference {err:.3g}"
    _, quality = read_ply_quality(out)
    return values, quality, scale


# ---------------------------------------------------------------------------------------------
# Tests


@pytest.fixture(scope="session")
def meshes():
    WORK.mkdir(parents=True, exist_ok=True)
    V, F = icosphere(3)
    Vd, Fd = damaged(V, F)
    paths = {"icosphere": WORK / "icosphere.ply", "damaged": WORK / "damaged.ply"}
    write_ply(paths["icosphere"], V, F)
    write_ply(paths["damaged"], Vd, Fd)
    return {"icosphere": (V, F, paths["icosphere"]), "damaged": (Vd, Fd, paths["damaged"])}


@pytest.mark.parametrize("which", ["icosphere", "damaged"])
def test_geodesic_distance_matches_the_c_abi(host, meshes, which):
    V, F, path = meshes[which]
    name = f"geodesic-{which}"
    values_file = WORK / name / "values.txt"
    _, log, out, work = run_server(host, name, path, [
        select_first(1),
        ("Geodesic distance from selected vertices",
         params(operator="heat-extrapolated", values_file=values_file)),
    ])
    ref = Voxelized(V, F, "heat-extrapolated")
    ids = ref.sources([0])
    expected = ref.back(ref.op.geodesic(ref.normals, ids))
    values, quality, scale = check(work, out, expected)
    assert np.abs(quality - expected).max() <= 1e-6 * scale
    # And it is a geodesic distance on the unit sphere: the great-circle arc, to 2 % on
    # average beyond 0.3 (measured: 1.1 %; the library's own digitized sphere gives the same).
    arc = np.arccos(np.clip(V.astype(float) @ V[0].astype(float), -1, 1))
    far = arc > 0.3
    assert np.abs(values[far, 0] / arc[far] - 1).mean() < 0.02
    assert "digilap: kernel time t =" in log


@pytest.mark.parametrize("which", ["icosphere", "damaged"])
def test_heat_diffusion_matches_the_c_abi(host, meshes, which):
    V, F, path = meshes[which]
    name = f"heat-{which}"
    values_file = WORK / name / "values.txt"
    _, _, out, work = run_server(host, name, path, [
        select_first(3),
        ("Heat diffusion from selected vertices",
         params({"diffusionTime": ("RichFloat", 0.05)}, values_file=values_file)),
    ])
    ref = Voxelized(V, F, "heat")
    ids = ref.sources([0, 1, 2])
    w = ref.op.weights()
    g0 = np.zeros(ref.op.size)
    np.add.at(g0, ids, 1.0 / (len(ids) * w[ids]))
    g, _ = ref.op.diffusion_step(g0, np.float32(0.05), 1e-10, 10000)
    expected = ref.back(g)
    _, quality, scale = check(work, out, expected)
    assert np.abs(quality - expected).max() <= 1e-6 * scale


def test_eigenfunctions_match_the_c_abi(host, meshes):
    V, F, path = meshes["damaged"]
    name = "eigen-damaged"
    values_file = WORK / name / "values.txt"
    _, log, out, work = run_server(host, name, path, [
        ("Digital heat Laplacian eigenfunctions",
         params({"modes": ("RichInt", 6), "qualityMode": ("RichInt", 4)},
                values_file=values_file)),
    ])
    ref = Voxelized(V, F, "heat")
    lam, vectors, _ = dl.eigenpairs(ref.op, 6)
    expected = ref.back(fixed_sign(vectors))
    values, quality, scale = check(work, out, expected)
    assert np.abs(quality - expected[:, 4]).max() <= 1e-6 * np.abs(expected[:, 4]).max()
    logged = {}  # meshlabserver prints the filter's log more than once
    for line in log.splitlines():
        if "digilap: eigenvalue" in line:
            index, value = line.split("eigenvalue")[1].split("=")
            logged[int(index)] = float(value)
    assert sorted(logged) == list(range(6))
    assert np.allclose([logged[i] for i in range(6)], lam, rtol=1e-12, atol=1e-12)
    # The unit sphere's spectrum: 0, then l(l+1) = 2 three times (the heat operator's bias at
    # this resolution: +2 … +6 %).
    assert abs(lam[0]) < 1e-8 and np.all(np.abs(lam[1:4] / 2 - 1) < 0.08), lam


def test_polygonal_eigenfunctions_match_the_c_abi(host, meshes):
    """The spectral default: polygonal, its pointel eigenvectors carried to the vertices."""
    V, F, path = meshes["icosphere"]
    name = "eigen-polygonal"
    values_file = WORK / name / "values.txt"
    _, log, out, work = run_server(host, name, path, [
        ("Digital heat Laplacian eigenfunctions",
         params({"modes": ("RichInt", 9), "qualityMode": ("RichInt", 2)}, operator="polygonal",
                values_file=values_file)),
    ])
    ref = Voxelized(V, F, "polygonal")
    lam, vectors, _ = dl.eigenpairs(ref.op, 9)
    expected = ref.back(fixed_sign(vectors))
    check(work, out, expected)
    # The unit sphere: 2 three times, 6 five times, within 1 % here (heat: 2 to 8 % off).
    assert abs(lam[0]) < 1e-8
    assert np.all(np.abs(lam[1:4] / 2 - 1) < 0.01) and np.all(np.abs(lam[4:9] / 6 - 1) < 0.02), lam
    # Diffusion takes surfel values in: refused with polygonal, the filter fails.
    code, log, _, _ = run_server(host, "diffusion-polygonal", path, [
        select_first(1),
        ("Heat diffusion from selected vertices",
         params({"diffusionTime": ("RichFloat", 0.0)}, operator="polygonal")),
    ], want_output=False)
    assert code != 0 and "digilap: the polygonal operator gives eigenfunctions" in log, log


@pytest.mark.parametrize("which", ["z", "quality"])
def test_laplacian_of_an_attribute_matches_the_c_abi(host, meshes, which):
    V, F, _ = meshes["icosphere"]
    path = WORK / "icosphere-quality.ply"
    q = (V[:, 0] * V[:, 1]).astype(np.float32)  # a degree-2 harmonic: Δq = −6q on the sphere
    write_ply(path, V, F, quality=q)
    name = f"laplacian-{which}"
    values_file = WORK / name / "values.txt"
    _, _, out, work = run_server(host, name, path, [
        ("Laplacian of a vertex attribute",
         params(attribute({"quality": "vertex quality", "z": "z"}[which]),
                values_file=values_file)),
    ])
    ref = Voxelized(V, F, "heat")
    if which == "z":
        u = ref.surface.centroids()[:, 2]
        truth = -2 * V[:, 2]
    else:
        u = dl.transfer_to_surface(ref.surface, ref.V, q.astype(np.float64))
        truth = -6 * q
    expected = ref.back(ref.op.apply(u))
    values, quality, scale = check(work, out, expected)
    assert np.abs(quality - expected).max() <= 1e-6 * scale
    # The eigenfunction relation Δu = −l(l+1)u, to 10 % in the root mean square (pointwise
    # the heat operator at h ≈ 0.04 is off by up to ~20 % at a few vertices).
    rms = lambda x: np.sqrt(np.mean(np.square(x)))  # noqa: E731
    assert rms(values[:, 0] - truth) < 0.1 * rms(truth)


@pytest.mark.parametrize("operator", ["heat", "cotan"])
def test_operators_on_the_mesh_itself_match_the_c_abi(host, meshes, operator):
    V, F, path = meshes["icosphere"]
    name = f"mesh-{operator}"
    values_file = WORK / name / "values.txt"
    filters = [select_first(1)]
    if operator == "heat":
        filters.append(("Geodesic distance from selected vertices",
                        params(operator="heat", domain=1, values_file=values_file)))
    else:
        filters.append(("Laplacian of a vertex attribute",
                        params(attribute("z"), operator="cotan", domain=1,
                               values_file=values_file)))
    _, _, out, work = run_server(host, name, path, filters)
    Vd = V.astype(np.float64)
    op = dl.Operator.from_mesh(Vd, F, kind=operator)
    if operator == "heat":
        normals = dl.Normals.from_array(None, vertex_normals(V, F))
        expected = op.geodesic(normals, np.array([0], dtype=np.uint32))
    else:
        expected = op.apply(Vd[:, 2])
    _, quality, scale = check(work, out, expected)
    assert np.abs(quality - expected).max() <= 1e-6 * scale


def test_cotan_on_a_broken_mesh_fails_cleanly_and_voxels_work(host, meshes):
    V, F, path = meshes["damaged"]
    code, log, _, _ = run_server(host, "cotan-damaged", path, [
        ("Laplacian of a vertex attribute",
         params(attribute("z"), operator="cotan", domain=1)),
    ], want_output=False)
    assert code != 0 and "digilap:" in log and "voxelize" in log, log


def test_an_empty_mesh_is_an_error_message_not_a_crash(host, meshes):
    _, _, path = meshes["icosphere"]
    code, log, out, _ = run_server(host, "empty", path, [
        ("Select All", {"allFaces": ("RichBool", "true"), "allVerts": ("RichBool", "true")}),
        ("Delete Selected Faces and Vertices", {}),
        ("Geodesic distance from selected vertices", params()),
    ], want_output=False)
    assert code != 0, log
    assert "digilap: the mesh is empty" in log, log
    assert "Problem with filter: Geodesic distance from selected vertices" in log, log


def test_nan_vertices_and_no_selection_are_error_messages(host, meshes):
    V, F, _ = meshes["icosphere"]
    bad = V.copy()
    bad[5] = np.nan
    path = WORK / "nan.ply"
    write_ply(path, bad, F)
    code, log, _, _ = run_server(host, "nan", path, [
        ("Laplacian of a vertex attribute",
         params(attribute("x"))),
    ], want_output=False)
    assert code != 0 and "digilap: vertex 5 has a coordinate that is not finite" in log, log
    _, _, good = meshes["icosphere"]
    code, log, _, _ = run_server(host, "unselected", good, [
        ("Heat diffusion from selected vertices", params({"diffusionTime": ("RichFloat", 0.0)})),
    ], want_output=False)
    assert code != 0 and "digilap: no vertex is selected" in log, log
