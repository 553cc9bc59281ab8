"""A refinement's reason codes and their prose (refine/reasons.py, issue 23): one code
per outcome, the prose exactly what ``refine_pick`` wrote before the codes, and the
member's wording exactly what ``motplan refine --member`` made of it by rewriting."""
from __future__ import annotations

import numpy as np
import pytest

from refine import reasons
from refine.reasons import (ACCEPTED, ACCEPTED_CLEARED, ACCEPTED_MADE_FEASIBLE,
                            ACCEPTED_NOT_WORSE, KEPT_NOT_CERTIFIED, KEPT_NOT_CONVERGED,
                            KEPT_NOT_FINITE, KEPT_WORSE, REASONS, reason_text)
from refine.stage import Refinement

# every outcome: (code, details, the pick's prose written out)
CASES = [
    (KEPT_NOT_CONVERGED, {"status": "Restoration_Failed"},
     "IPOPT did not converge (Restoration_Failed); the pick is kept"),
    (KEPT_NOT_FINITE, {}, "the refined trajectory evaluates to NaN/inf; the pick is kept"),
    (KEPT_NOT_CERTIFIED, {"name": "F1", "value": 0.00123456, "time": 2.34567, "rounds": 3},
     "the refined trajectory is not feasible at every instant (F1 +0.00123 at t = 2.346 s "
     "after 3 round(s)); the pick is kept"),
    (KEPT_WORSE, {"objective": "fuzzy", "after": 0.41666666666, "before": 0.1234567891},
     "the refined trajectory is worse on the fuzzy objective (0.416667 > 0.123457); the pick "
     "is kept"),
    (ACCEPTED_CLEARED, {}, "refined: the pick touched an obstacle; the refined motion is "
     "feasible at every instant and clear of every obstacle"),
    (ACCEPTED_NOT_WORSE, {}, "refined: feasible at every instant and not worse"),
    (ACCEPTED_MADE_FEASIBLE, {}, "refined: the infeasible pick was made feasible at every instant"),
]
# more numbers for the two outcomes that format them
MORE = [
    (KEPT_NOT_CERTIFIED, {"name": "q1", "value": 0.001, "time": 1.0, "rounds": 1}),
    (KEPT_NOT_CERTIFIED, {"name": "tau6", "value": 12345.678, "time": 19.99951, "rounds": 7}),
    (KEPT_NOT_CERTIFIED, {"name": "jerk2", "value": -0.2, "time": 0.0, "rounds": 12}),
    (KEPT_NOT_CONVERGED, {"status": "Maximum_Iterations_Exceeded"}),
    (KEPT_WORSE, {"objective": "chebyshev", "after": -1e-7, "before": -3.14159265e-7}),
    (KEPT_WORSE, {"objective": "weighted", "after": 1234567.891, "before": 2.0}),
]


def _old_prose(code, status=None, name=None, value=None, time=None, rounds=None,
               objective=None, after=None, before=None):
    """The reason as refine_pick built it before the codes (its f-strings, verbatim, with
    ``v, t, len(rounds), opts.objective, s1, s0`` named as the details are)."""
    v, t, s1, s0 = value, time, after, before
    return {
        KEPT_NOT_CONVERGED: lambda: f"IPOPT did not converge ({status}); the pick is kept",
        KEPT_NOT_FINITE: lambda: "the refined trajectory evaluates to NaN/inf; the pick is kept",
        KEPT_NOT_CERTIFIED: lambda: (f"the refined trajectory is not feasible at every instant "
                                     f"({name} {v:+.3g} at t = {t:.3f} s after {rounds} round(s)); "
                                     "the pick is kept"),
        KEPT_WORSE: lambda: (f"the refined trajectory is worse on the {objective} objective "
                             f"({s1:.6g} > {s0:.6g}); the pick is kept"),
        ACCEPTED_CLEARED: lambda: ("refined: the pick touched an obstacle; the refined motion is "
                                   "feasible at every instant and clear of every obstacle"),
        ACCEPTED_NOT_WORSE: lambda: "refined: feasible at every instant and not worse",
        ACCEPTED_MADE_FEASIBLE: lambda: ("refined: the infeasible pick was made feasible at "
                                         "every instant"),
    }[code]()


def _old_member_prose(pick_prose):
    """motplan/members.py's rewriting of the pick's reason before the codes."""
    return (pick_prose.replace("the pick is kept", "the member is kept")
            .replace("the pick touched", "the member touched")
            .replace("infeasible pick", "infeasible member"))


def test_every_code_has_a_case_and_the_codes_are_distinct():
    assert sorted(c for c, _, _ in CASES) == sorted(REASONS)
    assert len(set(REASONS)) == len(REASONS) == 7
    assert set(ACCEPTED) == {ACCEPTED_CLEARED, ACCEPTED_NOT_WORSE, ACCEPTED_MADE_FEASIBLE}
    assert all(getattr(reasons, k) == c for k, c in vars(reasons).items()
               if k.startswith(("KEPT_", "ACCEPTED_")))


@pytest.mark.parametrize("code, details, want", CASES, ids=[c for c, _, _ in CASES])
def test_the_prose_is_the_old_prose(code, details, want):
    assert reason_text(code, **details) == want == _old_prose(code, **details)
    assert reason_text(code, "pick", **details) == want


@pytest.mark.parametrize("code, details", [(c, d) for c, d, _ in CASES] + MORE)
def test_the_prose_and_the_member_wording_are_the_old_ones(code, details):
    old = _old_prose(code, **details)
    assert reason_text(code, **details) == old
    assert reason_text(code, "member", **details) == _old_member_prose(old)


def test_the_member_wording_names_the_member():
    kept = [c for c in REASONS if c not in ACCEPTED]
    for code, details, _ in CASES:
        text = reason_text(code, "member", **details)
        assert "pick" not in text
        assert text.endswith("the member is kept") == (code in kept)
    assert "the member touched" in reason_text(ACCEPTED_CLEARED, "member")
    assert "the infeasible member was" in reason_text(ACCEPTED_MADE_FEASIBLE, "member")


def test_a_refinement_words_its_reason_for_a_subject():
    details = {"objective": "fuzzy", "after": 0.5, "before": 0.25}
    r = Refinement(False, "Solve_Succeeded", reason_text(KEPT_WORSE, **details), np.zeros(2),
                   np.zeros(6), np.zeros(1), None, 0.25, 0.5, 0.6, -1.0, 3, 0.1, "fuzzy",
                   reason_code=KEPT_WORSE, reason_details=details)
    assert r.reason_for("pick") == r.reason
    assert r.reason_for("member") == ("the refined trajectory is worse on the fuzzy objective "
                                      "(0.5 > 0.25); the member is kept")
