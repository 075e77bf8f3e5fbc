"""The ``vibmodel`` command line.

Every sub-command lives in a module of :mod:`vibmodel.commands` that exposes
``register(subparsers)``; this file only dispatches and turns input errors into one line on
stderr with exit status 2 (never a traceback).
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import warnings
import zipfile
from typing import NoReturn

import numpy as np

from . import __version__
from .commands.common import HelpFormatter
from .errors import VibmodelError, quote
from .io import Terminated, sigterm_raises

#: modules that register sub-commands, in help order
COMMAND_MODULES = (
    "vibmodel.commands.core",
    "vibmodel.commands.fmu_cmd",
    "vibmodel.commands.sweep",
    "vibmodel.commands.response",
    "vibmodel.commands.report",
    "vibmodel.commands.damp",
    "vibmodel.commands.ssp_cmd",
    "vibmodel.commands.demo",
)


#: examples for sub-commands whose module does not give one itself (see commands.common.add_command)
FALLBACK_EXAMPLES = {"damp": "vibmodel damp paper:iv -o damping_out"}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _complete_help(sub: argparse._SubParsersAction) -> None:
    """Give every sub-command a description, an example and listed defaults (for modules that
    register their parser without :func:`vibmodel.commands.common.add_command`)."""
    helps = {a.dest: a.help for a in sub._choices_actions}
    for name, p in sub.choices.items():
        if not p.description:
            p.description = helps.get(name)
        if not p.epilog and name in FALLBACK_EXAMPLES:
            p.epilog = f"example:\n  {FALLBACK_EXAMPLES[name]}"
        p.formatter_class = HelpFormatter
        for a in p._actions:  # an option listed without help still shows its choices and default
            if a.help is None and a.option_strings and a.choices:
                a.help = "one of: " + ", ".join(map(str, a.choices))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = _Parser(prog="vibmodel", description="Small vibrations of a rigid solid hung by kinematic chains, "
                                                  "in screw coordinates: modes, statics, responses, FMUs, reports, "
                                                  "active damping.",
                     epilog="example:\n  vibmodel demo -o out        # the main job, then open out/report.html\n"
                            "  vibmodel modes paper:iv\n\n'vibmodel COMMAND --help' describes each command.",
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"vibmodel {__version__}")
    # no sub-command: print the usage and the command list (exit 0) instead of an argparse error
    def usage(args: argparse.Namespace) -> int:
        parser.print_help()
        return 0

    parser.set_defaults(func=usage, command=None)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    _complete_help(sub)
    return parser


def one_line(text: str, limit: int = 300) -> str:
    """The first non-empty line of ``text``, at most ``limit`` characters (error messages of
    third-party solvers span many lines; a hostile value may be megabytes long)."""
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    first = lines[0] if lines else ""
    return first if len(first) <= limit else first[: limit - 1] + "…"


_FIELD_MESSAGE = re.compile(r"^[A-Za-z_][\w.\[\]'\"-]*: \S")


def _field_of(exc: BaseException) -> bool:
    """Whether ``str(exc)`` starts with ``field: …`` (the convention of the packages' ValueErrors)."""
    return bool(_FIELD_MESSAGE.match(str(exc)))


def _os_error_line(exc: OSError) -> str:
    name = exc.filename
    name = "output" if name is None else quote(os.fsdecode(name) if isinstance(name, (str, bytes)) else str(name))
    return f"{name}: {exc.strerror or type(exc).__name__}"


def error_status(exc: BaseException) -> tuple[int, str]:
    """Map an exception escaping a sub-command to ``(exit status, one-line message)``.

    Status 2 for everything the input can cause — the library's errors (which name the field),
    file-system errors (naming the file), the field-named ``ValueError``s of the FMU exporter,
    third-party solver failures, resource exhaustion; status 1 for genuine internal bugs (with a
    hint how to get the traceback).
    """
    if isinstance(exc, VibmodelError):   # InputError (naming the field), MechanismError, LockedError
        return 2, one_line(str(exc))
    if isinstance(exc, OSError):
        return 2, one_line(_os_error_line(exc))
    if isinstance(exc, MemoryError):
        return 2, "input too large: out of memory"
    if isinstance(exc, RecursionError):
        return 2, "input nested too deeply"
    if isinstance(exc, zipfile.BadZipFile):
        return 2, f"FILE: not a valid FMU (zip archive): {one_line(str(exc), 120)}"
    module = type(exc).__module__.split(".")[0]
    if module in ("fmu", "slycot", "casadi", "control") or (isinstance(exc, ValueError) and _field_of(exc)):
        return 2, one_line(str(exc)) if _field_of(exc) else f"{type(exc).__name__}: {one_line(str(exc))}"
    if isinstance(exc, (ArithmeticError, np.linalg.LinAlgError)):
        return 2, f"input: numerically invalid ({type(exc).__name__}: {one_line(str(exc), 120)})"
    return 1, (f"internal error: {type(exc).__name__}: {one_line(str(exc), 200)} "
               "(set VIBMODEL_DEBUG=1 for a traceback)")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status.

    Exit status: 0 success; 2 bad input (one line on stderr naming the field or file, never a
    traceback; argparse's usage errors too); 1 an internal bug; 130 / 143 interrupted by SIGINT /
    SIGTERM (temporary output files are removed first). NumPy's floating-point warnings are not
    printed: every result is checked for finiteness where it is produced.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with sigterm_raises(), warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            return int(args.func(args) or 0)
    except BrokenPipeError:  # output piped into e.g. `head`: not an error
        sys.stdout = open(os.devnull, "w")
        return 0
    except KeyboardInterrupt:
        return 130
    except Terminated:
        return 143
    except Exception as exc:  # noqa: BLE001 — the CLI contract: one line, never a traceback
        try:
            status, line = error_status(exc)
        except Exception:  # noqa: BLE001 — the mapping itself must never produce a traceback
            status, line = 1, f"internal error: {type(exc).__name__} (set VIBMODEL_DEBUG=1 for a traceback)"
        if status == 1 and os.environ.get("VIBMODEL_DEBUG"):
            raise
        kind = "" if line.startswith("internal error") else "error: "
        print(f"vibmodel {args.command}: {kind}{line}", file=sys.stderr)
        return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
