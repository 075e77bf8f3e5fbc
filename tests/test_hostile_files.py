"""Hostile files (issue 13, items 2 and 3): input limits, regular files only, writes that respect
the filesystem (symlinks, devices, FIFOs, permissions, signals)."""
from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import pytest

import vibmodel
from vibmodel import config
from vibmodel.cli import main

PAPER = config.dumps(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01)))


def run(argv, capfd):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as e:
        rc = e.code
    out, err = capfd.readouterr()
    return rc, out, err


def one_line_error(rc, err, field):
    assert rc == 2, err[:300]
    lines = err.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], err[:300]


# ------------------------------------------------------------------ writes
def test_symlink_is_written_through(tmp_path, capfd):
    """DEFECT: `-o link` replaced the symlink by a file (its target untouched). Now the target gets
    the content (atomically, in the target's folder) and the link stays a link."""
    target_dir = tmp_path / "real"
    target_dir.mkdir()
    target = target_dir / "platform.toml"
    target.write_text("old\n")
    link = tmp_path / "link.toml"
    link.symlink_to(target)
    rc, out, err = run(["paper-config", "-o", link], capfd)
    assert rc == 0, err
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == PAPER
    assert sorted(p.name for p in target_dir.iterdir()) == ["platform.toml"]     # no temp left behind
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.toml", "real"]


def test_dangling_symlink_creates_its_target(tmp_path, capfd):
    target = tmp_path / "t.toml"
    link = tmp_path / "l.toml"
    link.symlink_to(target)
    rc, out, err = run(["paper-config", "-o", link], capfd)
    assert rc == 0 and link.is_symlink() and target.read_text() == PAPER


def test_fifo_stays_a_fifo(tmp_path, capfd):
    """DEFECT: as root, `-o /dev/null` turned the device node into a regular file. A FIFO (a
    device-like node we can create safely) is written directly and stays a FIFO."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    # the read end is open before the writer starts (a FIFO without a reader is refused, not waited on)
    rfd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    os.set_blocking(rfd, True)

    def read_all() -> None:
        chunks = []
        while True:
            try:
                b = os.read(rfd, 65536)
            except BlockingIOError:
                continue
            if not b and chunks:
                break
            if b:
                chunks.append(b)
        got.append(b"".join(chunks))

    reader = threading.Thread(target=read_all, daemon=True)
    reader.start()
    rc, out, err = run(["paper-config", "-o", fifo], capfd)
    reader.join(10)
    os.close(rfd)
    assert rc == 0, err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert got and got[0].decode() == PAPER
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]


def test_dev_null_is_classified_as_a_stream_read_only():
    """`-o /dev/null` must write to the device, never replace it. Checked without writing to the real
    /dev/null (a regressed writer run as root would turn it into a regular file for the whole machine):
    the writer classifies it as a stream, for which it opens the node for writing without creating,
    renaming or truncating anything (the FIFO test above exercises that path)."""
    from vibmodel import io
    before = os.stat("/dev/null")
    assert stat.S_ISCHR(before.st_mode)
    assert io._kind(Path("/dev/null")) == "stream"
    assert io.preflight_output("/dev/null") == Path("/dev/null")
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino


def test_directory_and_socket_refused(tmp_path, capfd):
    import socket
    rc, out, err = run(["paper-config", "-o", tmp_path], capfd)
    one_line_error(rc, err, "--output")
    sock_path = tmp_path / "s.sock"
    s = socket.socket(socket.AF_UNIX)
    try:
        s.bind(str(sock_path))
        rc, out, err = run(["paper-config", "-o", sock_path], capfd)
        one_line_error(rc, err, "--output")
        assert stat.S_ISSOCK(os.stat(sock_path).st_mode)
    finally:
        s.close()


def test_replace_keeps_permissions(tmp_path, capfd):
    out_file = tmp_path / "p.toml"
    out_file.write_text("x")
    os.chmod(out_file, 0o640)
    rc, out, err = run(["paper-config", "-o", out_file], capfd)
    assert rc == 0 and stat.S_IMODE(os.stat(out_file).st_mode) == 0o640


def test_preflight_refuses_before_work(tmp_path):
    from vibmodel.errors import InputError
    from vibmodel.io import preflight_output
    with pytest.raises(InputError) as ei:
        preflight_output(tmp_path, "-o")
    assert ei.value.path == "-o"
    assert preflight_output(tmp_path / "new" / "x.fmu") == (tmp_path / "new" / "x.fmu").resolve()
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError):
        preflight_output(tmp_path / "file", directory=True)
    if os.geteuid() != 0:       # root may write anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        os.chmod(ro, 0o500)
        with pytest.raises(InputError):
            preflight_output(ro / "x.toml")


def test_failed_write_leaves_no_temp_and_keeps_old_content(tmp_path):
    from vibmodel.io import atomic_writer
    target = tmp_path / "x.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_writer(target) as fh:
            fh.write(b"partial")
            raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.txt"]


_WRITER = textwrap.dedent("""
    import sys, time
    from vibmodel.io import atomic_writer
    with atomic_writer(sys.argv[1]) as fh:
        fh.write(b"partial content")
        fh.flush()
        print("writing", flush=True)
        time.sleep(60)
""")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_mid_write_removes_temp_file(tmp_path, sig):
    """DEFECT: a process killed mid-write left its temporary file. SIGTERM and SIGINT arriving during
    the write remove it, and the old content stays."""
    target = tmp_path / "x.txt"
    target.write_text("old")
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(target)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    try:
        assert proc.stdout.readline().strip() == b"writing"
        assert len(list(tmp_path.iterdir())) == 2            # the temp file exists while writing
        proc.send_signal(sig)
        proc.wait(20)
    finally:
        proc.kill()
    assert proc.returncode != 0
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.txt"]


def test_cli_sigterm_exit_143_and_clean(tmp_path):
    """The CLI turns SIGTERM into status 143 after its clean-ups ran (here: mid-write of -o)."""
    code = textwrap.dedent("""
        import sys, time, vibmodel.io as io
        real = io._open_new
        def slow(tmp):
            fd = real(tmp)
            print("writing", flush=True)
            time.sleep(60)
            return fd
        io._open_new = slow
        from vibmodel.cli import main
        sys.exit(main(["paper-config", "-o", sys.argv[1]]))
    """)
    target = tmp_path / "p.toml"
    proc = subprocess.Popen([sys.executable, "-c", code, str(target)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    try:
        assert proc.stdout.readline().strip() == b"writing"
        proc.send_signal(signal.SIGTERM)
        proc.wait(20)
    finally:
        proc.kill()
    assert proc.returncode == 143
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ reading and limits
def test_dev_zero_refused():
    """DEFECT: `modes /dev/zero` read forever. Only regular files are read. (In a subprocess under a
    2 GiB address-space limit and a timeout, so that a regression cannot eat the machine.)"""
    proc = subprocess.run([sys.executable, "-c", _UNDER_2GIB, "/dev/zero"], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    one_line_error(proc.returncode, proc.stderr, "/dev/zero")


def test_fifo_input_refused_without_blocking(tmp_path, capfd):
    fifo = tmp_path / "in"
    os.mkfifo(fifo)
    rc, out, err = run(["modes", fifo], capfd)     # opening a FIFO for reading would block
    one_line_error(rc, err, str(fifo))


def test_oversized_file_refused(tmp_path, capfd):
    p = tmp_path / "big.toml"
    with open(p, "wb") as fh:
        fh.write(PAPER.encode())
        fh.write(b"#" * (config.MAX_FILE_BYTES + 1) + b"\n")
    rc, out, err = run(["modes", p], capfd)
    one_line_error(rc, err, str(p))
    assert "bytes" in err


def _many_chains(n: int) -> str:
    chain = ('[[chains]]\nname = "c{k}"\nbars = [{{ from = [0.1, 0.0, 0.0], to = [0.1, 0.0, -1.0], '
             'material = "s", section = {{ circle = 0.01 }} }}]\n')
    head = ('schema = "vibmodel/1"\n[body]\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n'
            '[materials.s]\nE = 2.1e11\nG = 8e10\n')
    return head + "".join(chain.format(k=k) for k in range(n))


def test_too_many_chains_refused_naming_chains(tmp_path, capfd):
    p = tmp_path / "many.toml"
    p.write_text(_many_chains(config.MAX_CHAINS + 1))
    rc, out, err = run(["modes", p], capfd)
    one_line_error(rc, err, "chains")


_UNDER_2GIB = textwrap.dedent("""
    import resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))
    from vibmodel.cli import main
    sys.exit(main(["modes", sys.argv[1], "--json"]))
""")


@pytest.mark.parametrize("kind", ["paper-like 17 MB", "compact"])
def test_20000_chains_refused_under_2_gib(tmp_path, kind):
    """DEFECT: 10,000 chains took 6.4 GB; a 16 MB file with 20,000 chains was OOM-killed at 24 GB.
    Under a 2 GiB address-space limit a 20,000-chain file is refused with exit 2 (by its size, or by
    the chain count when compact), without a MemoryError."""
    p = tmp_path / "c20000.toml"
    if kind == "compact":
        p.write_text(_many_chains(20_000))
    else:
        doc = config.to_dict(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01)))
        text = config.dumps(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01)))
        head, _, first = text.partition("[[chains]]")
        body = "[[chains]]" + first.split("[[chains]]")[0]
        parts = [head] + [body.replace(f'name = "{doc["chains"][0]["name"]}"', f'name = "c{k}"')
                          .replace('name = "A1"', f'name = "A{k}"').replace('name = "B1"', f'name = "B{k}"')
                          for k in range(20_000)]
        p.write_text("".join(parts))
    proc = subprocess.run([sys.executable, "-c", _UNDER_2GIB, str(p)], capture_output=True, text=True,
                          timeout=600, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert proc.returncode == 2, proc.stderr[-500:]
    assert len(proc.stderr.strip().splitlines()) == 1 and "MemoryError" not in proc.stderr


def test_memory_grows_linearly_with_chains():
    """A model's memory is linear in the number of chains (the mechanism search used to build a
    (2n × 2n) SVD factor): the traced peak of load + assemble + modes per extra chain, from 400 to
    1,600 chains, stays under 16 KiB (file text and parse included; the retained model is ~5 KiB)."""
    import tracemalloc

    def peak(n):
        text = _many_chains(n)
        tracemalloc.start()
        config.loads(text).model().modes()
        _, pk = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return pk
    a, b = peak(400), peak(1600)
    per_chain = (b - a) / 1200
    assert per_chain < 16 * 1024, per_chain


def test_long_names_refused_and_quoted_short(capfd, tmp_path):
    doc = config.to_dict(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01)))
    doc["materials"] = {"m" * 100_000: {"E": 1.0, "G": 1.0}}
    with pytest.raises(vibmodel.InputError) as ei:
        config.from_dict(doc)
    assert len(str(ei.value)) < 300


def test_read_input_file_limits(tmp_path):
    p = tmp_path / "x"
    p.write_bytes(b"abc")
    assert config.read_input_file(p, limit=3) == b"abc"
    with pytest.raises(vibmodel.InputError):
        config.read_input_file(p, limit=2)
    with pytest.raises(vibmodel.InputError):
        config.read_input_file(Path("/dev/null"))
