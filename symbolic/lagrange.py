"""Lagrange-Euler inverse dynamics of a serial chain (paper eqs. (8)-(11)), CasADi SX.

The reference formulation, built from 4x4 homogeneous transforms only (no link
velocities, no recursion), in the notation of Fu, Gonzalez and Lee (1987, ch. 3)
that the paper's eqs. (8)-(11) follow (Saramago et al.):

    tau_i = sum_k D_ik qdd_k + sum_k sum_m h_ikm qd_k qd_m + G_i          (8)
    D_ik  = sum_{j >= max(i,k)} Tr(U_jk J_j U_ji^T)                         (9)
    h_ikm = sum_{j >= max(i,k,m)} Tr(U_jkm J_j U_ji^T)                      (10)
    G_i   = sum_{j >= i} -m_j g^T U_ji r_j,   g = [0, 0, -gravity, 0]^T     (11)

with ``T_0^i`` the pose of link frame i (``robot.py``), ``U_ij = dT_0^i/dq_j =
T_0^j Q_j T_j^i`` (zero for j > i; ``Q_j = [[a_j]x, 0; 0, 0]`` the derivative operator
of a turn about joint j's axis ``a_j``, which is the same vector in link frame j),
``U_ijk = dU_ij/dq_k`` and ``J_i`` the 4x4 pseudo-inertia of link i about the origin
of link frame i, ``r_j = [com_j; 1]``. Indices here are 0-based, the paper's are
1-based (its frames are the DH frames; with the inertials moved into them, the sums
are the same). Only the joint rotation ``Rot(a, q)`` is shared with ``kinematics``;
nothing is shared with the RNEA of ``dynamics``.

The velocity products are summed inside the trace, ``h_i = sum_j Tr(W_j J_j U_ji^T)``
with ``W_j = sum_k sum_m U_jkm qd_k qd_m`` -- the same sum as eq. (10), by linearity
of the trace, with j^2 times fewer 4x4 products.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .kinematics import axis_rotation
from .robot import Robot


def _q_times(a: np.ndarray, M):
    """``Q M`` for the derivative operator ``Q = [[a]x, 0; 0, 0]`` of a turn about the
    unit axis ``a`` (for a = z: ``Q = [[0,-1,0,0],[1,0,0,0],0,0]``)."""
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    rows = []
    for r in range(3):
        terms = [M[k, :] if K[r, k] == 1.0 else -M[k, :] if K[r, k] == -1.0 else K[r, k] * M[k, :]
                 for k in range(3) if K[r, k] != 0.0]
        rows.append(sum(terms[1:], terms[0]) if terms else ca.SX.zeros(1, M.shape[1]))
    return ca.vertcat(*rows, ca.SX.zeros(1, M.shape[1]))


def pseudo_inertia(robot: Robot, i: int) -> np.ndarray:
    """Pseudo-inertia ``J_i = int [r; 1][r; 1]^T dm`` of link i about its origin, 4x4.

    From the inertia tensor ``I_c`` about the centre of mass ``c`` (link frame i axes):
    the second moment about the centre is ``S_c = tr(I_c)/2 E - I_c``, shifted to the
    origin ``S = S_c + m c c^T``, and ``J = [[S, m c], [m c^T, m]]`` [kg, kg m, kg m^2].
    """
    m, c, Ic = robot.mass[i], robot.com[i], robot.inertia[i]
    S = 0.5 * np.trace(Ic) * np.eye(3) - Ic + m * np.outer(c, c)
    J = np.zeros((4, 4))
    J[:3, :3] = S
    J[:3, 3] = J[3, :3] = m * c
    J[3, 3] = m
    return J


def _local(robot: Robot, q) -> list:
    """``A_i = origins[i] Rot(axes[i], q_i)``: link frame i in link frame i-1 (4x4 SX)."""
    out = []
    for i in range(robot.n_joints):
        O = robot.origins[i]
        R = ca.mtimes(ca.DM(O[:3, :3]), axis_rotation(robot.axes[i], q[i]))
        out.append(ca.vertcat(ca.horzcat(R, ca.DM(O[:3, 3])), ca.horzcat(0, 0, 0, 1)))
    return out


def _chain(A: list) -> list:
    """``T[a][b] = A_{a+1} ... A_b`` (link frame b in link frame a) for 0 <= a <= b < n."""
    n = len(A)
    T = [[None] * n for _ in range(n)]
    for a in range(n):
        T[a][a] = ca.SX.eye(4)
        for b in range(a + 1, n):
            T[a][b] = A[b] if b == a + 1 else ca.mtimes(T[a][b - 1], A[b])
    return T


def _derivatives(robot: Robot, q):
    """``U[j][k] = dT_0^j/dq_k`` and ``U2[j][k][m] = d^2 T_0^j/dq_k dq_m``.

    Lists over links j = 0..n-1 and joints k, m <= j (entries with k or m > j are zero
    and are left out); ``U[j][k] = T_0^k Q_k T_k^j`` and ``U2[j][k][m] =
    T_0^k Q_k T_k^m Q_m T_m^j`` for k <= m, symmetric.
    """
    n = robot.n_joints
    A = _local(robot, q)
    T = _chain(A)
    L = [ca.mtimes(A[0], T[0][k]) for k in range(n)]  # T_0^k, link k in the base frame
    Q = lambda k, M: _q_times(robot.axes[k], M)  # noqa: E731
    U = [[ca.mtimes(L[k], Q(k, T[k][j])) for k in range(j + 1)] for j in range(n)]
    U2 = [[[None] * (j + 1) for _ in range(j + 1)] for j in range(n)]
    for j in range(n):
        for k in range(j + 1):
            TQ = ca.mtimes(L[k], Q(k, ca.SX.eye(4)))  # T_0^k Q_k
            for m in range(k, j + 1):
                U2[j][k][m] = ca.mtimes(ca.mtimes(TQ, T[k][m]), Q(m, T[m][j]))
                U2[j][m][k] = U2[j][k][m]
    return U, U2


def _trace_abt(A, B):
    """``Tr(A B^T) = sum(A .* B)``."""
    return ca.sum1(ca.sum2(A * B))


def _terms(robot: Robot, q, qd):
    """Rigid-body ``D`` (n x n, no motor inertia), ``h`` (n x 1) and ``G`` (n x 1) as SX."""
    U, U2 = _derivatives(robot, q)
    n = robot.n_joints
    Js = [ca.DM(pseudo_inertia(robot, j)) for j in range(n)]
    UJ = [[ca.mtimes(U[j][k], Js[j]) for k in range(j + 1)] for j in range(n)]
    # eq. (9): D_ik = sum_{j >= max(i,k)} Tr(U_jk J_j U_ji^T)
    D = ca.SX.zeros(n, n)
    for i in range(n):
        for k in range(i, n):
            D[i, k] = sum(_trace_abt(UJ[j][k], U[j][i]) for j in range(k, n))
            D[k, i] = D[i, k]
    # eq. (10), velocity products summed inside the trace (module docstring)
    h = ca.SX.zeros(n)
    for j in range(n):
        W = sum(U2[j][k][m] * (qd[k] * qd[m]) for k in range(j + 1) for m in range(j + 1))
        WJ = ca.mtimes(W, Js[j])
        for i in range(j + 1):
            h[i] += _trace_abt(WJ, U[j][i])
    # eq. (11): G_i = -sum_j m_j g^T U_ji r_j
    g = ca.DM([0.0, 0.0, -robot.gravity, 0.0])
    G = ca.SX.zeros(n)
    for j in range(n):
        if robot.mass[j] == 0.0:
            continue
        r = ca.DM(np.append(robot.com[j], 1.0))
        for i in range(j + 1):
            G[i] -= robot.mass[j] * ca.mtimes(g.T, ca.mtimes(U[j][i], r))
    return D, h, G


def lagrange_torques(robot: Robot, q, qd, qdd):
    """Rigid-body joint torques by eq. (8), ``D(q) qdd + h(q, qd) + G(q)``.

    Parameters
    ----------
    robot : Robot
    q, qd, qdd : SX, shape (n, 1)
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].

    Returns
    -------
    SX, shape (n, 1)
        Torques [N m] of the links alone: no motor inertia, no friction
        (``dynamics.joint_torques`` adds both).
    """
    D, h, G = _terms(robot, q, qd)
    return ca.mtimes(D, qdd) + h + G


def lagrange_terms(robot: Robot) -> ca.Function:
    """Function ``lagrange_terms`` ('q', 'qd' (n,)) -> ('D' n x n, 'h' (n,), 'G' (n,)).

    ``D`` is the inertia matrix of eq. (9) plus the motor inertia ``I_m`` on its
    diagonal [kg m^2], ``h`` the Coriolis and centripetal torques of eq. (10) [N m]
    and ``G`` the gravity torques of eq. (11) [N m], so that without friction
    ``tau = D qdd + h + G``.
    """
    q, qd = ca.SX.sym("q", robot.n_joints), ca.SX.sym("qd", robot.n_joints)
    D, h, G = _terms(robot, q, qd)
    D = D + ca.diag(ca.DM(robot.motor_inertia))
    f = ca.Function("lagrange_terms", [q, qd], [D, h, G], ["q", "qd"], ["D", "h", "G"])
    assert not f.has_free()
    return f
