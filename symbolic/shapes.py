"""Signed distance from points and spheres to convex solids: spheres, boxes, half-spaces
(planes), capsules and cylinders, each in its own local frame.

Each shape is a solid set K in its local frame. For a point p the signed distance is

    d(p) = dist(p, K) > 0                 outside K (exact Euclidean distance),
    d(p) = -dist(p, boundary of K) <= 0   inside K (minus the penetration depth: the
                                          shortest translation that takes p out of K).

A robot sphere of radius rho centred at c is apart from K by ``d(c) - rho``
(:func:`sphere_distance`), inside and outside: the sphere's centre is d(c) from K, and
K grown by rho has the signed distance ``d - rho`` for convex K. The local frames:

- ``Sphere(radius)``: centred at the origin.
- ``Box(half_extents)``: ``|p_k| <= h_k``.
- ``Plane()``: the half-space ``z <= 0``, the solid below the plane (a floor is a plane
  whose frame z points up), ``d = z``.
- ``Capsule(radius, half_length)``: the points within ``radius`` of the segment from
  ``(0, 0, -half_length)`` to ``(0, 0, +half_length)``.
- ``Cylinder(radius, half_length)``: ``x^2 + y^2 <= radius^2``, ``|z| <= half_length``,
  flat caps.

The formulas are branch-free (no Python ``if`` on a value) so the same code serves
numpy and CasADi: the functions take an array module ``xp`` with ``sqrt``, ``fmax``,
``fmin`` and ``fabs``, numpy by default; ``casadi`` itself has them (``ca.sqrt``,
``ca.fmax``, ...), so pass ``xp=casadi`` for SX/MX points, as :mod:`symbolic.obstacles`
passes ``cos``, ``sin``, ``sqrt``. The box is ``q = |p| - h``,
``d = ||max(q, 0)|| + min(max(q_x, q_y, q_z), 0)``; the cylinder the same on
``q = (sqrt(x^2 + y^2) - radius, |z| - half_length)``.

Where d is differentiable (what a caller using gradients should know):

- Outside, d is the distance to a convex set: C1, its gradient the unit vector from the
  closest surface point to p, continuous across the box's edge and corner regions and
  the cylinder's rim region (the Hessian jumps there; d is not C2).
- Across the surface, d is smooth on faces, the lateral surfaces, the caps, the sphere
  and the plane; at a box edge or corner and a cylinder rim it is only continuous (the
  outside gradient turns through the normal cone, the inside one is a face normal).
- Inside, d is C1 except on the medial surface, the points with more than one nearest
  surface point, where it is only continuous (Lipschitz 1): the box's planes where two of
  the ``|p_k| - h_k`` tie for the largest, the cylinder's cone where
  ``radius - rho = half_length - |z|``, its mid-plane disc (when radius > half_length)
  and its axis (where the side is nearest), the capsule's segment, the sphere's centre.
  At a tie CasADi's ``fmax``/``fmin`` derivative is the mean of the two sides (a
  shorter vector).
- Every Euclidean norm is written ``sqrt(s + [s <= 0]) - [s <= 0]`` for ``s = |v|^2``:
  the same value as ``sqrt(s)``, but its CasADi derivative at ``s = 0`` is 0 instead of
  NaN (``sqrt``'s infinite slope times a zero). So no gradient is NaN: inside a box the
  outside term adds 0, and at the sphere centre, on the capsule segment and on the
  cylinder axis the norm's contribution is 0 (a point exactly there gets no push out).

``smooth = eps > 0`` replaces the norms that vanish only inside the solid (the sphere's
``|p|``, the capsule's distance to its segment, the cylinder's radial ``rho``) by
``sqrt(|v|^2 + eps^2) - eps``, which lies in ``[|v| - eps, |v|]`` and is C-infinity at 0,
so d becomes C1 at the sphere centre, the capsule segment and the cylinder axis. The
result is a lower bound: ``d - eps <= d_smooth <= d`` [m] (the error tends to eps far
from the centre, segment or axis). The outside norm of the box and of the cylinder is
not smoothed: it vanishes on the whole surface, and smoothing it would flatten d to a
zero slope just outside every face (``sqrt(q^2 + eps^2) - eps`` has slope
``q / sqrt(q^2 + eps^2) -> 0``) where the exact d has slope 1. The box and the plane
ignore ``smooth``.

Points ``p`` are (3,) or (3, N) [m] (numpy) or a CasADi (3, N) matrix; d is a float,
(N,), or CasADi (1, N). Sizes are in metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SEGMENT_FLOOR = 1e-30  # [m^2] floor on a segment's squared length (a point a == b)


def _size(shape, field: str, n: int | None = None):
    """Check that ``shape.field`` holds finite sizes > 0 [m]; set it as float(s)."""
    v = np.asarray(getattr(shape, field), float).reshape(-1)
    want = 1 if n is None else n
    if v.shape != (want,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
        what = "a finite number" if n is None else f"{n} finite numbers"
        raise ValueError(f"{type(shape).__name__} field '{field}': expected {what} > 0 [m],"
                         f" got {getattr(shape, field)!r}")
    object.__setattr__(shape, field, float(v[0]) if n is None else tuple(map(float, v)))


@dataclass(frozen=True)
class Sphere:
    """A solid sphere of ``radius`` [m] about the local origin."""

    radius: float

    def __post_init__(self):
        _size(self, "radius")


@dataclass(frozen=True)
class Box:
    """A solid box ``|p_k| <= half_extents[k]`` [m]; ``half_extents`` is kept as a tuple
    of 3 floats (half the side lengths)."""

    half_extents: tuple

    def __post_init__(self):
        _size(self, "half_extents", 3)


@dataclass(frozen=True)
class Plane:
    """The half-space ``z <= 0`` of the local frame (the solid lies below the plane)."""


@dataclass(frozen=True)
class Capsule:
    """The points within ``radius`` [m] of the local z segment ``|z| <= half_length``
    [m]."""

    radius: float
    half_length: float

    def __post_init__(self):
        _size(self, "radius")
        _size(self, "half_length")


@dataclass(frozen=True)
class Cylinder:
    """A solid cylinder about the local z axis: ``x^2 + y^2 <= radius^2`` and
    ``|z| <= half_length`` [m], flat caps."""

    radius: float
    half_length: float

    def __post_init__(self):
        _size(self, "radius")
        _size(self, "half_length")


def _norm(sq, xp, smooth=0.0):
    """``sqrt(sq)`` with a zero derivative at ``sq = 0`` (module docstring), or with
    ``smooth = eps > 0``, ``sqrt(sq + eps^2) - eps``."""
    if smooth > 0.0:
        return xp.sqrt(sq + smooth * smooth) - smooth
    zero = 1.0 * (sq <= 0.0)
    return xp.sqrt(sq + zero) - zero


def _xyz(p, xp):
    """The three coordinates of ``p``: rows of a (3, N) array or CasADi matrix, or the
    entries of a (3,) array."""
    if xp is np:
        p = np.asarray(p, float)
    if len(getattr(p, "shape", ())) == 2:
        return p[0, :], p[1, :], p[2, :]
    return p[0], p[1], p[2]


def segment_point_distance(a, b, p, xp=np, smooth=0.0):
    """Distance [m] from point(s) ``p`` to the segment from ``a`` to ``b``.

    Parameters
    ----------
    a, b : array_like, shape (3,) or (3, N)
        The segment's ends [m]: numbers (given (3, N), one segment per column of
        ``p``) or CasADi expressions. ``a == b`` is a point: the squared length is
        floored at ``SEGMENT_FLOOR``.
    p : ndarray, shape (3,) or (3, N), or CasADi (3, N)
        The point(s) [m], in the frame of ``a`` and ``b``.
    xp : module
        ``numpy`` or ``casadi``.
    smooth : float
        ``eps`` [m] of the module docstring's smoothing (a lower bound within eps).

    Returns
    -------
    float, ndarray (N,) or CasADi (1, N)
        ``|p - (a + t (b - a))|`` with ``t = clip((p - a).(b - a) / |b - a|^2, 0, 1)``.
    """
    x = _xyz(p, xp)
    u = [x[k] - a[k] for k in range(3)]
    ab = [b[k] - a[k] for k in range(3)]
    t = (u[0] * ab[0] + u[1] * ab[1] + u[2] * ab[2]) / xp.fmax(
        ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2], SEGMENT_FLOOR)
    t = xp.fmin(xp.fmax(t, 0.0), 1.0)
    w = [u[k] - t * ab[k] for k in range(3)]
    return _norm(w[0] * w[0] + w[1] * w[1] + w[2] * w[2], xp, smooth)


def _box_of(q, xp):
    """Signed distance of the box form ``||max(q, 0)|| + min(max_k q_k, 0)`` [m]."""
    m = [xp.fmax(qk, 0.0) for qk in q]
    outside = _norm(sum(mk * mk for mk in m), xp)
    top = q[0]
    for qk in q[1:]:
        top = xp.fmax(top, qk)
    return outside + xp.fmin(top, 0.0)


def _sphere(s, x, y, z, xp, smooth):
    return _norm(x * x + y * y + z * z, xp, smooth) - s.radius


def _box(s, x, y, z, xp, smooth):
    h = s.half_extents
    return _box_of([xp.fabs(x) - h[0], xp.fabs(y) - h[1], xp.fabs(z) - h[2]], xp)


def _plane(s, x, y, z, xp, smooth):
    return z + 0.0


def _capsule(s, x, y, z, xp, smooth):
    L = s.half_length
    return segment_point_distance((0.0, 0.0, -L), (0.0, 0.0, L), [x, y, z], xp,
                                  smooth) - s.radius


def _cylinder(s, x, y, z, xp, smooth):
    rho = _norm(x * x + y * y, xp, smooth)
    return _box_of([rho - s.radius, xp.fabs(z) - s.half_length], xp)


_KERNELS = {Sphere: _sphere, Box: _box, Plane: _plane, Capsule: _capsule,
            Cylinder: _cylinder}


def signed_distance(shape, p_local, xp=np, smooth=0.0):
    """Signed distance [m] from point(s) to ``shape``'s surface (module docstring).

    Parameters
    ----------
    shape : Sphere, Box, Plane, Capsule or Cylinder
    p_local : ndarray, shape (3,) or (3, N), or CasADi (3, N)
        The point(s) in the shape's local frame [m] (:func:`to_local` from the world).
    xp : module
        ``numpy`` or ``casadi`` (anything with ``sqrt``, ``fmax``, ``fmin``, ``fabs``).
    smooth : float
        ``eps`` >= 0 [m]: 0 is exact; > 0 gives the smoothed lower bound of the module
        docstring (``d - eps <= result <= d``).

    Returns
    -------
    float, ndarray (N,) or CasADi (1, N)
        > 0 outside (the distance), <= 0 inside (minus the distance to the surface).
    """
    kernel = _KERNELS.get(type(shape))
    if kernel is None:
        raise TypeError(f"signed_distance: unknown shape {type(shape).__name__}")
    if not smooth >= 0.0:
        raise ValueError(f"signed_distance: smooth must be >= 0 [m], got {smooth!r}")
    return kernel(shape, *_xyz(p_local, xp), xp, float(smooth))


def sphere_distance(shape, centre_local, radius, xp=np, smooth=0.0):
    """Signed distance [m] between a sphere of ``radius`` [m] (a float, or (N,) for N
    centres) centred at ``centre_local`` (shape's local frame, (3,) or (3, N)) and
    ``shape``:
    ``signed_distance(shape, centre_local) - radius``, exact inside and outside for these
    convex shapes (> 0 apart, <= 0 minus the penetration depth)."""
    return signed_distance(shape, centre_local, xp, smooth) - radius


def to_local(R, c, p):
    """``R^T (p - c)``: point(s) ``p`` [m] in the frame of a pose with orientation ``R``
    (3, 3) (local to world) and origin ``c`` (3,) [m]. Numpy ``p`` (3,) or (3, N); a
    CasADi ``p`` is a (3, 1) column (``R`` and ``c`` numpy or CasADi). An obstacle's
    :meth:`symbolic.task.Obstacle.pose` gives ``(c, R)`` in this sense."""
    if isinstance(p, (np.ndarray, list, tuple)):
        p, c = np.asarray(p, float), np.asarray(c, float)
        return np.asarray(R, float).T @ (p - (c if p.ndim == 1 else c[:, None]))
    return R.T @ (p - c)
