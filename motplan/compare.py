"""Pure evolutionary against refined results: one table (used by ``motplan compare``).

For each algorithm's fuzzy pick and its refinement: the six objectives, the largest
normalised constraint bound over the whole motion (the dense certificate) and where it
is, mu_avg on that algorithm's evolutionary front ranges,
whether one dominates the other, and the time each took. And for a run whose front was
polished (:class:`motplan.record.PolishRecord`, :mod:`motplan.polishing`): the
evolutionary front against the polished front, with their hypervolumes on the run's
normalisation and their shortest durations beside the minimum-time refinements.

A run folder's content, read from its :class:`motplan.record.RunRecord`: here, not in
:mod:`refine` (which knows nothing of run folders).
"""
from __future__ import annotations

import numpy as np

from refine.scalarize import mu_avg
from symbolic.model import MAXIMIZE, OBJECTIVES, constraint_names

from .record import AlgorithmRecord, PolishRecord, Solution


def dominance(fa, fb, maximize=MAXIMIZE) -> str:
    """``"dominates"``, ``"dominated"``, ``"equal"`` or ``"non-dominated"`` for a vs b."""
    sign = np.where(np.asarray(maximize, bool), -1.0, 1.0)
    a, b = sign * np.asarray(fa, float), sign * np.asarray(fb, float)
    if np.array_equal(a, b):
        return "equal"
    if np.all(a <= b):
        return "dominates"
    if np.all(b <= a):
        return "dominated"
    return "non-dominated"


def _worst(sol: Solution, names=None) -> tuple[float, str]:
    """The largest certified (dense) constraint bound and ``"name at t = .. s"``, from
    the solution's certificate. ``names``: the run's constraint names (default: those
    of ``(len(g) - 2) / 5`` joints)."""
    cert = sol.certificate
    g = np.asarray(cert.g, float)
    if names is None or len(names) != len(g):
        names = constraint_names((len(g) - 2) // 5)
    k = int(np.argmax(g))
    return float(g[k]), f"{names[k]} at t = {float(cert.time[k]):.3f} s"


def compare_rows(algorithms: dict[str, AlgorithmRecord], constraints=None) -> list[dict]:
    """Rows from a run's algorithms (:attr:`motplan.record.RunRecord.algorithms`);
    ``constraints``: the run's constraint names (:attr:`~motplan.record.RunRecord.constraints`)."""
    rows = []
    for name, rec in algorithms.items():
        zmin, zmax = rec.zmin, rec.zmax
        pick = rec.pick
        gmax, where = _worst(pick, constraints)
        rows.append({"algorithm": name, "solution": "pick", "f": pick.f,
                     "max_constraint": gmax, "worst": where,
                     "mu_avg": mu_avg(pick.f, zmin, zmax, MAXIMIZE),
                     "relation": "", "time": rec.time_total})
        ref = rec.refined
        if ref is not None and ref.solution is not None:
            rel = dominance(ref.f, pick.f) if ref.accepted else "kept pick"
            gmax, where = _worst(ref.solution, constraints)
            rows.append({"algorithm": name, "solution": "refined", "f": ref.f,
                         "max_constraint": gmax, "worst": where,
                         "mu_avg": mu_avg(ref.f, zmin, zmax, MAXIMIZE),
                         "relation": f"{rel} ({ref.status})", "time": ref.time})
    return rows


def markdown_table(rows: list[dict]) -> str:
    """``max g`` is the largest constraint bound over the whole motion (the dense
    certificate), ``worst`` which constraint and when."""
    head = ["algorithm", "solution", *OBJECTIVES, "max g", "worst", "mu_avg", "vs pick", "time [s]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["algorithm"], r["solution"], *(f"{v:.6g}" for v in r["f"]),
                 f"{r['max_constraint']:.3g}", r["worst"], f"{r['mu_avg']:.4f}", r["relation"],
                 f"{r['time']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def front_rows(polish: PolishRecord) -> list[dict]:
    """The evolutionary and the polished front of a run's polishing: members,
    hypervolume (the run's normalisation), shortest duration, and how many refinements
    were accepted into the polished front."""
    sols = polish.solutions
    n_acc = sum(1 for s in sols if s.accepted)
    evo, pol = polish.evolutionary, polish.front
    return [{"front": "evolutionary", "members": len(evo.f), "hypervolume": evo.hypervolume,
             "min_duration": evo.min_duration, "note": "non-dominated union of the algorithms' "
             "certified fronts"},
            {"front": "polished", "members": len(pol.f), "hypervolume": pol.hypervolume,
             "min_duration": pol.min_duration,
             "note": f"{n_acc} of {len(sols)} refinements accepted, {pol.n_refined} refined "
                     f"motions on the front; {polish.time:.1f} s"}]


def front_table(polish: PolishRecord) -> str:
    """:func:`front_rows`, the minimum-time and the end refinements as markdown."""
    lines = ["| front | members | hypervolume | shortest duration [s] | |", "|---|---|---|---|---|"]
    for r in front_rows(polish):
        lines.append(f"| {r['front']} | {r['members']} | {r['hypervolume']:.4f} | "
                     f"{r['min_duration']:.4f} | {r['note']} |")

    def result(value, reason, fmt):
        return "kept start (" + reason + ")" if value is None else format(value, fmt)

    def member(o):
        return f"{o.algorithm} front member {o.index}"

    tables = [
        (["minimum-time refinement from", "start duration [s]", "refined duration [s]"],
         [[member(s.start), f"{s.start_duration:.4f}", result(s.duration, s.reason, ".4f")]
          for s in polish.min_time_results()]),
        (["end refinement (one objective alone)", "from", "start value", "refined value"],
         [[e.objective, member(e.start), f"{e.start_value:.6g}",
           result(e.value, e.reason, ".6g")] for e in polish.end_results()]),
    ]
    for head, rows in tables:
        if rows:
            lines += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
