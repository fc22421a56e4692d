"""eddy: a Python client of the eddy simulation service (eddyd).

Sessions, snapshots as NumPy arrays, field sampling, LIC pictures and
convergence studies, over eddyd's gRPC API::

    import eddy
    with eddy.Client("127.0.0.1:50051") as c:
        s = c.create_session(particles=20000,
                             field=eddy.curl_noise(octaves=4, frequency=0.5,
                                                   obstacles=[eddy.sphere((0, 0, 0), 0.6)]),
                             integrator="rk4", dt=0.01)
        for snap in s.watch(max_particles=5000, encoding="quantized16"):
            print(snap.step, snap.positions.shape)   # (5000, 3) float32
            break
        s.delete()

Errors from the server raise :class:`eddy.Error`, which carries the gRPC
status code and the server's message.
"""

import os as _os

from . import _codegen

_ROOT = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if not _codegen.stubs_present(_ROOT) or _codegen.stubs_stale(_ROOT):
    # A source checkout without the build's stubs (or with older ones).
    try:
        _codegen.generate(_ROOT)
    except (OSError, RuntimeError) as _e:
        if not _codegen.stubs_present(_ROOT):
            raise ImportError("eddy: the generated gRPC modules are missing and could not "
                              "be made: %s" % _e) from _e

from .errors import Error  # noqa: E402
from .fields import (Field, box, curl_noise, fbm, noise_vector, plane, point_vortex,  # noqa: E402
                     rotation, sphere, uniform)
from .client import (Client, Convergence, LicImage, NoiseSamples, Session,  # noqa: E402
                     Snapshot, VelocitySamples)
from .v1 import fields_pb2, sessions_pb2, studies_pb2, types_pb2  # noqa: E402

__all__ = [
    "Client", "Session", "Snapshot", "VelocitySamples", "NoiseSamples", "LicImage",
    "Convergence", "Error", "Field", "curl_noise", "noise_vector", "fbm", "uniform", "rotation",
    "point_vortex", "sphere", "box", "plane", "types_pb2", "fields_pb2", "sessions_pb2",
    "studies_pb2",
]
__version__ = "0.1.0"
