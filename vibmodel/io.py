"""File output that respects the filesystem.

* A regular file (or a path that does not exist yet) is written **atomically**: the bytes go to a
  temporary file created exclusively next to the target, are flushed to disk, and the temporary
  file is renamed over the target; an existing target keeps its permission bits.
* A **symbolic link** is written *through*: the link is resolved and its final target is written
  atomically in the target's own folder; the link itself is left in place.
* A **character device or FIFO** (``/dev/null``, ``/dev/stdout``, a named pipe) cannot be replaced
  by a rename without destroying it, so it is written **directly, non-atomically** (opened for
  writing without creating or truncating anything else); a FIFO that no process reads is refused
  instead of blocking forever. Directories, sockets, block devices and symbolic-link loops are
  refused with an :class:`~vibmodel.errors.InputError` naming the option.
* The temporary file is ``.NAME.<12 hex digits>.part`` beside the target, locked (``flock``) while it
  is written. One left behind by a process killed with ``SIGKILL`` (no clean-up can run then) is
  removed by the next write to the same target: a leftover whose lock can be taken has no living
  writer. (On a system without ``fcntl`` leftovers are not removed.)
* The temporary file is removed on every failure, including ``SIGINT`` and ``SIGTERM`` arriving
  during the write (in the main thread ``SIGTERM`` is turned into an exception for the duration
  of the write, so the clean-up runs before the process ends with status 143).

:func:`preflight_output` runs the same checks (plus "can I create a file there?") without
writing, so commands can refuse a bad ``-o`` before long work.
"""
from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import signal
import stat
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from .errors import InputError, quote

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no flock, leftovers are not cleaned
    fcntl = None  # type: ignore[assignment]

__all__ = ["atomic_writer", "atomic_write_bytes", "atomic_write_text", "atomic_write_json", "preflight_output",
           "resolve_output", "is_stream", "clean_leftovers", "Terminated"]


class Terminated(BaseException):
    """Raised in the main thread when ``SIGTERM`` arrives during a guarded section (exit status 143)."""

    def __init__(self, signum: int = signal.SIGTERM):
        self.signum = signum
        super().__init__(f"terminated by signal {signum}")


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def sigterm_raises() -> Iterator[None]:
    """Within the block, ``SIGTERM`` raises :class:`Terminated` (so ``finally`` clean-ups run).

    Only possible in the main thread (Python delivers signals there); elsewhere a no-op. The
    previous handler is restored on exit. An already custom handler is left alone.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous not in (signal.SIG_DFL, None):
        yield
        return
    signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def resolve_output(path: str | os.PathLike[str]) -> Path:
    """The file that writing to ``path`` must change: ``path`` with every symbolic link resolved.

    A dangling link resolves to the (missing) file it names, which is then created.
    """
    return Path(os.path.realpath(os.fspath(path)))


def _kind(path: Path) -> str:
    """``"missing"``, ``"regular"``, ``"stream"`` (character device), ``"fifo"``, ``"directory"``, ``"loop"``
    (a symbolic-link loop or a path through a non-directory) or ``"other"``."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "missing"
    except OSError:     # ELOOP, ENOTDIR, ENAMETOOLONG: no file can be written there
        return "loop"
    if stat.S_ISREG(mode):
        return "regular"
    if stat.S_ISFIFO(mode):
        return "fifo"
    if stat.S_ISCHR(mode):
        return "stream"
    if stat.S_ISDIR(mode):
        return "directory"
    return "other"


def is_stream(path: str | os.PathLike[str]) -> bool:
    """Whether writing ``path`` writes a character device or FIFO directly (``/dev/null``, a named pipe)."""
    return _kind(resolve_output(path)) in ("stream", "fifo")


def preflight_output(path: str | os.PathLike[str], field: str = "-o/--output", directory: bool = False) -> Path:
    """Check, before any long computation, that ``path`` can be written; return the resolved path.

    Parameters
    ----------
    path : path-like
        The output file (or folder when ``directory``).
    field : str
        Name of the option or argument, used in the error message.
    directory : bool
        ``True`` when ``path`` is an output *folder* (it may exist or be created).

    Raises
    ------
    InputError
        Naming ``field`` when the target is a directory (for a file), not a directory (for a
        folder), a socket or block device, when its folder cannot be created, or is not writable.
    """
    target = resolve_output(path)
    kind = _kind(target)
    if kind == "loop":
        raise InputError(field, f"cannot be resolved (a symbolic-link loop, a path through a file, or a name too "
                                f"long): {quote(os.fspath(path))}")
    if directory:
        if kind not in ("missing", "directory"):
            raise InputError(field, f"is not a directory, got {quote(os.fspath(path))}")
        folder = target if kind == "directory" else _existing_ancestor(target)
    else:
        if kind == "directory":
            raise InputError(field, f"is a directory, not a file: {quote(os.fspath(path))}")
        if kind == "other":
            raise InputError(field, f"is a socket or block device, refusing to write to {quote(os.fspath(path))}")
        if kind in ("stream", "fifo"):
            if not os.access(target, os.W_OK):
                raise InputError(field, f"permission denied: {quote(os.fspath(path))}")
            return target
        if kind == "regular" and not os.access(target, os.W_OK):
            raise InputError(field, f"permission denied: {quote(os.fspath(path))}")
        folder = _existing_ancestor(target.parent)
    if not folder.is_dir():
        raise InputError(field, f"folder {quote(str(folder))} is not a directory")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(field, f"cannot write in folder {quote(str(folder))} (permission denied)")
    return target


def _existing_ancestor(p: Path) -> Path:
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _temp_path(directory: Path, name: str) -> Path:
    """A fresh name ``directory/.name.<random>.part`` next to the target (same filesystem: rename is atomic)."""
    return directory / f".{name[:200]}.{os.urandom(6).hex()}.part"


_PART = re.compile(r"^\.(?P<name>.+)\.[0-9a-f]{12}\.part$")


def _try_lock(fd: int) -> bool:
    """Take an exclusive ``flock`` on ``fd`` without waiting; True on success (always False without fcntl)."""
    if fcntl is None:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def clean_leftovers(target: Path) -> list[Path]:
    """Remove the ``.NAME.<hex>.part`` files of ``target`` left by killed writers; returns them.

    A leftover is a regular file (never followed if it is a link) whose lock can be taken: a living
    writer holds the lock of its own temporary file until it renames or removes it.
    """
    removed: list[Path] = []
    prefix = f".{target.name[:200]}."
    try:
        names = [n for n in os.listdir(target.parent) if n.startswith(prefix) and n.endswith(".part")]
    except OSError:
        return removed
    for n in names:
        m = _PART.match(n)
        if not m or m["name"] != target.name[:200]:
            continue
        p = target.parent / n
        try:
            fd = os.open(p, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0))
        except OSError:
            continue
        try:
            if stat.S_ISREG(os.fstat(fd).st_mode) and _try_lock(fd):
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(p)
                removed.append(p)
        finally:
            os.close(fd)
    return removed


def _open_new(tmp: Path) -> int:
    """Create ``tmp`` exclusively with mode 0666, so the process umask gives it the usual permissions
    (``tempfile.mkstemp`` would make it 0600)."""
    return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)


@contextlib.contextmanager
def _direct_writer(target: Path, field: str) -> Iterator[IO[bytes]]:
    # O_WRONLY without O_CREAT/O_TRUNC: a device or FIFO stays what it is (non-atomic by nature);
    # O_NONBLOCK: opening a FIFO that nobody reads fails at once (ENXIO) instead of blocking forever
    try:
        fd = os.open(target, os.O_WRONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as e:
        raise InputError(field, f"cannot write to {quote(str(target))}: "
                                + ("a FIFO that no process reads" if e.errno == errno.ENXIO else e.strerror or "")) from None
    os.set_blocking(fd, True)
    with os.fdopen(fd, "wb") as fh:
        yield fh


@contextlib.contextmanager
def atomic_writer(path: str | os.PathLike[str], field: str = "-o/--output") -> Iterator[IO[bytes]]:
    """Context manager yielding a binary file; on success it becomes ``path`` (see the module doc).

    On any exception (and on ``SIGTERM``/``SIGINT``) the temporary file is removed and the
    previous content of ``path`` is untouched.
    """
    target = preflight_output(path, field)
    if _kind(target) in ("stream", "fifo"):
        with _direct_writer(target, field) as fh:
            yield fh
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(target)
    with sigterm_raises():
        tmp: Path | None = None
        try:
            while True:     # the name is chosen before the file exists, so a signal at any point is cleaned up
                tmp = _temp_path(target.parent, target.name)
                try:
                    fd = _open_new(tmp)
                except FileExistsError:  # pragma: no cover - 48 random bits
                    tmp = None
                    continue
                # locked while written (clean_leftovers spares it); a cleaner that took the lock between
                # the creation and here has removed the file: then start again under a new name
                if _try_lock(fd) or fcntl is None:
                    with contextlib.suppress(FileNotFoundError):
                        if os.path.samestat(os.fstat(fd), os.stat(tmp)):
                            break
                os.close(fd)
            try:        # the lock (and so the descriptor) is kept until the rename is done
                with os.fdopen(fd, "wb", closefd=False) as fh:
                    yield fh
                    fh.flush()
                    os.fsync(fh.fileno())
                _keep_mode(target, tmp)
                os.replace(tmp, target)
            finally:
                os.close(fd)
        except BaseException:
            if tmp is not None:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)
            raise


def _keep_mode(target: Path, tmp: Path) -> None:
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        return
    os.chmod(tmp, mode)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, field: str = "-o/--output") -> Path:
    """Write ``data`` to ``path`` (atomically for regular files, see the module doc); returns ``path``.
    A problem with the target is an :class:`InputError` naming ``field``."""
    with atomic_writer(path, field) as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str, field: str = "-o/--output") -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"), field)


def atomic_write_json(path: str | os.PathLike[str], obj: Any, field: str = "-o/--output") -> Path:
    """Write ``obj`` as indented JSON atomically (``NaN``/``inf`` are refused: not JSON)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n", field)
