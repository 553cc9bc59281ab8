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


def normalisation(zmin, zmax, maximize):
    """``(offset, scale)`` with ``zn = (z - offset) * scale`` an objective's normalised
    distance from the best of its range: 0 at zmin (zmax for a maximised objective), 1 at
    the other end; scale 0 for a flat range (``zmax <= zmin``: membership 1, DESIGN
    section 6), negative for a maximised objective. The memberships below are
    ``1 - zn``; :mod:`refine.scalarize` builds its scalarisations (numpy and CasADi)
    on the same ``zn``."""
    zmin, zmax = np.asarray(zmin, float), np.asarray(zmax, float)
    rng = zmax - zmin
    inv = np.where(rng > 0, 1.0 / np.where(rng > 0, rng, 1.0), 0.0)
    mx = np.asarray(maximize, bool)
    offset = np.where(mx, zmax, zmin)
    scale = np.where(mx, -inv, inv)
    return offset, scale


def _distances(F, maximize, zmin, zmax, clip):
    """``(zn, zmin, zmax)``: ``zn`` (n, m) of :func:`normalisation` for the rows of ``F``
    (2-D), clipped to [0, 1] if asked, and the ranges used."""
    m = F.shape[1]
    mx = np.zeros(m, dtype=bool) if maximize is None else np.asarray(maximize, bool).reshape(m)
    zmin = F.min(axis=0) if zmin is None else np.asarray(zmin, float).reshape(m)
    zmax = F.max(axis=0) if zmax is None else np.asarray(zmax, float).reshape(m)
    offset, scale = normalisation(zmin, zmax, mx)
    zn = (F - offset) * scale
    return (np.clip(zn, 0.0, 1.0) if clip else zn), zmin, zmax


def membership(F, maximize=None, zmin=None, zmax=None, clip=False):
    """Linear fuzzy memberships ``mu_i`` of the paper's Fig. 7.

    Minimised objective: ``mu = (zmax - z) / (zmax - zmin)``; maximised:
    ``mu = (z - zmin) / (zmax - zmin)``; an objective with ``zmax == zmin``
    contributes membership 1 (DESIGN section 6). Computed as ``1 - zn`` of
    :func:`normalisation`.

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
    zn, zmin, zmax = _distances(_finite(F), maximize, zmin, zmax, clip)
    return 1.0 - zn, zmin, zmax


def mean_membership(F, maximize=None, zmin=None, zmax=None, clip=False) -> np.ndarray:
    """``mu_avg`` of eq. (29) of every row of ``F`` (n,): ``1 - mean_i zn_i``, the sum
    taken objective by objective in order (so that ``1 - mu_avg`` is, bit for bit, the
    refinement's fuzzy scalarisation, :func:`refine.scalarize.scalarize`). Arguments as
    :func:`membership`'s; a non-finite objective gives NaN rather than an error."""
    F = np.atleast_2d(np.asarray(F, dtype=float))
    zn, _, _ = _distances(F, maximize, zmin, zmax, clip)
    total = zn[:, 0]
    for i in range(1, zn.shape[1]):
        total = total + zn[:, i]
    return 1.0 - total / zn.shape[1]


def _finite(F) -> np.ndarray:
    F = np.atleast_2d(np.asarray(F, dtype=float))
    if not np.isfinite(F).all():
        raise ValueError("fuzzy membership needs finite objective values")
    return F


def fuzzy_pick(F, maximize=None, zmin=None, zmax=None, clip=False) -> FuzzyPick:
    """Best compromise by the average fuzzy membership, eq. (29).

    ``mu_avg = mean_i mu_i`` (:func:`mean_membership`); the row with the largest
    ``mu_avg`` is picked. Apply it to the feasible first front (e.g. ``Result.F``;
    ``Result.fuzzy_pick`` does that with the problem's ``maximize`` flags).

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
    mu_avg = mean_membership(F, maximize, lo, hi, clip)
    return FuzzyPick(int(np.argmax(mu_avg)), mu_avg, mu, lo, hi)
