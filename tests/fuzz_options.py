"""Option fuzzing of every sub-command (issue 24, item 4): hostile values and hostile paths.

Shared by tests/test_fuzz_cli.py (a seeded sample in CI) and benchmarks/fuzz_cli.py ``--options N``
(long runs). The options are read from the CLI's own parser (every command of
``vibmodel.commands.COMMANDS``, every option that takes a value), so a command added to the table is
fuzzed without a change here: its cheap base arguments go in :data:`BASE`, and a command missing there
gets a base derived from its parser (:func:`base_args`) — the hook for the commands being added
(``calibrate``, live-report parameters): they are fuzzed from the day they enter the table.

Every run must end in an allowed class:

* ``ok``            exit 0, no ``nan``/``inf`` in stdout, at most one warning line on stderr;
* ``error-option``  exit 2, empty stdout, one line ``vibmodel CMD: error: …`` naming the mutated option;
* ``error-field``   exit 2, one line naming another field or option (e.g. a platform field an accepted
  value produced, or ``--step`` when ``--t-end`` shrank below it);

everything else (``internal``, ``exception``, ``multi-line``, ``unnamed``, ``nan-output``, ``slow``, …)
is a failure. Commands whose accepted run takes seconds (``report``, ``damp``, ``ssp``, ``demo``) run
their whole option handling and pre-flight checks, then stop at the long computation (:func:`stubbed`).
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

ALLOWED = frozenset({"ok", "error-option", "error-field"})

#: hostile option values (strings: what a shell passes)
VALUES = ("0", "-0", "0.0", "inf", "-inf", "+inf", "nan", "NaN", "1e308", "-1e308", "1e-308", "5e-324", "-5e-324",
          "1e309", "9" * 30, "-" + "9" * 30, "9" * 5000, "", " ", "é", "１２", "٣", "abc", "1,2", "1,,2", "0x10",
          "1e", "None", "[]", "1_0", "-1", "1", "2", "3", "0.5", "1e6", "1e9", "1e-9", "true", "paper:1", "paper:99",
          "1:2:3", "0:0:0", "1:2:1e9", "nan:1:3", "a=b", "x" * 300, "--json")

#: cheap, valid arguments of each command; ``{tmp}`` is the run's folder, ``{fmu}`` a small FMU
BASE = {
    "paper-config": ["-o", "{tmp}/p.toml"],
    "hexapod-config": ["-o", "{tmp}/h.toml"],
    "modes": ["paper:i", "--json"],
    "static": ["paper:i", "--wrench", "0,0,-1,0,0,0", "--json"],
    "fmu": ["paper:i", "-o", "{tmp}/p.fmu"],
    "simulate": ["{fmu}", "--loads", "paper:1", "--t-end", "0.01", "-o", "{tmp}/s.csv"],
    "sweep": ["paper:i", "--param", "body.mass", "--values", "5:15:3", "-o", "{tmp}/sw", "--json"],
    "response": ["paper:i", "--points", "11", "--t-end", "0.01", "--json"],
    "report": ["paper:i", "-o", "{tmp}/r.html"],
    "damp": ["paper:iv", "-o", "{tmp}/damp"],
    "ssp": ["paper:iv", "-o", "{tmp}/c.ssp"],
    "demo": ["-o", "{tmp}/demo"],
    "calibrate": ["paper:i", "--measured", str(Path(__file__).resolve().parent / "data" / "calibrate_frf.csv"),
                  "--parameters", "body.mass", "--json"],
    "frf": ["paper:i", "--input", "F_Z", "--output", "delta_Z", "--points", "20", "--json"],
    "transmissibility": ["paper:i", "--points", "20", "--json"],
}
#: a cheap platform for a derived base (:func:`base_args`): the paper's case i
DERIVED_FILE = "paper:i"
#: the long computation of these commands is replaced by a stub in-process (see the module doc)
STUBS = {
    "report": [("vibmodel.commands.report", "build_report"), ("vibmodel.commands.report", "write_report")],
    "damp": [("vibmodel.commands.damp", "run_damp")],
    "ssp": [("vibmodel.commands.ssp_cmd", "design_plants"), ("vibmodel.commands.ssp_cmd", "run_design"),
            ("vibmodel.commands.ssp_cmd", "write_closed_loop_ssp")],
    "demo": [("vibmodel.commands.demo", "run_demo")],
}
#: hostile input files for the positional arguments (with the hostile paths)
INPUTS = ("/dev/zero", "/dev/null", "/", "paper:", "paper:v", "paper:iv:rigid9", "paper:1:published:rigid",
          "missing.toml", "-")
#: options whose value is an output path (get hostile paths too)
PATH_OPTIONS = ("-o", "--output", "--plot", "--ssp", "--report")
#: the most wall time one run may take, s
MAX_SECONDS = 60.0


def hostile_paths(tmp: Path) -> list[str]:
    """Output targets that must be refused (or, for ``/dev/null``, written directly), made in ``tmp``."""
    (tmp / "loop").unlink(missing_ok=True)
    os.symlink("loop", tmp / "loop")
    (tmp / "adir").mkdir(exist_ok=True)
    (tmp / "afile").write_text("x")
    fifo = tmp / "fifo.fmu"
    if not fifo.exists():
        os.mkfifo(fifo)
    sock = tmp / "sock"
    if not sock.exists():
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(sock))
        s.close()
    return [str(tmp / "loop"), str(tmp / "loop" / "x"), str(tmp / "adir"), str(tmp / "missing" / "x.fmu"),
            str(tmp / "afile" / "x"), "/dev/null", str(fifo), str(sock), str(tmp / ("n" * 300)), "",
            str(tmp / "é ü.fmu")]


def options(command: str) -> list[tuple[str, ...]]:
    """The option strings of every option of ``command`` that takes a value, and ``(DEST,)`` for its
    positional argument (``FILE``, ``FMU``), from the CLI's parser."""
    from vibmodel.cli import build_parser
    parser = build_parser(command)
    sub = next(a for a in parser._actions if a.dest == "command")
    acts = sub.choices[command]._actions
    return ([(a.dest.upper(),) for a in acts if not a.option_strings]
            + [tuple(a.option_strings) for a in acts if a.option_strings and a.nargs != 0 and "-h" not in a.option_strings])


def base_args(command: str) -> list[str]:
    """``BASE[command]``, or for a command not listed there (one added to ``vibmodel.commands.COMMANDS``
    later, e.g. ``calibrate``) a base derived from its parser: a platform (:data:`DERIVED_FILE`) for a
    ``FILE`` argument, the small FMU for ``FMU``, ``{tmp}/<command>.out`` for a required output option and
    ``1`` for any other required option. Such a command is fuzzed without an edit here; its runs may all
    end in *error-option* (a derived value the command refuses, named), never in a failure class."""
    if command in BASE:
        return list(BASE[command])
    from vibmodel.cli import build_parser
    parser = build_parser(command)
    sub = next(a for a in parser._actions if a.dest == "command")
    out: list[str] = []
    for a in sub.choices[command]._actions:
        if not a.option_strings:
            out.append("{fmu}" if a.dest == "fmu" else "{tmp}/" + a.dest if a.dest.endswith(("dir", "folder"))
                       else DERIVED_FILE)
        elif a.required:
            wants_path = set(a.option_strings) & set(PATH_OPTIONS)
            out += [a.option_strings[-1], f"{{tmp}}/{command}.out" if wants_path else "1"]
    return out


def _positional(option: tuple[str, ...]) -> bool:
    return not option[0].startswith("-")


def mutated_argv(command: str, option: tuple[str, ...], value: str, tmp: Path, fmu: str) -> list[str]:
    """``BASE[command]`` with ``option`` set to ``value`` (replacing a value the base gives)."""
    base = [a.replace("{tmp}", str(tmp)).replace("{fmu}", fmu) for a in base_args(command)]
    if _positional(option):                       # the positional argument: the base's first word
        return [command, value, *base[1:]] if base and not base[0].startswith("-") else [command, value, *base]
    for i, a in enumerate(base):
        if a in option and i + 1 < len(base):
            return [command, *base[:i], a, value, *base[i + 2:]]
    return [command, *base, option[-1], value]


_ERR = re.compile(r"^vibmodel [\w-]+: error: (?:argument )?(?P<msg>.*)$")
_USAGE = re.compile(r"^vibmodel: error: (?P<msg>unrecognized arguments: .*)$")
_NAMED = re.compile(r"^(?P<name>[^\s:][^:]{0,300}?): \S")
_NONFINITE = re.compile(r"\b(nan|inf|infinity)\b", re.IGNORECASE)


def classify(option: tuple[str, ...], status: int, out: str, err: str, seconds: float,
             argv: Sequence[str] = ()) -> str:
    """The outcome class of one run (see the module doc)."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if "Traceback" in err:
        return "exception"
    if seconds > MAX_SECONDS:
        return "slow"
    if status == 0:
        if len(lines) > 1 or (lines and "warning" not in lines[0]):
            return "multi-line"
        shown = out
        for a in sorted(argv, key=len, reverse=True):   # a file named 'inf' is no infinite number
            shown = shown.replace(a, "") if len(a) > 0 else shown
        return "nan-output" if _NONFINITE.search(shown) else "ok"
    if status != 2:
        return "internal" if status == 1 else f"status-{status}"
    if out:
        return "stdout-on-error"
    if len(lines) != 1:
        return "multi-line"
    m = _ERR.match(lines[0]) or _USAGE.match(lines[0])
    if not m or len(lines[0]) > 700:
        return "unnamed"
    msg = m["msg"]
    if msg.startswith("unrecognized arguments: "):    # argparse: a value taken for an option ('-inf'), named
        return "error-option" if set(msg[24:].split()) & set(argv) else "unnamed"
    names = set(option) | ({"-o/--output"} if set(option) & {"-o", "--output"} else set())
    if _positional(option):        # a file argument's errors name the file (its path) or FILE / FMU
        names |= {"FILE", "FMU", *(a for a in argv if a)}
    if any(n in msg.split(":")[0].split("/") or msg.startswith(n[:60]) for n in names):
        return "error-option"
    return "error-field" if _NAMED.match(msg) and not msg.startswith("input: numerically") else "unnamed"


@dataclass(frozen=True)
class Run:
    """One fuzz run: its class, arguments, status, streams and wall time (s)."""

    cls: str
    argv: tuple[str, ...]
    status: int
    out: str
    err: str
    seconds: float


@contextlib.contextmanager
def stubbed(command: str) -> Iterator[None]:
    """Replace the long computation of ``command`` (see :data:`STUBS`) by a stub for the block."""
    import importlib
    saved = []
    for module, name in STUBS.get(command, ()):
        mod = importlib.import_module(module)
        saved.append((mod, name, getattr(mod, name)))
        setattr(mod, name, _stub(name))
    try:
        yield
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)


def _stub(name: str) -> Callable[..., object]:
    """A stand-in returning what the command prints from (numbers of the right kind, no computation)."""
    results = {
        "build_report": {"data": {}},
        "write_report": None,
        "run_damp": {"worst_case_min_damping_ratio": 0.1, "worst_case_mass": 10.0, "nominal_min_damping_ratio": 0.1,
                     "peak_reduction_db": [18.0], "status": "stub", "iterations": 0, "margins": {}},
        "design_plants": ([None, None, None], None),
        "run_design": SimpleNamespace(controller=None, structure="static", objective="h2"),
        "write_closed_loop_ssp": SimpleNamespace(connections=[], unconnected_inputs=[]),
        "run_demo": {"_stages": [{"stage": "stub", "result": [], "seconds": 0.0}], "report": {"report": "r.html"}},
    }

    def stub(*args: object, **kwargs: object) -> object:
        return results[name]
    return stub


def run_in_process(command: str, option: tuple[str, ...], argv: Sequence[str], cwd: Path) -> Run:
    """Run ``vibmodel argv`` through :func:`vibmodel.cli.main` here, in the folder ``cwd`` (relative
    output paths land there), long computations stubbed."""
    from vibmodel.cli import main
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.chdir(cwd), stubbed(command), redirect_stdout(out), redirect_stderr(err):
        try:
            status = main(list(argv))
        except SystemExit as e:
            status = e.code if isinstance(e.code, int) else 2
        except Exception as exc:  # noqa: BLE001 — counted, never raised
            status = -1
            err.write(f"Traceback (escaped main): {type(exc).__name__}: {exc}")
    dt = time.perf_counter() - t0
    return Run(classify(option, status, out.getvalue(), err.getvalue(), dt, argv), tuple(argv), status, out.getvalue(),
               err.getvalue(), dt)


def run_subprocess(option: tuple[str, ...], argv: Sequence[str], cwd: Path, memory: int = 2 * 2**30) -> Run:
    """Run ``vibmodel argv`` in a fresh interpreter in ``cwd`` under an address-space limit of ``memory`` bytes."""
    code = (f"import resource, sys; resource.setrlimit(resource.RLIMIT_AS, ({memory}, {memory})); "
            "from vibmodel.cli import main; sys.exit(main(sys.argv[1:]))")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(package_roots() + [os.path.abspath(p) for p in sys.path if p])}
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, env=env, cwd=cwd,
                              timeout=MAX_SECONDS * 2, errors="replace")
        status, out, err = proc.returncode, proc.stdout, proc.stderr
    except subprocess.TimeoutExpired:
        status, out, err = -9, "", "timeout"
    dt = time.perf_counter() - t0
    return Run(classify(option, status, out, err, dt, argv), tuple(argv), status, out, err, dt)


def package_roots() -> list[str]:
    """The folders holding the ``vibmodel`` and ``fmu`` packages this process imported, for a child's
    ``PYTHONPATH``: ahead of ``tests/``, whose ``fmu`` folder of tests (no ``__init__.py``) would otherwise
    be imported as the namespace package ``fmu`` when the real one comes from an editable install."""
    import fmu
    import vibmodel
    return list(dict.fromkeys(os.path.dirname(os.path.dirname(os.path.abspath(m.__file__ or "")))
                              for m in (vibmodel, fmu)))


def cases(rng: object, n: int, tmp: Path, fmu: str, commands: Sequence[str] | None = None) -> list[tuple]:
    """``n`` seeded ``(command, option, argv)`` draws: every (command, option) pair in turn, a random
    hostile value (a hostile path for output options half of the time)."""
    from vibmodel.commands import COMMANDS
    names = [c.name for c in COMMANDS if commands is None or c.name in commands]
    pairs = [(c, o) for c in names for o in options(c)]
    paths = hostile_paths(tmp)
    out = []
    for i in range(n):
        c, o = pairs[i % len(pairs)]
        pool = [*paths, *INPUTS] if _positional(o) and rng.random() < 0.5 else \
            paths if set(o) & set(PATH_OPTIONS) and rng.random() < 0.5 else VALUES  # type: ignore[attr-defined]
        out.append((c, o, mutated_argv(c, o, rng.choice(pool), tmp, fmu)))  # type: ignore[attr-defined]
    return out


def small_fmu(tmp: Path) -> str:
    """A small FMU for ``simulate`` (the paper's platform, point loads; built once per folder)."""
    path = tmp / "base.fmu"
    if not path.exists():
        from vibmodel.cli import main
        err = io.StringIO()
        with redirect_stdout(io.StringIO()), redirect_stderr(err):
            status = main(["fmu", "paper:1", "-o", str(path), "--inputs", "paper-points"])
        if status != 0:
            raise RuntimeError(f"the fuzzer's FMU could not be built (exit {status}): {err.getvalue().strip()}")
    return str(path)
