"""A compile cache others could write is an environment failure: ``motplan run`` exits
1 with one line naming the folder, and writes nothing."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from symbolic.codegen import find_compiler

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="needs a C compiler")


def _run(cli, cache, *args):
    env = {**cli.env(), "MOTPLAN_CACHE": str(cache)}
    return subprocess.run(cli.cmd(*args), env=env, stdin=subprocess.DEVNULL,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("mode", [0o775, 0o777])
def test_run_refuses_a_cache_others_can_write(cli, cli_small_toml, tmp_path, mode):
    cache = tmp_path / "cache"
    cache.mkdir()
    cache.chmod(mode)
    out = tmp_path / "run"
    proc = _run(cli, cache, "run", cli_small_toml, "--no-refine", "--no-plots", "--out", out)
    assert proc.returncode == 1, cli.describe(proc)
    assert proc.stdout == "" and "Traceback" not in proc.stderr
    assert proc.stderr == (f"motplan: error: {cache}: compile cache folder writable by group "
                           f"or others (mode {mode:04o}): refused, nothing is loaded from it; "
                           f"fix with `chmod go-w {cache}`\n")
    assert not out.exists() and list(cache.iterdir()) == []
    # the control: the same command once the folder is private (with the session's
    # libraries, so that nothing needs compiling)
    cache.chmod(0o700)
    for f in Path(cli.env()["MOTPLAN_CACHE"]).iterdir():
        if f.is_file():
            shutil.copy2(f, cache / f.name)
    cli.assert_ok(_run(cli, cache, "run", cli_small_toml, "--no-refine", "--no-plots",
                       "--algorithm", "nsga2", "--out", out))
    assert (out / "result.json").is_file()
