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

import numpy as np

from .errors import VibmodelError

#: modules that register sub-commands, in help order
COMMAND_MODULES = (
    "vibmodel.commands.core",
    "vibmodel.commands.fmu_cmd",
    "vibmodel.commands.sweep",
    "vibmodel.commands.response",
    "vibmodel.commands.report",
    "vibmodel.commands.damp",
    "vibmodel.commands.demo",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = _Parser(prog="vibmodel", description="Vibrations of a rigid solid hung by kinematic chains.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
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
