# Fixtures of the Python tests (run by CTest: cpu.python, opencl.python, cpu.python.data).
#   CRBM_TEST_BACKEND   the backend the tests run on (default cpu)
#   CRBM_CLI            the crbm command-line tool of the same build (Python <-> CLI checks)
#   CRBM_TEST_DATA      the shared mocap data (tests marked `data` skip where it is absent)
# An OpenCL run without a device prints "CRBM_SKIP:" (CTest then reports a skip), or fails when
# CRBM_REQUIRE_OPENCL=1, as the C++ tests do.
import json
import os
import subprocess

import pytest

import crbm


def pytest_configure(config):
    config.addinivalue_line("markers", "data: needs the shared mocap data (CRBM_TEST_DATA)")
    backend = os.environ.get("CRBM_TEST_BACKEND", "cpu")
    if backend != "cpu":
        status = {b["name"]: b for b in crbm.backends()}
        if not status.get(backend, {}).get("available"):
            reason = status.get(backend, {}).get("reason", "unknown backend")
            if os.environ.get("CRBM_REQUIRE_OPENCL") == "1":
                raise pytest.UsageError("backend %s is not available (%s) and CRBM_REQUIRE_OPENCL=1" % (backend, reason))
            print("CRBM_SKIP: backend %s is not available: %s" % (backend, reason))
            pytest.exit("CRBM_SKIP", returncode=0)


@pytest.fixture(scope="session")
def backend_name():
    return os.environ.get("CRBM_TEST_BACKEND", "cpu")


@pytest.fixture(scope="session")
def cli():
    """Runs the crbm tool on the test's backend; returns its stdout (a failure fails the test)."""
    tool = os.environ.get("CRBM_CLI")
    if not tool:
        pytest.skip("CRBM_CLI is not set (CTest sets it)")
    backend = os.environ.get("CRBM_TEST_BACKEND", "cpu")

    def run(*args, check=True):
        env = dict(os.environ, CRBM_BACKEND=backend)
        p = subprocess.run([tool, *map(str, args)], env=env, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError("crbm %s -> %d\n%s%s" % (" ".join(map(str, args)), p.returncode, p.stdout, p.stderr))
        return p

    def run_json(*args):
        return json.loads(run(*args, "--json").stdout)

    run.json = run_json
    return run


@pytest.fixture(scope="session")
def gaits():
    """The built-in synthetic gaits, two takes of every style."""
    return crbm.synthetic_gaits(2, 240, 1)


@pytest.fixture(scope="session")
def gait_folder(tmp_path_factory, cli):
    """The synthetic gaits as labelled BVH files (what `crbm data synthetic` writes)."""
    folder = tmp_path_factory.mktemp("gaits")
    cli("data", "synthetic", "-o", folder, "--takes", 2, "--frames", 240)
    return folder


@pytest.fixture(scope="session")
def quick_model(gaits, backend_name):
    """A small FCRBM trained for a few epochs on the gaits."""
    return crbm.train(gaits, preset="quick", epochs=4, backend=backend_name, progress=False)


@pytest.fixture(scope="session")
def shared_data():
    root = os.environ.get("CRBM_TEST_DATA", os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))
    if not os.path.isdir(os.path.join(root, "bandai2-walk")):
        pytest.skip("CRBM_SKIP: the shared mocap data is not at %s" % root)
    return root
