"""Reading platform files: regular files of bounded size only, UTF-8, one TOML parser (``rtoml``).

Why ``rtoml`` and not the standard library's ``tomllib``: for the hexapod's file ``tomllib`` takes
58–61 times a bare 6×6 ``eigh`` (2.8 ms against 46 µs; Python 3.11, 2026-12-25), beyond the budget of
load + model + modes together (25 times that ``eigh``); ``rtoml`` (Rust) takes ~5 times. It refuses
nesting deeper than its recursion limit (~80 levels) with an error instead of recursing on, so a
hostile file nested a million levels deep is refused, never a crash.
"""
from __future__ import annotations

import codecs
import os
import stat

import rtoml

from ..errors import QUOTE_LIMIT, InputError
from ..mechanics.platform import Platform
from .validation import from_dict

#: largest platform file, bytes (a six-chain file is ~5 KB)
MAX_FILE_BYTES = 8 * 2**20


def parse_toml(text: str) -> dict:
    """The document (nested dicts and lists) of TOML ``text``; a syntax error, or nesting deeper
    than the parser's limit, as :class:`~vibmodel.errors.InputError` ``not valid TOML: …``."""
    try:
        return rtoml.loads(text)
    except (rtoml.TomlParsingError, ValueError, RecursionError) as exc:   # ValueError: a lone surrogate
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError("", f"not valid TOML: {first[:2 * QUOTE_LIMIT]}") from None


def loads(text: str) -> Platform:
    """Parse and validate platform-file text.

    Examples
    --------
    >>> import vibmodel
    >>> text = vibmodel.dumps(vibmodel.paper_platform(0.2))
    >>> text.splitlines()[0]
    'schema = "vibmodel/1"'
    >>> platform = vibmodel.loads(text)
    >>> [c.name for c in platform.chains]
    ['A1B1C1', 'A2B2C2', 'A3B3C3']
    >>> vibmodel.loads("name = 3")
    Traceback (most recent call last):
    ...
    vibmodel.errors.InputError: schema: ...
    """
    return from_dict(parse_toml(text))


def load(path: str | os.PathLike[str]) -> Platform:
    """Load and validate a platform file (``vibmodel.load``); see :func:`read_input_file` for the limits.

    Examples
    --------
    >>> import tempfile, pathlib, vibmodel
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "paper.toml"
    >>> _ = vibmodel.save(vibmodel.paper_platform(0.2), path)
    >>> vibmodel.load(path).model().dof
    6
    """
    data = read_input_file(path)
    try:        # a UTF-8 byte-order mark is tolerated (offsets counted after it)
        text = (data[3:] if data.startswith(codecs.BOM_UTF8) else data).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(os.fspath(path)[:QUOTE_LIMIT], f"not a UTF-8 text file (byte {exc.start})") from None
    return loads(text)


def read_input_file(path: str | os.PathLike[str], limit: int = MAX_FILE_BYTES, what: str = "platform file") -> bytes:
    """The bytes of a *regular* file of at most ``limit`` bytes, else an InputError naming the file.

    Devices, FIFOs and sockets are refused before a byte is read (``/dev/zero`` would never end, a FIFO
    would block): opened non-blocking, checked with ``fstat``; the size is checked before and while reading.
    """
    # named whole: the system bounds its length, and the caller recognises its own argument by it
    name = os.fspath(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError(name, "file not found") from None
    except IsADirectoryError:
        raise InputError(name, f"is a directory, not a {what}") from None
    except PermissionError:
        raise InputError(name, "permission denied") from None
    except OSError as exc:
        raise InputError(name, f"cannot open: {exc.strerror or type(exc).__name__}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (device, FIFO or socket)"
            raise InputError(name, f"is {kind}, not a {what}")
        if st.st_size > limit:
            raise InputError(name, f"is {st.st_size} bytes; a {what} may have at most {limit} bytes")
        data = read_at_most(fd, st.st_size, limit)
    except OSError as exc:
        raise InputError(name, f"cannot read: {exc.strerror or type(exc).__name__}") from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise InputError(name, f"has more than {limit} bytes; a {what} may have at most {limit} bytes")
    return data


def read_at_most(fd: int, size: int, limit: int) -> bytes:
    """Up to ``limit + 1`` bytes of ``fd``, in chunks of the announced ``size`` + 1 (no 8 MiB buffer for a
    5 KB file); a file that grew or shrank meanwhile reads on."""
    chunks, total = [], 0
    while total <= limit:
        want = min(max(size, 4096) + 1, limit + 1 - total)
        chunk = os.read(fd, want)
        if not chunk:
            break
        chunks.append(chunk)
        total += len(chunk)
        if len(chunk) < want and total >= size:
            break
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)
