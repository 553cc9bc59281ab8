"""The figures' shared style (:mod:`motplan.plots`): resolution, colours of the
algorithms, joints and obstacles, the shading beyond a limit, the motion figure's rows,
unit labels."""
from __future__ import annotations

import re

from evolution.names import ALGORITHMS

DPI = 120
ALG_NAMES = ALGORITHMS  # key -> display name (evolution.names)
ALG_COLOURS = {"nsga2": "tab:blue", "mode": "tab:orange"}
_SPARE = ["tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
JOINT_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                 "tab:pink", "tab:olive", "tab:cyan", "tab:gray"]
OBSTACLE_COLOURS = ["tab:red", "tab:purple", "tab:gray", "tab:brown", "tab:olive", "tab:cyan"]
BEYOND_ALPHA = 0.1  # shading of the region beyond a limit
MOTION_ROWS = (("q", "displacement", "rad"), ("qd", "velocity", "rad/s"),
               ("qdd", "acceleration", "rad/s^2"), ("jerk", "jerk", "rad/s^3"))


def _unit(u: str) -> str:
    """``rad^2/s^5`` -> mathtext superscripts."""
    return re.sub(r"\^(\d+)", r"$^{\1}$", u)

