"""The URDF tree reader behind :func:`symbolic.urdf.read_urdf`: the XML checks, the path
from the base link to the tip link, the rigid bodies (fixed links merged, bodies off the
chain attached, joints locked) and the inertials combined. The rules are
:mod:`symbolic.urdf`'s docstring."""
from __future__ import annotations

import difflib
import math
import re
import xml.etree.ElementTree as ET

import numpy as np

from .robot import rot_x, rot_y, rot_z, snap, transform
from .urdf import _EXPAND, _XACRO, MOVING, UrdfChain, UrdfError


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

    def _axis(self, el, where) -> np.ndarray:
        """The unit ``<axis xyz>`` of joint element ``el`` (default x)."""
        axis = self._numbers(el.find("axis"), "xyz", 3, where + " <axis>", (1.0, 0.0, 0.0))
        norm = np.linalg.norm(axis)
        if norm < 1e-12:
            raise UrdfError(self.file, where + " <axis>", "zero vector")
        return axis / norm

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
    def chain(self, base: str | None, tip: str | None, attached: bool = True,
              locked: dict | None = None) -> UrdfChain:
        self.attached, self.lock_given = attached, dict(locked or {})
        self.locked, self.merged = {}, []  # what attaching did: joint -> position; links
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
        self._geom = []  # (body, link, pose in the body frame) of every link of a body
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
                # without attached, nothing below the tip is part of the chain
                stop = child == tip and not attached
                self._body = k
                bodies[k] += self._rigid_links(child, X, on_path, expand=not stop,
                                               beyond=child == tip)
        for name in self.lock_given:
            if name not in self.locked:
                why = ("is on the chain: it moves" if name in moving else
                       "is not a moving joint hung on the chain" if name in self.joints else
                       "no such joint" + self._hint(name, self.joints))
                raise UrdfError(self.file, f'locked joint "{name}"', why)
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
            axes[i] = snap(self._axis(el, where))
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
                         inertia=inertia, fc=fc, fd=fd, attached=tuple(self.merged),
                         locked=tuple(self.locked.items()), **self._collision(), **lim)

    def _collision(self) -> dict:
        """``collision`` (spheres ``(body, centre in the body frame, radius)`` covering the
        ``<collision>`` spheres, cylinders and boxes of every body's links) and
        ``collision_meshes`` (the links whose ``<collision>`` is a mesh, not read)."""
        spheres, meshes = [], []
        for k, link, X in self._geom:
            for col in self.links[link].findall("collision"):
                where = f'link "{link}" <collision>'
                T = X @ self._origin(col, where)
                geo = col.find("geometry")
                shape = None if geo is None or len(geo) == 0 else geo[0]
                if shape is None:
                    raise UrdfError(self.file, where, "has no <geometry> shape")
                if shape.tag == "mesh":
                    meshes.append(link)
                    continue
                if shape.tag == "sphere":
                    spheres.append((k, T[:3, 3].copy(), self._number(shape, "radius", where + " <sphere>")))
                    continue
                if shape.tag == "cylinder":
                    r, L = (self._number(shape, a, where + " <cylinder>") for a in ("radius", "length"))
                    axis = 2
                elif shape.tag == "box":
                    size = self._numbers(shape, "size", 3, where + " <box>")
                    axis = int(np.argmax(size))
                    r, L = float(np.hypot(*np.delete(size, axis)) / 2), float(size[axis])
                else:
                    raise UrdfError(self.file, where, f"<{shape.tag}> is not supported "
                                                      "(sphere, cylinder, box, mesh)")
                if not (r > 0 and L >= 0):
                    raise UrdfError(self.file, where + f" <{shape.tag}>", "sizes must be > 0")
                spheres += [(k, c, rad) for c, rad in segment_spheres(T, axis, L, r)]
        return {"collision": tuple(spheres), "collision_meshes": tuple(dict.fromkeys(meshes))}

    def _rigid_links(self, link: str, X: np.ndarray, on_path: set, expand: bool,
                     beyond: bool = False) -> list:
        """``(inertial, X)`` of ``link`` (pose ``X`` in the body frame) and of the links
        hung on it off the chain's path: by fixed joints, and with ``attached`` by
        moving joints locked (:meth:`_lock`) and below the tip. ``beyond``: ``link`` is
        the tip or hangs past it or past a locked joint (what ``attached`` adds: its
        children are listed in ``self.merged``)."""
        out = [(self._inertial(link), X)]
        self._geom.append((self._body, link, X))
        if not expand:
            return out
        for j in self.children[link]:
            el = self.joints[j]
            kind = el.get("type")
            if j in on_path or kind in ("floating", "planar"):
                continue  # the path itself, or a free body
            if kind != "fixed" and not self.attached:
                continue  # a moving branch, ignored without attached
            child = self._attr(el, "child", "link")
            T = X @ self._origin(el, f'joint "{j}"')
            if kind != "fixed":
                T = T @ self._lock(j)
            extra = beyond or kind != "fixed"
            if extra:
                self.merged.append(child)
            out += self._rigid_links(child, T, on_path, True, extra)
        return out

    def _lock(self, j: str) -> np.ndarray:
        """The motion of moving joint ``j`` (off the chain) locked at its position
        (module docstring), as a 4x4 transform in the joint's frame."""
        el, where = self.joints[j], f'joint "{j}"'
        kind = el.get("type")
        if kind not in MOVING + ("prismatic",):
            raise UrdfError(self.file, where, f'type "{kind}" cannot be locked')
        axis = self._axis(el, where)
        limit = el.find("limit")
        lo = -math.inf if kind == "continuous" else self._number(limit, "lower", where + " <limit>", -math.inf)
        hi = math.inf if kind == "continuous" else self._number(limit, "upper", where + " <limit>", math.inf)
        mimic = el.find("mimic")
        if mimic is not None:
            ref = mimic.get("joint")
            if j in self.lock_given:
                raise UrdfError(self.file, f'locked joint "{j}"', f'follows joint "{ref}" '
                                                                 "(<mimic>): lock that one")
            if ref not in self.joints:
                raise UrdfError(self.file, where + " <mimic>", f'joint="{ref}": no such joint')
            if ref not in self.locked:
                self._lock(ref)  # (the joint it follows, locked first)
            q = (self._number(mimic, "multiplier", where + " <mimic>", 1.0) * self.locked[ref]
                 + self._number(mimic, "offset", where + " <mimic>", 0.0))
        elif j in self.lock_given:
            q = float(self.lock_given[j])
            if not (math.isfinite(q) and lo - 1e-12 <= q <= hi + 1e-12):
                raise UrdfError(self.file, f'locked joint "{j}"',
                                f"{q:g} is outside its range [{lo:g}, {hi:g}]")
        else:
            q = min(max(0.0, lo), hi)  # pinocchio's neutral 0, or the nearest end of the range
        self.locked[j] = float(q)
        if kind == "prismatic":
            return transform(np.eye(3), axis * q)
        return transform(snap(_axis_angle(axis, q)), np.zeros(3))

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

    def _hint(self, name, names=None):
        """`` (did you mean "x"?)`` for the closest of ``names`` (default: the links)."""
        close = difflib.get_close_matches(name, list(self.links if names is None else names), n=1)
        return f' (did you mean "{close[0]}"?)' if close else ""


def segment_spheres(T: np.ndarray, axis: int, length: float, r: float) -> list:
    """Spheres ``(centre, radius)`` covering the capsule of radius ``r`` about the
    segment of ``length`` along axis ``axis`` of the pose ``T``, centred at its origin
    (so a cylinder of that radius and length, and a box whose cross-section's
    half-diagonal is ``r``): ``m = max(1, ceil(length / r))`` equal pieces, a sphere
    at each of the ``m + 1`` ends, radius ``sqrt(r^2 + (piece / 2)^2)``."""
    m = max(1, math.ceil(length / r - 1e-9)) if length > 0 else 0
    piece = length / m if m else 0.0
    rad = math.hypot(r, piece / 2)
    e = T[:3, axis]
    return [(T[:3, 3] + e * (-length / 2 + j * piece), rad) for j in range(m + 1)]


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


def _axis_angle(axis: np.ndarray, q: float) -> np.ndarray:
    """The rotation by ``q`` [rad] about the unit vector ``axis`` (Rodrigues)."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(q) * K + (1.0 - math.cos(q)) * (K @ K)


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
