"""Generate C for CasADi Functions, compile with gcc, cache by content, load.

The cache key is the SHA-256 of the generated C source together with the CasADi
version, the compiler's version line and the flags (STYLE 7): a library is reused
only if all of them match. Beside each library a ``.json`` manifest records the key
and the library's own SHA-256; a library that is missing, truncated, corrupted,
built for another key, or that fails to load is rebuilt, never trusted. Nothing here
changes the working directory; builds go to a temporary folder and are renamed into
place atomically.

With no C compiler, :func:`compile_functions` returns the in-memory Functions after
one warning.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca

DEFAULT_FLAGS = ("-O3", "-fPIC", "-shared")
_warned_no_cc = False


class CompilerError(RuntimeError):
    """The C compiler failed; the message names the compiler and quotes its output."""


def default_cache_dir() -> Path:
    env = os.environ.get("MOTPLAN_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "motplan"


def find_compiler(cc: str | None = None) -> str | None:
    cc = cc or os.environ.get("CC") or "gcc"
    return shutil.which(cc)


def _compiler_id(cc: str) -> str:
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
        return out.stdout.splitlines()[0] if out.stdout else cc
    except (OSError, subprocess.SubprocessError):
        return cc


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def generate_source(functions: list, name: str, folder: Path, header: bool = False) -> Path:
    """Write ``name.c`` (and ``name.h`` with ``header``) for ``functions`` into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": header})
    for f in functions:
        cg.add(f)
    cg.generate(str(folder) + os.sep)
    return folder / f"{name}.c"


@dataclass
class CompiledLibrary:
    """Result of :func:`compile_functions`: the loaded Functions and where they came from.

    ``compiled``: C code (False: CasADi's in-memory Functions, no compiler);
    ``rebuilt``: this call ran the compiler (the cached library was missing, stale,
    damaged or unloadable), False when a verified cached copy was loaded;
    ``info``: the cache manifest (key, SHA-256, CasADi version, compiler, flags).
    """

    functions: dict
    path: Path | None
    compiled: bool
    rebuilt: bool = False
    info: dict = field(default_factory=dict)


def _compile(cc: str, src: Path, out: Path, flags: tuple) -> None:
    cmd = [cc, *flags, str(src), "-o", str(out), "-lm"]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.SubprocessError) as exc:
        raise CompilerError(f"C compiler '{cc}' could not run: {exc}") from exc
    if res.returncode != 0:
        msg = (res.stderr or res.stdout).strip().splitlines()
        tail = " | ".join(msg[-5:]) if msg else f"exit code {res.returncode}"
        raise CompilerError(f"C compiler '{cc}' failed on {src.name}: {tail}")


def _load(path: Path, names: list) -> dict:
    return {n: ca.external(n, str(path)) for n in names}


def compile_source(src: Path, name: str, cache_dir: Path | None = None,
                   flags: tuple = DEFAULT_FLAGS, cc: str | None = None,
                   loader=None) -> tuple[Path, bool, dict]:
    """Compile C file ``src`` into the cache (keyed by its content, the CasADi version,
    the compiler and the flags) unless a verified copy is there; returns
    ``(library path, rebuilt, manifest)``. ``loader(path)`` is tried on a cached copy;
    if it raises, the library is rebuilt."""
    compiler = find_compiler(cc)
    if compiler is None:
        raise CompilerError(f"no C compiler '{cc or os.environ.get('CC') or 'gcc'}' found")
    cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    cache_dir.mkdir(parents=True, exist_ok=True)
    compiler_id = _compiler_id(compiler)
    h = hashlib.sha256(Path(src).read_bytes())
    h.update(f"|casadi {ca.__version__}|{compiler_id}|{' '.join(flags)}".encode())
    key = h.hexdigest()[:20]
    lib = cache_dir / f"{name}_{key}.so"
    manifest = lib.with_suffix(".json")
    if lib.exists() and manifest.exists():
        try:
            meta = json.loads(manifest.read_text())
            if meta.get("key") == key and meta.get("sha256") == _sha256(lib):
                if loader is not None:
                    loader(lib)
                return lib, False, meta
        except (OSError, ValueError, RuntimeError):
            pass  # fall through: rebuild
    with tempfile.TemporaryDirectory(dir=cache_dir, prefix=".build-") as tmp:
        tmp_lib = Path(tmp) / lib.name
        _compile(compiler, Path(src), tmp_lib, tuple(flags))
        os.replace(tmp_lib, lib)
        meta = {"key": key, "sha256": _sha256(lib), "casadi": ca.__version__,
                "compiler": compiler_id, "flags": list(flags), "source": Path(src).name}
        tmp_manifest = Path(tmp) / manifest.name
        tmp_manifest.write_text(json.dumps(meta, indent=1))
        os.replace(tmp_manifest, manifest)
    return lib, True, meta


def _warn_no_compiler(cc):
    global _warned_no_cc
    if not _warned_no_cc:
        warnings.warn(f"no C compiler ('{cc or os.environ.get('CC') or 'gcc'}') found: "
                      "using CasADi's in-memory evaluation, which is much slower",
                      RuntimeWarning, stacklevel=3)
        _warned_no_cc = True


def compile_functions(functions: list, name: str, cache_dir: Path | None = None,
                      flags: tuple = DEFAULT_FLAGS, cc: str | None = None) -> CompiledLibrary:
    """Compile ``functions`` into one shared library (cached) and load them.

    Parameters
    ----------
    functions : list of casadi.Function
        Named Functions; their names are the C symbols.
    name : str
        Base name of the library (a C identifier).
    cache_dir : Path, optional
        Default :func:`default_cache_dir` (``$MOTPLAN_CACHE`` or ``~/.cache/motplan``).
    flags : tuple of str
        Compiler flags (part of the cache key).
    cc : str, optional
        Compiler (default ``$CC`` or ``gcc``).
    """
    names = [f.name() for f in functions]
    if find_compiler(cc) is None:
        _warn_no_compiler(cc)
        return CompiledLibrary({f.name(): f for f in functions}, None, False)
    cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    cache_dir.mkdir(parents=True, exist_ok=True)
    loaded = {}  # a cached library, as the check loaded it
    with tempfile.TemporaryDirectory(dir=cache_dir, prefix=".gen-") as tmp:
        src = generate_source(functions, name, Path(tmp))
        lib, rebuilt, meta = compile_source(src, name, cache_dir, flags, cc,
                                            loader=lambda path: loaded.update(_load(path, names)))
    return CompiledLibrary(_load(lib, names) if rebuilt else loaded, lib, True, rebuilt, meta)
