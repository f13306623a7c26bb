"""A group of child processes that never outlives its supervisor.

Each child runs in its own session (so a signal reaches its whole process group) and gets
SIGTERM from the kernel if the supervisor dies (Linux PR_SET_PDEATHSIG), so no orphan is left
even when the supervisor is killed. ``stop`` asks each child in turn nicely (SIGINT, as Ctrl-C
would), then insists (SIGTERM), then kills (SIGKILL), each with a grace period.
"""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

_PR_SET_PDEATHSIG = 1


# libc's prctl, resolved here: loading a library between fork and exec can deadlock on the
# loader's lock in a multithreaded parent (a Ray worker)
_PRCTL = ctypes.CDLL("libc.so.6", use_errno=True).prctl if sys.platform.startswith("linux") \
    else None


def die_with_parent() -> None:
    """SIGTERM to this process when its parent dies (Linux PR_SET_PDEATHSIG)."""
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _child_setup() -> None:  # runs in the child between fork and exec
    # SIGINT as in a foreground shell: a background job (`make paper &`) inherits it
    # ignored, and a child would then never hear stop()'s polite first signal
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    die_with_parent()


@dataclass
class Child:
    name: str
    argv: list[str]
    process: subprocess.Popen
    log_path: Path

    @property
    def pid(self) -> int:
        return self.process.pid

    def alive(self) -> bool:
        return self.process.poll() is None


class ProcessGroup:
    """Start, watch and stop named child processes; their output goes to ``log_dir``."""

    def __init__(self, log_dir: str | os.PathLike):
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.children: dict[str, Child] = {}

    def start(self, name: str, argv: list[str], env: dict | None = None) -> Child:
        if name in self.children:
            raise ValueError(f"a child named {name!r} is already running")
        log_path = self.log_dir / f"{name}.log"
        log = open(log_path, "wb")
        try:
            process = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                       stdin=subprocess.DEVNULL, env=env,
                                       start_new_session=True, preexec_fn=_child_setup)
        finally:
            log.close()  # the child holds its own descriptor
        child = Child(name, list(argv), process, log_path)
        self.children[name] = child
        return child

    def exited(self) -> dict[str, int]:
        """Children that have ended, with their exit codes (negative: killed by a signal)."""
        return {n: c.process.returncode for n, c in self.children.items() if not c.alive()}

    def stop(self, names: list[str] | None = None, grace: float = 10.0) -> dict[str, int]:
        """Stop the named children one after the other, in that order (default: all, last
        started first), each while the others still run: a planner's last word (its hold)
        still reaches the simulator and the recorder. Their exit codes."""
        targets = [self.children[n] for n in (names or reversed(list(self.children)))]
        for child in targets:
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
                if not child.alive():
                    break
                _signal_group(child, sig)
                deadline = time.monotonic() + grace
                while time.monotonic() < deadline and child.alive():
                    time.sleep(0.02)
            _signal_group(child, signal.SIGKILL)  # what the leader left in its group goes too
            child.process.wait()
        return {c.name: c.process.returncode for c in targets}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def _signal_group(child: Child, sig: int) -> None:
    try:
        os.killpg(child.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def last_line(path: str | os.PathLike) -> str:
    """The last line of a child's log ("" if none): what it said before it ended."""
    try:
        lines = Path(path).read_text(errors="replace").strip().splitlines()
    except FileNotFoundError:
        return ""
    return lines[-1].strip() if lines else ""
