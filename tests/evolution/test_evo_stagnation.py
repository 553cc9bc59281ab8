"""The hypervolume-stagnation stop rule (evolution.stagnation): the dominated-sample test
against a brute-force loop, the Monte Carlo gain against moocore's exact hypervolume, and
the rule's decisions on scripted fronts."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from evolution import HVStagnation, hypervolume
from evolution.stagnation import dominated_fraction


@pytest.mark.parametrize("k", [0, 1, 9, 300])
def test_dominated_fraction_matches_a_loop(k):
    rng = np.random.default_rng(k)
    F, S = rng.random((k, 4)), rng.random((2500, 4)) * 1.1
    S[:5, :] = F[:5] if k >= 5 else S[:5]  # ties: a sample equal to a point is dominated
    want = np.array([any(np.all(f <= s) for f in F) for s in S], bool)
    got = dominated_fraction(F, S, chunk=700)  # several chunks, the last one short
    assert got.dtype == bool and np.array_equal(got, want)


def _sphere(rng, k, m, radius):
    F = np.abs(rng.normal(size=(k, m)))
    return radius * F / np.linalg.norm(F, axis=1, keepdims=True)


def test_gain_estimates_the_exact_hypervolume_gain():
    """A front moved closer to the origin: the Monte Carlo gain (200,000 samples) against
    (HV(new) - HV(old)) / HV(new) from moocore on the same normalisation."""
    rng = np.random.default_rng(3)
    old = _sphere(rng, 40, 3, 1.0) + 0.2
    new = _sphere(rng, 40, 3, 1.0) + 0.1
    rule = HVStagnation(samples=200_000, seed=5)
    U = np.concatenate([old, new])
    lo, hi = U.min(axis=0), U.max(axis=0)
    ref = np.full(3, 1.1)
    hv_new = hypervolume((new - lo) / (hi - lo), ref)
    hv_old = hypervolume((old - lo) / (hi - lo), ref)
    want = (hv_new - hv_old) / hv_new  # old is not dominated by new everywhere: can differ
    got = rule.gain(old, new)
    assert want > 0.05
    assert got == pytest.approx(want, abs=0.01)
    assert rule.gain(new, new) == 0.0
    assert rule.gain(np.zeros((0, 3)), new) == np.inf
    assert rule.gain(old, np.zeros((0, 3))) == 0.0


def _state(n_gen, F):
    """What the rule reads of a :class:`evolution.state.State`: the population's internal
    objectives, ranks (all rank 0: one front), violations (feasible), generation, extra."""
    F = np.asarray(F, float)
    return SimpleNamespace(F=F, rank=np.zeros(len(F), int), cv=np.zeros(len(F)),
                           n_gen=n_gen, extra={})


def test_the_rule_stops_when_the_front_stops_moving():
    """Fronts recorded every 10 generations move until generation 60, then stay: the rule
    compares each front with the one 30 generations older and stops at 90 (the first
    generation whose 30-generation-old front, 60, equals it), not earlier, and never at a
    generation that is not a multiple of 10."""
    rng = np.random.default_rng(1)
    base = _sphere(rng, 30, 3, 1.0)
    rule = HVStagnation(window=30, tol=0.002, every=10, min_gen=30, samples=20_000, seed=2)
    stops, state = [], None
    for g in range(1, 121):
        shift = max(0.0, 0.6 - 0.01 * min(g, 60))
        F = base + shift
        state = _state(g, F) if state is None else _state_like(state, g, F)
        if rule(state):
            stops.append(g)
            break
    assert stops == [90]
    gains = state.extra["hv_stagnation"]["gains"]
    # the first comparison at 40: the oldest recorded front is generation 10's
    assert [g for g, _ in gains] == [40, 50, 60, 70, 80, 90]
    assert all(v > 0.002 for _, v in gains[:-1]) and gains[-1][1] == 0.0


def _state_like(prev, g, F):
    st = _state(g, F)
    st.extra = prev.extra  # the rule keeps its records in the state (checkpointed with it)
    return st


def test_the_rule_never_stops_without_a_feasible_member():
    """No member feasible (every violation > 0) from generation 1 to 200: the front the
    rule records is empty every time, and it never stops (before, an empty front counted
    as a gain of 0 and stopped a hard task's search at min_gen)."""
    rule = HVStagnation(window=30, tol=0.002, every=10, min_gen=30, samples=2_000, seed=2)
    F = _sphere(np.random.default_rng(3), 20, 3, 1.0)
    state = None
    for g in range(1, 201):
        state = _state(g, F) if state is None else _state_like(state, g, F)
        state.cv = np.ones(len(F))
        assert not rule(state)
    state.cv = np.zeros(len(F))  # a feasible front appears: the comparisons begin
    assert not rule(_state_like(state, 210, F))


def test_window_must_be_a_multiple_of_every():
    with pytest.raises(ValueError, match="multiple"):
        HVStagnation(window=25, every=10)
