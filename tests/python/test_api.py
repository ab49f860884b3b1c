# The module's surface: the stub (crbm/__init__.pyi) and dir(crbm) agree, everything public has a
# docstring, and the errors are the documented classes.
import ast
import inspect
import os

import crbm

STUB = os.path.join(os.path.dirname(crbm.__file__), "__init__.pyi")


def stub_names():
    tree = ast.parse(open(STUB).read())
    names, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
    return {n for n in names if not n.startswith("_") or n == "__version__"}, members


def public(names):
    return {n for n in names if not n.startswith("_") or n == "__version__"}


def test_stub_lists_exactly_the_public_names():
    names, _ = stub_names()
    module = public(dir(crbm))
    assert names == module, "only in the stub: %s; only in the module: %s" % (names - module, module - names)
    assert set(crbm.__all__) == module


def test_stub_lists_every_public_member_of_every_class():
    _, members = stub_names()
    for name, listed in members.items():
        cls = getattr(crbm, name)
        if issubclass(cls, BaseException) or issubclass(cls, dict):
            continue  # their members are the built-in classes'; the stub lists the attributes crbm adds
        actual = {m for m in dir(cls) if not m.startswith("_")}
        listed = {m for m in listed if not m.startswith("_")}
        assert listed == actual, "%s: only in the stub: %s; only in the class: %s" % (name, listed - actual, actual - listed)


def test_everything_public_has_a_docstring():
    missing = []
    for name in public(dir(crbm)):
        obj = getattr(crbm, name)
        if name in ("__version__", "model_types"):
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException) and not issubclass(obj, dict):
            for m in dir(obj):
                if m.startswith("_"):
                    continue
                if not (getattr(obj, m).__doc__ or "").strip():
                    missing.append(name + "." + m)
    assert not missing, "no docstring: %s" % ", ".join(sorted(missing))


def test_error_classes():
    assert issubclass(crbm.InvalidArgument, crbm.Error) and issubclass(crbm.InvalidArgument, ValueError)
    for cls in (crbm.FormatError, crbm.DeviceError, crbm.BuildError, crbm.BackendLoadError, crbm.TrainingDiverged):
        assert issubclass(cls, crbm.Error) and issubclass(cls, RuntimeError)


def test_backends_and_info(backend_name):
    names = [b["name"] for b in crbm.backends()]
    assert "cpu" in names and "opencl" in names
    info = crbm.info(backend_name)
    assert info["version"] == crbm.__version__ and info["backend"] == backend_name
    assert crbm.backend(backend_name) is crbm.backend(backend_name)
    try:
        crbm.info("cuda")
    except crbm.BackendLoadError as e:
        assert "cpu" in str(e) and "opencl" in str(e)
    else:
        raise AssertionError("an unknown backend was accepted")


def test_crbm_backend_is_honoured(monkeypatch):
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", "import crbm; print(crbm.info()['backend'])"],
                         env=dict(os.environ, CRBM_BACKEND="cpu"), capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "cpu"
    bad = subprocess.run([sys.executable, "-c", "import crbm; crbm.info()"],
                         env=dict(os.environ, CRBM_BACKEND="nonsense"), capture_output=True, text=True)
    assert bad.returncode != 0 and "BackendLoadError" in bad.stderr and "nonsense" in bad.stderr
