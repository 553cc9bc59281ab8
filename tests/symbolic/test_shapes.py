"""Signed distances to spheres, boxes, planes, capsules and cylinders (symbolic/shapes.py).

References (STYLE 9, 14): the coal collision library (3.x, the successor of hpp-fcl),
queried with a zero-radius ``coal.Sphere`` as the point, for the values outside and,
where coal's penetration is our definition (minus the distance to the surface), inside;
coal's witness points for the gradients; brute-force world-frame formulas (face planes,
the cylinder's side and caps) written without the module's ``|p| - h`` form; hand
results for the edges, the corners and IPOPT's projections. Coal's conventions: ``Box``
takes full side lengths, ``Capsule`` and ``Cylinder`` the full length along z,
``Halfspace(n, d)`` is ``{x: n.x <= d}`` (``coal.Plane`` is two-sided, ``|n.x - d|``).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symbolic import shapes as S

KINDS = ("sphere", "box", "plane", "capsule", "cylinder")
N_SHAPES, N_POINTS = 20, 500  # 20 random shapes x 500 points = 10,000 points per kind


def _coal():
    return pytest.importorskip("coal")  # optional third-party reference


def _rotation(rng):
    """Rotation matrix of a random unit quaternion (w, x, y, z)."""
    w, x, y, z = (q := rng.normal(size=4)) / np.linalg.norm(q)
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-14) and np.isclose(np.linalg.det(R), 1.0)
    return R


def _random_shape(kind, rng, coal):
    """(ours, coal's, the half-sizes [m] of the local box the points are drawn in)."""
    r, L = rng.uniform(0.05, 1.0, 2)
    if kind == "sphere":
        return S.Sphere(r), coal.Sphere(r), np.full(3, r)
    if kind == "box":
        h = rng.uniform(0.05, 1.0, 3)
        return S.Box(h), coal.Box(*(2 * h)), h
    if kind == "plane":
        return S.Plane(), coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0), np.ones(3)
    if kind == "capsule":
        return S.Capsule(r, L), coal.Capsule(r, 2 * L), np.array([r, r, L + r])
    return S.Cylinder(r, L), coal.Cylinder(r, 2 * L), np.array([r, r, L])


def _coal_distance(coal, shape, R, c, other, W):
    """Coal's signed distance [m] from the posed ``shape`` to ``other`` centred at each
    column of ``W`` (3, N), and coal's witness points on ``shape`` (3, N)."""
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    T, d, w = coal.Transform3s(R, c), [], []
    for p in W.T:
        res = coal.DistanceResult()
        d.append(coal.distance(shape, T, other, coal.Transform3s(np.eye(3), p), req, res))
        w.append(res.getNearestPoint1())
    return np.array(d), np.array(w).T


def _cases(kind, seed, coal, n_shapes=N_SHAPES, n_points=N_POINTS):
    """Random shapes and poses, each with points in its local box scaled by 1, 1.5 or 3
    (inside and outside): yields (ours, coal's, R, c, world points (3, n), local box)."""
    rng = np.random.default_rng(seed)
    for _ in range(n_shapes):
        ours, theirs, ext = _random_shape(kind, rng, coal)
        R, c = _rotation(rng), rng.uniform(-2.0, 2.0, 3)
        scale = rng.choice([1.0, 1.5, 3.0], n_points)
        P = rng.uniform(-1, 1, (3, n_points)) * ext[:, None] * scale
        yield ours, theirs, R, c, R @ P + c[:, None], ext


def _box_faces_depth(h, R, c, W):
    """Brute force: the distance [m] from each point (inside) to the nearest of the 6
    face planes, each plane through ``c + h_k n`` with outward normal n = +-R e_k."""
    return np.min([(c + h[k] * s * R[:, k] - W.T) @ (s * R[:, k])
                   for k in range(3) for s in (1.0, -1.0)], axis=0)


def _cylinder_parts(cyl, R, c, W):
    """Brute force in the world frame: the distances [m] of inside points to the side
    (``radius - rho``) and to the nearer cap (``half_length - |s|``)."""
    s = (W.T - c) @ R[:, 2]
    rho = np.linalg.norm(W.T - c - s[:, None] * R[:, 2], axis=1)
    return cyl.radius - rho, cyl.half_length - np.abs(s)


@pytest.mark.parametrize("kind", KINDS)
def test_points_agree_with_coal(kind):
    """10,000 points per kind. Outside: coal's distance to the posed shape, within 1e-9 m.
    Inside: coal's penetration for sphere, box, half-space and capsule, whose
    sphere-shape routines return minus the distance to the surface (our definition),
    within 1e-9 m; for the box also the brute-force nearest face plane. The cylinder's
    inside is not coal's definition: test_cylinder_inside_differs_from_coals_pair."""
    coal = _coal()
    out, ins, n_out, n_in = 0.0, 0.0, 0, 0
    for ours, theirs, R, c, W, _ in _cases(kind, 24, coal):
        d = S.signed_distance(ours, S.to_local(R, c, W))
        ref, _ = _coal_distance(coal, theirs, R, c, coal.Sphere(0.0), W)
        o = ref > 0
        out, n_out = max(out, np.max(np.abs(d - ref)[o])), n_out + o.sum()
        if kind == "cylinder":
            continue
        ins, n_in = max(ins, np.max(np.abs(d - ref)[~o])), n_in + (~o).sum()
        if kind == "box":
            brute = -_box_faces_depth(np.array(ours.half_extents), R, c, W[:, ~o])
            assert np.max(np.abs(d[~o] - brute)) < 1e-12
    assert n_out > 1000 and out < 1e-9
    if kind != "cylinder":
        assert n_in > 1000 and ins < 1e-9


def test_cylinder_inside_differs_from_coals_pair():
    """Inside a cylinder, coal's sphere-cylinder routine (``sphereCylinderDistance`` in
    coal's src/narrowphase/details.h) returns ``rho - radius`` whenever the point lies
    between the caps' planes, ignoring the caps: a penetration along the radius only, not
    the distance to the surface. So the reference for our value is the brute-force
    ``-min(radius - rho, half_length - |s|)`` (1e-12 m) and coal's GJK/EPA with a tiny
    ``Ellipsoid`` (not the sphere routine) as the point: within 1e-5 m (EPA's default
    tolerance is 1e-6; measured max 3.0e-6 m over 10,504 points, seeds 24-26) except
    within 0.01 m of the axis, where every side direction is nearly as near and EPA stops
    early (measured 8.6e-4 m at rho = 1e-3 m); everywhere EPA's depth is no deeper than
    ours (its polytope lies inside the solid). Coal's pair is checked to be the radial
    value, and to differ from ours wherever a cap is nearer."""
    coal = _coal()
    eps, n_in, n_cap = 1e-6, 0, 0
    for ours, theirs, R, c, W, _ in _cases("cylinder", 24, coal):
        d = S.signed_distance(ours, S.to_local(R, c, W))
        side, cap = _cylinder_parts(ours, R, c, W)
        i = (side > 0) & (cap > 0)
        assert np.max(np.abs(d[i] + np.minimum(side, cap)[i])) < 1e-12
        pair, _ = _coal_distance(coal, theirs, R, c, coal.Sphere(0.0), W[:, i])
        assert np.max(np.abs(pair + side[i])) < 1e-9  # coal's pair: radial only
        nearer = cap[i] < side[i] - 1e-3
        assert np.all(pair[nearer] < d[i][nearer] - 1e-3)
        epa, _ = _coal_distance(coal, theirs, R, c, coal.Ellipsoid(eps, eps, eps), W[:, i])
        gap, off_axis = epa - (d[i] - eps), side[i] < ours.radius - 0.01
        assert gap.min() > -1e-12 and gap[off_axis].max() < 1e-5
        n_in, n_cap = n_in + i.sum(), n_cap + nearer.sum()
    assert n_in > 1000 and n_cap > 100


@pytest.mark.parametrize("kind", KINDS)
def test_sphere_distance_agrees_with_coal(kind):
    """A robot sphere of radius 0-0.2 m against each shape: coal's sphere-shape distance,
    within 1e-9 m, separated or penetrating (for the cylinder only spheres whose centre
    is outside, where coal's routine is our definition)."""
    coal = _coal()
    rng = np.random.default_rng(5)
    for ours, theirs, R, c, W, _ in _cases(kind, 7, coal, n_shapes=4):
        rs = rng.uniform(0.0, 0.2, W.shape[1])
        d = S.sphere_distance(ours, S.to_local(R, c, W), rs)
        ref = np.array([_coal_distance(coal, theirs, R, c, coal.Sphere(r), w[:, None])[0][0]
                        for r, w in zip(rs, W.T)])
        keep = d + rs > 0 if kind == "cylinder" else np.ones(d.shape, bool)
        assert np.max(np.abs(d - ref)[keep]) < 1e-9 and (ref[keep] < 0).sum() > 20


def test_segment_point_distance_agrees_with_coal():
    """Random world segments: coal's distance to a zero-radius capsule along the segment;
    a point segment (a == b) is ``|p - a|``, a 1e-6 m one along x seen from (1, 0, 0)
    is 1 - 1e-6 m away (by hand: its far end is nearest); the CasADi form with symbolic
    ends equals the numpy one (1e-12 m)."""
    coal = _coal()
    rng = np.random.default_rng(3)
    A, B, P = rng.uniform(-1, 1, (3, 3, 300))
    req = coal.DistanceRequest()
    for a, b, p in zip(A.T, B.T, P.T):
        u = (b - a) / np.linalg.norm(b - a)
        x = np.cross(u, rng.normal(size=3))
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(u, x), u])  # local z along the segment
        ref = coal.distance(coal.Capsule(0.0, np.linalg.norm(b - a)),
                            coal.Transform3s(R, (a + b) / 2), coal.Sphere(0.0),
                            coal.Transform3s(np.eye(3), p), req, coal.DistanceResult())
        assert abs(S.segment_point_distance(a, b, p) - ref) < 1e-12
    assert np.allclose(S.segment_point_distance(A[:, 0], A[:, 0], P), np.linalg.norm(
        P - A[:, :1], axis=0), atol=1e-15, rtol=0)
    short = S.segment_point_distance(np.zeros(3), [1e-6, 0, 0], [1.0, 0, 0])
    assert abs(short - (1 - 1e-6)) < 1e-15
    a, b, p = ca.SX.sym("a", 3), ca.SX.sym("b", 3), ca.SX.sym("p", 3)
    f = ca.Function("seg", [a, b, p], [S.segment_point_distance(a, b, p, ca)],
                    ["a", "b", "p"], ["d"])
    assert not f.has_free()
    got = np.asarray(f.map(300)(A, B, P)).ravel()
    assert np.max(np.abs(got - S.segment_point_distance(A, B, P))) < 1e-12  # per column


def _sx_function(kind, shape, smooth=0.0):
    p = ca.SX.sym("p", 3)
    d = S.signed_distance(shape, p, ca, smooth)
    f = ca.Function(f"sd_{kind}", [p], [d], ["p"], ["d"])
    assert not f.has_free()
    return f


SHAPES = {"sphere": S.Sphere(0.4), "box": S.Box((0.3, 0.2, 0.5)), "plane": S.Plane(),
          "capsule": S.Capsule(0.2, 0.3), "cylinder": S.Cylinder(0.2, 0.5)}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("smooth", [0.0, 0.01])
def test_casadi_matches_numpy(kind, smooth):
    """An SX Function mapped over 1,000 points (with the centre, axis and segment points
    where a norm is 0) equals the numpy value to 1e-12 m; its gradient is finite."""
    P = np.random.default_rng(11).uniform(-1, 1, (3, 1000))
    P[:, :3] = np.array([[0, 0, 0], [0, 0, 0.1], [0, 0, 0.24]]).T  # centre, axis, axis
    f = _sx_function(kind, SHAPES[kind], smooth)
    got = np.asarray(f.map(1000)(P)).ravel()
    assert np.max(np.abs(got - S.signed_distance(SHAPES[kind], P, smooth=smooth))) < 1e-12
    p = ca.SX.sym("p", 3)
    g = ca.Function("g", [p], [ca.jacobian(f(p), p)]).map(1000)(P)
    assert np.all(np.isfinite(np.asarray(g)))


def _gradients(shape, R, c, W):
    """CasADi's gradient of the world-frame signed distance at each column of W."""
    p = ca.SX.sym("p", 3)
    d = S.signed_distance(shape, S.to_local(R, c, p), ca)
    return np.asarray(ca.Function("grad", [p], [ca.jacobian(d, p).T]).map(W.shape[1])(W))


@pytest.mark.parametrize("kind", KINDS)
def test_gradient_is_the_unit_vector_from_the_closest_point(kind):
    """Outside: grad d = (p - s) / |p - s| for coal's witness point s on the shape.
    Inside: grad d = (s - p) / |s - p| (d = -|p - s|), with coal's witness for sphere,
    box, half-space and capsule and for the cylinder the nearer of the brute-force side
    and cap normals. Points within 1e-3 m of the surface are left out (the witness
    direction loses digits there); tolerance 1e-8."""
    coal = _coal()
    for ours, theirs, R, c, W, _ in _cases(kind, 31, coal, n_shapes=3, n_points=400):
        ref, s = _coal_distance(coal, theirs, R, c, coal.Sphere(0.0), W)
        g = _gradients(ours, R, c, W)
        want = (W - s) / np.linalg.norm(W - s, axis=0) * np.sign(ref)
        if kind == "cylinder":
            side, cap = _cylinder_parts(ours, R, c, W)
            radial = W.T - c - ((W.T - c) @ R[:, 2])[:, None] * R[:, 2]
            inner = np.where((side < cap)[:, None], radial / np.linalg.norm(radial, axis=1)[
                :, None], np.sign((W.T - c) @ R[:, 2])[:, None] * R[:, 2]).T
            want[:, ref < 0] = inner[:, ref < 0]
        k = np.abs(ref) > 1e-3
        assert k.sum() > 300 and np.max(np.abs(g - want)[:, k]) < 1e-8


def test_gradient_is_continuous_across_edge_and_corner_regions():
    """Outside a box (half-extents 0.3, 0.2, 0.1 m), a = 0.05 m off a face: the points
    (hx + a, hy -+ delta, 0) lie in the +x face's region (gradient e_x) and in the edge
    region (gradient (a, delta, 0) / |.|, by hand); the gap shrinks like delta / a as
    delta -> 0. The same across the corner region's boundary and the cylinder's rim
    (radius 0.6, half-length 0.25 m) from the side and the cap."""
    box, cyl = S.Box((0.3, 0.2, 0.1)), S.Cylinder(0.6, 0.25)
    a, I, z = 0.05, np.eye(3), np.zeros(3)
    deltas = 10.0 ** -np.arange(2, 9)
    pairs = [(box, lambda t: (0.3 + a, 0.2 + t, 0.0)),          # face +x | edge
             (box, lambda t: (0.3 + a, 0.2 + a, 0.1 + t)),      # edge | corner
             (cyl, lambda t: (0.6 + a, 0.0, 0.25 + t)),         # side | rim
             (cyl, lambda t: (0.6 + t, 0.0, 0.25 + a))]         # cap | rim
    for shape, point in pairs:
        gaps = []
        for t in deltas:
            g = _gradients(shape, I, z, np.array([point(-t), point(t)]).T)
            assert np.allclose(np.linalg.norm(g, axis=0), 1.0, atol=1e-12)
            gaps.append(np.linalg.norm(g[:, 1] - g[:, 0]))
        assert np.all(np.array(gaps) <= 1.01 * deltas / a) and gaps[-1] < 1e-6
    # at the surface edge itself d is only continuous: the limit depends on the direction
    for th in (0.1, 0.7, 1.4):
        e = np.array([np.cos(th), np.sin(th), 0.0])
        g = _gradients(box, I, z, (np.array([0.3, 0.2, 0.0]) + 1e-7 * e)[:, None])
        assert np.allclose(g[:, 0], e, atol=1e-9)


def test_inside_kinks_and_zero_norms():
    """Documented behaviour inside: on a box's medial plane (|x| - hx = |y| - hy,
    half-extents 0.5, 0.25, 1 m) CasADi gives the mean of the two face normals, which
    jump by sqrt(2) across it; at the sphere centre, on the capsule segment and on the
    cylinder axis (a side-nearest point) the gradient is 0, not NaN; just off it, a unit
    vector."""
    I, z = np.eye(3), np.zeros(3)
    box = S.Box((0.5, 0.25, 1.0))  # binary fractions: |x| - hx = |y| - hy exactly
    g = _gradients(box, I, z, np.array([[0.375, 0.125, 0.0], [0.375 + 1e-6, 0.125, 0.0],
                                        [0.375 - 1e-6, 0.125, 0.0]]).T)
    assert np.allclose(g.T, [[0.5, 0.5, 0], [1, 0, 0], [0, 1, 0]], atol=1e-12)
    for shape, at in [(S.Sphere(0.4), (0, 0, 0)), (S.Capsule(0.2, 0.3), (0, 0, 0.1)),
                      (S.Cylinder(0.2, 0.5), (0, 0, 0.1))]:
        g = _gradients(shape, I, z, np.array([at, np.add(at, (1e-9, 0, 0))]).T)
        assert np.allclose(g.T, [[0, 0, 0], [1, 0, 0]], atol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_smoothing_is_a_lower_bound_within_eps(kind):
    """``smooth = eps``: d - eps <= d_smooth <= d everywhere, the error reaching 0.99 eps
    far from the centre, segment or axis (the bound is tight); the box and the plane are
    unchanged, and the box keeps slope 1 just outside a face."""
    eps, shape = 0.01, SHAPES[kind]
    P = np.random.default_rng(2).uniform(-3, 3, (3, 5000))
    d, ds = S.signed_distance(shape, P), S.signed_distance(shape, P, smooth=eps)
    err = d - ds
    if kind in ("box", "plane"):
        assert np.array_equal(d, ds)
        g = _sx_function(kind, shape, eps)
        p = ca.SX.sym("p", 3)
        assert np.allclose(np.asarray(ca.Function("g", [p], [ca.jacobian(g(p), p)])(
            [0.3 + 1e-9, 0.0, 0.0])), [[1, 0, 0]] if kind == "box" else [[0, 0, 1]])
        return
    assert err.min() >= -1e-15 and err.max() <= eps and err.max() > 0.99 * eps
    f = _sx_function(kind, shape, eps)
    p = ca.SX.sym("p", 3)
    grad = ca.Function("g", [p], [ca.jacobian(f(p), p)])
    for t in (1e-3, 1e-5, 1e-7):  # C1 at the centre / segment / axis: |g| ~ t / eps
        assert np.linalg.norm(np.asarray(grad([t, 0.0, 0.0]))) <= 1.01 * t / eps


def _ipopt(x, f, g, x0, lbg):
    solver = ca.nlpsol("ipopt_shapes", "ipopt", {"x": x, "f": f, "g": g},
                       {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False})
    sol = solver(x0=x0, lbg=lbg)
    return solver.stats()["return_status"], np.asarray(sol["x"]).ravel()


def test_ipopt_converges_at_a_box_corner():
    """A rotated box (half-extents 0.3, 0.2, 0.1 m): IPOPT minimising the signed
    distance of a point kept at >= 0.05 m, from 0.16 m off a corner, stops on the
    clearance 0.05 m (1e-6) in the corner's region; and projecting the point 0.02 m off
    the corner along (1, 1, 1)/sqrt(3) onto the clearance ends, by hand, 0.05 m off the
    corner along the same line (and likewise for an edge)."""
    rng = np.random.default_rng(9)
    R, c, h = _rotation(rng), np.array([0.5, -0.2, 0.3]), np.array([0.3, 0.2, 0.1])
    box, x = S.Box(h), ca.SX.sym("x", 3)
    d = S.signed_distance(box, S.to_local(R, c, x), ca)
    corner = c + R @ h
    status, xs = _ipopt(x, d, d, corner + R @ [0.1, 0.08, 0.09], 0.05)
    local = S.to_local(R, c, xs)
    assert status == "Solve_Succeeded" and np.all(np.abs(local) > h)
    assert abs(S.signed_distance(box, local) - 0.05) < 1e-6
    edge = (np.array([0.6, 0.8, 0.0]), h * [1, 1, 0.3])  # a point on the edge along z
    for u, at in [(np.ones(3) / np.sqrt(3), h), edge]:
        target = c + R @ (at + 0.02 * u)
        status, xs = _ipopt(x, ca.sumsqr(x - target), d, target, 0.05)
        assert status == "Solve_Succeeded"
        assert np.linalg.norm(xs - (c + R @ (at + 0.05 * u))) < 1e-6
        assert abs(S.signed_distance(box, S.to_local(R, c, xs)) - 0.05) < 1e-6


def test_to_local_inverts_the_pose():
    """``to_local(R, c, R p + c) = p`` for (3,), (3, N) numpy and a CasADi column."""
    rng = np.random.default_rng(4)
    R, c, P = _rotation(rng), rng.normal(size=3), rng.normal(size=(3, 5))
    assert np.allclose(S.to_local(R, c, R @ P + c[:, None]), P, atol=1e-14)
    assert np.allclose(S.to_local(R, c, R @ P[:, 0] + c), P[:, 0], atol=1e-14)
    p = ca.SX.sym("p", 3)
    f = ca.Function("local", [p], [S.to_local(R, c, p)])
    assert np.allclose(np.asarray(f(R @ P[:, 1] + c)).ravel(), P[:, 1], atol=1e-14)


@pytest.mark.parametrize("make, field", [
    (lambda: S.Sphere(0.0), "radius"), (lambda: S.Sphere(-1.0), "radius"),
    (lambda: S.Sphere(float("nan")), "radius"), (lambda: S.Box((1.0, 2.0)), "half_extents"),
    (lambda: S.Box((1.0, 0.0, 1.0)), "half_extents"),
    (lambda: S.Box((1.0, float("inf"), 1.0)), "half_extents"),
    (lambda: S.Capsule(0.0, 1.0), "radius"),
    (lambda: S.Capsule(1.0, -0.1), "half_length"),
    (lambda: S.Cylinder(-1.0, 1.0), "radius"),
    (lambda: S.Cylinder(1.0, 0.0), "half_length"),
])
def test_bad_sizes_name_the_field(make, field):
    with pytest.raises(ValueError, match=f"field '{field}'"):
        make()


def test_sizes_are_kept_as_floats_and_bad_calls_fail():
    box = S.Box(np.array([1, 2, 3]))
    assert box.half_extents == (1.0, 2.0, 3.0) and hash(box) == hash(S.Box((1, 2, 3)))
    with pytest.raises(ValueError, match="smooth"):
        S.signed_distance(box, np.zeros(3), smooth=-1.0)
    with pytest.raises(TypeError, match="unknown shape"):
        S.signed_distance(object(), np.zeros(3))
