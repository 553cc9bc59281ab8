"""Robot description: a 6-joint revolute arm in standard Denavit-Hartenberg form.

The description is plain data (numpy arrays), validated on construction. Frame ``i``
is attached to the far end of link ``i`` by the standard DH convention

    A_i(q_i) = Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),

the flange frame is frame 6, and each link's centre of mass ``com[i]`` and inertia
tensor ``inertia[i]`` (about the centre of mass) are expressed in frame ``i``.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

N_JOINTS = 6
GRAVITY = 9.81  # m/s^2, DESIGN section 2: along -z of the base frame

# Coulomb friction at rest, one definition for every implementation (compiled model,
# numpy references, the refinement's exact re-evaluation): a joint whose speed is at
# most QD_REST is at rest and its Coulomb term f_c sign(qd) is 0. A NURBS at rest
# evaluates to |qd| ~ 1e-17 rad/s in one implementation and exactly 0 in another;
# without the dead band, sign() would add +-f_c there at random.
QD_REST = 1e-9  # rad/s


def _vec(name: str, value, n: int = N_JOINTS) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise ValueError(f"robot field '{name}': expected {n} values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"robot field '{name}': values must be finite")
    return arr


@dataclass(frozen=True)
class Robot:
    """A serial arm of six revolute joints.

    Parameters
    ----------
    name : str
    a, alpha, d, theta : ndarray, shape (6,)
        Standard DH parameters: link length a [m], twist alpha [rad], offset d [m],
        joint-angle offset theta [rad] (added to the joint variable).
    mass : ndarray, shape (6,)
        Link masses [kg], >= 0.
    com : ndarray, shape (6, 3)
        Centre of mass of link i in frame i [m].
    inertia : ndarray, shape (6, 3, 3)
        Inertia tensor of link i about its centre of mass, axes of frame i [kg m^2];
        symmetric positive semi-definite.
    motor_inertia : ndarray, shape (6,)
        Reflected (link-side) rotor inertia [kg m^2], added to the diagonal of the
        joint-space inertia matrix (gear ratio 1, DESIGN section 2).
    fc, fd : ndarray, shape (6,)
        Coulomb [N m] and viscous [N m s/rad] friction coefficients, eq. (12).
    q_max, qd_max, qdd_max, jerk_max, tau_max : ndarray, shape (6,)
        Symmetric limits |q| <= q_max [rad], |qd| <= qd_max [rad/s],
        |qdd| <= qdd_max [rad/s^2], |q'''| <= jerk_max [rad/s^3], |tau| <= tau_max [N m].
    gravity : float
        Magnitude of gravity along -z of the base frame [m/s^2].
    """

    name: str
    a: np.ndarray
    alpha: np.ndarray
    d: np.ndarray
    theta: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    motor_inertia: np.ndarray
    fc: np.ndarray
    fd: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray
    jerk_max: np.ndarray
    tau_max: np.ndarray
    gravity: float = GRAVITY
    extra: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        for k in ("a", "alpha", "d", "theta", "mass", "motor_inertia", "fc", "fd",
                  "q_max", "qd_max", "qdd_max", "jerk_max", "tau_max"):
            set_(k, _vec(k, getattr(self, k)))
        com = np.asarray(self.com, dtype=float)
        if com.shape != (N_JOINTS, 3) or not np.all(np.isfinite(com)):
            raise ValueError(f"robot field 'com': expected finite shape (6, 3), got {com.shape}")
        set_("com", com)
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape == (N_JOINTS, 3):  # principal moments only
            inertia = np.array([np.diag(r) for r in inertia])
        if inertia.shape != (N_JOINTS, 3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError("robot field 'inertia': expected finite shape (6, 3, 3) or (6, 3)")
        for i, I in enumerate(inertia):
            if not np.allclose(I, I.T, atol=1e-12):
                raise ValueError(f"robot field 'inertia[{i}]': tensor is not symmetric")
            if np.linalg.eigvalsh(I).min() < -1e-12:
                raise ValueError(f"robot field 'inertia[{i}]': tensor is not positive semi-definite")
        set_("inertia", inertia)
        for k in ("mass", "motor_inertia", "fc", "fd"):
            v = getattr(self, k)
            if np.any(v < 0):
                j = int(np.argmax(v < 0))
                raise ValueError(f"robot field '{k}[{j}]': must be >= 0, got {v[j]}")
        for k in ("q_max", "qd_max", "qdd_max", "jerk_max", "tau_max"):
            v = getattr(self, k)
            if np.any(v <= 0):
                j = int(np.argmax(v <= 0))
                raise ValueError(f"robot field '{k}[{j}]': limit must be > 0, got {v[j]}")
        if not (np.isfinite(self.gravity) and self.gravity >= 0):
            raise ValueError("robot field 'gravity': must be finite and >= 0")
        set_("gravity", float(self.gravity))

    @property
    def limits(self) -> dict:
        """Limits by quantity name: ``{'q': q_max, 'qd': ..., 'tau': tau_max}``."""
        return {"q": self.q_max, "qd": self.qd_max, "qdd": self.qdd_max,
                "jerk": self.jerk_max, "tau": self.tau_max}

    def with_payload(self, mass: float, r: np.ndarray) -> "Robot":
        """This robot with a point mass ``mass`` [kg] rigidly attached to link 6.

        ``r`` is the payload position in the flange frame [m]. Link 6's mass, centre
        of mass and inertia (parallel-axis theorem) become those of the composite body.
        """
        r = np.asarray(r, dtype=float).reshape(3)
        if mass <= 0:
            return self
        m6, c6, I6 = self.mass[5], self.com[5], self.inertia[5]
        m = m6 + mass
        c = (m6 * c6 + mass * r) / m

        def shift(mk, ck):  # inertia of point mass / body about new centre c
            dv = ck - c
            return mk * (dv @ dv * np.eye(3) - np.outer(dv, dv))

        I = I6 + shift(m6, c6) + shift(mass, r)
        masses, coms, inertias = self.mass.copy(), self.com.copy(), self.inertia.copy()
        masses[5], coms[5], inertias[5] = m, c, I
        return replace(self, mass=masses, com=coms, inertia=inertias)

    def to_dict(self) -> dict:
        out = {}
        for f in fields(self):
            if f.name == "extra":
                continue
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


def puma560() -> Robot:
    """The PUMA 560 of the paper: Tables I (DH), II (inertials), III (limits).

    Interpretations (DESIGN section 2):
    - Table III's q^max (320, 250, 270, 280, 200, 532 deg) are joint *ranges*; the
      bound used is half of each.
    - Table II gives link 1 no mass ("-") and only Izz = 0.35 kg m^2; it is used as
      written, in frame 1 (whose z axis is perpendicular to joint 1's axis, so this
      term does not load joint 1; joint 1's own rotor inertia I_m = 1.14 does).
    - I_m is the reflected link-side motor inertia (gear ratio 1).
    - Friction: eq. (12) with f_c and f_d of section 5.
    """
    deg = np.pi / 180.0
    return Robot(
        name="puma560",
        # Table I
        a=[0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0],
        alpha=np.array([-90.0, 0.0, -90.0, 90.0, -90.0, 0.0]) * deg,
        d=[0.0, 0.0, 0.1254, 0.4318, 0.0, 0.0],
        theta=np.zeros(6),
        # Table II
        mass=[0.0, 18.5, 4.8, 0.94, 0.54, 0.10],
        com=[[0.0, 0.0, 0.0],
             [0.068, 0.006, -0.016],
             [0.0, -0.070, 0.014],
             [0.0, 0.0, -0.019],
             [0.0, 0.0, 0.0],
             [0.0, 0.0, 0.032]],
        inertia=[[0.0, 0.0, 0.35],
                 [0.13, 0.524, 0.539],
                 [0.066, 0.0125, 0.086],
                 [1.8e-3, 1.8e-3, 1.3e-3],
                 [0.3e-3, 0.3e-3, 0.4e-3],
                 [0.15e-3, 0.15e-3, 0.04e-3]],
        motor_inertia=[1.140, 4.710, 0.830, 0.200, 0.179, 0.193],
        # Section 5, eq. (12)
        fc=[0.058, 0.058, 0.058, 0.056, 0.056, 0.056],
        fd=[0.0005, 0.0005, 0.000472, 0.000382, 0.000382, 0.000382],
        # Table III (q: half of the stated range)
        q_max=np.array([320.0, 250.0, 270.0, 280.0, 200.0, 532.0]) * deg / 2,
        qd_max=np.array([82.0, 74.0, 122.0, 228.0, 241.0, 228.0]) * deg,
        qdd_max=np.array([286.0, 286.0, 572.0, 572.0, 572.0, 572.0]) * deg,
        jerk_max=np.full(6, 60.0) * deg,
        tau_max=[77.0, 133.0, 66.0, 13.0, 12.0, 13.0],
    )
