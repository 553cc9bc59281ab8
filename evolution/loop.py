"""The run loop shared by all algorithms: :func:`minimize`."""

from __future__ import annotations

import time

import numpy as np

from .result import GenerationInfo, HistoryEntry, first_front, make_result
from .state import State


def _info(state: State, time_gen: float) -> GenerationInfo:
    return GenerationInfo(
        n_gen=state.n_gen, n_eval=state.n_eval,
        n_feasible=int(np.count_nonzero(state.cv <= 0.0)),
        n_nondominated=int(np.count_nonzero(state.rank == 0)),
        n_nonfinite=state.n_nonfinite, time_total=state.time_total,
        time_eval=state.time_eval, time_gen=time_gen, state=state)


def history_entry(state: State) -> HistoryEntry:
    """The :class:`HistoryEntry` of ``state``: its feasible first front (a copy)."""
    idx, feas = first_front(state)
    F = state.F_user[idx] if feas else np.zeros((0, state.info.n_obj))
    return HistoryEntry(state.n_gen, state.n_eval, F.copy(), state.time_total)


def _wants_stop(callback, info) -> bool:
    if callback is None:
        return False
    try:
        return callback(info) is True
    except StopIteration:
        return True


def minimize(problem, algorithm, n_gen=None, n_eval=None, max_time=None, seed=None,
             callback=None, history=False, initial_X=None, state=None, stop=None):
    """Run ``algorithm`` on ``problem`` until a termination criterion holds.

    Termination: after ``n_gen`` generations (the initial population is
    generation 0 and is not counted), or before a generation that would take
    the evaluation count past ``n_eval`` (the initial population is always
    evaluated), or once the run's ``max_time`` seconds are spent (its ``time_total``,
    which a resumed run carries on from its checkpoint; checked after
    each generation), or by the algorithm's own rule (MODE's all-rank-1 rule),
    or when the callback asks for it. With none of ``n_gen, n_eval, max_time``
    the algorithm's default generation limit applies (100 for both paper
    algorithms).

    Parameters
    ----------
    problem : object
        Batch problem, see :mod:`evolution.problem`.
    algorithm : NSGA2 or MODE
    n_gen : int, optional
    n_eval : int, optional
    max_time : float, optional
        Seconds.
    seed : int or numpy.random.SeedSequence, optional
        ``numpy.random.default_rng(seed)`` is the only random source; the same
        seed gives the same result bit for bit.
    callback : callable, optional
        ``callback(info: GenerationInfo)`` after the initial population and after
        every generation; returning ``True`` or raising ``StopIteration`` ends the
        run cleanly (``stop_reason == "callback"``).
    history : bool, optional
        Record, per generation, ``n_eval`` and the feasible first front (problem's
        sign convention) in ``Result.history``.
    initial_X : array_like, shape (k, n_var), optional
        Seed individuals, see :meth:`evolution.algorithm.Algorithm.setup`.
    state : State, optional
        Continue from this state instead of a new initial population (``seed``
        and ``initial_X`` are then ignored; ``n_gen``/``n_eval`` are totals).
    stop : callable, optional
        ``stop(state) -> bool`` after every generation, e.g.
        :class:`evolution.stagnation.HVStagnation` (``stop_reason == "stagnation"``).

    Returns
    -------
    Result
    """
    if n_gen is None and n_eval is None and max_time is None:
        n_gen = algorithm.default_n_gen
    hist = [] if history else None
    if state is None:
        rng = np.random.default_rng(seed)
        t0 = time.perf_counter()
        state = algorithm.setup(problem, rng, initial_X)
        state.time_total += time.perf_counter() - t0

    def record(tg):
        if hist is not None:
            hist.append(history_entry(state))
        return _wants_stop(callback, _info(state, tg))

    reason = None
    if record(state.time_total):
        reason = "callback"
    while reason is None:
        if state.converged:
            reason = "converged"
            break
        if n_gen is not None and state.n_gen >= n_gen:
            reason = "n_gen"
            break
        if n_eval is not None and state.n_eval + algorithm.pop_size > n_eval:
            reason = "n_eval"
            break
        if max_time is not None and state.time_total >= max_time:
            reason = "max_time"
            break
        t0 = time.perf_counter()
        algorithm.step(state)
        tg = time.perf_counter() - t0
        state.time_total += tg
        stopping = stop is not None and stop(state)  # before the callback: it may checkpoint
        if record(tg):
            reason = "callback"
        elif stopping:
            reason = "stagnation"
    return make_result(state, algorithm, seed, reason, hist)
