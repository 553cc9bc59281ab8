"""Per-axis scales for the figures' normalised objective axes (parallel coordinates,
picks): one huge value (z3 reaches 2.8e7 where most of a front sits near 7) must not
flatten every front on its axis.

:func:`axis_scale` picks, from the values drawn on one axis, the first that spreads
them (:func:`spread`: the 90th percentile at a quarter of the axis or more, the median
at a twentieth or more):

- ``linear``;
- ``log``, when every value is >= 0 and the positive ones span three decades or more
  (zeros are drawn at the bottom, with the smallest positive value);
- ``clip``: linear up to a quantile (the 90th, else the 80th ... 50th, a value of the
  data) that spreads the values below it, the values above drawn at the top;
- ``constant`` when all values are equal (drawn at the middle).

The axis label says which (:attr:`AxisScale.note`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BULK, MIN_SHARE = 0.9, 0.25       # the 90th percentile at >= 1/4 of the axis ...
MIDDLE, MIN_MIDDLE = 0.5, 0.05    # ... and the median at >= 1/20 of it
DECADES = 3.0                     # log only if the positive values span this many decades
CLIP_LEVELS = (0.9, 0.8, 0.7, 0.6, 0.5)


@dataclass(frozen=True)
class AxisScale:
    """Maps values to [0, 1]: ``kind`` in ``linear``, ``log``, ``clip``, ``constant``.

    ``lo``, ``hi``: the values' min and max; ``bottom``, ``top``: the values drawn at 0
    and 1 (for ``log`` the smallest positive value and ``hi``, for ``clip`` ``lo`` and
    the clip value); ``n_above``: values above ``top`` (``clip``); ``n_zero``: values
    at 0 drawn at the bottom (``log``).
    """

    kind: str
    lo: float
    hi: float
    bottom: float
    top: float
    n_above: int = 0
    n_zero: int = 0

    def __call__(self, v) -> np.ndarray:
        v = np.asarray(v, float)
        if self.kind == "constant":
            return np.full(v.shape, 0.5)
        if self.kind == "log":
            a, b = math.log10(self.bottom), math.log10(self.top)
            return (np.log10(np.maximum(v, self.bottom)) - a) / (b - a)
        return (np.minimum(v, self.top) - self.bottom) / (self.top - self.bottom)

    @property
    def note(self) -> str:
        """What the axis label says about the scale ('' for linear)."""
        if self.kind == "log":
            return "log scale" + (f"\n({self.n_zero} zeros at the bottom)" if self.n_zero else "")
        if self.kind == "clip":
            return f"clipped at {self.top:.3g}\n({self.n_above} above, drawn at the top)"
        if self.kind == "constant":
            return "(constant)"
        return ""

    def decades(self) -> list:
        """Powers of ten strictly inside a ``log`` axis (for tick marks)."""
        if self.kind != "log":
            return []
        a, b = math.log10(self.bottom), math.log10(self.top)
        return [10.0 ** k for k in range(math.floor(a) + 1, math.ceil(b)) if a < k < b]


def spread(v, lo: float, hi: float) -> bool:
    """Whether the values ``v`` spread over ``[lo, hi]`` (module docstring)."""
    span = hi - lo
    q90, q50 = np.quantile(v, [BULK, MIDDLE])
    return bool(span > 0 and q90 - lo >= MIN_SHARE * span and q50 - lo >= MIN_MIDDLE * span)


def axis_scale(values) -> AxisScale:
    """The scale of one axis for its finite ``values`` (module docstring)."""
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return AxisScale("constant", 0.0, 0.0, 0.0, 1.0)
    lo, hi = float(v.min()), float(v.max())
    if hi - lo <= 1e-12 * max(1.0, abs(hi)):
        return AxisScale("constant", lo, hi, lo, hi)
    if spread(v, lo, hi):
        return AxisScale("linear", lo, hi, lo, hi)
    pos = v[v > 0]
    if lo >= 0 and pos.size > 1:
        lp = np.log10(pos)
        if lp.max() - lp.min() >= DECADES and spread(lp, float(lp.min()), float(lp.max())):
            return AxisScale("log", lo, hi, float(pos.min()), hi, n_zero=int(np.sum(v == 0)))
    top = None
    for level in CLIP_LEVELS:
        q = float(np.quantile(v, level, method="lower"))
        if q > lo and spread(v[v <= q], lo, q):
            top = q
            break
    if top is None:  # nothing spreads: the 90th percentile, or the next value above lo
        q = float(np.quantile(v, BULK, method="lower"))
        top = q if q > lo else float(np.unique(v)[1])
    return AxisScale("clip", lo, hi, lo, top, n_above=int(np.sum(v > top)))
