"""The refinement's rejection branch on the exact model: a solver result that the
smoothed NLP could report as solved but that breaks a limit of the exact model is
never accepted, even when it is better on the scalarised objective.

The case is built, not observed: the paper task (in-memory CasADi model, the exact
one of the search), the pick a slow straight-line motion (certified feasible), and a
scripted "IPOPT" returning a faster motion whose one free control point is moved
50 rad away (the jerk limit broken by orders of magnitude; every point of the line
search between the two breaks it as well). The certificate and the re-evaluation are
the real ones (``symbolic.certify``, ``problem.evaluate_one``).
"""
from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import refine.stage as stage
from refine.scalarize import scalarize
from refine.stage import RefineOptions, refine_pick
from symbolic.certify import certificate
from symbolic.model import MAXIMIZE
from symbolic.problem import TrajectoryProblem
from symbolic.task import TrajectorySpec, paper_task


class _Solver:
    def __init__(self, x):
        self.x = x

    def __call__(self, **kw):
        return {"x": np.append(self.x, 0.0)}  # the epigraph variable last

    def stats(self):
        return {"return_status": "Solve_Succeeded", "iter_count": 7}


@pytest.fixture(scope="module")
def problem():
    task = replace(paper_task(), trajectory=TrajectorySpec(nodes=6, check_nodes=17))
    return TrajectoryProblem(task, compiled=False)


def test_a_better_but_infeasible_refinement_is_rejected_and_the_pick_kept(problem, monkeypatch):
    p = problem
    x0 = p.param.straight_line(14.0)
    bad = p.param.straight_line(9.0)
    bad[4] += 50.0
    assert certificate(p, x0)[0].feasible
    c_bad = certificate(p, bad)[0]
    assert not c_bad.feasible and c_bad.worst[1] > 10.0
    n_rows = p.n_constr
    n_re = p.model.n_re
    nlp = SimpleNamespace(lbg=np.zeros(n_rows), ubg=np.zeros(n_rows), n_re=n_re, n_nodes=1, n_slots=0,
                          method="weighted", n_var=p.n_var, re_rows=slice(0, n_re),
                          cheb_rows=slice(0, 0), block=lambda k: slice(0, n_rows))
    monkeypatch.setattr(stage, "_solver", lambda prob, o: (nlp, _Solver(bad)))
    monkeypatch.setattr(stage, "slot_parameters", lambda param, pts, n: np.zeros(0))
    opts = RefineOptions(objective="weighted", weights=(1, 0, 0, 0, 0, 0))  # time only
    zmin, zmax = np.zeros(6), np.full(6, 20.0)
    f0, _ = p.evaluate_one(x0)
    f1, _ = p.evaluate_one(bad)
    kw = dict(weights=opts.weights)
    assert scalarize(f1, zmin, zmax, MAXIMIZE, "weighted", **kw) < \
        scalarize(f0, zmin, zmax, MAXIMIZE, "weighted", **kw)  # better, were it feasible
    ref = refine_pick(p, x0, zmin, zmax, opts)
    assert not ref.accepted
    assert "not feasible at every instant" in ref.reason and "the pick is kept" in ref.reason
    np.testing.assert_array_equal(ref.x, x0)
    np.testing.assert_array_equal(ref.x_ipopt, bad)
    assert ref.certificate["feasible"] and ref.max_constraint <= 0
