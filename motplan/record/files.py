"""The run folder's files: names, format version, atomic writing, and reading
``result.json`` and ``samples.npz`` as raw data (the only place that opens them; the
typed records of :mod:`motplan.record` parse what is read here).

A run folder (docs/design.md section 9) holds ``result.json`` (:data:`RESULT_FILE`, in
:data:`FORMAT_VERSION`), ``samples.npz`` (:data:`SAMPLES_FILE`), ``summary.md`` and
``figures/``. Every file is written to a temporary name in the same folder, fsynced and
renamed, so none is ever half-written.
"""
from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

RESULT_FILE = "result.json"
SAMPLES_FILE = "samples.npz"
FORMAT_VERSION = 3
# format 2 (motplan before the typed record): the same keys without ``reason_code``;
# read as is (a missing code is derived from nothing: None). Format 1 is refused.
READABLE_VERSIONS = (2, 3)

_UMASK = os.umask(0)
os.umask(_UMASK)


class RunFolderError(ValueError):
    """A run folder that cannot be read: ``file`` (the path at fault), ``key`` (the
    dotted key inside ``result.json``, or None) and ``reason``; ``str()`` is the one
    line ``"{file}: {key}: {reason}"`` (the CLI prints it as is, exit code 2)."""

    def __init__(self, file, key: str | None, reason: str):
        self.file, self.key, self.reason = str(file), key, reason
        super().__init__(": ".join(p for p in (self.file, key, reason) if p))


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a
    rename, so that ``path`` holds either its old content or all of ``data``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: Path, data) -> None:
    """:func:`write_bytes_atomic` of ``data`` as indented JSON."""
    write_bytes_atomic(path, json.dumps(data, indent=1).encode())


def write_samples(path: Path, samples: dict) -> None:
    """``samples`` (name -> array) as an ``.npz`` archive, atomically."""
    buf = io.BytesIO()
    np.savez(buf, **samples)
    write_bytes_atomic(path, buf.getvalue())


def read_result_json(run_dir) -> tuple[dict, Path]:
    """The parsed ``result.json`` of a run folder and its path, after the checks every
    reader needs first: the folder and the file exist, the file is a JSON object of a
    readable ``format_version``. :class:`RunFolderError` otherwise."""
    run_dir = Path(run_dir)
    if not run_dir.exists():
        raise RunFolderError(run_dir, None, "no such run folder")
    if not run_dir.is_dir():
        raise RunFolderError(run_dir, None, "is not a folder (expected a motplan run folder)")
    path = run_dir / RESULT_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunFolderError(path, None, "missing: not a motplan run folder") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise RunFolderError(path, None, f"unreadable: {exc}") from None
    if not isinstance(data, dict):
        raise RunFolderError(path, None, "expected a JSON object at the top level")
    version = data.get("format_version")
    if version not in READABLE_VERSIONS:
        raise RunFolderError(path, "format_version", f"{version!r} is not supported "
                             f"(this motplan reads versions "
                             f"{', '.join(map(str, READABLE_VERSIONS))}; rerun the scenario)")
    return data, path


def read_samples(run_dir) -> dict | None:
    """The arrays of ``samples.npz`` (``{alg}_{which}_{field}``), or None if absent/corrupt."""
    path = Path(run_dir) / SAMPLES_FILE
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):  # damaged or not an archive
        return None
