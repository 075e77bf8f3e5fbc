"""Long fuzz run of the CLI on mutated platform files; prints the count per outcome class.

    python benchmarks/fuzz_cli.py [--files N] [--seed S] [--subprocess K] [--show F]
    python benchmarks/fuzz_cli.py --options N [--seed S] [--subprocess K]     # the option fuzzer
    python benchmarks/fuzz_cli.py --verdict N [--seed S]                      # the commands' agreement

With ``--verdict N`` it runs the agreement fuzzer of tests/fuzz_verdict.py: N hostile-but-loadable
platform files (far chains and platforms, stiffness ratios, body scales, densities, joint springs)
through modes, static, response and report (its long computation stubbed), each file's outcome one of
ok (all succeed, results consistent), refused (all exit 2 with the same field-named line) or mechanism.

With ``--options N`` it runs the option fuzzer of tests/fuzz_options.py instead (every option and the
FILE argument of every sub-command, hostile values and paths; N runs in-process, K in fresh
interpreters under a 2 GiB address-space limit; allowed classes ok, error-option, error-field).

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

# The packages first, then the test helpers: tests/fmu (a folder of FMU tests, no __init__.py) would
# otherwise be imported as the namespace package `fmu` whenever the real one is found only through an
# editable install's finder (`pip install -e`, as CI does): every in-process export then failed with
# "internal error: AttributeError: module 'fmu' has no attribute 'export'".
import fmu  # noqa: E402,F401
import vibmodel  # noqa: E402,F401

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
    ap.add_argument("--options", type=int, default=0, help="run the option fuzzer with this many runs instead")
    ap.add_argument("--verdict", type=int, default=0, help="run the agreement fuzzer with this many files instead")
    a = ap.parse_args(argv)
    if a.verdict:
        return fuzz_verdict_campaign(a.verdict, a.seed, a.show)
    if a.options:
        return fuzz_options_campaign(a.options, a.seed, a.subprocess, a.show)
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


def fuzz_options_campaign(n: int, seed: int, n_sub: int, show: int) -> int:
    """The option fuzzer (tests/fuzz_options.py): ``n`` runs in-process and ``n_sub`` in subprocesses."""
    from pathlib import Path

    import fuzz_options as fo
    rng = random.Random(seed)
    counts: Counter = Counter()
    bad: list = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vibmodel-fuzz-options-") as tmp:
        folder = Path(tmp)
        fmu = fo.small_fmu(folder)
        for i, (c, o, argv_i) in enumerate(fo.cases(rng, n + n_sub, folder, fmu)):
            r = fo.run_in_process(c, o, argv_i, folder) if i < n else fo.run_subprocess(o, argv_i, folder)
            counts[r.cls] += 1
            if r.cls not in fo.ALLOWED and len(bad) < show * 10:
                bad.append(r)
    dt = time.perf_counter() - t0
    print("FUZZ options " + ", ".join(f"{k}={v}" for k, v in sorted(counts.items())) + f"  ({sum(counts.values())} "
          f"runs, {dt:.0f} s, seed {seed})")
    for r in bad:
        print(f"--- {r.cls}: {' '.join(x[:80] for x in r.argv)} -> {r.status}\nstderr: {r.err[:400]}")
    total = sum(counts.values())
    nbad = sum(v for k, v in counts.items() if k not in fo.ALLOWED)
    print(f'BENCH name=fuzz_options_disallowed value={nbad:.1f} unit=runs baseline={total:.1f} '
          f'ratio={nbad / max(1, total):.6f} goal="0 runs outside ok/error-option/error-field" '
          f'pass={"yes" if nbad == 0 else "no"}')
    return 0 if nbad == 0 else 1


def fuzz_verdict_campaign(n: int, seed: int, show: int) -> int:
    """The agreement fuzzer (tests/fuzz_verdict.py) on ``n`` seeded files."""
    from pathlib import Path

    import fuzz_verdict as fv
    counts: Counter = Counter()
    bad: list = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vibmodel-fuzz-verdict-") as tmp:
        for desc, doc in fv.fuzz_documents(random.Random(seed), n):
            if not fv.loadable(doc):
                counts["not-loadable"] += 1
                continue
            cls, runs, problems = fv.agreement(doc, Path(tmp))
            counts[cls] += 1
            if cls not in fv.ALLOWED and len(bad) < show * 10:
                bad.append((desc, cls, problems, [(r.command, r.status, r.err[:300]) for r in runs]))
    dt = time.perf_counter() - t0
    print("FUZZ verdict " + ", ".join(f"{k}={v}" for k, v in sorted(counts.items())) + f"  ({sum(counts.values())} "
          f"files, {dt:.0f} s, seed {seed})")
    for b in bad:
        print("---", *b)
    total = sum(counts.values())
    nbad = sum(v for k, v in counts.items() if k not in fv.ALLOWED | {"not-loadable"})
    print(f'BENCH name=fuzz_verdict_disallowed value={nbad:.1f} unit=files baseline={total:.1f} '
          f'ratio={nbad / max(1, total):.6f} goal="0 files outside ok/refused/mechanism" '
          f'pass={"yes" if nbad == 0 else "no"}')
    return 0 if nbad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
