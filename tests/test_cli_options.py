"""Hostile options and output paths (issue 24, items 1 and 3): the examples of the issue, each failing
before (exit 1, an unnamed message, or out of memory) and now exit 2 with one line naming the option;
and every writing command's output through the one output module, vibmodel.io.

The runs are in-process (``vibmodel.cli.main``) except where a signal or an address-space limit is
needed. Independent truth: the permission bits and file kinds are read back with ``os.stat``.
"""
from __future__ import annotations

import os
import signal
import socket
import stat
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from vibmodel.cli import main
from vibmodel.commands.common import MAX_SAMPLES, check_implied
from vibmodel.errors import InputError
from vibmodel.io import atomic_write_bytes, clean_leftovers

ROOT = Path(__file__).resolve().parents[1]


def run(argv, capsys):
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def assert_names(status, out, err, option):
    assert status == 2, (status, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and out == "", err
    assert option in lines[0] and "internal error" not in lines[0], lines[0]


@pytest.fixture(scope="module")
def small_fmu(tmp_path_factory):
    path = tmp_path_factory.mktemp("fmu") / "p.fmu"
    assert main(["fmu", "paper:1", "-o", str(path), "--inputs", "paper-points"]) == 0
    return str(path)


#: the issue's examples (argv, option named); {fmu} an FMU, {tmp} the test's folder
EXAMPLES = [
    (["response", "paper:iv", "--damping", "1e308"], "--damping"),
    (["fmu", "paper:iv", "-o", "{tmp}/x.fmu", "--damping", "1e308"], "--damping"),
    (["report", "paper:iv", "-o", "{tmp}/r.html", "--beat-window", "1e308"], "--beat-window"),
    (["simulate", "{fmu}", "--loads", "paper:1", "--step", "1e-300", "-o", "{tmp}/o.csv"], "--step"),
    (["simulate", "{fmu}", "--loads", "paper:1", "--t-end", "1e308", "-o", "{tmp}/o.csv"], "--t-end"),
    (["report", "paper:iv", "-o", "{tmp}/r.html", "--beat-window", "1e12"], "--beat-window"),
    # within the option's range, but too many samples for the model: refused before any allocation
    (["report", "paper:iv", "-o", "{tmp}/r.html", "--beat-window", "1e5"], "--beat-window"),
    (["simulate", "{fmu}", "--loads", "paper:1", "--t-end", "1e6", "--step", "1e-3", "-o", "{tmp}/o.csv"], "--step"),
    (["sweep", "paper:i", "--param", "body.mass", "--values", "1:2:1e12", "-o", "{tmp}/sw"], "--values"),
    (["response", "paper:1", "--points", "9" * 5000], "--points"),
    (["static", "paper:i", "--wrench", "nan,0,0,0,0,0"], "--wrench"),
    (["paper-config", "--E", "2e11,-1,2e11"], "--E"),
    (["damp", "paper:iv", "-o", "{tmp}/d", "--order", "1e999"], "--order"),
    (["sweep", "paper:i", "--param", "body.mass", "--values", "1:2:3", "--scheduler", "nowhere", "-o", "{tmp}/s"],
     "--scheduler"),
]


@pytest.mark.parametrize("argv, option", EXAMPLES, ids=[" ".join(a[:1] + [a[-1][:12]]) for a, _ in EXAMPLES])
def test_issue_examples_exit_2_naming_the_option(argv, option, tmp_path, small_fmu, capsys):
    t0 = time.perf_counter()
    status, out, err = run([a.replace("{tmp}", str(tmp_path)).replace("{fmu}", small_fmu) for a in argv], capsys)
    assert_names(status, out, err, option)
    assert time.perf_counter() - t0 < 15          # refused up front, not after the work


def test_report_beat_window_refused_under_2_gib():
    """`report --beat-window 1e12` died out of memory: now refused in a process limited to 2 GiB."""
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (2**31, 2**31)); "
            "from vibmodel.cli import main; sys.exit(main(['report', 'paper:iv', '-o', '/dev/null', "
            "'--beat-window', '5e5']))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=env)
    assert_names(proc.returncode, proc.stdout, proc.stderr, "--beat-window")


def test_implied_limit_is_a_bound_not_a_guess():
    check_implied("--step", MAX_SAMPLES, MAX_SAMPLES, "samples")            # the limit itself is accepted
    for n in (MAX_SAMPLES * (1 + 1e-15) + 1, float("inf"), float("nan")):
        with pytest.raises(InputError, match=r"^--step: "):
            check_implied("--step", n, MAX_SAMPLES, "samples")


def test_negative_zero_and_range_ends(tmp_path, capsys):
    """-0 is 0 (a valid damping ratio, and an invalid end time); the ends of a closed range are accepted."""
    status, out, _ = run(["response", "paper:1", "--points", "11", "--t-end", "0.01", "--damping", "-0", "--json"],
                         capsys)
    assert status == 0 and '"t"' in out
    assert_names(*run(["response", "paper:1", "--t-end", "-0"], capsys), "--t-end")
    assert run(["paper-config", "--l", "1e3", "-o", str(tmp_path / "p.toml")], capsys)[0] == 0
    assert_names(*run(["paper-config", "--l", "1000.0000001", "-o", str(tmp_path / "p.toml")], capsys), "--l")


# ------------------------------------------------------------------------------------------------ paths
#: every writing command with a cheap invocation; {out} is replaced by the hostile target
WRITERS = [
    ["paper-config", "-o", "{out}"],
    ["fmu", "paper:i", "-o", "{out}"],
    ["response", "paper:1", "--points", "11", "--t-end", "0.01", "-o", "{out}"],
]


@pytest.mark.parametrize("argv", WRITERS, ids=[a[0] for a in WRITERS])
def test_symlink_loop_socket_directory_named(argv, tmp_path, capsys):
    os.symlink("loop", tmp_path / "loop")
    (tmp_path / "adir").mkdir()
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(tmp_path / "sock"))
    s.close()
    (tmp_path / "afile").write_text("x")
    for target in ("loop", "loop/x.fmu", "adir", "sock", "afile/x.fmu"):
        status, out, err = run([a.replace("{out}", str(tmp_path / target)) for a in argv], capsys)
        assert_names(status, out, err, "-o/--output")


@pytest.mark.parametrize("argv", WRITERS, ids=[a[0] for a in WRITERS])
def test_existing_0600_file_keeps_its_bits(argv, tmp_path, capsys):
    target = tmp_path / ("t.fmu" if argv[0] == "fmu" else "t.out")
    target.write_bytes(b"old")
    os.chmod(target, 0o600)
    status, _, err = run([a.replace("{out}", str(target)) for a in argv], capsys)
    assert status == 0, err
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o600 and target.read_bytes() != b"old"


def test_fmu_to_dev_null_and_fifo(tmp_path, capsys):
    """A device is written directly (docs/robustness.md); a FIFO too when read, refused when nobody reads."""
    status, out, err = run(["fmu", "paper:i", "-o", "/dev/null"], capsys)
    assert status == 0 and os.path.exists("/dev/null") and stat.S_ISCHR(os.stat("/dev/null").st_mode), err
    fifo = tmp_path / "pipe.fmu"
    os.mkfifo(fifo)
    assert_names(*run(["fmu", "paper:i", "-o", str(fifo)], capsys), "-o/--output")
    reader = subprocess.Popen([sys.executable, "-c", f"import sys; sys.stdout.write(str(len(open({str(fifo)!r}, "
                                                     "'rb').read())))"], stdout=subprocess.PIPE, text=True)
    time.sleep(0.5)                         # the reader has the FIFO open before the write
    status, _, err = run(["fmu", "paper:i", "-o", str(fifo)], capsys)
    got = int(reader.communicate(timeout=60)[0])
    assert status == 0 and got > 100_000 and stat.S_ISFIFO(os.stat(fifo).st_mode), err


def test_leftover_of_a_killed_write_is_cleaned_by_the_next_write(tmp_path):
    """A writer killed with SIGKILL mid-write leaves `.NAME.<hex>.part`; the next write to that target
    removes it, and spares the `.part` of a living writer."""
    target = tmp_path / "p.fmu"
    code = ("import sys, time; from vibmodel.io import atomic_writer\n"
            f"with atomic_writer({str(target)!r}) as fh:\n"
            "    fh.write(b'partial'); fh.flush(); print('writing', flush=True); time.sleep(60)\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env)
             for _ in range(2)]
    for p in procs:
        assert p.stdout.readline().strip() == "writing"
    parts = sorted(tmp_path.glob(".p.fmu.*.part"))
    assert len(parts) == 2
    procs[0].send_signal(signal.SIGKILL)
    procs[0].wait()
    assert len(list(tmp_path.glob(".p.fmu.*.part"))) == 2       # SIGKILL: no clean-up could run
    atomic_write_bytes(target, b"new")                          # the next write to the target
    left = list(tmp_path.glob(".p.fmu.*.part"))
    assert len(left) == 1 and target.read_bytes() == b"new"     # the dead writer's leftover is gone
    assert clean_leftovers(target) == []                        # the living writer's is kept
    procs[1].send_signal(signal.SIGKILL)
    procs[1].wait()
    assert clean_leftovers(target) == left and not left[0].exists()


def test_leftover_that_is_a_symlink_is_never_followed(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep")
    os.symlink(victim, tmp_path / ".p.fmu.0123456789ab.part")
    atomic_write_bytes(tmp_path / "p.fmu", b"x")
    assert victim.read_text() == "keep"


def test_fmu_kill_leaves_nothing_beside_the_target(tmp_path):
    """`vibmodel fmu` killed with SIGKILL at any moment leaves at most a `.part` that the next export cleans."""
    target = tmp_path / "k.fmu"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    for delay in (0.3, 0.8, 1.5):
        p = subprocess.Popen([sys.executable, "-m", "vibmodel.cli", "fmu", "paper:i", "-o", str(target)], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.wait()
    assert main(["fmu", "paper:i", "-o", str(target)]) == 0
    assert sorted(x.name for x in tmp_path.iterdir()) == ["k.fmu"] and zipfile.is_zipfile(target)
