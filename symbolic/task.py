"""The planning task as plain data: robot, motion, payload and gripper, obstacles.

Everything here is validated numbers; the scenario loader (``motplan.scenario``) turns
a TOML file into a :class:`Task`, and :func:`paper_task` is the paper's section-5 task.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .robot import Robot, puma560


@dataclass(frozen=True)
class Obstacle:
    """An ellipsoid (a sphere when all semi-axes are equal), fixed or moving.

    Centre ``c(t) = center + velocity t`` [m]; orientation ``R(t) = Rz(spin t)``
    [rad/s] about the base z axis (DESIGN section 2).
    """

    name: str
    center: np.ndarray
    semi_axes: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    spin: float = 0.0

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

    @property
    def is_sphere(self) -> bool:
        return bool(np.all(self.semi_axes == self.semi_axes[0]))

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
        S): the centre (S + (3,)) [m] and the orientation ``Rz(spin t)`` (S + (3, 3)),
        which turns the obstacle's body frame into the base frame."""
        t = np.asarray(t, float)
        c, co, si = self.motion(t)
        R = np.zeros(t.shape + (3, 3))
        R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = co, -si, si, co, 1.0
        return np.stack(c, axis=-1), R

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
    "tool" (the paper) or "arm" (tool plus points along every link).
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
        if self.collision_points not in ("tool", "arm"):
            raise ValueError("task field 'collision_points': 'tool' or 'arm'")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))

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
