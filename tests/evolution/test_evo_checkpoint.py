"""evolution.checkpoint: exact round trips, resumes bit for bit, and files that hold
data only (a crafted pickle or object array is refused unread, damage is detected)."""
import io
import json
import os
import zipfile

import numpy as np
import pytest

from evolution import MODE, NSGA2, minimize
from evolution import checkpoint as ck
from evolution.checkpoint import CheckpointError, dumps, loads
from evolution.result import HistoryEntry, Result
from evolution.state import State
from evolution.testproblems import BNH, ZDT


def members(data: bytes) -> dict:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def rearchive(data: bytes, edit=None, replace=None, drop=(), digest=True) -> bytes:
    """``data`` re-written with its meta JSON edited by ``edit(doc)``, members replaced
    or dropped, and (``digest``) a checksum recomputed the way the module does, so that
    only the check under test can refuse the result."""
    arrays = members(data)
    doc = json.loads(arrays["meta"].tobytes())
    if edit is not None:
        edit(doc)
    arrays["meta"] = np.frombuffer(json.dumps(doc).encode(), dtype=np.uint8)
    arrays.update(replace or {})
    for k in drop:
        arrays.pop(k)
    if digest:
        body = {k: v for k, v in arrays.items() if k not in ("meta", "sha256")}
        arrays["sha256"] = np.frombuffer(ck._digest(arrays["meta"], body), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # allow_pickle (numpy's default on writing): object arrays too
    return buf.getvalue()


class Payload:
    """A pickle payload: unpickling it creates ``marker`` (``os.system('touch ...')``)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.system, (f"touch '{self.marker}'",))


@pytest.fixture(scope="module")
def half_run():
    """BNH (2 objectives, 2 constraints) stopped after 5 of 12 generations, with history."""
    return minimize(BNH(), NSGA2(pop_size=20), n_gen=5, seed=3, history=True)


@pytest.mark.parametrize("alg", [NSGA2(pop_size=20), MODE(pop_size=20, stop_when_all_rank1=False)],
                         ids=["nsga2", "mode"])
def test_resume_from_a_checkpoint_equals_one_run(alg):
    full = minimize(BNH(), alg, n_gen=12, seed=3)
    half = minimize(BNH(), alg, n_gen=5, seed=3)
    back = loads(dumps({"state": half.state}), BNH())["state"]
    assert back is not half.state and back.info.problem is not None
    rest = minimize(BNH(), alg, n_gen=12, state=back)
    assert rest.n_gen == full.n_gen and rest.n_eval == full.n_eval
    for k in ("pop_X", "pop_F", "pop_G", "pop_cv", "pop_rank", "X", "F"):
        assert np.array_equal(getattr(rest, k), getattr(full, k)), k
    assert rest.state.rng.bit_generator.state == full.state.rng.bit_generator.state


def test_a_result_and_its_history_round_trip_exactly(half_run):
    back = loads(dumps({"result": half_run, "pair": (half_run, half_run.history)}), BNH())
    r = back["result"]
    assert isinstance(r, Result) and isinstance(r.state, State) and back["pair"][0] is not r
    for f in ("X", "F", "G", "pop_X", "pop_F", "pop_G", "pop_cv", "pop_rank", "maximize"):
        a, b = getattr(r, f), getattr(half_run, f)
        assert a.dtype == b.dtype and np.array_equal(a, b), f
    for f in ("feasible", "n_eval", "n_gen", "n_nonfinite", "time_total", "time_eval",
              "algorithm", "params", "seed", "stop_reason"):
        assert getattr(r, f) == getattr(half_run, f) and \
            type(getattr(r, f)) is type(getattr(half_run, f)), f
    assert len(r.history) == len(half_run.history) == 6
    for h, g in zip(r.history, half_run.history):
        assert isinstance(h, HistoryEntry)
        assert (h.n_gen, h.n_eval, h.time_total) == (g.n_gen, g.n_eval, g.time_total)
        assert h.F.shape == g.F.shape and np.array_equal(h.F, g.F)
    s, t = r.state, half_run.state
    for f in ("X", "F", "F_user", "G", "cv", "nonfinite", "rank", "crowd"):
        a, b = getattr(s, f), getattr(t, f)
        assert a.dtype == b.dtype and np.array_equal(a, b), f
    assert s.info.n_var == 2 and np.array_equal(s.info.xu, t.info.xu)
    assert isinstance(back["pair"], tuple) and len(back["pair"][1]) == 6


def test_values_round_trip_with_their_types():
    F_ordered = np.asfortranarray(np.arange(12.0).reshape(3, 4))
    p = {"nan": float("nan"), "inf": float("inf"), "ninf": -float("inf"), "negzero": -0.0,
         "subnormal": 5e-324, "big": 2 ** 100, "f32": np.float32(0.1), "i16": np.int16(-3),
         "b": np.bool_(True), "t": (1, (2.5, "x")), "l": [[1], []], "int_keys": {1: "a", 2: "b"},
         "kind_key": {"__kind__": "array", "name": "a0"}, "text": "ünïcode \u2713",
         "F": F_ordered, "zero_d": np.array(7.5), "empty": np.zeros((0, 6)),
         "bools": np.array([True, False]), "u8": np.arange(3, dtype=np.uint8),
         "i32": np.array([[-1, 2]], dtype=np.int32), "none": None, "flag": False}
    q = loads(dumps(p), None)
    assert set(q) == set(p)
    assert np.isnan(q["nan"]) and q["inf"] == np.inf and q["ninf"] == -np.inf
    assert str(q["negzero"]) == "-0.0" and q["subnormal"] == 5e-324 and q["big"] == 2 ** 100
    for k in ("f32", "i16", "b"):
        assert type(q[k]) is type(p[k]) and q[k] == p[k], k
    assert q["t"] == (1, (2.5, "x")) and q["l"] == [[1], []] and q["int_keys"] == {1: "a", 2: "b"}
    assert q["kind_key"] == p["kind_key"] and q["text"] == p["text"]
    for k in ("F", "zero_d", "empty", "bools", "u8", "i32"):
        assert q[k].dtype == p[k].dtype and q[k].shape == p[k].shape, k
        assert np.array_equal(q[k], p[k]), k
        assert q[k].flags.writeable and q[k].base is None, k  # an array of its own
    assert q["F"].flags.f_contiguous and not q["F"].flags.c_contiguous  # memory order kept
    assert q["none"] is None and q["flag"] is False


@pytest.mark.parametrize("name", sorted(ck.BIT_GENERATORS))
def test_every_allowed_bit_generator_continues_its_stream(name):
    rng = np.random.Generator(ck.BIT_GENERATORS[name](np.random.SeedSequence(42)))
    rng.random(3)
    rng.integers(0, 10, size=3, dtype=np.uint32)  # a half-used 64-bit word (has_uint32)
    back = loads(dumps({"rng": rng}), None)["rng"]
    assert type(back.bit_generator) is type(rng.bit_generator)
    assert np.array_equal(back.integers(0, 2 ** 31, size=5, dtype=np.uint32),
                          rng.integers(0, 2 ** 31, size=5, dtype=np.uint32))
    assert np.array_equal(back.random(100), rng.random(100))
    assert back.spawn(1)[0].random() == rng.spawn(1)[0].random()  # the seed sequence too


def test_a_bit_generator_off_the_allow_list_is_refused():
    data = dumps({"rng": np.random.default_rng(1)})

    def edit(doc):
        doc["payload"]["rng"]["bit_generator"] = "RandomState"
    with pytest.raises(CheckpointError, match="bit generator 'RandomState' is not one of"):
        loads(rearchive(data, edit), None)


def test_writing_refuses_what_could_not_be_read_back():
    for bad in (np.array([None, 1], dtype=object), np.array(["text"]), print,
                np.random.SeedSequence(1), {"k": {1j}}, np.complex128(1j)):
        with pytest.raises(TypeError, match="cannot checkpoint"):
            dumps({"x": bad})


def test_the_layout_is_one_archive_of_plain_arrays(half_run):
    data = dumps({"result": half_run, "n": 3})
    m = members(data)  # allow_pickle=False
    assert set(m) == {"meta", "sha256", "a0", "a1", "a2"}  # float64, int64, bool packed
    assert {m[k].dtype.kind for k in ("a0", "a1", "a2")} == {"f", "i", "b"}
    doc = json.loads(m["meta"].tobytes())
    assert doc["format"] == "evolution-checkpoint" and doc["version"] == ck.VERSION == 2
    assert doc["payload"]["n"] == 3 and doc["payload"]["result"]["__kind__"] == "Result"
    assert len(m["sha256"]) == 64
    assert b"\x80\x04" not in m["meta"].tobytes()


def test_crafted_pickles_and_object_arrays_are_refused_unread(tmp_path, half_run):
    marker = tmp_path / "MARKER"
    data = dumps({"result": half_run})
    blob = io.BytesIO()
    np.save(blob, np.array([Payload(marker)], dtype=object), allow_pickle=True)
    crafted = {
        "pickle": __import__("pickle").dumps({"format": 1, "payload": Payload(marker)}),
        "npy": blob.getvalue(),  # a bare .npy of an object array
        "object member": rearchive(data, replace={"a0": np.array([Payload(marker)])}, digest=False),
        "object meta": rearchive(data, replace={"meta": np.array([Payload(marker)])}, digest=False),
        "extra object member": rearchive(data, replace={"zz": np.array([Payload(marker)])},
                                         digest=False),
    }
    for kind, bad in crafted.items():
        with pytest.raises(CheckpointError):
            loads(bad, BNH())
        assert not marker.exists(), kind
    # the control: the payloads are live (unpickling one, as an unsafe reader would,
    # does create the marker)
    with zipfile.ZipFile(io.BytesIO(crafted["object member"])) as z, z.open("a0.npy") as fh:
        np.lib.format.read_array(fh, allow_pickle=True)
    assert marker.exists()


def test_damage_is_detected_never_misread(half_run):
    data = dumps({"result": half_run})
    rng = np.random.default_rng(0)
    cuts = [0, 3, 4, 100, len(data) // 2, len(data) - 22, len(data) - 1]
    for n in cuts:
        with pytest.raises(CheckpointError):
            loads(data[:n], BNH())
    # one byte changed, anywhere: refused, unless the byte is zip bookkeeping that no
    # reader looks at (a local header's time stamp, its zip64 extra field, ...) — then
    # what is read is exactly what was written; never is a member's data changed unseen
    data_bytes = np.zeros(len(data), bool)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        for info in z.infolist():
            head = data[info.header_offset:info.header_offset + 30]
            start = info.header_offset + 30 + int.from_bytes(head[26:28], "little") \
                + int.from_bytes(head[28:30], "little")
            data_bytes[start:start + info.compress_size] = True
    assert data_bytes.mean() > 0.9
    original, ignored = members(data), 0
    for pos in rng.integers(0, len(data), 400):
        bad = bytearray(data)
        bad[pos] ^= 0x5A
        try:
            back = loads(bytes(bad), BNH())
        except CheckpointError:
            continue
        assert not data_bytes[pos], pos
        again = members(dumps(back))  # (not the bytes: the zip's time stamps may differ)
        assert again.keys() == original.keys()
        assert all(np.array_equal(again[k], original[k]) for k in original)
        ignored += 1
    assert ignored < 40
    # edited with the archive's own CRCs right: only the SHA-256 tells
    m = members(data)
    edited = m["a0"].copy()
    edited[5] = np.nextafter(edited[5], np.inf)
    with pytest.raises(CheckpointError, match="checksum mismatch"):
        loads(rearchive(data, replace={"a0": edited}, digest=False), BNH())
    # a member from another checkpoint (same shapes, another run): a mixed state
    other = members(dumps({"result": minimize(BNH(), NSGA2(pop_size=20), n_gen=5, seed=4,
                                              history=True)}))
    with pytest.raises(CheckpointError, match="checksum mismatch"):
        loads(rearchive(data, replace={"a0": other["a0"]}, digest=False), BNH())


def test_consistent_files_of_another_shape_are_refused(half_run):
    data = dumps({"result": half_run, "state": half_run.state})

    def version(doc):
        doc["version"] = 3

    def no_field(doc):
        del doc["payload"]["state"]["fields"]["rank"]

    def bad_kind(doc):
        doc["payload"]["x"] = {"__kind__": "os.system", "args": ["touch x"]}

    def bad_offset(doc):
        doc["payload"]["state"]["fields"]["X"]["offset"] = 10 ** 9

    def bad_n_gen(doc):
        doc["payload"]["state"]["fields"]["n_gen"] = "five"

    def short_X(doc):
        doc["payload"]["state"]["fields"]["X"]["shape"] = [19, 2]

    cases = {version: "format version 3", no_field: "State entry with fields",
             bad_kind: "unknown entry kind 'os.system'", bad_offset: "beyond its member",
             bad_n_gen: "State.n_gen", short_X: "State.F is not an array of shape"}
    for edit, match in cases.items():
        with pytest.raises(CheckpointError, match=match):
            loads(rearchive(data, edit), BNH())
    with pytest.raises(CheckpointError, match="members are not the ones"):
        loads(rearchive(data, drop=["a2"]), BNH())
    with pytest.raises(CheckpointError, match="written for another problem"):
        loads(data, ZDT(1, n_var=2))  # two variables too, other bounds
    with pytest.raises(CheckpointError, match="another problem"):
        loads(data, ZDT(1, n_var=6))
