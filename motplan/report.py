"""``report.html``: the run's fronts as one interactive, self-contained, offline page.

The paper's fuzzy rule picks one motion; the report lets the engineer choose: the
fronts (each algorithm's evolutionary front and the polished front) in parallel
coordinates, where brushing any axis filters the members; a table of the members that
pass the brushes, sortable by any column, with their count; and for a chosen member
its joint motion against the limits, its tool path among the obstacles in 3-D, its
clearance to each obstacle and its finger forces over time, with the commands that
refine or export it (``motplan refine RUN --member ALG:K``, ``motplan export RUN
--member ALG:K``).

Why plotly: one library that draws parallel coordinates with brushing, WebGL 3-D
scenes and ordinary line plots in the browser, written into the page from the Python
package (no server, no CDN). The page is one file that works from ``file://``:

- plotly.js (4.8 MB) is embedded once, zlib-compressed (2.0 MB as base64), and the page
  inflates it with the browser's ``DecompressionStream`` and runs it from a ``blob:``
  URL: no network request of any kind (the browser tests check it);
- the members' curves (:mod:`motplan.report_data`: 101 instants of each motion from
  the numpy model, quantised to 8 bits per curve, second differences, zlib) are
  computed here, in Python, and drawn by plotly.js when a member is chosen.

Measured on the default paper run (809 members: 300 + 500 evolutionary, 9 refined;
the 2-core machine under a load of 6-7): 4.0 MB, written in 1.2-1.6 s, of which the
curves take 0.9 s (README). :func:`write_report` writes atomically.
"""
from __future__ import annotations

import base64
import functools
import html
import importlib.resources
import json
import math
import shlex
import zlib
from pathlib import Path

import numpy as np

from evolution.names import ALGORITHMS
from symbolic.model import MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES
from symbolic.numeric import link_frames_np
from symbolic.trajectory import Parameterisation

from .axis_scale import axis_scale
from .report_data import member_curves, pack_curves, report_members
from .record import RunRecord, load_run, write_bytes_atomic

REPORT_FILE = "report.html"
INDEX_FILE = "index.html"
ALG_NAMES = ALGORITHMS  # key -> display name (evolution.names)


def path_marks(task) -> dict:
    """What the path figure marks besides the obstacles: ``lines``, the approach's and
    retreat's stretches (``[name, [a, b]]``, :func:`symbolic.guides.segments`), and
    ``vias``, where the tool passes each via (``[name, p]``, :func:`symbolic.vias.points`)."""
    from symbolic.guides import segments
    from symbolic.vias import points
    r = lambda v: np.round(np.asarray(v, float), 6).tolist()  # noqa: E731
    return {"lines": [[n, [r(a), r(b)]] for n, a, b in segments(task)],
            "vias": [[n, r(p)] for n, p in points(task)]}


@functools.lru_cache(maxsize=1)
def plotly_js_packed() -> tuple[str, str]:
    """``(version, base64 of zlib-compressed plotly.min.js)`` from the ``plotly`` package:
    compressed once (0.16-0.2 s at level 6) and kept in the compile cache folder (private,
    :func:`symbolic.codegen.ensure_cache_dir`) by the plotly version and the bundle's
    hash, else once per process."""
    import hashlib

    import plotly
    from plotly.offline import get_plotlyjs
    js = get_plotlyjs().encode()
    tag = f"{plotly.__version__}-{hashlib.sha256(js).hexdigest()[:16]}"
    cached = None
    try:
        from symbolic.codegen import ensure_cache_dir
        cached = ensure_cache_dir() / f"plotly-{tag}.min.js.zlib.b64"
        return plotly.__version__, cached.read_text(encoding="ascii")
    except Exception:  # noqa: BLE001 -- no usable cache: compress here
        pass
    packed = base64.b64encode(zlib.compress(js, 6)).decode("ascii")
    if cached is not None:
        try:
            write_bytes_atomic(cached, packed.encode("ascii"))
        except OSError:
            pass
    return plotly.__version__, packed


def _asset(name: str) -> str:
    return importlib.resources.files("motplan").joinpath(f"data/{name}").read_text(encoding="utf-8")


def _deg(v) -> str:
    return "[" + ", ".join(f"{math.degrees(float(a)):.1f}" for a in v) + "] deg"


def scenario_lines(record: RunRecord, task) -> list[str]:
    """The scenario in a few lines."""
    name, desc = record.scenario_name, record.scenario_description
    lines = [f"Scenario <b>{html.escape(str('?' if name is None else name))}</b>"
             + (f": {html.escape(str(desc))}" if desc else "")
             + f" ({html.escape(str(record.scenario_source))})",
             f"Robot {html.escape(task.robot.name)}, {task.robot.n_joints} joints; start "
             f"{_deg(task.start)}, goal {_deg(task.goal)}; payload {task.payload_mass:g} kg, "
             f"finger forces in [{task.gripper.f_min:g}, {task.gripper.f_max:g}] N"]
    obs = [f"{html.escape(o.name)} ({'moving' if np.any(o.velocity) or o.spin else 'fixed'})"
           for o in task.obstacles]
    lines.append("Obstacles: " + (", ".join(obs) if obs else "none")
                 + f"; collision points: {html.escape(str(task.collision_points))}")
    algs = []
    for a, e in record.algorithms.items():
        algs.append(f"{ALG_NAMES.get(a, a)}: {len(e.front)} front members, {e.n_gen} generations "
                    f"({html.escape(str(e.stop_reason))}), "
                    f"{'feasible' if e.feasible else 'NO feasible member'}")
    lines.append(f"Seed {record.seed}, profile {record.profile}; " + "; ".join(algs))
    from .bounds import advice, bound_lines
    bounds = bound_lines(record)
    if bounds:
        lines.append("<b>Decision bounds reached</b>: " + "; ".join(html.escape(b) for b in bounds)
                     + ". " + html.escape(advice(record)))
    return lines


def _obstacle_data(o) -> dict:
    """What the page draws of an obstacle: its record, and for a box, plane, capsule or
    cylinder its surface grid in the body frame (``surface``, (n_v, n_u, 3), rounded to
    0.1 mm), which the page moves as it moves an ellipsoid's."""
    from .record.task import obstacle_to_json
    d = obstacle_to_json(o)
    if o.kind != "ellipsoid":
        d["surface"] = np.round(np.moveaxis(o.surface(), 0, -1), 4).tolist()
    return d


def verdicts(record: RunRecord) -> list[dict]:
    """Each reported motion's dense verdict (its certificate, DESIGN 4): label, feasible,
    the constraint closest to its limit, its value and time."""
    out = []

    def add(label, sol):
        if sol is None:
            return
        c = sol.certificate
        name, v, t = c.worst
        out.append({"label": label, "feasible": bool(c.feasible), "worst": name,
                    "value": float(v), "time": float(t), "z": sol.f.tolist(),
                    "mu": sol.mu_avg})

    for a, e in record.algorithms.items():
        add(f"{ALG_NAMES.get(a, a)} pick", e.pick)
        if e.refined is not None:
            acc = "" if e.refined.accepted else " (not accepted)"
            add(f"{ALG_NAMES.get(a, a)} refined{acc}", e.refined.solution)
    for j, s in enumerate(record.polish.solutions if record.polish is not None else ()):
        if s.accepted:
            add(f"polish:{j} ({str(s.kind).replace('_', '-')})", s.refinement.solution)
    for j, m in enumerate(record.member_refinements):
        if m.refinement.accepted:
            add(f"member:{j} ({m.member} refined, {m.scalarisation})", m.refinement.solution)
    return out


def _axes(F: np.ndarray) -> list[dict]:
    """Per objective, how the parallel coordinates draw it: ``linear``, or ``log``
    (log10 of the value; zeros at the smallest positive value) when one huge value
    would flatten the rest (:func:`motplan.axis_scale.axis_scale`)."""
    out = []
    for k, name in enumerate(OBJECTIVES):
        sc = axis_scale(F[:, k]) if len(F) else None
        log = sc is not None and sc.kind == "log"
        out.append({"name": name, "unit": OBJECTIVE_UNITS[k], "maximize": bool(MAXIMIZE[k]),
                    "kind": "log" if log else "linear",
                    "bottom": float(sc.bottom) if log else None})
    return out


def report_data(run_dir, record: RunRecord | None = None) -> dict:
    """Everything the page shows, as one JSON-ready dict (module docstring); ``record``:
    the folder's :class:`~motplan.record.RunRecord` if the caller has it."""
    run_dir = Path(run_dir)
    record = load_run(run_dir) if record is None else record
    task = record.task
    param = Parameterisation.from_task(task)
    rows = report_members(record, param)
    curves = member_curves(task, param, [r["record"] for r in rows])
    clear_min = curves["clearance"].min(axis=1) if len(rows) else np.zeros((0, 0))
    F = np.array([r["f"] for r in rows], float).reshape(-1, 6)
    robot = task.robot
    lim = robot.limits
    name = record.scenario_name
    arm = {w: np.vstack([np.zeros(3), link_frames_np(robot, q)[:, :3, 3]]).round(5).tolist()
           for w, q in (("start", task.start), ("goal", task.goal))}
    algs = list(record.algorithms)
    return {
        "title": f"motplan report: {run_dir.name if name is None else name}",
        "run_dir": str(run_dir.resolve()), "run_arg": shlex.quote(str(run_dir.resolve())),
        "scenario": scenario_lines(record, task), "verdicts": verdicts(record),
        "algorithms": algs, "alg_names": [ALG_NAMES.get(a, a) for a in algs],
        "polished_label": "on the polished front" if record.polish is not None
        else "non-dominated (all fronts)",
        "objectives": _axes(F),
        "obstacles": [_obstacle_data(o) for o in task.obstacles],
        "margin": record.collision_margin,
        "f_range": [task.gripper.f_min, task.gripper.f_max],
        "upright": None if task.upright is None else
        {"bound_deg": float(np.degrees(task.upright[1])), "relative_to": task.upright[2]},
        "n_joints": robot.n_joints,
        "limits": {"q": [robot.q_lower.tolist(), robot.q_upper.tolist()],
                   **{k: lim[k].tolist() for k in ("qd", "qdd", "jerk")}},
        "arm": arm,
        "marks": path_marks(task),
        "members": {
            "key": [r["key"] for r in rows], "kind": [r["kind"] for r in rows],
            "label": [r["label"] for r in rows], "source": [r["source"] for r in rows],
            "start": [r.get("start") for r in rows],
            "f": [[float(f"{v:.6g}") for v in r["f"]] for r in rows],
            "clear": np.round(clear_min, 5).tolist(),
            "pick": [r["pick"] for r in rows], "polished": [r["polished"] for r in rows],
            "feasible": [r["feasible"] for r in rows],
            "T": [round(float(r["record"]["duration"]), 6) for r in rows]},
        "curves": pack_curves(curves),
    }


def _json_for_script(data) -> str:
    """JSON that can sit inside a ``<script>`` element (no ``</`` sequence)."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def report_html(run_dir, record: RunRecord | None = None) -> str:
    """The page (module docstring)."""
    data = report_data(run_dir, record)
    version, js = plotly_js_packed()
    data["plotly_version"] = version
    return (_asset("report.html")
            .replace("{{TITLE}}", html.escape(data["title"]))
            .replace("{{CSS}}", _asset("report.css"))
            .replace("{{DATA}}", _json_for_script(data))
            .replace("{{PLOTLY}}", js)
            .replace("{{SCRIPT}}", _asset("report.js")))


def write_report(run_dir, record: RunRecord | None = None) -> Path:
    """Write ``run_dir/report.html`` atomically; returns its path. ``record``: the
    folder's :class:`~motplan.record.RunRecord` if the caller has it."""
    path = Path(run_dir) / REPORT_FILE
    write_bytes_atomic(path, report_html(run_dir, record).encode("utf-8"))
    return path


def write_index(out_dir, runs: list[tuple[str, Path]], title: str) -> Path:
    """``out_dir/index.html``: one page linking the runs' reports (``runs``: label and
    run folder each; a run without a report is listed without a link)."""
    out_dir = Path(out_dir)
    items = []
    for label, folder in runs:
        rep = Path(folder) / REPORT_FILE
        rel = rep.relative_to(out_dir) if rep.is_relative_to(out_dir) else rep.resolve()
        name = html.escape(str(label))
        items.append(f'<li><a href="{html.escape(rel.as_posix())}">{name}</a></li>' if rep.exists()
                     else f"<li>{name} (no report)</li>")
    page = (f"<!doctype html><html><head><meta charset=\"utf-8\"><title>{html.escape(title)}"
            f"</title></head><body style=\"font-family:sans-serif\"><h1>{html.escape(title)}</h1>"
            f"<p>{len(runs)} runs; each report is a self-contained page (offline).</p>"
            f"<ul>{''.join(items)}</ul></body></html>\n")
    path = out_dir / INDEX_FILE
    write_bytes_atomic(path, page.encode("utf-8"))
    return path
