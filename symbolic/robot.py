"""Robot description: a serial chain of n revolute joints (DESIGN section 2).

The description is plain data (numpy arrays), validated on construction. Joint ``i``
sits in the frame ``parent @ origins[i]`` (the parent is link ``i-1``'s frame, or the
base frame for joint 0) and turns about the unit axis ``axes[i]`` of that frame, so

    link frame i = parent frame @ origins[i] @ Rot(axes[i], q_i)        (URDF convention)

and the flange is ``link frame n-1 @ tip``. Each link's centre of mass ``com[i]`` and
inertia tensor ``inertia[i]`` (about the centre of mass) are expressed in link frame
``i``. Joint ranges are ``[q_lower, q_upper]`` (one-sided ranges allowed); velocity,
acceleration, jerk and torque limits are symmetric bounds.

A standard Denavit-Hartenberg table is one way to build the chain
(:meth:`Robot.from_dh`), a URDF file another (:func:`symbolic.urdf.load_urdf`).
The sines and cosines in the fixed transforms are snapped to exact -1, -0.5, 0, 0.5, 1
within 1e-12 (DESIGN section 8): ``cos(-pi/2)`` is 6e-17 in floating point, and the
generated code drops the dead terms only when it is exactly 0.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

GRAVITY = 9.81  # m/s^2, DESIGN section 2: along -z of the base frame

# Coulomb friction at rest, one definition for every implementation (compiled model,
# numpy references, the refinement's exact re-evaluation): a joint whose speed is at
# most QD_REST is at rest and its Coulomb term f_c sign(qd) is 0. A NURBS at rest
# evaluates to |qd| ~ 1e-17 rad/s in one implementation and exactly 0 in another;
# without the dead band, sign() would add +-f_c there at random.
QD_REST = 1e-9  # rad/s

_SNAP = 1e-12
_EXACT = (-1.0, -0.5, 0.0, 0.5, 1.0)
_VECTORS = ("mass", "motor_inertia", "fc", "fd", "q_lower", "q_upper",
            "qd_max", "qdd_max", "jerk_max", "tau_max")
_POSITIVE = ("qd_max", "qdd_max", "jerk_max", "tau_max")
_DH_KEYS = ("a", "alpha", "d", "theta")


def snap(v):
    """``v`` (a number or an array) with entries within 1e-12 of -1, -0.5, 0, 0.5 or 1
    replaced by that exact value (a float for a scalar input, else a new array)."""
    arr = np.array(v, dtype=float)
    for exact in _EXACT:
        arr[np.abs(arr - exact) < _SNAP] = exact
    return float(arr) if arr.ndim == 0 else arr


def rot_x(angle: float) -> np.ndarray:
    """Rotation about x by a fixed ``angle`` [rad], snapped, 3x3."""
    c, s = snap(np.cos(angle)), snap(np.sin(angle))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation about y by a fixed ``angle`` [rad], snapped, 3x3."""
    c, s = snap(np.cos(angle)), snap(np.sin(angle))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation about z by a fixed ``angle`` [rad], snapped, 3x3."""
    c, s = snap(np.cos(angle)), snap(np.sin(angle))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def z_to(axis) -> np.ndarray:
    """The smallest rotation taking z to the unit vector ``axis`` (3x3, snapped):
    identity for z, a half turn about x for -z, else a turn about ``z x axis``."""
    a = np.asarray(axis, dtype=float)
    if np.array_equal(a, [0.0, 0.0, 1.0]):
        return np.eye(3)
    if np.array_equal(a, [0.0, 0.0, -1.0]):
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross([0.0, 0.0, 1.0], a)
    s, c = np.linalg.norm(k), a[2]
    k = k / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return snap(c * np.eye(3) + s * K + (1 - c) * np.outer(k, k))


def transform(R=None, p=None) -> np.ndarray:
    """Homogeneous 4x4 transform from a rotation (3x3, default identity) and a
    translation (3,) [m] (default zero)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def dh_fixed(a: float, alpha: float, d: float) -> np.ndarray:
    """The fixed part ``M = Tz(d) Tx(a) Rx(alpha)`` of a standard DH transform, snapped."""
    return transform(rot_x(alpha), [a, 0.0, d])


def _vec(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))  # a scalar: the same value for every joint
    if arr.shape != (n,):
        raise ValueError(f"robot field '{name}': expected {n} values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        j = int(np.argmax(~np.isfinite(arr)))
        raise ValueError(f"robot field '{name}[{j}]': must be finite, got {arr[j]}")
    return arr


def _rigid(name: str, T) -> np.ndarray:
    """A 4x4 rigid transform (rotation part snapped) or a ValueError naming ``name``."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"robot field '{name}': expected a finite 4x4 transform, got shape {T.shape}")
    R = T[:3, :3]
    if (not np.allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-9) or np.linalg.det(R) < 0
            or not np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0])):
        raise ValueError(f"robot field '{name}': not a rigid transform (rotation must be "
                         "orthonormal with det +1, last row 0 0 0 1)")
    T = T.copy()
    T[:3, :3] = snap(R)
    return T


@dataclass(frozen=True, eq=False)
class Robot:
    """A serial arm of n >= 1 revolute joints (module docstring for the frames).

    Parameters
    ----------
    name : str
    origins : ndarray, shape (n, 4, 4)
        Fixed transform from link i-1's frame (the base frame for i = 0) to joint i's
        frame at q_i = 0 [m]; rotation parts are snapped.
    axes : ndarray, shape (n, 3)
        Joint axes in the joint frames (normalised on construction; snapped).
    tip : ndarray, shape (4, 4)
        Fixed transform from link n-1's frame to the flange frame [m] (the frame the
        tool offset and the payload are given in).
    mass : ndarray, shape (n,)
        Link masses [kg], >= 0.
    com : ndarray, shape (n, 3)
        Centre of mass of link i in link frame i [m].
    inertia : ndarray, shape (n, 3, 3) (or (n, 3): principal moments)
        Inertia tensor of link i about its centre of mass, axes of link frame i
        [kg m^2]; symmetric positive semi-definite.
    motor_inertia : ndarray, shape (n,)
        Reflected (link-side) rotor inertia [kg m^2], added to the diagonal of the
        joint-space inertia matrix (gear ratio 1, DESIGN section 2).
    fc, fd : ndarray, shape (n,)
        Coulomb [N m] and viscous [N m s/rad] friction coefficients, eq. (12).
    q_lower, q_upper : ndarray, shape (n,)
        Joint range ``q_lower <= q <= q_upper`` [rad], finite, lower < upper (need not
        be symmetric).
    qd_max, qdd_max, jerk_max, tau_max : ndarray, shape (n,)
        Symmetric limits |qd| <= qd_max [rad/s], |qdd| <= qdd_max [rad/s^2],
        |q'''| <= jerk_max [rad/s^3], |tau| <= tau_max [N m].
    gravity : float
        Magnitude of gravity along -z of the base frame [m/s^2].
    joint_names : tuple of str
        One distinct name per joint (URDF joint names; default "joint1", ...).
    dh : dict or None
        ``{"a", "alpha", "d", "theta"}`` arrays (n,) when built by :meth:`from_dh`
        (reports, the scenario echo and the DH compatibility properties), else None.
        Checked against ``origins`` and ``tip``.
    """

    name: str
    origins: np.ndarray
    axes: np.ndarray
    tip: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    motor_inertia: np.ndarray
    fc: np.ndarray
    fd: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray
    jerk_max: np.ndarray
    tau_max: np.ndarray
    gravity: float = GRAVITY
    joint_names: tuple = ()
    dh: dict | None = None

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        origins = np.asarray(self.origins, dtype=float)
        if origins.ndim != 3 or origins.shape[1:] != (4, 4) or origins.shape[0] < 1:
            raise ValueError(f"robot field 'origins': expected shape (n, 4, 4) with n >= 1, "
                             f"got {origins.shape}")
        n = origins.shape[0]
        set_("origins", np.array([_rigid(f"origins[{i}]", T) for i, T in enumerate(origins)]))
        set_("tip", _rigid("tip", self.tip))
        axes = np.asarray(self.axes, dtype=float)
        if axes.shape != (n, 3) or not np.all(np.isfinite(axes)):
            raise ValueError(f"robot field 'axes': expected finite shape ({n}, 3), got {axes.shape}")
        norm = np.linalg.norm(axes, axis=1)
        if np.any(norm < 1e-9):
            raise ValueError(f"robot field 'axes[{int(np.argmax(norm < 1e-9))}]': zero vector")
        off = np.abs(norm - 1.0) > 1e-12  # normalise only what is not unit already (idempotent)
        axes = axes.copy()
        axes[off] /= norm[off, None]
        set_("axes", snap(axes))
        for k in _VECTORS:
            set_(k, _vec(k, getattr(self, k), n))
        com = np.asarray(self.com, dtype=float)
        if com.shape != (n, 3) or not np.all(np.isfinite(com)):
            raise ValueError(f"robot field 'com': expected finite shape ({n}, 3), got {com.shape}")
        set_("com", com)
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape == (n, 3):  # principal moments only
            inertia = np.array([np.diag(r) for r in inertia])
        if inertia.shape != (n, 3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError(f"robot field 'inertia': expected finite shape ({n}, 3, 3) or ({n}, 3)")
        for i, I in enumerate(inertia):
            if not np.allclose(I, I.T, rtol=0, atol=1e-12):
                raise ValueError(f"robot field 'inertia[{i}]': tensor is not symmetric")
            if np.linalg.eigvalsh(I).min() < -1e-12:
                raise ValueError(f"robot field 'inertia[{i}]': tensor is not positive semi-definite")
        set_("inertia", inertia)
        for k in ("mass", "motor_inertia", "fc", "fd"):
            v = getattr(self, k)
            if np.any(v < 0):
                j = int(np.argmax(v < 0))
                raise ValueError(f"robot field '{k}[{j}]': must be >= 0, got {v[j]}")
        for k in _POSITIVE:
            v = getattr(self, k)
            if np.any(v <= 0):
                j = int(np.argmax(v <= 0))
                raise ValueError(f"robot field '{k}[{j}]': limit must be > 0, got {v[j]}")
        bad = self.q_upper <= self.q_lower
        if np.any(bad):
            j = int(np.argmax(bad))
            raise ValueError(f"robot field 'q_upper[{j}]': must exceed q_lower[{j}] "
                             f"({self.q_upper[j]:.6g} <= {self.q_lower[j]:.6g} rad)")
        if not (np.isfinite(self.gravity) and self.gravity >= 0):
            raise ValueError("robot field 'gravity': must be finite and >= 0")
        set_("gravity", float(self.gravity))
        names = tuple(self.joint_names) if self.joint_names else tuple(f"joint{i + 1}" for i in range(n))
        if len(names) != n or len(set(names)) != n or not all(isinstance(s, str) and s for s in names):
            raise ValueError(f"robot field 'joint_names': expected {n} distinct non-empty names")
        set_("joint_names", names)
        if self.dh is not None:
            set_("dh", self._check_dh(self.dh, n))

    def _check_dh(self, dh, n) -> dict:
        if not isinstance(dh, dict) or set(dh) != set(_DH_KEYS):
            raise ValueError("robot field 'dh': expected a table with keys a, alpha, d, theta")
        dh = {k: _vec(k, dh[k], n) for k in _DH_KEYS}
        origins, tip = _dh_chain(**dh)
        if not (np.allclose(origins, self.origins, rtol=0, atol=1e-12)
                and np.allclose(tip, self.tip, rtol=0, atol=1e-12)):
            raise ValueError("robot field 'dh': the DH table does not give 'origins' and 'tip' "
                             "(build DH robots with Robot.from_dh)")
        return dh

    # ------------------------------------------------------------------ derived
    @property
    def n_joints(self) -> int:
        return self.origins.shape[0]

    @property
    def q_mid(self) -> np.ndarray:
        """Centre of each joint range, ``(q_lower + q_upper) / 2`` [rad], (n,)."""
        return (self.q_lower + self.q_upper) / 2

    @property
    def q_half(self) -> np.ndarray:
        """Half-width of each joint range, ``(q_upper - q_lower) / 2`` [rad], (n,)."""
        return (self.q_upper - self.q_lower) / 2

    @property
    def limits(self) -> dict:
        """Bounds by quantity name, ``{'q': q_half, 'qd': qd_max, ..., 'tau': tau_max}``:
        the normalisation of the constraints (joint range: ``|q - q_mid| / q_half``)."""
        return {"q": self.q_half, "qd": self.qd_max, "qdd": self.qdd_max,
                "jerk": self.jerk_max, "tau": self.tau_max}

    def with_payload(self, mass: float, r) -> "Robot":
        """This robot with a point mass ``mass`` [kg] rigidly attached to the last link.

        ``r`` (3,) is the payload position in the *flange* frame [m]; it is moved into
        link n-1's frame through ``tip``. The last link's mass, centre of mass and
        inertia (parallel-axis theorem) become those of the composite body.
        """
        r = np.asarray(r, dtype=float).reshape(3)
        if mass <= 0:
            return self
        r = self.tip[:3, :3] @ r + self.tip[:3, 3]
        m6, c6, I6 = self.mass[-1], self.com[-1], self.inertia[-1]
        m = m6 + mass
        c = (m6 * c6 + mass * r) / m

        def shift(mk, ck):  # inertia of a point mass mk at ck about the new centre c
            dv = ck - c
            return mk * (dv @ dv * np.eye(3) - np.outer(dv, dv))

        I = I6 + shift(m6, c6) + shift(mass, r)
        masses, coms, inertias = self.mass.copy(), self.com.copy(), self.inertia.copy()
        masses[-1], coms[-1], inertias[-1] = m, c, I
        return replace(self, mass=masses, com=coms, inertia=inertias)

    # ------------------------------------------------------------------ (de)serialising
    def to_dict(self) -> dict:
        """JSON-serialisable fields; ``Robot(**robot.to_dict()) == robot``."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v = v.tolist()
            elif isinstance(v, tuple):
                v = list(v)
            elif isinstance(v, dict):
                v = {k: np.asarray(x).tolist() for k, x in v.items()}
            out[f.name] = v
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Robot":
        """Inverse of :meth:`to_dict`; also reads the pre-chain records (result.json of
        earlier versions: DH fields ``a alpha d theta`` with inertials in DH frames and
        a symmetric ``q_max``)."""
        if "origins" in d:
            return cls(**{f.name: d[f.name] for f in fields(cls) if f.name in d})
        keys = ("mass", "com", "inertia", "motor_inertia", "fc", "fd", "q_max", "qd_max",
                "qdd_max", "jerk_max", "tau_max", "gravity")
        return cls.from_dh(d["name"], d["a"], d["alpha"], d["d"], d["theta"],
                           **{k: d[k] for k in keys if k in d})

    def __eq__(self, other):
        if not isinstance(other, Robot):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None

    # ------------------------------------------------------------------ DH
    @classmethod
    def from_dh(cls, name: str, a, alpha, d, theta, *, mass, com, inertia, motor_inertia,
                fc, fd, qd_max, qdd_max, jerk_max, tau_max, q_lower=None, q_upper=None,
                q_max=None, gravity: float = GRAVITY, joint_names=()) -> "Robot":
        """The chain of a standard DH table, ``A_i = Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.

        With ``M_i = Tz(d_i) Tx(a_i) Rx(alpha_i)``: ``origins[0] = Rz(theta_0)``,
        ``origins[i] = M_{i-1} Rz(theta_i)``, ``axes[i] = z``, ``tip = M_{n-1}``, so link
        frame i is DH frame i-1 turned by ``q_i + theta_i`` and DH frame i is
        ``link frame i @ M_i`` (the flange is DH frame n).

        Parameters
        ----------
        a, alpha, d, theta : array_like, shape (n,)
            Link length [m], twist [rad], offset [m], joint-angle offset [rad].
        com, inertia : array_like, shape (n, 3) and (n, 3, 3) or (n, 3)
            Centre of mass and inertia about it, **in DH frame i** (the paper's Table
            II convention); converted to link frame i: ``com = R(M_i) com_dh + p(M_i)``,
            ``inertia = R(M_i) I_dh R(M_i)^T``.
        q_lower, q_upper or q_max : array_like, shape (n,)
            The joint range, ``[q_lower, q_upper]`` or the symmetric ``[-q_max, q_max]``.
        Other parameters as in :class:`Robot`.
        """
        cols = [np.asarray(v, dtype=float) for v in (a, alpha, d, theta)]
        sizes = [c.shape[0] if c.ndim == 1 else -1 for c in cols]
        n = max(set(sizes), key=sizes.count)  # the length most columns agree on
        dh = {k: _vec(k, v, n) for k, v in zip(_DH_KEYS, cols)}
        origins, tip = _dh_chain(**dh)
        Ms = [dh_fixed(dh["a"][i], dh["alpha"][i], dh["d"][i]) for i in range(n)]
        com = np.asarray(com, dtype=float)
        inertia = np.asarray(inertia, dtype=float)
        if com.shape != (n, 3):
            raise ValueError(f"robot field 'com': expected finite shape ({n}, 3), got {com.shape}")
        if inertia.shape == (n, 3):
            inertia = np.array([np.diag(r) for r in inertia])
        if inertia.shape != (n, 3, 3):
            raise ValueError(f"robot field 'inertia': expected finite shape ({n}, 3, 3) or ({n}, 3)")
        com_c = np.array([M[:3, :3] @ c + M[:3, 3] for M, c in zip(Ms, com)])
        inertia_c = np.array([M[:3, :3] @ I @ M[:3, :3].T for M, I in zip(Ms, inertia)])
        q_lower, q_upper = symmetric_range(q_lower, q_upper, q_max, n)
        return cls(name=name, origins=origins, axes=np.tile([0.0, 0.0, 1.0], (n, 1)), tip=tip,
                   mass=mass, com=com_c, inertia=inertia_c, motor_inertia=motor_inertia,
                   fc=fc, fd=fd, q_lower=q_lower, q_upper=q_upper, qd_max=qd_max,
                   qdd_max=qdd_max, jerk_max=jerk_max, tau_max=tau_max, gravity=gravity,
                   joint_names=joint_names, dh=dh)

    def dh_inertials(self) -> tuple[np.ndarray, np.ndarray]:
        """``(com, inertia)`` in the DH frames (inverse of :meth:`from_dh`'s conversion)."""
        dh = self._need_dh("dh_inertials")
        Ms = [dh_fixed(dh["a"][i], dh["alpha"][i], dh["d"][i]) for i in range(self.n_joints)]
        com = np.array([M[:3, :3].T @ (c - M[:3, 3]) for M, c in zip(Ms, self.com)])
        inertia = np.array([M[:3, :3].T @ I @ M[:3, :3] for M, I in zip(Ms, self.inertia)])
        return com, inertia

    def _need_dh(self, what: str) -> dict:
        if self.dh is None:
            raise ValueError(f"robot field '{what}': robot '{self.name}' was not built from "
                             "a DH table (use origins/axes/tip)")
        return self.dh

    # Back-compatibility for code written for DH arms (listed in the issue-13 report).
    a = property(lambda self: self._need_dh("a")["a"], doc="DH link lengths [m] (DH robots only).")
    alpha = property(lambda self: self._need_dh("alpha")["alpha"], doc="DH twists [rad] (DH robots only).")
    d = property(lambda self: self._need_dh("d")["d"], doc="DH offsets [m] (DH robots only).")
    theta = property(lambda self: self._need_dh("theta")["theta"],
                     doc="DH joint-angle offsets [rad] (DH robots only).")

    @property
    def q_max(self) -> np.ndarray:
        """Back-compatibility: the symmetric bound ``|q| <= q_max`` (= ``q_half``); a
        ValueError for a robot whose ranges are not symmetric about 0."""
        if np.any(self.q_lower != -self.q_upper):
            j = int(np.argmax(self.q_lower != -self.q_upper))
            raise ValueError(f"robot field 'q_max': joint {j + 1}'s range [{self.q_lower[j]:.6g}, "
                             f"{self.q_upper[j]:.6g}] rad is not symmetric; use q_lower/q_upper")
        return self.q_upper


def symmetric_range(q_lower, q_upper, q_max, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(q_lower, q_upper)`` from either both of them or the symmetric bound ``q_max``
    (``[-q_max, q_max]``, > 0) [rad], each (n,)."""
    if q_max is not None:
        if q_lower is not None or q_upper is not None:
            raise ValueError("robot field 'q_max': give either q_max or q_lower and q_upper")
        q_max = _vec("q_max", q_max, n)
        if np.any(q_max <= 0):
            j = int(np.argmax(q_max <= 0))
            raise ValueError(f"robot field 'q_max[{j}]': limit must be > 0, got {q_max[j]}")
        return -q_max, q_max
    if q_lower is None or q_upper is None:
        raise ValueError("robot field 'q_max': missing (give q_max, or q_lower and q_upper)")
    return q_lower, q_upper


def _dh_chain(a, alpha, d, theta) -> tuple[np.ndarray, np.ndarray]:
    """``origins`` (n, 4, 4) and ``tip`` (4, 4) of a standard DH table (from_dh)."""
    n = len(a)
    Ms = [dh_fixed(a[i], alpha[i], d[i]) for i in range(n)]
    Rt = [transform(rot_z(t)) if t != 0.0 else np.eye(4) for t in theta]
    origins = [Rt[0]] + [Ms[i - 1] @ Rt[i] for i in range(1, n)]
    return np.array(origins), Ms[-1]


def puma560_table() -> dict:
    """The PUMA 560 of the paper as keyword arguments of :meth:`Robot.from_dh`
    (inertials in the DH frames, as in Table II). See :func:`puma560`."""
    deg = np.pi / 180.0
    return dict(
        name="puma560",
        # Table I
        a=[0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0],
        alpha=(np.array([-90.0, 0.0, -90.0, 90.0, -90.0, 0.0]) * deg).tolist(),
        d=[0.0, 0.0, 0.1254, 0.4318, 0.0, 0.0],
        theta=[0.0] * 6,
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
        q_max=(np.array([320.0, 250.0, 270.0, 280.0, 200.0, 532.0]) * deg / 2).tolist(),
        qd_max=(np.array([82.0, 74.0, 122.0, 228.0, 241.0, 228.0]) * deg).tolist(),
        qdd_max=(np.array([286.0, 286.0, 572.0, 572.0, 572.0, 572.0]) * deg).tolist(),
        jerk_max=(np.full(6, 60.0) * deg).tolist(),
        tau_max=[77.0, 133.0, 66.0, 13.0, 12.0, 13.0],
    )


def puma560() -> Robot:
    """The PUMA 560 of the paper: Tables I (DH), II (inertials), III (limits).

    Interpretations (DESIGN section 2):
    - Table III's q^max (320, 250, 270, 280, 200, 532 deg) are joint *ranges*; the
      range used is [-q^max/2, q^max/2].
    - Table II gives link 1 no mass ("-") and only Izz = 0.35 kg m^2; it is used as
      written, in DH frame 1 (whose z axis is perpendicular to joint 1's axis, so this
      term does not load joint 1; joint 1's own rotor inertia I_m = 1.14 does).
    - I_m is the reflected link-side motor inertia (gear ratio 1).
    - Friction: eq. (12) with f_c and f_d of section 5.
    Table II's centres of mass and inertias are given in the DH frames and converted to
    the chain's link frames by :meth:`Robot.from_dh`.
    """
    t = puma560_table()
    return Robot.from_dh(t.pop("name"), t.pop("a"), t.pop("alpha"), t.pop("d"), t.pop("theta"), **t)
