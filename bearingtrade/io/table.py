"""Fast, dialect-aware reading of measurement CSV tables.

:func:`read_table` returns the header, every numeric column as a float array, every
text (label) column, and the source line number of each data row. It keeps every rule
of the original pure-Python loader and adds delimiters and decimal commas.

File rules (both paths below apply them identically)
----------------------------------------------------
* UTF-8, with or without a BOM; UTF-16/32 when certain (:func:`bearingtrade.files.wide_encoding`,
  read as its UTF-8 twin with a note); ``\\n``, ``\\r\\n`` or ``\\r`` line ends. Line numbers
  count physical lines from 1, as an editor shows them.
* A line whose first non-blank character is ``#`` is a comment; a line holding nothing
  but blanks and delimiters is blank. Both are skipped anywhere in the file.
* The first other line is the header. Its names are stripped; an empty or duplicate
  name is refused. Every data row must have as many cells as the header.
* Cells are stripped. A column is *text* (labels) when every cell is non-empty and none
  is a number; any other column is numeric, and then a blank cell, a non-number, a
  non-finite number (``nan``, ``inf``, ``1e400``) or a number beyond ``max_magnitude``
  is refused with the file, line, column and cell.
* Double quotes follow the CSV rules (a quoted cell may hold the delimiter or a line
  break; its line number is the line where the record ends).

Dialects (no guessing: every choice below is a rule, and a file that fits none is refused)
---------------------------------------------------------------------------------------
* **Delimiter**: taken from the header line alone. Exactly one of ``,`` ``;`` and TAB
  appearing there (outside quotes) is the delimiter. None of them: a one-column file
  (delimiter ``,``). More than one: refused (give ``delimiter``).
* **Decimal separator** of a ``;``- or TAB-delimited file: a decimal comma if some
  numeric cell is a number written with a comma (``1,5``) and none with a point; a
  point otherwise. Commas in some numbers and points in others: refused, naming one
  cell of each. A comma-delimited file always has decimal points: a quoted ``"1,5"`` in
  it is refused as a decimal comma in a comma-delimited file.
* A number with both a point and a comma (``1.234,5``, ``1,234.5``) is refused:
  thousands separators are not supported. A lone point (``1.000``) is a decimal point
  unless the file uses decimal commas, where it is refused as a mixed separator.
* A comma-delimited file whose rows have more cells than the header gets a hint that
  the commas may be decimal commas: for a one-column header (``breakaway_deg`` then
  ``54,2``) this cannot be told from a missing header name, so it is refused with both
  readings and the fix (``decimal=','``), never silently guessed.
* ``delimiter=`` and ``decimal=`` override the rules (``decimal=','`` is refused for a
  comma-delimited header, where it cannot work).

Speed
-----
The fast path splits the file into lines with numpy (one pass over the bytes), finds
comments, blanks and the header vectorised, and parses the numeric columns with
numpy's C parser (:func:`numpy.loadtxt`; decimal commas are turned into points with one
:meth:`bytes.translate`). It never reports a cell error it cannot place exactly: on any
doubt (quotes, a parse failure, a row-count mismatch, mixed separators) it gives way to
the exact path, a chunked :mod:`csv` reader that applies the rules above cell by cell
(vectorised per chunk) and names the first offending line. Both paths return identical
tables for every file the fast path accepts (tested).
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import DataError
from ..files import encoding_error, wide_encoding

#: numpy's string ufuncs (numpy >= 2); np.char gives the same functions on numpy 1.24-1.26
_strings = getattr(np, "strings", np.char)

#: Delimiters a table may use, with the names messages give them.
DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab"}
#: Decimal separators, with their names.
DECIMAL_NAMES = {".": "decimal point", ",": "decimal comma"}
#: Largest |cell| accepted by default. Squares and products of such numbers stay finite in
#: float64 (1e100**3 = 1e300), so nothing downstream overflows; every physical quantity of a
#: bearing joint in SI units is many orders below it.
MAX_MAGNITUDE = 1e100
#: How messages name the two dialect options (the CLI spells them the same way).
OPTION = {"delimiter": "--delimiter", "decimal": "--decimal"}
#: Longest column name accepted (after stripping): longer is a corrupt header, and would flood every message.
MAX_NAME_CHARS = 200
#: Rows parsed per chunk by the exact path (bounds its memory).
CHUNK_ROWS = 1 << 16

_BOM = b"\xef\xbb\xbf"
#: ASCII whitespace that ``str.strip`` removes (``\r`` and ``\n`` end lines).
_WS = b" \t\x0b\x0c\x1c\x1d\x1e\x1f"
_CANDIDATES = (",", ";", "\t")

# cell kinds of the exact path
_PLAIN, _POINT, _COMMA, _BOTH, _TEXT, _BLANK = range(6)


def _byte_table(chars: bytes) -> np.ndarray:
    t = np.zeros(256, dtype=bool)
    t[list(chars)] = True
    return t


_NUMBER_ALPHABET = np.zeros(129, dtype=bool)   # characters a number can contain; 128 = any non-ASCII
_NUMBER_ALPHABET[[ord(c) for c in "0123456789+-.,eE_iInNfFtTyYaA "]] = True
_NUMBER_ALPHABET[0] = _NUMBER_ALPHABET[128] = True


@dataclass(frozen=True)
class Dialect:
    """How a table is written: its cell delimiter and its decimal separator."""

    delimiter: str = ","
    decimal: str = "."

    def describe(self) -> str:
        """``"semicolon-delimited, decimal comma"``."""
        return f"{DELIMITER_NAMES[self.delimiter]}-delimited, {DECIMAL_NAMES[self.decimal]}"


@dataclass
class Table:
    """A CSV table as read: header, numeric and text columns, and the line of each row.

    ``numeric`` maps a column name to a float64 array, ``text`` to a numpy str array
    (stripped cells), both with one entry per data row; ``lines[i]`` is the 1-based line
    of the file on which row ``i`` ends.
    """

    path: Path
    header: list[str]
    numeric: dict[str, np.ndarray]
    text: dict[str, np.ndarray]
    lines: np.ndarray
    dialect: Dialect
    notes: list[str] = field(default_factory=list)
    #: model column -> the header as written, for columns read with a unit (:mod:`bearingtrade.io.columns`)
    source: dict[str, str] = field(default_factory=dict)
    #: how each header with a unit was read (:meth:`bearingtrade.io.columns.ColumnReading.to_dict`)
    columns_read: list[dict] = field(default_factory=list)

    def label(self, column: str) -> str:
        """A column as messages name it: ``'torque [mN*m]' (read as torque_Nm)``, or ``'torque_Nm'``."""
        h = self.source.get(column)
        return f"{h!r} (read as {column})" if h is not None and h != column else repr(column)

    @property
    def n(self) -> int:
        """Number of data rows."""
        return int(self.lines.size)

    def check_range(self, column: str, low: float = -math.inf, high: float = math.inf, *, unit: str = "",
                    low_inclusive: bool = True, high_inclusive: bool = True, what: str = "") -> None:
        """Refuse the first row whose value lies outside ``[low, high]`` (vectorised).

        Parameters
        ----------
        column : str
            A numeric column.
        low, high : float
            The valid range [unit of the column].
        unit : str
            The unit, for the message.
        low_inclusive, high_inclusive : bool
            Whether the bounds themselves are valid.
        what : str
            An explanation appended to the message (e.g. the likely unit slip).

        Raises
        ------
        DataError
            naming the file, the line, the column, the value and the valid range, e.g.
            ``d.csv: line 7, column 'axial_preload_N': 1e+308 N is outside the valid range (0, 1e+06] N``.
        """
        v = self.numeric[column]
        below = v < low if low_inclusive else v <= low
        above = v > high if high_inclusive else v >= high
        bad = np.flatnonzero(below | above)
        if bad.size:
            i = int(bad[0])
            u = f" {unit}" if unit else ""
            rng = f"{'[' if low_inclusive else '('}{low:g}, {high:g}{']' if high_inclusive else ')'}"
            raise DataError(f"{self.path}: line {int(self.lines[i])}, column {self.label(column)}: {v[i]:g}{u} is outside "
                            f"the valid range {rng}{u}{'; ' + what if what else ''}")


# ----------------------------------------------------------------------------- cells

def number_kind(cell: str) -> int:
    """Classify one stripped cell: plain number, point number, comma number, both separators, text, blank.

    A number is what Python's ``float`` reads (``1e-3``, ``inf``, ``1_000``); with its
    comma read as a point it is a comma number (``1,5``); with a point and a comma that
    reads as a number once one of them is taken as a thousands separator, "both".

    Parameters
    ----------
    cell : str
        A stripped cell.

    Returns
    -------
    int
        One of the module's kind codes (plain, point, comma, both, text, blank).
    """
    if not cell:
        return _BLANK
    try:
        float(cell)
        return _POINT if "." in cell else _PLAIN
    except ValueError:
        pass
    if "," in cell:
        try:
            float(cell.replace(",", "."))
            return _COMMA
        except ValueError:
            pass
        if "." in cell:
            for guess in (cell.replace(".", "").replace(",", "."), cell.replace(",", "")):
                try:
                    float(guess)
                    return _BOTH
                except ValueError:
                    pass
    return _TEXT


def _is_number_like(cell: str) -> bool:
    return number_kind(cell) in (_PLAIN, _POINT, _COMMA, _BOTH)


def _first_number_like(cells: np.ndarray) -> int | None:
    """Index of the first cell of a str array that reads as a number (any separator), else None."""
    n = cells.size
    if n == 0:
        return None
    cells = np.ascontiguousarray(cells)
    width = cells.dtype.itemsize // 4
    if width == 0:  # every cell is empty: none is a number
        return None
    codes = cells.view(np.uint32).reshape(n, width)
    for lo in range(0, n, CHUNK_ROWS):
        block = np.minimum(codes[lo:lo + CHUNK_ROWS], 128)
        for i in np.flatnonzero(_NUMBER_ALPHABET[block].all(axis=1)).tolist():
            if _is_number_like(str(cells[lo + i])):
                return lo + i
    return None


def _parse(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """float() of every cell of a str array: values and a mask of the cells that are numbers."""
    try:
        return cells.astype(np.float64), np.ones(cells.size, dtype=bool)
    except ValueError:
        pass
    vals = np.full(cells.size, np.nan)
    ok = np.zeros(cells.size, dtype=bool)
    for i, c in enumerate(cells.tolist()):
        try:
            vals[i] = float(c)
            ok[i] = True
        except ValueError:
            pass
    return vals, ok


def _classify(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Kinds (see :func:`number_kind`) and values (either separator) of a stripped str array."""
    n = cells.size
    kinds = np.full(n, _TEXT, dtype=np.int8)
    vals = np.full(n, np.nan)
    blank = cells == ""
    kinds[blank] = _BLANK
    idx = np.flatnonzero(~blank)
    if not idx.size:
        return kinds, vals
    sub = cells[idx]
    v, ok = _parse(sub)
    point = _strings.find(sub, ".") >= 0
    kinds[idx[ok]] = np.where(point[ok], _POINT, _PLAIN)
    vals[idx[ok]] = v[ok]
    comma = ~ok & (_strings.find(sub, ",") >= 0)
    if comma.any():
        cidx = idx[comma]
        v2, ok2 = _parse(_strings.replace(sub[comma], ",", "."))
        kinds[cidx[ok2]] = _COMMA
        vals[cidx[ok2]] = v2[ok2]
        for i in cidx[~ok2 & point[comma]].tolist():
            if number_kind(str(cells[i])) == _BOTH:
                kinds[i] = _BOTH
    return kinds, vals


# ----------------------------------------------------------------------------- messages

def show_cell(cell: str) -> str:
    """A cell for a message: its repr, or for one longer than :data:`MAX_NAME_CHARS` its start and length."""
    return repr(cell) if len(cell) <= MAX_NAME_CHARS else f"{cell[:40]!r}... ({len(cell)} characters)"


def _hint(option: str, value: str) -> str:
    return f"{OPTION[option]} {value!r}"


def _cell_message(p: Path, line: int, name: str, cell: str, kind: str, dialect: Dialect,
                  mag: float = MAX_MAGNITUDE) -> str:
    where = f"{p}: line {line}, column {name!r}: "
    if kind == "text" and len(cell) > MAX_NAME_CHARS:
        return where + f"{show_cell(cell)} is not a number"
    if kind == "blank":
        return where + "blank cell"
    if kind == "nonfinite":
        return where + f"{cell!r} is not a finite number"
    if kind == "huge":
        return where + f"{cell!r} is outside the range of numbers accepted (|x| <= {mag:g})"
    if kind == "both":
        return where + (f"{cell!r} has both a decimal point and a comma: thousands separators are not "
                        f"supported; write the number without them")
    if kind == "comma":
        if dialect.delimiter == ",":
            return where + (f"{cell!r} has a decimal comma, but the file is comma-delimited; save it with "
                            f"decimal points, or with ';' as the delimiter")
        return where + (f"{cell!r} has a decimal comma, but the file is read with decimal points "
                        f"({dialect.describe()}); use points, or give {_hint('decimal', ',')}")
    if kind == "point":
        return where + (f"{cell!r} has a decimal point, but the file is read with decimal commas "
                        f"({dialect.describe()}); use commas throughout, or give {_hint('decimal', '.')}")
    return where + f"{cell!r} is not a number"


def _ragged_message(p: Path, line: int, ncells: int, ncols: int, dialect: Dialect, raw: str) -> str:
    cell_word = "cell" if ncells == 1 else "cells"
    msg = f"{p}: line {line} has {ncells} {cell_word}, the header has {ncols}"
    d = dialect.delimiter
    hints = []
    for other in _CANDIDATES:
        if other != d and other in raw and len(raw.split(other)) == ncols:
            hints.append(f"this line is {DELIMITER_NAMES[other]}-delimited but the header is "
                         f"{DELIMITER_NAMES[d]}-delimited; use one delimiter throughout")
            break
    if not hints and d == "," and ncells > ncols:
        cells = [c.strip() for c in raw.split(",")]
        digits = all(c.lstrip("+-").replace(".", "").isdigit() for c in cells if c)
        if digits and ncols == 1:
            hints.append("a one-column header with commas in the rows: if ',' is a decimal comma (54,2 = 54.2), "
                         f"give {_hint('decimal', ',')}; if it separates columns, name every column in the header")
        elif digits:
            hints.append("if the commas are decimal commas (European format), save the file with ';' as the "
                         "delimiter")
    if not hints:
        hints.append(f"the file is read as {DELIMITER_NAMES[d]}-delimited, from its header")
    return msg + " (" + "; ".join(hints) + ")"


# ----------------------------------------------------------------------------- lines

def _skip_chars(buf: bytes, a: np.ndarray, starts: np.ndarray, ends: np.ndarray, chars: bytes) -> np.ndarray:
    """Position of the first byte of each line that is not one of ``chars`` (its end if none)."""
    table = _byte_table(chars)
    pos = starts.copy()
    act = np.flatnonzero(pos < ends)
    for _ in range(16):  # vectorised over the lines still inside their run of `chars`
        if not act.size:
            return pos
        act = act[table[a[pos[act]]]]
        pos[act] += 1
        act = act[pos[act] < ends[act]]
    for i in act.tolist():  # the few lines with a long run (e.g. many empty cells)
        pos[i] = ends[i] - len(buf[pos[i]:ends[i]].lstrip(chars))
    return pos


class _Lines:
    """Line starts and ends of a normalised buffer (``\\n`` ends only) and their classes."""

    def __init__(self, buf: bytes):
        self.buf = buf
        self.a = a = np.frombuffer(buf, dtype=np.uint8)
        nl = np.flatnonzero(a == 10)
        starts = np.empty(nl.size + 1, dtype=np.int64)
        starts[0] = 0
        starts[1:] = nl + 1
        ends = np.empty_like(starts)
        ends[:-1] = nl
        ends[-1] = a.size
        if nl.size and starts[-1] == a.size:  # the final newline ends the last line
            starts, ends = starts[:-1], ends[:-1]
        self.starts, self.ends = starts, ends

    def first_chars(self, skip: bytes, rows: np.ndarray | None = None) -> np.ndarray:
        """The first byte not in ``skip`` of each line (of the lines ``rows``); -1 where there is none."""
        starts = self.starts if rows is None else self.starts[rows]
        ends = self.ends if rows is None else self.ends[rows]
        pos = _skip_chars(self.buf, self.a, starts, ends, skip)
        inside = pos < ends
        out = np.full(pos.size, -1, dtype=np.int16)
        out[inside] = self.a[pos[inside]]
        return out

    def data_rows(self, h: int, delim: str) -> np.ndarray:
        """Indices of the data lines after the header ``h``: not comments, not blank (one vectorised pass)."""
        dch = delim.encode()
        rows = np.arange(h + 1, self.starts.size)
        c = self.first_chars(_WS.replace(dch, b""), rows)
        keep = (c != ord("#")) & (c >= 0)
        maybe = np.flatnonzero(c == dch[0])  # starts with the delimiter: blank if nothing but delimiters follow
        if maybe.size:
            keep[maybe[self.first_chars(_WS + dch, rows[maybe]) < 0]] = False
        return rows[keep]

    def text(self, i: int) -> str:
        return self.buf[self.starts[i]:self.ends[i]].decode("utf-8", errors="replace")


def _count_outside_quotes(line: str, ch: str) -> int:
    if '"' not in line:
        return line.count(ch)
    return sum(part.count(ch) for k, part in enumerate(line.split('"')) if k % 2 == 0)


def _choose_dialect(p: Path, header_line: str, line_no: int, delimiter: str | None,
                    decimal: str | None) -> tuple[str, str | None]:
    if delimiter is not None and delimiter not in DELIMITER_NAMES:
        raise DataError(f"delimiter must be one of {', '.join(map(repr, DELIMITER_NAMES))}, not {delimiter!r}")
    if decimal is not None and decimal not in DECIMAL_NAMES:
        raise DataError(f"decimal must be '.' or ',', not {decimal!r}")
    present = [d for d in _CANDIDATES if _count_outside_quotes(header_line, d)]
    if delimiter is None:
        if len(present) > 1:
            names = " and ".join(f"{DELIMITER_NAMES[d]}s" for d in present)
            raise DataError(f"{p}: line {line_no}: the header holds {names}, so the delimiter is ambiguous; "
                            f"give it explicitly ({' or '.join(_hint('delimiter', d) for d in present)})")
        delimiter = present[0] if present else ","
        if not present and decimal == ",":
            delimiter = ";"  # one column: nothing to split, and a comma is then a decimal comma
    if delimiter == "," and decimal == ",":
        raise DataError(f"{p}: {_hint('decimal', ',')} cannot be used with a comma-delimited file (line {line_no} "
                        f"is the header); save it with ';' as the delimiter")
    return delimiter, decimal


def _check_header(p: Path, header: list[str]) -> None:
    seen = set()
    for i, name in enumerate(header):
        if not name:
            raise DataError(f"{p}: column {i + 1} of the header has no name")
        if len(name) > MAX_NAME_CHARS:
            raise DataError(f"{p}: column {i + 1} of the header is a name of {len(name)} characters "
                            f"({name[:40]!r}...); a column name has at most {MAX_NAME_CHARS}")
        if name in seen:
            raise DataError(f"{p}: duplicate column {name!r} in the header")
        seen.add(name)


def _read_bytes(p: Path) -> bytes:
    if not p.exists():
        raise DataError(f"{p}: file not found")
    if p.is_dir():
        raise DataError(f"{p}: is a directory, not a CSV file")
    try:
        return p.read_bytes()  # also reads pipes and process substitution (/dev/fd/N)
    except OSError as exc:
        raise DataError(f"{p}: cannot read: {exc.strerror or exc}") from None


# ----------------------------------------------------------------------------- public entry

def read_table(path: str | Path, *, delimiter: str | None = None, decimal: str | None = None,
               max_magnitude: float | None = MAX_MAGNITUDE, first: Sequence[str] = ()) -> Table:
    """Read a CSV table (see the module docstring for every rule).

    Parameters
    ----------
    path : str or Path
        The file; a pipe or ``/dev/fd/N`` (process substitution) works too.
    delimiter : {None, ',', ';', '\\t'}
        Cell delimiter; None takes it from the header.
    decimal : {None, '.', ','}
        Decimal separator; None applies the rules of the module docstring.
    max_magnitude : float or None
        Largest accepted ``|cell|`` (default :data:`MAX_MAGNITUDE`); None disables the guard.
        Per-column ranges are the caller's, with :meth:`Table.check_range`.
    first : sequence of str
        Columns whose cell errors are reported first (e.g. the measured column); the rest
        follow in header order, each at its first bad row.

    Returns
    -------
    Table

    Raises
    ------
    DataError
        naming the file, and the line and column where there is one.
    """
    p = Path(path)
    raw = _read_bytes(p)
    encoding_note = None
    if raw.startswith(_BOM):
        raw = raw[3:]
    elif b"\x00" in raw[:4096] and (wide := wide_encoding(raw)) is not None:
        # UTF-16/32 (an Excel "Unicode text" export): certain from its mark or NUL pattern, so read it
        raw = raw.decode(wide[1]).lstrip("\ufeff").encode("utf-8")
        encoding_note = f"read as {wide[0]} text ({wide[2]})"
    if not raw.isascii():
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise DataError(encoding_error(raw, p, exc, wide_ok=True)) from None
    buf = raw.replace(b"\r\n", b"\n").replace(b"\r", b"\n") if b"\r" in raw else raw
    found = _find_header(buf)
    if found is None:
        raise DataError(f"{p}: the file is empty; expected a header row and data rows")
    h, h_start, h_end = found
    header_line = buf[h_start:h_end].decode("utf-8", errors="replace")
    delim, dec = _choose_dialect(p, header_line, h + 1, delimiter, decimal)
    mag = math.inf if max_magnitude is None else float(max_magnitude)
    table = None
    with _field_limit(len(buf)):  # a cell may be as long as the file (a 200 000-character header name)
        if b'"' not in buf and b"\x00" not in buf:
            table = _fast(p, buf, h, h_end, header_line, delim, dec, list(first), mag)
        if table is None:
            table = _exact(p, raw.decode("utf-8"), h + 1, delim, dec, list(first), mag)
    if encoding_note:
        table.notes.append(encoding_note)
    if table.dialect != Dialect():
        table.notes.append(f"read as {table.dialect.describe()}")
    return table


@contextlib.contextmanager
def _field_limit(size: int):
    """Let :mod:`csv` read cells up to ``size`` characters (its default limit is 131 072), then restore it.

    The text is already in memory, so no cell can be longer than it: the raised limit costs nothing.
    """
    old = csv.field_size_limit()
    csv.field_size_limit(max(old, min(size + 1, sys.maxsize)))
    try:
        yield
    finally:
        csv.field_size_limit(old)


def _find_header(buf: bytes) -> tuple[int, int, int] | None:
    """(index, start, end) of the first line that is neither a comment nor blank under any candidate delimiter."""
    pos, i, n = 0, 0, len(buf)
    while pos < n:
        end = buf.find(b"\n", pos)
        end = n if end < 0 else end
        line = buf[pos:end].lstrip(_WS)
        if line and not line.startswith(b"#") and line.strip(_WS + b",;\t"):
            return i, pos, end
        i, pos = i + 1, end + 1
    return None


def _first_errors(header, order, values_of, bad_of):
    """(column, row) of the first bad cell, columns in ``order`` then header order."""
    seen = []
    for name in list(order) + header:
        if name in seen or name not in values_of:
            continue
        seen.append(name)
        bad = bad_of(name)
        if bad is not None:
            return name, bad
    return None


def _fast(p: Path, buf: bytes, h: int, h_end: int, header_line: str, delim: str, dec: str | None,
          first: list[str], mag: float, allow_quick: bool = True) -> Table | None:
    """numpy's C parser on the clean numeric columns; None when the exact path must decide.

    Quick mode (no ``#`` after the header): every physical line after the header is taken
    as a row, which loadtxt's row count then proves (it skips only empty and blank lines);
    otherwise the lines are classified vectorised (:class:`_Lines`).
    """
    dch = delim.encode()
    header = [c.strip() for c in next(csv.reader([header_line], delimiter=delim))]
    ncols = len(header)
    data_start = min(h_end + 1, len(buf))
    lines: _Lines | None = None
    quick = allow_quick and buf.find(b"#", data_start) < 0
    retry = (lambda: _fast(p, buf, h, h_end, header_line, delim, dec, first, mag, False)) if quick else (lambda: None)
    if quick:
        nphys = buf.count(b"\n", data_start) + (1 if len(buf) > data_start and not buf.endswith(b"\n") else 0)
        if nphys == 0:
            return None
        idx = np.arange(h + 1, h + 1 + nphys, dtype=np.int64)
        first_end = buf.find(b"\n", data_start)
        first_row = buf[data_start:first_end if first_end >= 0 else len(buf)].decode("utf-8", errors="replace")
        region, skip = buf, h + 1
        ndelim = buf.count(dch, data_start)
    else:
        lines = _Lines(buf)
        idx = lines.data_rows(h, delim)
        if not idx.size:
            return None
        first_row = lines.text(int(idx[0]))
        others = np.setdiff1d(np.arange(h + 1, lines.starts.size), idx, assume_unique=True) \
            if idx.size != lines.starts.size - h - 1 else idx[:0]
        if np.all(lines.starts[others] == lines.ends[others]):  # only empty lines between rows: loadtxt skips them
            region, skip = buf, h + 1
            ndelim = buf.count(dch, data_start)
        else:  # join the runs of data lines
            brk = np.flatnonzero(np.diff(idx) != 1)
            run_lo = np.concatenate(([idx[0]], idx[brk + 1]))
            run_hi = np.concatenate((idx[brk], [idx[-1]]))
            region = b"\n".join(buf[lines.starts[a]:lines.ends[b]] for a, b in zip(run_lo.tolist(), run_hi.tolist()))
            skip = 0
            ndelim = region.count(dch)
    if not first_row.strip(_WS.decode() + delim):
        return retry()  # a blank line first: classify the lines (is there a data row at all?)
    _check_header(p, header)  # there is a data row, so "header only" cannot apply
    cells = [c.strip() for c in first_row.split(delim)]
    if len(cells) != ncols:
        return retry()
    text_cols = [j for j, c in enumerate(cells) if c and not _is_number_like(c)]
    num_cols = [j for j in range(ncols) if j not in text_cols]
    if ndelim != idx.size * (ncols - 1):
        return retry()  # a blank line, or a row with the wrong number of cells (the exact path names it)
    if delim != ",":
        has_comma = region.find(b",", 0 if skip == 0 else data_start) >= 0
        has_point = region.find(b".", 0 if skip == 0 else data_start) >= 0
        if dec is None:
            if not has_comma:
                dec = "."
            elif not has_point and not text_cols:
                dec = ","
            else:
                return None
        if dec == "," and has_point:
            return None
    dec = dec or "."
    dialect = Dialect(delim, dec)
    numbers = region.translate(bytes.maketrans(b",", b".")) if dec == "," and num_cols else region
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            # numpy's notes on empty lines or no data: the row counts are checked below
            warnings.simplefilter("ignore", UserWarning)
            vals = (np.loadtxt(io.BytesIO(numbers), delimiter=delim, comments=None, skiprows=skip,
                               usecols=num_cols if text_cols else None, dtype=np.float64, ndmin=2)
                    if num_cols else np.empty((idx.size, 0)))
            texts = (np.loadtxt(io.BytesIO(region), delimiter=delim, comments=None, skiprows=skip, usecols=text_cols,
                                dtype=str, ndmin=2, encoding="utf-8") if text_cols else None)
    except (ValueError, OverflowError, UnicodeDecodeError):
        return retry() if quick and b"\n\n" in buf[data_start:] else None
    del numbers
    if vals.shape != (idx.size, len(num_cols)) or (texts is not None and texts.shape[0] != idx.size):
        return retry()
    text = {}
    for k, j in enumerate(text_cols):
        col = _strings.strip(texts[:, k])
        if np.any(col == "") or _first_number_like(col) is not None:
            return None  # not a text column after all: the exact path explains
        text[header[j]] = col
    numeric = {header[j]: np.ascontiguousarray(vals[:, k]) for k, j in enumerate(num_cols)}
    del vals

    def bad_of(name):
        v = numeric[name]
        bad = ~np.isfinite(v) | (np.abs(v) > mag)
        return int(np.argmax(bad)) if bad.any() else None

    hit = _first_errors(header, first, numeric, bad_of)
    if hit is not None:
        name, i = hit
        lines = lines or _Lines(buf)
        cell = [c.strip() for c in lines.text(int(idx[i])).split(delim)][header.index(name)]
        kind = "nonfinite" if not np.isfinite(numeric[name][i]) else "huge"
        raise DataError(_cell_message(p, int(idx[i]) + 1, name, cell, kind, dialect, mag))
    ordered = {name: numeric[name] for name in header if name in numeric}
    return Table(p, header, ordered, text, (idx + 1).astype(np.int64), dialect)


class _Column:
    """What the exact path keeps of one column while it reads the chunks."""

    def __init__(self):
        self.kinds: list[np.ndarray] = []
        self.values: list[np.ndarray] = []
        self.cells: list[np.ndarray] | None = []   # kept while the column may still be text
        self.first: dict[int, tuple[int, str]] = {}  # kind -> (row, cell)

    def add(self, cells: np.ndarray, offset: int) -> None:
        kinds, vals = _classify(cells)
        self.kinds.append(kinds)
        self.values.append(vals)
        present = np.unique(kinds)
        for k in present.tolist():
            if k not in self.first:
                i = int(np.argmax(kinds == k))
                self.first[k] = (offset + i, str(cells[i]))
        if self.cells is not None:
            if present.size == 1 and present[0] == _TEXT:
                self.cells.append(cells)
            else:
                self.cells = None


def _exact(p: Path, text: str, header_line: int, delim: str, dec: str | None, first: list[str],
           mag: float) -> Table:
    """The csv module, chunk by chunk, with every rule applied cell by cell (vectorised per chunk)."""
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delim)
    header: list[str] | None = None
    ncols = 0
    dialect0 = Dialect(delim, dec or ".")
    cols: list[_Column] = []
    rows: list[list[str]] = []
    line_chunks: list[np.ndarray] = []
    chunk_lines: list[int] = []
    nrows = 0

    def flush():
        nonlocal nrows, rows, chunk_lines
        if not rows:
            return
        for j, col in enumerate(zip(*rows)):
            cols[j].add(_strings.strip(np.array(col, dtype=str)), nrows)
        line_chunks.append(np.array(chunk_lines, dtype=np.int64))
        nrows += len(rows)
        rows, chunk_lines = [], []

    try:
        for record in reader:
            line = reader.line_num
            if header is None:
                if line < header_line:
                    continue
                header = [c.strip() for c in record]
                ncols = len(header)
                cols = [_Column() for _ in header]
                continue
            if not record or all(not c.strip() for c in record):
                continue
            if record[0].lstrip().startswith("#"):
                continue
            if nrows == 0 and not rows:
                _check_header(p, header)
            if len(record) != ncols:
                raise DataError(_ragged_message(p, line, len(record), ncols, dialect0, delim.join(record)))
            rows.append(record)
            chunk_lines.append(line)
            if len(rows) >= CHUNK_ROWS:
                flush()
    except csv.Error as exc:
        raise DataError(f"{p}: line {reader.line_num}: malformed CSV: {exc}") from None
    flush()
    if header is None:
        raise DataError(f"{p}: the file is empty; expected a header row and data rows")
    if nrows == 0:
        raise DataError(f"{p}: header only, no data rows")
    lines = np.concatenate(line_chunks)
    kinds = {name: np.concatenate(c.kinds) for name, c in zip(header, cols)}
    is_text = {name: bool(np.all(kinds[name] == _TEXT)) for name in header}

    numeric_cols = [j for j, name in enumerate(header) if not is_text[name]]
    if dec is None:
        comma = [(cols[j].first[_COMMA][0], header[j]) for j in numeric_cols if _COMMA in cols[j].first]
        point = [(cols[j].first[_POINT][0], header[j]) for j in numeric_cols if _POINT in cols[j].first]
        if delim == ",":
            dec = "."
        elif comma and point:
            (ic, nc), (ip, np_) = min(comma), min(point)
            tc = cols[header.index(nc)].first[_COMMA][1]
            tp = cols[header.index(np_)].first[_POINT][1]
            raise DataError(f"{p}: the file mixes decimal commas (line {int(lines[ic])}, column {nc!r}: {tc!r}) and "
                            f"decimal points (line {int(lines[ip])}, column {np_!r}: {tp!r}); use one decimal "
                            f"separator throughout, or give it explicitly ({_hint('decimal', ',')} or "
                            f"{_hint('decimal', '.')})")
        else:
            dec = "," if comma else "."
    dialect = Dialect(delim, dec)
    wrong = _POINT if dec == "," else _COMMA
    kind_name = {_BLANK: "blank", _TEXT: "text", _BOTH: "both", _COMMA: "comma", _POINT: "point"}
    numeric: dict[str, np.ndarray] = {}
    text_out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        if is_text[name]:
            text_out[name] = np.concatenate(cols[j].cells)
        else:
            numeric[name] = np.concatenate(cols[j].values)

    def bad_of(name):
        k = kinds[name]
        v = numeric[name]
        with np.errstate(invalid="ignore"):
            bad = np.isin(k, (_BLANK, _TEXT, _BOTH, wrong)) | ~np.isfinite(v) | (np.abs(v) > mag)
        return int(np.argmax(bad)) if bad.any() else None

    hit = _first_errors(header, first, numeric, bad_of)
    if hit is not None:
        name, i = hit
        k = int(kinds[name][i])
        col = cols[header.index(name)]
        if k in (_BLANK, _TEXT, _BOTH, wrong):
            kind = kind_name[k]
        else:
            kind = "nonfinite" if not np.isfinite(numeric[name][i]) else "huge"
        cell = _cell_at(text, delim, int(lines[i]), header.index(name)) if col.first.get(k, (None,))[0] != i \
            else col.first[k][1]
        msg = _cell_message(p, int(lines[i]), name, cell, kind, dialect, mag)
        nums = [col.first[q] for q in (_PLAIN, _POINT, _COMMA) if q in col.first]
        if kind == "text" and nums:
            r, c = min(nums)
            msg += (f" (the column mixes text and numbers, e.g. line {int(lines[r])}: {c!r}; a label column must "
                    f"hold no number, a numeric column no text)")
        raise DataError(msg)
    return Table(p, header, numeric, text_out, lines, dialect)


def _cell_at(text: str, delim: str, line: int, j: int) -> str:
    """The stripped cell of column ``j`` in the record ending on ``line`` (for a message)."""
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delim)
    for record in reader:
        if reader.line_num == line:
            return record[j].strip()
    return ""
