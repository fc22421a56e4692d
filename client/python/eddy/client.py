"""The eddy client: sessions, snapshots, sampling, LIC and studies.

Everything numerical comes back as NumPy arrays. Every failed call raises
:class:`eddy.Error` with the gRPC code and eddyd's message.
"""

import os
from typing import Dict, Iterator, List, Optional, Sequence, Tuple, Union

import grpc
import numpy as np

from . import _routing
from .errors import Error
from .fields import Field, _enum, _vec3, fbm as _fbm, field_spec
from .v1 import (fields_pb2, fields_pb2_grpc, sessions_pb2, sessions_pb2_grpc, studies_pb2,
                 studies_pb2_grpc, types_pb2)

# A grid axis: (min, max, count) — count samples from min to max inclusive.
Axis = Tuple[float, float, int]

# What WatchSession asks for by default: no message over gRPC's default
# client receive limit (4 MiB); bigger snapshots arrive in chunks and are
# joined here, as eddy, eddy-view and eddy-web do.
_WATCH_MESSAGE_BYTES = 4 << 20


def _token_from_environment() -> Optional[str]:
    """$EDDY_TOKEN, else the first line of $EDDY_TOKEN_FILE (as the eddy CLI)."""
    token = os.environ.get("EDDY_TOKEN")
    if token:
        return token.strip()
    path = os.environ.get("EDDY_TOKEN_FILE")
    if path:
        with open(path) as f:
            return f.readline().strip()
    return None


def _name(enum_type, prefix: str, number: int) -> str:
    """The lower-case name of an enum value without its prefix ("rk4");
    `enum_type` is a generated enum or its descriptor."""
    descriptor = getattr(enum_type, "DESCRIPTOR", enum_type)
    value = descriptor.values_by_number.get(number)
    return value.name[len(prefix):].lower() if value is not None else str(number)


def _message_dict(message) -> Dict[str, object]:
    """A flat dict of a message's scalar fields: enums as lower-case names
    without their prefix, unset optional fields as None."""
    out = {}
    for f in message.DESCRIPTOR.fields:
        if f.message_type is not None or f.label == f.LABEL_REPEATED:
            continue
        if f.has_presence and not message.HasField(f.name):
            out[f.name] = None
            continue
        value = getattr(message, f.name)
        if f.enum_type is not None:
            prefix = f.enum_type.values[0].name.rsplit("UNSPECIFIED", 1)[0]
            value = _name(f.enum_type, prefix, value)
        out[f.name] = value
    return out


def _grid(grid: Sequence[Axis]) -> fields_pb2.Grid:
    g = fields_pb2.Grid()
    for axis in grid:
        if len(axis) != 3:
            raise ValueError("a grid axis is (min, max, count), got %r" % (axis,))
        lo, hi, count = axis
        if int(count) != count or count < 1:
            raise ValueError("a grid axis count must be a positive integer, got %r" % (count,))
        g.min.append(float(lo))
        g.max.append(float(hi))
        g.counts.append(int(count))
    return g


def _points(points, dimension: int) -> fields_pb2.PointList:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != dimension:
        raise ValueError("points must be an (n, %d) array, got shape %s" % (dimension, p.shape))
    return fields_pb2.PointList(dimension=dimension, coords=p.ravel().tolist())


def _shaped(flat, counts: Sequence[int], tail: Tuple[int, ...]) -> np.ndarray:
    """Samples in eddyd's grid order (axis 0 fastest) as an array indexed
    [i0, i1, ...] + tail; for points (no counts) as [n] + tail."""
    a = np.asarray(flat, dtype=np.float64)
    if not counts:
        return a.reshape((-1,) + tail)
    k = len(counts)
    a = a.reshape(tuple(reversed(counts)) + tail)
    order = tuple(reversed(range(k))) + tuple(range(k, k + len(tail)))
    return np.ascontiguousarray(a.transpose(order))


def _dequantize(raw: bytes, lo, hi, width: int) -> np.ndarray:
    """uint16 values quantised to [lo, hi] per component (eddyd: q =
    round((v - lo) * 65535 / (hi - lo))) back to float32."""
    q = np.frombuffer(raw, dtype="<u2").reshape(-1, width)
    lo = np.asarray(lo, dtype=np.float64)
    step = (np.asarray(hi, dtype=np.float64) - lo) / 65535.0
    return (lo + q * step).astype(np.float32)


class Snapshot:
    """One published state of a session, as one viewer received it.

    Attributes:
        positions: ``(n, 3)`` float32 (z = 0 in 2D); a read-only view of the
            received bytes for float32 snapshots, decoded for quantized16.
        velocities: ``(n, 3)`` float32, or None unless the watch asked for them.
        speed: ``(n,)`` float32, or None unless asked.
        step, time, sequence, skipped: the session's step and simulated
            time, the snapshot's number, and how many this viewer missed
            before it (latest wins).
        total_particles, stride: particle i here is session particle
            ``i * stride`` of ``total_particles``.
        bounds: ``(2, 3)`` float64, the domain box (the quantisation range).
        density_cv: the session's density CV at this step (how unevenly the
            particles fill the domain box; ``Session.density_cv`` in
            sessions.proto).
    """

    def __init__(self, chunks: List[sessions_pb2.Snapshot]):
        first = chunks[0]
        self.session_id = first.session_id
        self.sequence = first.sequence
        self.step = first.step
        self.time = first.time
        self.skipped = first.skipped
        self.dimension = first.dimension
        self.total_particles = first.total_particles
        self.stride = first.stride
        self.density_cv = first.density_cv
        self.encoding = _name(sessions_pb2.Encoding, "ENCODING_", first.encoding)
        b = first.bounds
        self.bounds = np.array([[b.min.x, b.min.y, b.min.z], [b.max.x, b.max.y, b.max.z]])
        quantized = first.encoding == sessions_pb2.ENCODING_QUANTIZED16
        vmax = first.velocity_scale

        def join(field: str, lo, hi, width: int) -> Optional[np.ndarray]:
            parts = [getattr(c, field) for c in chunks]
            if not any(parts):
                return None
            if quantized:
                arrays = [_dequantize(p, lo, hi, width) for p in parts]
            else:
                arrays = [np.frombuffer(p, dtype="<f4").reshape(-1, width) for p in parts]
            a = arrays[0] if len(arrays) == 1 else np.concatenate(arrays)
            return a if width > 1 else a.reshape(-1)

        n = sum(c.particle_count for c in chunks)
        self.positions = join("positions", self.bounds[0], self.bounds[1], 3)
        if self.positions is None:
            self.positions = np.zeros((0, 3), dtype=np.float32)
        self.velocities = join("velocities", [-vmax] * 3, [vmax] * 3, 3)
        self.speed = join("speed", [0.0], [first.max_speed], 1)
        if len(self.positions) != n:
            raise Error(grpc.StatusCode.DATA_LOSS,
                        "snapshot %d: %d positions for %d particles" %
                        (self.sequence, len(self.positions), n), "WatchSession")

    def __len__(self) -> int:
        return len(self.positions)

    def __repr__(self) -> str:
        return ("Snapshot(sequence=%d, step=%d, time=%g, particles=%d of %d, skipped=%d, "
                "density_cv=%.4g)" %
                (self.sequence, self.step, self.time, len(self), self.total_particles,
                 self.skipped, self.density_cv))


class VelocitySamples:
    """A velocity field sampled on a grid or at points.

    For a grid of counts ``(nx, ny[, nz])`` the arrays are indexed
    ``[i, j(, k)]`` (axis 0 first) with ``coords[k]`` the sample positions
    along axis k; for points, by point.

    Attributes:
        velocity: ``grid + (d,)``.
        jacobian: ``grid + (d, d)`` with ``jacobian[..., i, j] = dv_i/dx_j``,
            or None unless asked.
        divergence: ``grid`` (the Jacobian's trace; ~0 for curl noise).
    """

    def __init__(self, response: fields_pb2.SampleVelocityResponse, coords):
        d = response.dimension
        counts = list(response.grid_counts)
        self.dimension = d
        self.coords = coords
        self.velocity = _shaped(response.velocities, counts, (d,))
        self.jacobian = (_shaped(response.jacobians, counts, (d, d))
                         if len(response.jacobians) else None)
        self.divergence = (_shaped(response.divergence, counts, ())
                           if len(response.divergence) else None)

    def __repr__(self) -> str:
        return "VelocitySamples(%dD, shape=%s)" % (self.dimension, self.velocity.shape[:-1])


class NoiseSamples:
    """Gradient noise sampled on a grid or at points.

    Attributes:
        values: ``grid`` (indexed as in :class:`VelocitySamples`).
        gradients: ``grid + (d,)``, or None unless asked.
    """

    def __init__(self, response: fields_pb2.SampleNoiseResponse, coords):
        d = response.dimension
        counts = list(response.grid_counts)
        self.dimension = d
        self.coords = coords
        self.values = _shaped(response.values, counts, ())
        self.gradients = (_shaped(response.gradients, counts, (d,))
                          if len(response.gradients) else None)

    def __repr__(self) -> str:
        return "NoiseSamples(%dD, shape=%s)" % (self.dimension, self.values.shape)


class LicImage:
    """A line integral convolution picture.

    Attributes:
        gray: ``(height, width)`` uint8, row 0 at the top (max y).
        speed: ``(height, width)`` float32, the in-plane |v| at each pixel.
        max_speed: its maximum.
    """

    def __init__(self, response: fields_pb2.RenderLicResponse):
        h, w = response.height, response.width
        self.gray = np.frombuffer(response.gray, dtype=np.uint8).reshape(h, w)
        self.speed = np.frombuffer(response.speed, dtype="<f4").reshape(h, w)
        self.max_speed = response.max_speed

    def __repr__(self) -> str:
        return "LicImage(%dx%d, max_speed=%g)" % (self.gray.shape[1], self.gray.shape[0],
                                                  self.max_speed)


class Convergence:
    """An integrator convergence study.

    Attributes:
        rows: one dict per (integrator, steps): ``integrator`` ("rk4"...),
            ``steps``, ``h``, ``final_error``, ``max_error``, ``drift``,
            ``area_factor``, ``force_evaluations``, ``wall_seconds``,
            ``unstable``... (None where a value does not apply).
            ``regime`` ("pre_asymptotic", "asymptotic", "roundoff").
        summaries: one dict per integrator: ``observed_order`` (over the
            asymptotic rows), ``order_ci_low``, ``order_ci_high`` (its 95%
            interval), ``order_r2``, ``nominal_order``, ``rows_used``,
            ``note``...
        field, field_start, field_time: the field problem's field (an
            ``eddy.v1.FieldSpec`` with eddyd's defaults filled in), start
            point and start time; None for the other problems.
        response: the ``eddy.v1.RunConvergenceResponse`` message.
    """

    def __init__(self, response: studies_pb2.RunConvergenceResponse):
        self.response = response
        self.problem = _name(studies_pb2.StudyProblem, "STUDY_PROBLEM_", response.problem)
        self.duration = response.duration
        self.rows = [_message_dict(r) for r in response.rows]
        self.summaries = [_message_dict(s) for s in response.summaries]
        # The field problem: what was studied (FieldSpec), from where and when.
        self.field = response.field_spec if response.HasField("field_spec") else None
        start = response.field_start
        studied = self.field is not None
        self.field_start = (start.x, start.y, start.z) if studied else None
        self.field_time = response.field_time if studied else None

    def observed_order(self, integrator: str) -> Optional[float]:
        """The fitted order of `integrator` ("rk4"...), or None."""
        for s in self.summaries:
            if s["integrator"] == integrator:
                return s["observed_order"]
        raise KeyError(integrator)

    def to_dataframe(self):
        """The rows as a pandas DataFrame (needs pandas)."""
        import pandas  # optional dependency
        return pandas.DataFrame(self.rows)

    def __repr__(self) -> str:
        orders = ", ".join("%s %s" % (s["integrator"], "-" if s["observed_order"] is None
                                      else "%.2f" % s["observed_order"])
                           for s in self.summaries)
        return "Convergence(%s: %s)" % (self.problem, orders)


class Session:
    """A handle on one session of an eddyd replica (by id).

    Methods call eddyd each time; :meth:`info` returns the current
    ``eddy.v1.Session`` message (run state, step, time, measured rate,
    viewers, density CV...).
    """

    def __init__(self, client: "Client", session_id: str):
        self.client = client
        self.id = session_id

    def _call(self, method: str, request, timeout=None):
        return self.client._session_call(self.id, method, request, timeout)

    def info(self) -> sessions_pb2.Session:
        """The session's configuration and state."""
        return self._call("GetSession", sessions_pb2.GetSessionRequest(id=self.id))

    def step(self, steps: int = 1, timeout: Optional[float] = None) -> sessions_pb2.Session:
        """Runs `steps` steps now, whatever the run state; returns the session after them."""
        return self._call("StepSession", sessions_pb2.StepSessionRequest(id=self.id, steps=steps),
                          timeout)

    def update(self, run_state: Optional[str] = None, target_rate: Optional[float] = None,
               dt: Optional[float] = None, field=None) -> sessions_pb2.Session:
        """Changes the run state ("paused", "running", "as_fast_as_possible"),
        target rate (steps/s), dt (s) or field (same dimension) from the next
        step on. All or nothing."""
        r = sessions_pb2.UpdateSessionRequest(id=self.id)
        if run_state is not None:
            r.run_state = _enum(sessions_pb2.RunState, "RUN_STATE_", run_state, "run_state")
        if target_rate is not None:
            r.target_rate = target_rate
        if dt is not None:
            r.dt = dt
        if field is not None:
            r.field.CopyFrom(field_spec(field))
        return self._call("UpdateSession", r)

    def pause(self) -> sessions_pb2.Session:
        """Stops the paced stepping (StepSession still steps)."""
        return self.update(run_state="paused")

    def resume(self, target_rate: Optional[float] = None) -> sessions_pb2.Session:
        """Runs at `target_rate` steps/s (unset: the session's)."""
        return self.update(run_state="running", target_rate=target_rate)

    def delete(self) -> None:
        """Deletes the session; its streams end with NOT_FOUND."""
        self._call("DeleteSession", sessions_pb2.DeleteSessionRequest(id=self.id))

    def watch(self, max_particles: Optional[int] = None, rate_hz: Optional[float] = None,
              stride: Optional[int] = None, encoding: str = "float32",
              velocities: bool = False, speed: bool = False, gzip: bool = False,
              max_message_bytes: int = _WATCH_MESSAGE_BYTES) -> Iterator[Snapshot]:
        """Yields the session's snapshots as it runs (latest wins: a slow
        loop sees ``skipped`` grow, the session never waits for it).

        Stops when the loop breaks (the stream is cancelled), on
        KeyboardInterrupt, or when the session is deleted (NOT_FOUND is then
        the normal end and ends the iteration).
        """
        r = sessions_pb2.WatchSessionRequest(id=self.id, include_velocities=velocities,
                                             include_speed=speed,
                                             max_message_bytes=max_message_bytes)
        r.encoding = _enum(sessions_pb2.Encoding, "ENCODING_", encoding, "encoding")
        if max_particles is not None:
            r.max_particles = max_particles
        if rate_hz is not None:
            r.max_rate_hz = rate_hz
        if stride is not None:
            r.stride = stride
        if gzip:
            r.compression = sessions_pb2.COMPRESSION_GZIP
        return self.client._watch(self.id, r)

    def __repr__(self) -> str:
        return "Session(%r)" % self.id


class Client:
    """A connection to eddyd (one replica, or a Service in front of several).

    Args:
        target: "HOST:PORT" of eddyd. Session calls go to the replica that
            owns the session (ids "NAME/s-..." name it), like the eddy CLI.
        token: a bearer token for eddyd ``--auth_tokens``; default
            ``$EDDY_TOKEN`` or the first line of ``$EDDY_TOKEN_FILE``.
        tls_ca: a PEM file of the CA that signed eddyd's certificate (TLS).
        tls_cert, tls_key: this client's certificate and key (mTLS).
        tls_server_name: the name to check eddyd's certificate against.
        timeout: seconds per unary call (studies and long StepSession calls
            take a ``timeout`` of their own).

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, target: str = "127.0.0.1:50051", token: Optional[str] = None,
                 tls_ca: Optional[str] = None, tls_cert: Optional[str] = None,
                 tls_key: Optional[str] = None, tls_server_name: Optional[str] = None,
                 timeout: float = 60.0):
        if (tls_cert is None) != (tls_key is None):
            raise ValueError("tls_cert and tls_key go together")
        if tls_cert is not None and tls_ca is None:
            raise ValueError("tls_cert needs tls_ca (client certificates need TLS)")
        self.target = target
        self.timeout = timeout
        token = token if token is not None else _token_from_environment()
        self._metadata = (("authorization", "Bearer " + token),) if token else ()
        self._credentials = None
        if tls_ca is not None:
            def read(path):
                with open(path, "rb") as f:
                    return f.read()
            self._credentials = grpc.ssl_channel_credentials(
                root_certificates=read(tls_ca),
                private_key=read(tls_key) if tls_key else None,
                certificate_chain=read(tls_cert) if tls_cert else None)
        self._server_name = tls_server_name
        self._channels: Dict[str, grpc.Channel] = {}

    # -- plumbing ---------------------------------------------------------

    def _channel(self, target: str) -> grpc.Channel:
        channel = self._channels.get(target)
        if channel is None:
            options = [("grpc.max_receive_message_length", -1),
                       ("grpc.max_send_message_length", -1)]
            if target.startswith("dns:///"):
                options.append(("grpc.lb_policy_name", "round_robin"))
            if self._server_name:
                options.append(("grpc.ssl_target_name_override", self._server_name))
            if self._credentials is not None:
                channel = grpc.secure_channel(target, self._credentials, options)
            else:
                channel = grpc.insecure_channel(target, options)
            self._channels[target] = channel
        return channel

    def _unary(self, target: str, service: str, method: str, request, timeout=None):
        stubs = {"Sessions": sessions_pb2_grpc.SessionsStub, "Fields": fields_pb2_grpc.FieldsStub,
                 "Studies": studies_pb2_grpc.StudiesStub}
        stub = stubs[service](self._channel(target))
        try:
            return getattr(stub, method)(request, timeout=timeout or self.timeout,
                                         metadata=self._metadata)
        except grpc.RpcError as e:
            raise Error.from_rpc_error(e, method) from None

    def _session_call(self, session_id: str, method: str, request, timeout=None):
        return self._unary(_routing.session_target(self.target, session_id), "Sessions", method,
                           request, timeout)

    def _stateless(self, service: str, method: str, request, timeout=None):
        return self._unary(_routing.stateless_target(self.target), service, method, request,
                           timeout)

    def _watch(self, session_id: str, request) -> Iterator[Snapshot]:
        stub = sessions_pb2_grpc.SessionsStub(
            self._channel(_routing.session_target(self.target, session_id)))
        call = stub.WatchSession(request, metadata=self._metadata)
        pending: List[sessions_pb2.Snapshot] = []
        try:
            for message in call:
                if message.first_particle == 0:
                    pending = [message]  # a new snapshot (a partial one is dropped)
                elif (pending and message.sequence == pending[0].sequence and
                      message.first_particle == sum(c.particle_count for c in pending)):
                    pending.append(message)
                else:
                    pending = []  # joined mid-snapshot: wait for the next one
                    continue
                if message.last_chunk:
                    chunks, pending = pending, []
                    yield Snapshot(chunks)
        except grpc.RpcError as e:
            if e.code() == grpc.StatusCode.CANCELLED:
                return
            if e.code() == grpc.StatusCode.NOT_FOUND and "deleted" in (e.details() or ""):
                return  # the session was deleted: the stream's normal end
            raise Error.from_rpc_error(e, "WatchSession") from None
        finally:
            call.cancel()

    def close(self) -> None:
        """Closes every channel (open watches end)."""
        for channel in self._channels.values():
            channel.close()
        self._channels.clear()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- sessions ----------------------------------------------------------

    def create_session(self, particles: Optional[int] = None, field=None,
                       integrator: Optional[str] = None, dt: Optional[float] = None,
                       run_state: Optional[str] = None, target_rate: Optional[float] = None,
                       dynamics: Optional[str] = None, precision: Optional[str] = None,
                       domain: Optional[str] = None,
                       domain_box: Optional[Tuple[Sequence[float], Sequence[float]]] = None,
                       emitter: Optional[sessions_pb2.Emitter] = None,
                       lifetime: Optional[float] = None, snapshot_every: Optional[int] = None,
                       response_time: Optional[float] = None,
                       gravity: Optional[Sequence[float]] = None,
                       config: Optional[sessions_pb2.SessionConfig] = None) -> Session:
        """Creates a session; unset arguments keep eddyd's defaults (4096
        tracers in 3D curl noise, RK4 at dt 0.01 s, running at 60 steps/s).

        Names are the enums' without their prefix, case-insensitive:
        integrator "euler", "backward_euler", "midpoint", "rk4",
        "symplectic_euler", "leapfrog", "implicit_midpoint"; run_state
        "running", "paused",
        "as_fast_as_possible"; dynamics "advection", "inertial"; precision
        "float", "double"; domain "periodic", "respawn", "none".
        ``config`` starts from a full SessionConfig message.
        """
        c = sessions_pb2.SessionConfig()
        if config is not None:
            c.CopyFrom(config)
        if particles is not None:
            c.particle_count = particles
        if field is not None:
            c.field.CopyFrom(field_spec(field))
        if integrator is not None:
            c.integrator = _enum(types_pb2.Integrator, "INTEGRATOR_", integrator, "integrator")
        if dt is not None:
            c.dt = dt
        if run_state is not None:
            c.run_state = _enum(sessions_pb2.RunState, "RUN_STATE_", run_state, "run_state")
        if target_rate is not None:
            c.target_rate = target_rate
        if dynamics is not None:
            c.dynamics = _enum(sessions_pb2.Dynamics, "DYNAMICS_", dynamics, "dynamics")
        if precision is not None:
            c.precision = _enum(types_pb2.Precision, "PRECISION_", precision, "precision")
        if domain is not None:
            c.domain = _enum(sessions_pb2.DomainPolicy, "DOMAIN_POLICY_", domain, "domain")
        if domain_box is not None:
            c.domain_box.min.CopyFrom(_vec3(domain_box[0], "domain_box[0]"))
            c.domain_box.max.CopyFrom(_vec3(domain_box[1], "domain_box[1]"))
        if emitter is not None:
            c.emitter.CopyFrom(emitter)
        if lifetime is not None:
            c.lifetime = lifetime
        if snapshot_every is not None:
            c.snapshot_every = snapshot_every
        if response_time is not None:
            c.response_time = response_time
        if gravity is not None:
            c.gravity.CopyFrom(_vec3(gravity, "gravity"))
        created = self._stateless("Sessions", "CreateSession",
                                  sessions_pb2.CreateSessionRequest(config=c))
        return Session(self, created.id)

    def session(self, session_id: str) -> Session:
        """A handle on an existing session (not checked until used)."""
        return Session(self, session_id)

    def list_sessions(self) -> List[sessions_pb2.Session]:
        """Every session of the replica this client's target reaches."""
        return list(self._unary(self.target, "Sessions", "ListSessions",
                                sessions_pb2.ListSessionsRequest()).sessions)

    # -- fields ------------------------------------------------------------

    def sample_velocity(self, field=None, grid: Optional[Sequence[Axis]] = None,
                        points=None, time: float = 0.0,
                        jacobian: bool = False) -> VelocitySamples:
        """A field's velocity (and exact Jacobian, divergence) on a grid or at points.

        ``grid`` is one ``(min, max, count)`` per axis of the field (2 or 3);
        ``points`` an ``(n, d)`` array. ``field`` None is eddyd's default
        curl noise.
        """
        spec = field_spec(field)
        d = spec.dimension if spec.HasField("dimension") else 3
        r = fields_pb2.SampleVelocityRequest(field=spec, time=time, jacobian=jacobian,
                                             divergence=True)
        coords = self._where(r, grid, points, d)
        return VelocitySamples(self._stateless("Fields", "SampleVelocity", r), coords)

    def sample_noise(self, kind: str = "perlin", grid: Optional[Sequence[Axis]] = None,
                     points=None, dimension: Optional[int] = None, seed: int = 0,
                     fbm: Optional[types_pb2.FbmSpec] = None,
                     gradient: bool = False) -> NoiseSamples:
        """Perlin gradient noise ("perlin") or its fBm ("fbm", see
        :func:`eddy.fbm`) with analytic gradients, in 2, 3 or 4 dimensions."""
        r = fields_pb2.SampleNoiseRequest(seed=seed, gradient=gradient)
        r.kind = _enum(fields_pb2.NoiseKind, "NOISE_KIND_", kind, "kind")
        if fbm is not None:
            r.fbm.CopyFrom(fbm)
        d = dimension if dimension is not None else (len(grid) if grid else 3)
        r.dimension = d
        coords = self._where(r, grid, points, d)
        return NoiseSamples(self._stateless("Fields", "SampleNoise", r), coords)

    @staticmethod
    def _where(request, grid, points, dimension):
        if (grid is None) == (points is None):
            raise ValueError("give exactly one of grid and points")
        if grid is not None:
            request.grid.CopyFrom(_grid(grid))
            return [np.linspace(lo, hi, int(n)) if n > 1 else np.array([float(lo)])
                    for lo, hi, n in grid]
        request.points.CopyFrom(_points(points, dimension))
        return np.asarray(points, dtype=np.float64)

    def render_lic(self, field=None, width: Optional[int] = None, height: Optional[int] = None,
                   bounds: Optional[Tuple[Sequence[float], Sequence[float]]] = None,
                   time: float = 0.0, length: Optional[float] = None,
                   step: Optional[float] = None, kernel: Optional[str] = None, seed: int = 0,
                   contrast: bool = False, slice_origin: Optional[Sequence[float]] = None,
                   slice_u: Optional[Sequence[float]] = None,
                   slice_v: Optional[Sequence[float]] = None,
                   full: bool = False) -> Union[np.ndarray, LicImage]:
        """A line integral convolution picture of a 2D field or a slice of a
        3D one: a ``(height, width)`` uint8 array, row 0 at the top
        (``full=True``: a :class:`LicImage` with the speed too).

        ``bounds`` is ((x0, y0), (x1, y1)) in the picture's plane; kernel
        "hann" or "box"; length and step in pixels.
        """
        r = fields_pb2.RenderLicRequest(field=field_spec(field), time=time, seed=seed,
                                        contrast=contrast)
        for name, value in (("width", width), ("height", height), ("length", length),
                            ("step", step)):
            if value is not None:
                setattr(r, name, value)
        if kernel is not None:
            r.kernel = _enum(fields_pb2.LicKernel, "LIC_KERNEL_", kernel, "kernel")
        if bounds is not None:
            r.bounds.min.CopyFrom(_vec3(bounds[0], "bounds[0]"))
            r.bounds.max.CopyFrom(_vec3(bounds[1], "bounds[1]"))
        for name, value in (("slice_origin", slice_origin), ("slice_u", slice_u),
                            ("slice_v", slice_v)):
            if value is not None:
                getattr(r, name).CopyFrom(_vec3(value, name))
        image = LicImage(self._stateless("Fields", "RenderLic", r))
        return image if full else image.gray

    # -- studies -----------------------------------------------------------

    def run_convergence(self, problem: str = "circle",
                        integrators: Optional[Sequence[str]] = None,
                        steps: Optional[Sequence[int]] = None, laps: Optional[float] = None,
                        duration: Optional[float] = None, decay_rate: Optional[float] = None,
                        field: Optional[Field] = None,
                        field_start: Optional[Sequence[float]] = None,
                        sweep: Optional[Tuple[int, int, int]] = None,
                        reference: Optional[str] = None,
                        session_id: Optional[str] = None,
                        field_time: Optional[float] = None,
                        timeout: Optional[float] = 600.0) -> Convergence:
        """Measures integrators' errors and observed orders on a problem:
        "circle", "oscillator", "decay" or "field" (a particle advected by
        ``field`` from ``field_start``). Unset: every applicable
        integrator, eddyd's default step counts.

        The field problem's ``field`` is any field, as ``create_session``
        takes it (2D or 3D, obstacles, sums of terms); or ``session_id``
        names a live session whose field is studied as it is now, from its
        domain box's centre at its current time (a copy: the session is not
        touched). ``field_time`` is the field's time at the start.
        ``Convergence.field`` is the FieldSpec that was studied.

        ``sweep=(min, max, count)`` asks for a geometric sweep of step
        counts instead of ``steps`` (e.g. ``(16, 16384, 11)``). Each row's
        ``regime`` is "pre_asymptotic", "asymptotic" or "roundoff"; each
        summary's ``observed_order`` is fitted over the asymptotic rows,
        with ``order_ci_low``/``order_ci_high`` (95%) and ``order_r2``.

        ``reference`` is "exact" (the closed-form problems' default),
        "fine_rk4" (the field problem's) or "self": each row against the
        same integrator at half its step (self-convergence)."""
        r = studies_pb2.RunConvergenceRequest()
        r.problem = _enum(studies_pb2.StudyProblem, "STUDY_PROBLEM_", problem, "problem")
        for name in integrators or ():
            r.integrators.append(_enum(types_pb2.Integrator, "INTEGRATOR_", name, "integrator"))
        r.steps.extend(int(s) for s in steps or ())
        if sweep is not None:
            r.steps_min, r.steps_max, r.steps_count = (int(v) for v in sweep)
        if reference is not None:
            r.reference = _enum(studies_pb2.StudyReference, "REFERENCE_", reference, "reference")
        for name, value in (("laps", laps), ("duration", duration), ("decay_rate", decay_rate)):
            if value is not None:
                setattr(r, name, value)
        if field is not None:
            r.field_spec.CopyFrom(field_spec(field))
        if field_start is not None:
            r.field_start.CopyFrom(_vec3(field_start, "field_start"))
        if field_time is not None:
            r.field_time = field_time
        if session_id is not None:
            # The session's field is read where the session lives.
            r.session_id = session_id
            return Convergence(self._unary(_routing.session_target(self.target, session_id),
                                           "Studies", "RunConvergence", r, timeout))
        return Convergence(self._stateless("Studies", "RunConvergence", r, timeout))

    def __repr__(self) -> str:
        return "Client(%r)" % self.target
