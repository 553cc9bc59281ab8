"""The compile cache cannot be planted: a folder, library or manifest that others can
write (or that another user owns) is refused, naming it; a library whose recorded
hashes do not match is rebuilt, never loaded (a planted library's constructor, which
runs on loading, never runs)."""
from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path

import casadi as ca
import pytest

from symbolic import codegen
from symbolic.codegen import UnsafeCacheError, compile_functions, find_compiler

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="needs a C compiler")


def tiny(k: float = 1.0) -> ca.Function:
    """A two-instruction Function (compiles in a fraction of a second); ``k`` changes
    its code, not its name."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("tiny", [x], [k * x[0] * x[1]], ["x"], ["y"])
    assert not f.has_free()
    return f


def value(lib) -> float:
    return float(lib.functions["tiny"](ca.DM([2.0, 3.0])))


def planted_library(tmp_path: Path, marker: Path) -> Path:
    """A shared library whose constructor (run by the dynamic loader when the library
    is loaded, before anyone looks for a symbol) creates ``marker``; it exports no
    CasADi function, so a load of it fails after the constructor ran."""
    src = tmp_path / "planted.c"
    src.write_text('#include <stdio.h>\n'
                   'static void __attribute__((constructor)) planted(void) {\n'
                   f'  FILE *f = fopen("{marker}", "w"); if (f) fclose(f);\n'
                   '}\n')
    out = tmp_path / "planted.so"
    subprocess.run([find_compiler(), "-shared", "-fPIC", str(src), "-o", str(out)], check=True)
    return out


def test_a_new_cache_is_private_whatever_the_umask(tmp_path):
    cache = tmp_path / "a" / "cache"
    old = os.umask(0o002)  # user-private-group systems: group-writable by default
    try:
        lib = compile_functions([tiny()], "tiny", cache)
        assert lib.rebuilt and value(lib) == 6.0
        assert cache.stat().st_mode & 0o777 == 0o700
        assert lib.path.stat().st_mode & 0o077 == 0
        assert lib.path.with_suffix(".json").stat().st_mode & 0o077 == 0
        again = compile_functions([tiny()], "tiny", cache)  # accepted: the cache's own files
        assert not again.rebuilt and value(again) == 6.0
    finally:
        os.umask(old)


def test_the_manifest_records_the_source_and_library_hashes(tmp_path):
    lib = compile_functions([tiny()], "tiny", tmp_path / "c")
    meta = json.loads(lib.path.with_suffix(".json").read_text())
    gen = tmp_path / "gen"
    src = codegen.generate_source([tiny()], "tiny", gen)
    assert meta["source_sha256"] == hashlib.sha256(src.read_bytes()).hexdigest()
    assert meta["sha256"] == hashlib.sha256(lib.path.read_bytes()).hexdigest()
    assert lib.path.name == f"tiny_{meta['key']}.so" and meta == lib.info


@pytest.mark.parametrize("mode", [0o770, 0o707, 0o777, 0o720])
def test_a_cache_folder_others_can_write_is_refused(tmp_path, mode):
    cache = tmp_path / "cache"
    compile_functions([tiny()], "tiny", cache)  # a good library is there
    before = sorted(os.listdir(cache))
    cache.chmod(mode)
    with pytest.raises(UnsafeCacheError) as exc:
        compile_functions([tiny()], "tiny", cache)
    msg = str(exc.value)
    assert msg.startswith(f"{cache}: compile cache folder writable by group or others")
    assert f"mode {mode:04o}" in msg and f"chmod go-w {cache}" in msg and "\n" not in msg
    assert sorted(os.listdir(cache)) == before  # nothing built, nothing left behind
    cache.chmod(0o700)
    assert not compile_functions([tiny()], "tiny", cache).rebuilt  # the control


def test_a_cache_folder_of_another_user_is_refused(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    uid = os.geteuid()
    monkeypatch.setattr(os, "geteuid", lambda: uid + 1)  # as if another user owned it
    with pytest.raises(UnsafeCacheError, match=rf"^{cache}: compile cache folder owned by "
                       rf"another user \(uid {uid}, this process runs as {uid + 1}\)"):
        compile_functions([tiny()], "tiny", cache)
    assert os.listdir(cache) == []


@pytest.mark.parametrize("which", ["library", "manifest"])
def test_a_cached_file_others_can_write_is_refused(tmp_path, which):
    cache = tmp_path / "cache"
    lib = compile_functions([tiny()], "tiny", cache).path
    path = lib if which == "library" else lib.with_suffix(".json")
    path.chmod(0o666)
    with pytest.raises(UnsafeCacheError, match=rf"^{path}: cached library.* writable by group "
                       r"or others \(mode 0666\)"):
        compile_functions([tiny()], "tiny", cache)


def test_a_cached_library_of_another_user_is_refused(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    lib = compile_functions([tiny()], "tiny", cache).path
    real = os.stat

    def stat(p, *args, **kwargs):  # the library (only) as if another user owned it
        st = real(p, *args, **kwargs)
        if os.fspath(p) == str(lib):
            fields = list(st[:10])
            fields[4] = st.st_uid + 1  # st_uid
            return os.stat_result(fields)
        return st
    monkeypatch.setattr(os, "stat", stat)
    with pytest.raises(UnsafeCacheError, match=rf"^{lib}: cached library owned by another user"):
        compile_functions([tiny()], "tiny", cache)


def _forge(manifest: Path, **changes):
    meta = json.loads(manifest.read_text())
    for k, v in changes.items():
        if v is None:
            meta.pop(k, None)
        else:
            meta[k] = v
    manifest.write_text(json.dumps(meta))


def _build_unloaded(cache: Path, tmp: Path) -> Path:
    """The cached library of :func:`tiny`, built but not loaded in this process (the
    dynamic loader hands out a library already loaded from a path again, whatever the
    file at that path now holds, so a test of what is loaded must start unloaded)."""
    src = codegen.generate_source([tiny()], "tiny", tmp)
    lib, rebuilt, _ = codegen.compile_source(src, "tiny", cache)
    assert rebuilt
    return lib


@pytest.mark.parametrize("forgery", ["library-only", "library-hash-forged",
                                     "old-manifest-forged", "control-consistent-forgery"])
def test_a_library_whose_hashes_do_not_match_is_rebuilt_never_loaded(tmp_path, forgery):
    marker = tmp_path / "MARKER"
    planted = planted_library(tmp_path, marker)
    cache = tmp_path / "cache"
    lib = _build_unloaded(cache, tmp_path / "gen")
    manifest = lib.with_suffix(".json")
    tmp = lib.with_name(lib.name + ".planted")
    shutil.copyfile(planted, tmp)
    os.replace(tmp, lib)  # a planted library under the expected name
    planted_sha = hashlib.sha256(lib.read_bytes()).hexdigest()
    if forgery == "library-hash-forged":  # its hash recorded, but not its source's
        _forge(manifest, sha256=planted_sha, source_sha256="0" * 64)
    elif forgery == "old-manifest-forged":  # a manifest of before the source hash
        _forge(manifest, sha256=planted_sha, source_sha256=None)
    elif forgery == "control-consistent-forgery":
        # whoever can write the folder can forge a consistent manifest: then the library
        # is loaded (hence the folder checks) — the control that shows a load is seen
        _forge(manifest, sha256=planted_sha)
    again = compile_functions([tiny()], "tiny", cache)
    assert again.rebuilt and again.path == lib and value(again) == 6.0
    meta = json.loads(manifest.read_text())
    assert meta["sha256"] == hashlib.sha256(lib.read_bytes()).hexdigest() != planted_sha
    if forgery.startswith("control"):
        assert marker.exists()  # loaded (its constructor ran), failed to load, rebuilt
        return
    assert not marker.exists(), "the planted library was loaded"
    ctypes.CDLL(str(planted))  # the control: loading the planted library runs its constructor
    assert marker.exists()


def test_another_model_gets_its_own_library(tmp_path):
    a = compile_functions([tiny(1.0)], "tiny", tmp_path)
    b = compile_functions([tiny(2.0)], "tiny", tmp_path)
    assert a.path != b.path and (value(a), value(b)) == (6.0, 12.0)
