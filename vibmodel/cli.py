"""The ``vibmodel`` command line.

Every sub-command is one entry of :data:`vibmodel.commands.COMMANDS` (name, the function that adds its
parser, summary); this file only builds the parser of the command being run, dispatches, and turns input
errors into one line on stderr with exit status 2 (never a traceback).

Start-up is kept short: the top-level ``--help`` and ``--version`` are built from the table alone (no
command module, no NumPy is imported); a command imports only its own module, and that module imports
its heavy dependencies (python-control, SciPy's optimisers, fmpy, tqdm, matplotlib, CasADi) inside the
functions that use them (docs/architecture.md, "Imports inside functions").
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import warnings
from collections.abc import Sequence
from typing import NoReturn

from . import __version__
from .commands import COMMANDS, Command
from .commands.common import HelpFormatter
from .errors import VibmodelError, quote
from .io import Terminated, sigterm_raises


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")  # a hostile value may be megabytes long


def _complete_help(p: argparse.ArgumentParser) -> None:
    """Every option of a sub-command listed without help still shows its choices and default."""
    p.formatter_class = HelpFormatter
    for a in p._actions:
        if a.help is None and a.option_strings and a.choices:
            a.help = "one of: " + ", ".join(map(str, a.choices))


def add_subcommand(sub: argparse._SubParsersAction, command: Command) -> argparse.ArgumentParser:
    """Import the module of ``command`` and add its full parser to ``sub``."""
    module, _, function = command.target.partition(":")
    getattr(importlib.import_module(f"vibmodel.commands.{module}"), function)(sub)
    parser = sub.choices[command.name]
    _complete_help(parser)
    return parser


def invoked_command(argv: Sequence[str]) -> str | None:
    """The sub-command named in ``argv``: its first word that is not an option (the top-level parser has
    no option taking a value), or ``None``."""
    return next((a for a in argv if not a.startswith("-")), None)


def build_parser(command: str | None = "*") -> argparse.ArgumentParser:
    """The argument parser: the full parser of ``command`` (every command's with ``"*"``, the default),
    and for every other command a placeholder that only lists it with its summary in ``vibmodel --help``."""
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
    for c in COMMANDS:
        if command in ("*", c.name):
            add_subcommand(sub, c)
        else:
            sub.add_parser(c.name, help=c.summary, add_help=False)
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
    zipfile, np = sys.modules.get("zipfile"), sys.modules.get("numpy")  # an exception of theirs means imported
    if zipfile is not None and isinstance(exc, zipfile.BadZipFile):
        return 2, f"FILE: not a valid FMU (zip archive): {one_line(str(exc), 120)}"
    module = type(exc).__module__.split(".")[0]
    if module in ("fmu", "slycot", "casadi", "control") or (isinstance(exc, ValueError) and _field_of(exc)):
        return 2, one_line(str(exc)) if _field_of(exc) else f"{type(exc).__name__}: {one_line(str(exc))}"
    if isinstance(exc, ArithmeticError) or (np is not None and isinstance(exc, np.linalg.LinAlgError)):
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
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser(invoked_command(argv)).parse_args(argv)
    except SystemExit as e:  # --help, --version (0) and usage errors (2; argparse printed the one line)
        return e.code if isinstance(e.code, int) else 0 if e.code is None else 2
    if args.command is None:
        return int(args.func(args))
    import numpy as np  # a command runs: NumPy is needed anyway, --version and --help need none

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
