"""Reading platform files: the one TOML parser's outcomes (deep nesting, overflowing floats,
date-times), the UTF-8 decoding and the bounded, chunked read of ``read_input_file``."""
from __future__ import annotations

import codecs
import os
import subprocess
import sys
import textwrap

import pytest

import vibmodel
from vibmodel import config
from vibmodel.config import reading
from vibmodel.errors import InputError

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
                print("refused", str(exc).splitlines()[0][:100])
    if stack:
        threading.stack_size(stack)
        t = threading.Thread(target=run)
        t.start()
        t.join()
    else:
        run()
""")


@pytest.mark.parametrize(("depth", "stack"), [(100_000, 0), (1_000_000, 0), (2_000, 256 * 2**10), (60, 0)])
def test_deep_nesting_is_refused_never_a_crash(depth, stack):
    """Arrays and inline tables nested up to a million levels, in the main thread and in a thread of
    256 KiB of stack: each text is refused with one InputError line, the process ends normally."""
    run = subprocess.run([sys.executable, "-c", _DEEP, str(depth), str(stack)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.count("refused") == 4, run.stdout
    if depth > 100:     # too deep for the parser: a syntax error, not the validator's complaint
        assert run.stdout.count("not valid TOML") == 4, run.stdout


def test_a_100k_deep_array_is_exit_2_with_one_line(tmp_path):
    """The command line: exit status 2 and one line naming the file and the nesting."""
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * 100_000 + "]" * 100_000)
    run = subprocess.run([sys.executable, "-m", "vibmodel.cli", "modes", str(path)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 2 and run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "deep.toml" in lines[0] and "not valid TOML" in lines[0], run.stderr
    assert "recurs" in lines[0], lines[0]      # the parser says why: its recursion depth


@pytest.mark.parametrize("value", ["1e400", "-1e400", "1979-05-27T07:32:00Z", "1979-05-27T00:32:00-07:00", "nan"])
def test_every_number_replaced_by_a_non_number_is_refused(value):
    """Every number of the hexapod's file replaced by an overflowing float, a date-time or NaN: an
    InputError (a syntax error or the field named), never another exception nor a platform."""
    text = vibmodel.dumps(vibmodel.hexapod_platform())
    starts = [i for i in range(len(text) - 1) if text[i] in "= [," and (text[i + 1].isdigit() or text[i + 1] == "-")]
    assert len(starts) > 150          # every number of the file (171)
    for i in starts[::3]:
        j = i + 2
        while j < len(text) and text[j] not in ",]\n ":
            j += 1
        with pytest.raises(InputError):
            vibmodel.loads(text[:i + 1] + value + text[j:])


def test_a_lone_surrogate_is_a_toml_error():
    with pytest.raises(InputError, match="not valid TOML"):
        vibmodel.loads('schema = "\ud800"')


def test_read_input_file_reads_once_and_still_sees_growth(tmp_path, monkeypatch):
    """One ``read`` for a file that is as large as ``fstat`` said; a file that grew after ``fstat``
    (announced size smaller than the content) or shrank is still read to its end."""
    path = tmp_path / "p.toml"
    text = config.dumps(vibmodel.hexapod_platform()).encode()
    path.write_bytes(text)
    calls = []
    real_read = os.read
    monkeypatch.setattr(os, "read", lambda fd, n: calls.append(n) or real_read(fd, n))
    assert config.read_input_file(path) == text and len(calls) == 1
    big = text * 3                                  # 3 x 4.5 KB: more than one chunk of the announced size
    path.write_bytes(big)
    for announced in (10, len(text), len(big) + 1000):
        fd = os.open(path, os.O_RDONLY)
        try:
            assert reading.read_at_most(fd, announced, config.MAX_FILE_BYTES) == big, announced
        finally:
            os.close(fd)
    fd = os.open(path, os.O_RDONLY)
    try:
        assert len(reading.read_at_most(fd, 10, 5000)) == 5001      # the limit still stops it (+1 to see it)
    finally:
        os.close(fd)


@pytest.mark.parametrize("data", [b"", b"abc", codecs.BOM_UTF8, codecs.BOM_UTF8 + b"abc", codecs.BOM_UTF8 * 2 + b"a",
                                  b"\xef\xbb", b"ab\xffc", codecs.BOM_UTF8 + b"ab\xff", "é€".encode(), b"\xc3",
                                  codecs.BOM_UTF8 + "é".encode()[:1]])
def test_load_decodes_as_the_utf_8_sig_codec(tmp_path, data, monkeypatch):
    """``load`` decodes as ``bytes.decode("utf-8-sig")`` does: the same text, or the same byte offset
    named in the error."""
    path = tmp_path / "p.toml"
    path.write_bytes(data)
    try:
        expected = ("text", data.decode("utf-8-sig"))
    except UnicodeDecodeError as exc:
        expected = ("error", f"not a UTF-8 text file (byte {exc.start})")
    seen: list = []
    monkeypatch.setattr(reading, "loads", lambda text: seen.append(text))
    try:
        config.load(path)
        got = ("text", seen[0])
    except InputError as exc:
        got = ("error", exc.message)
    assert got == expected
