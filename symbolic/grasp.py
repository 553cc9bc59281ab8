"""Grasp forces of a two-finger parallel gripper (paper section 2.4, DESIGN section 5).

The object (mass m, centre of gravity at ``r_G`` in the flange frame) moves with the
flange. Newton for the object, in the gripper frame (= flange frame: squeezing line
along y, contact line along z)::

    contact forces + m g = m a_G   =>   L = m (a_G - g)   (what the fingers supply)

``a_G`` is the acceleration of eq. (27), computed here from the flange's angular
velocity/acceleration and linear acceleration (``a_G = a_6 + w' x r + w x (w x r)``,
equivalent to eq. (27)'s ``J qdd + Jdot qd`` and checked against it in the tests).
The in-plane balance of eq. (25) is the 2x2 linear system

    [c1 + mu1 s1, -(c2 + mu2 s2)] [F1]   [ L_y ]
    [mu1 c1 - s1,   mu2 c2 - s2 ] [F2] = [|L_z|]

(c_k = cos psi_k, s_k = sin psi_k): the squeezing difference carries the load along
y, friction carries the load along the contact line. We take ``|L_z|`` because
friction opposes the tangential load whichever way it points (the paper writes one
sign); the out-of-plane component ``L_x`` is not part of the planar model (eq. 25)
and is ignored, as in the paper. At rest with the contact line vertical this gives
``F1 = F2 = m g / (2 mu)``; accelerating upward by ``a``, ``m (g + a) / (2 mu)``.
Eq. (26)'s grasp torque ``N`` is reported, not constrained.
"""
from __future__ import annotations

import numpy as np


def grasp_matrix(gripper):
    """The 2x2 matrix of eq. (25) and its determinant (numbers)."""
    (mu1, mu2), (p1, p2) = gripper.mu, gripper.psi
    A = np.array([[np.cos(p1) + mu1 * np.sin(p1), -(np.cos(p2) + mu2 * np.sin(p2))],
                  [mu1 * np.cos(p1) - np.sin(p1), mu2 * np.cos(p2) - np.sin(p2)]])
    det = np.linalg.det(A)
    if abs(det) < 1e-12:
        raise ValueError("gripper fields 'mu'/'psi': the grasp equations (25) are singular")
    return A, det


def finger_forces(gripper, load, fabs=np.abs):
    """Finger forces ``(F1, F2)`` [N] from the load ``L`` (3,) [N] in the gripper frame.

    Works on numpy arrays (``load`` shape (3, ...)) and on CasADi expressions (pass
    ``fabs=casadi.fabs``, or a smooth absolute value for gradient-based solvers).
    """
    A, det = grasp_matrix(gripper)
    ly, lz = load[1], fabs(load[2])
    f1 = (A[1, 1] * ly - A[0, 1] * lz) / det
    f2 = (A[0, 0] * lz - A[1, 0] * ly) / det
    return f1, f2


def grasp_torque(gripper, f1, f2, load, d_g: float):
    """Eq. (26): the torque the grasp transmits, ``r_A F1 (s1 - mu1 c1) - r_B F2 (s2 - mu2 c2)
    - d_G L_y`` [N m], ``d_G`` the distance of the object's centre from the squeezing line."""
    (mu1, mu2), (p1, p2), (ra, rb) = gripper.mu, gripper.psi, gripper.r_ab
    return (ra * f1 * (np.sin(p1) - mu1 * np.cos(p1))
            - rb * f2 * (np.sin(p2) - mu2 * np.cos(p2)) - d_g * load[1])


def object_specific_force(omega, omegad, acc, r, cross):
    """``a_G - g`` of a point ``r`` on the flange, given the flange's angular velocity,
    angular acceleration and specific force ``a_6 - g`` (all in the flange frame)."""
    return acc + cross(omegad, r) + cross(omega, cross(omega, r))
