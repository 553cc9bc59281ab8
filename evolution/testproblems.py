"""Vectorised benchmark problems with known Pareto fronts (for tests and benchmarks).

Each class follows the batch protocol of :mod:`evolution.problem` and has
``pareto_front(n)`` returning reference points sampled from the closed-form
front (filtered with ``moocore.filter_dominated`` where the closed form also
produces dominated points).

Sources: ZDT1-3 from Zitzler, Deb & Thiele (2000), Evol. Comput. 8(2);
DTLZ2 from Deb, Thiele, Laumanns & Zitzler (2002/2005); BNH from Binh & Korn
(1997) as given in Deb (2001), "Multi-Objective Optimization using Evolutionary
Algorithms", and in pymoo's ``BNH``.
"""

from __future__ import annotations

import itertools

import moocore
import numpy as np


class ZDT:
    """ZDT1/2/3 with ``n_var`` variables in [0, 1] (default 30), two objectives.

    Parameters
    ----------
    kind : {1, 2, 3}
    n_var : int, optional
    """

    n_obj = 2
    n_constr = 0

    def __init__(self, kind=1, n_var=30):
        if kind not in (1, 2, 3):
            raise ValueError("kind must be 1, 2 or 3")
        self.kind = kind
        self.n_var = n_var
        self.xl = np.zeros(n_var)
        self.xu = np.ones(n_var)

    def _h(self, f1, g):
        r = f1 / g
        if self.kind == 1:
            return 1.0 - np.sqrt(r)
        if self.kind == 2:
            return 1.0 - r ** 2
        return 1.0 - np.sqrt(r) - r * np.sin(10.0 * np.pi * f1)

    def evaluate(self, X):
        f1 = X[:, 0]
        g = 1.0 + 9.0 / (self.n_var - 1) * X[:, 1:].sum(axis=1)
        F = np.column_stack([f1, g * self._h(f1, g)])
        return F, None

    def pareto_front(self, n=1000):
        """Reference front: g = 1, f1 uniform in [0, 1], non-dominated part.

        Returns
        -------
        ndarray, shape (k, 2); k = n for ZDT1/2, fewer for ZDT3 (disconnected).
        """
        f1 = np.linspace(0.0, 1.0, n if self.kind != 3 else 20 * n)
        P = np.column_stack([f1, self._h(f1, 1.0)])
        if self.kind == 3:
            P = moocore.filter_dominated(P)
            P = P[np.linspace(0, len(P) - 1, n).round().astype(int)]
        return P


def das_dennis(m, h):
    """Simplex-lattice (Das & Dennis 1998) weights: all ``w >= 0``, ``sum w = 1``, step ``1/h``.

    Returns
    -------
    ndarray, shape (comb(h + m - 1, m - 1), m)
    """
    pts = [c for c in itertools.product(range(h + 1), repeat=m - 1) if sum(c) <= h]
    W = np.array([list(c) + [h - sum(c)] for c in pts], dtype=float)
    return W / h


class DTLZ2:
    """DTLZ2 with ``n_obj`` objectives and ``n_var = n_obj + k - 1`` (default k = 10)."""

    n_constr = 0

    def __init__(self, n_obj=3, n_var=None):
        self.n_obj = n_obj
        self.n_var = n_obj + 9 if n_var is None else n_var
        self.xl = np.zeros(self.n_var)
        self.xu = np.ones(self.n_var)

    def evaluate(self, X):
        m = self.n_obj
        g = ((X[:, m - 1:] - 0.5) ** 2).sum(axis=1)
        th = X[:, :m - 1] * (np.pi / 2)
        c, s = np.cos(th), np.sin(th)
        F = np.empty((X.shape[0], m))
        for i in range(m):
            f = 1.0 + g
            f = f * np.prod(c[:, :m - 1 - i], axis=1)
            if i > 0:
                f = f * s[:, m - 1 - i]
            F[:, i] = f
        return F, None

    def pareto_front(self, h=None):
        """Unit-sphere octant: Das-Dennis lattice projected radially (h = 20 -> 231 points for 3 objectives)."""
        W = das_dennis(self.n_obj, 20 if h is None else h)
        return W / np.linalg.norm(W, axis=1, keepdims=True)


class BNH:
    """Binh & Korn, two variables, two objectives, two constraints (normalised).

    ``f1 = 4 x1^2 + 4 x2^2``, ``f2 = (x1 - 5)^2 + (x2 - 5)^2``,
    ``g1 = ((x1 - 5)^2 + x2^2 - 25) / 25 <= 0``,
    ``g2 = (7.7 - (x1 - 8)^2 - (x2 + 3)^2) / 7.7 <= 0``; ``x1 in [0, 5]``, ``x2 in [0, 3]``.
    """

    n_var, n_obj, n_constr = 2, 2, 2
    xl = np.array([0.0, 0.0])
    xu = np.array([5.0, 3.0])

    def evaluate(self, X):
        x1, x2 = X[:, 0], X[:, 1]
        F = np.column_stack([4 * x1 ** 2 + 4 * x2 ** 2, (x1 - 5) ** 2 + (x2 - 5) ** 2])
        G = np.column_stack([((x1 - 5) ** 2 + x2 ** 2 - 25) / 25.0,
                             (7.7 - (x1 - 8) ** 2 - (x2 + 3) ** 2) / 7.7])
        return F, G

    def pareto_front(self, n=1000):
        """Pareto set (Deb 2001): ``x1 = x2 in [0, 3]``, then ``x2 = 3, x1 in [3, 5]``."""
        t = np.linspace(0.0, 3.0, n // 2)
        u = np.linspace(3.0, 5.0, n - n // 2)
        X = np.concatenate([np.column_stack([t, t]), np.column_stack([u, np.full_like(u, 3.0)])])
        F, _ = self.evaluate(X)
        return moocore.filter_dominated(F)


class Negated:
    """A problem with some objectives flipped to maximisation (for sign-convention tests).

    The wrapped problem's objective ``j`` is reported as ``-f_j`` for each ``j``
    with ``maximize[j]``, and declared maximised, so the optimum is unchanged.
    """

    def __init__(self, problem, maximize):
        self.inner = problem
        self.maximize = np.asarray(maximize, bool)
        self.n_var, self.n_obj, self.n_constr = problem.n_var, problem.n_obj, problem.n_constr
        self.xl, self.xu = problem.xl, problem.xu

    def evaluate(self, X):
        F, G = self.inner.evaluate(X)
        return np.where(self.maximize, -F, F), G


class Synthetic:
    """Cheap constrained problem of the trajectory task's size (benchmark load).

    31 variables in [0, 1], 6 objectives of DTLZ2 form (distance variables
    x6..x31), 32 linear constraints ``g_j = a_j . (x - 0.5) / s_j - 2.05 <= 0``
    with a fixed random matrix (seed 12345); ``s_j`` is the standard deviation of
    ``a_j . (x - 0.5)`` for uniform ``x``, so a uniform random point satisfies each
    constraint with probability ~0.98 and all 32 with probability ~0.5.
    """

    n_var, n_obj, n_constr = 31, 6, 32

    def __init__(self):
        self.xl = np.zeros(self.n_var)
        self.xu = np.ones(self.n_var)
        self._dtlz = DTLZ2(n_obj=6, n_var=31)
        A = np.random.default_rng(12345).standard_normal((self.n_constr, self.n_var))
        self._A = A / np.sqrt((A ** 2).sum(axis=1, keepdims=True) / 12.0)

    def evaluate(self, X):
        F, _ = self._dtlz.evaluate(X)
        G = (X - 0.5) @ self._A.T - 2.05
        return F, G
