"""What the sub-commands share: how a sub-command presents itself in ``--help``, how a platform is
named on the command line (a TOML file or a ``paper:`` preset), and the argument checks.

Every sub-command is made with :func:`add_command`, so its ``--help`` starts with a one-line
description, ends with an example, and lists every option's default (units are in the option's own
help text).
"""
from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import InputError, quote
from ..io import preflight_output
from . import BY_NAME

#: the ``FILE`` argument's help, shared by every command that takes a platform
PLATFORM_HELP = ("platform file (TOML, schema vibmodel/1), or a preset paper:<case>[:<reading>][:rigid<k>] with "
                 "<case> = i..iv (Section 6) or 1..7 (load cases), <reading> = consistent|published, "
                 "k = 1..3 (rigid chain; 'rigid' alone: chain 1)")

#: the ``--inputs`` choices, explained once
INPUTS_HELP = ("input signals: 'wrench' = the six components F_X,F_Y,F_Z (N), M_X,M_Y,M_Z (N·m) of the wrench at O; "
               "'paper-points' = the paper's three point loads (eq. 27): F1 along X at chain 1's platform point, "
               "F2 along Y at chain 2's, F3 along Z at chain 3's (N; needs >= 3 chains)")


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the description's and epilog's line breaks, and appends ``(default: X)`` to every
    option whose default is not ``None``/``False`` and whose help does not state it already."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (default is None or default is False or default is argparse.SUPPRESS or "default" in text
                or not action.option_strings):
            return text
        return f"{text} (default: {default})"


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


def positive(text: str) -> float:
    """argparse ``type``: a finite number > 0."""
    v = _number(text)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return v


def nonnegative(text: str) -> float:
    """argparse ``type``: a finite number >= 0."""
    v = _number(text)
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return v


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def floats(text: str, name: str, n: int | None = None) -> tuple[float, ...]:
    """Comma-separated numbers of option ``name``; with ``n``, exactly 1 or ``n`` of them."""
    try:
        vals = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise InputError(name, f"must be comma-separated numbers, got {quote(text)}") from None
    if n is not None and len(vals) not in (1, n):
        raise InputError(name, f"needs 1 or {n} values, got {len(vals)}")
    return vals


def check_output_file(path: str, option: str = "-o/--output") -> None:
    """Before any work: ``path`` must be a writable file in an existing folder.

    A missing folder is a user mistake for a file output (a typo would otherwise create a tree of
    folders); output *folders* (``damp -o``, ``sweep -o``, ``demo -o``) are created instead.

    Raises
    ------
    InputError
        Naming ``option`` when the folder is missing or the target cannot be written.
    """
    folder = Path(path).resolve().parent
    if not folder.is_dir():
        raise InputError(option, f"folder {str(folder)!r} of {path!r} does not exist; create it first")
    preflight_output(path, option)
