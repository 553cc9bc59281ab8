"""A robot chain from a URDF file (standard library XML parser; xacro is not supported).

:func:`read_urdf` parses the file and extracts the chain from ``base_link`` to
``tip_link`` as a :class:`UrdfChain` (what the URDF says, with NaN where it is silent);
:meth:`UrdfChain.robot` adds what a URDF never holds (acceleration and jerk limits) and
any overrides and builds the :class:`symbolic.robot.Robot`; :func:`load_urdf` does both.

Rules:

- The chain is the path of joints from ``base_link`` (default: the root link) to
  ``tip_link`` (default: the only leaf below the base; required when there are more).
  Revolute and continuous joints move; fixed joints are merged; any other joint type
  on the path (prismatic, floating, planar) is an error, as is a ``<mimic>`` joint.
- Each moving joint's child link, together with every link hung on it by fixed joints,
  is one rigid body: the inertials are combined by the parallel-axis theorem in the
  child link's frame. The child link of a moving joint must have an ``<inertial>``
  (an error names it otherwise); a link attached by fixed joints without one is a
  massless frame (tool0, flange frames), as the URDF specification defines.
- Bodies off the chain (``attached=True``, the default): every link hung on a moving
  link of the chain (a gripper body on the flange, below the tip link or beside it,
  a sensor, a gripper's fingers) moves with it and is merged into its body as a fixed
  link is. A moving joint on the way (a finger's revolute or prismatic joint) is
  *locked* at ``locked[name]`` (rad or m), by default at 0 (pinocchio's neutral
  position) or, when 0 is outside its range, the nearest end of the range; a
  ``<mimic>`` joint follows the joint it names (``multiplier * q + offset``).
  ``floating`` and ``planar`` joints are free bodies, not attached. ``tip_link`` still
  names the tool frame. With ``attached=False`` the chain carries only the links on
  its path and those hung on them by fixed joints before the tip (the model before
  issue 24: a 0.53 kg gripper on a small arm's flange then changed its torques by
  5.4 N m, uncounted).
- ``<collision>`` (``collision``): each moving body's spheres as they are, its
  cylinders and boxes covered by spheres along their axis (a box's longest; the
  cross-section's half-diagonal as the radius; :func:`symbolic.urdf_reader.
  segment_spheres`), in the body's frame. Meshes are not read (``collision_meshes``
  names their links).
- Ignored: the links before the first moving joint (they do not move).
- Joint origins: ``<origin xyz rpy>``, rpy fixed-axis roll-pitch-yaw,
  ``R = Rz(yaw) Ry(pitch) Rx(roll)``; axes normalised (default x); inertials rotated
  from ``<inertial><origin>`` into the link frame. An rpy angle within 1e-9 rad of a
  multiple of pi/2 is read as that multiple (``1.57079632679`` is pi/2 to the file's
  11 decimals), and the sines and cosines are snapped (DESIGN section 8), so the
  generated code drops the dead terms.
- Limits: ``<limit lower upper velocity effort>`` give ``q_lower``, ``q_upper``,
  ``qd_max``, ``tau_max``. A continuous joint has no range in a URDF: it gets
  ``[-pi, pi]`` (one full turn, every orientation once), unless overridden.
  ``<dynamics friction damping>`` give the Coulomb and viscous friction ``fc``, ``fd``
  (absent: 0). Rotor inertia is 0 unless given. Acceleration and jerk limits must be
  given (:meth:`UrdfChain.robot`).

Every problem with the file raises :class:`UrdfError` naming the file and the element.
The tree itself is read by :mod:`symbolic.urdf_reader`.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .robot import GRAVITY, Robot, symmetric_range

MOVING = ("revolute", "continuous")
_XACRO = re.compile(r"\{https?://(www\.)?(ros\.org/wiki|wiki\.ros\.org)/xacro\}")
_EXPAND = "xacro is not supported: expand the file first (xacro robot.urdf.xacro > robot.urdf)"


class UrdfError(ValueError):
    """A URDF that cannot be used; ``str`` is ``"{file}: {element}: {reason}"``.

    Attributes ``file``, ``element`` (e.g. ``joint "elbow"``, or None) and ``reason``.
    """

    def __init__(self, file, element: str | None, reason: str):
        super().__init__(file, element, reason)
        self.file, self.element, self.reason = str(file), element, reason

    def __str__(self) -> str:
        return ": ".join(p for p in (self.file, self.element, self.reason) if p)


@dataclass(frozen=True, eq=False)
class UrdfChain:
    """The chain read from a URDF, before the limits a URDF lacks are added.

    Arrays as in :class:`symbolic.robot.Robot` (n joints); ``q_lower``, ``q_upper``,
    ``qd_max`` and ``tau_max`` are NaN where the URDF gives no value; ``continuous``
    marks the continuous joints (range ``[-pi, pi]`` unless overridden).
    """

    file: str
    name: str
    base_link: str
    tip_link: str
    joint_names: tuple
    continuous: tuple
    origins: np.ndarray
    axes: np.ndarray
    tip: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    qd_max: np.ndarray
    tau_max: np.ndarray
    fc: np.ndarray
    fd: np.ndarray
    attached: tuple = ()  # links off the chain merged into its bodies (module docstring)
    locked: tuple = ()    # (joint name, position) of each moving joint locked to attach them
    collision: tuple = ()  # (body, centre in its frame, radius) covering the <collision> shapes
    collision_meshes: tuple = ()  # the links whose <collision> is a mesh (not read)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def robot(self, *, qdd_max=None, jerk_max=None, q_lower=None, q_upper=None, q_max=None,
              qd_max=None, tau_max=None, motor_inertia=None, fc=None, fd=None,
              gravity: float = GRAVITY, name: str | None = None) -> Robot:
        """The :class:`Robot`, with the limits a URDF lacks and any overrides.

        Parameters
        ----------
        qdd_max, jerk_max : float or array_like (n,)
            Acceleration [rad/s^2] and jerk [rad/s^3] limits: required (a URDF has none).
        q_lower, q_upper, q_max, qd_max, tau_max, motor_inertia, fc, fd : optional
            Override the URDF's values (``q_max``: the symmetric range ``[-q_max, q_max]``,
            instead of ``q_lower``/``q_upper``); ``motor_inertia`` defaults to 0.
        gravity : float
            [m/s^2] along -z of the base link's frame.
        name : str, optional
            Default: the URDF's robot name.

        Raises
        ------
        ValueError
            ``qdd_max``/``jerk_max`` missing (the message names them); any value the
            URDF lacks and no override supplies is a :class:`UrdfError` naming the joint.
        """
        missing = [k for k, v in (("qdd_max", qdd_max), ("jerk_max", jerk_max)) if v is None]
        if missing:
            raise ValueError(f"{self.file}: a URDF has no acceleration or jerk limits: "
                             f"give {' and '.join(missing)}")
        n = self.n_joints
        if q_max is not None:
            q_lower, q_upper = symmetric_range(q_lower, q_upper, q_max, n)
        vals = {}
        for key, given, attr in (("q_lower", q_lower, "lower"), ("q_upper", q_upper, "upper"),
                                 ("qd_max", qd_max, "velocity"), ("tau_max", tau_max, "effort")):
            if given is not None:
                vals[key] = np.broadcast_to(np.asarray(given, dtype=float), (n,)).copy()
                continue
            v = getattr(self, key)
            for j in range(n):
                where = f'joint "{self.joint_names[j]}"'
                if np.isnan(v[j]):
                    raise UrdfError(self.file, where, f'<limit> gives no {attr}; set {key}')
                if key in ("qd_max", "tau_max") and v[j] <= 0:
                    raise UrdfError(self.file, where, f'<limit {attr}="{v[j]:g}">: must be > 0 '
                                                      f"(or set {key})")
            vals[key] = v
        bad = vals["q_upper"] <= vals["q_lower"]
        if np.any(bad) and q_lower is None and q_upper is None:
            j = int(np.argmax(bad))
            raise UrdfError(self.file, f'joint "{self.joint_names[j]}"',
                            f'<limit lower="{vals["q_lower"][j]:g}" upper="{vals["q_upper"][j]:g}">: '
                            "an empty range (or set q_lower/q_upper)")
        zeros = np.zeros(n)
        return Robot(name=self.name if name is None else name, origins=self.origins,
                     axes=self.axes, tip=self.tip, mass=self.mass, com=self.com,
                     inertia=self.inertia,
                     motor_inertia=zeros if motor_inertia is None else motor_inertia,
                     fc=self.fc if fc is None else fc, fd=self.fd if fd is None else fd,
                     qdd_max=qdd_max, jerk_max=jerk_max, gravity=gravity,
                     joint_names=self.joint_names, **vals)


def load_urdf(path, base_link: str | None = None, tip_link: str | None = None, *,
              attached: bool = True, locked: dict | None = None, **limits) -> Robot:
    """The :class:`Robot` of the chain ``base_link`` -> ``tip_link`` of a URDF file.

    ``attached``, ``locked``: see :func:`read_urdf`. ``limits`` are the keyword arguments
    of :meth:`UrdfChain.robot`: ``qdd_max`` and ``jerk_max`` are required, the others
    override the URDF (module docstring).
    """
    return read_urdf(path, base_link, tip_link, attached=attached, locked=locked).robot(**limits)


# ---------------------------------------------------------------------- reading
def read_urdf(path, base_link: str | None = None, tip_link: str | None = None, *,
              attached: bool = True, locked: dict | None = None) -> UrdfChain:
    """Parse a URDF file and extract the chain from ``base_link`` to ``tip_link``.

    ``attached``: merge the bodies off the chain into the links that carry them (module
    docstring); ``locked``: ``{joint name: position}`` of moving joints off the chain
    (rad, or m for a prismatic joint), each within its range; a name that is no such
    joint is an error."""
    file = str(path)
    p = Path(path)
    if p.name.endswith(".xacro"):
        raise UrdfError(file, None, _EXPAND)
    try:
        text = p.read_bytes()
    except FileNotFoundError:
        raise UrdfError(file, None, "no such file") from None
    except OSError as exc:
        raise UrdfError(file, None, f"cannot read the file ({exc.strerror or exc})") from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line = exc.position[0] if getattr(exc, "position", None) else None
        why = str(exc)
        if b"xacro:" in text and "unbound prefix" in why:
            raise UrdfError(file, None, _EXPAND) from None
        raise UrdfError(file, f"line {line}" if line else None, f"malformed XML ({why})") from None
    from .urdf_reader import _Reader
    return _Reader(file, root).chain(base_link, tip_link, attached, dict(locked or {}))
