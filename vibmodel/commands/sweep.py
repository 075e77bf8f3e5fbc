"""``vibmodel sweep``: parameter studies (docs/sweeps.md) and the paper's Figures 7–10.

* ``vibmodel sweep FILE --param PATH --values START:STOP:N [--log] -o DIR`` — one sweep of a platform
  file (or ``paper:<case>[:<reading>][:rigid<k>]``); writes ``sweep.csv``, ``sweep.json``, ``sweep.png``.
* ``vibmodel sweep --figure 7|8|9|10 [--reading published|consistent] -o DIR`` — all four families,
  situations (a) and (b), both readings unless one is chosen; writes ``figure<N>_<reading>.{csv,json,png}``.

``--workers N`` runs the chunks on N local processes; ``--scheduler ADDRESS`` on a Dask cluster
(``distributed.Client(ADDRESS).get_executor()``). A tqdm progress bar is drawn on stderr when it is a terminal.
Every file is written atomically.
"""
from __future__ import annotations

import argparse
import io
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..analysis.sweep import parse_range, sweep
from ..errors import InputError, quote
from ..io import atomic_write_bytes, atomic_write_json, atomic_write_text, preflight_output
from ..presets.paper import FIGURES, paper_figure
from .common import CHUNK, PLATFORM_HELP, SWEEP_VALUES, WORKERS, Count, add_command, naming
from .core import load_platform


class ProgressBar:
    """A tqdm progress bar on ``stream`` (stderr), driven as ``bar(done, total)`` by the sweep's chunks."""

    def __init__(self, label: str, stream: Any = None):
        self.stream = stream or sys.stderr
        self.label = label
        self.bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm  # the bar only: a sweep without progress display does without
            self.bar = tqdm(total=total, desc=self.label, unit="chunk", file=self.stream, mininterval=0.2)
        self.bar.n = done
        self.bar.refresh()
        if done >= total:
            self.bar.close()


@contextmanager
def executor_from_args(args: argparse.Namespace) -> Iterator[Any]:
    """A ``concurrent.futures.Executor`` from ``--workers`` / ``--scheduler`` (or ``None``)."""
    if getattr(args, "scheduler", None):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover
            raise InputError("--scheduler", "needs the 'distributed' package (pip install dask[distributed])") from None
        try:    # a malformed or unreachable address is the user's: one line naming the option
            client = Client(args.scheduler, timeout="3s")
        except (ValueError, TypeError, OSError, TimeoutError) as e:
            raise InputError("--scheduler", f"cannot connect to {quote(args.scheduler)}: {str(e)[:200]}") from None
        try:
            yield client.get_executor()
        finally:
            client.close()
    elif getattr(args, "workers", 0) and args.workers > 1:
        with ProcessPoolExecutor(args.workers) as ex:
            yield ex
    else:
        yield None


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return buf.getvalue()


def write_figure(study: Any, out: Path, stem: str) -> dict:
    """Write ``<stem>.csv``, ``<stem>.json``, ``<stem>.png`` of a :class:`FigureStudy` (atomically)."""
    out = Path(out)
    atomic_write_text(out / f"{stem}.csv", study.to_csv())
    atomic_write_json(out / f"{stem}.json", study.to_dict())
    atomic_write_bytes(out / f"{stem}.png", _png(study.plot()))
    return {"csv": f"{stem}.csv", "json": f"{stem}.json", "png": f"{stem}.png"}


def write_sweep(sw: Any, out: Path, stem: str = "sweep") -> dict:
    """Write ``<stem>.csv``, ``<stem>.json``, ``<stem>.png`` of a :class:`Sweep` (atomically)."""
    from matplotlib.figure import Figure
    out = Path(out)
    atomic_write_text(out / f"{stem}.csv", sw.to_csv(tracked=sw.tracking == "mac"))
    atomic_write_json(out / f"{stem}.json", sw.to_dict())
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    sw.plot(ax=ax)
    ax.set_title(f"{sw.platform_name}: {sw.situation} ({sw.reading})", fontsize="medium")
    atomic_write_bytes(out / f"{stem}.png", _png(fig))
    return {"csv": f"{stem}.csv", "json": f"{stem}.json", "png": f"{stem}.png"}


def _param_spec(items: list[str]) -> dict[str, float]:
    """``--param PATH`` (repeatable; ``PATH=FACTOR`` links a path to the swept value times FACTOR)."""
    spec = {}
    for it in items:
        path, _, factor = it.partition("=")
        try:
            value = float(factor) if factor else 1.0
        except ValueError:
            raise InputError("--param", f"expected PATH or PATH=FACTOR, got {quote(it)}") from None
        if not (math.isfinite(value) and value != 0):
            raise InputError("--param", f"FACTOR must be a finite non-zero number, got {quote(it)}")
        spec[path.strip()] = value
    return spec


def _cmd_sweep(args: argparse.Namespace) -> int:
    preflight_output(args.output, "-o/--output", directory=True)
    out = Path(args.output)
    if args.figure is not None:
        if args.file or args.param or args.values:
            raise InputError("--figure", "give either --figure or FILE --param --values, not both")
        if args.figure not in FIGURES:
            raise InputError("--figure", f"must be one of {sorted(FIGURES)}, got {args.figure}")
        readings = (args.reading,) if args.reading else ("published", "consistent")
        summary = {}
        with executor_from_args(args) as ex:
            for r in readings:
                study = paper_figure(args.figure, r, points=args.points, executor=ex, tracking=args.tracking)
                summary[r] = write_figure(study, out, f"figure{args.figure}_{r}")
        _report(args, {"figure": args.figure, "output": str(out), "files": summary})
        return 0
    if not args.file:
        raise InputError("FILE", "give a platform file (or paper:<case>), or --figure N")
    if not args.param:
        raise InputError("--param", "give the parameter path to sweep, e.g. chains[0].bars[*].section.circle")
    if not args.values:
        raise InputError("--values", "give START:STOP:N")
    platform = load_platform(args.file)
    values = parse_range(args.values, log=args.log)
    spec = _param_spec(args.param)
    with executor_from_args(args) as ex, naming("--param", spec):
        sw = sweep(platform, spec if len(spec) > 1 or list(spec.values()) != [1.0] else next(iter(spec)),
                   values, executor=ex, chunk_size=args.chunk_size, tracking=args.tracking,
                   keep_poisson=args.keep_poisson, scale_inertia=args.scale_inertia,
                   progress=ProgressBar("sweep") if sys.stderr.isatty() else None)
    files = write_sweep(sw, out)
    _report(args, {"parameter": sw.parameter, "n_values": int(sw.values.size), "n_modes": sw.n_modes,
                   "situation": sw.situation, "output": str(out), "files": files})
    return 0


def _report(args: argparse.Namespace, summary: dict) -> None:
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote {summary['output']}")


def register(sub: Any) -> None:
    """Register ``sweep``."""
    p = add_command(sub, "sweep", "vibmodel sweep paper:i --param 'chains[*].bars[*].section.circle' --values 0.001:0.05:200 "
                    "--log -o sweep_out\nvibmodel sweep --figure 7 --reading published -o figures", _cmd_sweep)
    p.add_argument("file", nargs="?", help=PLATFORM_HELP)
    p.add_argument("--param", action="append", default=[], metavar="PATH[=FACTOR]",
                   help="parameter path, e.g. chains[0].bars[*].section.circle, body.mass, materials.steel.E; "
                        "repeat with PATH=FACTOR to link paths (default: none; required with FILE)")
    p.add_argument("--values", type=SWEEP_VALUES, metavar="START:STOP:N",
                   help="the swept values, in the parameter's SI unit (m, kg, Pa, …), N points")
    p.add_argument("--log", action="store_true", help="geometric spacing of --values")
    p.add_argument("--figure", type=int, choices=(7, 8, 9, 10),
                   help="regenerate the paper's Figure 7 (d), 8 (l), 9 (m) or 10 (E), number (default: none)")
    p.add_argument("--reading", choices=("published", "consistent"), help="with --figure (default: both)")
    p.add_argument("--points", type=Count(2, 20_000, "values"), default=200, help="values per curve with --figure, count")
    p.add_argument("--tracking", choices=("sorted", "mac"), default="sorted",
                   help="sorted by value (the paper) or tracked by mode-shape continuity (MAC)")
    p.add_argument("--keep-poisson", action="store_true", help="scale G with E (and E with G)")
    p.add_argument("--scale-inertia", action="store_true", help="scale the inertia with body.mass")
    p.add_argument("--chunk-size", type=CHUNK, default=4096, help="configurations per chunk, count")
    p.add_argument("--workers", type=WORKERS, default=0, help="local worker processes, count (0: in this process)")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (default: none)")
    p.add_argument("-o", "--output", default="sweep_out", help="output folder")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def step_sweeps(out: Path, log: Callable[[str], None]) -> dict:
    """Demo stage: the paper's Figure 7 (diameter sweep), consistent reading, into ``out/sweeps``."""
    t0 = time.perf_counter()
    study = paper_figure(7, "consistent", points=120)
    files = write_figure(study, Path(out) / "sweeps", "figure7_consistent")
    n = sum(sw.values.size for sw in study.sweeps.values())
    log(f"sweeps: Figure 7 regenerated ({n} configurations, {time.perf_counter() - t0:.1f} s)")
    return {k: f"sweeps/{v}" for k, v in files.items()}
