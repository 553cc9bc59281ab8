"""Run folders are data: a crafted checkpoint (a pickle, an archive with an object array)
under every checkpoint file name, a damaged one or one that fails its checksum makes
``motplan run --resume`` and a campaign resume stop with exit code 2 and one line, and
runs nothing of the file's."""
from __future__ import annotations

import io
import json
import os
import pickle
import re
import shutil
import signal
import zipfile
from pathlib import Path

import numpy as np
import pytest

from evolution import checkpoint as ck
from motplan.campaign import campaign_from_dict
from motplan.checkpoints import (CHECKPOINT, LEGACY_CHECKPOINT, CheckpointUnreadable, Interrupted,
                                 read_checkpoint)
from motplan.runner import RunOptions, execute_run
from motplan.scenario import load_scenario

NAMES = (CHECKPOINT, LEGACY_CHECKPOINT)  # every file name a checkpoint has had
CAMPAIGN = {"name": "safety", "seeds": [1],
            "variants": [{"algorithm": "nsga2", "pop_size": 20, "n_gen": 5}]}


class Payload:
    """Unpickling this creates ``marker`` (what a planted checkpoint would do)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.system, (f"touch '{self.marker}'",))


def _members(data: bytes) -> dict:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _archive(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # allow_pickle on writing (numpy's default): object arrays too
    return buf.getvalue()


def crafted(kind: str, real: bytes, marker: Path) -> bytes:
    """A planted checkpoint: ``pickle`` (the old format's shape, with a payload),
    ``object-array`` (a real checkpoint whose first array member is an object array),
    ``object-meta`` (its JSON member replaced by one)."""
    if kind == "pickle":
        return pickle.dumps({"format": 1, "payload": {"raw": Payload(marker)}})
    arrays = _members(real)
    arrays["a0" if kind == "object-array" else "meta"] = np.array([Payload(marker)], dtype=object)
    return _archive(arrays)


def live(data: bytes, member: str) -> None:
    """Unpickle ``data`` (a pickle, or an archive's object-array ``member``) as an unsafe
    reader would: the controls that show a planted payload would run."""
    if not data.startswith(b"PK"):
        pickle.loads(data)
        return
    with zipfile.ZipFile(io.BytesIO(data)) as z, z.open(member + ".npy") as fh:
        np.lib.format.read_array(fh, allow_pickle=True)


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory, cli_small_toml):
    """A real run folder stopped by SIGINT at NSGA-II's generation 2 (checkpoint and
    partial result.json)."""
    folder = tmp_path_factory.mktemp("interrupted") / "run"

    def ctrl_c(name, info):
        if info.n_gen == 2:
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(Interrupted):
        execute_run(load_scenario(cli_small_toml), folder,
                    RunOptions(algorithms=("nsga2",), refine=False, seed=1, progress=ctrl_c),
                    plots=False, checkpoint_every=1)
    assert (folder / CHECKPOINT).is_file() and not (folder / LEGACY_CHECKPOINT).exists()
    return folder


def _copy(interrupted, dest: Path) -> Path:
    shutil.copytree(interrupted, dest)
    return dest


def _campaign(cli, tmp_path, checkpoint_name: str, data: bytes):
    """A campaign folder (spec, campaign.json, one run folder) whose run holds ``data``
    under ``checkpoint_name``; returns ``(spec path, campaign folder, checkpoint path)``."""
    tmp_path.mkdir(exist_ok=True)
    spec = tmp_path / "safety.toml"
    spec.write_text(cli.dump_toml(CAMPAIGN))
    out = tmp_path / "camp"
    run = Path(campaign_from_dict(CAMPAIGN, str(spec)).runs(out.resolve())[0].folder)
    run.mkdir(parents=True)
    (out / "campaign.json").write_text("{}")
    (run / checkpoint_name).write_bytes(data)
    return spec, out, run / checkpoint_name


def _assert_refused(cli, proc, path, marker, name):
    line = cli.assert_user_error(proc, str(path))
    assert ("obsolete" in line and "unsafe" in line) if name == LEGACY_CHECKPOINT \
        else "unreadable checkpoint" in line, line
    assert not marker.exists(), "the planted payload ran"


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("kind", ["pickle", "object-array", "object-meta"])
def test_planted_checkpoint_resume_runs_nothing(cli, interrupted, tmp_path, name, kind):
    marker = tmp_path / "MARKER"
    real = (interrupted / CHECKPOINT).read_bytes()
    bad = crafted(kind, real, marker)
    run = _copy(interrupted, tmp_path / "run")
    (run / CHECKPOINT).unlink()
    (run / name).write_bytes(bad)
    before = cli.tree(tmp_path)
    _assert_refused(cli, cli.run("run", "--resume", run, "--no-plots"), run / name, marker, name)
    assert cli.tree(tmp_path) == before  # nothing written
    spec, out, path = _campaign(cli, tmp_path / "c", name, bad)
    _assert_refused(cli, cli.run("campaign", spec, "--out", out, "--quiet"), path, marker, name)
    assert not (out / "statistics.json").exists()
    # the control: the payload is live (unpickling it does create the marker)
    live(bad, "a0" if kind == "object-array" else "meta")
    assert marker.exists()


def _garbled(real: bytes) -> bytes:
    bad = bytearray(real)
    for pos in range(len(bad) // 3, len(bad) // 3 + 64):  # inside the first large member
        bad[pos] ^= 0xFF
    return bytes(bad)


def _checksum_mismatch(real: bytes) -> bytes:
    arrays = _members(real)  # one value nudged; the zip's CRCs are recomputed on writing
    arrays["a0"] = arrays["a0"].copy()
    arrays["a0"][0] = np.nextafter(arrays["a0"][0], np.inf)
    return _archive(arrays)


DAMAGE = {"truncated": (lambda real: real[: len(real) // 2], "unreadable checkpoint"),
          "garbled": (_garbled, "unreadable checkpoint"),
          "checksum-mismatch": (_checksum_mismatch, "checksum mismatch"),
          "empty": (lambda real: b"", "not a checkpoint archive")}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_damaged_checkpoint_is_bad_input_in_one_line(cli, interrupted, tmp_path, damage):
    make, fragment = DAMAGE[damage]
    run = _copy(interrupted, tmp_path / "run")
    bad = make((run / CHECKPOINT).read_bytes())
    (run / CHECKPOINT).write_bytes(bad)
    before = cli.tree(tmp_path)
    cli.assert_user_error(cli.run("run", "--resume", run, "--no-plots"),
                          f"{run / CHECKPOINT}: ", fragment)
    assert cli.tree(tmp_path) == before
    if damage == "checksum-mismatch":  # and in a campaign
        spec, out, path = _campaign(cli, tmp_path / "c", CHECKPOINT, bad)
        line = cli.assert_user_error(cli.run("campaign", spec, "--out", out, "--quiet"),
                                     str(path), fragment)
        assert "delete the run folder" in line


def test_the_untouched_checkpoint_resumes(cli, interrupted, tmp_path):
    """The control of the tests above: the same folder, not tampered with, resumes."""
    run = _copy(interrupted, tmp_path / "run")
    assert read_checkpoint(run)["current"] == "nsga2"
    proc = cli.run("run", "--resume", run, "--no-plots")
    cli.assert_ok(proc)
    assert json.loads((run / "result.json").read_text())["complete"] is True
    assert not (run / CHECKPOINT).exists()


def test_a_consistent_checkpoint_of_another_shape_is_refused(interrupted, tmp_path):
    """Checksummed (written by the module, say) but not what a run writes."""
    run = _copy(interrupted, tmp_path / "run")
    payload = read_checkpoint(run)
    for key, value in (("options", {"algorithms": ["os.system"]}), ("raw", "x"),
                       ("results", {"nsga2": "x"}), ("current", "mode")):
        (run / CHECKPOINT).write_bytes(ck.dumps({**payload, key: value}))
        with pytest.raises(CheckpointUnreadable, match=re.escape(key)):
            read_checkpoint(run)


def test_no_reader_of_a_run_folder_can_unpickle():
    """Every np.load in the repository says allow_pickle=False; no package module
    imports pickle (the multiprocessing of the refinement pickles only between the
    run's own processes)."""
    root = Path(__file__).resolve().parents[2]
    files = [p for d in ("evolution", "symbolic", "refine", "motplan", "tests", "benchmarks")
             for p in (root / d).rglob("*.py")]
    assert len(files) > 50
    loads = 0
    for p in files:
        text = p.read_text()
        for m in re.finditer(r"np\.load\(([^()]|\([^()]*\))*\)", text):
            loads += 1
            assert "allow_pickle=False" in m.group(0), f"{p}: {m.group(0)}"
        if root / "tests" not in p.parents and root / "benchmarks" not in p.parents:
            assert not re.search(r"^\s*(import|from)\s+(c?pickle|dill|cloudpickle|marshal)\b",
                                 text, re.M), p
    assert loads >= 4
