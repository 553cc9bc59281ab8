"""The planning task as plain data: robot, motion, payload and gripper, obstacles.

Everything here is validated numbers; the scenario loader (``motplan.scenario``) turns
a TOML file into a :class:`Task`, and :func:`paper_task` is the paper's section-5 task.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .robot import Robot, puma560
from .rows import upright_from


_SIZE_COUNT = {"box": 3, "plane": 0, "capsule": 2, "cylinder": 2}  # numbers in Obstacle.size


def _cap_side_cap(n_v: int, half: float) -> np.ndarray:
    """(n_v, 2) rows of (ring scale, z) of a flat-capped solid of half-height ``half``:
    the bottom cap from its centre out, the side up, the top cap in to its centre."""
    k = max(1, n_v // 4)
    z = np.concatenate([np.full(k, -half), np.linspace(-half, half, n_v - 2 * k), np.full(k, half)])
    scale = np.concatenate([np.linspace(0, 1, k, endpoint=False), np.ones(n_v - 2 * k),
                            np.linspace(1, 0, k + 1)[1:]])
    return np.stack([scale, z], axis=1)


@dataclass(frozen=True)
class Obstacle:
    """An ellipsoid (a sphere when all semi-axes are equal), or a box, half-space
    (``plane``), capsule or cylinder (:mod:`symbolic.shapes`), fixed or moving.

    Centre ``c(t) = center + velocity t`` [m]; orientation ``R(t) = Rz(spin t) R0``
    [rad/s] about the base z axis (DESIGN section 2), ``R0`` = ``rotation`` (identity by
    default; the shape's own frame in the base frame). ``kind`` ``"ellipsoid"`` keeps the
    paper's obstacle exactly (``semi_axes``); the other kinds take ``size``: a box its
    half-extents (3), a capsule or cylinder ``(radius, half_length)`` along its z axis,
    a plane nothing (the half-space below the xy plane of its frame, z its outward
    normal); their ``semi_axes`` are the half-sizes of the shape's bounding box in its
    frame (1 m for a plane), used only to draw a marker (:meth:`from_solid`).
    """

    name: str
    center: np.ndarray
    semi_axes: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    spin: float = 0.0
    kind: str = "ellipsoid"
    size: tuple = ()
    rotation: np.ndarray | None = None

    KINDS = ("ellipsoid", "box", "plane", "capsule", "cylinder")

    def __post_init__(self):
        for k in ("center", "semi_axes", "velocity"):
            v = np.asarray(getattr(self, k), float).reshape(-1)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"obstacle '{self.name}' field '{k}': expected 3 finite numbers")
            object.__setattr__(self, k, v)
        if np.any(self.semi_axes <= 0):
            raise ValueError(f"obstacle '{self.name}' field 'semi_axes': must be > 0")
        if not np.isfinite(self.spin):
            raise ValueError(f"obstacle '{self.name}' field 'spin': must be finite")
        object.__setattr__(self, "spin", float(self.spin))
        if self.kind not in self.KINDS:
            raise ValueError(f"obstacle '{self.name}' field 'kind': one of {', '.join(self.KINDS)}, "
                             f"got {self.kind!r}")
        if self.rotation is not None:
            R = np.asarray(self.rotation, float)
            if R.shape != (3, 3) or not np.all(np.isfinite(R)) or \
                    np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
                raise ValueError(f"obstacle '{self.name}' field 'rotation': expected a 3 x 3 "
                                 "rotation matrix")
            object.__setattr__(self, "rotation", None if np.array_equal(R, np.eye(3)) else R)
        object.__setattr__(self, "size", tuple(float(v) for v in np.asarray(self.size, float).reshape(-1)))
        try:
            self.solid  # noqa: B018 (validates the size of the kind)
        except ValueError as exc:
            raise ValueError(f"obstacle '{self.name}' field 'size': {exc}") from None

    @classmethod
    def from_solid(cls, name, kind: str, size, center, rotation=None, velocity=(0, 0, 0),
                   spin=0.0) -> "Obstacle":
        """A box, plane, capsule or cylinder (``size`` as the class docstring says)."""
        size = tuple(float(v) for v in np.asarray(size, float).reshape(-1))
        need = _SIZE_COUNT.get(kind)
        if need is not None and len(size) != need:
            raise ValueError(f"obstacle '{name}' field 'size': a {kind} takes {need} numbers, "
                             f"got {len(size)}")
        half = {"box": lambda: size, "plane": lambda: (1.0, 1.0, 1.0),
                "capsule": lambda: (size[0], size[0], size[1] + size[0]),
                "cylinder": lambda: (size[0], size[0], size[1])}
        if kind not in half:
            raise ValueError(f"obstacle '{name}' field 'kind': one of {', '.join(half)}, got {kind!r}")
        try:
            axes = np.asarray(half[kind](), float)
        except IndexError:
            raise ValueError(f"obstacle '{name}' field 'size': too few numbers for a {kind}") from None
        return cls(name, center, np.where(axes > 0, axes, 1.0), velocity, spin, kind, size, rotation)

    @property
    def solid(self):
        """The :mod:`symbolic.shapes` solid of a non-ellipsoid kind (None: an ellipsoid)."""
        from . import shapes
        k, s = self.kind, self.size
        if k == "ellipsoid":
            return None
        need = _SIZE_COUNT[k]
        if len(s) != need:
            raise ValueError(f"a {k} takes {need} numbers, got {len(s)}")
        return {"box": lambda: shapes.Box(s), "plane": lambda: shapes.Plane(),
                "capsule": lambda: shapes.Capsule(*s), "cylinder": lambda: shapes.Cylinder(*s)}[k]()

    MIN_SCALE = 0.1  # [m]: the smallest scale of a box, capsule or cylinder

    @property
    def scale(self) -> float:
        """The length [m] that turns r_e into metres (:func:`symbolic.obstacles.clearance`):
        an ellipsoid's smallest semi-axis; for the other kinds the deepest a point can be
        inside (a box's smallest half-extent, a capsule's radius, a cylinder's smaller of
        radius and half-length), but at least :data:`MIN_SCALE` (a 1 cm wall's r_e would
        otherwise change by 8,000 per metre: IPOPT's refinements of a bin cell then ended
        worse than their starts), and 1 m for a plane."""
        k, s = self.kind, self.size
        if k == "ellipsoid":
            return float(np.min(self.semi_axes))
        if k == "plane":
            return 1.0
        deepest = {"box": lambda: min(s), "capsule": lambda: s[0], "cylinder": lambda: min(s)}[k]()
        return max(deepest, self.MIN_SCALE)

    @property
    def is_sphere(self) -> bool:
        return self.kind == "ellipsoid" and bool(np.all(self.semi_axes == self.semi_axes[0]))

    def motion(self, t, cos=np.cos, sin=np.sin):
        """The pose at time(s) ``t`` [s] in parts, for numpy (a float or an array of times)
        or CasADi (an expression, with ``ca.cos``, ``ca.sin``): the centre's three
        components ``c(t) = center + velocity t`` [m], and the cosine and sine of the angle
        ``spin t`` of ``R(t) = Rz(spin t)``. :meth:`pose` in numpy;
        :func:`symbolic.obstacles.eccentricity` in either."""
        c = [self.center[k] + self.velocity[k] * t for k in range(3)]
        return c, cos(self.spin * t), sin(self.spin * t)

    def pose(self, t):
        """``(c(t), R(t))`` in numpy at time(s) ``t`` [s] (a float or an array of shape
        S): the centre (S + (3,)) [m] and the spin ``Rz(spin t)`` (S + (3, 3)), which
        turns the obstacle's body frame (its :meth:`surface` coordinates, ``R0``
        applied) into the base frame."""
        t = np.asarray(t, float)
        c, co, si = self.motion(t)
        R = np.zeros(t.shape + (3, 3))
        R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = co, -si, si, co, 1.0
        return np.stack(c, axis=-1), R

    def surface(self, n_u: int = 24, n_v: int = 12, plane_half: float = 0.6) -> np.ndarray:
        """A (3, n_v, n_u) grid [m] of the surface in the body frame (``R0`` applied;
        :meth:`pose` moves it), for drawing: an ellipsoid's meridians and parallels; a
        box, capsule or cylinder as rings around its z axis (a box's through its
        corners) from the bottom centre up the side to the top centre; a plane as a
        square of half-side ``plane_half`` in its xy plane."""
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n_u), np.linspace(0, np.pi, n_v))
        if self.kind == "ellipsoid":
            a = self.semi_axes
            return np.stack([a[0] * np.cos(u) * np.sin(v), a[1] * np.sin(u) * np.sin(v),
                             a[2] * np.cos(v)])
        if self.kind == "plane":
            x, y = np.meshgrid(np.linspace(-plane_half, plane_half, n_u),
                               np.linspace(-plane_half, plane_half, n_v))
            P = np.stack([x, y, np.zeros_like(x)])
        else:
            ring, rows = self._rings(n_u, n_v)
            P = np.stack([rows[:, :1] * ring[0][None, :], rows[:, :1] * ring[1][None, :],
                          np.broadcast_to(rows[:, 1:], (n_v, n_u))])
        return P if self.rotation is None else np.einsum("ij,jkl->ikl", self.rotation, P)

    def _rings(self, n_u: int, n_v: int):
        """(ring (2, n_u): the outline of the cross-section at scale 1, rows (n_v, 2):
        each row's scale of the ring and height z) of a box, capsule or cylinder."""
        if self.kind == "box":
            hx, hy, hz = self.size
            corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy], [hx, hy]])
            per = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(corners, axis=0), axis=1))])
            s = np.linspace(0.0, per[-1], n_u)
            for c in per[1:-1]:  # the corners on the ring: the nearest samples moved there
                s[int(np.argmin(np.abs(s - c)))] = c
            ring = np.stack([np.interp(s, per, corners[:, 0]), np.interp(s, per, corners[:, 1])])
            return ring, _cap_side_cap(n_v, hz)
        r, L = self.size
        ang = np.linspace(0, 2 * np.pi, n_u)
        ring = np.stack([r * np.cos(ang), r * np.sin(ang)])
        if self.kind == "cylinder":
            return ring, _cap_side_cap(n_v, L)
        phi = np.linspace(np.pi, 0.0, n_v)  # capsule: bottom pole, side, top pole
        z = r * np.cos(phi) + np.where(phi > np.pi / 2, -L, L)
        return ring, np.stack([np.sin(phi), z], axis=1)

    @classmethod
    def sphere(cls, name, center, radius, velocity=(0, 0, 0)):
        return cls(name, center, np.full(3, float(radius)), velocity)

    @classmethod
    def circumscribing_box(cls, name, lo, hi, shape="sphere", velocity=(0, 0, 0), spin=0.0):
        """Sphere (radius |h|) or axis-aligned ellipsoid (semi-axes sqrt(3) h) around the
        box with corners ``lo``, ``hi`` and half-extents ``h`` (DESIGN section 2)."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        h, c = (hi - lo) / 2, (hi + lo) / 2
        if shape == "sphere":
            axes = np.full(3, np.linalg.norm(h))
        else:
            axes = np.sqrt(3.0) * h
        return cls(name, c, axes, velocity, spin)


@dataclass(frozen=True)
class Gripper:
    """Two-finger parallel gripper on the flange (DESIGN section 5).

    Squeezing line = tool y axis, contact line = tool z axis. ``mu`` friction per
    finger, ``psi`` contact angles [rad], ``r_a``/``r_b`` distances of the contacts from
    the squeezing line [m] (eq. 26 only), ``f_min``/``f_max`` allowed finger force [N].
    ``planar``: the paper's planar grasp (friction carries ``|L_z|`` only) instead of
    the contacts' friction cone (``sqrt(L_x^2 + L_z^2)``, the default; see
    :mod:`symbolic.grasp` for why).
    """

    mu: tuple = (0.5, 0.5)
    psi: tuple = (0.0, 0.0)
    r_ab: tuple = (0.0, 0.0)
    f_min: float = 0.0
    f_max: float = 60.0
    planar: bool = False

    def __post_init__(self):
        if any(m <= 0 for m in self.mu):
            raise ValueError("gripper field 'mu': friction coefficients must be > 0")
        if not self.f_max > self.f_min:
            raise ValueError("gripper field 'f_max': must exceed f_min")


@dataclass(frozen=True)
class TrajectorySpec:
    """Cubic NURBS parameterisation and where it is evaluated (DESIGN sections 3-4).

    ``segments`` equal knot spans; ``weight_pattern`` repeated over the control points;
    ``t_bounds`` bounds on the duration T [s]. Evaluation (:mod:`symbolic.grid`):
    ``nodes`` Gauss-Lobatto nodes per span for the search (objective quadrature and
    constraint bounds), ``check_nodes`` evenly spaced nodes per span for the
    certification of reported motions.

    ``knots`` and ``weight_vector`` (optional, together): an explicit clamped knot vector
    on [0, 1] with ``segments`` non-empty spans and simple interior knots, and one weight
    per control point. The refinement's finer space (:func:`symbolic.trajectory.fine_task`)
    is the search's curve after knot insertion, whose weights follow no pattern.
    """

    segments: int = 8
    degree: int = 3
    weight_pattern: tuple = (1.0, 2.0, 2.0, 1.0)
    t_bounds: tuple = (3.0, 20.0)
    nodes: int = 6
    check_nodes: int = 65
    knots: tuple | None = None
    weight_vector: tuple | None = None

    def __post_init__(self):
        if self.degree != 3:
            raise ValueError("trajectory field 'degree': only cubic (3) trajectories are supported")
        if self.segments < 4:
            raise ValueError("trajectory field 'segments': must be >= 4")
        if self.nodes < 3:
            raise ValueError("trajectory field 'nodes': must be >= 3")
        if self.check_nodes < self.nodes:
            raise ValueError("trajectory field 'check_nodes': must be >= nodes")
        if any(w <= 0 for w in self.weight_pattern) or not self.weight_pattern:
            raise ValueError("trajectory field 'weights': must be positive")
        lo, hi = self.t_bounds
        if not (0 < lo < hi):
            raise ValueError("trajectory field 't_bounds': need 0 < T_min < T_max")
        if (self.knots is None) != (self.weight_vector is None):
            raise ValueError("trajectory fields 'knots' and 'weight_vector': give both or neither")
        if self.knots is not None:
            from .nurbs import _check_knots
            t, _, n_ctrl = _check_knots(self.knots, self.degree)
            if t[0] != 0.0 or t[-1] != 1.0:
                raise ValueError("trajectory field 'knots': must run from 0 to 1")
            inner = t[self.degree + 1:t.size - self.degree - 1]
            if np.unique(inner).size != inner.size or inner.size != self.segments - 1:
                raise ValueError(f"trajectory field 'knots': expected {self.segments - 1} simple "
                                 f"interior knots ({self.segments} spans), got {inner.size}")
            w = np.asarray(self.weight_vector, float)
            if w.shape != (n_ctrl,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
                raise ValueError(f"trajectory field 'weight_vector': expected {n_ctrl} finite "
                                 f"weights > 0")
            object.__setattr__(self, "knots", tuple(float(k) for k in t))
            object.__setattr__(self, "weight_vector", tuple(float(v) for v in w))

    @property
    def n_ctrl(self) -> int:
        return self.segments + self.degree

    @property
    def n_samples(self) -> int:
        """Points the search evaluates per trajectory (``segments * nodes``)."""
        return self.segments * self.nodes

    def weights(self) -> np.ndarray:
        if self.weight_vector is not None:
            return np.asarray(self.weight_vector, float)
        pat = np.asarray(self.weight_pattern, float)
        return np.resize(pat, self.n_ctrl)

    def knot_vector(self) -> np.ndarray:
        """The clamped knot vector: the explicit ``knots``, else ``segments`` equal spans."""
        if self.knots is not None:
            return np.asarray(self.knots, float)
        from .nurbs import clamped_uniform_knots
        return clamped_uniform_knots(self.segments, self.degree)


@dataclass(frozen=True)
class Task:
    """A point-to-point motion with payload, gripper and obstacles.

    ``start``/``goal`` joint angles (n,) [rad], within the joint ranges;
    ``payload_mass`` [kg] at ``payload_com`` (flange frame) [m]; ``tool_offset`` the tool
    centre point in the flange frame [m], checked against obstacles; ``collision_points``
    "tool" (the paper) or "arm" (tool plus points along every link, at most
    ``link_spacing`` [m] apart if given, else each link's ends and midpoint);
    ``tool_radius`` [m] a sphere about the tool point (the tool and the held object),
    ``link_radius`` [m] a capsule about every link, covered by the arm points' spheres
    (:func:`symbolic.obstacles.collision_spheres`); 0: points, as the paper's;
    ``collision_points`` "urdf": the tool and ``link_spheres``, ``(body k, centre in
    the frame of the link joint k turns, radius)`` (a URDF's ``<collision>`` shapes,
    :attr:`symbolic.urdf.UrdfChain.collision`).

    ``clearance``: None (the paper: obstacles enter only through the penalty z3), or
    pairs ``(obstacle name, margin)`` (or a dict): the clearance [m] every collision point
    must keep from that obstacle at every instant, a constraint of the search
    (``clear_<name>`` rows of ``g``, :func:`symbolic.model.constraint_names`), None for
    an obstacle that is exempt (the start or goal lies inside it;
    :func:`symbolic.preflight.clearance_margins`). A name the task has no obstacle of
    is unused (``replace(task, obstacles=())`` keeps no clearance rows).

    ``upright``: None, or ``(axis, max_tilt[, relative_to])``: a unit axis of the flange
    frame (e.g. a held cup's up direction) whose angle from the base frame's +z (up,
    against gravity; ``relative_to`` "vertical", the default) or from the load the
    fingers supply, ``m (a_G - g)`` (``"load"``: the gravity the payload feels, normal
    to a liquid's level surface) must stay at most ``max_tilt`` [rad, in (0, pi)] at
    every instant, a constraint of the search (the ``tilt`` row of ``g``,
    :func:`symbolic.model.constraint_names`). The axis is normalised here.

    ``guides``: a retreat from the start and an approach to the goal along straight
    lines (:class:`symbolic.guides.Guide`, at most one per end; the ``retreat`` and
    ``approach`` rows of ``g``). ``vias``: points passed on the way, in order
    (:class:`symbolic.vias.Via`; the ``via_<name>`` rows of ``g``).
    """

    robot: Robot
    start: np.ndarray
    goal: np.ndarray
    payload_mass: float = 1.0
    payload_com: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.1]))
    payload_in_dynamics: bool = True
    tool_offset: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.1]))
    gripper: Gripper = field(default_factory=Gripper)
    obstacles: tuple = ()
    trajectory: TrajectorySpec = field(default_factory=TrajectorySpec)
    collision_points: str = "tool"
    name: str = "task"
    clearance: tuple | None = None
    tool_radius: float = 0.0
    link_radius: float = 0.0
    link_spacing: float | None = None
    link_spheres: tuple = ()
    upright: tuple | None = None
    guides: tuple = ()
    vias: tuple = ()

    def __post_init__(self):
        for k in ("start", "goal", "payload_com", "tool_offset"):
            n = self.robot.n_joints if k in ("start", "goal") else 3
            v = np.asarray(getattr(self, k), float).reshape(-1)
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise ValueError(f"task field '{k}': expected {n} finite numbers")
            object.__setattr__(self, k, v)
        lo, hi = self.robot.q_lower, self.robot.q_upper
        for k in ("start", "goal"):
            v = getattr(self, k)
            bad = (v < lo) | (v > hi)
            if np.any(bad):
                j = int(np.argmax(bad))
                raise ValueError(f"task field '{k}[{j}]': {v[j]:.4g} rad is outside the joint "
                                 f"range [{lo[j]:.4g}, {hi[j]:.4g}] rad")
        if not (self.payload_mass > 0 and np.isfinite(self.payload_mass)):
            raise ValueError("task field 'payload_mass': must be > 0")
        if self.collision_points not in ("tool", "arm", "urdf"):
            raise ValueError("task field 'collision_points': 'tool', 'arm' or 'urdf'")
        try:
            sph = tuple((int(k), tuple(float(v) for v in c), float(r)) for k, c, r in self.link_spheres)
        except (TypeError, ValueError):
            sph = None
        if sph is None or any(not 0 <= k < self.robot.n_joints or len(c) != 3 or not r > 0
                              for k, c, r in sph):
            raise ValueError("task field 'link_spheres': (body 0..n-1, centre (3,), radius > 0) each")
        object.__setattr__(self, "link_spheres", sph)
        for k in ("tool_radius", "link_radius"):
            v = float(getattr(self, k))
            if not (v >= 0 and np.isfinite(v)):
                raise ValueError(f"task field '{k}': must be >= 0 [m]")
            object.__setattr__(self, k, v)
        if self.link_spacing is not None:
            v = float(self.link_spacing)
            if not (v > 0 and np.isfinite(v)):
                raise ValueError("task field 'link_spacing': must be > 0 [m]")
            object.__setattr__(self, "link_spacing", v)
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        if self.clearance is not None:
            try:
                c = tuple((str(k), None if m is None else float(m)) for k, m in
                          (self.clearance.items() if isinstance(self.clearance, dict) else self.clearance))
            except (TypeError, ValueError):
                c = None
            if c is None or len({k for k, _ in c}) != len(c) or any(
                    m is not None and not (m >= 0 and np.isfinite(m)) for _, m in c):
                raise ValueError("task field 'clearance': pairs (obstacle name, margin >= 0 [m] "
                                 "or None), one per name")
            object.__setattr__(self, "clearance", c)
        if self.upright is not None:
            object.__setattr__(self, "upright", upright_from(self.upright))
        from .guides import guide_from
        guides = tuple(guide_from(g) for g in self.guides)
        if len({g.end for g in guides}) != len(guides):
            raise ValueError("task field 'guides': at most one per end (a retreat, an approach)")
        object.__setattr__(self, "guides", tuple(sorted(guides, key=lambda g: g.end != "start")))
        from .vias import via_from
        vias = tuple(via_from(v) for v in self.vias)
        if len({v.name for v in vias}) != len(vias) or any(
                v.kind == "joint" and len(v.target) != self.robot.n_joints for v in vias):
            raise ValueError("task field 'vias': distinct names, a joint via with one angle per joint")
        object.__setattr__(self, "vias", vias)
        knots = self.trajectory.knot_vector()
        for g in self.guides:
            if not np.any(np.abs(knots - g.far_end) < 1e-9):
                raise ValueError(f"task field 'guides': the {g.name}'s window ({g.window:g} of the "
                                 "duration) must end at a knot of the trajectory")

    @property
    def n_tilt(self) -> int:
        """1 if the task keeps a flange axis upright (:attr:`upright`), else 0: the
        number of ``tilt`` rows of ``g``."""
        return 0 if self.upright is None else 1

    @property
    def clear_rows(self) -> tuple:
        """``(obstacle index, margin [m])`` of every obstacle whose clearance is a
        constraint (``clearance``), in the order of the ``clear_<name>`` rows of ``g``."""
        if self.clearance is None:
            return ()
        margins = dict(self.clearance)
        return tuple((o, margins[obs.name]) for o, obs in enumerate(self.obstacles)
                     if margins.get(obs.name) is not None)

    @property
    def dynamics_robot(self) -> Robot:
        """The robot whose last link carries the payload (if ``payload_in_dynamics``)."""
        if self.payload_in_dynamics:
            return self.robot.with_payload(self.payload_mass, self.payload_com)
        return self.robot


def paper_obstacles(moving_speed: float = 0.05, spin: float = 0.1) -> tuple:
    """Section 5's obstacles: prisms 1 and 2 circumscribed by spheres, the wall (prism 3)
    by an ellipsoid. The paper states prism 1 translates and prism 2 translates and
    rotates but gives no motion: we choose ``moving_speed`` [m/s] along -x for both and
    ``spin`` [rad/s] for prism 2 (its circumscribing sphere is unaffected by spin)."""
    return (
        Obstacle.circumscribing_box("prism1", (0.5, 1.0, 0.0), (1.0, 1.4, 1.0), "sphere",
                                    velocity=(-moving_speed, 0, 0)),
        Obstacle.circumscribing_box("prism2", (-0.8, -2.0, 0.0), (0.0, 1.0, 0.5), "sphere",
                                    velocity=(-moving_speed, 0, 0), spin=spin),
        Obstacle.circumscribing_box("wall", (-1.0, -2.0, 0.0), (-0.9, 2.0, 1.0), "ellipsoid"),
    )


def paper_task() -> Task:
    """The paper's section-5 task (DESIGN section 2): joint 3's "0.80 m"/"1.20 m" read as rad."""
    return Task(
        robot=puma560(),
        start=np.array([0.1745, 0.1745, 0.80, 0.0873, 0.1745, 0.1047]),
        goal=np.array([-1.745, 1.396, 1.20, -0.853, 1.078, -1.3894]),
        obstacles=paper_obstacles(),
        name="puma560_paper",
    )
