"""Engine state to and from bytes, for checkpoints, in a format that cannot carry code.

A checkpoint is one uncompressed ``.npz`` archive (numpy's zip of ``.npy`` members),
read with ``numpy.load(..., allow_pickle=False)``:

- ``meta``: ``uint8``, the UTF-8 JSON document ``{"format": "evolution-checkpoint",
  "version": 2, "arrays": {name: [dtype, shape]}, "payload": tree}``;
- ``a0``, ``a1``, ...: one flat array per dtype holding, one after the other, the
  arrays the tree refers to (bool, integer and floating dtypes only: an object array
  is refused on writing, and cannot be read back);
- ``sha256``: ``uint8``, the hexadecimal SHA-256 of ``meta`` followed by each array's
  name, dtype, shape and bytes in name order (:func:`_digest`).

``tree`` is JSON (strict: non-finite floats are tagged) in which objects of the form
``{"__kind__": K, ...}`` stand for what JSON lacks: ``array`` (member, offset,
shape and memory order of an array in the archive), ``scalar`` (a numpy scalar, dtype
kept), ``float`` (inf, -inf, nan), ``tuple``, ``dict`` (keys that are not strings,
or a key ``__kind__``), ``history`` (a list of :class:`~evolution.result.HistoryEntry`
by columns), ``generator`` (a :class:`numpy.random.Generator`: its bit generator's
class, by name from :data:`BIT_GENERATORS`, its exact ``state`` — a dict of integers —
and its seed sequence) and the engine's own records, by name from :data:`_RECORDS`
(:class:`~evolution.state.State`, :class:`~evolution.problem.ProblemInfo`,
:class:`~evolution.result.Result`, :class:`~evolution.result.HistoryEntry`). Nothing
else is ever constructed while reading, so reading a checkpoint runs no code of the
file's; a file that is not an archive, lacks a member, has an extra one, fails the
checksum, or holds a tree of another shape raises :class:`CheckpointError`.

The problem is not saved (it may be an unpicklable compiled object): every State and
Result loses its ``info.problem`` on writing and gets the ``problem`` given to
:func:`loads` back, after a check that the sizes and bounds are the problem's. A run
resumed from a checkpoint continues bit for bit (arrays keep dtype, shape and memory
order; floats are written by ``repr``, which round-trips).

The checksum detects damage (a truncated or edited file, a member taken from another
checkpoint); it is not a signature: safety against a planted file comes from the
format, which holds data only. A checkpoint is one file, so a caller that writes it
to a temporary name and renames it (as motplan's runner does) never leaves a
half-written checkpoint, nor one that mixes two states.
"""
from __future__ import annotations

import hashlib
import io
import json
import math
import numbers
from dataclasses import fields

import numpy as np

from .problem import ProblemInfo
from .result import HistoryEntry, Result
from .state import State

FORMAT = "evolution-checkpoint"
VERSION = 2  # version 1 was a pickle (refused: reading one could run code)
KIND = "__kind__"
_ARRAY_KINDS = "biuf"  # bool, signed and unsigned integers, floating
_RECORDS = {c.__name__: c for c in (State, ProblemInfo, Result, HistoryEntry)}
BIT_GENERATORS = {c.__name__: c for c in (np.random.PCG64, np.random.PCG64DXSM,
                                          np.random.MT19937, np.random.Philox,
                                          np.random.SFC64)}


class CheckpointError(ValueError):
    """The bytes are not a checkpoint this module wrote (the message says why)."""


# ---------------------------------------------------------------------- writing
class _Encoder:
    """Turns a payload into a JSON tree; the arrays it meets are packed, one flat member
    per dtype (a few members instead of hundreds: a paper-task checkpoint holds about
    190 arrays, and with one member each, writing took 21 ms instead of 3.5 ms with
    pickle, reading 22 ms instead of 1.6 ms, measured with
    ``benchmarks/bench_checkpoint.py``)."""

    def __init__(self):
        self.pieces = {}  # dtype.str -> (member name, [flat arrays], [size so far])

    def array(self, a: np.ndarray) -> dict:
        if a.dtype.kind not in _ARRAY_KINDS:
            raise TypeError(f"cannot checkpoint an array of dtype {a.dtype} (only bool, "
                            "integer and floating arrays)")
        name, flat, used = self.pieces.setdefault(a.dtype.str,
                                                  (f"a{len(self.pieces)}", [], [0]))
        # the memory order is kept (as pickle keeps it): numpy's reductions may sum in
        # another order over another layout, and a resumed run must be bit-identical
        order = "F" if a.flags.f_contiguous and not a.flags.c_contiguous else "C"
        flat.append(a.ravel(order=order))
        entry = {KIND: "array", "member": name, "offset": used[0], "shape": list(a.shape),
                 "order": order}
        used[0] += a.size
        return entry

    def members(self) -> dict:
        """``{member name: flat array}``."""
        return {name: np.concatenate(flat) for name, flat, _ in self.pieces.values()}

    def __call__(self, obj):
        if obj is None or isinstance(obj, (bool, str)):
            return obj
        if isinstance(obj, np.ndarray):
            return self.array(obj)
        if isinstance(obj, np.generic):  # before float: np.float64 is a float
            if obj.dtype.kind not in _ARRAY_KINDS:
                raise TypeError(f"cannot checkpoint a numpy scalar of dtype {obj.dtype}")
            return {KIND: "scalar", "dtype": obj.dtype.str, "value": self(obj.item())}
        if isinstance(obj, int):
            return int(obj)
        if isinstance(obj, float):
            return float(obj) if math.isfinite(obj) else {KIND: "float", "value": repr(obj)}
        if isinstance(obj, list):
            if _is_history(obj):
                return self.history(obj)
            return [self(v) for v in obj]
        if isinstance(obj, tuple):
            return {KIND: "tuple", "items": [self(v) for v in obj]}
        if isinstance(obj, dict):
            if all(isinstance(k, str) for k in obj) and KIND not in obj:
                return {k: self(v) for k, v in obj.items()}
            return {KIND: "dict", "items": [[self(k), self(v)] for k, v in obj.items()]}
        if isinstance(obj, np.random.Generator):
            return self.generator(obj)
        if type(obj).__name__ in _RECORDS and type(obj) is _RECORDS[type(obj).__name__]:
            return {KIND: type(obj).__name__,
                    "fields": {f.name: self(getattr(obj, f.name)) for f in fields(obj)
                               if f.name != "problem"}}
        raise TypeError(f"cannot checkpoint a {type(obj).__module__}.{type(obj).__qualname__}")

    def history(self, hist: list) -> dict:
        """A history (list of HistoryEntry) by columns: one array for all fronts (with a
        record per generation, encoding and decoding took 1.8x as long: 4.1 ms against
        2.3 ms on the paper task, measured)."""
        return {KIND: "history", "n_gen": self([h.n_gen for h in hist]),
                "n_eval": self([h.n_eval for h in hist]),
                "time_total": self([h.time_total for h in hist]),
                "rows": [int(h.F.shape[0]) for h in hist],
                "F": self.array(np.concatenate([h.F for h in hist]))}

    def generator(self, rng: np.random.Generator) -> dict:
        bg = rng.bit_generator
        name = type(bg).__name__
        if BIT_GENERATORS.get(name) is not type(bg):
            raise TypeError(f"cannot checkpoint a Generator on {name} (allowed: "
                            f"{', '.join(BIT_GENERATORS)})")
        ss = getattr(bg, "seed_seq", None)
        seq = None
        if isinstance(ss, np.random.SeedSequence):
            seq = {"entropy": self(ss.entropy), "spawn_key": list(ss.spawn_key),
                   "pool_size": int(ss.pool_size),
                   "n_children_spawned": int(ss.n_children_spawned)}
        return {KIND: "generator", "bit_generator": name, "state": self(bg.state),
                "seed_seq": seq}


def _is_history(obj: list) -> bool:
    """A non-empty list of HistoryEntry whose fronts are C-ordered arrays of one dtype
    and width (they are stacked into one array; any other list is written as a list)."""
    if not obj or not all(type(h) is HistoryEntry for h in obj):
        return False
    F0 = obj[0].F
    return all(isinstance(h.F, np.ndarray) and h.F.ndim == 2 and h.F.flags.c_contiguous
               and h.F.dtype == F0.dtype and h.F.shape[1] == F0.shape[1] for h in obj)


def _digest(meta: np.ndarray, arrays: dict) -> bytes:
    """SHA-256 (hex, ASCII) of ``meta``'s bytes and, in name order, of each array's
    name, dtype, shape and C-ordered bytes."""
    h = hashlib.sha256(meta.tobytes())
    for name in sorted(arrays):
        a = arrays[name]
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest().encode("ascii")


def dumps(payload: dict) -> bytes:
    """``payload`` (a dict of JSON values, arrays, numpy scalars, tuples, Generators and
    engine records) as the bytes of a checkpoint archive; State and Result values lose
    their problem reference.

    Raises
    ------
    TypeError
        For a value of any other type (nothing is written that could not be read back).
    """
    enc = _Encoder()
    tree = enc(dict(payload))
    arrays = enc.members()
    doc = {"format": FORMAT, "version": VERSION,
           "arrays": {n: [a.dtype.str, list(a.shape)] for n, a in arrays.items()},
           "payload": tree}
    meta = np.frombuffer(json.dumps(doc, allow_nan=False, separators=(",", ":")).encode(),
                         dtype=np.uint8)
    digest = np.frombuffer(_digest(meta, arrays), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, meta=meta, sha256=digest, **arrays)
    return buf.getvalue()


# ---------------------------------------------------------------------- reading
def _members(data: bytes) -> dict:
    if not data.startswith(b"PK\x03\x04"):
        raise CheckpointError("not a checkpoint archive (.npz)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            out = {}
            for name in z.files:
                try:
                    out[name] = z[name]
                except ValueError as exc:  # an object array: refused unread
                    raise CheckpointError(f"member {name!r}: {exc}") from None
    except CheckpointError:
        raise
    except Exception as exc:  # noqa: BLE001 — zipfile and numpy's header parser raise
        # many kinds (BadZipFile, ValueError, EOFError, struct.error, ...) on damage
        raise CheckpointError(f"damaged archive ({type(exc).__name__}: {exc})") from None
    for name, a in out.items():
        if not isinstance(a, np.ndarray):  # a member that is no .npy: np.load gives bytes
            raise CheckpointError(f"member {name!r} is not an array")
        if a.dtype.kind not in _ARRAY_KINDS:
            raise CheckpointError(f"member {name!r} has dtype {a.dtype}")
    return out


def _document(data: bytes) -> tuple[dict, dict]:
    arrays = _members(data)
    meta, digest = arrays.pop("meta", None), arrays.pop("sha256", None)
    if meta is None or digest is None or meta.dtype != np.uint8 or digest.dtype != np.uint8:
        raise CheckpointError("not a checkpoint archive (no meta or sha256 member)")
    if digest.tobytes() != _digest(meta, arrays):
        raise CheckpointError("checksum mismatch (the file was damaged or edited)")
    try:
        doc = json.loads(meta.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise CheckpointError(f"unreadable meta member: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CheckpointError("not an evolution checkpoint")
    if doc.get("version") != VERSION:
        raise CheckpointError(f"format version {doc.get('version')!r} (this engine reads "
                              f"version {VERSION})")
    declared = doc.get("arrays")
    if not isinstance(declared, dict) or set(declared) != set(arrays):
        raise CheckpointError("the archive's members are not the ones its meta declares")
    for name, a in arrays.items():
        if declared[name] != [a.dtype.str, list(a.shape)]:
            raise CheckpointError(f"member {name!r} is not the declared {declared[name]}")
    return doc, arrays


class _Decoder:
    def __init__(self, arrays: dict, problem):
        self.arrays = arrays
        self.problem = problem

    def __call__(self, obj):
        if isinstance(obj, list):
            return [self(v) for v in obj]
        if not isinstance(obj, dict):
            return obj
        if KIND not in obj:
            return {k: self(v) for k, v in obj.items()}
        kind = obj[KIND]
        try:
            if kind == "array":
                return self.array(obj)
            if kind == "scalar":
                dt = np.dtype(obj["dtype"])
                if dt.kind not in _ARRAY_KINDS:
                    raise CheckpointError(f"scalar of dtype {dt}")
                return dt.type(self(obj["value"]))
            if kind == "float":
                if obj["value"] not in ("inf", "-inf", "nan"):
                    raise CheckpointError(f"float {obj['value']!r}")
                return float(obj["value"])
            if kind == "tuple":
                return tuple(self(v) for v in obj["items"])
            if kind == "dict":
                return {self(k): self(v) for k, v in obj["items"]}
            if kind == "generator":
                return self.generator(obj)
            if kind == "history":
                return self.history(obj)
            if kind in _RECORDS:
                return self.record(_RECORDS[kind], obj["fields"])
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, CheckpointError):
                raise
            raise CheckpointError(f"malformed {kind!r} entry ({type(exc).__name__}: "
                                  f"{exc})") from None
        raise CheckpointError(f"unknown entry kind {kind!r}")

    def array(self, obj) -> np.ndarray:
        flat = self.arrays[obj["member"]]
        shape, start, order = tuple(obj["shape"]), obj["offset"], obj["order"]
        if not all(isinstance(n, int) and n >= 0 for n in (start, *shape)) or \
                order not in ("C", "F"):
            raise CheckpointError(f"array entry {obj!r}")
        size = math.prod(shape)
        if start + size > flat.size:
            raise CheckpointError(f"array entry beyond its member ({start} + {size} > "
                                  f"{flat.size})")
        return flat[start:start + size].reshape(shape, order=order).copy(order="K")

    def history(self, obj) -> list:
        cols = [self(obj[k]) for k in ("n_gen", "n_eval", "time_total")]
        rows, F = obj["rows"], self(obj["F"])
        if not isinstance(rows, list) or not all(isinstance(c, list) and len(c) == len(rows)
                                                 for c in cols) \
                or not isinstance(F, np.ndarray) or F.ndim != 2 \
                or not all(isinstance(r, int) and r >= 0 for r in rows) \
                or sum(rows) != F.shape[0]:
            raise CheckpointError("malformed history entry")
        cuts = np.cumsum([0, *rows])
        return [HistoryEntry(g, e, F[a:b].copy(), t)
                for g, e, t, a, b in zip(*cols, cuts[:-1], cuts[1:])]

    def generator(self, obj) -> np.random.Generator:
        cls = BIT_GENERATORS.get(obj["bit_generator"])
        if cls is None:
            raise CheckpointError(f"bit generator {obj['bit_generator']!r} is not one of "
                                  f"{', '.join(BIT_GENERATORS)}")
        seq = obj.get("seed_seq")
        if seq is not None:
            entropy = self(seq["entropy"])
            seq = np.random.SeedSequence(entropy, spawn_key=tuple(seq["spawn_key"]),
                                         pool_size=seq["pool_size"],
                                         n_children_spawned=seq["n_children_spawned"])
        bg = cls(seq)
        bg.state = self(obj["state"])
        return np.random.Generator(bg)

    def record(self, cls, given: dict):
        names = {f.name for f in fields(cls)} - {"problem"}
        if not isinstance(given, dict) or set(given) != names:
            raise CheckpointError(f"{cls.__name__} entry with fields "
                                  f"{sorted(given) if isinstance(given, dict) else given!r}")
        values = {k: self(v) for k, v in given.items()}
        for f in fields(cls):  # the declared types (annotations are strings here)
            want = _FIELD_TYPES.get(f.type)
            if want is not None and (not isinstance(values[f.name], want)
                                     or (want is numbers.Integral
                                         and isinstance(values[f.name], (bool, np.bool_)))):
                raise CheckpointError(f"{cls.__name__}.{f.name} = {values[f.name]!r:.60}")
        if cls is ProblemInfo:
            return ProblemInfo(problem=self.problem, **_checked_info(values, self.problem))
        obj = cls(**values)
        if cls is State:
            _check_state(obj)
        return obj


_FIELD_TYPES = {"np.ndarray": np.ndarray, "int": numbers.Integral, "float": numbers.Real,
                "bool": (bool, np.bool_), "str": str, "dict": dict,
                "list | None": (list, type(None)), "State | None": (State, type(None)),
                "ProblemInfo": ProblemInfo, "np.random.Generator": np.random.Generator}


def _checked_info(v: dict, problem) -> dict:
    for k in ("n_var", "n_obj", "n_constr"):
        if v[k] < 0:
            raise CheckpointError(f"ProblemInfo.{k} = {v[k]!r}")
    shapes = {"xl": (v["n_var"],), "xu": (v["n_var"],), "maximize": (v["n_obj"],),
              "sign": (v["n_obj"],)}
    for k, shape in shapes.items():
        if v[k].shape != shape:
            raise CheckpointError(f"ProblemInfo.{k} is not an array of shape {shape}")
    if problem is not None:
        for k in ("n_var", "n_obj", "n_constr"):
            if int(getattr(problem, k)) != v[k]:
                raise CheckpointError(f"written for another problem ({k} {v[k]}, this "
                                      f"problem's {int(getattr(problem, k))})")
        for k in ("xl", "xu"):
            if not np.array_equal(np.asarray(getattr(problem, k), dtype=float), v[k]):
                raise CheckpointError(f"written for another problem (other bounds {k})")
    return v


def _check_state(st: State) -> None:
    """Sizes of a decoded State (its field types are checked already): a consistent file
    may still be a crafted one, and the engine must not meet a population of the wrong
    shape."""
    i = st.info
    N = st.X.shape[0] if st.X.ndim == 2 else -1
    shapes = {"X": (N, i.n_var), "F": (N, i.n_obj), "F_user": (N, i.n_obj),
              "G": (N, i.n_constr), "cv": (N,), "nonfinite": (N,), "rank": (N,), "crowd": (N,)}
    for k, shape in shapes.items():
        if getattr(st, k).shape != shape:
            raise CheckpointError(f"State.{k} is not an array of shape {shape}")
    for k in ("n_gen", "n_eval", "n_nonfinite"):
        if getattr(st, k) < 0:
            raise CheckpointError(f"State.{k} = {getattr(st, k)!r}")


def loads(data: bytes, problem) -> dict:
    """Inverse of :func:`dumps`, attaching ``problem`` (may be None) to every State.

    Raises
    ------
    CheckpointError
        The bytes are not a checkpoint of this version, are damaged, fail the checksum,
        or were written for a problem of other sizes or bounds.
    """
    try:
        doc, arrays = _document(bytes(data))
        payload = _Decoder(arrays, problem)(doc.get("payload"))
    except RecursionError:
        raise CheckpointError("nested too deeply") from None
    if not isinstance(payload, dict):
        raise CheckpointError("the payload is not a dict")
    return payload
