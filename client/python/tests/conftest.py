"""Fixtures: a real eddyd on 127.0.0.1 (port 0, the bound port read from its
log), started once per test module. The binary is $EDDYD or --eddyd."""

import os
import queue
import re
import subprocess
import sys
import threading
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # client/python: the eddy package


def pytest_addoption(parser):
    parser.addoption("--eddyd", default=os.environ.get("EDDYD", ""),
                     help="the eddyd binary (default: $EDDYD)")
    parser.addoption("--eddy", default=os.environ.get("EDDY", ""),
                     help="the eddy CLI binary, for test_cli_files (default: $EDDY)")


class Eddyd:
    """An eddyd child; `address` is its "127.0.0.1:PORT", `metrics_url` its
    /metrics URL when started with --metrics_listen (else None)."""

    def __init__(self, binary, *flags):
        self.argv = [binary, "--listen=127.0.0.1:0"] + list(flags)
        self.proc = subprocess.Popen(self.argv, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True)
        self.log = []
        self.metrics_url = None
        lines = queue.Queue()

        def read():
            for line in self.proc.stderr:
                self.log.append(line)
                lines.put(line)
        threading.Thread(target=read, daemon=True).start()
        deadline = time.monotonic() + 30
        while True:
            try:
                line = lines.get(timeout=0.1)
            except queue.Empty:
                if self.proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("eddyd did not start:\n" + "".join(self.log))
                continue
            m = re.search(r"metrics on http://(.*):\d+/metrics \(port (\d+)\)", line)
            if m:
                self.metrics_url = "http://%s:%s/metrics" % (m.group(1), m.group(2))
            m = re.search(r"listening on .*\(port (\d+)\)", line)
            if m:
                self.address = "127.0.0.1:" + m.group(1)
                break

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="session")
def eddyd_binary(request):
    path = request.config.getoption("--eddyd")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("no eddyd binary: pass --eddyd PATH or set $EDDYD (got %r)" % path)
    return path


@pytest.fixture(scope="session")
def eddy_binary(request):
    path = request.config.getoption("--eddy")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("no eddy binary: pass --eddy PATH or set $EDDY (got %r)" % path)
    return path


@pytest.fixture(scope="module")
def server(eddyd_binary):
    s = Eddyd(eddyd_binary)
    yield s
    s.stop()


@pytest.fixture
def client(server):
    import eddy
    with eddy.Client(server.address) as c:
        yield c


def wait_for(condition, timeout=30.0, what="a condition"):
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))
        time.sleep(0.02)
