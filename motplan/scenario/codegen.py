"""``[codegen]``: how the generated C is compiled, as a :class:`CodegenSection`."""
from __future__ import annotations

import os
from dataclasses import dataclass

from symbolic.codegen import DEFAULT_FLAGS, REQUIRED_FLAGS

from ..errors import UserError, kind_of
from .tables import _Table


@dataclass(frozen=True)
class CodegenSection:
    """``[codegen]``.

    Attributes
    ----------
    flags : tuple of str
        The compiler flags: the file's (default :data:`symbolic.codegen.DEFAULT_FLAGS`)
        followed by any of :data:`symbolic.codegen.REQUIRED_FLAGS` they lack (``-fPIC``,
        ``-shared``: a shared library is built; ``-fno-semantic-interposition``: 1.5x
        faster evaluation).
    compiler : str
        The file's, else ``$CC``, else ``gcc``.
    """

    flags: tuple
    compiler: str

    @classmethod
    def read(cls, top: _Table):
        """``(section, raw)`` of the file's ``[codegen]`` (``top``: the file's table)."""
        t = top.table("codegen", ("flags", "compiler"))
        flags = t._get("flags", list(DEFAULT_FLAGS))
        flags = list(DEFAULT_FLAGS) if flags is None else flags[0]
        if not isinstance(flags, (list, tuple)):
            raise t.error("flags", f"expected an array of strings, got {kind_of(flags)}")
        for i, f in enumerate(flags):
            if not isinstance(f, str) or not f.strip():
                raise UserError(t.file, f"{t.sub('flags')}[{i}]",
                                f"expected a non-empty string, got {kind_of(f)}")
        flags = list(flags) + [f for f in REQUIRED_FLAGS if f not in flags]
        compiler = t.text("compiler", os.environ.get("CC") or "gcc")
        return cls(flags=tuple(flags), compiler=compiler), {"flags": flags, "compiler": compiler}
