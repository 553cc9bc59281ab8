"""What the interactive report shows, computed from a run folder (:mod:`motplan.report`).

- :func:`report_members`: every member of the run's fronts, one row each: the members
  of each algorithm's evolutionary front (``ALG:K``), then every refined motion (the
  refined picks ``ALG:refined``, the accepted front-polishing motions ``polish:J``,
  the accepted member refinements ``member:J``), with their objectives, whether they
  lie on the polished front (the non-dominated merge of the run's polishing),
  the fuzzy picks marked, and a trajectory record each;
- :func:`member_curves`: per member, curves on ``n_t`` evenly spaced instants of its
  motion from the numpy model (:mod:`symbolic.numeric`, the path ``motplan verify`` and
  the figures use): joint positions, velocities, accelerations and jerks, the tool
  centre point, the smallest signed clearance to each obstacle over the collision
  points, and the finger forces. All members at once: the NURBS basis on the common
  normalised grid is shared (one matrix product per member), and the kinematics run
  once on the stacked samples (measured on the default paper run, 809 members x 101
  instants: 0.9 s on the loaded 2-core machine, against 10 s member by member through
  ``physics_np``);
- :func:`pack_curves`: the curves for the page, quantised per member and channel to
  ``bits`` (lo/hi kept as float32), second differences along time (a curve is smooth,
  so they are small: measured on the default run, 1.25 MB compressed against 1.39 MB
  for first differences), zlib-compressed at level 1 (level 6: 10 % smaller, 7x the
  time).

The curves are for display (a modest grid; the dense verdicts are the certificates'),
and the table's minimum clearances are taken on the same grid.
"""
from __future__ import annotations

import base64
import zlib

import numpy as np

from refine.polish import nondominated
from symbolic import grasp, nurbs, obstacles
from symbolic.model import MAXIMIZE
from symbolic.numeric import link_frames_np, link_kinematics_np, point_np
from symbolic.trajectory import Parameterisation

from .record import RunRecord

N_T = 101  # instants per member, evenly spaced on [0, T] (display only)


def _f6(v) -> list | None:
    try:
        a = np.asarray(v, float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return a.tolist() if a.shape == (6,) and np.all(np.isfinite(a)) else None


def report_members(record: RunRecord, param: Parameterisation) -> list[dict]:
    """Rows of the report's table (module docstring): ``key``, ``source`` (the front or
    ``refined``), ``kind``, ``label``, ``f`` (6,), ``mu``, ``feasible``, ``pick`` (bool),
    ``polished`` (bool), ``record`` (DESIGN section-3 trajectory)."""
    rows = []
    for alg, e in record.algorithms.items():
        gd = e.front.g_best
        pick = e.pick.index
        for k, (x, f) in enumerate(zip(e.front.x, e.front.f)):
            f = _f6(f)
            if f is None:
                continue
            g = gd[k] if k < len(gd) else []
            rows.append({"key": f"{alg}:{k}", "source": alg, "kind": "member",
                         "label": f"{alg} front member {k}", "f": f,
                         "mu": None, "feasible": bool(e.feasible and max(g, default=0) <= 0),
                         "pick": k == pick, "polished": False, "index": k,
                         "record": param.to_record(np.asarray(x, float))})
    refined = []
    for alg, e in record.algorithms.items():
        r = e.refined
        if r is not None and r.accepted and r.solution is not None:
            refined.append((f"{alg}:refined", "refined pick", f"{alg} refined pick",
                            f"{alg}:{e.pick.index}", r.solution))
    for j, s in record.polish.accepted() if record.polish is not None else ():
        what = {"min_time": "minimum-time refinement",
                "end": f"end refinement ({s.objective})"}.get(s.kind, "polished member")
        st = s.start_member
        start = f"{st.algorithm}:{st.index}"
        refined.append((f"polish:{j}", what, f"{what} from {start}", start, s.refinement.solution))
    for _, j, m in record.accepted_member_refinements():
        refined.append((f"member:{j}", "refined member",
                        f"{m.member} refined ({m.scalarisation})", m.member, m.refinement.solution))
    for key, kind, label, start, s in refined:
        f = _f6(s.f)
        if f is None:
            continue
        rows.append({"key": key, "source": "refined", "kind": kind, "label": label, "f": f,
                     "mu": s.mu_avg, "feasible": s.max_constraint <= 0,
                     "pick": False, "polished": False, "index": None, "start": start,
                     "record": s.trajectory.to_json()})
    _mark_polished(rows)
    return rows


def _mark_polished(rows: list) -> None:
    """``polished``: the row lies on the polished front, the non-dominated set of the
    feasible evolutionary members and every refined motion (as the run's polished
    front, :attr:`motplan.record.PolishRecord.front`, with the member refinements merged in)."""
    idx = [i for i, r in enumerate(rows) if r["feasible"]]
    if not idx:
        return
    keep = nondominated(np.array([rows[i]["f"] for i in idx]), MAXIMIZE)
    for i in keep:
        rows[idx[i]]["polished"] = True


def member_curves(task, param: Parameterisation, records: list, n_t: int = N_T) -> dict:
    """Curves of every trajectory record (module docstring) at ``u = linspace(0, 1, n_t)``:
    ``t`` (K, n_t) [s] and ``q, qd, qdd, jerk`` (K, n_t, n), ``tool`` (K, n_t, 3) [m],
    ``clearance`` (K, n_t, n_obstacles) [m], ``forces`` (K, n_t, 2) [N], ``tilt`` (K, n_t,
    1) [deg] the kept-upright axis's angle (from vertical or from the load, as the
    task's ``upright`` says; (K, n_t, 0) without one).

    The records may differ in their knots and weights (the refinements' finer space,
    ``[refine] segments``): the basis is computed once per distinct (knots, weights),
    ``param``'s for the search's own."""
    K, n = len(records), task.robot.n_joints
    u = np.linspace(0.0, 1.0, n_t)
    T = np.array([float(r["duration"]) for r in records])
    P = np.empty((K, 4, n_t, n))
    groups: dict = {}
    for k, r in enumerate(records):
        groups.setdefault((tuple(map(float, r["knots"])), tuple(map(float, r["weights"])),
                           int(r["degree"])), []).append(k)
    for (knots, weights, degree), ks in groups.items():
        if np.array_equal(knots, param.knots) and np.array_equal(weights, param.weights):
            B = param.basis(u, None, 3)  # (4, n_t, n_ctrl), shared by the group
        else:
            B = nurbs.rational_basis(u, np.asarray(knots), np.asarray(weights), degree, 3)
        V = np.array([records[k]["control_points"] for k in ks], float).reshape(len(ks), -1, n)
        P[ks] = np.einsum("dmc,kcj->kdmj", B, V)  # (k, 4, n_t, n)
    scale = T[:, None, None, None] ** -np.arange(4)[None, :, None, None]
    P = P * scale
    q, qd, qdd, jerk = (P[:, d] for d in range(4))
    t = T[:, None] * u[None, :]
    Q, QD, QDD = (a.reshape(K * n_t, n) for a in (q, qd, qdd))
    kin = link_kinematics_np(task.dynamics_robot, Q, QD, QDD, flange_only=True)
    spec = grasp.object_specific_force(kin["flange_omega"], kin["flange_omegad"],
                                       kin["flange_acc"], task.payload_com, np.cross)
    f1, f2 = grasp.finger_forces(task.gripper, (task.payload_mass * spec).T)
    spheres = obstacles.collision_spheres(task)
    if all(i == n for i, _, _ in spheres):  # the flange's points only: no other frame needed
        pts = [point_np(task.robot, Q, off) for _, off, _ in spheres]
    else:
        frames = link_frames_np(task.robot, Q)
        pts = [frames[:, i, :3, :3] @ off + frames[:, i, :3, 3] for i, off, _ in spheres]
    tilt = np.zeros((K * n_t, 0))
    if task.upright is not None:  # the kept axis's angle [deg] from vertical or from the load
        from symbolic.reference import load_tilt, tilt_angle
        axis, _, rel = task.upright
        a = tilt_angle(task.robot, Q, axis) if rel == "vertical" else load_tilt(task.payload_mass * spec, axis)
        tilt = np.degrees(a)[:, None]
    tt = t.reshape(-1)
    cl = [np.min([obstacles.clearance(obs, obstacles.eccentricity(obs, p.T, tt, radius=r))
                  for p, (_, _, r) in zip(pts, spheres)], axis=0) for obs in task.obstacles]
    shape = (K, n_t)
    return {"t": t, "q": q, "qd": qd, "qdd": qdd, "jerk": jerk,
            "tool": pts[0].reshape(*shape, 3),
            "clearance": (np.stack(cl, axis=1) if cl else np.zeros((K * n_t, 0))).reshape(*shape, -1),
            "forces": np.stack([f1, f2], axis=1).reshape(*shape, 2),
            "tilt": tilt.reshape(*shape, -1)}


CHANNELS = ("q", "qd", "qdd", "jerk", "tool", "clearance", "forces", "tilt")


def channel_layout(curves: dict) -> list:
    """``[(name, width)]`` of the packed channels, in order."""
    return [(k, int(curves[k].shape[2])) for k in CHANNELS]


def pack_curves(curves: dict, bits: int = 8) -> dict:
    """The curves as the page reads them (module docstring): ``lo``, ``hi`` (K, C)
    float32 and ``data`` (K, C, n_t) unsigned ``bits``-bit deltas, each base64 of
    zlib-compressed little-endian bytes; ``layout``, ``n_t``, ``bits``."""
    A = np.concatenate([curves[k] for k in CHANNELS], axis=2)  # (K, n_t, C)
    A = np.transpose(A, (0, 2, 1))  # (K, C, n_t): time contiguous, for the deltas
    lo, hi = A.min(axis=2), A.max(axis=2)
    top = (1 << bits) - 1
    span = np.where(hi > lo, hi - lo, 1.0)
    Qv = np.rint((A - lo[..., None]) / span[..., None] * top).astype(np.int64)
    D = np.diff(np.diff(Qv, axis=2, prepend=0), axis=2, prepend=0) & top  # the page sums twice
    dtype = np.uint8 if bits <= 8 else np.uint16

    def b64(a):
        return base64.b64encode(zlib.compress(np.ascontiguousarray(a).astype(
            a.dtype.newbyteorder("<")).tobytes(), 1)).decode("ascii")

    return {"n_t": int(A.shape[2]), "bits": int(bits), "layout": channel_layout(curves),
            "lo": b64(lo.astype(np.float32)), "hi": b64(hi.astype(np.float32)),
            "data": b64(D.astype(dtype))}


def unpack_curves(packed: dict, K: int) -> np.ndarray:
    """Inverse of :func:`pack_curves` (what the page does), (K, C, n_t) float: for tests."""
    def raw(s, dtype):
        return np.frombuffer(zlib.decompress(base64.b64decode(s)), dtype=dtype)
    C = sum(w for _, w in packed["layout"])
    n_t, bits = packed["n_t"], packed["bits"]
    lo = raw(packed["lo"], "<f4").reshape(K, C).astype(float)
    hi = raw(packed["hi"], "<f4").reshape(K, C).astype(float)
    D = raw(packed["data"], "<u1" if bits <= 8 else "<u2").reshape(K, C, n_t).astype(np.int64)
    Qv = np.cumsum(np.cumsum(D, axis=2), axis=2) & ((1 << bits) - 1)
    return lo[..., None] + Qv / ((1 << bits) - 1) * (hi - lo)[..., None]
