"""Engine state to and from bytes, for checkpoints (the problem itself is not saved).

A :class:`~evolution.state.State` holds a reference to the problem (through
``state.info.problem``), which may be an unpicklable compiled object; these helpers
pickle everything else — population, objective and constraint values, generation and
evaluation counts, the random generator's exact state, timings — and re-attach a
problem on load, so a resumed run continues bit for bit.
"""
from __future__ import annotations

import pickle
from dataclasses import replace

FORMAT = 1


def _detach(obj):
    """A copy of a State (or of a Result, through its ``state``) without the problem;
    dicts, lists and tuples are walked."""
    if isinstance(obj, dict):
        return {k: _detach(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(_detach(v) for v in obj)
    if hasattr(obj, "info") and hasattr(obj.info, "problem"):
        return replace(obj, info=replace(obj.info, problem=None))
    if hasattr(obj, "state") and getattr(obj, "state", None) is not None \
            and hasattr(obj, "__dataclass_fields__"):
        return replace(obj, state=_detach(obj.state))
    return obj


def _attach(obj, problem):
    if isinstance(obj, dict):
        return {k: _attach(v, problem) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(_attach(v, problem) for v in obj)
    if hasattr(obj, "info") and hasattr(obj.info, "problem"):
        obj.info = replace(obj.info, problem=problem)
    elif not isinstance(obj, type) and hasattr(obj, "state") and obj.state is not None:
        _attach(obj.state, problem)
    return obj


def dumps(payload: dict) -> bytes:
    """Pickle ``payload``; State and Result values lose their problem reference."""
    return pickle.dumps({"format": FORMAT,
                         "payload": {k: _detach(v) for k, v in payload.items()}},
                        protocol=pickle.HIGHEST_PROTOCOL)


def loads(data: bytes, problem) -> dict:
    """Inverse of :func:`dumps`, re-attaching ``problem`` to every State."""
    obj = pickle.loads(data)
    if not isinstance(obj, dict) or obj.get("format") != FORMAT:
        raise ValueError("not a motplan engine checkpoint (or one of another format version)")
    return {k: _attach(v, problem) for k, v in obj["payload"].items()}
