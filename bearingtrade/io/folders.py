"""Writing a whole output folder atomically: built in a hidden sibling, renamed into place at the end.

A failure (an error, Ctrl-C, a full disk) removes the half-built sibling, so the target is either
the complete new folder, or what was there before. An existing target is refused unless ``force``;
with ``force`` the old folder is moved aside, the new one renamed in, and the old one removed.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterable, Iterator

from ..errors import InputError


def check_new_folder(path: str | Path, force: bool = False, inputs: Iterable[str | Path | None] = ()) -> Path:
    """``path`` as a folder that may be written: its parent exists, no input file lives inside it, and it does
    not exist yet (or ``force``). :class:`~bearingtrade.errors.InputError` naming the problem otherwise."""
    p = Path(path)
    parent = p.resolve().parent if p.name else p.resolve()
    if p.name in ("", ".", ".."):
        raise InputError(f"{path}: give a new folder name for the report (not '.' or '..')")
    if not parent.is_dir():
        raise InputError(f"{path}: the folder {parent} does not exist")
    if p.exists() or p.is_symlink():
        if not p.is_dir() or p.is_symlink():
            raise InputError(f"{path}: exists and is not a folder; give a new folder name")
        if not force:
            raise InputError(f"{path}: already exists; give --force to replace it, or another folder name")
        real = p.resolve()
        for q in inputs:
            if q is not None and Path(q).exists() and real in Path(q).resolve().parents:
                raise InputError(f"{path}: holds the input {q}; --force would delete it. Write the report elsewhere")
        if Path.cwd().resolve() == real or real in Path.cwd().resolve().parents:
            raise InputError(f"{path}: is the current folder (or holds it); write the report elsewhere")
    return p


@contextlib.contextmanager
def atomic_folder(path: str | Path) -> Iterator[Path]:
    """Yield a fresh hidden sibling folder of ``path``; on success it replaces ``path``, on failure it is removed."""
    p = Path(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.resolve().parent))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        if p.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".old", dir=p.resolve().parent))
            os.rename(p, old / p.name)
            try:
                os.rename(tmp, p)
            except BaseException:
                os.rename(old / p.name, p)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, p)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
