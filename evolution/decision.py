"""Fuzzy average-membership decision making (paper section 4.1, eq. 29)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class FuzzyPick:
    """Outcome of :func:`fuzzy_pick`.

    Attributes
    ----------
    index : int
        Row of the best compromise (largest average membership; first on ties).
    mu_avg : ndarray, shape (n,)
        Average membership of every row.
    mu : ndarray, shape (n, m)
        Membership of every row in every objective.
    zmin, zmax : ndarray, shape (m,)
        Ranges used.
    """

    index: int
    mu_avg: np.ndarray
    mu: np.ndarray
    zmin: np.ndarray
    zmax: np.ndarray

    def __iter__(self):  # allows ``i, mu_avg, mu, zmin, zmax = fuzzy_pick(F)``
        return iter((self.index, self.mu_avg, self.mu, self.zmin, self.zmax))


def membership(F, maximize=None, zmin=None, zmax=None, clip=False):
    """Linear fuzzy memberships ``mu_i`` of the paper's Fig. 7.

    Minimised objective: ``mu = (zmax - z) / (zmax - zmin)``; maximised:
    ``mu = (z - zmin) / (zmax - zmin)``; an objective with ``zmax == zmin``
    contributes membership 1 (DESIGN section 6).

    Parameters
    ----------
    F : array_like, shape (n, m)
        Objectives in the problem's own sign convention (maximised objectives
        not negated).
    maximize : array_like of bool, shape (m,), optional
        Default: all minimised.
    zmin, zmax : array_like, shape (m,), optional
        Ranges; default the column minima and maxima of ``F``. Passing them lets
        a later stage score a new point on an existing front's ranges (values
        may then leave [0, 1]).
    clip : bool, optional
        Clip memberships to [0, 1].

    Returns
    -------
    mu : ndarray, shape (n, m)
    zmin, zmax : ndarray, shape (m,)
    """
    F = np.atleast_2d(np.asarray(F, dtype=float))
    if not np.isfinite(F).all():
        raise ValueError("fuzzy membership needs finite objective values")
    m = F.shape[1]
    mx = np.zeros(m, dtype=bool) if maximize is None else np.asarray(maximize, bool).reshape(m)
    zmin = F.min(axis=0) if zmin is None else np.asarray(zmin, float).reshape(m)
    zmax = F.max(axis=0) if zmax is None else np.asarray(zmax, float).reshape(m)
    span = zmax - zmin
    flat = span == 0
    safe = np.where(flat, 1.0, span)
    mu = np.where(mx, (F - zmin) / safe, (zmax - F) / safe)
    mu[:, flat] = 1.0
    if clip:
        mu = np.clip(mu, 0.0, 1.0)
    return mu, zmin, zmax


def fuzzy_pick(F, maximize=None, zmin=None, zmax=None, clip=False) -> FuzzyPick:
    """Best compromise by the average fuzzy membership, eq. (29).

    ``mu_avg = mean_i mu_i``; the row with the largest ``mu_avg`` is picked.
    Apply it to the feasible first front (e.g. ``Result.F``; ``Result.fuzzy_pick``
    does that with the problem's ``maximize`` flags).

    Parameters
    ----------
    F : array_like, shape (n, m)
        Objectives in the problem's sign convention, finite.
    maximize, zmin, zmax, clip
        See :func:`membership`.

    Returns
    -------
    FuzzyPick
        Unpacks as ``(index, mu_avg, mu, zmin, zmax)``.
    """
    mu, lo, hi = membership(F, maximize, zmin, zmax, clip)
    mu_avg = mu.mean(axis=1)
    return FuzzyPick(int(np.argmax(mu_avg)), mu_avg, mu, lo, hi)
