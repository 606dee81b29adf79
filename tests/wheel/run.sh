#!/usr/bin/env bash
# The Python wheel, as a user gets it: built by maturin (pyproject.toml) with zig as the linker
# for manylinux2014 (tests/wheel/zig-linker.sh: only the final link is zig's, so the wheel reuses
# the Rust build a host build made in the same target directory; `maturin build --zig` makes the
# same wheel but also compiles every crate again, for the explicit target), checked (tag, the library inside, version = Cargo.toml's), installed into a
# fresh virtual environment, and the binding's pytest run there with cargo off PATH, the
# repository's sources out of sys.path, DIGILAP_REQUIRE_WHEEL=1 (the library must be the one
# inside the installed package) and DIGILAP_REQUIRE_{NIBABEL,SITK,TRIMESH,PYVISTA}=1 (those
# packages, installed beside it, must be used). Then `pip install .` from the root into another fresh environment, as the
# README says, and the same tests.
#
# Environment: DIGILAP_WHEEL_DIR (scratch, default a temporary directory); CARGO_TARGET_DIR is
# honoured by both builds (CI points it at a target directory its earlier stages filled).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
work="${DIGILAP_WHEEL_DIR:-$(mktemp -d)}"
version="$(sed -n 's/^version = "\(.*\)"$/\1/p' "$root/Cargo.toml" | head -n 1)"
python3 -m pip install -q --disable-pip-version-check "maturin>=1.5,<2" ziglang cffi

cd "$root"
maturin build --release --locked --compatibility manylinux2014 -o "$work/dist" \
    -- -C linker="$root/tests/wheel/zig-linker.sh"
wheel="$(ls "$work"/dist/digilap-"$version"-*.whl)"
name="$(basename "$wheel")"
echo "wheel: $name, $(du -k "$wheel" | cut -f1) KiB"
case "$name" in
    *-py3-none-manylinux2014_x86_64*) ;;
    *) echo "the wheel's tag is not py3-none-manylinux2014_x86_64: $name" >&2; exit 1 ;;
esac
python3 - "$wheel" <<'EOF'
import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
for required in ["digilap/__init__.py", "digilap/_native.py", "digilap/_lib/lib_lib.so"]:
    assert required in names, f"{required} is not in the wheel: {names}"
assert not any("/tests/" in n for n in names), names
EOF

# A fresh environment without cargo, rustc or the source tree; "$@": what its tests require.
run_tests() {
    local venv="$1"
    shift
    (cd "$work" && env -i HOME="$work" PATH="$venv/bin:/usr/bin:/bin" DIGILAP_REQUIRE_WHEEL=1 \
        "$venv/bin/python" -c "import shutil, digilap; assert shutil.which('cargo') is None; print('import digilap', digilap.__version__, 'from', digilap.library_path)")
    (cd "$work" && env -i HOME="$work" PATH="$venv/bin:/usr/bin:/bin" DIGILAP_REQUIRE_WHEEL=1 \
        "$@" "$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/bindings/python/tests")
}
python3 -m venv "$work/venv-wheel"
"$work/venv-wheel/bin/pip" install -q --disable-pip-version-check "$wheel" pytest nibabel \
    SimpleITK trimesh pyvista
run_tests "$work/venv-wheel" DIGILAP_REQUIRE_NIBABEL=1 DIGILAP_REQUIRE_SITK=1 \
    DIGILAP_REQUIRE_TRIMESH=1 DIGILAP_REQUIRE_PYVISTA=1

# The README's command, from the root: a local (host) build, installed.
python3 -m venv "$work/venv-source"
"$work/venv-source/bin/pip" install -q --disable-pip-version-check pytest nibabel trimesh
"$work/venv-source/bin/pip" install -q --disable-pip-version-check "$root"
run_tests "$work/venv-source" DIGILAP_REQUIRE_NIBABEL=1 DIGILAP_REQUIRE_TRIMESH=1
echo "wheel: all passed"
