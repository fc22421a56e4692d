"""Velocity fields and obstacles, built as values and summed with ``+``.

Each builder returns a :class:`Field` of one term; ``a + b`` is the field
whose velocity is the sum of both (eddyd takes 1 to 16 terms). Unset
arguments keep eddyd's defaults (documented in ``proto/eddy/v1/types.proto``,
the one place they are defined)::

    wind = eddy.uniform((0.2, 0, 0))
    turbulence = eddy.curl_noise(octaves=4, frequency=0.5, seed=7,
                                 obstacles=[eddy.sphere((0, 0, 0), 0.6)])
    field = turbulence + wind          # a FieldSpec with two terms
    field.spec                         # the eddy.v1.FieldSpec message
"""

from typing import Iterable, Optional, Sequence

from .v1 import types_pb2

Vector = Sequence[float]


def _vec3(v: Optional[Vector], what: str) -> Optional[types_pb2.Vec3]:
    if v is None:
        return None
    values = [float(x) for x in v]
    if len(values) not in (2, 3):
        raise ValueError("%s needs 2 or 3 components, got %d" % (what, len(values)))
    values += [0.0] * (3 - len(values))
    return types_pb2.Vec3(x=values[0], y=values[1], z=values[2])


def _enum(enum_type, prefix: str, value, what: str) -> int:
    """An enum number from a name ("rk4", "INTEGRATOR_RK4") or a number."""
    if isinstance(value, int):
        return value
    name = str(value).upper().replace("-", "_")
    if not name.startswith(prefix):
        name = prefix + name
    try:
        return enum_type.Value(name)
    except ValueError:
        names = [n[len(prefix):].lower() for n in enum_type.keys()
                 if not n.endswith("UNSPECIFIED")]
        raise ValueError("%s = %r is not one of %s" % (what, value, ", ".join(names))) from None


class Field:
    """A velocity field: the sum of its terms, in 2D or 3D.

    Build one with :func:`curl_noise`, :func:`uniform`, :func:`rotation` or
    :func:`point_vortex` and add them. ``spec`` is the ``eddy.v1.FieldSpec``
    message every call takes; any API that takes a Field also takes a
    FieldSpec message.
    """

    def __init__(self, terms: Iterable[types_pb2.FieldTerm], dimension: int = 3):
        if dimension not in (2, 3):
            raise ValueError("dimension = %r is not 2 or 3" % (dimension,))
        self.terms = list(terms)
        self.dimension = dimension

    @property
    def spec(self) -> types_pb2.FieldSpec:
        return types_pb2.FieldSpec(dimension=self.dimension, terms=self.terms)

    def __add__(self, other: "Field") -> "Field":
        if not isinstance(other, Field):
            return NotImplemented
        if other.dimension != self.dimension:
            raise ValueError("cannot add a %dD field to a %dD one" %
                             (other.dimension, self.dimension))
        return Field(self.terms + other.terms, self.dimension)

    def __repr__(self) -> str:
        kinds = [types_pb2.FieldKind.Name(t.kind)[len("FIELD_KIND_"):].lower() for t in self.terms]
        return "Field(%dD: %s)" % (self.dimension, " + ".join(kinds))


def field_spec(field) -> types_pb2.FieldSpec:
    """The FieldSpec of a Field, a FieldSpec message, or None (eddyd's default)."""
    if field is None:
        return types_pb2.FieldSpec()
    if isinstance(field, Field):
        return field.spec
    if isinstance(field, types_pb2.FieldSpec):
        return field
    raise TypeError("expected an eddy.Field or an eddy.v1.FieldSpec, got %r" % (field,))


def fbm(octaves: Optional[int] = None, frequency: Optional[float] = None,
        lacunarity: Optional[float] = None, gain: Optional[float] = None,
        spectrum: Optional[str] = None, exponent: Optional[float] = None,
        amplitude: Optional[float] = None, band_weights: Optional[Sequence[float]] = None,
        fade: Optional[str] = None) -> types_pb2.FbmSpec:
    """An fBm of gradient noise (``eddy.v1.FbmSpec``).

    ``spectrum`` is "gain" (band i has amplitude * gain**i) or "power_law"
    (velocity band amplitude ~ f**-exponent); ``fade`` "quintic", "nonic" or "cubic".
    """
    f = types_pb2.FbmSpec()
    for name, value in (("octaves", octaves), ("frequency", frequency),
                        ("lacunarity", lacunarity), ("gain", gain), ("exponent", exponent),
                        ("amplitude", amplitude)):
        if value is not None:
            setattr(f, name, value)
    if spectrum is not None:
        f.spectrum = _enum(types_pb2.Spectrum, "SPECTRUM_", spectrum, "spectrum")
    if fade is not None:
        f.fade = _enum(types_pb2.NoiseFade, "NOISE_FADE_", fade, "fade")
    if band_weights is not None:
        f.band_weights.extend(float(w) for w in band_weights)
    return f


def curl_noise(seed: int = 0, octaves: Optional[int] = None, frequency: Optional[float] = None,
               lacunarity: Optional[float] = None, gain: Optional[float] = None,
               spectrum: Optional[str] = None, exponent: Optional[float] = None,
               amplitude: Optional[float] = None,
               band_weights: Optional[Sequence[float]] = None, fade: Optional[str] = None,
               time_scale: float = 0.0, obstacles: Optional[Sequence[types_pb2.Shape]] = None,
               influence: Optional[float] = None, dimension: int = 3) -> Field:
    """Curl noise (Bridson et al. 2007): v = curl of an fBm potential.

    Divergence-free by construction; ``obstacles`` (from :func:`sphere`,
    :func:`box`, :func:`plane`) are flowed around within ``influence``
    world units. ``time_scale`` > 0 makes it evolve (seconds).
    """
    return Field([_noise_term(types_pb2.FIELD_KIND_CURL_NOISE, seed,
                              fbm(octaves, frequency, lacunarity, gain, spectrum, exponent,
                                  amplitude, band_weights, fade),
                              time_scale, obstacles, influence)], dimension)


def noise_vector(seed: int = 0, octaves: Optional[int] = None, frequency: Optional[float] = None,
                 lacunarity: Optional[float] = None, gain: Optional[float] = None,
                 spectrum: Optional[str] = None, exponent: Optional[float] = None,
                 amplitude: Optional[float] = None,
                 band_weights: Optional[Sequence[float]] = None, fade: Optional[str] = None,
                 time_scale: float = 0.0, obstacles: Optional[Sequence[types_pb2.Shape]] = None,
                 influence: Optional[float] = None, dimension: int = 3) -> Field:
    """The plain noise vector field: velocity = the fBm channels themselves.

    The parameters mean what they mean for :func:`curl_noise`, whose potential
    channels these are; the field is *not* divergence-free (particles clump),
    and ``obstacles`` only slow the flow to zero at their surface (it does
    not go around them).
    """
    return Field([_noise_term(types_pb2.FIELD_KIND_NOISE_VECTOR, seed,
                              fbm(octaves, frequency, lacunarity, gain, spectrum, exponent,
                                  amplitude, band_weights, fade),
                              time_scale, obstacles, influence)], dimension)


def _noise_term(kind: int, seed: int, spec: types_pb2.FbmSpec, time_scale: float,
                obstacles: Optional[Sequence[types_pb2.Shape]],
                influence: Optional[float]) -> types_pb2.FieldTerm:
    term = types_pb2.FieldTerm(kind=kind)
    term.curl.seed = seed
    term.curl.fbm.CopyFrom(spec)
    term.curl.time_scale = time_scale
    if obstacles:
        term.curl.obstacles.shapes.extend(obstacles)
    if influence is not None:
        term.curl.obstacles.influence = influence
    return term


def uniform(velocity: Vector, dimension: int = 3) -> Field:
    """A constant velocity (world units per second)."""
    return Field([types_pb2.FieldTerm(kind=types_pb2.FIELD_KIND_UNIFORM,
                                      velocity=_vec3(velocity, "velocity"))], dimension)


def rotation(rate: Optional[float] = None, center: Vector = (0, 0, 0),
             axis: Optional[Vector] = None, dimension: int = 3) -> Field:
    """Solid-body rotation: v = rate * axis x (x - center), rate in rad/s."""
    term = types_pb2.FieldTerm(kind=types_pb2.FIELD_KIND_ROTATION, center=_vec3(center, "center"))
    if axis is not None:
        term.axis.CopyFrom(_vec3(axis, "axis"))
    if rate is not None:
        term.rate = rate
    return Field([term], dimension)


def point_vortex(circulation: Optional[float] = None, center: Vector = (0, 0, 0),
                 axis: Optional[Vector] = None, core_radius: Optional[float] = None,
                 dimension: int = 3) -> Field:
    """A regularised point (line) vortex of circulation Γ about ``axis``."""
    term = types_pb2.FieldTerm(kind=types_pb2.FIELD_KIND_POINT_VORTEX,
                               center=_vec3(center, "center"))
    if axis is not None:
        term.axis.CopyFrom(_vec3(axis, "axis"))
    if circulation is not None:
        term.circulation = circulation
    if core_radius is not None:
        term.core_radius = core_radius
    return Field([term], dimension)


def sphere(center: Vector, radius: float) -> types_pb2.Shape:
    """A spherical obstacle (a disk in 2D)."""
    return types_pb2.Shape(kind=types_pb2.SHAPE_KIND_SPHERE, center=_vec3(center, "center"),
                           radius=radius)


def box(center: Vector, half_extents: Vector) -> types_pb2.Shape:
    """An axis-aligned box obstacle (a rectangle in 2D)."""
    return types_pb2.Shape(kind=types_pb2.SHAPE_KIND_BOX, center=_vec3(center, "center"),
                           half_extents=_vec3(half_extents, "half_extents"))


def plane(normal: Vector, offset: float = 0.0) -> types_pb2.Shape:
    """A half-space obstacle bounded by the plane n.x = offset, ``normal`` pointing
    out of it (any non-zero length; eddyd normalises it)."""
    return types_pb2.Shape(kind=types_pb2.SHAPE_KIND_PLANE, normal=_vec3(normal, "normal"),
                           offset=offset)
