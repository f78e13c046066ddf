"""One JSON document on a stream, at the speed of the data: the writer behind every ``--json``.

A report is a small tree of numbers and text with, for the per-row commands (compare, diagnose,
fit, loop), a few large numpy arrays: one per column of the data, 10^6 long for a 10^6-row file.
Encoding those element by element in Python cost 29 s for 10^6 rows and 1.9 GB. Here
orjson (a compiled encoder that reads numpy arrays directly, see pyproject.toml) writes each
array in one call, and the document is written piece by piece, so that the whole text never
exists at once:

* a value holding no large array is written by one ``orjson.dumps`` call, indented by 2;
* a large 1-D array is written on one line, ``[1.0,2.5,null]``; a large 2-D array one row per line;
* a mapping or list holding a large array is walked, key by key.

The text is strict JSON: NaN and infinities become ``null`` (orjson's rule, the same as the stdlib
path this replaces), keys that are not strings are written as strings, tuples as lists. Numbers are
written in the shortest form that reads back to the same float (as Python's ``repr``).
"""

from __future__ import annotations

import re
from typing import IO, Any

import numpy as np

#: Arrays with more elements than this are written on their own (one line, or a line per row).
LARGE = 4096


def _default(obj: Any) -> Any:
    """What orjson cannot write itself: non-contiguous or exotic numpy arrays, numpy scalars of other kinds."""
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fiub" and obj.dtype.itemsize in (1, 2, 4, 8):
            return np.ascontiguousarray(obj)
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    raise TypeError(f"cannot be written as JSON: {type(obj).__name__}")


_SURROGATE = re.compile("[\ud800-\udfff]")


def _surrogate_escape(m: re.Match) -> str:
    o = ord(m.group())
    return f"\\x{o - 0xDC00:02x}" if 0xDC80 <= o <= 0xDCFF else f"\\u{o:04x}"


def json_text(s: str) -> str:
    r"""``s`` without lone surrogates, which strict JSON parsers refuse: each is written as the tables show it.

    A file name that is not valid UTF-8 (a Latin-1 ``\xe9`` under ``LANG=C``) reaches Python as
    ``'\udce9'`` (os.fsdecode's surrogateescape); it becomes the four characters ``\xe9``, the
    original byte, as in the table. Any other lone surrogate becomes ``\uXXXX`` spelled out.
    """
    return _SURROGATE.sub(_surrogate_escape, s) if _SURROGATE.search(s) else s


def _without_surrogates(obj: Any) -> Any:
    """A copy of ``obj`` whose texts (values and keys) pass :func:`json_text`; arrays are kept as they are."""
    if isinstance(obj, str):
        return json_text(obj)
    if isinstance(obj, dict):
        return {json_text(k) if isinstance(k, str) else k: _without_surrogates(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_without_surrogates(v) for v in obj]
    return obj


def dumps(obj: Any, indent: bool = True) -> bytes:
    """``obj`` as JSON bytes (strict: non-finite numbers are null; lone surrogates spelled out)."""
    import orjson
    opt = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS | (orjson.OPT_INDENT_2 if indent else 0)
    try:
        return orjson.dumps(obj, default=_default, option=opt)
    except orjson.JSONEncodeError as e:  # orjson refuses lone surrogates (a non-UTF-8 file name): escape, retry
        if "surrogates" not in str(e):
            raise
        return orjson.dumps(_without_surrogates(obj), default=_default, option=opt)


def _large(obj: Any) -> bool:
    if isinstance(obj, np.ndarray):
        return obj.size > LARGE
    if isinstance(obj, dict):
        return any(_large(v) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return len(obj) > LARGE or any(_large(v) for v in obj)
    return False


def _array(arr: np.ndarray, out: IO[bytes], pad: bytes) -> None:
    if arr.ndim <= 1:
        out.write(dumps(arr.ravel(), indent=False))
        return
    out.write(b"[")
    for i, row in enumerate(arr.reshape(arr.shape[0], -1) if arr.ndim > 2 else arr):
        out.write((b"," if i else b"") + b"\n" + pad + b"  " + dumps(row, indent=False))
    out.write(b"\n" + pad + b"]")


def _write(obj: Any, out: IO[bytes], level: int) -> None:
    pad = b"  " * level
    if not _large(obj):
        text = dumps(obj)
        out.write(text.replace(b"\n", b"\n" + pad) if level else text)
    elif isinstance(obj, np.ndarray):
        _array(obj, out, pad)
    elif isinstance(obj, dict):
        out.write(b"{")
        for i, (k, v) in enumerate(obj.items()):
            out.write((b"," if i else b"") + b"\n" + pad + b"  " + dumps(str(k)) + b": ")
            _write(v, out, level + 1)
        out.write(b"\n" + pad + b"}")
    elif all(isinstance(v, (int, float, bool, type(None), np.generic)) for v in obj):
        out.write(dumps(list(obj), indent=False))  # a long plain list of numbers: one line, as an array
    else:
        out.write(b"[")
        for i, v in enumerate(obj):
            out.write((b"," if i else b"") + b"\n" + pad + b"  ")
            _write(v, out, level + 1)
        out.write(b"\n" + pad + b"]")


def write_json(doc: Any, out: IO[bytes]) -> None:
    """Write ``doc`` and a newline to the binary stream ``out``, large arrays one call each."""
    _write(doc, out, 0)
    out.write(b"\n")
