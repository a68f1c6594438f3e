"""Low-level readers of the binary formats labs deliver: Excel workbooks and ASAM MDF logs.

They return raw tables, not kit data: :func:`workbook_rows` gives one sheet's
cells as rows of text (as a CSV reader would), :func:`mdf_channels` gives the
named channels of a logger file on one time base. Mapping lab names and units
to ours, types and ranges are the kit reader's job (:mod:`pipeline.kit.readers`).

Kit files come from other organisations, so both readers treat a file as
possibly hostile: a workbook's zip entries are inspected before anything is
decompressed (size and ratio limits against zip bombs) and a sheet's extent is
counted from its XML before a cell is loaded; an MDF log is opened with only
the requested channels' metadata, and data are read for those channels only.

Every problem raises :class:`pipeline.errors.KitError` naming the file (and the
sheet or channel) and what was expected.

Decisions
---------
* Workbook cells as text: numbers with ``repr`` (so ``float(text)`` gives back
  the stored double exactly; whole numbers below 2**53 without ``.0``), a
  number formatted as a percentage as the percentage Excel shows (0.2 as
  ``20``, to 15 significant digits; ``meta["percent_cells"]`` counts them),
  booleans as ``"1"``/``"0"`` (the kit's own flags, e.g. ``brake``, are 0/1),
  dates and date-times as ISO 8601 (``2013-05-02``, ``2013-05-02T10:30:00``),
  times of day as ``HH:MM:SS[.ffffff]``, durations as ISO 8601 durations in
  seconds (``PT90.5S``), empty cells and formulas without a cached value as ``""``,
  error cells (``#DIV/0!``) as their text.
* MDF time base: ``time_s`` holds the log's own master-channel values in
  seconds, not shifted (they stay comparable with markers and other channels of
  the same log; ``meta["time_start_s"]`` gives the first). The merged time base
  is the timestamps of one selected channel -- ``time_channel`` if given, else
  the one sampled fastest (ties: the first named) -- within the span that every
  selected channel covers; rows outside any channel's own span are dropped,
  never extrapolated.
* Merging: float channels are interpolated linearly; integer and boolean
  channels (integer dtype in the file, or named in ``integer``) take the last
  sample at or before each time (zero-order hold), so a gear is never 2.5.
* ``.dat`` is both an MDF extension and a common text one: :func:`format_of`
  reads its first 8 bytes and calls it MDF when they are an MDF identifier
  (``"MDF     "`` or ``"UnFinMF "``), text otherwise.
* Parquet is not supported: pandas needs pyarrow or fastparquet for it, and
  neither is a dependency.
"""

from __future__ import annotations

import datetime as _dt
import difflib
import math
import posixpath
import re
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.errors import KitError

__all__ = [
    "SUPPORTED_FORMATS",
    "MAX_UNCOMPRESSED_BYTES",
    "MAX_COMPRESSION_RATIO",
    "MAX_CELLS",
    "format_of",
    "workbook_rows",
    "mdf_channels",
]

SUPPORTED_FORMATS: dict[str, str] = {
    ".csv": "delimited text",
    ".txt": "delimited text",
    ".tsv": "tab-delimited text",
    ".asc": "delimited text",
    ".dat": "ASAM MDF log or delimited text, told apart by the first bytes",
    ".xlsx": "Excel workbook",
    ".xlsm": "Excel workbook with macros, never run",
    ".mdf": "ASAM MDF 3 log",
    ".mf4": "ASAM MDF 4 log",
}
_KIND = {".csv": "text", ".txt": "text", ".tsv": "text", ".asc": "text", ".xlsx": "xlsx", ".xlsm": "xlsx",
         ".mdf": "mdf", ".mf4": "mdf"}
_ADVICE = {".xls": "save it as .xlsx", ".xlsb": "save it as .xlsx", ".ods": "save it as .xlsx",
           ".parquet": "export it as .csv"}
MDF_MAGIC = (b"MDF     ", b"UnFinMF ")

MAX_UNCOMPRESSED_BYTES = 512 * 2**20
"""A workbook whose zip entries add up to more than this, uncompressed, is refused [bytes]."""
MAX_COMPRESSION_RATIO = 100.0
"""... and so is one whose entries inflate more than this many times over ..."""
RATIO_FLOOR_BYTES = 4 * 2**20
"""... once the uncompressed total passes this (small files compress well legitimately) [bytes]."""
MAX_CELLS = 20_000_000
"""Default limit on one sheet's extent (rows x columns from its first to its last cell)."""
_MAX_PART_BYTES = 16 * 2**20  # workbook.xml and its relationships: small by nature
_MAX_TAG_BYTES = 2**20


def _supported_list() -> str:
    return ", ".join(f"{ext} ({words})" for ext, words in SUPPORTED_FORMATS.items())


def format_of(path: str | Path) -> str:
    """The format of a kit file by its extension: ``"text"``, ``"xlsx"`` or ``"mdf"``.

    A ``.dat`` file is MDF when its first 8 bytes are an MDF identifier, text otherwise
    (a missing ``.dat`` is taken as text; its reader says it is missing).

    Raises
    ------
    KitError
        For any other extension (``.xls``, ``.parquet``, ...).
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext == ".dat":
        return "mdf" if _starts_with_mdf(path) else "text"
    if ext in _KIND:
        return _KIND[ext]
    advice = f" ({_ADVICE[ext]})" if ext in _ADVICE else ""
    raise KitError(path, f"a supported format: {_supported_list()}",
                   found=f"format not supported: {ext or '(no extension)'}{advice}")


def _starts_with_mdf(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            return f.read(8) in MDF_MAGIC
    except OSError:
        return False


# ---------------------------------------------------------------------------
# workbooks


_NS_MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
_NS_REL = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
_NS_PKG_REL = "http://schemas.openxmlformats.org/package/2006/relationships"


def _check_zip(path: Path, zf: zipfile.ZipFile) -> None:
    """Refuse a zip bomb before anything is decompressed: the total the entries declare, and their ratio.

    A hostile entry may declare less than it inflates to: both readers hold every entry to its
    declared size (Python's zipfile stops there and checks the CRC; calamine's zip reader refuses
    "File is larger than its declared uncompressed size"), and the sheet scan counts what it reads.
    """
    infos = zf.infolist()
    total = sum(i.file_size for i in infos)
    packed = sum(i.compress_size for i in infos)
    if total > MAX_UNCOMPRESSED_BYTES:
        raise KitError(path, f"a workbook of at most {MAX_UNCOMPRESSED_BYTES // 2**20} MiB uncompressed",
                       found=f"{total / 2**20:.0f} MiB in {len(infos)} zip entries")
    if total > RATIO_FLOOR_BYTES and total > MAX_COMPRESSION_RATIO * max(packed, 1):
        raise KitError(path, f"a workbook compressed at most {MAX_COMPRESSION_RATIO:g}:1 (a larger ratio is the "
                             "mark of a zip bomb)",
                       found=f"{total / 2**20:.0f} MiB packed into {packed / 2**20:.2f} MiB")


def _read_part(path: Path, zf: zipfile.ZipFile, name: str, limit: int = _MAX_PART_BYTES) -> bytes:
    info = zf.getinfo(name)
    if info.file_size > limit:
        raise KitError(path, f"a workbook part '{name}' of at most {limit // 2**20} MiB",
                       found=f"{info.file_size / 2**20:.0f} MiB")
    with zf.open(info) as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise KitError(path, f"a workbook part '{name}' of at most {limit // 2**20} MiB",
                       found="more than its zip entry declares")
    return data


def _sheet_parts(path: Path, zf: zipfile.ZipFile) -> dict[str, str]:
    """Sheet name -> its XML part in the zip, in workbook order (from ``xl/workbook.xml`` and its rels)."""
    root_rels = ET.fromstring(_read_part(path, zf, "_rels/.rels"))
    book = next((r.get("Target") for r in root_rels.iter(f"{{{_NS_PKG_REL}}}Relationship")
                 if r.get("Type", "").endswith("/officeDocument")), "xl/workbook.xml")
    book = book.lstrip("/")
    rels_name = posixpath.join(posixpath.dirname(book), "_rels", posixpath.basename(book) + ".rels")
    targets = {r.get("Id"): r.get("Target", "")
               for r in ET.fromstring(_read_part(path, zf, rels_name)).iter(f"{{{_NS_PKG_REL}}}Relationship")}
    parts = {}
    for s in ET.fromstring(_read_part(path, zf, book)).iter(f"{{{_NS_MAIN}}}sheet"):
        target = targets.get(s.get(f"{{{_NS_REL}}}id"), "")
        full = target.lstrip("/") if target.startswith("/") else posixpath.normpath(
            posixpath.join(posixpath.dirname(book), target))
        parts[s.get("name", "")] = full
    return parts


_P = rb"<(?:[A-Za-z_][\w.-]*:)?"
_TAG = re.compile(_P + rb"(row|c)(?=[\s/>])([^>]*)>")
_REF = re.compile(rb"""\sr\s*=\s*["']([A-Za-z]*)(\d*)["']""")
_CELL = re.compile(_P + rb"c[\s/>]")
_CELL_COL = re.compile(_P + rb"""c\s[^>]*?(?<=\s)r\s*=\s*["']([A-Za-z]{1,3})\d""")
_CELL_ROW = re.compile(_P + rb"""c\s[^>]*?(?<=\s)r\s*=\s*["'][A-Za-z]{1,3}(\d+)["']""")


def _col_number(letters: bytes) -> int:
    n = 0
    for ch in letters.upper():
        n = n * 26 + ch - 64
    return n


def _xml_pieces(path: Path, zf: zipfile.ZipFile, part: str, sheet: str):
    """The entry's XML in pieces that end before a ``<`` (so no tag is split), read in 1 MiB chunks and held
    to the entry's declared size."""
    info = zf.getinfo(part)
    read = 0
    tail = b""
    with zf.open(info) as f:
        while True:
            chunk = f.read(2**20)
            read += len(chunk)
            if read > max(info.file_size, 1) + 2**20 or read > MAX_UNCOMPRESSED_BYTES:
                raise KitError(path, "a workbook whose zip entries inflate to what they declare",
                               column=sheet, found=f"'{part}' inflates past {info.file_size} bytes")
            buf = tail + chunk
            end = buf.rfind(b"<") if chunk else len(buf)
            if end < 0:
                end = len(buf)
            yield buf[:end]
            tail = buf[end:]
            if len(tail) > _MAX_TAG_BYTES:
                raise KitError(path, f"XML tags shorter than {_MAX_TAG_BYTES // 2**20} MiB", column=sheet,
                               found=f"a tag longer than that in '{part}'")
            if not chunk:
                return


def _span_by_refs(pieces) -> tuple[tuple, tuple] | None:
    """Rows and columns spanned by the cells' own ``r`` references (C-speed regex counts); ``None`` when a
    cell has no reference (then only a walk in order places it)."""
    rows = cols = (math.inf, -math.inf)
    letters: set[bytes] = set()
    for piece in pieces:
        n_cells = len(_CELL.findall(piece))
        found = _CELL_COL.findall(piece)
        digits = _CELL_ROW.findall(piece)
        if len(found) != n_cells or len(digits) != n_cells:
            return None
        if digits:
            numbers = list(map(int, digits))
            rows = (min(rows[0], min(numbers)), max(rows[1], max(numbers)))
        letters.update(found)
    if letters:
        numbers = [_col_number(x) for x in letters]
        cols = (min(numbers), max(numbers))
    return rows, cols


def _span_by_walk(pieces) -> tuple[tuple, tuple]:
    """Rows and columns spanned, placing a cell or row without ``r`` after the previous one, as readers do."""
    rows = cols = (math.inf, -math.inf)
    row = col = 0
    for piece in pieces:
        for m in _TAG.finditer(piece):
            ref = _REF.search(m.group(2))
            if m.group(1) == b"row":
                row = int(ref.group(2)) if ref and ref.group(2) else row + 1
                col = 0
                continue
            if ref and ref.group(1):
                col = _col_number(ref.group(1))
                if ref.group(2):
                    row = int(ref.group(2))
            else:
                col += 1
            rows = (min(rows[0], row), max(rows[1], row))
            cols = (min(cols[0], col), max(cols[1], col))
    return rows, cols


def _sheet_extent(path: Path, zf: zipfile.ZipFile, part: str, sheet: str, max_cells: int) -> int:
    """The sheet's extent (rows x columns from its first to its last cell), counted from its XML in a
    streaming pass, so that a sheet too large to load is refused before a reader allocates it.

    Cells and rows without an ``r`` reference are placed after the previous one, as readers do.
    """
    span = _span_by_refs(_xml_pieces(path, zf, part, sheet))
    if span is None:
        span = _span_by_walk(_xml_pieces(path, zf, part, sheet))
    rows, cols = span
    if rows[1] < rows[0]:
        return 0
    extent = (rows[1] - rows[0] + 1) * (cols[1] - cols[0] + 1)
    if extent > max_cells:
        raise KitError(path, f"a sheet of at most {max_cells} cells (rows x columns)", column=sheet,
                       found=f"{rows[1] - rows[0] + 1} rows x {cols[1] - cols[0] + 1} columns = {extent} cells")
    return int(extent)


def _cell_text(v) -> str:
    """One cell as text (see the module's decisions)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isfinite(v) and v.is_integer() and abs(v) < 2.0**53 and math.copysign(1.0, v) > 0:
            return str(int(v))
        return repr(v)
    if isinstance(v, _dt.datetime):
        return v.isoformat()
    if isinstance(v, (_dt.date, _dt.time)):
        return v.isoformat()
    if isinstance(v, _dt.timedelta):
        return f"PT{v.total_seconds()!r}S"
    return str(v)


def _one_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0] if text else ''}".rstrip(": ")


def workbook_rows(path: str | Path, sheet: str | None = None, *,
                  max_cells: int = MAX_CELLS) -> tuple[list[list[str]], dict]:
    """The cells of one sheet of an ``.xlsx``/``.xlsm`` workbook as rows of text.

    Parameters
    ----------
    path : path
        The workbook.
    sheet : str, optional
        The sheet's name; the first sheet when not given.
    max_cells : int
        The largest sheet extent (rows x columns) read.

    Returns
    -------
    rows : list of list of str
        Row 0 is the sheet's row 1 (a caller's line number is index + 1), every row as long as the
        widest, column 0 is column A; trailing empty rows and columns are trimmed. Cell text: see the
        module's decisions (numbers by ``repr``, booleans ``"1"``/``"0"``, dates ISO 8601, empty ``""``).
    meta : dict
        ``file``, ``format`` ("xlsx"), ``sheet`` (the one read), ``sheets`` (all, in workbook order),
        ``n_rows``, ``n_columns``.

    Raises
    ------
    KitError
        A legacy ``.xls``; a file that is not a readable workbook (not a zip, corrupt, encrypted); a zip
        bomb (more than :data:`MAX_UNCOMPRESSED_BYTES` uncompressed, or a ratio above
        :data:`MAX_COMPRESSION_RATIO`); a sheet that is not there (nearest names offered); a sheet
        larger than ``max_cells``.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in (".xlsx", ".xlsm") and format_of(path) != "xlsx":
        raise KitError(path, "an .xlsx or .xlsm workbook", found=f"format not supported here: {ext}")
    if not path.is_file():
        raise KitError(path, "this workbook", found="no such file")
    expected = "a readable .xlsx workbook"
    with path.open("rb") as f:
        head = f.read(8)
    if head.startswith(b"\xd0\xcf\x11\xe0"):
        raise KitError(path, expected, found="an OLE2 file: an encrypted (password-protected) workbook or a legacy "
                                             ".xls renamed (save it as .xlsx without a password)")
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, ValueError) as e:
        raise KitError(path, expected, found=f"not a zip archive ({_one_line(e)})") from None
    with zf:
        _check_zip(path, zf)
        try:
            parts = _sheet_parts(path, zf)
        except KitError:
            raise
        except (KeyError, ET.ParseError, zipfile.BadZipFile, OSError, ValueError, EOFError) as e:
            raise KitError(path, expected, found=f"no workbook structure ({_one_line(e)})") from None
        names = list(parts)
        if not names:
            raise KitError(path, expected, found="a workbook without sheets")
        if sheet is None:
            sheet = names[0]
        elif sheet not in parts:
            close = difflib.get_close_matches(sheet, names, n=3, cutoff=0.4)
            hint = f" (nearest: {', '.join(repr(c) for c in close)})" if close else ""
            raise KitError(path, f"a sheet named {sheet!r}{hint}; the workbook has {', '.join(map(repr, names))}",
                           column=sheet, found=f"sheets {names}")
        part = parts[sheet]
        try:
            _sheet_extent(path, zf, part, sheet, max_cells)
        except KitError:
            raise
        except (KeyError, zipfile.BadZipFile, OSError, ValueError, EOFError) as e:
            raise KitError(path, expected, column=sheet, found=f"sheet '{part}' unreadable ({_one_line(e)})") from None
        percent_styles = _has_percent_styles(path, zf)
    cells = _calamine_sheet(path, sheet, expected)
    percent = _percent_cells(path, sheet) if percent_styles else set()
    for i, j in percent:  # Excel shows 0.2 formatted as a percentage as 20 %: the lab's number is 20
        if i < len(cells) and j < len(cells[i]) and isinstance(cells[i][j], (int, float)) \
                and not isinstance(cells[i][j], bool):
            cells[i][j] = float(f"{cells[i][j] * 100.0:.15g}")
    rows = [[_cell_text(v) for v in r] for r in cells]
    while rows and not any(rows[-1]):
        rows.pop()
    width = max((max((j + 1 for j, t in enumerate(r) if t), default=0) for r in rows), default=0)
    rows = [(r + [""] * (width - len(r)))[:width] for r in rows]
    meta = {"file": path.as_posix(), "format": "xlsx", "sheet": sheet, "sheets": names,
            "n_rows": len(rows), "n_columns": width}
    if percent:
        meta["percent_cells"] = len(percent)
    return rows, meta


def _has_percent_styles(path: Path, zf: zipfile.ZipFile) -> bool:
    """Whether the workbook's styles may format a cell as a percentage (built-in formats 9 and 10, or a
    format code with ``%``): a quick look at ``xl/styles.xml``, so most workbooks skip the cell-by-cell pass."""
    name = next((n for n in zf.namelist() if n.lower() == "xl/styles.xml"), None)
    if name is None:
        return False
    styles = _read_part(path, zf, name)
    return b"%" in styles or b'numFmtId="9"' in styles or b'numFmtId="10"' in styles


def _percent_cells(path: Path, sheet: str) -> set[tuple[int, int]]:
    """``(row, column)`` (0-based, from A1) of the numeric cells of a sheet formatted as a percentage.

    python-calamine gives no number formats; openpyxl does (read-only, so a large sheet streams)."""
    import openpyxl

    book = openpyxl.load_workbook(path, read_only=True, data_only=True)
    try:
        found = set()
        for row in book[sheet].iter_rows():
            for cell in row:
                value, fmt = getattr(cell, "value", None), getattr(cell, "number_format", None) or ""
                if isinstance(value, (int, float)) and not isinstance(value, bool) and "%" in fmt.replace("\\%", ""):
                    found.add((cell.row - 1, cell.column - 1))
        return found
    finally:
        book.close()


def _calamine_sheet(path: Path, sheet: str, expected: str) -> list[list]:
    import python_calamine as pc

    try:
        book = pc.CalamineWorkbook.from_path(str(path))
        try:
            return book.get_sheet_by_name(sheet).to_python(skip_empty_area=False)
        finally:
            book.close()
    except Exception as e:  # the Rust reader's errors (zip, XML, password, cell limit) have no common base
        raise KitError(path, expected, column=sheet, found=_one_line(e)) from None


# ---------------------------------------------------------------------------
# MDF logs


def _channel_key(name: str, db: dict) -> tuple[str, int | None]:
    """``"EngSpd"`` or ``"EngSpd@2"`` (the channel in group 2) -> (name in the file, group or None).

    A name that the file has as it is is taken as it is, even if it holds an ``@``.
    """
    if name in db or "@" not in name:
        return name, None
    base, _, group = name.rpartition("@")
    if group.isdigit():
        return base, int(group)
    return name, None


def _open_mdf(path: Path, names: Iterable[str] | None):
    import asammdf

    expected = "a readable ASAM MDF file"
    with path.open("rb") as f:
        head = f.read(8)
    if head not in MDF_MAGIC:
        raise KitError(path, expected, found=f"it starts with {head!r}, not an MDF identifier ('MDF     ')")
    try:
        if names is None:
            return asammdf.MDF(path)
        return asammdf.MDF(path, channels=sorted(set(names)))
    except Exception as e:  # asammdf raises MdfException and plain struct/Value/Index errors on bad blocks
        raise KitError(path, expected, found=_one_line(e)) from None


def _missing_channel(path: Path, name: str) -> KitError:
    mdf = _open_mdf(path, None)  # the error path only: every channel's name, for the nearest ones
    try:
        every = sorted(n for n in mdf.channels_db if n)
    finally:
        mdf.close()
    close = difflib.get_close_matches(name, every, n=3, cutoff=0.5)
    hint = f" (nearest: {', '.join(repr(c) for c in close)})" if close else ""
    shown = every if len(every) <= 40 else every[:40] + [f"... {len(every) - 40} more"]
    return KitError(path, f"a channel named {name!r}{hint}", column=name, found=f"channels {shown}")


def _resolve(path: Path, names: Sequence[str], mdf) -> list[tuple[str, int, int]]:
    """Each requested name -> (name in the file, group, index); a missing or ambiguous name is an error."""
    db = mdf.channels_db
    out = []
    for name in names:
        base, group = _channel_key(name, db)
        where = db.get(base, ())
        if group is not None:
            where = tuple(w for w in where if w[0] == group)
        if not where:
            if group is not None and base in db:
                groups = sorted({w[0] for w in db[base]})
                raise KitError(path, f"channel {base!r} in group {group} (it is in group(s) "
                                     f"{', '.join(map(str, groups))})", column=name, found=name)
            raise _missing_channel(path, base)
        if len(where) > 1:
            groups = sorted({w[0] for w in where})
            raise KitError(path, f"one channel named {base!r} (it is in groups {', '.join(map(str, groups))}: name "
                                 f"the group as '{base}@<group>', e.g. '{base}@{groups[0]}')", column=name,
                           found=f"{len(where)} channels")
        out.append((base, int(where[0][0]), int(where[0][1])))
    return out


def mdf_channels(path: str | Path, channels: Sequence[str], *, integer: Iterable[str] = (),
                 time_channel: str | None = None) -> tuple[pd.DataFrame, dict[str, str | None], dict]:
    """The named channels of an ASAM MDF 3/4 log, merged onto one time base.

    Only the named channels' metadata and data are read (the file is opened with asammdf's load
    filter), so a few channels of a large log read in seconds.

    Parameters
    ----------
    path : path
        The log (``.mdf``, ``.mf4``, or ``.dat`` when it is MDF).
    channels : sequence of str
        Channel names as the file has them; a name in several channel groups is picked as
        ``"Name@<group>"`` (the group index, 0-based, as asammdf numbers them).
    integer : iterable of str
        Channels to hold (zero-order) even if the file stores them as floats (a gear, a brake flag).
    time_channel : str, optional
        One of ``channels`` whose timestamps become the time base; default: the fastest.

    Returns
    -------
    data : pandas.DataFrame
        ``time_s`` [s] (the log's master-channel values, not shifted) and one column per requested name,
        indexed by the 1-based sample number on the merged time base (index name ``"sample"``). Held
        channels keep the file's integer dtype.
    units : dict
        Requested name -> the channel's unit from its metadata (``None`` when it has none).
    meta : dict
        ``file``, ``format`` ("mdf"), ``version``, ``start_time`` (ISO, the log's own), ``time_base``
        (the channel whose timestamps are used), ``time_start_s``, ``time_end_s``, ``n_samples`` and
        ``channels``: per name ``group``, ``index``, ``unit``, ``samples``, ``rate_Hz`` and ``merge``
        (``"interpolated"`` or ``"held"``).

    Raises
    ------
    KitError
        A file that is not MDF or cannot be read; a channel not in the file (nearest names offered);
        a name in several groups; a channel whose time is not increasing; channels without a common
        time span.

    Notes
    -----
    On the time base :math:`t_k`, a float channel with samples :math:`(t_i, x_i)` gives
    :math:`x(t_k) = x_i + (x_{i+1} - x_i)(t_k - t_i)/(t_{i+1} - t_i)` for :math:`t_i \\le t_k \\le
    t_{i+1}`; a held channel gives :math:`x_i` with :math:`i = \\max\\{i : t_i \\le t_k\\}`.
    """
    path = Path(path)
    channels = list(channels)
    if not channels:
        raise ValueError("no channels named")
    if len(set(channels)) != len(channels):
        raise ValueError(f"a channel named twice in {channels}")
    integer = set(integer)
    if time_channel is not None and time_channel not in channels:
        raise ValueError(f"time_channel {time_channel!r} is not one of the channels {channels}")
    if not path.is_file():
        raise KitError(path, "this log file", found="no such file")
    mdf = _open_mdf(path, [_channel_key(n, {})[0] for n in channels] + channels)
    try:
        where = _resolve(path, channels, mdf)
        try:
            signals = mdf.select(where)
        except Exception as e:
            raise KitError(path, "a readable ASAM MDF file", found=_one_line(e)) from None
        version = str(mdf.version)
        start = mdf.header.start_time
    finally:
        mdf.close()
    return _merge(path, channels, where, signals, integer, time_channel, version, start)


def _merge(path, channels, where, signals, integer, time_channel, version, start):
    series = {}
    for name, (base, group, index), s in zip(channels, where, signals):
        t = np.asarray(s.timestamps, dtype=float)
        x = np.asarray(s.samples)
        text = x.ndim == 1 and x.dtype.kind in "SUO"
        if text:
            # a channel of text: a value-to-text conversion (a gear's "D1", "N") or a string channel; held,
            # and read as a text file's cells are (columns: ... values: maps it to ours)
            x = np.array([v.decode("utf-8", "replace").strip("\x00 ") if isinstance(v, bytes) else str(v) for v in x],
                         dtype=object)
        if x.ndim != 1 or (x.dtype.kind not in "biuf" and not text):
            raise KitError(path, "a numeric or text channel of one value per sample", column=name,
                           found=f"samples of type {x.dtype} and shape {x.shape}")
        if len(t) == 0:
            raise KitError(path, "a channel with samples", column=name, found="0 samples")
        if len(t) > 1 and not (np.diff(t) > 0).all():
            i = int(np.argmax(np.diff(t) <= 0)) + 1
            raise KitError(path, "time strictly increasing within a channel", column=name, line=i + 1,
                           found=f"{t[i]!r} s after {t[i - 1]!r} s")
        held = text or x.dtype.kind in "biu" or name in integer or base in integer
        rate = (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 else None
        unit = s.unit or None
        invalid = getattr(s, "invalidation_bits", None)
        invalid = None if invalid is None else np.asarray(invalid, dtype=bool)
        if invalid is not None and invalid.any():
            # MDF 4 marks samples the logger could not measure (a bus timeout, a sensor out of range): they
            # hold no value, so they are missing, and so is every merged sample that reads them
            x = x.copy() if text else x.astype(float)
            x[invalid] = None if text else np.nan
        series[name] = (t, x, held, rate, unit, group, index, int(invalid.sum()) if invalid is not None else 0)
    lo = max(v[0][0] for v in series.values())
    hi = min(v[0][-1] for v in series.values())
    if lo > hi:
        spans = {n: (float(v[0][0]), float(v[0][-1])) for n, v in series.items()}
        raise KitError(path, "channels whose time spans overlap", found=f"spans [s] {spans}")
    if time_channel is None:
        time_channel = max(channels, key=lambda n: (series[n][3] or 0.0, -channels.index(n)))
    tb_all = series[time_channel][0]
    tb = tb_all[(tb_all >= lo) & (tb_all <= hi)]
    data = {"time_s": tb}
    units: dict[str, str | None] = {}
    info = {}
    for name in channels:
        t, x, held, rate, unit, group, index, n_invalid = series[name]
        if held:
            i = np.searchsorted(t, tb, side="right") - 1
            data[name] = x[i].astype(np.int64) if x.dtype.kind == "b" else x[i]
        else:
            data[name] = np.interp(tb, t, x.astype(float))  # NaN beside an invalid sample: not bridged
        units[name] = unit
        info[name] = {"group": group, "index": index, "unit": unit, "samples": int(len(t)),
                      "rate_Hz": None if rate is None else float(rate), "merge": "held" if held else "interpolated"}
        if x.dtype == object:
            info[name]["text"] = True
        if n_invalid:
            info[name]["invalid_samples"] = n_invalid
    frame = pd.DataFrame(data, index=pd.RangeIndex(1, len(tb) + 1, name="sample"))
    meta = {"file": path.as_posix(), "format": "mdf", "version": version,
            "start_time": start.isoformat() if start is not None else None, "time_base": time_channel,
            "time_start_s": float(tb[0]), "time_end_s": float(tb[-1]), "n_samples": int(len(tb)),
            "channels": info}
    return frame, units, meta
