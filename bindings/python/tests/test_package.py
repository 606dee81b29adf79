"""pytest for the package itself: where the library is loaded from, its version, and the
errors ``import digilap`` gives when the library is missing or of another ABI.

With ``DIGILAP_REQUIRE_WHEEL=1`` (CI, after installing the wheel into a fresh virtual
environment) the library must be the copy inside the installed package.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import digilap
from digilap import _native

ROOT = Path(__file__).resolve().parents[3]


def workspace_version():
    text = (ROOT / "Cargo.toml").read_text()
    return re.search(r'\[workspace\.package\][^\[]*?\nversion = "([^"]+)"', text).group(1)


def test_the_package_version_is_the_workspace_version_and_the_librarys():
    assert digilap.__version__ == workspace_version()
    assert digilap.version() == digilap.__version__
    assert Path(digilap.library_path).exists() or "/" not in digilap.library_path


@pytest.mark.skipif(os.environ.get("DIGILAP_REQUIRE_WHEEL") != "1",
                    reason="the installed wheel is checked in CI (DIGILAP_REQUIRE_WHEEL=1)")
def test_the_installed_wheel_carries_its_library():
    package = Path(digilap.__file__).resolve().parent
    library = Path(digilap.library_path).resolve()
    assert library.parent == package / "_lib", library
    assert "site-packages" in str(package), package
    assert "DIGILAP_LIBRARY" not in os.environ


def import_error(env):
    """The message of ``import digilap`` in a fresh interpreter with ``env`` added."""
    out = subprocess.run([sys.executable, "-c", "import digilap"], capture_output=True, text=True,
                         env={**os.environ, **env}, cwd=str(ROOT))
    assert out.returncode != 0
    return out.stderr.strip().splitlines()[-1]


def test_a_missing_library_names_the_path_it_tried():
    message = import_error({"DIGILAP_LIBRARY": "/nonexistent/libdigilap.so"})
    assert message.startswith("ImportError: digilap: the C library was not found")
    assert "/nonexistent/libdigilap.so (no such file)" in message
    assert "pip install ." in message


def test_a_file_that_is_not_a_library_is_named_with_the_loaders_reason(tmp_path):
    bogus = tmp_path / "libdigilap.so"
    bogus.write_bytes(b"not an ELF file")
    message = import_error({"DIGILAP_LIBRARY": str(bogus)})
    assert str(bogus) in message
    assert "ImportError" in message


def test_a_library_of_another_abi_is_refused(monkeypatch):
    # The loaded library is this package's; a package of another minor version (0.x) or
    # major version must refuse it, naming both versions.
    major, minor = (int(v) for v in digilap.__version__.split(".")[:2])
    other = f"{major}.{minor + 1}.0" if major == 0 else f"{major + 1}.0.0"
    monkeypatch.setattr(_native, "__version__", other)
    monkeypatch.setenv("DIGILAP_LIBRARY", digilap.library_path)
    with pytest.raises(ImportError) as e:
        _native._load()
    assert digilap.version() in str(e.value) and other in str(e.value)
    # A patch release of the same ABI loads.
    monkeypatch.setattr(_native, "__version__", f"{major}.{minor}.99")
    lib, path = _native._load()
    assert path == digilap.library_path


def test_sonames_follow_the_c_librarys_rule():
    assert _native._soname("0.2.0") == "libdigilap.so.0.2"
    assert _native._soname("0.13.4") == "libdigilap.so.0.13"
    assert _native._soname("1.4.2") == "libdigilap.so.1"


def public_callables():
    """Every public function, class constructor and method of the package's ``__all__``."""
    import inspect
    for name in digilap.__all__:
        obj = getattr(digilap, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            yield f"{name}.__init__", obj.__init__
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if isinstance(member, (classmethod, staticmethod)):
                    member = member.__func__
                if isinstance(member, property):
                    member = member.fget
                if inspect.isfunction(member):
                    yield f"{name}.{attr}", member
        elif inspect.isfunction(obj):
            yield name, obj


def test_every_public_callable_has_type_hints_and_a_docstring():
    import inspect
    missing = []
    for name, fn in public_callables():
        sig = inspect.signature(fn)
        params = [p for p in sig.parameters.values() if p.name not in ("self", "cls")]
        if any(p.annotation is inspect.Parameter.empty for p in params if p.kind not in
               (p.VAR_POSITIONAL, p.VAR_KEYWORD)):
            missing.append(f"{name}: a parameter without a type")
        if sig.return_annotation is inspect.Signature.empty:
            missing.append(f"{name}: no return type")
        if not name.endswith("__init__") and not (fn.__doc__ or "").strip():
            missing.append(f"{name}: no docstring")
    assert not missing, missing
    assert (Path(digilap.__file__).parent / "py.typed").exists()


# The C functions the package does not call, each with the reason.
NOT_CALLED = {
    "digilap_last_error_copy": "the binding reads digilap_last_error on the calling thread "
                               "right after each call",
    "digilap_context_last_error": "as digilap_last_error_copy: the thread's message is read at once",
    "digilap_volume_from_function": "the one-point callback form: Python uses the vectorized "
                                    "digilap_volume_from_points_function (the same voxels)",
    "digilap_surface_from_function": "the one-point callback form: Python uses the vectorized "
                                     "digilap_surface_from_points_function (the same surfels)",
}


def test_every_c_function_is_reachable_from_python():
    header = (ROOT / "include" / "digilap.h").read_text()
    code = [line.split("//")[0] for line in header.splitlines()]
    functions = sorted({name for line in code if not line.lstrip().startswith(("typedef", "#"))
                        for name in re.findall(r"\b(digilap_[a-z0-9_]+)\(", line)})
    assert len(functions) > 70, functions
    package = Path(digilap.__file__).parent
    source = "".join(p.read_text() for p in package.glob("*.py"))
    # Handles are freed by their objects: `digilap_{kind}_free` for each kind in _FREE.
    freed = {f"digilap_{kind}_free" for kind in _native._FREE}
    unused = [f for f in functions
              if f not in source and f not in freed and f not in NOT_CALLED]
    assert not unused, f"C functions Python cannot reach: {unused}"
    stale = [f for f in NOT_CALLED if f not in functions or f in source]
    assert not stale, f"allow-list entries that are called or gone: {stale}"
