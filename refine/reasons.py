"""Why a refinement was accepted or its start kept (:func:`refine.stage.refine_pick`):
one code per outcome, and its prose from :func:`reason_text` alone, worded for the
refined subject -- the pick (``Refinement.reason``) or a front member
(:mod:`motplan.members`: "the member is kept").
"""
from __future__ import annotations

KEPT_NOT_CONVERGED = "kept_not_converged"  # IPOPT failed; details: status
KEPT_NOT_FINITE = "kept_not_finite"  # the refined motion evaluates to NaN/inf
# not certified feasible at every instant; details: the worst constraint's name, value
# and time, and the rounds (IPOPT and line search) the exchange took
KEPT_NOT_CERTIFIED = "kept_not_certified"
KEPT_WORSE = "kept_worse"  # worse on the scalarisation; details: objective, after, before
ACCEPTED_CLEARED = "accepted_cleared"  # a pick touching an obstacle made clear of all, though worse
ACCEPTED_NOT_WORSE = "accepted_not_worse"  # a feasible pick, not worse
ACCEPTED_MADE_FEASIBLE = "accepted_made_feasible"  # an infeasible pick made feasible
ACCEPTED = (ACCEPTED_CLEARED, ACCEPTED_NOT_WORSE, ACCEPTED_MADE_FEASIBLE)

REASONS = {
    KEPT_NOT_CONVERGED: "IPOPT did not converge ({status}); the {subject} is kept",
    KEPT_NOT_FINITE: "the refined trajectory evaluates to NaN/inf; the {subject} is kept",
    KEPT_NOT_CERTIFIED: "the refined trajectory is not feasible at every instant ({name} "
                        "{value:+.3g} at t = {time:.3f} s after {rounds} round(s)); the "
                        "{subject} is kept",
    KEPT_WORSE: "the refined trajectory is worse on the {objective} objective ({after:.6g} > "
                "{before:.6g}); the {subject} is kept",
    ACCEPTED_CLEARED: "refined: the {subject} touched an obstacle; the refined motion is "
                      "feasible at every instant and clear of every obstacle",
    ACCEPTED_NOT_WORSE: "refined: feasible at every instant and not worse",
    ACCEPTED_MADE_FEASIBLE: "refined: the infeasible {subject} was made feasible at every "
                            "instant",
}


def reason_text(code: str, subject: str = "pick", **details) -> str:
    """The prose of reason ``code`` (a key of :data:`REASONS`) for the refined
    ``subject`` ("pick", or "member"), with the outcome's ``details``."""
    return REASONS[code].format(subject=subject, **details)
