"""The ``vibmodel`` command line.

Every sub-command lives in a module of :mod:`vibmodel.commands` that exposes
``register(subparsers)``; this file only dispatches and turns input errors into one line on
stderr with exit status 2 (never a traceback).
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import NoReturn

import numpy as np

from . import __version__
from .commands.common import HelpFormatter
from .errors import VibmodelError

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


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except VibmodelError as exc:  # InputError, MechanismError, LockedError, …
        print(f"vibmodel {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"vibmodel {args.command}: error: file not found: {exc.filename}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. `head`: not an error
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as exc:
        print(f"vibmodel {args.command}: error: {exc.strerror or exc}: {exc.filename or ''}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        # numbers that pass validation but break the arithmetic (e.g. 1e300 moduli): still one line
        print(f"vibmodel {args.command}: error: numerically invalid input ({type(exc).__name__}: {exc})",
              file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 — the CLI contract: one line, never a traceback
        if os.environ.get("VIBMODEL_DEBUG"):
            raise
        print(f"vibmodel {args.command}: internal error: {type(exc).__name__}: {exc} "
              f"(set VIBMODEL_DEBUG=1 for a traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
