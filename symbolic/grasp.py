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
sign). At rest with the contact line vertical this gives ``F1 = F2 = m g / (2 mu)``;
accelerating upward by ``a``, ``m (g + a) / (2 mu)``.

The tangential load. The paper's grasp is planar (Fig. 5, the plane yz): the load
component ``L_x`` along the third axis of the finger faces is dropped, so the friction
demand is ``|L_z|``. On the paper's own task that makes the lower force bound
degenerate: the start and goal hold the contact line on opposite sides of horizontal
(``L_z`` is -4.02 N at the start and +6.92 N at the goal), so every motion passes
``L_z = 0``, where eq. (25) gives ``F1 + F2 = 0``, i.e. one finger pulls unless
``L_y`` vanishes at that very instant -- the motions meeting ``F_k >= 0`` form a set
of measure zero (measured: every front member of a paper run, and every refined
motion, goes below 0 by 1e-5 to 0.4 N at the crossing). Friction at the finger faces
acts in their whole tangent plane (x and z for psi = 0), so by default the demand is
the in-plane magnitude ``|L_t| = sqrt(L_x^2 + L_z^2)`` (``Gripper.planar = False``):
the friction cone of the contacts, exact for psi = 0 and equal to the paper's model
whenever ``L_x = 0``; for tilted contacts (psi != 0) ``L_x`` is added to the
contact-line demand as if carried the same way (an approximation). ``planar = True``
is the paper's model as written.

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


def force_coefficients(gripper) -> tuple[tuple[float, float], tuple[float, float]]:
    """``((a1, b1), (a2, b2))`` with ``F_k = a_k L_y + b_k L_t`` (eq. 25 solved), ``L_t``
    the tangential load the friction carries (module docstring)."""
    A, det = grasp_matrix(gripper)
    return (A[1, 1] / det, -A[0, 1] / det), (-A[1, 0] / det, A[0, 0] / det)


def tangential_load(gripper, load, fabs=np.abs, sqrt=np.sqrt):
    """The load friction must carry [N]: ``|L_z|`` (planar) or ``sqrt(L_x^2 + L_z^2)``."""
    if gripper.planar:
        return fabs(load[2])
    return sqrt(load[0] * load[0] + load[2] * load[2])


def finger_forces(gripper, load, fabs=np.abs, sqrt=np.sqrt):
    """Finger forces ``(F1, F2)`` [N] from the load ``L`` (3,) [N] in the gripper frame.

    Works on numpy arrays (``load`` shape (3, ...)) and on CasADi expressions (pass
    ``fabs=casadi.fabs, sqrt=casadi.sqrt``, or smooth versions for gradient-based
    solvers).
    """
    (a1, b1), (a2, b2) = force_coefficients(gripper)
    ly, lt = load[1], tangential_load(gripper, load, fabs, sqrt)
    return a1 * ly + b1 * lt, a2 * ly + b2 * lt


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
