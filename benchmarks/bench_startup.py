"""Start-up of the command line (issue 20, item 3): wall time of whole processes, interleaved.

* ``vibmodel --version`` against ``python -c "import numpy"``: goal ratio <= 1.0 (the top-level
  parser is built from the command table alone and imports no NumPy);
* ``vibmodel modes paper:iv --json`` against ``python -c "import numpy, scipy.linalg"``: goal ratio
  <= 1.5 (the command imports its own module only, and no python-control, SciPy optimisers, fmpy,
  tqdm, matplotlib or CasADi).

Each process is started ``--rounds`` times, the four commands one after the other in every round (a
change of machine load hits a measurement and its baseline alike); the figure is the **minimum** over
the rounds (the run least disturbed by other processes). The CLI runs as the installed console script
does (``from vibmodel.cli import main``), with this checkout first on ``PYTHONPATH``. Prints BENCH lines.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from common import bench_line, interleaved  # noqa: E402

ROOT = HERE.parent
#: what the ``vibmodel`` console script runs (setuptools' generated entry point does the same)
CLI = "import sys; from vibmodel.cli import main; sys.exit(main())"


def process(*args: str) -> subprocess.CompletedProcess:
    """Run ``python *args`` with this checkout first on the path; fail loudly on a non-zero exit."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + ([os.environ["PYTHONPATH"]]
                                                                      if os.environ.get("PYTHONPATH") else [])))
    proc = subprocess.run([sys.executable, *args], capture_output=True, env=env, cwd=ROOT)
    if proc.returncode != 0:
        raise SystemExit(f"{args}: exit {proc.returncode}: {proc.stderr.decode()[-500:]}")
    return proc


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15, help="processes started per command")
    args = ap.parse_args(argv)
    cmds = {
        "version": lambda: process("-c", CLI, "--version"),
        "numpy": lambda: process("-c", "import numpy"),
        "modes": lambda: process("-c", CLI, "modes", "paper:iv", "--json"),
        "scipy": lambda: process("-c", "import numpy, scipy.linalg"),
    }
    t = {k: min(v) for k, v in interleaved(cmds, rounds=args.rounds, warmup=1).items()}
    r = t["version"] / t["numpy"]
    print(bench_line("cli_version_startup", 1e3 * t["version"], "ms", 1e3 * t["numpy"], r,
                     "vibmodel --version <= 1.0x python -c 'import numpy' (min of interleaved runs)", r <= 1.0))
    r = t["modes"] / t["scipy"]
    print(bench_line("cli_modes_startup", 1e3 * t["modes"], "ms", 1e3 * t["scipy"], r,
                     "vibmodel modes paper:iv --json <= 1.5x python -c 'import numpy, scipy.linalg' "
                     "(min of interleaved runs)", r <= 1.5))


if __name__ == "__main__":
    main()
