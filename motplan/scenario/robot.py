"""``[robot]``: a URDF, a resolved chain or a DH table / preset, with ``[robot.limits]``,
as a :class:`symbolic.robot.Robot` (the forms: :mod:`motplan.scenario`'s docstring)."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from symbolic.robot import GRAVITY, Robot, puma560_table
from symbolic.urdf import UrdfError, read_urdf

from ..errors import UserError
from ..record.task import _plain
from .tables import _build, _depth, _Table

PRESETS = {"puma560": puma560_table}  # name -> Robot.from_dh keywords (DH-frame inertials)
_DESCRIPTION = ("a", "alpha", "d", "theta", "mass", "com", "inertia", "motor_inertia", "fc", "fd")
_LIMITS = ("q_lower", "q_upper", "qd_max", "qdd_max", "jerk_max", "tau_max")  # Robot fields
_LIMIT_KEYS = ("q_max", "q_lower", "q_upper", "qd_max", "qdd_max", "jerk_max", "tau_max")  # tau: no _deg
_CHAIN_ARRAYS = ("origins", "axes", "tip", "mass", "com", "inertia", "motor_inertia", "fc", "fd")
_CHAIN = ("origins", "axes", "tip", "joint_names", "urdf_source")
_ROBOT_FORMS = {  # the [robot] keys of each way to describe the robot
    "dh": ("preset", "name", "gravity", "limits", *_DESCRIPTION),
    "urdf": ("urdf", "base_link", "tip_link", "attached", "locked", "name", "gravity", "limits",
             "motor_inertia", "fc", "fd"),
    "origins": ("name", "gravity", "limits", *_CHAIN_ARRAYS, "joint_names", "urdf_source",
                "collision_spheres"),
}
_ROBOT_KEYS = tuple(dict.fromkeys(k for keys in _ROBOT_FORMS.values() for k in keys))


def read_robot(t: _Table):
    """``[robot]``: a URDF (``urdf``), a resolved chain (``origins``, as the echo of a
    URDF robot writes it) or a DH table / preset (module docstring)."""
    urdf, chain = t.has("urdf"), t.has("origins")
    form = "urdf" if urdf else "origins" if chain else None
    for key in t.data:
        k = key[:-4] if key.endswith("_deg") and key[:-4] in t.angles else key
        if k not in _ROBOT_FORMS[form or "dh"]:
            why = (f"not used with robot.{form} (the chain comes from it)" if form
                   else f"only used with robot.{'origins' if k in _CHAIN else 'urdf'}")
            raise UserError(t.file, t.sub(key), why)
    lim = t.table("limits", _LIMIT_KEYS, _LIMIT_KEYS[:-1])
    if urdf:
        robot, raw = _robot_urdf(t, lim)
    elif chain:
        robot, raw = _robot_chain(t, lim)
    else:
        robot, raw = _robot_dh(t, lim)
    raw["limits"] = {k: getattr(robot, k).tolist() for k in _LIMITS}
    return robot, raw


def _name(t: _Table, default: str) -> str:
    name = t.text("name", default)
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise t.error("name", f'"{name}" is not usable as a C identifier '
                              "(letters, digits, _), which the generated code needs")
    return name


def _one_range_form(lim: _Table):
    if lim.has("q_max") and (lim.has("q_lower") or lim.has("q_upper")):
        k = "q_lower" if lim.has("q_lower") else "q_upper"
        k = k + "_deg" if k + "_deg" in lim.data else k
        raise UserError(lim.file, lim.sub(k), "give either q_max or q_lower and q_upper")


def _limit_values(lim: _Table, n: int, base: dict, hint: str) -> tuple[dict, dict]:
    """Limits as Robot fields (``q_max`` -> the symmetric range), given over ``base``
    (values in rad; a missing key without a base value is an error), and the field ->
    dotted key map for error messages."""
    _one_range_form(lim)
    vals = {k: lim.array(k, (n,), **({"gt": 0.0} if k != "q_lower" and k != "q_upper" else {}))
            for k in _LIMIT_KEYS if lim.has(k)}
    keys = {k: lim.used.get(k, lim.sub(k)) for k in _LIMIT_KEYS}
    if "q_max" in vals:
        q = vals.pop("q_max")
        vals["q_lower"], vals["q_upper"] = -q, q
        keys["q_lower"] = keys["q_upper"] = keys["q_max"]
    for k in _LIMITS:
        if k not in vals:
            if k not in base:
                key = "q_max" if k in ("q_lower", "q_upper") else k
                raise UserError(lim.file, lim.sub(key), "required key is missing" + hint)
            vals[k] = np.asarray(base[k], float)
    return vals, keys


def _robot_dh(t: _Table, lim: _Table):
    preset = t.text("preset", None, tuple(PRESETS))
    if preset is None and not any(t.has(k) for k in _DESCRIPTION):
        preset = "puma560"  # no description at all: the paper's robot (with any overrides)
    base = PRESETS[preset]() if preset else {}
    if "q_max" in base:
        q = np.asarray(base.pop("q_max"), float)
        base["q_lower"], base["q_upper"] = (-q).tolist(), q.tolist()
    hint = " for a robot without a preset (or set robot.preset)"
    n = len(t.array("a", (None,))) if t.has("a") else len(base["a"]) if base else 6
    vals = {}
    for k in _DESCRIPTION:
        shape, checks = ((n,), {"ge": 0.0}) if k in ("mass", "motor_inertia", "fc", "fd") else ((n,), {})
        if k == "com":
            shape = (n, 3)
        if k == "inertia":  # principal moments (n x 3) or full tensors (n x 3 x 3)
            shape = (n, 3, 3) if t.has(k) and _depth(t.data[k]) >= 3 else (n, 3)
        if not t.has(k) and preset is None:
            raise UserError(t.file, t.sub(k), "required key is missing" + hint)
        vals[k] = t.array(k, shape, **checks) if t.has(k) else np.array(base[k], float)
    if vals["inertia"].ndim == 2:
        vals["inertia"] = np.array([np.diag(r) for r in vals["inertia"]])
    limits, lkeys = _limit_values(lim, n, base, hint)
    gravity = t.number("gravity", base.get("gravity", GRAVITY), ge=0.0)
    name = _name(t, preset or "custom")
    keys = {**{k: t.used.get(k, t.sub(k)) for k in _DESCRIPTION + ("gravity", "name")}, **lkeys}
    robot = _build(Robot.from_dh, t.file, keys, "robot", name,
                   *(vals.pop(k) for k in ("a", "alpha", "d", "theta")),
                   gravity=gravity, **vals, **limits)
    raw = {**({"preset": preset} if preset else {}), "name": name,
           **{k: v.tolist() for k, v in robot.dh.items()},
           **{k: _plain(vals[k]) for k in _DESCRIPTION if k in vals}, "gravity": gravity}
    return robot, raw


def _robot_urdf(t: _Table, lim: _Table):
    rel = t.text("urdf")
    path = Path(rel) if t.file.startswith("<") else Path(t.file).parent / rel
    base_link, tip_link = t.text("base_link", None), t.text("tip_link", None)
    attached = t.flag("attached", True)
    locked = _locked(t) if t.has("locked") else {}
    try:
        chain = read_urdf(path, base_link, tip_link, attached=attached, locked=locked)
    except UrdfError as exc:
        el = exc.element or ""
        key = (f"robot.locked.{el.split(chr(34))[1]}" if el.startswith("locked joint") else
               next((f"robot.{k}" for k in ("base_link", "tip_link") if el.startswith(k)),
                    t.used.get("urdf", t.sub("urdf"))))
        raise UserError(t.file, key, str(exc)) from None
    n = chain.n_joints
    missing = [k for k in ("qdd_max", "jerk_max") if not lim.has(k)]
    if missing:
        raise UserError(t.file, lim.sub(missing[0]),
                        "required key is missing: a URDF has no acceleration or jerk limits "
                        "(give qdd_max and jerk_max, in rad/s^2 and rad/s^3, or with _deg)")
    _one_range_form(lim)
    over = {k: t.array(k, (n,), ge=0.0) for k in ("motor_inertia", "fc", "fd") if t.has(k)}
    keys = {k: t.used.get(k, t.sub(k)) for k in ("motor_inertia", "fc", "fd", "gravity", "name")}
    lvals = {k: lim.array(k, (n,), **({} if k in ("q_lower", "q_upper") else {"gt": 0.0}))
             for k in _LIMIT_KEYS if lim.has(k)}
    lkeys = {k: lim.used.get(k, lim.sub(k)) for k in _LIMIT_KEYS}
    if "q_max" in lvals:
        lkeys["q_lower"] = lkeys["q_upper"] = lkeys["q_max"]
    gravity = t.number("gravity", GRAVITY, ge=0.0)
    name = _name(t, chain.name)
    try:
        robot = _build(chain.robot, t.file, {**keys, **lkeys}, "robot",
                       gravity=gravity, name=name, **over, **lvals)
    except UrdfError as exc:  # a value the URDF lacks and no override gives
        raise UserError(t.file, t.used.get("urdf", t.sub("urdf")), str(exc)) from None
    raw = {"name": name, "gravity": gravity, "joint_names": list(robot.joint_names),
           **{k: getattr(robot, k).tolist() for k in _CHAIN_ARRAYS},
           "urdf_source": {"path": str(Path(path).resolve()), "base_link": chain.base_link,
                           "tip_link": chain.tip_link,
                           # what the chain's last bodies carry (the arrays above hold it)
                           **({"attached": ", ".join(chain.attached),
                               "locked": ", ".join(f"{j} = {q:g}" for j, q in chain.locked)}
                              if chain.attached else {}),
                           **({"collision_meshes": ", ".join(chain.collision_meshes)}
                              if chain.collision_meshes else {})}}
    if chain.collision:  # the <collision> shapes as spheres: [body, x, y, z, radius]
        raw["collision_spheres"] = [[int(k), *map(float, c), float(r)] for k, c, r in chain.collision]
    return robot, raw


def _locked(t: _Table) -> dict:
    """``[robot] locked``: ``{joint name: position}`` (rad, or m for a prismatic joint)."""
    v = t.data["locked"]
    if not isinstance(v, dict):
        raise t.error("locked", "expected a table of joint names and positions "
                                "(locked = { finger_joint = 0.02 })")
    out = {}
    for name, q in v.items():
        if isinstance(q, bool) or not isinstance(q, (int, float)) or not np.isfinite(q):
            raise UserError(t.file, f"{t.sub('locked')}.{name}", f"expected a number (rad, or m "
                                                                 f"for a prismatic joint), got {q!r}")
        out[name] = float(q)
    return out


def _robot_chain(t: _Table, lim: _Table):
    origins = t.array("origins", (None, 4, 4))
    n = len(origins)
    vals = {"origins": origins, "axes": t.array("axes", (n, 3)), "tip": t.array("tip", (4, 4)),
            "mass": t.array("mass", (n,), ge=0.0), "com": t.array("com", (n, 3)),
            "inertia": t.array("inertia", (n, 3, 3) if _depth(t.data.get("inertia")) >= 3 else (n, 3))}
    for k in ("motor_inertia", "fc", "fd"):
        vals[k] = t.array(k, (n,), np.zeros(n), ge=0.0)
    names = t.data.get("joint_names", [f"joint{i + 1}" for i in range(n)])
    if not (isinstance(names, (list, tuple)) and len(names) == n
            and all(isinstance(x, str) and x for x in names)):
        raise t.error("joint_names", f"expected an array of {n} non-empty strings")
    src = t.data.get("urdf_source")
    if src is not None and not (isinstance(src, dict) and all(isinstance(v, str) for v in src.values())):
        raise t.error("urdf_source", "expected a table of strings (where the chain was read from)")
    limits, lkeys = _limit_values(lim, n, {}, " for a robot given by its chain")
    gravity = t.number("gravity", GRAVITY, ge=0.0)
    name = _name(t, "custom")
    keys = {**{k: t.used.get(k, t.sub(k)) for k in (*_CHAIN_ARRAYS, "gravity", "name")}, **lkeys}
    robot = _build(Robot, t.file, keys, "robot", name=name, gravity=gravity,
                   joint_names=tuple(names), **vals, **limits)
    raw = {"name": name, "gravity": gravity, "joint_names": list(robot.joint_names),
           **{k: getattr(robot, k).tolist() for k in _CHAIN_ARRAYS},
           **({"urdf_source": dict(src)} if src is not None else {})}
    if t.has("collision_spheres"):
        sp = t.array("collision_spheres", (None, 5))
        if np.any(sp[:, 0] != np.round(sp[:, 0])) or np.any((sp[:, 0] < 0) | (sp[:, 0] >= n)) \
                or np.any(sp[:, 4] <= 0):
            raise t.error("collision_spheres", f"rows [body 0..{n - 1}, x, y, z, radius > 0]")
        raw["collision_spheres"] = [[int(r[0]), *map(float, r[1:])] for r in sp]
    return robot, raw
