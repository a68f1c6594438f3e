"""Write tables as a lab would deliver them: Excel workbooks and ASAM MDF 4 logs.

For tests of :mod:`pipeline.kit.labfiles` and for the kit generator's "export as a
lab would" step. The bytes are deterministic: the same frame gives the same file.

* xlsx: openpyxl stamps the workbook's created/modified time and each zip entry
  with the wall clock; :func:`write_xlsx` fixes the document times and rewrites
  the zip with fixed entry times (1980-01-01, zip's epoch), same order, same
  compression.
* xlsx numbers: openpyxl writes numbers as ``"%.16g"``, which loses the last
  digit of many doubles (``0.1 + 0.2`` becomes ``0.3``, the largest double
  becomes infinity); :func:`write_xlsx` has it write floats by ``repr``, the
  shortest text that reads back as the same double.
* MF4: asammdf stamps a file-history block with the wall clock on save;
  :func:`write_mf4` writes its own history block with a fixed time and a fixed
  measurement start.

Both write to a temporary name beside the target and rename, so a file is never
left half written.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import math
import os
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["FIXED_TIME", "write_xlsx", "write_mf4"]

FIXED_TIME = _dt.datetime(2013, 5, 2, 0, 0, 0)
"""The created/modified time written into every workbook and log (naive, taken as UTC)."""
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def _cell(v):
    """A frame value as openpyxl should store it: numbers as numbers, NaN/None as an empty cell."""
    if v is None or v is pd.NA or v is pd.NaT:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        if abs(int(v)) >= 2**53:  # Excel keeps doubles only; openpyxl would round it silently
            raise ValueError(f"integer {v} has no exact double: write it as text")
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isnan(v):
            return None
        if math.isinf(v):
            raise ValueError("Excel stores no infinity")
        return v
    if isinstance(v, pd.Timestamp):
        return v.to_pydatetime()
    return v


def _stable_zip(data: bytes) -> bytes:
    """The same zip with fixed entry times, entries in the same order."""
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as src, zipfile.ZipFile(out, "w") as dst:
        for info in src.infolist():
            fixed = zipfile.ZipInfo(info.filename, date_time=_ZIP_TIME)
            fixed.compress_type = info.compress_type
            fixed.external_attr = 0o600 << 16
            dst.writestr(fixed, src.read(info))
    return out.getvalue()


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.partial")
    tmp.write_bytes(data)
    os.replace(tmp, path)


@contextlib.contextmanager
def _exact_floats():
    """Have openpyxl's cell writer store floats by ``repr`` while we save (it uses ``%.16g``)."""
    from openpyxl.cell import _writer

    original = _writer.safe_string

    def exact(value):
        if isinstance(value, float) and math.isfinite(value):
            return repr(float(value))
        return original(value)

    _writer.safe_string = exact
    try:
        yield
    finally:
        _writer.safe_string = original


def _append_table(ws, frame: pd.DataFrame, units: Mapping[str, str] | None, preamble: Iterable[Sequence]):
    for row in preamble:
        ws.append([_cell(v) for v in row])
    ws.append([str(c) for c in frame.columns])
    if units is not None:
        ws.append([units.get(c, "") for c in frame.columns])
    for row in frame.itertuples(index=False, name=None):
        ws.append([_cell(v) for v in row])


def write_xlsx(path: str | Path, frame: pd.DataFrame, *, sheet: str = "Data", units: Mapping[str, str] | None = None,
               preamble: Iterable[Sequence] = (), extra_sheets: Mapping[str, pd.DataFrame] | None = None) -> Path:
    """Write a frame to one sheet of a new ``.xlsx`` workbook, as a lab might.

    Parameters
    ----------
    path : path
        The workbook to write (replaced if it exists).
    frame : pandas.DataFrame
        The table; its columns become the header row. Numbers are stored as numbers, NaN and None
        as empty cells; booleans as Excel booleans.
    sheet : str
        The sheet's name.
    units : mapping, optional
        Column -> unit: a units row under the header (empty for a column not named).
    preamble : iterable of sequences
        Rows above the header, e.g. ``[("Test", "map sweep"), ("Date", "2013-05-02")]``.
    extra_sheets : mapping, optional
        Further sheets, name -> frame (header and data only), after the first.

    Returns
    -------
    Path
        ``path``.
    """
    import openpyxl
    from openpyxl.writer.excel import ExcelWriter

    path = Path(path)
    wb = openpyxl.Workbook()
    wb.properties.created = FIXED_TIME
    wb.properties.modified = FIXED_TIME
    wb.properties.creator = "teardown kitgen"
    ws = wb.active
    ws.title = sheet
    _append_table(ws, frame, units, preamble)
    for name, extra in (extra_sheets or {}).items():
        _append_table(wb.create_sheet(name), extra, None, ())
    buf = io.BytesIO()
    # openpyxl's save_workbook stamps "modified" with the clock; its writer alone keeps ours
    with _exact_floats(), zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as archive:
        ExcelWriter(wb, archive).save()
    _write_atomic(path, _stable_zip(buf.getvalue()))
    return path


def write_mf4(path: str | Path, groups: Sequence[tuple[pd.DataFrame, Mapping[str, str]]], *,
              start_time: _dt.datetime = FIXED_TIME) -> Path:
    """Write an ASAM MDF 4.10 log with one channel group per frame, each at its own rate.

    Parameters
    ----------
    path : path
        The ``.mf4`` to write (replaced if it exists).
    groups : sequence of (DataFrame, mapping)
        Each frame has a ``time_s`` column [s] (the group's master channel) and one column per
        channel, named as the lab names them (``"EngSpd"``, ``"Gear"``); the mapping gives each
        channel's unit (a channel not named gets none). A column's dtype is kept: integer columns
        become integer channels (a gear, a 0/1 brake flag; booleans are written as uint8 0/1).
    start_time : datetime
        The measurement's start (naive: UTC).

    Returns
    -------
    Path
        ``path``.
    """
    from asammdf import MDF, Signal
    from asammdf.blocks.v4_blocks import FileHistory

    path = Path(path)
    mdf = MDF(version="4.10")
    stamp = start_time if start_time.tzinfo else start_time.replace(tzinfo=_dt.timezone.utc)
    mdf.header.start_time = stamp
    fh = FileHistory(abs_time=int(stamp.timestamp()) * 10**9, tz_offset=0, daylight_save_time=0)
    fh.time_stamp = stamp  # the block writes this, not abs_time
    fh.comment = "<FHcomment><TX>created</TX><tool_id>teardown kitgen</tool_id><tool_vendor>teardown</tool_vendor>" \
                 "<tool_version>1</tool_version></FHcomment>"
    mdf.file_history.append(fh)
    for k, (frame, units) in enumerate(groups):
        if "time_s" not in frame:
            raise ValueError(f"group {k} has no time_s column")
        t = frame["time_s"].to_numpy(dtype=float)
        signals = []
        for name in frame.columns:
            if name == "time_s":
                continue
            x = frame[name].to_numpy()
            if x.dtype.kind == "b":
                x = x.astype(np.uint8)
            signals.append(Signal(x, t, name=str(name), unit=(units or {}).get(name, "")))
        mdf.append(signals, comment=f"group {k}", acq_name=f"group {k}")
    tmp = path.with_name(f".{path.stem}.partial.mf4")
    try:
        mdf.save(tmp, overwrite=True, add_history_block=False)
    finally:
        mdf.close()
    os.replace(tmp, path)
    return path
