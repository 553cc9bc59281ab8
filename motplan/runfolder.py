"""The run-folder format: what every reader and writer of a run folder shares.

A run folder (DESIGN section 9) holds ``result.json`` (:data:`RESULT_FILE`, in
:data:`FORMAT_VERSION`), ``samples.npz`` (:data:`SAMPLES_FILE`), ``summary.md`` and
``figures/``. This module is the bottom of :mod:`motplan`: it imports no other motplan
module, and the runner, export, verify, plots, the campaign and the CLI use it.

- writing: :func:`write_bytes_atomic`, :func:`write_json_atomic` (a temporary name in
  the same folder, fsync, rename: a file is never half-written);
- reading: :func:`load_result` (``result.json`` checked for what every reader needs,
  :func:`check_result`), :func:`load_samples`;
- its content: :func:`solutions` (every reported solution with a trajectory),
  :func:`check_record` (a DESIGN section-3 trajectory record), :func:`task_from_result`
  (the :class:`~symbolic.task.Task` the run planned for).
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

_UMASK = os.umask(0)
os.umask(_UMASK)


# ---------------------------------------------------------------------- writing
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
