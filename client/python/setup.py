"""Makes the gRPC stubs from ../../proto before setuptools looks for the
package's modules (pyproject.toml holds the metadata; this only adds that
step). They are written to eddy/v1/ here, as the CMake build does."""

import os
import sys

from setuptools import setup

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "eddy"))
import _codegen  # noqa: E402  (eddy/_codegen.py, without importing the package)

if not _codegen.stubs_present(HERE) or _codegen.stubs_stale(HERE):
    _codegen.generate(HERE)

setup()
