"""Long fuzz run of the CLI on mutated platform files; prints the count per outcome class.

    python benchmarks/fuzz_cli.py [--files N] [--seed S] [--subprocess K] [--show F]

Each file is a valid platform (paper, hexapod, offset centre of mass) with 1–3 random mutations
(hostile values, scaled numbers, deleted or unknown keys, broken connections, flipped rigid flags,
text-level corruption), run as ``vibmodel modes FILE --json`` or ``vibmodel static FILE --wrench …``
in this process; ``K`` more run in fresh interpreters. The mutators and the classifier are those of
the CI suite (tests/fuzz_platform.py). Allowed classes: ok, error-field, error-physics.

Output: one ``FUZZ`` line with the counts, up to ``F`` examples of each failure class, and the
benchmark line (value = number of runs outside the allowed classes, goal 0).
"""
from __future__ import annotations

import argparse
import os
import random
import sys
import tempfile
import time
from collections import Counter

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))

from fuzz_platform import (  # noqa: E402
    ALLOWED,
    RandomChooser,
    base_documents,
    command_for,
    mutated_file,
    run_in_process,
    run_subprocess,
)


def main(argv: list[str] | None = None) -> int:
    """Run the fuzz campaign; returns 0 when every outcome is in an allowed class."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--subprocess", type=int, default=200)
    ap.add_argument("--show", type=int, default=3)
    ap.add_argument("--save", default=None, help="folder to keep the files of failing runs")
    a = ap.parse_args(argv)
    ch = RandomChooser(random.Random(a.seed))
    bases = base_documents()
    counts: Counter = Counter()
    examples: dict = {}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vibmodel-fuzz-") as tmp:
        path = os.path.join(tmp, "fuzz.toml")
        for i in range(a.files + a.subprocess):
            with open(path, "w", encoding="utf-8", errors="surrogatepass") as fh:
                fh.write(mutated_file(ch, bases))
            argv_i = command_for(ch, path)
            o = run_in_process(argv_i) if i < a.files else run_subprocess(argv_i)
            counts[o.cls] += 1
            if o.cls not in ALLOWED and len(examples.setdefault(o.cls, [])) < a.show:
                with open(path, encoding="utf-8", errors="replace") as fh:
                    text = fh.read()
                examples[o.cls].append((o, text[:1500]))
                if a.save:
                    os.makedirs(a.save, exist_ok=True)
                    with open(os.path.join(a.save, f"{o.cls}-{i}.toml"), "w", encoding="utf-8") as fh:
                        fh.write(text)
    dt = time.perf_counter() - t0
    print("FUZZ " + ", ".join(f"{k}={v}" for k, v in sorted(counts.items())) + f"  ({sum(counts.values())} runs, "
          f"{dt:.0f} s, seed {a.seed})")
    for cls, exs in examples.items():
        for o, text in exs:
            print(f"--- {cls}: {' '.join(o.argv)} -> {o.status}\nstderr: {o.err[:400]}\nstdout: {o.out[:200]}\n{text}")
    bad = sum(v for k, v in counts.items() if k not in ALLOWED)
    print(f'BENCH name=fuzz_cli_disallowed value={bad:.1f} unit=runs baseline={sum(counts.values()):.1f} '
          f'ratio={bad / max(1, sum(counts.values())):.6f} goal="0 runs outside ok/error-field/error-physics" '
          f'pass={"yes" if bad == 0 else "no"}')
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
