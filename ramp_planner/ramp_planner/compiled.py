"""CasADi functions compiled to C (with their Jacobian) and cached on disk.

CasADi's SX virtual machine is slower than compiled C; LRST's per-sample
function and its Jacobian are generated as C once, built with the system C compiler and
loaded with casadi.external, so IPOPT gets the same exact derivatives, faster. The shared
libraries live in $RAMP_CACHE_DIR (default ~/.cache/ramp_planner), named by a hash of their C
source, so a second process loads them without compiling. Without a working compiler the
SX function itself is returned (same numbers, slower).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

from .quiet import stdout_silenced


def cache_dir() -> Path:
    return Path(os.environ.get("RAMP_CACHE_DIR", Path.home() / ".cache" / "ramp_planner"))


def compile_function(f: ca.Function, with_jacobian: bool = True) -> ca.Function:
    """``f`` (an SX function) as a compiled external function with the same signature."""
    compiler = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if compiler is None:
        return f
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{f.name()}.c")
        cg.add(f)
        if with_jacobian:
            cg.add(f.jacobian())
        cg.generate(tmp + os.sep)
        source = Path(tmp, f"{f.name()}.c").read_text()
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    lib = cache_dir() / f"{f.name()}_{digest}.so"
    if not lib.is_file():
        try:  # a read-only or full cache directory is no reason to fail: run uncompiled
            lib.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                src = Path(tmp, "f.c")
                src.write_text(source)
                out = Path(tmp, "f.so")
                subprocess.run([compiler, "-O1", "-shared", "-fPIC", "-o", str(out), str(src)],
                               check=True, capture_output=True, timeout=600)
                os.replace(out, lib)  # atomic: parallel processes never load a partial file
        except (subprocess.SubprocessError, OSError) as exc:
            warnings.warn(f"cannot compile {f.name()} ({exc}); using CasADi's virtual "
                          "machine", RuntimeWarning, stacklevel=2)
            return f
    return ca.external(f.name(), str(lib))


class Buffered:
    """A CasADi function evaluated in place: write ``args[i][:]``, call, read ``res[j]``
    (flat, column-major)."""

    def __init__(self, f: ca.Function, quiet_first: bool = False):
        self.quiet = quiet_first  # its first evaluation's prints silenced
        self.buffer, self._eval = f.buffer()
        self.args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self.res = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self.args):
            self.buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buffer.set_res(i, memoryview(r))

    def __call__(self):
        if self.quiet:
            self.quiet = False
            with stdout_silenced():
                self._eval()
        else:
            self._eval()
        return self.res

    @property
    def failed(self) -> bool:
        """The last evaluation's return code was not 0 (a QP solver's failure)."""
        return self.buffer.ret() != 0


class ChunkedMap:
    """A per-sample function over any number of samples: compiled mapped over ``chunk``
    samples at a time and evaluated in place, the last chunk padded by repeating its last
    sample. Inputs and outputs are (samples x size) arrays, each sample's column-major."""

    def __init__(self, f: ca.Function, chunk: int = 64):
        self.chunk = chunk
        self.f = Buffered(compile_function(f.map(f"{f.name()}_{chunk}", "serial", chunk, [], []),
                                           with_jacobian=False))
        self.sizes_out = [f.nnz_out(i) for i in range(f.n_out())]

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        n, c = len(inputs[0]), self.chunk
        out = [np.empty((n, size)) for size in self.sizes_out]
        for start in range(0, n, c):
            stop = min(start + c, n)
            for arg, x in zip(self.f.args, inputs):
                block = arg.reshape(c, -1)
                block[:stop - start] = x[start:stop]
                block[stop - start:] = x[stop - 1]
            for dest, res in zip(out, self.f()):
                dest[start:stop] = res.reshape(c, -1)[:stop - start]
        return out
