"""The ROS 2 domain a run uses: one that no other run's nodes or topics are on.

Two runs on one ROS_DOMAIN_ID corrupt each other without a word: each bag records both
robots, /clock interleaves, one planner's error ends both runs. A run first takes the
domain's host-wide lock (``claim``: an flock on a file per domain in the temporary
directory, held until the process ends, released by the kernel even on SIGKILL), so that two
runs starting at once on one host can never both take it, then looks at the domain's graph
for a discovery window and refuses a busy one; ``auto`` picks a free one.
"""
from __future__ import annotations

import fcntl
import os
import random
import tempfile
import time
from pathlib import Path

import rclpy

MAX_DOMAIN_ID = 232  # the largest domain id whose DDS ports stay valid (Fast DDS, RTPS)
DISCOVERY_S = 2.0  # how long to look: participants on this host find each other well within
# what every ROS node has: not a sign of another run
_EVERYWHERE = ("/rosout", "/parameter_events")
PROBE = "ramp_domain_probe"  # our probes' names begin so (anybody's: not a sign of a run)


class DomainBusy(RuntimeError):
    """Another run's nodes or topics are on the domain."""


def occupants(domain: int, seconds: float = DISCOVERY_S) -> tuple[list[str], list[str]]:
    """(node names, topic names) on ``domain`` other than probes', looked at for up to
    ``seconds`` (half a second more once it sees something: the rest comes in with it)."""
    node = _probe(domain)
    deadline = time.monotonic() + seconds
    while True:
        # hidden nodes (a leading "_", as the ros2cli daemon's) are tools, not a run
        nodes = sorted(n for n in node.get_node_names()
                       if not n.startswith(PROBE) and not n.startswith("_"))
        names = sorted(t for t, _ in node.get_topic_names_and_types() if t not in _EVERYWHERE)
        if time.monotonic() >= deadline:
            return nodes, names
        if nodes or names:
            deadline = min(deadline, time.monotonic() + 0.5)
        time.sleep(0.05)  # the graph fills in from DDS's own threads


_PROBES: dict[int, object] = {}


def _probe(domain: int):
    """This process's probe node on ``domain``, made once and kept: a DDS participant made
    right after another one of this process left is found late by the others (Fast DDS gives
    it the same participant id), so that a second look would see an empty domain."""
    if domain not in _PROBES:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain)
        _PROBES[domain] = rclpy.create_node(f"{PROBE}_{domain}", context=context,
                                            enable_rosout=False)
    return _PROBES[domain]


_CLAIMS: dict[int, int] = {}  # domain -> the file descriptor holding its lock


def lock_dir() -> Path:
    """Where the domains' lock files live: one place per host, for every user."""
    path = Path(tempfile.gettempdir()) / "ramp_domains"
    path.mkdir(exist_ok=True)
    try:
        path.chmod(0o1777)  # anyone's runs may lock (the sticky bit: not remove others')
    except OSError:
        pass  # another user's directory, already shared
    return path


def claim(domain: int) -> bool:
    """Take ``domain``'s host-wide lock for this process (kept until release() or the
    process ends); False if another process holds it."""
    if domain in _CLAIMS:
        return True
    path = lock_dir() / f"{domain}.lock"
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _CLAIMS[domain] = fd
    return True


def release(domain: int) -> None:
    """Give up this process's lock of ``domain`` (if it holds it)."""
    fd = _CLAIMS.pop(domain, None)
    if fd is not None:
        os.close(fd)  # (closing the descriptor releases its flock)


def check_free(domain: int, seconds: float = DISCOVERY_S) -> None:
    """Claim ``domain`` and check that nothing is on it; DomainBusy naming what is on it
    (or that another run on this host holds it) and how to pick another. A claim this
    process held already (a test process's own domain) is kept either way."""
    held = domain in _CLAIMS
    if not claim(domain):
        raise DomainBusy(f"ROS_DOMAIN_ID {domain} is held by another run on this host "
                         f"({lock_dir() / f'{domain}.lock'}). Set ROS_DOMAIN_ID to another "
                         "domain, or pass --domain auto")
    nodes, names = occupants(domain, seconds)
    if nodes or names:
        if not held:
            release(domain)
        seen = "; ".join(part for part in (
            f"nodes {', '.join(nodes[:6])}" if nodes else "",
            f"topics {', '.join(names[:6])}" if names else "") if part)
        raise DomainBusy(f"ROS_DOMAIN_ID {domain} is in use ({seen}): another run is on it, "
                         "and two runs on one domain corrupt each other's bags and clock. "
                         "Set ROS_DOMAIN_ID to another domain, or pass --domain auto")


def pick_free(exclude=(), seconds: float = DISCOVERY_S, start: int | None = None) -> int:
    """A domain id with nothing on it, not in ``exclude`` and claimed by no other process,
    claimed for this one: the ids from ``start`` (random by default, so that two pickers
    rarely try the same ones first) on, wrapping."""
    start = random.randrange(1, MAX_DOMAIN_ID + 1) if start is None else start
    for k in range(MAX_DOMAIN_ID + 1):
        domain = (start + k) % (MAX_DOMAIN_ID + 1)
        if domain in exclude or domain in _CLAIMS or not claim(domain):
            continue
        nodes, names = occupants(domain, seconds)
        if not nodes and not names:
            return domain
        release(domain)
    raise DomainBusy("every ROS domain id on this host is in use")


def current() -> int:
    """This process's ROS_DOMAIN_ID (0 when unset, as ROS 2's)."""
    return int(os.environ.get("ROS_DOMAIN_ID", "") or 0)
