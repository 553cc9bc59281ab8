"""Shared fixtures for the symbolic-model tests: the PUMA 560 and a random valid arm."""
from __future__ import annotations

import numpy as np
import pytest

from symbolic.robot import Robot, puma560


def make_random_robot(rng: np.random.Generator) -> Robot:
    """A random but physically valid 6R arm.

    Random DH lengths, offsets and joint-angle offsets ``theta`` (all nonzero); twists
    mixing exact +-pi/2 and 0 (the snapped cases) with arbitrary angles; masses
    0.5-10 kg; centres of mass anywhere within 0.2 m of the frame origin; inertia
    tensors of solid boxes (so PSD and satisfying the triangle inequality) in a random
    orientation.
    """
    alpha = rng.uniform(-np.pi, np.pi, 6)
    alpha[[0, 2, 4]] = [np.pi / 2, 0.0, -np.pi / 2]
    mass = rng.uniform(0.5, 10.0, 6)
    inertia = []
    for m in mass:
        x, y, z = rng.uniform(0.05, 0.4, 3)  # box edge lengths [m]
        P = m / 12 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
        Rq, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        inertia.append(Rq @ P @ Rq.T)
    inertia = np.array(inertia)
    inertia = 0.5 * (inertia + np.swapaxes(inertia, 1, 2))
    return Robot.from_dh(
        "random", rng.uniform(-0.5, 0.5, 6), alpha, rng.uniform(-0.5, 0.5, 6),
        rng.uniform(-np.pi, np.pi, 6),
        mass=mass, com=rng.uniform(-0.2, 0.2, (6, 3)), inertia=inertia,
        motor_inertia=rng.uniform(0.05, 1.0, 6),
        fc=rng.uniform(0.0, 0.1, 6), fd=rng.uniform(0.0, 0.01, 6),
        q_max=np.full(6, np.pi), qd_max=np.full(6, 2.0), qdd_max=np.full(6, 5.0),
        jerk_max=np.full(6, 10.0), tau_max=np.full(6, 100.0),
    )


@pytest.fixture(scope="session")
def puma() -> Robot:
    return puma560()


@pytest.fixture(scope="session")
def random_robot() -> Robot:
    return make_random_robot(np.random.default_rng(20240601))


@pytest.fixture(scope="session", params=["puma560", "random"])
def robot(request, puma, random_robot) -> Robot:
    """Each test using it runs on the PUMA 560 and on the random arm."""
    return puma if request.param == "puma560" else random_robot
