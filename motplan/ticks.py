"""The controller's time grid and the number texts of ``motplan export``
(:mod:`motplan.export` says what the formats are).

The ticks ``t_k = k / rate``, ``k = 0..K``, uniform, in integer nanoseconds (ROS's
resolution; exact for every rate dividing 1 GHz, else each tick rounded to the nearest
nanosecond, never accumulated), K the first tick at or after the duration T (within
1e-9 of a tick counts as on it). Times are written with as many decimals as the tick
needs; numbers with at most ``digits`` significant digits, by default the 17 that
round-trip a float64, as the shortest text that reads back as that value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_DIGITS = 17  # significant digits that round-trip any float64


# ---------------------------------------------------------------------- time grid
@dataclass(frozen=True)
class Ticks:
    """The controller's ticks of a motion of ``duration`` T [s] (module docstring):
    ``ns`` (K + 1,) int64, the times from the start in nanoseconds, uniform; the last is
    the first tick at or after T. ``decimals``: how many the times are written with."""

    ns: np.ndarray
    decimals: int
    duration: float

    @property
    def t(self) -> np.ndarray:
        """The ticks [s] as float64 (each the float nearest its decimal text)."""
        return self.ns / 1e9

    @property
    def eval_times(self) -> np.ndarray:
        """Where the motion is evaluated: each tick, the last one at T (the final state)."""
        te = np.minimum(self.t, self.duration)
        te[-1] = self.duration
        return te

    def texts(self) -> list:
        """The times as written: ``decimals`` decimals, from the integer nanoseconds
        (no float rounding: the text is the tick)."""
        cut = 9 - self.decimals  # trailing digits that are zeros on every tick
        out = []
        for k in self.ns.tolist():
            sec, frac = divmod(k, 1_000_000_000)
            text = f"{sec}.{frac:09d}"
            out.append(text[:len(text) - cut])
        return out


def check_rate(rate) -> float:
    """``rate`` [Hz] as a float, or ValueError: positive, at most 1 GHz (the ticks are
    whole nanoseconds)."""
    rate = float(rate)
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate: must be a positive number of Hz, got {rate}")
    if rate > 1e9:
        raise ValueError(f"rate: must be at most 1e9 Hz (the ticks are whole nanoseconds), got {rate:g}")
    return rate


def tick_decimals(rate: float) -> int:
    """The decimals a tick of ``rate`` needs: those of ``1 / rate`` when it is a whole
    number of nanoseconds (3 at 1 kHz, 2 at 100 Hz, 4 at 400 Hz; at least 1), else 9."""
    q = 1e9 / rate
    tick = round(q)
    if tick < 1 or abs(q - tick) > 1e-6:  # not a whole number of nanoseconds
        return 9
    d = 9
    while d > 1 and tick % 10 == 0:
        tick //= 10
        d -= 1
    return d


def controller_ticks(duration: float, rate: float) -> Ticks:
    """The ticks ``k / rate``, ``k = 0..K``, K the first tick at or after ``duration``
    (T within 1e-9 of a tick counts as on it; at least one tick after 0)."""
    rate = check_rate(rate)
    K = max(1, int(math.ceil(duration * rate - 1e-9)))
    ns = np.rint(np.arange(K + 1, dtype=float) * 1e9 / rate).astype(np.int64)
    return Ticks(ns, tick_decimals(rate), float(duration))


def controller_times(duration: float, rate: float) -> np.ndarray:
    """``0, 1/rate, 2/rate, ...`` [s] up to the first tick at or after ``duration``
    (:func:`controller_ticks`; the row at the last tick holds the final state)."""
    return controller_ticks(duration, rate).t


# ---------------------------------------------------------------------- numbers
def check_digits(digits) -> int:
    """``digits`` as an int in 1..17, or ValueError."""
    if isinstance(digits, bool) or int(digits) != digits or not 1 <= digits <= MAX_DIGITS:
        raise ValueError(f"digits: must be a whole number from 1 to {MAX_DIGITS}, got {digits!r}")
    return int(digits)


def number_text(x: float, digits: int = MAX_DIGITS) -> str:
    """``x`` rounded to ``digits`` significant digits, as the shortest text that reads
    back as that value (Python's ``repr``): with 17, ``x`` itself (``0.1``, not
    ``0.10000000000000001``). Never ``-0.0``."""
    if digits < MAX_DIGITS:
        x = float(f"{x:.{digits}g}")
    return repr(float(x) + 0.0)


def number_writer(digits: int):
    """:func:`number_text` with ``digits`` fixed."""
    digits = check_digits(digits)
    if digits == MAX_DIGITS:
        return lambda x: repr(x + 0.0)  # number_text(x, 17), without its test
    return lambda x: number_text(x, digits)
