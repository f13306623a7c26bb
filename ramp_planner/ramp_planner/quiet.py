"""Silencing what C++ libraries print: the PyPI casadi's qpOASES prints its licence banner
when a solver is built, whatever printLevel says (CasADi's WITH_NO_QPOASES_BANNER is a build
switch), into every planner's output. CasADi's Python bindings send it to ``sys.stdout``
(where a build prints it through CasADi's logger) or a library may print to fd 1 itself, so
both are redirected."""
from __future__ import annotations

import contextlib
import ctypes
import io
import os
import sys


@contextlib.contextmanager
def stdout_silenced():
    """``sys.stdout`` and file descriptor 1 to nowhere for the block (a solver's build).
    The planner node plans in a single-threaded child process (worker.py), so nothing else
    of it writes meanwhile; where fd 1 cannot be redirected (closed), only ``sys.stdout``
    is."""
    if sys.stdout is not None:
        sys.stdout.flush()
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            saved = os.dup(1)
        except OSError:
            yield
            return
        try:
            with open(os.devnull, "w") as null:
                os.dup2(null.fileno(), 1)
                yield
        finally:
            _libc_fflush()  # what C++ buffered goes to /dev/null, not after the restore
            os.dup2(saved, 1)
            os.close(saved)


_LIBC = None


def _libc_fflush() -> None:
    global _LIBC
    try:
        if _LIBC is None:
            _LIBC = ctypes.CDLL(None)
        _LIBC.fflush(None)
    except (OSError, AttributeError):
        pass
