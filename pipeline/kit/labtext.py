"""Lab tables as written: delimited-text dialects and the table inside a sheet of rows.

Labs export their data as the test-cell software writes it: ``;`` or tab
delimiters, decimal commas, Latin-1 text, a preamble of metadata lines above
the header, a units row under it, units inside the header names
(``Engine Speed [1/min]``, ``Torque (Nm)``, ``Eng_Spd__rpm``). This module
finds the table in such a file and returns its cells as text, the units the
file states and where everything was found, so :mod:`pipeline.kit.readers` can map
and check the columns as it does for a file in the kit's own dialect.

Every part of the dialect may be stated in ``vehicle.yaml`` (``files: <kind>:
{dialect: ...}``); a stated part always wins. A part that is detected must be
unambiguous: when two readings fit the file equally (two delimiters, both
decimal marks among the numbers, a second row that is half units and half
text) the read stops with an error that says which key to state. Nothing is
guessed.

Detection, in order:

1. **Encoding**: a byte-order mark (UTF-8, UTF-16 LE/BE); UTF-16 without a
   mark from its zero bytes; else UTF-8 if the bytes decode; else Windows-1252,
   which agrees with Latin-1 on every printable character (0xA0-0xFF), if the
   text then holds no control character (another 8-bit encoding would).
2. **Lines**: ``\\r\\n``, ``\\r`` or ``\\n``, as the file has them.
3. **Delimiter**: among ``,``, ``;``, tab and ``|``, the one for which the file
   ends in a block of lines with one field count (at least two fields) that
   starts with a header row: a row with no number in it above the first row
   that has one.
4. **Header, units row, preamble**: the last number-free row of that block
   above the data is the header, unless every filled cell of it is a unit
   pint reads (or a unit-less marker such as ``-``): then it is the units row
   and the row above it the header. Lines above the header are the preamble;
   ``key: value``, ``key=value`` or ``key<delimiter>value`` lines in it are
   kept as the file's metadata.
5. **Decimal mark**: ``,`` when numbers like ``12,5`` occur and none like
   ``12.5`` (a ``,`` delimiter implies ``.``). Numbers that are all of the
   shape ``1,500`` (one to three digits, not starting with 0, a comma, three
   digits) may be 1.5 or 1500: that is unsure, and the error asks for the
   decimal mark (and ``thousands``) to be stated.

Once the decimal mark is known, a number written with the other mark
(``1.500`` in a decimal-comma file) is never read as the other mark means it:
the cell is kept as the table's ``mixed_marks`` and
:mod:`pipeline.kit.readers` refuses it in a numeric column, unless the dialect
states that mark as the ``thousands`` separator; then cells grouped by it
(``1.500``, ``12.345,5``) lose the separators, and any other use of it is refused.

References
----------
RFC 4180, Common Format and MIME Type for Comma-Separated Values (CSV) Files.
"""

from __future__ import annotations

import csv
import dataclasses
import re
import unicodedata
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.errors import KitError

#: delimiters tried when none is stated, in the order of the message
DELIMITERS = (",", ";", "\t", "|")
DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab", "|": "pipe", "whitespace": "whitespace"}

#: encodings a kit may state (``dialect: {encoding: ...}``); Python's codec names are accepted too
ENCODINGS = ("utf-8", "utf-8-sig", "utf-16", "utf-16-le", "utf-16-be", "latin-1", "cp1252")

#: cells a units row or header may hold for a column without a unit
UNITLESS_MARKERS = frozenset({"", "-", "--", "[-]", "(-)", "[]", "()", "1", "#", "n/a", "na", "none", "text", "[text]",
                              "[1]", "(1)", "[#]", "(#)"})

_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")
_COMMA_DECIMAL = re.compile(r"^[+-]?\d*,\d+([eE][+-]?\d+)?$")
_POINT_DECIMAL = re.compile(r"^[+-]?\d*\.\d+([eE][+-]?\d+)?$")
_COMMA_DECIMAL_M = re.compile(r"^[ \t]*[+-]?\d*,\d+(?:[eE][+-]?\d+)?[ \t]*$", re.MULTILINE)
# a comma number that cannot be a thousands group (``12,5``, ``0,125``, ``1500,0``, ``1,5E-03``): a sure decimal comma
_SURE_COMMA_DECIMAL_M = re.compile(r"^[ \t]*(?![+-]?[1-9]\d{0,2},\d{3}[ \t]*$)[+-]?\d*,\d+(?:[eE][+-]?\d+)?[ \t]*$",
                                   re.MULTILINE)
#: a number grouped by thousands separators, by separator: ``1.500``, ``12.345,5`` (``.``); ``1,500.25`` (``,``)
_GROUPED = {".": re.compile(r"^[+-]?[1-9]\d{0,2}(?:\.\d{3})+(?:,\d*)?$"),
            ",": re.compile(r"^[+-]?[1-9]\d{0,2}(?:,\d{3})+(?:\.\d*)?$")}
#: a cell that is a number only if read with the other mark, by the table's decimal mark
_OTHER_MARK_NUMBER = {",": re.compile(r"^[+-]?(?:\d*\.\d+(?:[eE][+-]?\d+)?|[1-9]\d{0,2}(?:\.\d{3})+(?:,\d*)?)$"),
                      ".": re.compile(r"^[+-]?(?:\d*,\d+(?:[eE][+-]?\d+)?|[1-9]\d{0,2}(?:,\d{3})+(?:\.\d*)?)$")}
_POINT_DECIMAL_M = re.compile(r"^[ \t]*[+-]?\d*\.\d+(?:[eE][+-]?\d+)?[ \t]*$", re.MULTILINE)
_LINE_BREAK = re.compile(r"\r\n|\r|\n")
_HEADER_UNIT = (re.compile(r"^(?P<name>.*\S)\s*\[(?P<unit>[^\[\]]*)\]$"),
                re.compile(r"^(?P<name>.*\S)\s*\((?P<unit>[^()]*)\)$"),
                re.compile(r"^(?P<name>.+?)__(?P<unit>[^_].*)$"))
_PREAMBLE_PAIR = re.compile(r"^\s*(?P<key>[^:=]+?)\s*[:=]\s*(?P<value>.*?)\s*$")


@dataclasses.dataclass
class RawTable:
    """A lab table before our columns are mapped.

    Attributes
    ----------
    cells : pandas.DataFrame
        The data cells as text (or numbers, for a logger file), one column per
        header name as the file writes it (stripped), indexed by the row's
        1-based line (text), row (sheet) or sample (log) number.
    units : dict
        Header name -> the unit the file states for it (units row or header
        name), ``None`` where it states none.
    bare : dict
        Header name -> the name without its unit part (``Engine Speed`` for
        ``Engine Speed [1/min]``); the same name where it has none.
    metadata : dict
        ``key -> value`` lines of the preamble (``Cycle: UDDS``).
    where : dict
        How the table was read, for the audit trail: format, encoding,
        delimiter, decimal mark, header line, units line, preamble lines, each
        with ``stated`` or ``detected``.
    line_word : str
        What the index counts in messages: ``line``, ``row`` or ``sample``.
    mixed_marks : dict
        Header name -> ``(line, cell)`` of the first cell that is a number only
        if read with the other decimal mark (``1.500`` in a decimal-comma file)
        or that uses the stated thousands separator out of its groups; a numeric
        column refuses it (:func:`pipeline.kit.readers.read_files`).
    """

    cells: pd.DataFrame
    units: dict[str, str | None]
    bare: dict[str, str]
    metadata: dict[str, str]
    where: dict[str, Any]
    line_word: str = "line"
    mixed_marks: dict[str, tuple[int, str]] = dataclasses.field(default_factory=dict)


# ---------------------------------------------------------------------------
# encoding and lines


def _plausible_text(text: str) -> bool:
    """No control character other than tab and line breaks (an 8-bit misreading would show some)."""
    return not any(unicodedata.category(ch) == "Cc" and ch not in "\t\r\n" for ch in text if ord(ch) >= 0x7F)


def decode(path: Path, data: bytes, stated: str | None = None) -> tuple[str, str, str]:
    """The text of a delimited file and how its encoding was found.

    Parameters
    ----------
    path : Path
        The file, for the error.
    data : bytes
        Its content.
    stated : str, optional
        The kit's ``dialect.encoding``; it always wins.

    Returns
    -------
    text : str
    encoding : str
        The codec used.
    how : str
        ``stated``, ``byte-order mark``, ``detected``.

    Raises
    ------
    KitError
        For bytes the stated encoding cannot decode, or an encoding that cannot
        be told (the message says to state ``dialect.encoding``).
    """
    if stated is not None:
        try:
            return data.decode(stated), stated, "stated"
        except LookupError:
            raise KitError(path, f"an encoding Python knows for dialect.encoding (e.g. {', '.join(ENCODINGS)})",
                           column="dialect.encoding", found=stated) from None
        except UnicodeDecodeError as e:
            line = data.count(b"\n", 0, e.start) + 1
            raise KitError(path, f"text in the stated encoding {stated}", line=line,
                           found=f"byte 0x{data[e.start]:02x}") from None
    if data.startswith(b"\xef\xbb\xbf"):
        return data[3:].decode("utf-8", errors="strict"), "utf-8-sig", "byte-order mark"
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return data.decode("utf-16"), "utf-16", "byte-order mark"
    sample = data[:4096]
    if len(sample) >= 4 and sample.count(b"\x00") >= len(sample) // 4:
        even, odd = sample[0::2].count(b"\x00"), sample[1::2].count(b"\x00")
        codec = "utf-16-le" if odd > even else "utf-16-be"
        try:
            return data.decode(codec), codec, "detected"
        except UnicodeDecodeError:
            pass
    try:
        return data.decode("utf-8"), "utf-8", "detected"
    except UnicodeDecodeError as e:
        first_bad = e.start
    try:
        text = data.decode("cp1252")
    except UnicodeDecodeError:
        text = None
    if text is not None and _plausible_text(text):
        return text, "cp1252", "detected (not UTF-8; Windows-1252, the same as Latin-1 for every printable character)"
    line = data.count(b"\n", 0, first_bad) + 1
    raise KitError(path, "text in an encoding that can be told (UTF-8, UTF-16 or Latin-1/Windows-1252): state "
                         "it as files: <kind>: {dialect: {encoding: ...}} in vehicle.yaml", line=line,
                   found=f"byte 0x{data[first_bad]:02x}")


def split_lines(text: str) -> list[str]:
    """The file's lines, whatever its line endings (a last line break adds no line)."""
    lines = _LINE_BREAK.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return lines


# ---------------------------------------------------------------------------
# units as a file writes them


def header_unit(name: str) -> tuple[str, str | None]:
    """Split a header name into the name and the unit inside it (``Name [unit]``, ``Name (unit)``,
    ``Name__unit``); ``(name, None)`` when it holds none."""
    for pattern in _HEADER_UNIT:
        m = pattern.match(name)
        if m:
            return m.group("name").strip(), m.group("unit").strip()
    return name, None


#: a time column's "unit" cell that names its format (clock times, read as seconds by the reader), not a unit
TIME_FORMATS = frozenset({"hh:mm:ss", "hh:mm:ss.s", "hh:mm:ss.ss", "hh:mm:ss.sss", "hh:mm:ss.fff", "hh:mm:ss,sss",
                          "hh:mm:ss.000", "hh:mm:ss,000", "time of day", "clock", "datetime", "timestamp"})


def clean_unit(unit: str | None) -> str | None:
    """A unit as a file writes it, brackets removed; ``None`` for a unit-less marker or an empty cell."""
    if unit is None:
        return None
    u = unit.strip()
    if u.lower() in UNITLESS_MARKERS or u.lower().strip("[]()") in TIME_FORMATS:
        return None
    if len(u) >= 2 and (u[0], u[-1]) in (("[", "]"), ("(", ")")):
        u = u[1:-1].strip()
        if u.lower() in UNITLESS_MARKERS:
            return None
    return u


def looks_like_unit(cell: str) -> bool:
    """Whether a cell reads as a unit: a unit-less marker, or a unit pint (or a lab spelling) knows."""
    from pipeline import units

    u = clean_unit(cell)
    return u is None or units.known_unit(u)


# ---------------------------------------------------------------------------
# finding the table


def _fields(line: str, delimiter: str) -> list[str]:
    if delimiter == "whitespace":
        return line.split()
    return next(csv.reader([line], delimiter=delimiter), [])


def split_rows(lines: Sequence[str], delimiter: str) -> list[list[str]]:
    """Every line split into its cells (one csv reader over all lines: a log of 10^5 lines in a fraction of
    a second)."""
    if delimiter == "whitespace":
        return [line.split() for line in lines]
    return list(csv.reader(lines, delimiter=delimiter))


def numbered_rows(lines: Sequence[str], delimiter: str) -> tuple[list[list[str]], list[int] | None]:
    """:func:`split_rows` and the 1-based line each row starts on, ``None`` when every row is one line (a
    quoted field may hold a line break: the rows after it start further down)."""
    rows = split_rows(lines, delimiter)
    if len(rows) == len(lines):
        return rows, None
    reader = csv.reader(lines, delimiter=delimiter)
    numbers, last = [], 0
    for _ in reader:
        numbers.append(last + 1)
        last = reader.line_num
    return rows, numbers


def _has_number(cells: Sequence[str]) -> bool:
    return any(_NUMBER.match(c.strip()) for c in cells)


def _filled(row: Sequence[str]) -> bool:
    return any(c.strip() for c in row)


#: rows searched for the header (a header further down is stated: dialect.header_line)
HEADER_SEARCH_ROWS = 2000


def _width(rows: list[list[str]]) -> int:
    """The table's field count: the most common among rows holding a number (the data), at most 200."""
    counts = [len(r) for r in rows[:HEADER_SEARCH_ROWS] if _has_number(r)][-200:]
    if not counts:
        return 0
    return max(sorted(set(counts)), key=counts.count)


def _units_like(row: Sequence[str]) -> bool | None:
    """``True`` when every filled cell reads as a unit, ``False`` when none does, ``None`` when some do."""
    cells = [looks_like_unit(c) for c in row if c.strip()]
    if not cells:
        return False
    if all(cells):
        return True
    return None if 2 * sum(cells) >= len(cells) else False  # a header may hold a word pint knows ("cycle")


def _header_fits(row: Sequence[str], width: int, below: Sequence[str] | None) -> bool:
    """Whether a row has the table's field count: exactly, or but for a trailing delimiter that only the data
    lines (one empty field more in the first data row below) or only the header (an empty last field) carry."""
    if len(row) == width:
        return True
    if len(row) == width - 1:
        return below is not None and len(below) == width and not below[-1].strip()
    return len(row) == width + 1 and not row[-1].strip()


def _find_header(rows: list[list[str]], units_row: bool | None = None,
                 description_rows: int | None = None) -> tuple[int, int | None, int] | None:
    """``(header, units, first_data)``: the first number-free row of the table's width followed by data,
    or by a units row and then data (with ``description_rows`` stated, that many rows between them and
    the data); ``None`` when there is none."""
    width = _width(rows)
    if width < 2:
        return None
    filled = [i for i, r in enumerate(rows[:HEADER_SEARCH_ROWS]) if _filled(r)]
    if description_rows:
        return _find_header_above(rows, filled, width, units_row, description_rows)
    for k, i in enumerate(filled):
        row = rows[i]
        nxt = filled[k + 1] if k + 1 < len(filled) else None
        data_below = next((rows[j] for j in filled[k + 1:k + 3] if _has_number(rows[j])), None)
        if not _header_fits(row, width, data_below) or _has_number(row):
            continue
        if nxt is None:
            return None
        if _has_number(rows[nxt]) and units_row is not True:
            return i, None, nxt
        after = filled[k + 2] if k + 2 < len(filled) else None
        if after is None or not _has_number(rows[after]) or units_row is False:
            continue
        kind = True if units_row else _units_like(rows[nxt])
        if kind is None:
            raise _UnsureUnits(nxt)
        if kind:
            return i, nxt, after
    return None


def _find_header_above(rows: list[list[str]], filled: list[int], width: int, units_row: bool | None,
                       n: int) -> tuple[int, int | None, int] | None:
    """:func:`_find_header` with ``n`` stated rows of descriptions between the header (and its units row,
    when stated or when the row under the header reads as units) and the first data row."""
    for k, i in enumerate(filled):
        rest = filled[k + 1:]
        for has_units in ((units_row,) if units_row is not None else (True, False)):
            j = int(has_units) + n
            if len(rest) <= j or not _has_number(rows[rest[j]]):
                continue
            if not _header_fits(rows[i], width, rows[rest[j]]) or _has_number(rows[i]):
                continue
            if any(_has_number(rows[r]) for r in rest[:j]):
                continue
            if has_units and units_row is None and _units_like(rows[rest[0]]) is not True:
                continue
            return i, (rest[0] if has_units else None), rest[j]
    return None


class _UnsureUnits(Exception):
    """A row under a header that is partly units and partly not."""

    def __init__(self, row: int):
        self.row = row


def _choose_delimiter(path: Path, lines: list[str]) -> str:
    head = lines[:400]
    fits: dict[str, int] = {}  # delimiter -> rows of the table's width under its header
    for d in DELIMITERS:
        rows = split_rows(head, d)
        try:
            found = _find_header(rows)
        except _UnsureUnits as e:
            found = (e.row - 1, None, e.row + 1)
        if found is not None:
            width = len(rows[found[0]])
            fits[d] = sum(len(r) == width for r in rows[found[2]:])
    if fits:
        # a wrong delimiter can find a "header" too, deeper in the file: the table it finds is smaller
        best = max(fits.values())
        fits = {d: n for d, n in fits.items() if n == best}
    if len(fits) == 1:
        return next(iter(fits))
    filled = [line for line in head if line.strip()]
    if not fits and len(filled) == 1:  # a header alone: the delimiter that splits it most
        return max(DELIMITERS, key=lambda d: len(_fields(filled[0], d)))
    if not fits:
        raise KitError(path, "a table: a header row, then rows of numbers with the same number of fields, "
                             "separated by one of comma, semicolon, tab or pipe (state dialect.delimiter, "
                             "dialect.header_line if the file is laid out otherwise)",
                       found="no such table")
    names = " or ".join(DELIMITER_NAMES[d] for d in fits)
    raise KitError(path, f"one delimiter that fits the file (both {names} do): state it as files: <kind>: "
                         "{dialect: {delimiter: ...}} in vehicle.yaml", found=names)


def _preamble_metadata(lines: Sequence[str], delimiter: str) -> dict[str, str]:
    meta: dict[str, str] = {}
    for line in lines:
        text = line.strip().lstrip("#").strip()
        if not text:
            continue
        m = _PREAMBLE_PAIR.match(text)
        if m:
            meta.setdefault(m.group("key").strip(), m.group("value").strip())
            continue
        parts = [p.strip() for p in _fields(text, delimiter)]
        parts = [p for p in parts if p]
        if len(parts) >= 2:
            meta.setdefault(parts[0], parts[1])
    return meta


def locate(path: Path, rows: list[list[str]], *, header_line: int | None = None, units_row: bool | None = None,
           description_rows: int | None = None, word: str = "line") -> tuple[int, int | None, int]:
    """Where the header, the units row and the data are in a list of rows.

    Parameters
    ----------
    path : Path
        The file, for the error.
    rows : list of list of str
        The file's rows split into cells; row ``i`` is line ``i + 1``.
    header_line : int, optional
        The header's 1-based line, as the kit states it.
    units_row : bool, optional
        Whether a units row follows the header, as the kit states it.
    description_rows : int, optional
        Rows between the header (and its units row) and the data that are neither, as the kit states it.
    word : str
        ``line`` or ``row``, for messages.

    Returns
    -------
    header, units, data : int
        0-based row indices: the header, the units row (``None``), the first data row.
    """
    if header_line is not None:
        h = header_line - 1
        if not 0 <= h < len(rows):
            raise KitError(path, f"a header on the stated {word} (dialect.header_line) inside the file",
                           column="dialect.header_line", found=f"{word} {header_line} of {len(rows)}")
        has_units = bool(units_row)
        if units_row is None:
            nxt = rows[h + 1] if h + 1 < len(rows) else []
            has_units = bool(nxt) and not _has_number(nxt) and all(looks_like_unit(c) for c in nxt) and any(
                c.strip() for c in nxt)
        return h, (h + 1 if has_units else None), h + (2 if has_units else 1) + (description_rows or 0)
    filled = []  # the first two filled rows tell a header alone
    for i, r in enumerate(rows):
        if _filled(r):
            filled.append(i)
            if len(filled) == 2:
                break
    if len(filled) == 1 and len(rows[filled[0]]) >= 2 and not _has_number(rows[filled[0]]) and not description_rows:
        return filled[0], None, filled[0] + 1  # a header alone: the reader counts the rows
    try:
        found = _find_header(rows, units_row, description_rows)
    except _UnsureUnits as e:
        raise KitError(path, f"a units row or data on {word} {e.row + 1}: say whether the row under the header "
                             "holds units as files: <kind>: {dialect: {units_row: true}} (or false) in vehicle.yaml",
                       line=e.row + 1, found=[c for c in rows[e.row] if c.strip()]) from None
    if found is None:
        rows_between = (f", {description_rows} {word}(s) of descriptions (dialect.description_rows)"
                        if description_rows else "")
        raise KitError(path, f"a header {word}{rows_between} above rows of numbers with the same number of fields "
                             "(state dialect.header_line if the file is laid out otherwise)", found="no such table")
    return found


def _decimal(path: Path, cells: pd.DataFrame, stated: str | None, delimiter: str) -> tuple[str, str]:
    if stated is not None:
        return stated, "stated"
    if delimiter == ",":
        return ".", "implied by the comma delimiter"
    # one regex scan over each column's cells joined by line breaks, not a Python call per cell
    joined = ["\n".join(cells[c].tolist()) for c in cells.columns]
    comma = any("," in j and _COMMA_DECIMAL_M.search(j) for j in joined)
    point = any("." in j and _POINT_DECIMAL_M.search(j) for j in joined)
    if comma and point:
        raise KitError(path, "one decimal mark: the file has numbers with ',' and with '.': state it as files: "
                             "<kind>: {dialect: {decimal: ','}} (or '.'), and the other mark as thousands: where it "
                             "groups thousands (1.500,5 or 1,500.5), in vehicle.yaml", found="both 12,5 and 12.5 forms")
    if comma and not any("," in j and _SURE_COMMA_DECIMAL_M.search(j) for j in joined):
        # every comma number reads as a thousands group (1,500): 1.5 or 1500, nothing in the file says which
        example = next(m.group(0).strip() for j in joined for m in [_COMMA_DECIMAL_M.search(j)] if m)
        raise KitError(path, "one decimal mark: every number with a ',' is of the form 1,500, which is 1.5 with a "
                             "decimal comma and 1500 with a thousands comma: state it as files: <kind>: {dialect: "
                             "{decimal: ','}} or {dialect: {decimal: '.', thousands: ','}} in vehicle.yaml",
                       found=example)
    return ("," if comma else "."), "detected"


def _group_and_flag(cells: pd.DataFrame, dec: str, thousands: str | None) -> dict[str, tuple[int, str]]:
    """Remove the stated thousands separator from the cells it groups (in place), and return, per column,
    the first cell that is a number only with the other mark, or that holds the separator out of its groups."""
    flagged: dict[str, tuple[int, str]] = {}
    other = "." if dec == "," else ","
    for c in cells.columns:
        col = cells[c]
        if other not in "\n".join(col.tolist()):  # one scan of the column's text (a log's 10^6 cells)
            continue
        stripped = col.str.strip()
        if thousands is not None:
            grouped = stripped.str.match(_GROUPED[thousands])
            if grouped.any():
                col = col.where(~grouped, stripped.str.replace(thousands, "", regex=False))
                cells[c] = col
            stripped = col.str.strip()
            odd = stripped.str.contains(thousands, regex=False) & stripped.str.match(r"^[+-]?[\d.,]+$")
        else:
            odd = stripped.str.match(_OTHER_MARK_NUMBER[dec])
        if odd.any():
            ln = odd.index[odd.to_numpy().argmax()]
            flagged[c] = (int(ln), str(cells.loc[ln, c]))
    return flagged


def table_from_rows(path: Path, rows: list[list[str]], *, numbers: list[int] | None = None,
                    header_line: int | None = None, units_row: bool | None = None, decimal: str | None = None,
                    thousands: str | None = None, delimiter: str = ",", word: str = "line",
                    where: dict | None = None, written_numbers: bool = True,
                    description_rows: int | None = None) -> RawTable:
    """The table in a list of rows of text cells (a delimited file's lines, a sheet's rows).

    Parameters
    ----------
    path : Path
        The file, for errors.
    rows : list of list of str
        The rows split into cells.
    numbers : list of int, optional
        The 1-based line (row) number of each row; ``i + 1`` by default.
    header_line, units_row, decimal : optional
        Stated parts of the dialect (:func:`locate`); ``decimal`` is ``"."`` or ``","``.
    thousands : str, optional
        The stated thousands separator (``"."``, ``","``, the other mark than the decimal one): removed from
        the cells it groups. Without it a number written with the other mark is flagged
        (:attr:`RawTable.mixed_marks`).
    delimiter : str
        The delimiter the rows were split on (a ``,`` implies a ``.`` decimal mark).
    word : str
        What a row number counts in messages (``line``, ``row``).
    where : dict, optional
        What is known already of how the file was read (format, encoding, ...).
    written_numbers : bool
        Whether every cell is text as the lab wrote it (a text file). ``False`` for a sheet, whose stored
        numbers are rendered with a ``.`` whatever the decimal mark of its text cells: nothing is flagged.
    description_rows : int, optional
        Stated rows of descriptions between the header (and its units row) and the data: skipped, their
        line numbers kept in ``where["description_lines"]``.

    Returns
    -------
    RawTable
    """
    where = dict(where or {})
    if header_line is not None and numbers is not None and header_line in numbers:  # a line -> its row
        header_line = numbers.index(header_line) + 1
    numbers = numbers if numbers is not None else list(range(1, len(rows) + 1))
    h, u, d = locate(path, rows, header_line=header_line, units_row=units_row, description_rows=description_rows,
                     word=word)
    header = [c.strip() for c in rows[h]]
    body = rows[d:]
    body_numbers = numbers[d:]
    while body and not any(c.strip() for c in body[-1]):
        body, body_numbers = body[:-1], body_numbers[:-1]
    # a table that starts in the second column (a sheet's table from B1, a line-leading delimiter) has an empty
    # first column: dropped when the header and every data row leave it empty
    lead = 0
    while len(header) > lead + 1 and header[lead] == "" and all(len(r) <= lead or not r[lead].strip() for r in body):
        lead += 1
    if lead:
        header, body = header[lead:], [r[lead:] for r in body]
    # a trailing delimiter on every line (common in spreadsheet exports) is an empty last column
    while header and header[-1] == "" and all(len(r) < len(header) or not r[len(header) - 1].strip() for r in body):
        header.pop()
    for i, row in enumerate(body):
        if len(row) > len(header) and any(c.strip() for c in row[len(header):]):
            raise KitError(path, f"the same number of fields on every {word} as in the header ({len(header)})",
                           line=body_numbers[i], found=f"{len(row)} fields")
        if len(row) < len(header) and any(c.strip() for c in row):
            raise KitError(path, f"the same number of fields on every {word} as in the header ({len(header)})",
                           line=body_numbers[i], found=f"{len(row)} fields")
    for i, name in enumerate(header):
        if name == "":
            raise KitError(path, f"a name for every column of the header (field {i + 1} is empty)",
                           line=numbers[h], found="")
        if name in header[:i]:
            raise KitError(path, f"unique column names in the header (fields {header.index(name) + 1} and {i + 1} "
                                 "are both named so)", column=name, line=numbers[h], found=name)
    width = len(header)
    cells = pd.DataFrame([(r + [""] * width)[:width] for r in body], columns=header, dtype=str,
                         index=pd.Index(body_numbers, name=word))
    dec, how = _decimal(path, cells, decimal, delimiter)
    if thousands is not None and thousands == dec:
        raise KitError(path, f"a thousands separator other than the decimal mark '{dec}' (dialect.thousands)",
                       found=thousands)
    if thousands is not None and not written_numbers:  # a stored 2.125 would read as 2125
        raise KitError(path, "no thousands separator for a workbook (its stored numbers have none; dialect.thousands "
                             "is for text files)", found=thousands)
    mixed = _group_and_flag(cells, dec, thousands) if written_numbers else {}
    if dec == ",":  # in the columns that hold decimal commas, the cells that are such numbers
        for c in cells.columns:
            col = cells[c]
            if _COMMA_DECIMAL_M.search("\n".join(col.tolist())):
                is_num = col.str.strip().str.match(_COMMA_DECIMAL)
                cells[c] = col.where(~is_num, col.str.replace(",", ".", regex=False))
    units: dict[str, str | None] = {}
    bare: dict[str, str] = {}
    for i, name in enumerate(header):
        b, in_name = header_unit(name)
        bare[name] = b if in_name is not None else name
        from_row = rows[u][lead + i].strip() if u is not None and lead + i < len(rows[u]) else None
        units[name] = clean_unit(from_row) if u is not None else (clean_unit(in_name) if in_name is not None
                                                                   else None)
        if u is not None and in_name is not None and clean_unit(in_name) is not None and from_row:
            # both a units row and a unit in the name: they must agree
            from pipeline import units as _units

            if not _units.same_quantity(clean_unit(from_row), clean_unit(in_name)):
                raise KitError(path, f"one unit for column '{name}' (the units row says '{from_row}', the "
                                     f"header '{in_name}')", column=name, line=numbers[u], found=from_row)
    where.update({"header_line": numbers[h], "units_line": numbers[u] if u is not None else None,
                  "preamble_lines": h, "decimal": {"value": dec, "how": how}})
    if thousands is not None:
        where["thousands"] = {"value": thousands, "how": "stated"}
    if description_rows:
        where["description_lines"] = [numbers[i] for i in range((u if u is not None else h) + 1, d)]
    return RawTable(cells=cells, units=units, bare=bare,
                    metadata=_preamble_metadata([" ".join(r) if delimiter == "whitespace" else delimiter.join(r)
                                                 for r in rows[:h]], delimiter),
                    where=where, line_word=word, mixed_marks=mixed)


def read_delimited(path: Path, dialect: Mapping[str, Any] | None = None) -> RawTable:
    """A delimited text file's table (see the module docstring for what is detected).

    Parameters
    ----------
    path : Path
        The file.
    dialect : mapping, optional
        Stated parts: ``encoding``, ``delimiter`` (``,``, ``;``, ``\\t``/``tab``, ``|``,
        ``whitespace``), ``decimal`` (``.``/``,``), ``thousands`` (``.``/``,``), ``header_line`` (1-based),
        ``units_row`` (bool), ``description_rows`` (rows between the header and the data that are neither).

    Returns
    -------
    RawTable
    """
    dialect = {k: v for k, v in dict(dialect or {}).items() if v is not None}
    text, encoding, how = decode(path, path.read_bytes(), dialect.get("encoding"))
    if text.startswith("\ufeff"):
        text = text[1:]
    lines = split_lines(text)
    if not any(line.strip() for line in lines):
        raise KitError(path, "a header row and data rows", found="an empty file")
    delimiter = dialect.get("delimiter")
    if delimiter == "tab":
        delimiter = "\t"
    d_how = "stated"
    if delimiter is None:
        delimiter, d_how = _choose_delimiter(path, lines), "detected"
    endings = sorted({m.group(0) for m in _LINE_BREAK.finditer(text[:65536])})
    rows, numbers = numbered_rows(lines, delimiter)
    where = {"format": "delimited text", "encoding": {"value": encoding, "how": how},
             "delimiter": {"value": DELIMITER_NAMES.get(delimiter, delimiter), "how": d_how},
             "line_endings": "+".join({"\r\n": "CRLF", "\r": "CR", "\n": "LF"}[e] for e in endings) or "none"}
    return table_from_rows(path, rows, numbers=numbers, header_line=dialect.get("header_line"),
                           units_row=dialect.get("units_row"), description_rows=dialect.get("description_rows"),
                           decimal=dialect.get("decimal"), thousands=dialect.get("thousands"), delimiter=delimiter,
                           word="line", where=where)
