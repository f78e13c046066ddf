"""Safe output files (bearingtrade.io.outputs): one test per fault class of issue 10.

Each case checks the outcome (content written, or a BearingtradeError / exit status), that the
message names the culprit path and the cause, and the file system afterwards: no file created or
changed, no hidden temporary file, special files still special.
"""
import errno
import os
import signal
import socket
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from bearingtrade.errors import BearingtradeError
from bearingtrade.io import outputs as out
from bearingtrade.io.outputs import write_csv_columns
from bearingtrade.io.outputs import (atomic_write, check_output_path, check_outputs, exit_on_signals, plot_format,
                                     save_figure, write_csv, write_csv_blocks, write_text)

HEADER = ["axial_preload_N", "torque_Nm"]
ROWS = [(55.0, 0.0012986), (110.0, 0.003825)]
CSV_TEXT = "axial_preload_N,torque_Nm\n55,0.0012986\n110,0.003825\n"


def snapshot(d: Path) -> dict:
    """Every entry under d (hidden ones too): kind, and the bytes of files / the target of links."""
    snap = {}
    for p in sorted(d.rglob("*")):
        st = p.lstat()
        if stat.S_ISLNK(st.st_mode):
            snap[p.relative_to(d)] = ("link", os.readlink(p))
        elif stat.S_ISREG(st.st_mode):
            snap[p.relative_to(d)] = ("file", p.read_bytes(), stat.S_IMODE(st.st_mode))
        else:
            snap[p.relative_to(d)] = ("other", stat.S_IFMT(st.st_mode))
    return snap


def temporaries(*dirs: Path) -> list[Path]:
    return [p for d in dirs for p in d.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]


def refused(match_all: list[str], fn, *args, **kwargs) -> str:
    """fn must raise BearingtradeError whose message contains every string of match_all."""
    with pytest.raises(BearingtradeError) as ei:
        fn(*args, **kwargs)
    msg = str(ei.value)
    for s in match_all:
        assert s in msg, f"{s!r} not in {msg!r}"
    return msg


def device(tmp_path: Path, name: str, like: str) -> Path:
    """A private character-device node with the device number of ``like`` (root only).

    The write-through tests write to these, never to the system's /dev entries: should the code under
    test regress to rename-into-place, it replaces a node under tmp_path, not /dev/null.
    """
    node = tmp_path / name
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.stat(like).st_rdev)
    except OSError as exc:
        pytest.skip(f"cannot create a device node here: {exc}")
    return node


def run_child(code: str, *args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code), *map(str, args)], capture_output=True,
                          text=True, timeout=120, **kwargs)


# ----------------------------------------------------------------------------- what already worked

def test_regular_file_written_whole_with_umask_permissions(tmp_path):
    # a failure means the refactor changed today's CSV bytes or the permissions of a new file
    umask = os.umask(0o022)
    try:
        p = write_csv(tmp_path / "o.csv", HEADER, ROWS)
    finally:
        os.umask(umask)
    assert p.read_text() == CSV_TEXT
    assert stat.S_IMODE(p.stat().st_mode) == 0o644
    assert temporaries(tmp_path) == []


def test_existing_file_replaced_keeps_its_permissions(tmp_path):
    # a failure means a rewrite loosens or tightens a file the user had set to 0640
    p = tmp_path / "o.csv"
    p.write_text("old\n")
    p.chmod(0o640)
    write_csv(p, HEADER, ROWS)
    assert p.read_text() == CSV_TEXT and stat.S_IMODE(p.stat().st_mode) == 0o640
    assert temporaries(tmp_path) == []


def test_csv_blocks_and_text(tmp_path):
    # a failure means the block writer or the text writer changed their bytes
    write_csv_blocks(tmp_path / "m.csv", ["a", "b"], iter([np.array([[1.0, 2.5]]), np.array([[3.0, 1e-3]])]))
    assert (tmp_path / "m.csv").read_text() == "a,b\n1,2.5\n3,0.001\n"
    write_text(tmp_path / "t.toml", "x = 1\n")
    assert (tmp_path / "t.toml").read_text() == "x = 1\n"


def test_failure_inside_write_leaves_the_earlier_file(tmp_path):
    # a failure means an exception during the write (a bug, Ctrl-C) leaves a half file or a .tmp behind
    p = tmp_path / "o.csv"
    p.write_text("earlier\n")

    def half(fh):
        fh.write("half")
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        atomic_write(p, half)
    assert p.read_text() == "earlier\n" and temporaries(tmp_path) == []


# ----------------------------------------------------------------------------- "-" is stdout

def test_dash_writes_csv_and_text_to_stdout(tmp_path, monkeypatch, capsys):
    # a failure means "-" creates a file named "-" or prints something other than the CSV
    monkeypatch.chdir(tmp_path)
    write_csv("-", HEADER, ROWS)
    write_text(Path("-"), "x = 1\n")
    assert capsys.readouterr().out == CSV_TEXT + "x = 1\n"
    assert list(tmp_path.iterdir()) == []
    assert check_output_path("-") == Path("-")


def test_dash_refused_for_binary_and_plots(tmp_path, monkeypatch):
    # a failure means PNG bytes could be sprayed onto stdout through "-"
    monkeypatch.chdir(tmp_path)
    refused(["-", ".png", ".svg", ".pdf", "/dev/stdout"], plot_format, "-")
    refused(["-", "plot"], check_output_path, "-", plot=True)
    refused(["-", "binary"], atomic_write, "-", lambda fh: fh.write(b"x"), binary=True)
    assert list(tmp_path.iterdir()) == []


def test_broken_pipe_on_stdout_ends_quietly_with_141():
    # a failure means `bearingtrade map --csv - | head -c 100` prints a BrokenPipeError traceback or hangs
    code = """
        import numpy as np
        from bearingtrade.io.outputs import write_csv_blocks
        write_csv_blocks("-", ["a", "b"], (np.full((1000, 2), float(i)) for i in range(2000)))
    """
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    head = proc.stdout.read(100)
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 141
    assert head.startswith(b"a,b\n0,0\n") and err == b""


# ----------------------------------------------------------------------------- two outputs, one file

def test_same_path_for_two_outputs_refused(tmp_path):
    # issue 10: `--png out.dat --csv out.dat` left a PNG and said both were written
    before = snapshot(tmp_path)
    refused(["--png", "--csv", "out.dat", "own file"], check_outputs,
            {"--png": tmp_path / "out.dat", "--csv": tmp_path / "out.dat"})
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("alias", ["spelling", "symlink", "hardlink", "symlinked-folder"])
def test_two_names_of_one_file_refused(tmp_path, alias):
    # a failure means a second name (sub/../x, a link) for the same file slips past the duplicate check
    target = tmp_path / "a.csv"
    (tmp_path / "sub").mkdir()
    if alias == "spelling":
        other = tmp_path / "sub" / ".." / "a.csv"          # nothing exists yet: compared by resolved name
    else:
        target.write_text("keep\n")
        other = tmp_path / "b.csv"
        if alias == "symlink":
            other.symlink_to(target)
        elif alias == "hardlink":
            os.link(target, other)
        else:
            (tmp_path / "lnk").symlink_to(tmp_path)
            other = tmp_path / "lnk" / "a.csv"
    before = snapshot(tmp_path)
    refused(["--csv", "--png", "same file"], check_outputs, {"--csv": target, "--png": other})
    assert snapshot(tmp_path) == before


def test_dash_and_dev_stdout_are_one_output_but_dev_null_may_repeat():
    # a failure means `--csv - --png /dev/stdout` interleaves two outputs on stdout, or that
    # `--csv /dev/null --png /dev/null` (a dry run) is refused for no reason
    refused(["--csv", "--png", "/dev/stdout"], check_outputs, {"--csv": "-", "--png": "/dev/stdout"})
    refused(["--json", "--csv"], check_outputs, {"--json": "-", "--csv": "-"})
    got = check_outputs({"--csv": "/dev/null", "--png": "/dev/null", "--write": None}, plots={"--png"})
    assert got == {"--csv": Path("/dev/null"), "--png": Path("/dev/null"), "--write": None}     # only stat()ed


# ----------------------------------------------------------------------------- inputs are not outputs

def _inputs(tmp_path):
    (tmp_path / "j.toml").write_text("[load]\naxial_preload_N = 110.0\n")
    (tmp_path / "d.csv").write_text(CSV_TEXT)
    (tmp_path / "p.py").write_text("X = 1\n")
    return tmp_path / "j.toml", tmp_path / "d.csv", tmp_path / "p.py"


@pytest.mark.parametrize("which", ["toml", "data", "plugin"])
def test_input_file_refused_as_output(tmp_path, which):
    # issue 10: `--png p.py --plugin p.py` overwrote the plug-in; the data CSV and TOML are inputs too
    toml, data, plugin = _inputs(tmp_path)
    victim = {"toml": toml, "data": data, "plugin": plugin}[which]
    before = snapshot(tmp_path)
    refused([str(victim), "input file"], check_outputs, {"--csv": victim}, [toml, data], protected=[plugin])
    # a link to the input is the input
    link = tmp_path / "alias.out"
    link.symlink_to(victim)
    refused(["alias.out", "input file"], check_output_path, link, [toml, data], protected=[plugin])
    link.unlink()
    assert snapshot(tmp_path) == before


def test_force_only_where_allowed_and_never_for_plugins(tmp_path):
    # a failure means --force on --write lets --png clobber the data, or lets anything overwrite a plug-in
    toml, data, plugin = _inputs(tmp_path)
    ok = check_outputs({"--write": toml}, [toml, data], force={"--write"}, protected=[plugin])
    assert ok == {"--write": toml}
    msg = refused(["d.csv", "--force"], check_outputs, {"--write": toml, "--csv": data}, [toml, data],
                  force={"--write"}, protected=[plugin])
    assert msg.startswith(str(data))
    msg = refused(["p.py", "never overwritten"], check_outputs, {"--write": plugin}, [toml, data, plugin],
                  force=True, protected=[plugin])
    assert "or --force" not in msg
    assert plugin.read_text() == "X = 1\n"


# ----------------------------------------------------------------------------- special files

def test_fifo_is_written_through(tmp_path):
    # a failure means a FIFO given as --csv is replaced by a regular file (the reader never gets the data)
    fifo = tmp_path / "f.csv"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    check_output_path(fifo)
    write_csv(fifo, HEADER, ROWS)
    reader.join(10)
    assert got == [CSV_TEXT.encode()]
    assert stat.S_ISFIFO(fifo.lstat().st_mode) and temporaries(tmp_path) == []


def test_null_device_written_through_and_full_device_is_a_user_error(tmp_path):
    # a failure means /dev/null is replaced by a regular file (as root that breaks every program on the
    # machine: it happened with the old module) or that a full device is "a bug in bearingtrade"
    null, full = device(tmp_path, "null", "/dev/null"), device(tmp_path, "full", "/dev/full")
    before = snapshot(tmp_path)
    check_output_path(null)
    write_csv(null, HEADER, ROWS)
    assert plot_format(null) == "png" and plot_format("/dev/null") == "png"
    refused([str(full), "No space left on device", "disk is full"], write_csv, full, HEADER, ROWS)
    assert snapshot(tmp_path) == before and stat.S_ISCHR(null.lstat().st_mode)


@pytest.mark.parametrize("spelling", ["/dev/fd/1", "link-to-proc-self-fd-1", "link-to-link"])
def test_stdout_paths_write_on_our_descriptor_after_earlier_output(tmp_path, spelling):
    # a failure means --csv /dev/stdout with `> file` truncates what was printed before, or the
    # link to /proc/self/fd/1 is replaced by a regular file. /dev/stdout itself is the same chain as
    # "link-to-proc-self-fd-1"; a private link is used so that a regression cannot replace the system's.
    link = tmp_path / "stdout"
    link.symlink_to("/proc/self/fd/1")
    (tmp_path / "link2").symlink_to(link)
    path = {"/dev/fd/1": "/dev/fd/1", "link-to-proc-self-fd-1": str(link), "link-to-link": str(tmp_path / "link2")}[
        spelling]
    code = """
        import sys
        from bearingtrade.io.outputs import check_output_path, write_csv
        print("table first")
        check_output_path(sys.argv[1])
        write_csv(sys.argv[1], ["a"], [(1.5,)])
        print("after")
    """
    target = tmp_path / "captured.txt"
    with open(target, "w") as fh:
        r = subprocess.run([sys.executable, "-c", textwrap.dedent(code), path], stdout=fh, stderr=subprocess.PIPE,
                           text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert target.read_text() == "table first\na\n1.5\nafter\n"
    assert os.readlink(link) == "/proc/self/fd/1" and os.readlink(tmp_path / "link2") == str(link)


def test_symlink_to_regular_file_updates_the_target_atomically(tmp_path):
    # a failure means the link is replaced by a plain file, or the temporary lands in the link's folder
    (tmp_path / "data").mkdir()
    real = tmp_path / "data" / "real.csv"
    real.write_text("earlier\n")
    real.chmod(0o600)
    link = tmp_path / "link.csv"
    link.symlink_to(Path("data") / "real.csv")
    ino = real.stat().st_ino
    write_csv(link, HEADER, ROWS)
    assert link.is_symlink() and os.readlink(link) == os.path.join("data", "real.csv")
    assert real.read_text() == CSV_TEXT and real.stat().st_ino != ino          # renamed into place
    assert stat.S_IMODE(real.stat().st_mode) == 0o600
    assert temporaries(tmp_path, tmp_path / "data") == []


def test_dangling_symlink_creates_its_target_or_names_the_missing_folder(tmp_path):
    # a failure means a dangling link is overwritten by a file, or the message names the wrong folder
    link = tmp_path / "new.csv"
    link.symlink_to(tmp_path / "made.csv")
    write_csv(link, HEADER, ROWS)
    assert link.is_symlink() and (tmp_path / "made.csv").read_text() == CSV_TEXT
    bad = tmp_path / "bad.csv"
    bad.symlink_to(tmp_path / "nowhere" / "x.csv")
    refused(["bad.csv", "nowhere", "does not exist"], check_output_path, bad)


def test_symlink_loop_refused(tmp_path):
    # a failure means a link loop hangs, recurses without end, or is an internal ELOOP error
    (tmp_path / "a.csv").symlink_to("b.csv")
    (tmp_path / "b.csv").symlink_to("a.csv")
    before = snapshot(tmp_path)
    refused(["a.csv", "symbolic links"], check_output_path, tmp_path / "a.csv")
    refused(["a.csv", "symbolic links"], write_csv, tmp_path / "a.csv", HEADER, ROWS)
    assert snapshot(tmp_path) == before


def test_terminal_takes_csv_but_not_plot_bytes(tmp_path):
    # a failure means `--png /dev/pts/N` sprays PNG bytes on a terminal, or CSV cannot be sent to one
    master, slave = os.openpty()
    try:
        tty = os.ttyname(slave)   # on devpts, where no file can be created: a regression cannot replace it
        refused([tty, "terminal"], check_output_path, tty, plot=True)
        refused([tty, "terminal"], save_figure, _figure(), tty)
        write_csv(tty, HEADER, ROWS)
        time.sleep(0.05)
        assert os.read(master, 4096).replace(b"\r\n", b"\n") == CSV_TEXT.encode()
    finally:
        os.close(master)
        os.close(slave)


def test_block_device_socket_directory_refused(tmp_path):
    # a failure means a CSV could be written over a disk device or a socket, or a folder unlinked
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(tmp_path / "s.sock"))
    refused(["s.sock", "socket"], check_output_path, tmp_path / "s.sock")
    sock.close()
    (tmp_path / "dir").mkdir()
    (tmp_path / "dirlink").symlink_to(tmp_path / "dir")
    refused(["dir", "directory"], check_output_path, tmp_path / "dir")
    refused(["dirlink", "directory"], write_csv, tmp_path / "dirlink", HEADER, ROWS)
    try:
        os.mknod(tmp_path / "blk", stat.S_IFBLK | 0o600, os.makedev(7, 200))
    except OSError:
        pytest.skip("cannot create a block device node here")
    refused(["blk", "block device"], write_csv, tmp_path / "blk", HEADER, ROWS)
    assert stat.S_ISBLK((tmp_path / "blk").lstat().st_mode) and (tmp_path / "dir").is_dir()


# ----------------------------------------------------------------------------- signals

SLOW_WRITER = """
    import signal, sys, time
    import numpy as np
    from bearingtrade.io.outputs import write_csv_blocks
    if sys.argv[3] == "ignore-hup":
        signal.signal(signal.SIGHUP, signal.SIG_IGN)
    # Python maps SIGINT to KeyboardInterrupt only when it did not inherit SIGINT ignored, as a job started
    # with '&' from a script does: set the mapping, so the test means the same under any launcher
    signal.signal(signal.SIGINT, signal.default_int_handler)
    block = np.tile(np.arange(4.0) + 0.123456789, (20000, 1))      # ~1 MB of CSV per block
    def blocks():
        for _ in range(int(sys.argv[2])):
            yield block
            time.sleep(0.02)
    write_csv_blocks(sys.argv[1], ["a", "b", "c", "d"], blocks())
"""


def _start_slow_writer(path: Path, n_blocks: int, mode: str = "") -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(SLOW_WRITER), str(path), str(n_blocks), mode],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:       # wait until the temporary file holds a few MB
        tmps = temporaries(path.parent)
        if tmps and tmps[0].stat().st_size > 3_000_000:
            return proc
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    proc.kill()
    raise AssertionError("the writer never got going")


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, None)])
@pytest.mark.parametrize("earlier", [False, True])
def test_signal_mid_write_leaves_no_partial_and_no_temporary(tmp_path, sig, status, earlier):
    # issue 10: each SIGTERM/SIGHUP left 5-6 MB of hidden .tmp behind; SIGINT must keep working
    target = tmp_path / "map.csv"
    if earlier:
        target.write_text("earlier\n")
    before = snapshot(tmp_path)
    proc = _start_slow_writer(target, 400)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if status is None:                       # uncaught KeyboardInterrupt: Python re-kills itself with SIGINT
        assert proc.returncode in (-signal.SIGINT, 128 + signal.SIGINT), err
    else:
        assert proc.returncode == status, err
        assert "Traceback" not in err
    assert snapshot(tmp_path) == before


def test_ignored_sighup_stays_ignored(tmp_path):
    # a failure means a write under `nohup` dies on SIGHUP instead of finishing
    target = tmp_path / "map.csv"
    proc = _start_slow_writer(target, 6, "ignore-hup")
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert sum(1 for _ in target.open()) == 1 + 6 * 20000 and temporaries(tmp_path) == []


def test_handlers_restored_and_terminated_carries_the_status():
    # a failure means the CLI's own signal dispositions change after a write, or the exit status is wrong
    before = {s: signal.getsignal(s) for s in out.CAUGHT_SIGNALS}
    with pytest.raises(out.Terminated) as ei:
        with exit_on_signals():
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
    assert ei.value.code == 143 and isinstance(ei.value, SystemExit) and "SIGTERM" in str(ei.value)
    assert {s: signal.getsignal(s) for s in out.CAUGHT_SIGNALS} == before


# ----------------------------------------------------------------------------- write errors are user errors

@pytest.fixture
def mount(tmp_path):
    """Mount a small tmpfs under tmp_path (root only); yields a function opts -> mount point."""
    points = []

    def _mount(opts: str) -> Path:
        mp = tmp_path / f"mnt{len(points)}"
        mp.mkdir()
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(mp)], capture_output=True)
        if r.returncode:
            pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
        points.append(mp)
        return mp
    yield _mount
    for mp in points:
        subprocess.run(["umount", str(mp)], capture_output=True)


def _big():
    """~3 MB of CSV, block by block."""
    return (np.full((20000, 4), 0.123456789 + i) for i in range(3))


def test_full_disk_real(mount):
    # a failure means ENOSPC is an internal error, or a partial file / .tmp stays on the full disk
    mp = mount("size=256k")
    (mp / "m.csv").write_text("earlier\n")
    refused([str(mp / "m.csv"), "No space left on device", "disk is full"], write_csv_blocks, mp / "m.csv",
            ["a", "b", "c", "d"], _big())
    assert sorted(p.name for p in mp.iterdir()) == ["m.csv"] and (mp / "m.csv").read_text() == "earlier\n"


@pytest.mark.parametrize("code, stage", [(errno.ENOSPC, "fsync"), (errno.EFBIG, "write"), (errno.EDQUOT, "write"),
                                         (errno.EIO, "replace")])
def test_write_errors_simulated_on_regular_files(tmp_path, monkeypatch, code, stage):
    # a failure means an OS error at some stage of the write escapes as an internal error or leaves debris
    p = tmp_path / "o.csv"
    p.write_text("earlier\n")
    before = snapshot(tmp_path)

    def boom(*a, **k):
        raise OSError(code, os.strerror(code))
    if stage == "fsync":
        monkeypatch.setattr(os, "fsync", boom)
    elif stage == "replace":
        monkeypatch.setattr(os, "replace", boom)
    write = boom if stage == "write" else (lambda fh: fh.write("new\n"))
    refused([str(p), os.strerror(code)], atomic_write, p, write)
    monkeypatch.undo()
    assert snapshot(tmp_path) == before


def test_file_size_limit_real(tmp_path):
    # a failure means EFBIG (a file-size limit, or a FAT32 stick) kills the run with a traceback
    code = """
        import resource, sys
        import numpy as np
        resource.setrlimit(resource.RLIMIT_FSIZE, (1 << 20, 1 << 20))
        from bearingtrade.errors import BearingtradeError
        from bearingtrade.io.outputs import write_csv_blocks
        try:
            blocks = (np.full((20000, 4), 0.123456789 + i) for i in range(3))      # ~3 MB
            write_csv_blocks(sys.argv[1], ["a", "b", "c", "d"], blocks)
        except BearingtradeError as exc:
            sys.exit(f"error: {exc}")
    """
    r = run_child(code, tmp_path / "big.csv")
    assert r.returncode == 1 and "big.csv" in r.stderr and "File too large" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and list(tmp_path.iterdir()) == []


def test_long_names(tmp_path):
    # issue 10: a legal 250-character name failed because the temporary name grew past 255 bytes
    ok = tmp_path / ("n" * 246 + ".csv")
    assert len(ok.name) == 250
    check_output_path(ok)
    write_csv(ok, HEADER, ROWS)
    assert ok.read_text() == CSV_TEXT and temporaries(tmp_path) == []
    too_long = tmp_path / ("n" * 252 + ".csv")
    refused([too_long.name, "256 bytes", "at most 255"], check_output_path, too_long)
    refused([too_long.name, "File name too long"], write_csv, too_long, HEADER, ROWS)   # without the check
    assert sorted(p.name for p in tmp_path.iterdir()) == [ok.name]


def test_parent_is_a_file(tmp_path):
    # a failure means `--csv notes.txt/out.csv` is an internal NotADirectoryError
    (tmp_path / "notes.txt").write_text("x")
    before = snapshot(tmp_path)
    refused(["notes.txt", "is a file, not a folder"], check_output_path, tmp_path / "notes.txt" / "out.csv")
    refused(["notes.txt", "is a file, not a folder"], check_output_path, tmp_path / "notes.txt" / "a" / "out.csv")
    refused(["out.csv", "Not a directory"], write_csv, tmp_path / "notes.txt" / "out.csv", HEADER, ROWS)
    assert snapshot(tmp_path) == before


def test_missing_folder(tmp_path):
    # a failure means the old "folder does not exist" refusal was lost
    refused(["no/such", "does not exist"], check_output_path, str(tmp_path / "no" / "such" / "o.png"), plot=True)


def test_unwritable_folder_simulated(tmp_path, monkeypatch):
    # root ignores permissions, so simulate the OS: refused early by the check, and at write time
    before = snapshot(tmp_path)
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    refused([str(tmp_path), "not writable"], check_output_path, tmp_path / "o.csv")
    monkeypatch.undo()
    real_open = os.open

    def deny(path, *a, **k):
        if str(path).startswith(str(tmp_path)):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_open(path, *a, **k)
    monkeypatch.setattr(os, "open", deny)
    refused(["o.csv", "Permission denied"], write_csv, tmp_path / "o.csv", HEADER, ROWS)
    monkeypatch.undo()
    assert snapshot(tmp_path) == before


def test_read_only_file_system_real_and_simulated(mount, tmp_path, monkeypatch):
    # a failure means a read-only mount (a write-protected card) is reported as a bug
    class RO:
        f_flag = os.ST_RDONLY
    monkeypatch.setattr(os, "statvfs", lambda p: RO())
    refused(["read-only"], check_output_path, tmp_path / "o.csv")
    monkeypatch.undo()
    mp = mount("ro,size=64k")
    refused([str(mp), "read-only"], check_output_path, mp / "o.csv")
    refused(["o.csv", "Read-only file system"], write_csv, mp / "o.csv", HEADER, ROWS)
    assert list(mp.iterdir()) == []


# ----------------------------------------------------------------------------- plots

def _figure():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([20, 110, 440], [0.6, 3.8, 21.0], label="torque")
    ax.set_xlabel("axial preload F_a [N]")
    ax.legend()
    return fig


def test_plot_format_follows_the_suffix(tmp_path):
    # issue 10: `--png out.pdf` wrote PNG bytes under a .pdf name; other suffixes must be refused
    assert [plot_format(f"x{s}") for s in (".png", ".svg", ".pdf", ".PNG", ".Pdf")] == \
        ["png", "svg", "pdf", "png", "pdf"]
    for bad in ("out.dat", "out.jpg", "out", "out.png.bak"):
        msg = refused([bad, ".png, .svg, .pdf"], plot_format, tmp_path / bad)
        assert "suffix" in msg
    refused(["out.dat", ".png"], check_outputs, {"--png": tmp_path / "out.dat"}, plots={"--png"})
    assert list(tmp_path.iterdir()) == []


FIGURE_CHILD = """
    import sys
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from bearingtrade.io.outputs import save_figure
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([20, 110, 440], [0.6, 3.8, 21.0], label="torque")
    ax.set_xlabel("axial preload F_a [N]")
    ax.set_title("hinge")
    ax.legend()
    for path in sys.argv[1:]:
        save_figure(fig, path)
"""
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "svg": b"<?xml", "pdf": b"%PDF-"}


def test_save_figure_formats_and_same_bytes_every_run(tmp_path):
    # a failure means a plot carries a date, a version or a random id (reruns differ; diffs of the
    # README images are noise) or its bytes do not match its suffix
    runs = []
    for n, (seed, epoch) in enumerate([("1", "0"), ("2", "1000000000")]):
        d = tmp_path / f"run{n}"
        d.mkdir()
        env = dict(os.environ, PYTHONHASHSEED=seed, SOURCE_DATE_EPOCH=epoch)
        paths = [d / f"p.{fmt}" for fmt in MAGIC]
        r = run_child(FIGURE_CHILD, *paths, env=env)
        assert r.returncode == 0, r.stderr
        runs.append({p.suffix[1:]: p.read_bytes() for p in paths})
        assert temporaries(d) == []
    for fmt, magic in MAGIC.items():
        assert runs[0][fmt].startswith(magic), fmt
        assert runs[0][fmt] == runs[1][fmt], f"{fmt} differs between runs"
    assert b"Matplotlib" not in runs[0]["pdf"] and b"<dc:date>" not in runs[0]["svg"]


def test_save_figure_in_process_refusals_and_devices(tmp_path):
    # a failure means save_figure writes an unknown format, or cannot write through a null device
    import matplotlib.pyplot as plt
    null = device(tmp_path, "null", "/dev/null")
    fig = _figure()
    try:
        refused(["o.dat", ".png, .svg, .pdf"], save_figure, fig, tmp_path / "o.dat")
        save_figure(fig, null)
        assert stat.S_ISCHR(null.lstat().st_mode)
        a, b = tmp_path / "a.svg", tmp_path / "b.svg"
        save_figure(fig, a)
        save_figure(fig, b)
        assert a.read_bytes() == b.read_bytes()
    finally:
        plt.close(fig)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.svg", "b.svg", "null"]


# ----------------------------------------------------------------------------- CSV numbers

def test_csv_cells_read_back_as_the_same_floats_and_integers_stay_integers():
    """csv_block (orjson + one byte pass): every finite float reads back bit for bit, integral values are written
    without '.0', NaN and inf are blank cells, and each cell is float_text's text for the value."""
    rng = np.random.default_rng(7)
    b = rng.normal(size=(3000, 6)) * 10.0 ** rng.integers(-300, 300, (3000, 6))
    b[:, 1] = np.round(b[:, 1] * 1e-290)  # integral values, some of them large
    b[:, 2] = np.arange(3000)  # a line column
    b[::11, 3], b[5, 4], b[6, 4], b[7, 0] = np.nan, np.inf, -np.inf, -0.0
    b[8] = [0.1, 1e-7, 1e16, 2.0 ** 53, 5e-324, 1.7976931348623157e308]
    text = out.csv_block(b).decode("ascii")
    lines = text.split("\n")
    assert lines[-1] == "" and len(lines) == 3001  # one line per row, each ended by \n
    cells = [line.split(",") for line in lines[:-1]]
    assert {len(c) for c in cells} == {6}
    assert all(cells[i][j] == out.float_text(b[i, j]) for i in range(3000) for j in range(6))
    back = np.array([[float(x) if x else np.nan for x in row] for row in cells])
    finite = np.isfinite(b)
    assert np.array_equal(back[finite], b[finite]) and np.all(np.isnan(back[~finite]))
    assert [cells[i][2] for i in (0, 1, 2999)] == ["0", "1", "2999"] and cells[7][0] == "-0"
    assert not any(c.endswith(".0") for row in cells for c in row)
    assert cells[8] == ["0.1", "1e-7", "1e+16", "9007199254740992", "5e-324", "1.7976931348623157e+308"]


def test_csv_columns_keep_integers_beyond_2_53_exact(tmp_path):
    """An integer column past float64's exact range goes through the row writer, digit for digit."""
    big = np.array([2 ** 60 + 1, 3], dtype=np.int64)
    path = write_csv_columns(tmp_path / "c.csv", {"id": big, "x": np.array([0.5, np.nan])})
    assert path.read_text().splitlines() == ["id,x", f"{2 ** 60 + 1},0.5", "3,"]
