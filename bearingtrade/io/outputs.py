"""Safe output files: what a command may write to, and how it writes there.

Where an output goes depends on what the path is when the write starts:

``-``
    Standard output, for text outputs (CSV, TOML, text). A plot cannot go to ``-``: a plot's format
    comes from its suffix (give ``/dev/stdout`` to pipe a PNG). A closed pipe (``| head``) ends the
    program quietly with status 141 (128 + SIGPIPE), as a program killed by SIGPIPE would.
a regular file, or a name that does not exist yet
    Written to a short hidden temporary file in the same folder (``.bt-XXXXXXXXXXXX.tmp``, 20
    characters whatever the length of the name, so any legal name works), flushed to disk, then
    renamed onto the name. A failed or interrupted write leaves the earlier file (or no file) and no
    temporary file. An existing file keeps its permission bits (and, when we may, its owner).
a symbolic link to a regular file
    The link's target is updated atomically (temporary file in the target's folder, renamed onto
    the target); the link stays a link. A dangling link creates its target, as the shell's ``>``
    does, if the target's folder exists.
a FIFO, a character device (``/dev/null``, ``/dev/full``, a terminal), ``/dev/stdout``, ``/dev/fd/N``,
``/proc/self/fd/N`` or a link to one of them
    Written through: opened and written, never unlinked, never replaced, never truncated. A link to
    one of this process's own descriptors (``/dev/stdout``, ``/proc/self/fd/1``) is written on a
    duplicate of that descriptor, so the output follows what the process already wrote there, as
    with the shell's redirection. Binary output (a plot) is refused when the device is a terminal.
    A block device, a socket, a folder, and a ``/proc`` entry that is not one of our descriptors
    are refused.

SIGTERM and SIGHUP during a write become a :class:`Terminated` exception (a ``SystemExit`` with the
conventional status 128 + signal number), so the temporary file is removed before the program ends;
handlers set by the program, and signals it ignores (``nohup``), are left alone. SIGINT already
raises ``KeyboardInterrupt``, which cleans up the same way.

Every operating-system error while checking or writing is a :class:`BearingtradeError` naming the
path and the cause (disk full, file too large, name too long, a parent that is a file, permission
denied, read-only file system), never a traceback.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import signal
import stat
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Callable, Collection, Iterable, Iterator, Mapping, NoReturn

from ..errors import BearingtradeError

__all__ = ["STDOUT", "PLOT_FORMATS", "Terminated", "is_stdout", "check_output_path", "check_outputs",
           "atomic_write", "write_text", "write_csv", "write_csv_blocks", "plot_format", "save_figure",
           "exit_on_signals", "quiet_broken_pipe"]

#: The path that means standard output.
STDOUT = "-"
#: Plot suffixes and the matplotlib format each writes.
PLOT_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}
#: What a write turns into an exception instead of dying with a half-written temporary file.
CAUGHT_SIGNALS = (signal.SIGTERM, signal.SIGHUP)
#: Exit status of a program whose stdout reader went away (as if killed by SIGPIPE).
BROKEN_PIPE_STATUS = 128 + signal.SIGPIPE
_TEMP_PREFIX, _TEMP_SUFFIX = ".bt-", ".tmp"
_MAX_LINKS = 40
_OWN_FD = re.compile(r"^/proc/(self|\d+)/fd/(\d+)$")
_TTY_MAJORS = {4, 5} | set(range(136, 144))  # Linux: virtual consoles, /dev/tty + /dev/console, /dev/pts/*


class Terminated(SystemExit):
    """SIGTERM or SIGHUP arrived during a write; exit status 128 + signal number."""

    def __init__(self, signum: int):
        super().__init__(128 + signum)
        self.signum = signum

    def __str__(self) -> str:
        return f"terminated by {signal.Signals(self.signum).name}"


def is_stdout(path) -> bool:
    """True for the path ``-`` (standard output). A file literally named ``-`` needs a folder: ``./sub/-``."""
    return path is not None and str(path) == STDOUT


# ----------------------------------------------------------------------------- where a path leads

@dataclass(frozen=True)
class _Target:
    kind: str                 # "stdout", "through" or "atomic"
    real: str | None = None   # the file to open (through) or to rename onto (atomic)
    fd: int | None = None     # one of our own descriptors (through /dev/stdout, /proc/self/fd/N)
    mode: int | None = None   # st_mode of an existing target

    @property
    def exists(self) -> bool:
        return self.mode is not None


def _classify(path) -> _Target:
    """Follow ``path`` link by link and say how it is written; refuse what cannot be written safely."""
    if is_stdout(path):
        return _Target("stdout")
    shown = str(path)
    hop = os.path.join(os.getcwd(), os.fspath(path))
    for _ in range(_MAX_LINKS):
        head, name = os.path.split(hop)
        if not name:
            raise BearingtradeError(f"{shown}: is a directory; give a file name")
        hop = os.path.join(os.path.realpath(head), name)
        own = _OWN_FD.match(hop)
        if own and own.group(1) in ("self", str(os.getpid())):
            return _own_fd_target(shown, int(own.group(2)))
        try:
            st = os.lstat(hop)
        except OSError as exc:
            if exc.errno not in (errno.ENOENT, errno.ENOTDIR, errno.ENAMETOOLONG):
                raise _os_error(shown, exc, hop) from exc
            # a new file: its folder and name are checked by _check_folder
            if hop.startswith("/proc/"):
                raise BearingtradeError(f"{shown}: {hop} does not exist; a file under /proc cannot be created")
            return _Target("atomic", hop)
        if stat.S_ISLNK(st.st_mode):
            try:
                link = os.readlink(hop)
            except OSError as exc:
                raise _os_error(shown, exc, hop) from exc
            hop = link if os.path.isabs(link) else os.path.join(os.path.dirname(hop), link)
            continue
        if hop.startswith("/proc/"):
            if stat.S_ISREG(st.st_mode):
                raise BearingtradeError(f"{shown}: leads to {hop}, a file under /proc; give an ordinary file name")
            return _Target("through", hop, mode=st.st_mode)
        if stat.S_ISREG(st.st_mode):
            return _Target("atomic", hop, mode=st.st_mode)
        if stat.S_ISDIR(st.st_mode):
            raise BearingtradeError(f"{shown}: is a directory; give a file name")
        if stat.S_ISFIFO(st.st_mode) or stat.S_ISCHR(st.st_mode):
            return _Target("through", hop, mode=st.st_mode)
        what = "a block device" if stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else \
            "a special file"
        raise BearingtradeError(f"{shown}: is {what}; refusing to write to it; give a file name")
    raise BearingtradeError(f"{shown}: more than {_MAX_LINKS} symbolic links in a row (a loop?)")


def _own_fd_target(shown: str, fd: int) -> _Target:
    import fcntl
    try:
        st = os.fstat(fd)
        flags = fcntl.fcntl(fd, fcntl.F_GETFL)
    except OSError:
        raise BearingtradeError(f"{shown}: descriptor {fd} of this process is not open") from None
    if flags & os.O_ACCMODE not in (os.O_WRONLY, os.O_RDWR):
        raise BearingtradeError(f"{shown}: descriptor {fd} of this process is open for reading only")
    return _Target("through", f"/proc/self/fd/{fd}", fd=fd, mode=st.st_mode)


def _is_tty(target: _Target) -> bool:
    if target.fd is not None:
        return os.isatty(target.fd)
    if target.kind == "stdout":
        try:
            return os.isatty(sys.stdout.fileno())
        except (AttributeError, OSError, ValueError):
            return False
    if target.mode is None or not stat.S_ISCHR(target.mode):
        return False
    try:
        return os.major(os.stat(target.real).st_rdev) in _TTY_MAJORS
    except OSError:
        return False


def _identity(path) -> tuple:
    """What two outputs share when they are the same file: a character device's number, else device and
    inode, else (not existing yet) the resolved name. Every node of the null device is ``("null",)``."""
    try:
        if is_stdout(path):
            st = os.fstat(1)
        else:
            t = _classify(path)
            st = os.fstat(t.fd) if t.fd is not None else os.stat(t.real)
    except OSError:
        return ("stdout",) if is_stdout(path) else ("name", os.path.normcase(t.real))
    if stat.S_ISCHR(st.st_mode):
        with contextlib.suppress(OSError):
            if st.st_rdev == os.stat(os.devnull).st_rdev:
                return ("null",)
        return ("chr", st.st_rdev)
    return ("inode", st.st_dev, st.st_ino)


# ----------------------------------------------------------------------------- checks before the work

def check_output_path(path: str | Path, inputs: Iterable[str | Path | None] = (), force: bool = False, *,
                      protected: Iterable[str | Path | None] = (), plot: bool = False,
                      can_force: bool = True) -> Path:
    """Refuse an output that cannot be written or must not be, before any work is done.

    Parameters
    ----------
    path : str or Path
        The output as the user gave it (``-`` is standard output).
    inputs : iterable of paths
        Files the command reads (joint TOML, data CSV, plug-ins). Writing onto one is refused unless
        ``force``.
    force : bool
        Allow writing onto one of ``inputs`` (never onto ``protected``).
    protected : iterable of paths
        Inputs that are never overwritten, even with ``force`` (plug-in ``.py`` files).
    plot : bool
        The output is a plot: its suffix must be one of :data:`PLOT_FORMATS` (see :func:`plot_format`).
    can_force : bool
        Whether the refusal message may suggest ``--force``.

    Returns
    -------
    Path
        ``Path(path)``.

    Refused, each with a :class:`BearingtradeError` naming the path: a directory; a missing folder; a
    folder in the path that is a file; a name longer than the file system allows; a folder that is
    not writable or on a read-only file system; a block device, a socket, a ``/proc`` file; an input
    file; for a plot, an unknown suffix, ``-``, or a terminal. Special files are only inspected
    (``stat``), never opened, so a FIFO's reader is not disturbed.
    """
    shown = str(path)
    if plot:
        plot_format(path)
    target = _classify(path)
    if plot and _is_tty(target):
        raise BearingtradeError(f"{shown}: is a terminal; refusing to write plot bytes to it; redirect to a file")
    if target.kind == "atomic":
        _check_folder(shown, target.real)
    if target.kind == "atomic" and target.exists:
        # protected first, so that a file in both lists is never offered --force
        sources = [(p, True) for p in protected if p is not None] + [(p, False) for p in inputs if p is not None]
        for src, never in sources:
            if is_stdout(src):
                continue
            try:
                same = os.path.samefile(target.real, src)
            except OSError:
                continue
            if same and (never or not force):
                fix = "give another name" + (" or --force" if can_force and not never else "")
                what = "input file" + (" (never overwritten, even with --force)" if never else "")
                raise BearingtradeError(f"{shown}: is the {what} {src}; refusing to overwrite it; {fix}")
    return Path(path)


def _check_folder(shown: str, real: str) -> None:
    folder, name = os.path.split(real)
    probe = folder
    while not os.path.lexists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise BearingtradeError(f"{shown}: {probe} is a file, not a folder")
    if probe != folder:
        given = os.path.dirname(shown) if os.path.abspath(shown) == real else folder
        raise BearingtradeError(f"{shown}: folder {given or folder} does not exist")
    try:
        name_max = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    n = len(os.fsencode(name))
    if n > name_max:
        raise BearingtradeError(f"{shown}: the file name is {n} bytes; this file system allows at most {name_max}")
    if len(os.fsencode(real)) >= 4096:
        raise BearingtradeError(f"{shown}: the path is longer than the system's limit of 4095 bytes")
    with contextlib.suppress(OSError, AttributeError):
        if os.statvfs(folder).f_flag & os.ST_RDONLY:
            raise BearingtradeError(f"{shown}: {folder} is on a read-only file system; write elsewhere")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise BearingtradeError(f"{shown}: folder {folder} is not writable (permission denied); write elsewhere")


def check_outputs(outputs: Mapping[str, str | Path | None], inputs: Iterable[str | Path | None] = (),
                  force: bool | Collection[str] = False, *, protected: Iterable[str | Path | None] = (),
                  plots: Collection[str] = (), can_force: bool = True) -> dict[str, Path | None]:
    """Check every output of one command, and refuse two outputs that are the same file.

    Parameters
    ----------
    outputs : mapping
        Option name -> path or None (not given), e.g. ``{"--png": png, "--csv": csv}``. Add
        ``{"--json": "-"}`` when the command prints its JSON or tables on stdout, so that ``--csv -``
        is refused for sharing stdout with them.
    inputs, protected, can_force
        As for :func:`check_output_path`.
    force : bool or collection of option names
        True: every output may overwrite an input; a collection: only those options (``{"--write"}``).
    plots : collection of option names
        The outputs that are plots.

    Returns
    -------
    dict
        The same keys, each value ``Path(path)`` or None.

    Two outputs are the same file when they are the same inode (so hard links, symbolic links,
    ``-`` and ``/dev/stdout`` all count) or, not existing yet, the same resolved name. The null
    device may be given to any number of outputs: nothing is stored there.
    """
    inputs, protected = list(inputs), list(protected)
    checked: dict[str, Path | None] = {}
    seen: dict[tuple, str] = {}
    for key, path in outputs.items():
        if path is None:
            checked[key] = None
            continue
        allowed = force if isinstance(force, bool) else key in force
        checked[key] = check_output_path(path, inputs, allowed, protected=protected, plot=key in plots,
                                         can_force=can_force)
        ident = _identity(path)
        if ident in seen and ident != ("null",):
            other = seen[ident]
            first = outputs[other]
            names = f"both name {path}" if str(first) == str(path) else f"name the same file ({first} and {path})"
            raise BearingtradeError(f"{other} and {key} {names}; give each output its own file")
        seen[ident] = key
    return checked


# ----------------------------------------------------------------------------- signals

@contextlib.contextmanager
def exit_on_signals(signums: Iterable[int] = CAUGHT_SIGNALS) -> Iterator[None]:
    """For the duration of the block, SIGTERM and SIGHUP raise :class:`Terminated` (exit 128 + signum).

    Only signals left at their default action are caught (an ignored SIGHUP under ``nohup`` stays
    ignored; the program's own handlers stay in charge); the previous handlers are restored on leaving
    the block. Outside the main thread, where Python cannot set handlers, this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def raise_terminated(signum, frame):
        raise Terminated(signum)
    previous = {}
    for s in signums:
        if signal.getsignal(s) is signal.SIG_DFL:
            previous[s] = signal.signal(s, raise_terminated)
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP (delivered on leaving), so a clean-up cannot be interrupted half-way."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, *CAUGHT_SIGNALS})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _stdout_closed() -> NoReturn:
    """The reader of stdout went away: point fd 1 at /dev/null (no second error at exit) and end quietly."""
    with contextlib.suppress(OSError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    raise SystemExit(BROKEN_PIPE_STATUS)


@contextlib.contextmanager
def quiet_broken_pipe() -> Iterator[None]:
    """Wrap anything that prints to stdout: a closed pipe (``| head``) ends quietly with status 141."""
    try:
        yield
        sys.stdout.flush()
    except BrokenPipeError:
        _stdout_closed()


# ----------------------------------------------------------------------------- writing

_HINTS = {
    errno.ENOSPC: "the disk is full; free some space or write elsewhere",
    errno.EDQUOT: "the disk quota is exhausted; free some space or write elsewhere",
    errno.EFBIG: "the file is larger than this file system (or the file-size limit) allows; write elsewhere",
    errno.ENAMETOOLONG: "the name is too long for this file system; give a shorter one",
    errno.ENOTDIR: "a folder in the path is a file",
    errno.EISDIR: "it is a directory; give a file name",
    errno.EACCES: "permission denied; write to a folder you may write to",
    errno.EPERM: "the operation is not permitted here; write elsewhere",
    errno.EROFS: "the file system is read-only; write elsewhere",
    errno.ENOENT: "the folder does not exist (any more)",
    errno.ENXIO: "no device or reader at the other end",
    errno.EPIPE: "the reading end was closed",
    errno.EIO: "the device reported an input/output error",
}


def _os_error(shown: str, exc: OSError, real: str | None = None) -> BearingtradeError:
    cause = exc.strerror or type(exc).__name__
    where = "" if real is None or os.path.abspath(shown) == real or real.startswith("/proc/self/fd/") \
        else f" (writing {real})"
    hint = _HINTS.get(exc.errno, "")
    return BearingtradeError(f"{shown}: cannot write{where}: {cause}" + (f"; {hint}" if hint else ""))


def atomic_write(path: str | Path, write: Callable[[IO], None], binary: bool = False) -> Path:
    """Call ``write(fh)`` on a file object for ``path`` and put the result in place safely.

    The kind of path decides how (see the module docstring): ``-`` writes to ``sys.stdout``
    (text only); a special file is written through; anything else is written to a temporary file
    next to the (link-resolved) target and renamed onto it. Text is UTF-8 with ``\\n`` line ends
    untranslated. Operating-system errors become a :class:`BearingtradeError` naming ``path``;
    SIGTERM/SIGHUP during the write end the program with 128 + signum after the clean-up.
    """
    shown = str(path)
    with exit_on_signals():
        target = _classify(path)
        if target.kind == "stdout":
            if binary:
                raise BearingtradeError(f"{shown}: binary output (a plot) cannot go to stdout as '-'")
            try:
                write(sys.stdout)
                sys.stdout.flush()
            except BrokenPipeError:
                _stdout_closed()
            except OSError as exc:
                raise _os_error("stdout", exc) from exc
        elif target.kind == "through":
            _write_through(shown, target, write, binary)
        else:
            _write_atomic(shown, target, write, binary)
    return Path(path)


def _open_mode(binary: bool) -> tuple[str, dict]:
    return ("wb", {}) if binary else ("w", {"encoding": "utf-8", "newline": ""})


def _write_through(shown: str, target: _Target, write, binary: bool) -> None:
    if binary and _is_tty(target):
        raise BearingtradeError(f"{shown}: is a terminal; refusing to write plot bytes to it; redirect to a file")
    mode, kw = _open_mode(binary)
    try:
        if target.fd is not None:
            for stream in (sys.stdout, sys.stderr):  # what Python has buffered for this descriptor goes first
                with contextlib.suppress(AttributeError, OSError, ValueError):
                    if stream.fileno() == target.fd:
                        stream.flush()
            fd = os.dup(target.fd)
        else:
            fd = os.open(target.real, os.O_WRONLY | os.O_NOCTTY | os.O_CLOEXEC)  # a FIFO waits for its reader
        with os.fdopen(fd, mode, **kw) as fh:
            write(fh)
            fh.flush()
    except BrokenPipeError:
        if target.fd == 1:
            _stdout_closed()
        raise BearingtradeError(f"{shown}: cannot write: the reading end was closed (broken pipe)") from None
    except OSError as exc:
        raise _os_error(shown, exc, target.real) from exc


def _write_atomic(shown: str, target: _Target, write, binary: bool) -> None:
    real = target.real
    folder = os.path.dirname(real)
    mode, kw = _open_mode(binary)
    tmp: str | None = None
    fd: int | None = None
    import secrets  # here, not at start-up (it pulls in hmac, hashlib and random: ~4 ms)
    try:
        for _ in range(100):
            tmp = os.path.join(folder, f"{_TEMP_PREFIX}{secrets.token_hex(6)}{_TEMP_SUFFIX}")
            try:
                fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)  # umask applies
                break
            except FileExistsError:
                tmp = None  # someone else's: never remove it
        else:
            raise FileExistsError(errno.EEXIST, "no free temporary name", folder)
        if target.exists:
            with contextlib.suppress(OSError):
                st = os.stat(real)
                os.fchmod(fd, stat.S_IMODE(st.st_mode))
                if (st.st_uid, st.st_gid) != (os.geteuid(), os.getegid()):
                    os.fchown(fd, st.st_uid, st.st_gid)
        with os.fdopen(fd, mode, **kw) as fh:
            fd = None  # the file object owns it now
            write(fh)
            fh.flush()
            try:
                os.fsync(fh.fileno())
            except OSError as exc:  # some file systems (FUSE, 9p) cannot fsync: the data are written anyway
                if exc.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
                    raise
        os.replace(tmp, real)
        tmp = None
    except BaseException as exc:
        with _signals_blocked():
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _os_error(shown, exc, real) from exc
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` safely; ``-`` is stdout."""
    return atomic_write(path, lambda fh: fh.write(text))


#: Largest integer a float64 holds exactly: integer columns up to it go through the float formatter.
_EXACT_INT = 2 ** 53


def float_text(v: float) -> str:
    """One CSV number: the shortest text that reads back as the same float (orjson's, as in ``--json``).

    ``40.0`` is written ``40`` (as ``%g`` would), ``1e-7`` as ``1e-7``; a non-finite value is a blank
    cell, never ``nan``. The same text as :func:`csv_block` gives for the value.
    """
    import orjson
    text = orjson.dumps(float(v)).decode()
    if text == "null":  # orjson writes NaN and the infinities as null
        return ""
    return text[:-2] if text.endswith(".0") else text


_DOT, _ZERO, _COMMA, _OPEN, _CLOSE = (ord(c) for c in ".0,[]")


def csv_block(block) -> bytes:
    """CSV lines of a 2-D float array, one line per row: the cells of :func:`float_text`, ``\\n``-terminated.

    One ``orjson.dumps`` of the array (a compiled shortest round-trip formatter: 10^6 x 12 cells in
    ~0.4 s, where ``%.10g`` through the ``%`` operator took 2.6 s), then one vectorised pass over its
    bytes: ``[[a,b],[c,d]]`` loses its brackets and the comma between rows, each ``]`` becomes a line
    end, and the ``.0`` of an integral value goes (orjson writes no other trailing zero, so integers
    are written as integers and no other number changes). ``null`` (NaN, inf) becomes a blank cell.
    """
    import numpy as np
    import orjson
    block = np.ascontiguousarray(block, dtype=float)
    if block.size == 0:
        return b""
    a = np.frombuffer(orjson.dumps(block, option=orjson.OPT_SERIALIZE_NUMPY), np.uint8)[1:-1]  # [a,b],[c,d]
    end = a == _CLOSE
    keep = a != _OPEN
    keep[1:] &= ~end[:-1]  # the comma between two rows
    integral = (a[:-2] == _DOT) & (a[1:-1] == _ZERO) & (end[2:] | (a[2:] == _COMMA))  # "40.0," -> "40,"
    keep[:-2] &= ~integral
    keep[1:-1] &= ~integral
    body = np.where(end, np.uint8(10), a)[keep].tobytes()
    return body if np.isfinite(block).all() else body.replace(b"null", b"")


def _write_bytes(fh, data: bytes) -> None:
    """ASCII bytes to a text file object: straight to its binary buffer when it has one (no decode/encode)."""
    buffer = getattr(fh, "buffer", None)
    if buffer is None:
        fh.write(data.decode("ascii"))
        return
    fh.flush()
    buffer.write(data)


def _cell(v):
    if isinstance(v, float):
        return float_text(v)
    return v


def write_csv(path: str | Path, header: list[str], rows, comments: Iterable[str] = ()) -> Path:
    """CSV with one header line; floats as their shortest round-trip text (:func:`float_text`),
    non-finite ones blank; ``-`` is stdout.

    ``comments`` become ``# ...`` lines above the header (the project's loaders skip them).
    """
    import csv

    def _w(fh):
        for c in comments:
            fh.write(f"# {c}\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for row in rows:
            w.writerow([_cell(v) for v in row])
    return atomic_write(path, _w)


def write_csv_blocks(path: str | Path, header: list[str], blocks, comments: Iterable[str] = ()) -> Path:
    """CSV from an iterator of 2-D float arrays (one row per line), written block by block.

    Memory stays bounded by the largest block, whatever the total size; ``-`` is stdout. Cells as
    :func:`csv_block` writes them (non-finite ones blank).
    """
    import numpy as np

    def _w(fh):
        for c in comments:
            fh.write(f"# {c}\n")
        fh.write(",".join(header) + "\n")
        for block in blocks:
            _write_bytes(fh, csv_block(np.atleast_2d(block)))
    return atomic_write(path, _w)


#: Rows per block of :func:`write_csv_columns` (bounded memory, few Python calls per block).
CSV_BLOCK_ROWS = 1 << 16


def write_csv_columns(path: str | Path, columns: Mapping[str, object], comments: Iterable[str] = ()) -> Path:
    """CSV of equal-length columns (name -> 1-D array), one header line, written block by block.

    The same cells as :func:`write_csv` of the rows: booleans as 0/1, integers as integers, floats as
    their shortest round-trip text and non-finite ones blank; ``-`` is stdout. Each block of
    :data:`CSV_BLOCK_ROWS` rows is formatted by :func:`csv_block` (10^6 rows x 12 columns: ~0.7 s; row by
    row through the csv module it was ~30 s). A column that is not numeric (text labels), or integers
    beyond 2^53, send the whole table through :func:`write_csv`.
    """
    import numpy as np
    names = list(columns)
    arrays = [np.asarray(columns[k]) for k in names]
    n = max((a.size for a in arrays), default=0)
    arrays = [np.broadcast_to(a.ravel() if a.size == n else a, (n,)) for a in arrays]
    if any(a.dtype.kind not in "biuf" for a in arrays) or any(
            a.dtype.kind in "iu" and a.size and np.max(np.abs(a.astype(float))) > _EXACT_INT for a in arrays):
        rows = ([int(v) if isinstance(v, (bool, np.bool_, np.integer)) else v for v in row]
                for row in zip(*(a.tolist() for a in arrays)))
        return write_csv(path, names, rows, comments)

    def _w(fh):
        for c in comments:
            fh.write(f"# {c}\n")
        fh.write(",".join(names) + "\n")
        for start in range(0, n, CSV_BLOCK_ROWS):
            if arrays:
                _write_bytes(fh, csv_block(np.column_stack([a[start:start + CSV_BLOCK_ROWS] for a in arrays])))
    return atomic_write(path, _w)


# ----------------------------------------------------------------------------- plots

def plot_format(path: str | Path) -> str:
    """The plot format a path asks for: ``"png"``, ``"svg"`` or ``"pdf"`` from its suffix (any case).

    A special file without a suffix (``/dev/null``, ``/dev/stdout``, a FIFO) gets PNG, the format the
    ``--png`` option has always written. ``-`` and any other suffix (or none, for a file) are refused
    with a message listing the valid suffixes.
    """
    valid = ", ".join(PLOT_FORMATS)
    if is_stdout(path):
        raise BearingtradeError(f"-: a plot cannot go to stdout as '-' (its format comes from the suffix); give a "
                                f"file name ending in {valid}, or /dev/stdout to pipe a PNG")
    suffix = Path(path).suffix
    fmt = PLOT_FORMATS.get(suffix.lower())
    if fmt:
        return fmt
    if not suffix:
        with contextlib.suppress(BearingtradeError):
            if _classify(path).kind == "through":
                return "png"
    raise BearingtradeError(f"{path}: {'suffix ' + repr(suffix) if suffix else 'no suffix'} is not a plot format; "
                            f"the file name must end in one of {valid}")


#: Metadata that would make two renderings of the same figure differ (dates, versions) removed.
_DETERMINISTIC_METADATA = {"png": {"Software": None},
                           "svg": {"Date": None, "Creator": None},
                           "pdf": {"CreationDate": None, "Creator": None, "Producer": None}}


def save_figure(fig, path: str | Path) -> Path:
    """Write a matplotlib figure to ``path`` atomically, in the format of its suffix, deterministically.

    The same figure gives the same bytes in every run: no date, no software version, and a fixed
    ``svg.hashsalt`` for the SVG element ids. The caller keeps the figure (and closes it).
    """
    fmt = plot_format(path)
    import matplotlib
    with matplotlib.rc_context({"svg.hashsalt": "bearingtrade"}):
        return atomic_write(path, lambda fh: fig.savefig(fh, format=fmt, metadata=_DETERMINISTIC_METADATA[fmt]),
                            binary=True)
