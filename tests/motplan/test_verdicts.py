"""Verdicts users rely on, on real runs: the run's fuzzy pick is eq. (29) with z6
maximised, and every motion the run reports -- the picks, every accepted refinement
and polished front member -- passes verify's dense, independent re-check
(:mod:`symbolic.reference`, two implementations compared at the nodes).

References: ``evolution.decision.fuzzy_pick`` with the run's maximise flags (DESIGN 4:
only z6 is maximised); for the recording function, a three-member front whose pick by
hand (memberships below) changes when the flags are dropped. The real run is the CLI
tests' session run (tests/motplan/conftest.py: ``cli_run``, the SMALL budget).
"""
from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from evolution import fuzzy_pick
from motplan.search import algorithm_record
from motplan.verify import verify_run
from symbolic.model import MAXIMIZE
from symbolic.problem import TrajectoryProblem
from symbolic.task import TrajectorySpec, paper_task


def test_maximize_flags_are_the_design_ones():
    assert tuple(MAXIMIZE) == (False, False, False, False, False, True)  # DESIGN 4: z6 maximised


def test_the_recorded_pick_maximises_z6():
    # front of three (z1..z6): A = (0, 0, 0, 0, 1, 0), B = (1, 0, 0, 0, 0, 1),
    # C = (0.5, 0, 0, 0, 0.5, 0.5); z2..z4 flat (membership 1). With z6 maximised:
    # mu_avg A = (1+1+1+1+0+0)/6 = 4/6, B = (0+1+1+1+1+1)/6 = 5/6, C = 4.5/6 -> B;
    # with z6 minimised (the flags dropped) A = 5/6 and B = 4/6 -> A.
    task = replace(paper_task(), trajectory=TrajectorySpec(nodes=6, check_nodes=17))
    problem = TrajectoryProblem(task, compiled=False)
    X = np.array([problem.param.straight_line(T) for T in (10.0, 12.0, 14.0)])
    F = np.array([[0, 0, 0, 0, 1, 0], [1, 0, 0, 0, 0, 1], [0.5, 0, 0, 0, 0.5, 0.5]], float)
    G = np.full((3, problem.n_constr), -0.5)
    res = SimpleNamespace(X=X, F=F, G=G, n_eval=60, n_gen=3, stop_reason="n_gen", time_total=1.0,
                          time_eval=0.5, n_nonfinite=0, pop_F=F, pop_G=G)
    alg = SimpleNamespace(params=lambda: {})
    rec, (x, zmin, zmax) = algorithm_record(problem, alg, res, [], None, dense=(G, F))
    assert fuzzy_pick(F).index == 0 and fuzzy_pick(F, MAXIMIZE).index == 1  # the flags matter
    assert rec.pick.index == 1
    np.testing.assert_array_equal(x, X[1])
    assert rec.pick.mu_avg == pytest.approx(5 / 6, rel=1e-12)


def _reported(result):
    for alg, rec in result["algorithms"].items():
        yield alg, "pick", rec["pick"]
        if rec.get("refined") is not None and rec["refined"].get("accepted"):
            yield alg, "refined", rec["refined"]
    for j, sol in enumerate((result.get("polish") or {}).get("solutions", [])):
        if sol.get("accepted"):
            yield "polish", str(j), sol


def test_real_run_pick_is_the_fuzzy_pick_of_its_front(cli_run):
    res = cli_run.result
    assert res["maximize"] == list(MAXIMIZE)
    for alg, rec in res["algorithms"].items():
        assert rec["feasible"], alg  # the pick is chosen by eq. (29) only on a feasible front
        F = np.asarray(rec["front"]["f"], float)
        fp = fuzzy_pick(F, res["maximize"])
        assert rec["pick"]["index"] == fp.index, alg
        assert rec["pick"]["x"] == rec["front"]["x"][fp.index]


def test_every_accepted_refinement_and_pick_passes_the_dense_check(cli_run):
    rep = verify_run(cli_run.path, factor=2)
    checked = {(s["algorithm"], s["which"]): s for s in rep["solutions"]}
    reported = list(_reported(cli_run.result))
    assert any(w == "refined" or a == "polish" for a, w, _ in reported)  # something was refined
    for alg, which, _ in reported:
        s = checked[(alg, which)]
        assert s["feasible"] and not s["violations"], (alg, which, s["violations"])
        assert s["crosscheck"]["ok"] and s["crosscheck"]["max_rel_physics_diff"] < 1e-9, (alg, which)
        assert s["certificate_ok"] and s["objectives_ok"], (alg, which)
    assert rep["ok"] and not rep["problems"]
