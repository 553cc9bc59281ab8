"""Reading one table of a scenario file: :class:`_Table` (the dotted key, unknown keys
rejected up front, ``k`` or ``k_deg``, typed getters that raise :class:`UserError` with
the file, the key and the reason), the array checks behind it, the mapping of a
:mod:`symbolic` dataclass's ``ValueError`` to the key the user wrote (:func:`_build`),
the retired keys, and the conversions of values for the echo (:func:`_floats`,
:func:`motplan.record.task._plain`)."""
from __future__ import annotations

import math
import numbers
import re

import numpy as np

from ..errors import UserError, did_you_mean, kind_of

_REQUIRED = object()


# ---------------------------------------------------------------------- reading tables
def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


class _Table:
    """One table being read: knows its dotted key, rejects unknown keys up front, and
    records which spelling (``k`` or ``k_deg``) each key was given in."""

    def __init__(self, data, key: str, file: str, allowed, angles=()):
        if not isinstance(data, dict):
            raise UserError(file, key or None, f"expected a table, got {kind_of(data)}")
        self.data, self.key, self.file = data, key, file
        self.angles = set(angles)
        names = list(dict.fromkeys([*allowed, *angles, *(a + "_deg" for a in angles)]))
        for k in data:
            if k not in names:
                raise UserError(file, self.sub(k), f"unknown key{did_you_mean(k, names)}")
        for a in angles:
            if a in data and a + "_deg" in data:
                raise UserError(file, self.sub(a + "_deg"), f"give either '{a}' or '{a}_deg', not both")
        self.used = {}

    def sub(self, k: str) -> str:
        return f"{self.key}.{k}" if self.key else k

    def error(self, k: str, reason: str) -> UserError:
        return UserError(self.file, self.used.get(k, self.sub(k)), reason)

    def has(self, k: str) -> bool:
        return k in self.data or (k in self.angles and k + "_deg" in self.data)

    def _get(self, k, default):
        """(value, dotted key, in degrees?) or None when absent and defaulted."""
        if k in self.angles and k + "_deg" in self.data:
            v, name, deg = self.data[k + "_deg"], k + "_deg", True
        elif k in self.data:
            v, name, deg = self.data[k], k, False
        else:
            if default is _REQUIRED:
                hint = f" (give '{k}' in rad or '{k}_deg' in degrees)" if k in self.angles else ""
                raise UserError(self.file, self.sub(k), f"required key is missing{hint}")
            return None
        self.used[k] = self.sub(name)
        if v is None and default is None:  # an explicit null for a nullable key (from JSON)
            return None
        return v, self.sub(name), deg

    def table(self, k, allowed, angles=()) -> "_Table":
        return _Table(self.data.get(k, {}), self.sub(k), self.file, allowed, angles)

    def number(self, k, default=_REQUIRED, *, gt=None, ge=None, le=None):
        got = self._get(k, default)
        if got is None:
            return default
        v, key, deg = got
        x = _scalar(v, key, self.file)
        x = math.radians(x) if deg else x
        _bounds(np.array([x]), key, self.file, gt, ge, le, deg, scalar=True)
        return x

    def integer(self, k, default=_REQUIRED, *, ge=None):
        got = self._get(k, default)
        if got is None:
            return default
        v, key, _ = got
        if not (isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))):
            raise UserError(self.file, key, f"expected an integer, got {kind_of(v)}")
        v = int(v)
        if ge is not None and v < ge:
            raise UserError(self.file, key, f"must be >= {ge}, got {v}")
        return v

    def flag(self, k, default=_REQUIRED) -> bool:
        got = self._get(k, default)
        if got is None:
            return default
        v, key, _ = got
        if not isinstance(v, (bool, np.bool_)):
            raise UserError(self.file, key, f"expected true or false, got {kind_of(v)}")
        return bool(v)

    def text(self, k, default=_REQUIRED, choices=None, allow_empty=False) -> str:
        got = self._get(k, default)
        if got is None:
            return default
        v, key, _ = got
        if not isinstance(v, str) or not (v.strip() or allow_empty):
            raise UserError(self.file, key, f"expected a non-empty string, got {kind_of(v)}")
        if choices is not None and v not in choices:
            opts = ", ".join(f'"{c}"' for c in choices)
            raise UserError(self.file, key, f'unknown value "{v}"{did_you_mean(v, choices)}; '
                                            f"expected one of {opts}")
        return v

    def array(self, k, shape, default=_REQUIRED, *, gt=None, ge=None, le=None) -> np.ndarray:
        got = self._get(k, default)
        if got is None:
            return None if default is None else np.array(default, float)
        v, key, deg = got
        x = _array(v, shape, key, self.file)
        x = np.radians(x) if deg else x
        _bounds(x, key, self.file, gt, ge, le, deg)
        return x


def _scalar(v, key, file) -> float:
    if not _is_number(v):
        raise UserError(file, key, f"expected a number, got {kind_of(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise UserError(file, key, f"must be finite, got {x}")
    return x


def _array(v, shape, key, file) -> np.ndarray:
    """Nested lists of the given shape (``None`` = any length >= 1) as a float array."""
    if not shape:
        return np.array(_scalar(v, key, file))
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if not isinstance(v, (list, tuple)):
        raise UserError(file, key, f"expected an array of {_count(shape)}, got {kind_of(v)}")
    n = shape[0]
    if (n is None and not v) or (n is not None and len(v) != n):
        raise UserError(file, key, f"expected an array of {_count(shape)}, got {len(v)} "
                                   f"entr{'y' if len(v) == 1 else 'ies'}")
    return np.array([_array(e, shape[1:], f"{key}[{i}]", file) for i, e in enumerate(v)], float)


def _depth(v) -> int:
    """Nesting depth of lists (0 for a scalar), following first elements."""
    if isinstance(v, np.ndarray):
        return v.ndim
    return 1 + _depth(v[0]) if isinstance(v, (list, tuple)) and v else int(isinstance(v, (list, tuple)))


def _count(shape) -> str:
    n = "one or more" if shape[0] is None else str(shape[0])
    if len(shape) == 1:
        return f"{n} numbers"
    return f"{n} rows of shape {'x'.join(str(s) for s in shape[1:])}"


def _bounds(x, key, file, gt, ge, le, deg, scalar=False):
    shown = np.degrees(x) if deg else x
    for op, lim, bad in (("> ", gt, None if gt is None else x <= gt),
                         (">= ", ge, None if ge is None else x < ge),
                         ("<= ", le, None if le is None else x > le)):
        if bad is not None and np.any(bad):
            idx = np.argwhere(bad)[0]
            at = key if scalar else key + "".join(f"[{i}]" for i in idx)
            raise UserError(file, at, f"must be {op}{lim:g}, got {shown[tuple(idx)]:.6g}")


# ---------------------------------------------------------------------- ValueError -> key
_FIELD = re.compile(r"^(\w+) fields? '(\w+)'(?:\[(\d+)\])?(?:/'\w+')?:\s*(.*)$")
_FIELD_IDX = re.compile(r"^(\w+) field '(\w+)\[(\d+)\]':\s*(.*)$")
_OBST = re.compile(r"^obstacle '.*' field '(\w+)':\s*(.*)$")


def _convert(exc: ValueError, file: str, keys: dict, prefix: str) -> UserError:
    """Map a ``ValueError`` of a :mod:`symbolic` dataclass (``"robot field 'mass[2]': ..."``)
    to a UserError at the dotted key the user wrote (``keys``: field -> dotted key)."""
    msg = str(exc)
    m = _FIELD_IDX.match(msg) or _OBST.match(msg) or _FIELD.match(msg)
    if m is None:
        return UserError(file, prefix or None, msg)
    groups = m.groups()
    if len(groups) == 2:  # obstacle
        field_, idx, reason = groups[0], None, groups[1]
    else:
        field_, idx, reason = groups[1], groups[2], groups[3]
    key = keys.get(field_, f"{prefix}.{field_}" if prefix else field_)
    return UserError(file, key + (f"[{idx}]" if idx is not None else ""), reason)


def _build(fn, file, keys, prefix, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except ValueError as exc:
        raise _convert(exc, file, keys, prefix) from None


# ---------------------------------------------------------------------- retired keys
RETIRED = {
    "trajectory": {
        "samples": "replaced by trajectory.nodes (Gauss-Lobatto nodes per knot span, default 6): "
                   "objectives are integrated span by span and every constraint is bounded "
                   "between the nodes, so a sample count no longer applies; remove the key",
        "integration": "no longer used: objectives are integrated by Gauss-Lobatto quadrature "
                       "in every knot span; remove the key"},
    "refine": {
        "feas_tol": "no longer used: a refined motion is accepted only when it is feasible at "
                    "every instant (motplan verify's dense check); remove the key"},
}


def _retired(data, file: str, table: str, keys: dict) -> None:
    """A key an earlier motplan accepted and this one does not: say what replaced it."""
    t = data.get(table) if isinstance(data, dict) else None
    if isinstance(t, dict):
        for k, why in keys.items():
            if k in t:
                raise UserError(file, f"{table}.{k}", why)


def _floats(x):
    """An array as a list of floats (``None`` stays ``None``)."""
    return None if x is None else [float(v) for v in np.ravel(x)]
