"""Tokens through the Python client, the replica routing rules, and the
package's own stub generation and pip installation."""

import os
import shutil
import subprocess
import sys

import grpc
import pytest

import eddy
from eddy import _codegen, _routing
from conftest import Eddyd

OPERATOR = "operator-token-0123456789abcdef"
VIEWER = "viewer-token-0123456789abcdef"
PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(eddy.__file__)))  # client/python
REPO = os.path.dirname(os.path.dirname(PACKAGE))


@pytest.fixture(scope="module")
def secured(eddyd_binary, tmp_path_factory):
    tokens = tmp_path_factory.mktemp("auth") / "tokens"
    tokens.write_text("%s operator alice\n%s viewer bob\n" % (OPERATOR, VIEWER))
    s = Eddyd(eddyd_binary, "--auth_tokens=%s" % tokens)
    yield s
    s.stop()


def test_tokens_and_roles(secured, monkeypatch):
    monkeypatch.delenv("EDDY_TOKEN", raising=False)
    monkeypatch.delenv("EDDY_TOKEN_FILE", raising=False)
    with eddy.Client(secured.address) as anonymous:
        with pytest.raises(eddy.Error) as e:
            anonymous.list_sessions()
        assert e.value.code == grpc.StatusCode.UNAUTHENTICATED
    with eddy.Client(secured.address, token=OPERATOR) as operator:
        s = operator.create_session(particles=10, run_state="paused")
        with eddy.Client(secured.address, token=VIEWER) as viewer:
            assert s.id in [x.id for x in viewer.list_sessions()]
            with pytest.raises(eddy.Error) as e:
                viewer.session(s.id).step(1)
            assert e.value.code == grpc.StatusCode.PERMISSION_DENIED
        # The environment, as the eddy CLI reads it.
        monkeypatch.setenv("EDDY_TOKEN", VIEWER)
        with eddy.Client(secured.address) as from_env:
            assert from_env.session(s.id).info().step == 0
        s.delete()


@pytest.mark.parametrize("server,session_id,expected", [
    ("eddyd.sim.svc:50051", "eddyd-1/s-0123456789ab", "eddyd-1.eddyd.sim.svc:50051"),
    ("eddyd-1.eddyd.sim.svc:50051", "eddyd-1/s-0123456789ab", "eddyd-1.eddyd.sim.svc:50051"),
    ("127.0.0.1:50051", "eddyd-1/s-0123456789ab", "127.0.0.1:50051"),
    ("[::1]:50051", "eddyd-1/s-0123456789ab", "[::1]:50051"),
    ("eddyd.sim.svc:50051", "s-0123456789ab", "eddyd.sim.svc:50051"),
    ("dns:///eddyd:50051", "eddyd-1/s-0123456789ab", "dns:///eddyd:50051"),
])
def test_session_calls_go_to_the_owning_replica(server, session_id, expected):
    assert _routing.session_target(server, session_id) == expected


def test_stateless_calls_are_balanced_over_dns_names():
    assert _routing.stateless_target("eddyd.sim.svc:50051") == "dns:///eddyd.sim.svc:50051"
    assert _routing.stateless_target("localhost:50051") == "localhost:50051"
    assert _routing.stateless_target("10.0.0.7:50051") == "10.0.0.7:50051"


def copy_package(dest):
    """client/python/eddy without its generated modules, next to a proto/ link."""
    root = dest / "client" / "python"
    shutil.copytree(os.path.join(PACKAGE, "eddy"), root / "eddy",
                    ignore=shutil.ignore_patterns("v1", "__pycache__"))
    os.symlink(os.path.join(REPO, "proto"), dest / "proto")
    return root


def test_import_generates_missing_stubs(tmp_path):
    root = copy_package(tmp_path)
    assert not _codegen.stubs_present(str(root))
    env = dict(os.environ, PYTHONPATH=str(root))
    done = subprocess.run([sys.executable, "-c", "import eddy; print(eddy.sessions_pb2.__file__)"],
                          env=env, cwd=str(tmp_path), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().startswith(str(root / "eddy" / "v1"))
    assert _codegen.stubs_present(str(root))


def test_pip_installs_the_package_with_its_stubs(tmp_path):
    if subprocess.run([sys.executable, "-m", "pip", "--version"],
                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode != 0:
        pytest.skip("pip is not installed (Debian: python3-pip)")
    root = copy_package(tmp_path)
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(os.path.join(PACKAGE, name), root / name)
    target = tmp_path / "site"
    done = subprocess.run([sys.executable, "-m", "pip", "install", "--no-build-isolation",
                           "--no-deps", "--no-index", "--target", str(target), str(root)],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert done.returncode == 0, done.stdout
    # The installed package alone (no source tree, no proto/) imports.
    shutil.rmtree(root)
    env = dict(os.environ, PYTHONPATH=str(target))
    done = subprocess.run([sys.executable, "-c", "import eddy; print(eddy.__file__); "
                           "print(eddy.curl_noise(octaves=2).spec.terms[0].curl.fbm.octaves)"],
                          env=env, cwd=str(tmp_path), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.split()
    assert lines[0].startswith(str(target)) and lines[1] == "2"
