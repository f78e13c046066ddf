"""Reading the user's input files: one set of checks for every loader (TOML joints, CSVs, plug-ins)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import BearingtradeError


def read_input(path: str | Path, error: type[BearingtradeError], kind: str) -> bytes:
    """The bytes of an input file, or ``error`` naming the path and what is wrong.

    Parameters
    ----------
    path : str or Path
        The file (a pipe or process substitution such as ``<(...)`` works too).
    error : type
        The error class to raise (:class:`~bearingtrade.errors.ConfigError`, ``DataError`` ...).
    kind : str
        What the file should be, for the message ("a TOML file", "a CSV file", "a plug-in file").
    """
    p = Path(path)
    if not p.exists():
        raise error(f"{p}: file not found")
    if p.is_dir():
        raise error(f"{p}: is a directory, not {kind}")
    try:
        return p.read_bytes()
    except OSError as exc:
        raise error(f"{p}: cannot read: {exc.strerror or exc}") from None


#: Byte-order marks of the wide Unicode encodings, longest first (UTF-32 LE starts like UTF-16 LE).
_WIDE_BOMS = ((b"\x00\x00\xfe\xff", "UTF-32 BE", "utf-32-be"), (b"\xff\xfe\x00\x00", "UTF-32 LE", "utf-32-le"),
              (b"\xfe\xff", "UTF-16 BE", "utf-16-be"), (b"\xff\xfe", "UTF-16 LE", "utf-16-le"))
#: (name, codec, code-unit width, position of the low byte): how ASCII text looks in each wide encoding.
_WIDE = (("UTF-32 LE", "utf-32-le", 4, 0), ("UTF-32 BE", "utf-32-be", 4, 3),
         ("UTF-16 LE", "utf-16-le", 2, 0), ("UTF-16 BE", "utf-16-be", 2, 1))
#: Share of code units that must be "ASCII with zero high bytes" for the NUL pattern to count as certain.
_WIDE_SHARE = 0.9
#: Bytes that Windows-1252 leaves undefined: text holding them is not cp1252 either.
_CP1252_UNDEFINED = frozenset(b"\x81\x8d\x8f\x90\x9d")


def wide_encoding(data: bytes) -> tuple[str, str, str] | None:
    """``(name, codec, how)`` when ``data`` is certainly UTF-16 or UTF-32 text, else None.

    Certain means: a UTF-16/32 byte-order mark after which the bytes decode to mostly-ASCII text,
    or, without a mark, the NUL pattern of mostly-ASCII text (for UTF-16 LE every second byte zero; at least 90 % of
    the first 4096 code units are a non-zero ASCII byte padded with zeros), a whole number of
    code units, a clean decode and no NUL character in the decoded text. A CSV or TOML file is
    almost all ASCII (names, digits, separators), so a genuine wide file always meets it, and a
    UTF-8 or 8-bit file never does (it has no NUL bytes at all).
    """
    for bom, name, codec in _WIDE_BOMS:
        if data.startswith(bom):
            try:
                text = data[len(bom):].decode(codec)
            except UnicodeDecodeError:
                continue
            if "\x00" not in text and _mostly_ascii(text):
                return name, codec, "byte-order mark"
    head = data[:4096]
    if b"\x00" not in head:
        return None
    for name, codec, width, low in _WIDE:
        if len(data) % width:
            continue
        units = np.frombuffer(head[:len(head) - len(head) % width], dtype=np.uint8).reshape(-1, width)
        if not units.size:
            continue
        high = np.delete(units, low, axis=1)
        ascii_units = (units[:, low] > 0) & (units[:, low] < 128) & ~high.any(axis=1)
        if ascii_units.mean() < _WIDE_SHARE:
            continue
        try:
            text = data.decode(codec)
        except UnicodeDecodeError:
            continue
        if "\x00" not in text:
            return name, codec, "no byte-order mark; told by its NUL bytes"
    return None


def _mostly_ascii(text: str) -> bool:
    """At least half the characters ASCII: true of any CSV or TOML (names, digits, separators), false of
    ASCII bytes decoded as UTF-16 (which gives CJK characters)."""
    head = text[:4096]
    return not head or sum(c.isascii() for c in head) >= 0.5 * len(head)


def eight_bit_guess(data: bytes) -> str | None:
    """A description of ``data`` as Windows-1252 / Latin-1 text when it is not UTF-8 but reads as that.

    It is a guess, never certain (any 8-bit code page reads any bytes): used to name the likely
    encoding in a refusal, with the first such byte and the character it would be.
    """
    if b"\x00" in data:
        return None
    a = np.frombuffer(data, dtype=np.uint8)
    high = np.flatnonzero(a >= 0x80)
    if not high.size or np.isin(a[high], list(_CP1252_UNDEFINED)).any():
        return None
    bad = int(high[0])
    line = data.count(b"\n", 0, bad) + 1
    char = data[bad:bad + 1].decode("cp1252")
    return f"byte 0x{data[bad]:02X} on line {line} reads as {char!r} in Windows-1252 (cp1252) or Latin-1"


def encoding_error(data: bytes, path: str | Path, exc: UnicodeDecodeError, wide_ok: bool) -> str:
    """Why ``data`` is not UTF-8, naming the encoding it looks like and how to convert it.

    ``wide_ok`` says whether the caller reads UTF-16/32 itself (then it is only named here when
    the pattern was not certain).
    """
    p = Path(path)
    base = f"{p}: not UTF-8 text ({exc.reason} at byte {exc.start})"
    if data.startswith(b"PK\x03\x04"):
        return base + ": it is a zip archive (an Excel .xlsx workbook?); export the sheet as CSV (UTF-8)"
    wide = wide_encoding(data)
    if wide is not None and not wide_ok:
        return (base + f": it is {wide[0]} ({wide[2]}); save it as UTF-8, e.g. "
                f"`iconv -f {wide[1].upper()} -t UTF-8 {_quoted(p.name)} > converted{p.suffix}`")
    broken = next((name for bom, name, _ in _WIDE_BOMS if data.startswith(bom)), None)
    if broken is not None and wide is None:
        return base + (f": it starts with a {broken} byte-order mark but is not {broken} text (truncated, "
                       f"corrupt, or a stray mark?); save it as UTF-8")
    guess = eight_bit_guess(data)
    if guess is not None:
        return (base + f": it looks like an 8-bit encoding ({guess}), which cannot be told for sure from the "
                f"bytes; save it as UTF-8, e.g. `iconv -f WINDOWS-1252 -t UTF-8 {_quoted(p.name)} > "
                f"converted{p.suffix}` if it is Windows-1252")
    if b"\x00" in data[:4096]:
        return base + ": it holds NUL bytes but no clear UTF-16/UTF-32 pattern (a binary file?); save it as UTF-8 text"
    return base + "; save it as UTF-8"


def _quoted(name: str) -> str:
    import shlex
    return shlex.quote(name)


def decode_text(data: bytes, path: str | Path, error: type[BearingtradeError]) -> str:
    """UTF-8 text of an input file, without a byte-order mark; ``error`` if it is not UTF-8.

    TOML and Python source are UTF-8 by their own specifications, so a file in another encoding
    is refused with the encoding named (:func:`encoding_error`) and how to convert it.
    """
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(encoding_error(data, path, exc, wide_ok=False)) from None
    if "\x00" in text:
        wide = wide_encoding(data)
        if wide is not None:
            exc = UnicodeDecodeError("utf-8", data, data.index(b"\x00"), data.index(b"\x00") + 1, "NUL byte")
            raise error(encoding_error(data, path, exc, wide_ok=False)) from None
    return text
