"""What the sub-commands share: how a sub-command presents itself in ``--help``, how a platform is
named on the command line (a TOML file or a ``paper:`` preset), and the argument checks.

Every sub-command is made with :func:`add_command`, so its ``--help`` starts with a one-line
description, ends with an example, and lists every option's default (units are in the option's own
help text).
"""
from __future__ import annotations

import argparse
import contextlib
import math
import tempfile
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError, quote
from ..io import atomic_write_bytes, preflight_output
from . import BY_NAME

#: the ``FILE`` argument's help, shared by every command that takes a platform
PLATFORM_HELP = ("platform file (TOML, schema vibmodel/1), or a preset paper:<case>[:<reading>][:rigid<k>] with "
                 "<case> = i..iv (Section 6) or 1..7 (load cases), <reading> = consistent|published, "
                 "k = 1..3 (rigid chain; 'rigid' alone: chain 1)")

#: the ``--inputs`` choices, explained once
INPUTS_HELP = ("input signals: 'wrench' = the six components F_X,F_Y,F_Z (N), M_X,M_Y,M_Z (N·m) of the wrench at O; "
               "'paper-points' = the paper's three point loads (eq. 27): F1 along X at chain 1's platform point, "
               "F2 along Y at chain 2's, F3 along Z at chain 3's (N; needs >= 3 chains); 'base' = the rigid base "
               "accelerations base_theta_X_ddot … base_delta_Z_ddot (rad/s², m/s²; the outputs gain abs_*_ddot); "
               "'wrench,base' = both")


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the description's and epilog's line breaks, and appends to every option its accepted range
    (options made by :class:`Real`, :class:`Reals`, :class:`Count`) and ``default: X`` when its default is
    not ``None``/``False`` and its help does not state it already."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if not action.option_strings:
            return text
        interval = getattr(action.type, "interval", None)
        extra = [f"range: {interval}"] if interval else []
        default = action.default
        if not (default is None or default is False or default is argparse.SUPPRESS or "default" in text):
            extra.append(f"default: {','.join(map(_g, default)) if isinstance(default, tuple) else default}")
        return f"{text} ({'; '.join(extra)})" if extra else text


def add_command(sub: Any, name: str, example: str, func: Callable[[argparse.Namespace], int],
                details: str = "") -> argparse.ArgumentParser:
    """A sub-command parser with the one-line summary of its :data:`~vibmodel.commands.COMMANDS` entry,
    optional ``details`` and an ``example``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The top-level parser's sub-parsers.
    name : str
        The sub-command, e.g. ``"modes"`` (an entry of :data:`vibmodel.commands.COMMANDS`).
    example : str
        A complete command line (or several, one per line) shown under ``example:``.
    func : callable
        Handler ``func(args) -> exit status``.
    details : str
        Further paragraphs of the description.
    """
    summary = BY_NAME[name].summary
    lines = "\n".join(f"  {e}" for e in example.strip().splitlines())
    p = sub.add_parser(name, help=summary, description=summary + (f"\n\n{details}" if details else ""),
                       epilog=f"example:\n{lines}", formatter_class=HelpFormatter)
    p.set_defaults(func=func)
    return p


# ------------------------------------------------------------------ numeric options, one mechanism
# Every numeric option of every command is an argparse ``type=`` made here: parsed and checked against
# its documented range (docs/robustness.md, "Option limits") before the command starts, so a hostile
# value is one line ``vibmodel CMD: error: argument --OPT: must be …, got '…'`` with exit status 2.
# What a value implies (samples = t_end / step, a beat window's samples) is checked by
# :func:`check_implied` before anything is allocated.

#: most time points of one FMU result (``simulate``) or one time history (``response --points``): 8 MB a signal
MAX_SAMPLES = 1_000_000
#: most time-history samples of ``report`` (beat record and time histories, 8 ω_max / π per second):
#: the default 60 s window of the default hexapod (ω_max 7,931 1/s) takes 1.2 million, 0.4 GB peak and 15 s;
#: this limit about 0.7 GB and 35 s (measured 25 Dec 2026, `build_report` in-process, /usr/bin/time)
MAX_RECORD_SAMPLES = 2_500_000


def _g(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class Real:
    """argparse ``type``: a finite number in ``[lo, hi]`` (an open end with ``lo_open`` / ``hi_open``), in ``unit``.

    ``-0`` is returned as ``0.0``. The message names the range and the unit; argparse puts the option's
    name in front of it.
    """

    unit: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    @property
    def interval(self) -> str:
        """The accepted range as text, e.g. ``(0, 1e+09] s``."""
        if self.lo == -math.inf and self.hi == math.inf:
            return f"any finite number, {self.unit}"
        lo = "(" if self.lo_open or self.lo == -math.inf else "["
        hi = ")" if self.hi_open or self.hi == math.inf else "]"
        return f"{lo}{_g(self.lo)}, {_g(self.hi)}{hi} {self.unit}"

    @property
    def wanted(self) -> str:
        """What is expected, for messages: ``a finite number in (0, 1e+09] s``."""
        if self.lo == -math.inf and self.hi == math.inf:
            return f"a finite number ({self.unit})"
        return f"a finite number in {self.interval}"

    def check(self, v: float) -> bool:
        """Whether the number ``v`` is accepted."""
        return math.isfinite(v) and (v > self.lo if self.lo_open else v >= self.lo) and \
            (v < self.hi if self.hi_open else v <= self.hi)

    def __call__(self, text: str) -> float:
        v = _number(text)
        if not self.check(v):
            raise argparse.ArgumentTypeError(f"must be {self.wanted}, got {quote(text)}")
        return v + 0.0


@dataclass(frozen=True)
class Reals:
    """argparse ``type``: comma-separated numbers, each a :class:`Real` ``each``, as many as one of ``counts``."""

    each: Real
    counts: tuple[int, ...]

    @property
    def interval(self) -> str:
        """The accepted values as text."""
        return f"{' or '.join(map(str, self.counts))} values, each {self.each.interval}"

    def __call__(self, text: str) -> tuple[float, ...]:
        parts = str(text).split(",")
        if len(parts) not in self.counts:
            raise argparse.ArgumentTypeError(f"needs {' or '.join(map(str, self.counts))} values (comma-separated), "
                                             f"got {len(parts)} in {quote(text)}")
        vals = tuple(_number(p, text) for p in parts)
        bad = [p for p, v in zip(parts, vals, strict=True) if not self.each.check(v)]
        if bad:
            raise argparse.ArgumentTypeError(f"every value must be {self.each.wanted}, got "
                                             f"{quote(bad[0])} in {quote(text)}")
        return tuple(v + 0.0 for v in vals)


@dataclass(frozen=True)
class Count:
    """argparse ``type``: a whole number in ``[lo, hi]`` (``unit``: what is counted)."""

    lo: int
    hi: int
    unit: str = "count"

    @property
    def interval(self) -> str:
        """The accepted range as text, e.g. ``[2, 1000000] count``."""
        return f"[{self.lo}, {self.hi}] {self.unit}"

    def __call__(self, text: str) -> int:
        t = str(text).strip()
        # at most 20 digits: int() of a 10,000-digit string is refused by Python itself, never tried here
        if not (t.lstrip("+-").isdigit() and len(t) <= 20 and t.isascii()):
            raise argparse.ArgumentTypeError(f"must be a whole number in {self.interval}, got {quote(text)}")
        v = int(t)
        if not self.lo <= v <= self.hi:
            raise argparse.ArgumentTypeError(f"must be a whole number in {self.interval}, got {quote(text)}")
        return v


def _number(text: str, whole: str | None = None) -> float:
    try:
        return float(text)
    except (ValueError, TypeError):
        raise argparse.ArgumentTypeError(f"must be a number, got {quote(text if whole is None else whole)}") from None


@dataclass(frozen=True)
class Grid:
    """argparse ``type``: ``START:STOP:N``, START and STOP finite numbers, N a :class:`Count`; returns the
    text (parsed into values by :func:`vibmodel.analysis.sweep.parse_range`)."""

    n: Count

    @property
    def interval(self) -> str:
        """The accepted form as text."""
        return f"START:STOP:N with finite START, STOP and N in {self.n.interval}"

    def __call__(self, text: str) -> str:
        parts = str(text).split(":")
        if len(parts) != 3:
            raise argparse.ArgumentTypeError(f"expected START:STOP:N, got {quote(text)}")
        if not all(math.isfinite(_number(p, text)) for p in parts[:2]):
            raise argparse.ArgumentTypeError(f"START and STOP must be finite numbers, got {quote(text)}")
        try:
            self.n(parts[2])
        except argparse.ArgumentTypeError as e:
            raise argparse.ArgumentTypeError(f"N {e}") from None
        return str(text)


# The documented ranges (docs/robustness.md): generous for any physical platform, and narrow enough that
# every product and square the model forms stays a normal double.
LENGTH = Real("m", 1e-6, 1e3)
MASS = Real("kg", 1e-6, 1e9)
MODULUS = Real("Pa", 1e3, 1e13)
ANGLE = Real("degrees", -180.0, 180.0)
#: end times and record lengths; the samples they imply are checked by :func:`check_implied`
DURATION = Real("s", 0.0, 1e9, lo_open=True)
STEP = Real("s", 0.0, 1e3, lo_open=True)
#: modal damping ratio ζ: beyond 100 the two real poles of a mode differ by more than 4e4 (2ζω vs ω/2ζ)
DAMPING = Real("dimensionless", 0.0, 100.0)
#: wrench components at O (forces N, moments N·m): statics scales the wrench to unit size and back
WRENCH = Reals(Real("N or N·m"), (6,))
POINTS = Count(2, MAX_SAMPLES, "time points")
#: swept configurations of one sweep (each keeps its eigenpulsations and, with MAC tracking, its shapes)
SWEEP_VALUES = Grid(Count(1, 200_000, "values"))
WORKERS = Count(0, 256, "processes")
CHUNK = Count(1, 1_000_000, "configurations")
positive = Real("(unit of the option)", 0.0, lo_open=True)   # kept for callers of the former helpers
nonnegative = Real("(unit of the option)", 0.0)


@contextlib.contextmanager
def naming(option: str, values: Iterable[str]) -> Iterator[None]:
    """Within the block, an :class:`InputError` whose field is one of ``values`` (a parameter path the user
    typed as the value of ``option``) is re-raised naming ``option`` first: ``--param: 'x': unknown …``."""
    values = set(values)
    try:
        yield
    except InputError as e:
        if e.path not in values:
            raise
        raise InputError(option, f"{quote(e.path)}: {e.message}") from None


def check_implied(option: str, n: float, limit: float, what: str) -> None:
    """Refuse, before anything is allocated, an option whose value implies ``n`` > ``limit`` ``what``.

    Raises
    ------
    InputError
        Naming ``option``, e.g. ``--step: 1e+12 samples (t_end / step) exceed the limit of 1e+06``.
    """
    if not n <= limit:      # also refuses a NaN count
        raise InputError(option, f"gives {n:.3g} {what}, more than the limit of {limit:g} (docs/robustness.md)")


def floats(text: str, name: str, n: int | None = None) -> tuple[float, ...]:
    """Comma-separated finite numbers of option ``name``; with ``n``, exactly 1 or ``n`` of them."""
    try:
        vals = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise InputError(name, f"must be comma-separated numbers, got {quote(text)}") from None
    if not all(math.isfinite(v) for v in vals):
        raise InputError(name, f"must be finite numbers, got {quote(text)}")
    if n is not None and len(vals) not in (1, n):
        raise InputError(name, f"needs 1 or {n} values, got {len(vals)}")
    return vals


#: paths are quoted whole up to this length (a temporary folder's path alone passes 80 characters)
PATH_QUOTE = 1000


def check_output_file(path: str, option: str = "-o/--output") -> None:
    """Before any work: ``path`` must be a writable file in an existing folder.

    A missing folder is a user mistake for a file output (a typo would otherwise create a tree of
    folders); output *folders* (``damp -o``, ``sweep -o``, ``demo -o``) are created instead.

    Raises
    ------
    InputError
        Naming ``option`` when the folder is missing or the target cannot be written.
    """
    target = preflight_output(path, option)     # loops, directories, sockets, permissions: named errors
    folder = target.parent
    if not folder.is_dir():
        raise InputError(option, f"folder {quote(str(folder), PATH_QUOTE)} of {quote(path, PATH_QUOTE)} does not exist; create it first")


def write_via_file(path: str | Path, build: Callable[[Path], Any], option: str = "-o/--output") -> Any:
    """Let ``build(tmp)`` write a file (an FMU: its exporter writes and validates a file of its own) in a
    private temporary folder, then write its bytes to ``path`` through :mod:`vibmodel.io`, the one output
    module (atomic, permission bits kept, devices written directly, leftovers cleaned; errors name
    ``option``). Returns what ``build`` returns. A ``SIGKILL`` during the build leaves the temporary
    folder in the system's temporary directory, never beside ``path``."""
    with tempfile.TemporaryDirectory(prefix="vibmodel-") as tmp:
        staged = Path(tmp) / Path(path).name
        result = build(staged)
        atomic_write_bytes(path, staged.read_bytes(), option)
    return result
