"""One writer per output file: an exclusive lock on a sidecar ``OUT.lock``, taken before the output
is opened, checked, truncated or replaced.

HDF5's own file lock comes too late: opening with mode ``"w"`` truncates a file another process
is writing before HDF5 refuses, leaving that file corrupt. So every writer (``rfpt-sweep`` with or
without ``--force``/``--resume``, a shard's part file, ``rfpt-sweep merge``, the SPMD job) first
takes :func:`output_lock` on its output: ``fcntl.flock(LOCK_EX | LOCK_NB)`` on ``OUT.lock``, which
then holds the owner's ``pid host``. A second writer gets :class:`OutputLocked` (one line naming
the file and the process holding it) and leaves the output untouched.

The kernel releases a ``flock`` when its process dies, even by SIGKILL, so a stale ``OUT.lock``
left by a killed writer blocks nothing: the next writer (``--resume``, ``--force``) takes it over.
The holder removes ``OUT.lock`` when it is done; a writer that opened a lock file another one has
just removed notices (the path no longer names its file) and retries. ``flock`` locks are
per-host on some network file systems: run writers of one output on one host.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import functools
import inspect
import os
import socket
from pathlib import Path

LOCK_SUFFIX = ".lock"


class OutputError(Exception):
    """An output file cannot be written as asked (locked, too large for the disk); one line."""


class OutputLocked(OutputError):
    """Another process holds the output's lock."""


def lock_path(path) -> Path:
    """``sweeps/x.h5`` -> ``sweeps/x.h5.lock``."""
    path = Path(path)
    return path.with_name(path.name + LOCK_SUFFIX)


def lock_holder(path) -> str:
    """``"process PID on HOST"`` from the output's lock file (empty when there is none)."""
    try:
        pid, _, host = lock_path(path).read_text().strip().partition(" ")
    except OSError:
        return ""
    return f"process {pid} on {host}" if pid else ""


def holder_alive(path) -> bool:
    """Whether the process named in the output's lock file runs (on this host)."""
    try:
        pid, _, host = lock_path(path).read_text().strip().partition(" ")
        if host != socket.gethostname():
            return True  # cannot tell: assume it does
        os.kill(int(pid), 0)
    except (OSError, ValueError):
        return False
    return True


def _open_lock(path, lock: Path) -> int:
    """The lock file's descriptor (created with its directory); :class:`OutputError` naming the
    output where neither can be made (a read-only or virtual file system, no permission)."""
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
        return os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as e:
        raise OutputError(f"{path}: cannot write the output there ({e.strerror or e})") from None


@contextlib.contextmanager
def output_lock(path):
    """Hold the exclusive lock of output ``path`` (see the module docstring); :class:`OutputLocked`
    if another process (or another open lock in this one) holds it."""
    lock = lock_path(path)
    for _ in range(100):  # the holder may remove the file between our open and flock: retry
        fd = _open_lock(path, lock)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            os.close(fd)
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            who = lock_holder(path) or "another process"
            raise OutputLocked(
                f"{path} is being written by {who} (lock {lock}); wait for it to finish or write to another --out"
            ) from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(lock))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    else:  # pragma: no cover - would need 100 lost races in a row
        raise OutputLocked(f"{path}: could not take the lock {lock}")
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)  # while still holding it: a waiting opener sees the path change
        os.close(fd)


def locks_output(param: str):
    """Decorator: run the function holding :func:`output_lock` on its argument ``param``."""

    def wrap(fn):
        signature = inspect.signature(fn)

        @functools.wraps(fn)
        def locked(*args, **kwargs):
            out = signature.bind(*args, **kwargs).arguments[param]
            with output_lock(out):
                return fn(*args, **kwargs)

        return locked

    return wrap
