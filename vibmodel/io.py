"""File output that respects the filesystem.

* A regular file (or a path that does not exist yet) is written **atomically**: the bytes go to a
  temporary file created exclusively next to the target, are flushed to disk, and the temporary
  file is renamed over the target; an existing target keeps its permission bits.
* A **symbolic link** is written *through*: the link is resolved and its final target is written
  atomically in the target's own folder; the link itself is left in place.
* A **character device or FIFO** (``/dev/null``, ``/dev/stdout``, a named pipe) cannot be replaced
  by a rename without destroying it, so it is written **directly, non-atomically** (opened for
  writing without creating or truncating anything else). Directories, sockets and block devices
  are refused with an :class:`~vibmodel.errors.InputError`.
* The temporary file is removed on every failure, including ``SIGINT`` and ``SIGTERM`` arriving
  during the write (in the main thread ``SIGTERM`` is turned into an exception for the duration
  of the write, so the clean-up runs before the process ends with status 143).

:func:`preflight_output` runs the same checks (plus "can I create a file there?") without
writing, so commands can refuse a bad ``-o`` before long work.
"""
from __future__ import annotations

import contextlib
import json
import os
import signal
import stat
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from .errors import InputError, quote

__all__ = ["atomic_writer", "atomic_write_bytes", "atomic_write_text", "atomic_write_json", "preflight_output",
           "resolve_output", "Terminated"]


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
    """``"missing"``, ``"regular"``, ``"stream"`` (character device or FIFO), ``"directory"`` or ``"other"``."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "missing"
    if stat.S_ISREG(mode):
        return "regular"
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return "stream"
    if stat.S_ISDIR(mode):
        return "directory"
    return "other"


def preflight_output(path: str | os.PathLike[str], field: str = "--output", directory: bool = False) -> Path:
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
    if directory:
        if kind not in ("missing", "directory"):
            raise InputError(field, f"is not a directory, got {quote(os.fspath(path))}")
        folder = target if kind == "directory" else _existing_ancestor(target)
    else:
        if kind == "directory":
            raise InputError(field, f"is a directory, not a file: {quote(os.fspath(path))}")
        if kind == "other":
            raise InputError(field, f"is a socket or block device, refusing to write to {quote(os.fspath(path))}")
        if kind == "stream":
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
    """A fresh name ``directory/.name.<random>.tmp`` next to the target (same filesystem: rename is atomic)."""
    return directory / f".{name[:200]}.{os.urandom(6).hex()}.tmp"


def _open_new(tmp: Path) -> int:
    """Create ``tmp`` exclusively with mode 0666, so the process umask gives it the usual permissions
    (``tempfile.mkstemp`` would make it 0600)."""
    return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)


@contextlib.contextmanager
def _direct_writer(target: Path) -> Iterator[IO[bytes]]:
    # O_WRONLY without O_CREAT/O_TRUNC: a device or FIFO stays what it is (non-atomic by nature)
    fd = os.open(target, os.O_WRONLY)
    with os.fdopen(fd, "wb") as fh:
        yield fh


@contextlib.contextmanager
def atomic_writer(path: str | os.PathLike[str], field: str = "--output") -> Iterator[IO[bytes]]:
    """Context manager yielding a binary file; on success it becomes ``path`` (see the module doc).

    On any exception (and on ``SIGTERM``/``SIGINT``) the temporary file is removed and the
    previous content of ``path`` is untouched.
    """
    target = preflight_output(path, field)
    if _kind(target) == "stream":
        with _direct_writer(target) as fh:
            yield fh
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    with sigterm_raises():
        tmp: Path | None = None
        try:
            while True:     # the name is chosen before the file exists, so a signal at any point is cleaned up
                tmp = _temp_path(target.parent, target.name)
                try:
                    fd = _open_new(tmp)
                    break
                except FileExistsError:  # pragma: no cover - 48 random bits
                    tmp = None
            with os.fdopen(fd, "wb") as fh:
                yield fh
                fh.flush()
                os.fsync(fh.fileno())
            _keep_mode(target, tmp)
            os.replace(tmp, target)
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


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` (atomically for regular files, see the module doc); returns ``path``."""
    with atomic_writer(path) as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON atomically (``NaN``/``inf`` are refused: not JSON)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")
