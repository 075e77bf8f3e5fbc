"""The two TOML parsers of ``vibmodel.config.parse_toml`` against ``rtoml`` alone (the parser every
earlier release used, the independent truth here).

``toml-rs`` reads a text whose bracket count bounds its nesting within the calling thread's stack;
everything else, and every text it refuses, goes to ``rtoml``. The change is correct when it never
changes an outcome: for every text, ``vibmodel.loads`` raises the same error (type, field, message)
as ``from_dict(rtoml.loads(text))`` — ``rtoml``'s own parse errors included — or builds the same
platform, to the bit; and no text crashes the process, however deeply nested, in the main thread or
in a thread with a small stack.
"""
from __future__ import annotations

import datetime
import math
import random
import subprocess
import sys
import textwrap
import threading

import pytest
import rtoml
from fuzz_platform import RandomChooser, _mutate_text, base_documents, mutated_file

import vibmodel
from vibmodel import config
from vibmodel.errors import InputError

N_TEXTS = 6000

#: TOML corner cases: dates and times with and without offsets, special and overflowing floats,
#: integer limits and bases, TOML 1.1 escapes, trailing commas and newlines in inline tables,
#: duplicate and dotted keys, table redefinitions, control characters, line endings
CORNERS = (
    "a = 1979-05-27T07:32:00Z", "a = 1979-05-27T00:32:00.999999-07:00", "a = 1979-05-27", "a = 07:32:00", "a = 07:32",
    "a = 1979-05-27 07:32:00", "a = 1979-05-27T07:32:00.123456789", "a = 1979-05-27t07:32:00z", "a = 24:00:00",
    "a = 1979-02-30", "a = 1979-05-27T07:32:60Z", "a = inf", "a = -inf", "a = -nan", "a = +nan", "a = 1e400",
    "a = -1e400", "a = 1e-400", "a = 0.1e-324", "a = -0.0", "a = +0.0", "a = 1.", "a = .1", "a = 1e", "a = 1E+2",
    "a = 1e1_0", "a = 1_e10", "a = 3.14159265358979323846264338", "a = 9223372036854775807", "a = 9223372036854775808",
    "a = -9223372036854775808", "a = 0x7fffffffffffffff", "a = 0o777", "a = 0b101", "a = 1_000", "a = 1__0", "a = 01",
    'a = "\\e"', 'a = "\\x41"', 'a = "\\u00e9"', 'a = "\\U0001F600"', 'a = "\\ud800"', "a = {b = 1,}", "a = {\nb = 1}",
    "a = [1,]", "a = [1,,]", "a = 1\na = 2", "a.b = 1\na.c = 2", "[a]\n[a]", "[a]\nb=1\n[a.c]\nd=1", 'a = """\nx"""',
    "a = '''x'''", 'a = "x\ny"', "a = true", "a = True", '"a b" = 1', "'x' = 2", "a = [[1],[2.0]]", "a = [1, 2.0]",
    'a = [1, "x"]', "[[a]]\n[a]", "a = [{}]\n[[a]]", "a = 1 # c\x00", 'a = "\x00"', 'a = "\x7f"', 'a = "\x1f"',
    "\ufeffa = 1", "a = 1\r\n", "a = 1\r", "x = {a.b = 1, a.c = 2}", "x = {a = 1, a = 2}", "x.y = 1\n[x]\nz = 2",
    "[x]\ny = 1\n[x.y]", "a = 1\n[b]\nc = {d = [1, {e = 2}]}", "", " ", "\n", "=", "[", "]]", "a = [" * 5,
)


def _outcome(fn, text: str) -> tuple:
    """``("error", type, field, message)`` or ``("platform", repr)`` of ``fn(text)``."""
    try:
        platform = fn(text)
    except InputError as exc:
        return ("error", type(exc).__name__, exc.path, str(exc))
    return ("platform", repr(platform))


def _rtoml_alone(text: str):
    """What ``vibmodel.loads`` did before ``toml-rs``: ``rtoml`` parses, ``from_dict`` validates."""
    try:
        doc = rtoml.loads(text)
    except rtoml.TomlParsingError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError("", f"not valid TOML: {first[:2 * config.QUOTE_LIMIT]}") from None
    return config.from_dict(doc)


def _texts(n: int, seed: int) -> list[str]:
    """Platform files in both layouts (``vibmodel.dumps``' inline tables, ``rtoml.dumps``' tables of
    arrays), valid and mutated at the document and the character level, and the corner cases."""
    rng = random.Random(seed)
    ch = RandomChooser(rng)
    bases = base_documents()
    canonical = [vibmodel.dumps(config.from_dict(b)) for b in bases]
    texts = list(canonical) + list(CORNERS)
    while len(texts) < n:
        text = mutated_file(ch, bases) if rng.random() < 0.5 else rng.choice(canonical)
        for _ in range(rng.randint(0, 3)):
            text = _mutate_text(text, ch)
        texts.append(text)
    return texts


def _read_by_toml_rs(text: str) -> bool:
    try:
        return not config.parse_toml(text)[1]
    except InputError:                   # refused by both
        return False


def _same_document(a, b) -> bool:
    """Equal TOML documents to the bit: the same types, keys in the same order, floats with the same
    bits (NaN with the same sign)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same_document(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(map(_same_document, a, b))
    if isinstance(a, float):
        return a.hex() == b.hex() if not math.isnan(a) else math.copysign(1.0, a) == math.copysign(1.0, b)
    return bool(a == b)


def test_every_outcome_is_rtoml_s():
    texts = _texts(N_TEXTS, 14)
    by_toml_rs = 0
    for text in texts:
        assert _outcome(vibmodel.loads, text) == _outcome(_rtoml_alone, text), text[:400]
        by_toml_rs += _read_by_toml_rs(text)
    # the fast parser did read most of them (else this test would compare rtoml with itself)
    assert by_toml_rs > 0.3 * len(texts)


def test_documents_equal_rtoml_s_except_the_documented_two():
    """Wherever both parsers accept a text, the documents are equal to the bit, except an overflowing
    float (``toml-rs``: an infinity, ``rtoml``: an error) and a date-time with an offset (another
    ``tzinfo`` class) — the two cases :func:`vibmodel.config.loads` sends back to ``rtoml``."""
    differ = 0
    for text in _texts(N_TEXTS, 15):
        if not _read_by_toml_rs(text):
            continue
        doc = config.parse_toml(text)[0]
        try:
            ref = rtoml.loads(text)
        except rtoml.TomlParsingError as exc:
            assert "overflowed" in str(exc), (text[:300], str(exc))
            differ += 1
            continue
        if not _same_document(doc, ref):
            assert "datetime" in repr(doc), text[:300]
            differ += 1
    assert differ > 0          # the generator does make overflowing floats: the two cases are exercised


@pytest.mark.parametrize("value", ["1e400", "-1e400", "1979-05-27T07:32:00Z", "1979-05-27T00:32:00-07:00"])
def test_each_field_refuses_what_toml_rs_reads_differently(value):
    """Every number of the hexapod's file replaced by an overflowing float or a date-time with an
    offset: the error is ``rtoml``'s (no platform field accepts an infinity nor a date-time)."""
    text = vibmodel.dumps(vibmodel.hexapod_platform())
    starts = [i for i in range(len(text) - 1) if text[i] in "= [," and (text[i + 1].isdigit() or text[i + 1] == "-")]
    assert len(starts) > 150          # every number of the file (171)
    for i in starts:
        j = i + 2
        while j < len(text) and text[j] not in ",]\n ":
            j += 1
        mutated = text[:i + 1] + value + text[j:]
        assert _outcome(vibmodel.loads, mutated) == _outcome(_rtoml_alone, mutated)


def test_the_usual_file_is_read_by_toml_rs_in_the_main_thread():
    text = vibmodel.dumps(vibmodel.hexapod_platform())
    doc, by_rtoml = config.parse_toml(text)
    assert not by_rtoml
    assert _same_document(doc, rtoml.loads(text))


def _in_thread(fn, stack: int):
    out = {}
    threading.stack_size(stack)
    try:
        t = threading.Thread(target=lambda: out.update(value=fn()))
        t.start()
        t.join()
    finally:
        threading.stack_size(0)
    return out["value"]


def test_a_thread_other_than_the_main_one_reads_with_rtoml():
    """Its stack size is not known (``threading.stack_size`` tells that of the threads started after it
    was set), whatever was set: a large size set after the thread started must not let ``toml-rs`` in."""
    text = vibmodel.dumps(vibmodel.hexapod_platform())
    assert _in_thread(lambda: config.parse_toml(text)[1], 256 * 2**10)
    assert _in_thread(lambda: config.parse_toml(text)[1], 64 * 2**20)
    out: list = []
    started = threading.Event()

    def late():
        started.wait()
        out.append(config.parse_toml(text)[1])
    t = threading.Thread(target=late)      # the platform's default stack
    t.start()
    threading.stack_size(64 * 2**20)        # set after the thread started: says nothing of its stack
    try:
        started.set()
        t.join()
    finally:
        threading.stack_size(0)
    assert out == [True]


_DEEP = textwrap.dedent("""
    import sys, threading, vibmodel
    from vibmodel.errors import InputError
    depth, stack = int(sys.argv[1]), int(sys.argv[2])
    texts = ["a = " + "[" * depth + "]" * depth, "a = " + "{b = " * depth + "1" + "}" * depth,
             "a = " + "[{b = " * depth + "1" + "}]" * depth, "[[chains]]\\nbars = " + "[" * depth]
    def run():
        for text in texts:
            try:
                vibmodel.loads(text)
            except InputError as exc:
                print("refused", str(exc)[:60])
    if stack:
        threading.stack_size(stack)
        t = threading.Thread(target=run)
        t.start()
        t.join()
    else:
        run()
""")


@pytest.mark.parametrize(("depth", "stack"), [(100_000, 0), (1_000_000, 0), (60, 0), (2_000, 256 * 2**10),
                                              (200, 256 * 2**10), (20_000, 8 * 2**20)])
def test_deep_nesting_is_refused_never_a_crash(depth, stack):
    """``toml-rs`` overflows a 256 KiB stack at ~160 levels and the default 8 MiB one at ~7,000; the
    bracket-count bound keeps it from such texts, which ``rtoml`` refuses."""
    run = subprocess.run([sys.executable, "-c", _DEEP, str(depth), str(stack)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.count("refused") == 4, run.stdout


def test_a_datetime_with_an_offset_reads_as_before():
    """The one value class the two parsers give differently, seen through ``parse_toml`` itself."""
    doc, by_rtoml = config.parse_toml("a = 1979-05-27T07:32:00Z")
    assert not by_rtoml and doc["a"] == datetime.datetime(1979, 5, 27, 7, 32, tzinfo=datetime.UTC)


@pytest.mark.parametrize("text", ["", "a = 1", "[[chains]]\nx = {a = [1, {b = 2}]}", "é[€{𝄞[", "[\ud800{\udfff]", "\u5b00[\u7b7b\u015b",
                                  "[" * 5000 + "{" * 3000, "\x00[\x7f{\x80\xff" * 7])
def test_openings_are_the_bracket_and_brace_count(text):
    """The one-pass count of ``[`` and ``{`` that bounds the nesting equals ``str.count``'s, whatever
    the characters around them (non-ASCII, lone surrogates, control characters)."""
    assert config._openings(text) == text.count("[") + text.count("{")
    assert config._openings(vibmodel.dumps(vibmodel.hexapod_platform())) == 124
