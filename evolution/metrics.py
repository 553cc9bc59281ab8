"""Performance measures of paper section 4 and DESIGN section 6.

All functions take objective arrays in the problem's own sign convention and a
``maximize`` mask where the direction matters; internally everything is turned
into minimisation.
"""

from __future__ import annotations

import math

import numpy as np

from .sorting import constrained_rank, constraint_violation


def _as_front(F, maximize=None, name="F"):
    F = np.atleast_2d(np.asarray(F, dtype=float))
    if F.size and not np.isfinite(F).all():
        raise ValueError(f"{name} contains NaN or inf")
    if maximize is not None:
        F = F * np.where(np.asarray(maximize, bool).reshape(F.shape[1]), -1.0, 1.0)
    return F


def normalization_bounds(*fronts, maximize=None):
    """Ideal and nadir of the union of several fronts (for a common normalisation).

    Parameters
    ----------
    *fronts : array_like, shape (n_k, m)
    maximize : array_like of bool, shape (m,), optional

    Returns
    -------
    lo, hi : ndarray, shape (m,)
        Column minima and maxima of the union, in minimisation convention
        (maximised objectives negated).
    """
    U = np.concatenate([_as_front(f, maximize) for f in fronts])
    return U.min(axis=0), U.max(axis=0)


def _normalise(F, lo, hi):
    span = np.where(hi - lo > 0, hi - lo, 1.0)
    return (F - lo) / span


def ssm(F, reference=None, maximize=None, bounds=None):
    """Solution spread measure, eq. (30) (Deb's Delta; generalised for m > 2).

    Objectives are first normalised to [0, 1] by ``bounds`` (default: ideal and
    nadir of the union of ``F`` and ``reference``, i.e. of the compared fronts;
    pass :func:`normalization_bounds` of all fronts being compared to put them
    on one scale). Duplicated points are kept (they worsen the measure).

    Two objectives (Deb 2001, eq. 30 of the paper): the points are sorted by
    f1 (then f2); ``d_i`` are the ``N - 1`` Euclidean distances between
    consecutive points, ``dbar`` their mean; ``d_f``, ``d_l`` are the distances
    from the first and last sorted points to the first and last points of the
    sorted reference set (its extreme solutions)::

        SSM = (d_f + d_l + sum_i |d_i - dbar|) / (d_f + d_l + (N - 1) dbar)

    More than two objectives (generalised spread, Zhou, Jin, Zhang, Sendhoff &
    Tsang 2006, as in jMetal's ``GeneralizedSpread``): ``d(X)`` is the distance of
    each point to its nearest other point of ``F``, ``dbar`` its mean, and ``e_k``
    (k = 1..m) is the reference point with the largest value of objective k
    (after normalisation, in minimisation convention)::

        SSM = (sum_k d(e_k, F) + sum_X |d(X) - dbar|) / (sum_k d(e_k, F) + N dbar)

    Without a reference the extreme terms are 0. Lower is better; 0 means
    evenly spaced points that reach the extremes.

    Parameters
    ----------
    F : array_like, shape (N, m)
        Obtained non-dominated set, finite.
    reference : array_like, shape (K, m), optional
        True or reference front supplying the extreme solutions.
    maximize : array_like of bool, shape (m,), optional
    bounds : tuple of ndarray, optional
        ``(lo, hi)`` in minimisation convention (as returned by
        :func:`normalization_bounds`).

    Returns
    -------
    float
        NaN when the denominator is 0 (e.g. a single point and no reference).
    """
    F = _as_front(F, maximize)
    R = None if reference is None else _as_front(reference, maximize, "reference")
    if bounds is None:
        bounds = normalization_bounds(F, *([] if R is None else [R]))
    lo, hi = (np.asarray(b, float) for b in bounds)
    F = _normalise(F, lo, hi)
    R = None if R is None else _normalise(R, lo, hi)
    n, m = F.shape
    if m == 2:
        Fs = F[np.lexsort((F[:, 1], F[:, 0]))]
        d = np.linalg.norm(np.diff(Fs, axis=0), axis=1)
        ext = 0.0
        if R is not None:
            Rs = R[np.lexsort((R[:, 1], R[:, 0]))]
            ext = np.linalg.norm(Fs[0] - Rs[0]) + np.linalg.norm(Fs[-1] - Rs[-1])
        dbar = d.mean() if d.size else 0.0
        num = ext + np.abs(d - dbar).sum()
        den = ext + d.size * dbar
    else:
        if n >= 2:
            D = np.linalg.norm(F[:, None, :] - F[None, :, :], axis=2)
            np.fill_diagonal(D, np.inf)
            d = D.min(axis=1)
        else:
            d = np.zeros(n)
        ext = 0.0
        if R is not None:
            E = R[np.argmax(R, axis=0)]  # (m, m): row k = extreme of objective k
            ext = np.linalg.norm(E[:, None, :] - F[None, :, :], axis=2).min(axis=1).sum()
        dbar = d.mean() if n >= 2 else 0.0
        num = ext + np.abs(d - dbar).sum() if n >= 2 else ext
        den = ext + n * dbar
    return float(num / den) if den > 0 else float("nan")


def rni(F, G=None, maximize=None):
    """Ratio of non-dominated individuals, eq. (31).

    The fraction of the population in its first front; with constraints the
    front is taken under Deb's constraint-domination (feasible non-dominated
    members if any member is feasible).

    Parameters
    ----------
    F : array_like, shape (P, m)
    G : array_like, shape (P, n_constr), optional
    maximize : array_like of bool, shape (m,), optional

    Returns
    -------
    float
        In (0, 1].
    """
    F = _as_front(F, maximize)
    cv = np.zeros(F.shape[0]) if G is None else constraint_violation(np.atleast_2d(G))
    rank = constrained_rank(F, cv, n_stop=1)
    return float(np.count_nonzero(rank == 0) / F.shape[0])


def optimiser_overhead(time_total, time_eval):
    """Optimiser overhead, eq. (32): ``(T_total - T_eval) / T_eval``.

    Parameters
    ----------
    time_total : float
        Wall seconds of the run (``Result.time_total``).
    time_eval : float
        Seconds inside the function evaluations (``Result.time_eval``).

    Returns
    -------
    float
    """
    if time_eval <= 0:
        raise ValueError("time_eval must be positive")
    return float((time_total - time_eval) / time_eval)


def algorithm_effort(time_run, n_eval):
    """Algorithm effort, eq. (33): ``T_run / N_eval`` [s per evaluation].

    Parameters
    ----------
    time_run : float
        Seconds of the run.
    n_eval : int
        Evaluations performed in that time.

    Returns
    -------
    float
    """
    if n_eval <= 0:
        raise ValueError("n_eval must be positive")
    return float(time_run / n_eval)


def algorithm_effort_fixed_time(n_eval, time_total, t_run=2.0):
    """Paper's fixed-simulation-time variant of eq. (33) (Table V uses 2 s).

    From a measured run (``n_eval`` evaluations in ``time_total`` seconds, i.e. a
    rate of ``n_eval / time_total`` including the optimiser's overhead) the number
    of evaluations achievable in ``t_run`` is ``N = floor(t_run * rate)`` and the
    effort is ``t_run / N``.

    Parameters
    ----------
    n_eval : int
    time_total : float
        Seconds.
    t_run : float, optional
        Fixed simulation time in seconds (paper: 2).

    Returns
    -------
    n_eval_in_t_run : int
    effort : float
        ``inf`` when not even one evaluation fits in ``t_run`` (the paper's
        condition ``T_run > T_1stgen`` is then violated too).
    """
    if time_total <= 0 or n_eval <= 0:
        raise ValueError("n_eval and time_total must be positive")
    n = int(math.floor(t_run * n_eval / time_total))
    return n, (float(t_run / n) if n > 0 else float("inf"))


def hypervolume(F, ref, maximize=None):
    """Hypervolume dominated by ``F`` up to the reference point (moocore).

    Parameters
    ----------
    F : array_like, shape (n, m)
        Finite objective vectors (dominated ones are ignored).
    ref : array_like, shape (m,)
        Reference point, in the problem's sign convention.
    maximize : array_like of bool, shape (m,), optional

    Returns
    -------
    float
    """
    F = _as_front(F)
    if F.shape[0] == 0:
        return 0.0
    mx = False if maximize is None else np.asarray(maximize, bool)
    import moocore  # here: it is most of the package's import time (names.py's users)
    return float(moocore.hypervolume(F, ref=np.asarray(ref, float), maximise=mx))


def igd(F, reference, maximize=None):
    """Inverted generational distance of ``F`` to a reference front (moocore).

    Mean over the reference points of the Euclidean distance to the nearest
    point of ``F``.

    Parameters
    ----------
    F : array_like, shape (n, m)
    reference : array_like, shape (K, m)
    maximize : array_like of bool, shape (m,), optional

    Returns
    -------
    float
    """
    F = _as_front(F)
    if F.shape[0] == 0:
        return float("inf")
    mx = False if maximize is None else np.asarray(maximize, bool)
    import moocore
    return float(moocore.igd(F, ref=_as_front(reference, name="reference"), maximise=mx))
