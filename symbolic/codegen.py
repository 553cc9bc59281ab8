"""Generate C for CasADi Functions, compile with gcc, cache by content, load.

The cache key is the SHA-256 of the generated C source together with the CasADi
version, the compiler's version line and the flags (STYLE 7): a library is reused
only if all of them match. Beside each library a ``.json`` manifest records the key,
the SHA-256 of the C source it was built from and the library's own SHA-256; a
library is loaded only after both hashes match (the source's against the C just
generated, the library's against its bytes), and one that is missing, truncated,
corrupted, built from other code or for another key, or that fails to load is rebuilt,
never trusted. Nothing here changes the working directory; builds go to a temporary
folder and are renamed into place atomically.

Loading a library runs its code, so the cache is treated the way ssh treats its key
files (:func:`ensure_cache_dir`, :func:`check_private`): the folder is created with
mode 0700, and a cache folder, library or manifest that is writable by group or
others, or owned by another user, is refused with :class:`UnsafeCacheError` naming
it (nothing is loaded or built there). Libraries and manifests are written 0600/0700
whatever the umask.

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

# -fno-semantic-interposition: CasADi's generated helpers (casadi_fmax, casadi_fmin,
# casadi_fabs, ...) are global functions, which -fPIC otherwise forbids the compiler to
# inline; the constraint bounds call them thousands of times per trajectory. Measured on
# the paper task: 17,300-17,600 against 25,200-26,300 evaluations/s on one core (the
# same library, three alternations), as fast as a statically linked build.
REQUIRED_FLAGS = ("-fPIC", "-shared", "-fno-semantic-interposition")
DEFAULT_FLAGS = ("-O3", *REQUIRED_FLAGS)
_warned_no_cc = False


class CompilerError(RuntimeError):
    """The C compiler failed; the message names the compiler and quotes its output."""


class UnsafeCacheError(RuntimeError):
    """A cache folder or file that another user could have written: not used. The
    message names it and says how to fix it (one line)."""


def check_private(path: Path, what: str) -> None:
    """Raise :class:`UnsafeCacheError` unless ``path`` is owned by this process's
    effective user and not writable by group or others (its mode has no 0o022 bit)."""
    st = os.stat(path)
    uid = os.geteuid()
    if st.st_uid != uid:
        raise UnsafeCacheError(f"{path}: {what} owned by another user (uid {st.st_uid}, "
                               f"this process runs as {uid}): refused, nothing is loaded "
                               "from it; set MOTPLAN_CACHE to a folder of your own")
    if st.st_mode & 0o022:
        raise UnsafeCacheError(f"{path}: {what} writable by group or others (mode "
                               f"{st.st_mode & 0o7777:04o}): refused, nothing is loaded from "
                               f"it; fix with `chmod go-w {path}`")


def ensure_cache_dir(path: Path | None = None) -> Path:
    """The compile cache folder (default :func:`default_cache_dir`), created with mode
    0700 if missing, after :func:`check_private`."""
    path = Path(path) if path is not None else default_cache_dir()
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    check_private(path, "compile cache folder")
    return path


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
    ``(library path, rebuilt, manifest)``. A cached copy is verified by its manifest
    (the key, ``source_sha256`` against ``src``, ``sha256`` against the library's bytes)
    and by :func:`check_private`; ``loader(path)`` is then tried on it, and if it raises,
    the library is rebuilt.

    Raises
    ------
    CompilerError
        No compiler, or it failed.
    UnsafeCacheError
        The cache folder, or the cached library or its manifest, is writable by others
        or owned by another user.
    """
    compiler = find_compiler(cc)
    if compiler is None:
        raise CompilerError(f"no C compiler '{cc or os.environ.get('CC') or 'gcc'}' found")
    cache_dir = ensure_cache_dir(cache_dir)
    compiler_id = _compiler_id(compiler)
    source = Path(src).read_bytes()
    source_sha = hashlib.sha256(source).hexdigest()
    h = hashlib.sha256(source)
    h.update(f"|casadi {ca.__version__}|{compiler_id}|{' '.join(flags)}".encode())
    key = h.hexdigest()[:20]
    lib = cache_dir / f"{name}_{key}.so"
    manifest = lib.with_suffix(".json")
    if lib.exists() and manifest.exists():
        check_private(lib, "cached library")
        check_private(manifest, "cached library's manifest")
        try:
            meta = json.loads(manifest.read_text())
            if meta.get("key") == key and meta.get("source_sha256") == source_sha \
                    and meta.get("sha256") == _sha256(lib):
                if loader is not None:
                    loader(lib)
                return lib, False, meta
        except (OSError, ValueError, RuntimeError, AttributeError):
            pass  # fall through: rebuild
    with tempfile.TemporaryDirectory(dir=cache_dir, prefix=".build-") as tmp:
        tmp_lib = Path(tmp) / lib.name
        _compile(compiler, Path(src), tmp_lib, tuple(flags))
        os.chmod(tmp_lib, 0o700)  # whatever the umask: check_private must accept it
        os.replace(tmp_lib, lib)
        meta = {"key": key, "source_sha256": source_sha, "sha256": _sha256(lib),
                "casadi": ca.__version__, "compiler": compiler_id, "flags": list(flags),
                "source": Path(src).name}
        tmp_manifest = Path(tmp) / manifest.name
        tmp_manifest.write_text(json.dumps(meta, indent=1))
        os.chmod(tmp_manifest, 0o600)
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

    Raises
    ------
    CompilerError, UnsafeCacheError
        See :func:`compile_source`.
    """
    names = [f.name() for f in functions]
    if find_compiler(cc) is None:
        _warn_no_compiler(cc)
        return CompiledLibrary({f.name(): f for f in functions}, None, False)
    cache_dir = ensure_cache_dir(cache_dir)
    loaded = {}  # a cached library, as the check loaded it
    with tempfile.TemporaryDirectory(dir=cache_dir, prefix=".gen-") as tmp:
        src = generate_source(functions, name, Path(tmp))
        lib, rebuilt, meta = compile_source(src, name, cache_dir, flags, cc,
                                            loader=lambda path: loaded.update(_load(path, names)))
    return CompiledLibrary(_load(lib, names) if rebuilt else loaded, lib, True, rebuilt, meta)
