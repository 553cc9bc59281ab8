"""A motion's exchange record (docs/design.md section 3): duration, degree, knots,
weights and control points of the joints' NURBS, and its format check."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """``q(t) = C(t / T)``, ``C`` the NURBS of ``degree`` on ``knots`` with ``weights``
    (n_ctrl,) and ``control_points`` (n_ctrl, n_joints); ``duration`` T [s]."""

    duration: float
    degree: int
    knots: np.ndarray
    weights: np.ndarray
    control_points: np.ndarray

    @property
    def n_joints(self) -> int:
        return int(self.control_points.shape[1])

    def to_json(self) -> dict:
        """The record as written (:meth:`symbolic.trajectory.Parameterisation.to_record`'s form)."""
        return {"duration": float(self.duration), "degree": int(self.degree),
                "knots": [float(k) for k in self.knots],
                "weights": [float(w) for w in self.weights],
                "control_points": np.asarray(self.control_points).tolist()}

    @classmethod
    def from_json(cls, rec, where: str, key: str, n_joints: int | None = None) -> "Trajectory":
        """Parse and check a record; ``ValueError`` naming ``where`` (the file) and ``key``
        (its key in it, e.g. ``algorithms.nsga2.pick.trajectory``), the field inside the
        quotes: ``FILE: key 'KEY.control_points': reason``. ``n_joints``: the number of
        columns the control points must have; None accepts any number >= 1."""
        def at(field=None):
            return f"{where}: key '{key}.{field}'" if field else f"{where}: key '{key}'"

        if not isinstance(rec, dict):
            raise ValueError(f"{at()}: expected a trajectory record (object)")
        for k in ("duration", "degree", "knots", "weights", "control_points"):
            if k not in rec:
                raise ValueError(f"{at(k)}: missing")
        try:
            T = float(rec["duration"])
            p = int(rec["degree"])
            knots = np.asarray(rec["knots"], float)
            w = np.asarray(rec["weights"], float)
            V = np.asarray(rec["control_points"], float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{at()}: not numeric ({exc})") from None
        if not (math.isfinite(T) and T > 0):
            raise ValueError(f"{at('duration')}: must be finite and > 0, got {T}")
        n = "n_joints" if n_joints is None else int(n_joints)
        if V.ndim != 2 or V.shape[1] < 1 or (n_joints is not None and V.shape[1] != n_joints) \
                or not np.all(np.isfinite(V)):
            raise ValueError(f"{at('control_points')}: expected finite shape (n_ctrl, {n}), "
                             f"got {V.shape}")
        if knots.ndim != 1 or knots.size != V.shape[0] + p + 1:
            raise ValueError(f"{at('knots')}: expected n_ctrl + degree + 1 = "
                             f"{V.shape[0] + p + 1} values, got {knots.size}")
        if w.shape != (V.shape[0],) or np.any(w <= 0):
            raise ValueError(f"{at('weights')}: expected {V.shape[0]} positive values")
        return cls(T, p, knots, w, V)

    def check(self, where: str, key: str, n_joints: int) -> "Trajectory":
        """Self, if it has ``n_joints`` columns; the :meth:`from_json` error otherwise."""
        if self.n_joints != n_joints:
            raise ValueError(f"{where}: key '{key}.control_points': expected finite shape "
                             f"(n_ctrl, {n_joints}), got {self.control_points.shape}")
        return self
