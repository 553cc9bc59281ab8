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
- Ignored: everything below the tip link (grippers, sensors: model them as the
  payload), branches that leave the chain through a moving joint (a gripper's
  fingers) and the links before the first moving joint (they do not move).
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
"""
from __future__ import annotations

import difflib
import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .robot import GRAVITY, Robot, rot_x, rot_y, rot_z, snap, symmetric_range, transform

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


def load_urdf(path, base_link: str | None = None, tip_link: str | None = None, **limits) -> Robot:
    """The :class:`Robot` of the chain ``base_link`` -> ``tip_link`` of a URDF file.

    ``limits`` are the keyword arguments of :meth:`UrdfChain.robot`: ``qdd_max`` and
    ``jerk_max`` are required, the others override the URDF (module docstring).
    """
    return read_urdf(path, base_link, tip_link).robot(**limits)


# ---------------------------------------------------------------------- reading
def read_urdf(path, base_link: str | None = None, tip_link: str | None = None) -> UrdfChain:
    """Parse a URDF file and extract the chain from ``base_link`` to ``tip_link``."""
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
    return _Reader(file, root).chain(base_link, tip_link)


class _Reader:
    def __init__(self, file: str, root: ET.Element):
        self.file = file
        if _XACRO.match(root.tag) or root.tag != "robot":
            raise UrdfError(file, f"<{root.tag}>", "the root element must be <robot>")
        for el in root.iter():
            if _XACRO.match(el.tag):
                raise UrdfError(file, f"<xacro:{_XACRO.sub('', el.tag)}>", _EXPAND)
            for k, v in el.attrib.items():
                if "${" in v or "$(" in v:
                    raise UrdfError(file, f'<{el.tag} {k}="{v}">', _EXPAND)
        self.name = root.get("name", "robot")
        self.links, self.joints = {}, {}
        for el in root.findall("link"):
            name = self._name(el, "link")
            if name in self.links:
                raise UrdfError(file, f'link "{name}"', "defined twice")
            self.links[name] = el
        self.parent_of, self.children = {}, {name: [] for name in self.links}
        for el in root.findall("joint"):
            name = self._name(el, "joint")
            if name in self.joints:
                raise UrdfError(file, f'joint "{name}"', "defined twice")
            self.joints[name] = el
            parent, child = (self._link_ref(el, name, k) for k in ("parent", "child"))
            if child in self.parent_of:
                raise UrdfError(file, f'link "{child}"',
                                f'has two parents (joints "{self.parent_of[child]}" and "{name}"): '
                                "a closed loop; only trees of links are supported")
            if child == parent:
                raise UrdfError(file, f'joint "{name}"', f'connects link "{child}" to itself '
                                                         "(a closed loop)")
            self.parent_of[child] = name
            self.children[parent].append(name)
        for link in self.links:  # a cycle leaves every link in it with one parent, no root
            seen, cur = set(), link
            while cur in self.parent_of:
                if cur in seen:
                    raise UrdfError(file, f'link "{link}"', "lies on a closed loop of joints")
                seen.add(cur)
                cur = self._attr(self.joints[self.parent_of[cur]], "parent", "link")

    # ------------------------------------------------------------------ small parsers
    def _name(self, el, kind):
        name = el.get("name")
        if not name:
            raise UrdfError(self.file, f"<{kind}>", 'has no "name" attribute')
        return name

    def _attr(self, el, child, attr):
        sub = el.find(child)
        return None if sub is None else sub.get(attr)

    def _link_ref(self, el, joint, kind):
        link = self._attr(el, kind, "link")
        if link is None:
            raise UrdfError(self.file, f'joint "{joint}"', f'has no <{kind} link="...">')
        if link not in self.links:
            raise UrdfError(self.file, f'joint "{joint}"', f'<{kind} link="{link}">: no such link')
        return link

    def _numbers(self, el, attr, n, where, default=None) -> np.ndarray:
        raw = el.get(attr) if el is not None else None
        if raw is None:
            if default is None:
                raise UrdfError(self.file, where, f'has no "{attr}" attribute')
            return np.array(default, float)
        try:
            v = np.array([float(x) for x in raw.split()], float)
        except ValueError:
            v = np.array([])
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise UrdfError(self.file, where, f'{attr}="{raw}": expected {n} finite numbers')
        return v

    def _number(self, el, attr, where, default=math.nan) -> float:
        if el is None or el.get(attr) is None:
            return default
        return float(self._numbers(el, attr, 1, where)[0])

    def _origin(self, el, where) -> np.ndarray:
        """``<origin xyz rpy>`` of ``el`` as a 4x4 transform (identity when absent)."""
        o = el.find("origin")
        if o is None:
            return np.eye(4)
        xyz = self._numbers(o, "xyz", 3, f"{where} <origin>", (0.0, 0.0, 0.0))
        r, p, y = (_quarter_turns(a) for a in
                   self._numbers(o, "rpy", 3, f"{where} <origin>", (0.0, 0.0, 0.0)))
        R = snap(rot_z(y) @ rot_y(p) @ rot_x(r))  # fixed-axis roll, pitch, yaw
        return transform(R, xyz)

    def _inertial(self, link: str):
        """(mass, com (3,), inertia about the com (3, 3)) in the link frame, or None."""
        el = self.links[link].find("inertial")
        if el is None:
            return None
        where = f'link "{link}" <inertial>'
        m = self._number(el.find("mass"), "value", where + " <mass>")
        if not np.isfinite(m):
            raise UrdfError(self.file, where, 'has no <mass value="...">')
        if m < 0:
            raise UrdfError(self.file, where, f'<mass value="{m:g}">: must be >= 0')
        T = self._origin(el, where)
        I_el = el.find("inertia")
        if I_el is None:
            raise UrdfError(self.file, where, "has no <inertia>")
        c = {k: self._number(I_el, k, where + " <inertia>")
             for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        for k, v in c.items():
            if not np.isfinite(v):
                raise UrdfError(self.file, where + " <inertia>", f'has no "{k}" attribute')
        I = np.array([[c["ixx"], c["ixy"], c["ixz"]], [c["ixy"], c["iyy"], c["iyz"]],
                      [c["ixz"], c["iyz"], c["izz"]]])
        if np.linalg.eigvalsh(I).min() < -1e-12:
            raise UrdfError(self.file, where + " <inertia>", "not positive semi-definite")
        R = T[:3, :3]
        return m, T[:3, 3], R @ I @ R.T

    # ------------------------------------------------------------------ the chain
    def chain(self, base: str | None, tip: str | None) -> UrdfChain:
        base = self._pick_base(base)
        below = self._subtree(base)
        tip = self._pick_tip(base, tip, below)
        path = []  # joints from base to tip
        cur = tip
        while cur != base:
            j = self.parent_of[cur]
            path.append(j)
            cur = self._attr(self.joints[j], "parent", "link")
        path.reverse()
        moving = []
        for j in path:
            el = self.joints[j]
            kind = el.get("type")
            if kind in MOVING:
                if el.find("mimic") is not None:
                    raise UrdfError(self.file, f'joint "{j}"', "<mimic> joints are not supported "
                                                               "(each joint of the chain moves on its own)")
                moving.append(j)
            elif kind != "fixed":
                raise UrdfError(self.file, f'joint "{j}"', f'type "{kind}" is not supported '
                                                           "(revolute and continuous only)")
        if not moving:
            raise UrdfError(self.file, f'link "{tip}"', f'no revolute or continuous joint between '
                                                        f'base link "{base}" and tip link "{tip}"')
        n = len(moving)
        on_path = set(path)
        origins, bodies = [], []
        X = np.eye(4)  # from the current body's frame (or the base) to the current link
        k = -1
        for j in path:
            el = self.joints[j]
            T = self._origin(el, f'joint "{j}"')
            if j in moving:
                origins.append(X @ T)
                X = np.eye(4)
                k += 1
                bodies.append([])
            else:
                X = X @ T
            if k >= 0:
                child = self._attr(el, "child", "link")
                stop = child == tip  # nothing below the tip is part of the chain
                bodies[k] += self._rigid_links(child, X, on_path, expand=not stop)
        tip_T = X
        mass, com, inertia = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3, 3))
        for i, j in enumerate(moving):
            child = self._attr(self.joints[j], "child", "link")
            if self.links[child].find("inertial") is None:
                raise UrdfError(self.file, f'link "{child}"',
                                f'has no <inertial>: joint "{j}" moves it, so its mass and inertia '
                                'are needed (write <mass value="0"/> and a zero <inertia> for a '
                                "massless link)")
            mass[i], com[i], inertia[i] = _combine(bodies[i])
        lim = {k: np.full(n, math.nan) for k in ("q_lower", "q_upper", "qd_max", "tau_max")}
        fc, fd, continuous, axes = np.zeros(n), np.zeros(n), [], np.zeros((n, 3))
        for i, j in enumerate(moving):
            el, where = self.joints[j], f'joint "{j}"'
            axis = self._numbers(el.find("axis"), "xyz", 3, where + " <axis>", (1.0, 0.0, 0.0))
            norm = np.linalg.norm(axis)
            if norm < 1e-12:
                raise UrdfError(self.file, where + " <axis>", "zero vector")
            axes[i] = snap(axis / norm)
            limit = el.find("limit")
            cont = el.get("type") == "continuous"
            continuous.append(cont)
            if cont:
                lim["q_lower"][i], lim["q_upper"][i] = -math.pi, math.pi
            else:
                lim["q_lower"][i] = self._number(limit, "lower", where + " <limit>")
                lim["q_upper"][i] = self._number(limit, "upper", where + " <limit>")
            lim["qd_max"][i] = self._number(limit, "velocity", where + " <limit>")
            lim["tau_max"][i] = self._number(limit, "effort", where + " <limit>")
            dyn = el.find("dynamics")
            fc[i] = self._number(dyn, "friction", where + " <dynamics>", 0.0)
            fd[i] = self._number(dyn, "damping", where + " <dynamics>", 0.0)
            for key, v in (("friction", fc[i]), ("damping", fd[i])):
                if v < 0:
                    raise UrdfError(self.file, where + " <dynamics>", f'{key}="{v:g}": must be >= 0')
        return UrdfChain(file=self.file, name=_identifier(self.name), base_link=base, tip_link=tip,
                         joint_names=tuple(moving), continuous=tuple(continuous),
                         origins=np.array(origins), axes=axes, tip=tip_T, mass=mass, com=com,
                         inertia=inertia, fc=fc, fd=fd, **lim)

    def _rigid_links(self, link: str, X: np.ndarray, on_path: set, expand: bool) -> list:
        """``(inertial, X)`` of ``link`` (pose ``X`` in the body frame) and of the links
        hung on it by fixed joints off the chain's path (not past the tip)."""
        out = [(self._inertial(link), X)]
        if not expand:
            return out
        for j in self.children[link]:
            el = self.joints[j]
            if j in on_path or el.get("type") != "fixed":
                continue  # the path itself, or a moving branch (ignored)
            child = self._attr(el, "child", "link")
            out += self._rigid_links(child, X @ self._origin(el, f'joint "{j}"'), on_path, True)
        return out

    def _subtree(self, link: str) -> list:
        out, stack = [], [link]
        while stack:
            cur = stack.pop()
            out.append(cur)
            stack += [self._attr(self.joints[j], "child", "link") for j in self.children[cur]]
        return out

    def _pick_base(self, base):
        if base is not None:
            if base not in self.links:
                raise UrdfError(self.file, f'base_link "{base}"', "no such link" + self._hint(base))
            return base
        roots = [k for k in self.links if k not in self.parent_of]
        if len(roots) != 1:
            names = ", ".join(f'"{r}"' for r in roots) or "none"
            raise UrdfError(self.file, None, f"expected one root link, found {names}: give base_link")
        return roots[0]

    def _pick_tip(self, base, tip, below):
        if tip is not None:
            if tip not in self.links:
                raise UrdfError(self.file, f'tip_link "{tip}"', "no such link" + self._hint(tip))
            if tip not in below:
                raise UrdfError(self.file, f'tip_link "{tip}"', f'is not below base link "{base}"')
            return tip
        leaves = [k for k in below if not self.children[k]]
        if len(leaves) != 1:
            names = ", ".join(f'"{x}"' for x in sorted(leaves))
            raise UrdfError(self.file, None, f'more than one leaf link below "{base}" ({names}): '
                                             "give tip_link")
        return leaves[0]

    def _hint(self, name):
        close = difflib.get_close_matches(name, list(self.links), n=1)
        return f' (did you mean "{close[0]}"?)' if close else ""


def _combine(parts: list) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it of rigidly joined inertials, each given
    as ``((m, c, I) or None, X)`` with ``X`` the link's pose in the body frame."""
    items = []
    for inert, X in parts:
        if inert is None:
            continue  # a massless frame
        m, c, I = inert
        R = X[:3, :3]
        items.append((m, R @ c + X[:3, 3], R @ I @ R.T))
    if len(items) == 1:  # the common case: nothing to combine, keep the numbers exact
        return items[0]
    m = sum(it[0] for it in items)
    c = sum(it[0] * it[1] for it in items) / m if m > 0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for mk, ck, Ik in items:
        dv = ck - c
        inertia += Ik + mk * (dv @ dv * np.eye(3) - np.outer(dv, dv))
    return float(m), c, inertia


def _quarter_turns(angle: float) -> float:
    """``angle`` [rad], or the multiple of pi/2 it writes to 9 decimals or more.

    URDF files often spell pi/2 as 1.57079632679 (the UR5's): its cosine, 4.9e-12, is
    too far from 0 for the 1e-12 snap of the sines and cosines, and the generated code
    would carry the dead terms (measured on the UR5: 572 instead of 500 SX instructions
    for the torques, 279 instead of 253 for the manipulability).
    """
    k = round(angle / (math.pi / 2))
    return k * (math.pi / 2) if abs(angle - k * (math.pi / 2)) < 1e-9 else angle


def _identifier(name: str) -> str:
    """``name`` made a C identifier (the generated code is named after the robot)."""
    s = re.sub(r"\W", "_", name) or "robot"
    return "_" + s if s[0].isdigit() else s
