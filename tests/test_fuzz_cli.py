"""Fuzz suite (issue 13, item 6): hypothesis-driven mutations of platform files through the CLI and
the API. Only {exit 0 + finite consistent JSON, exit 2 + one line naming a field (or a mechanism)}
may come out; the counts per outcome class are printed (``pytest -s``) for the record.

Budget: ~3,000 mutated files in-process (CLI ``main()``), 400 through the API, 40 in subprocesses —
about a minute on one core. ``VIBMODEL_FUZZ_EXAMPLES`` scales the in-process count.

The option fuzzer (issue 24, tests/fuzz_options.py): every option of every sub-command with hostile values
and hostile output paths, seeded; 300 runs in-process (~25 s) and 8 in fresh interpreters under a 2 GiB
address-space limit. ``VIBMODEL_FUZZ_OPTIONS`` scales the in-process count; benchmarks/fuzz_cli.py
``--options N`` runs more.
"""
from __future__ import annotations

import os
import random
from collections import Counter

import fuzz_options
import pytest
from fuzz_platform import (
    ALLOWED,
    HypothesisChooser,
    base_documents,
    command_for,
    mutated_file,
    run_api,
    run_in_process,
    run_subprocess,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

N_CLI = int(os.environ.get("VIBMODEL_FUZZ_EXAMPLES", "3000"))
N_OPTIONS = int(os.environ.get("VIBMODEL_FUZZ_OPTIONS", "300"))
BASES = base_documents()
COMMON = dict(deadline=None, database=None, derandomize=True, print_blob=True,
              suppress_health_check=list(HealthCheck))


def _report(name, counts):
    print(f"\nFUZZ {name}: " + ", ".join(f"{k}={v}" for k, v in sorted(counts.items())))


def test_fuzz_cli_in_process(tmp_path, capfd):
    """≥ 2,000 mutated platform files through ``vibmodel modes/static`` (in-process ``main()``, with
    file-descriptor capture so C-level prints count): zero outcomes outside the allowed classes."""
    counts: Counter = Counter()
    path = str(tmp_path / "fuzz.toml")
    failures = []

    @settings(max_examples=N_CLI, **COMMON)
    @given(st.data())
    def one(data):
        ch = HypothesisChooser(data)
        with open(path, "w", encoding="utf-8", errors="surrogatepass") as fh:
            fh.write(mutated_file(ch, BASES))
        capfd.readouterr()
        o = run_in_process(command_for(ch, path), read_fd=capfd.readouterr)
        counts[o.cls] += 1
        if o.cls not in ALLOWED:
            failures.append(o)
        assert o.cls in ALLOWED, (o.cls, o.argv, o.status, o.out[:300], o.err[:300], open(path).read()[:2000])

    one()
    with capfd.disabled():
        _report("cli-in-process", counts)
    assert sum(counts.values()) >= min(N_CLI, 2000)
    assert counts["ok"] > N_CLI // 20 and counts["error-field"] > N_CLI // 5     # the mutations reach both sides


def test_fuzz_new_fields(tmp_path):
    """The fields of this round (density, joint stiffness and damping as a number, a list and a 6×6 flexure
    matrix, strut_order, flexure joints): 500 seeded mutations of the two documents holding them through
    modes/static/response; only the allowed classes, and hostile values reached every one of those fields
    (each is named by some refusal)."""
    import random

    from fuzz_platform import RandomChooser, new_field_documents
    ch = RandomChooser(random.Random(25))
    docs = new_field_documents()
    counts: Counter = Counter()
    named: set = set()
    path = str(tmp_path / "f.toml")
    for _ in range(500):
        with open(path, "w", encoding="utf-8", errors="surrogatepass") as fh:
            fh.write(mutated_file(ch, docs))
        o = run_in_process(command_for(ch, path))
        counts[o.cls] += 1
        assert o.cls in ALLOWED, (o.cls, o.argv, o.status, o.err[:300], open(path).read()[:3000])
        if o.cls == "error-field":
            named |= {f for f in ("density", "stiffness", "damping", "strut_order", "type") if f"].{f}" in o.err
                      or f".{f}:" in o.err or o.err.split("error: ")[-1].startswith(f"{path}: {f}")}
    _report("new-fields", counts)
    assert named == {"density", "stiffness", "damping", "strut_order", "type"}, named
    assert counts["ok"] > 20


def test_fuzz_api(tmp_path):
    """The library path: ``loads → model → modes`` raises a VibmodelError or returns finite, consistent
    modes (no other exception type, no NaN, no uncounted zero)."""
    counts: Counter = Counter()

    @settings(max_examples=400, **COMMON)
    @given(st.data())
    def one(data):
        r = run_api(mutated_file(HypothesisChooser(data), BASES))
        counts[r] += 1
        assert r in ("ok", "error"), r

    one()
    _report("api", counts)


@pytest.mark.parametrize("chunk", range(2))
def test_fuzz_cli_subprocess_sample(tmp_path, chunk):
    """A smaller sample in fresh interpreters (real stdout/stderr, nothing in-process can hide)."""
    counts: Counter = Counter()

    @settings(max_examples=20, **COMMON)
    @given(st.data())
    def one(data):
        ch = HypothesisChooser(data)
        ch.integer(0, chunk)                 # different draws per chunk
        path = tmp_path / "f.toml"
        path.write_text(mutated_file(ch, BASES), encoding="utf-8", errors="surrogatepass")
        o = run_subprocess(command_for(ch, str(path)))
        counts[o.cls] += 1
        assert o.cls in ALLOWED, (o.cls, o.argv, o.status, o.out[:300], o.err[:300])

    one()
    _report(f"cli-subprocess[{chunk}]", counts)


def _option_failures(runs):
    return [(r.cls, r.argv, r.status, r.err[:300], r.out[:200]) for r in runs if r.cls not in fuzz_options.ALLOWED]


def test_fuzz_options_in_process(tmp_path):
    """Every option of every sub-command (read from the parser) with hostile values and paths: exit 2
    naming the option (or another field), or exit 0 with finite output; never exit 1, a traceback or a
    run over a minute. Seeded: the same runs every time."""
    fmu = fuzz_options.small_fmu(tmp_path)
    cases = fuzz_options.cases(random.Random(24), N_OPTIONS, tmp_path, fmu)
    runs = [fuzz_options.run_in_process(c, o, argv, tmp_path) for c, o, argv in cases]
    counts = Counter(r.cls for r in runs)
    _report("options-in-process", counts)
    assert _option_failures(runs) == []
    covered = {(c, o) for c, o, _ in cases}
    from vibmodel.commands import COMMANDS
    assert {c for c, _ in covered} == {c.name for c in COMMANDS}     # every command of the table reached
    assert counts["ok"] > N_OPTIONS // 20 and counts["error-option"] > N_OPTIONS // 2


def test_fuzz_options_subprocess_sample(tmp_path):
    """A sample in fresh interpreters under a 2 GiB address-space limit (memory bounded, nothing hidden)."""
    fmu = fuzz_options.small_fmu(tmp_path)
    cheap = ("paper-config", "hexapod-config", "modes", "static", "response", "simulate", "report")
    cases = fuzz_options.cases(random.Random(2024), 8, tmp_path, fmu, commands=cheap)
    runs = [fuzz_options.run_subprocess(o, argv, tmp_path) for c, o, argv in cases]
    _report("options-subprocess", Counter(r.cls for r in runs))
    assert _option_failures(runs) == []


def test_option_fuzzer_covers_a_command_missing_from_base(tmp_path, monkeypatch):
    """The hook for commands added later (calibrate, live-report parameters): a command of the table without
    an entry in fuzz_options.BASE is fuzzed on a base derived from its parser — here `frf` with its entry
    removed: a platform, and a value for each required option (--input, --output)."""
    monkeypatch.delitem(fuzz_options.BASE, "frf")
    args = fuzz_options.base_args("frf")
    assert args[0] == fuzz_options.DERIVED_FILE and {"--input", "--output"} <= set(args)
    fmu = fuzz_options.small_fmu(tmp_path)
    cases = fuzz_options.cases(random.Random(7), 40, tmp_path, fmu, commands=("frf",))
    assert {c for c, _, _ in cases} == {"frf"} and len({o for _, o, _ in cases}) == len(fuzz_options.options("frf"))
    runs = [fuzz_options.run_in_process(c, o, argv, tmp_path) for c, o, argv in cases]
    assert _option_failures(runs) == []
