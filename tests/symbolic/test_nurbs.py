"""Tests of symbolic/nurbs.py (paper section 2.2, eqs. 13-20).

References, layer by layer:
- hand-computed cases: cubic Bernstein polynomials (single-span clamped cubic), the
  rational quadratic quarter circle (The NURBS Book, Piegl & Tiller, Ex. 7.1);
- central finite differences of the order below;
- an independent construction: scipy.interpolate.BSpline of (w_i V_i) over the
  BSpline of (w_i), derivatives by .derivative(k) and the Leibniz quotient rule;
- properties: partition of unity, clamped-end conditions (DESIGN section 3);
- the CasADi SX forms against the numpy form, and casadi.jacobian against the
  analytic derivative chain.
"""
from math import comb

import casadi as ca
import numpy as np
import pytest
from scipy.interpolate import BSpline

from symbolic.nurbs import (
    basis_matrices,
    bspline_basis,
    clamped_uniform_knots,
    nurbs_eval,
    rational_basis,
    rational_basis_fixed,
    rational_basis_sx,
)

SEEDS = [0, 1, 2]
DEGREES = [2, 3, 4]


def random_knots(rng, degree, n_spans=6):
    """Clamped knots on [0, 1] with spans of random length (ratio <= 3)."""
    spans = rng.uniform(0.5, 1.5, n_spans)
    inner = np.cumsum(spans)[:-1] / spans.sum()
    return np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])


def random_case(seed, degree, n_spans=6, dim=3):
    rng = np.random.default_rng(seed)
    t = random_knots(rng, degree, n_spans)
    n_ctrl = t.size - degree - 1
    w = rng.uniform(0.3, 3.0, n_ctrl)
    V = rng.uniform(-2.0, 2.0, (n_ctrl, dim))
    return rng, t, w, V


def interior_points(rng, t, n=40, clearance=1e-3):
    """Random points in (0, 1) at least `clearance` from every knot."""
    u = rng.uniform(0.0, 1.0, 4 * n)
    u = u[np.min(np.abs(u[:, None] - t[None, :]), axis=1) > clearance]
    return u[:n]


def scale(a):
    return max(1.0, float(np.max(np.abs(a))))


def scipy_rational(u, t, w, V, degree, n_deriv):
    """Reference: BSpline(w V) / BSpline(w), quotient rule in Leibniz form."""
    num = BSpline(t, w[:, None] * V, degree)
    den = BSpline(t, w, degree)
    zero_a = np.zeros((len(u), V.shape[1]))

    def d(spl, k, zero):
        return spl(u) if k == 0 else (spl.derivative(k)(u) if k <= degree else zero)

    A = [d(num, k, zero_a) for k in range(n_deriv + 1)]
    W = [d(den, k, np.zeros(len(u)))[:, None] for k in range(n_deriv + 1)]
    P = []
    for k in range(n_deriv + 1):
        acc = A[k] - sum(comb(k, j) * W[j] * P[k - j] for j in range(1, k + 1))
        P.append(acc / W[0])
    return np.stack(P)


# ---------------------------------------------------------------------------------------
# hand-computed cases


def test_clamped_uniform_knots():
    # DESIGN section 3 / export example: 4 spans, cubic
    np.testing.assert_array_equal(
        clamped_uniform_knots(4),
        [0, 0, 0, 0, 0.25, 0.5, 0.75, 1, 1, 1, 1])
    t = clamped_uniform_knots(5, degree=2)
    assert t.size == 5 + 2 * 2 + 1  # n_ctrl + degree + 1 with n_ctrl = n_spans + degree


def test_bernstein_single_span():
    # Reference: cubic Bernstein polynomials B_i(u) = C(3,i) u^i (1-u)^(3-i) and their
    # closed-form derivatives, at u = 0.5: values [1,3,3,1]/8, first derivatives
    # 3 (B_{i-1,2} - B_{i,2}) with B_{.,2}(0.5) = [1,2,1]/4, i.e. [-3,-3,3,3]/4.
    t = [0, 0, 0, 0, 1, 1, 1, 1]
    N = bspline_basis(0.5, t, 3, n_deriv=4)[:, 0, :]
    np.testing.assert_allclose(N[0], np.array([1, 3, 3, 1]) / 8, atol=1e-15)
    np.testing.assert_allclose(N[1], np.array([-3, -3, 3, 3]) / 4, atol=1e-15)
    # B'' = 6 (B_{i-2,1} - 2 B_{i-1,1} + B_{i,1}), B_{.,1}(0.5) = [1/2, 1/2]
    np.testing.assert_allclose(N[2], [3, -3, -3, 3], atol=1e-14)
    # B''' = 6 [-1, 3, -3, 1] (third difference), B'''' = 0
    np.testing.assert_allclose(N[3], [-6, 18, -18, 6], atol=1e-13)
    np.testing.assert_array_equal(N[4], 0.0)


def test_quarter_circle():
    # Reference: The NURBS Book, Ex. 7.1: degree 2, knots [0,0,0,1,1,1], weights
    # [1, sqrt(2)/2, 1], control points (1,0), (1,1), (0,1) is the unit quarter circle.
    # So |P|^2 = 1 and its u-derivatives vanish:
    #   P.P' = 0,  P.P'' + |P'|^2 = 0,  P.P''' + 3 P'.P'' = 0.
    t = [0, 0, 0, 1, 1, 1]
    w = [1.0, np.sqrt(0.5), 1.0]
    V = [[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    u = np.linspace(0, 1, 11)
    P0, P1, P2, P3 = nurbs_eval(u, t, w, V, degree=2, n_deriv=3)
    dot = lambda a, b: np.sum(a * b, axis=1)  # noqa: E731
    np.testing.assert_allclose(dot(P0, P0), 1.0, atol=1e-14)
    np.testing.assert_allclose(dot(P0, P1), 0.0, atol=1e-14)
    np.testing.assert_allclose(dot(P0, P2) + dot(P1, P1), 0.0, atol=1e-13)
    np.testing.assert_allclose(dot(P0, P3) + 3 * dot(P1, P2), 0.0, atol=1e-12)
    np.testing.assert_allclose(P0[[0, -1]], [[1, 0], [0, 1]], atol=1e-15)


# ---------------------------------------------------------------------------------------
# finite differences


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("degree", DEGREES)
def test_derivatives_match_central_differences(seed, degree):
    # Reference: (f^(m-1)(u+h) - f^(m-1)(u-h)) / 2h, h = 1e-5, at points >= 1e-3 from
    # any knot (so u +- h stays in one polynomial piece). Error ~ h^2/6 |f^(m+2)|
    # + eps |f^(m-1)| / h; with spans >= 1/18 the truncation term dominates and
    # reaches ~1e-6 of max|f^(m)| for degree 4, order 5: tolerance 5e-6 of that
    # scale (a 1e-4 relative error in R''' is caught by a factor of ~20).
    rng, t, w, V = random_case(seed, degree)
    u = interior_points(rng, t)
    h = 1e-5
    n_deriv = degree + 1  # includes an order above p (non-zero for rational bases)
    R = rational_basis(u, t, w, degree, n_deriv)
    Rp = rational_basis(u + h, t, w, degree, n_deriv)
    Rm = rational_basis(u - h, t, w, degree, n_deriv)
    P, Pp, Pm = (nurbs_eval(x, t, w, V, degree, n_deriv) for x in (u, u + h, u - h))
    for m in range(1, n_deriv + 1):
        fd = (Rp[m - 1] - Rm[m - 1]) / (2 * h)
        np.testing.assert_allclose(R[m], fd, rtol=0, atol=5e-6 * scale(R[m]))
        fd = (Pp[m - 1] - Pm[m - 1]) / (2 * h)
        np.testing.assert_allclose(P[m], fd, rtol=0, atol=5e-6 * scale(P[m]))


# ---------------------------------------------------------------------------------------
# second construction (scipy)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("degree", DEGREES + [5])
def test_matches_scipy_quotient_construction(seed, degree):
    # Reference: scipy_rational above (scipy's own B-spline evaluation and derivatives)
    rng, t, w, V = random_case(seed, degree)
    u = np.concatenate([[0.0, 1.0], t[degree + 1:-degree - 1], rng.uniform(0, 1, 30)])
    n_deriv = degree + 1
    ref = scipy_rational(u, t, w, V, degree, n_deriv)
    got = nurbs_eval(u, t, w, V, degree, n_deriv)
    for m in range(n_deriv + 1):
        np.testing.assert_allclose(got[m], ref[m], rtol=0, atol=1e-10 * scale(ref[m]))
    # the basis itself: control points = identity
    eye = np.eye(len(w))
    ref = scipy_rational(u, t, w, eye, degree, n_deriv)
    got = rational_basis(u, t, w, degree, n_deriv)
    for m in range(n_deriv + 1):
        np.testing.assert_allclose(got[m], ref[m], rtol=0, atol=1e-10 * scale(ref[m]))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("degree", DEGREES)
def test_unit_weights_give_plain_bspline(seed, degree):
    # Reference: scipy BSpline with identity coefficients (the B-spline basis) and its
    # .derivative(m); orders above p are exactly 0.
    rng, t, _, _ = random_case(seed, degree)
    u = np.concatenate([[0.0, 1.0], t[degree + 1:-degree - 1], rng.uniform(0, 1, 30)])
    n_ctrl = t.size - degree - 1
    n_deriv = degree + 1
    spl = BSpline(t, np.eye(n_ctrl), degree)
    N = bspline_basis(u, t, degree, n_deriv)
    R = rational_basis(u, t, np.ones(n_ctrl), degree, n_deriv)
    for m in range(degree + 1):
        ref = spl(u) if m == 0 else spl.derivative(m)(u)
        np.testing.assert_allclose(N[m], ref, rtol=0, atol=1e-12 * scale(ref))
        np.testing.assert_allclose(R[m], ref, rtol=0, atol=1e-12 * scale(ref))
    np.testing.assert_array_equal(N[degree + 1], 0.0)
    np.testing.assert_allclose(R[degree + 1], 0.0, atol=1e-12 * scale(N[degree]))


# ---------------------------------------------------------------------------------------
# properties


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("degree", DEGREES)
def test_partition_of_unity(seed, degree):
    # Property: sum_i R_i = 1, so sum_i R_i^(m) = 0, everywhere including the ends
    # and the interior knots.
    rng, t, w, _ = random_case(seed, degree)
    u = np.concatenate([[0.0, 1.0], t[degree + 1:-degree - 1], rng.uniform(0, 1, 30)])
    R = rational_basis(u, t, w, degree, n_deriv=degree + 1)
    np.testing.assert_allclose(R[0].sum(axis=1), 1.0, rtol=0, atol=1e-14)
    assert np.all(R[0] >= 0)
    for m in range(1, degree + 2):
        np.testing.assert_allclose(R[m].sum(axis=1), 0.0, rtol=0,
                                   atol=1e-13 * scale(R[m]) * len(w))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n_spans", [4, 7])
def test_clamped_end_conditions(seed, n_spans):
    # DESIGN section 3: cubic, first three control points = q_1, last three = q_m
    # => P(0) = q_1, P(1) = q_m, P'(0) = P''(0) = P'(1) = P''(1) = 0 for any w > 0.
    rng = np.random.default_rng(seed)
    t = clamped_uniform_knots(n_spans) if n_spans == 4 else random_knots(rng, 3, n_spans)
    n_ctrl = t.size - 4
    w = rng.uniform(0.2, 5.0, n_ctrl)
    q1, qm = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, 6)
    V = rng.uniform(-2, 2, (n_ctrl, 6))
    V[:3], V[-3:] = q1, qm
    P = nurbs_eval([0.0, 1.0], t, w, V, degree=3, n_deriv=2)
    np.testing.assert_allclose(P[0, 0], q1, atol=1e-14)
    np.testing.assert_allclose(P[0, 1], qm, atol=1e-14)
    # zero up to the rounding of sum_i R_i^(m) V_i (cancellation of large terms)
    R = rational_basis([0.0, 1.0], t, w, degree=3, n_deriv=2)
    for m in (1, 2):
        np.testing.assert_allclose(P[m], 0.0, atol=1e-14 * scale(R[m]) * n_ctrl * 2)


def test_right_end_is_left_limit():
    # Convention: at u = 1 the last non-empty span is used (limit from the left);
    # at an interior knot the span to its right.
    rng, t, w, _ = random_case(5, 3)
    R1 = rational_basis(1.0, t, w, 3)
    Rl = rational_basis(1.0 - 1e-9, t, w, 3)
    np.testing.assert_allclose(R1[0], Rl[0], atol=1e-7)
    np.testing.assert_allclose(R1[0, 0, -1], 1.0, atol=1e-15)
    k = t[5]
    Rk = bspline_basis(k, t, 3, n_deriv=3)
    Rr = bspline_basis(k + 1e-12, t, 3, n_deriv=3)
    np.testing.assert_allclose(Rk[3], Rr[3], rtol=1e-9)  # N''' jumps at knots


# ---------------------------------------------------------------------------------------
# symbolic forms


def _compare(got_list, ref):
    for m, g in enumerate(got_list):
        g = np.array(ca.DM(g))
        np.testing.assert_allclose(g, ref[m], rtol=0, atol=1e-12 * scale(ref[m]))


@pytest.mark.parametrize("degree", DEGREES)
def test_sx_forms_match_numpy(degree):
    rng, t, w, _ = random_case(degree, degree)
    n_ctrl, n_deriv = len(w), degree + 1
    u_pts = np.concatenate([[0.0, 1.0], t[degree + 1:-degree - 1], rng.uniform(0, 1, 8)])
    ref = rational_basis(u_pts, t, w, degree, n_deriv)

    # rational_basis_sx: symbolic u and symbolic weights
    u, ws = ca.SX.sym("u"), ca.SX.sym("w", n_ctrl)
    R = rational_basis_sx(u, t, ws, degree, n_deriv)
    assert all(r.shape == (1, n_ctrl) for r in R)
    names = [f"R{m}" for m in range(n_deriv + 1)]
    f = ca.Function("nurbs_basis_test", [u, ws], R, ["u", "w"], names)
    assert not f.has_free()
    n_u = len(u_pts)
    out = f.map(n_u)(u_pts[None, :], np.tile(w[:, None], n_u))  # each (1, n_u * n_ctrl)
    _compare([np.array(o).reshape(n_u, n_ctrl) for o in out], ref)

    # rational_basis_sx: symbolic u, numeric weights
    R = rational_basis_sx(u, t, w, degree, n_deriv)
    f = ca.Function("nurbs_basis_test_w", [u], R, ["u"], names)
    assert not f.has_free()
    for s, x in enumerate(u_pts):
        _compare(f(x), ref[:, s:s + 1])

    # rational_basis_fixed: numeric samples, symbolic and numeric weights
    Rf = rational_basis_fixed(u_pts, t, ws, degree, n_deriv)
    assert all(r.shape == (len(u_pts), n_ctrl) for r in Rf)
    g = ca.Function("nurbs_basis_fixed_test", [ws], Rf, ["w"], names)
    assert not g.has_free()
    _compare(g(w), ref)
    _compare([ca.evalf(r) for r in rational_basis_fixed(u_pts, t, w, degree, n_deriv)], ref)

    # basis_matrices: numeric, sample count or points
    _compare(basis_matrices(u_pts, t, w, degree, n_deriv), ref)
    B = basis_matrices(9, t, w, degree, n_deriv)
    _compare(B, rational_basis(np.linspace(0, 1, 9), t, w, degree, n_deriv))


@pytest.mark.parametrize("degree", DEGREES)
def test_sx_derivatives_equal_casadi_jacobian(degree):
    # Reference: casadi.jacobian (AD) of the exact SX expression of order m-1 against
    # the analytic order m (eq. 20 + quotient rule).
    rng, t, w, _ = random_case(10 + degree, degree)
    u, ws = ca.SX.sym("u"), ca.SX.sym("w", len(w))
    R = rational_basis_sx(u, t, ws, degree, degree + 1)
    J = [ca.jacobian(r, u).T for r in R[:-1]]
    f = ca.Function("nurbs_jac_test", [u, ws], R[1:] + J)
    n = len(R) - 1
    for x in interior_points(rng, t, n=5):
        out = [np.array(o) for o in f(x, w)]
        for a, b in zip(out[:n], out[n:]):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale(a))


# ---------------------------------------------------------------------------------------
# bad input


T3 = clamped_uniform_knots(4)  # 7 control points
W3 = np.ones(7)


@pytest.mark.parametrize("call, match", [
    (lambda: rational_basis(0.5, [0, 0, 0, 0.2, 0.5, 0.75, 1, 1, 1, 1, 1], W3, 3),
     "not clamped|multiplicity"),
    (lambda: rational_basis(0.5, [0, 0, 0, 0.5, 0.25, 0.75, 1, 1, 1, 1, 1], W3, 3),
     "non-decreasing"),
    (lambda: bspline_basis(0.5, [0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.8, 0.9, 1], 3), "clamped"),
    (lambda: bspline_basis(0.5, [0, 0, 0, 1, 1, 1], 3), "at least 8 knots"),
    (lambda: bspline_basis(0.5, [0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1], 2), "multiplicity"),
    (lambda: bspline_basis(0.5, [0, 0, 0, 0, 0, 1, 1, 1, 1], 3), "multiplicity"),
    (lambda: bspline_basis(0.5, T3, 0), "degree"),
    (lambda: bspline_basis(0.5, T3, 3, n_deriv=-1), "n_deriv"),
    (lambda: bspline_basis(1.5, T3, 3), "knot range"),
    (lambda: bspline_basis(np.nan, T3, 3), "knot range"),
    (lambda: rational_basis(0.5, T3, np.ones(6), 3), "expected 7 control points"),
    (lambda: rational_basis(0.5, T3, np.r_[1, 1, 0, 1, 1, 1, 1.0], 3), "> 0"),
    (lambda: rational_basis(0.5, T3, np.r_[1, 1, -2, 1, 1, 1, 1.0], 3), "> 0"),
    (lambda: nurbs_eval(0.5, T3, W3, np.zeros((6, 2))), "ctrl: expected 7"),
    (lambda: rational_basis_sx(ca.SX.sym("u"), T3, -W3, 3), "> 0"),
    (lambda: rational_basis_sx(ca.SX.sym("u"), T3, ca.SX.sym("w", 6), 3), "expected 7"),
    (lambda: rational_basis_sx(ca.SX.sym("u", 2), T3, W3, 3), "scalar"),
    (lambda: rational_basis_fixed([0.5], T3, ca.SX.sym("w", 8), 3), "expected 7"),
    (lambda: rational_basis_fixed([0.5], T3, np.zeros(7), 3), "> 0"),
    (lambda: clamped_uniform_knots(0), "n_spans"),
    (lambda: basis_matrices(0, T3, W3), "n_samples"),
])
def test_bad_input_raises(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ---------------------------------------------------------------------------------------
# knot insertion (Boehm): the same curve on a finer knot vector


def _paper_curve(rng, n_spans=8, pattern=(1.0, 2.0, 2.0, 1.0), dim=6):
    """A trajectory-like curve: equal spans, the weight pattern, the first and last three
    control points equal (start and goal)."""
    t = clamped_uniform_knots(n_spans)
    w = np.resize(np.asarray(pattern, float), n_spans + 3)
    V = rng.normal(size=(n_spans + 3, dim))
    V[:3], V[-3:] = V[0], V[-1]
    return t, w, V


def _max_rel(a, b):
    """Largest difference per derivative order, relative to that order's magnitude."""
    return np.abs(a - b).max(axis=(1, 2)) / np.abs(a).max(axis=(1, 2))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("factor", [2, 4])
def test_insertion_keeps_the_curve_and_three_derivatives(seed, factor):
    from symbolic.nurbs import insert_knots, refine_uniform
    rng = np.random.default_rng(seed)
    t, w, V = _paper_curve(rng)
    new = refine_uniform(t, factor)
    assert new.size == 8 * (factor - 1)
    t2, w2, V2 = insert_knots(t, w, V, new)
    assert t2.size == t.size + new.size and V2.shape == (V.shape[0] + new.size, 6)
    assert np.all(np.isin(t, t2))  # the search's knots are a subset
    assert np.allclose(np.diff(np.unique(t2)), 1.0 / (8 * factor), rtol=1e-12)
    u = np.concatenate([rng.random(400), np.unique(t2)])  # the new knots too
    a = nurbs_eval(u, t, w, V, 3, 3)
    b = nurbs_eval(u, t2, w2, V2, 3, 3)
    assert np.all(_max_rel(a, b) < 1e-12)
    # the first and last three control points are still the start and the goal
    assert np.allclose(V2[:3], V[0], rtol=0, atol=1e-14)
    assert np.allclose(V2[-3:], V[-1], rtol=0, atol=1e-14)
    # the paper's pattern does not survive: the new weights are no repeated pattern
    assert not np.allclose(w2, np.resize(w2[:4], w2.size))


@pytest.mark.parametrize("seed", SEEDS)
def test_insertion_on_random_knots_and_weights(seed):
    """Non-uniform knots, random weights, one knot at a time and repeated knots."""
    from symbolic.nurbs import insert_knot
    rng = np.random.default_rng(seed)
    t = random_knots(rng, 3)
    w = rng.uniform(0.3, 3.0, t.size - 4)
    V = rng.normal(size=(t.size - 4, 2))
    u = rng.random(300)
    ref = nurbs_eval(u, t, w, V, 3, 3)
    t2, w2, V2 = t, w, V
    for v in (0.37, 0.37, t[5], 0.91):  # a double knot, an existing knot raised
        t2, w2, V2 = insert_knot(t2, w2, V2, v, 3)
    assert np.all(_max_rel(ref, nurbs_eval(u, t2, w2, V2, 3, 3)) < 1e-12)
    t2, w2, V2 = insert_knot(t2, w2, V2, 0.37, 3)  # multiplicity 3: C0 there, same curve
    assert np.all(_max_rel(ref, nurbs_eval(u, t2, w2, V2, 3, 3)) < 1e-12)
    with pytest.raises(ValueError, match="multiplicity"):
        insert_knot(t2, w2, V2, 0.37, 3)  # a fourth 0.37 in a cubic
    with pytest.raises(ValueError, match="strictly inside"):
        insert_knot(t, w, V, 1.0, 3)


@pytest.mark.parametrize("seed", SEEDS)
def test_insertion_against_scipy_insert(seed):
    """Uniform weights (a plain B-spline): the same new knots and control points as
    scipy.interpolate.insert, joint by joint."""
    from scipy.interpolate import insert

    from symbolic.nurbs import insert_knots, refine_uniform
    rng = np.random.default_rng(seed)
    t, _, V = _paper_curve(rng, pattern=(1.0,))
    w = np.ones(V.shape[0])
    new = refine_uniform(t, 4)
    t2, w2, V2 = insert_knots(t, w, V, new)
    assert np.allclose(w2, 1.0, rtol=0, atol=1e-15)
    for j in range(V.shape[1]):
        tck = (t, V[:, j], 3)
        for v in np.sort(new):
            tck = insert(v, tck)
        ts, cs, _ = tck
        n = ts.size - 4
        assert np.array_equal(ts, t2)
        assert np.allclose(cs[:n], V2[:, j], rtol=0, atol=1e-12)


def test_insertion_matrix_is_convex_and_linear():
    from symbolic.nurbs import insert_knots, insertion_matrix, refine_uniform
    rng = np.random.default_rng(3)
    t, w, V = _paper_curve(rng)
    new = refine_uniform(t, 4)
    t2, w2, A = insertion_matrix(t, w, new)
    assert A.shape == (t2.size - 4, t.size - 4)
    assert np.all(A >= -1e-15) and np.allclose(A.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    _, w3, V3 = insert_knots(t, w, V, new)
    assert np.array_equal(w2, w3) and np.allclose(A @ V, V3, rtol=0, atol=1e-13)
