"""pipeline.kit.labfiles: workbooks and MDF logs read back what kitgen.export_binary wrote.

Every expected value comes from the truth the test built: the frame written to a
workbook, the arrays written into an MF4 (a linear fuel signal, so linear
interpolation of it is exact; integer gears and brake flags whose held value at
any time is the last one written at or before it).
"""

from __future__ import annotations

import io
import struct
import zipfile
import zlib

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from kitgen.export_binary import write_mf4, write_xlsx
from pipeline.kit import labfiles
from pipeline.errors import KitError
from pipeline.kit.labfiles import format_of, mdf_channels, workbook_rows

# ---------------------------------------------------------------------------
# workbooks


MAP = pd.DataFrame({"EngSpd": [1000.0, 1500.25, 2000.0], "Trq": [10.5, -3.25, 0.1],
                    "Kind": ["map", "map", "motoring"], "Brake": [True, False, True], "N": [1, 2, 3]})


@pytest.fixture
def book(tmp_path):
    path = tmp_path / "engine_map.xlsx"
    write_xlsx(path, MAP, units={"EngSpd": "rpm", "Trq": "Nm"},
               preamble=[("Test", "map sweep"), ("Date", "2013-05-02")],
               extra_sheets={"Notes": pd.DataFrame({"Remark": ["stand 3"]}), "Raw": pd.DataFrame({"x": [1.0]})})
    return path


def test_workbook_rows_cell_exact_with_preamble_and_units_rows(book):
    """Rows as written: preamble, header, units row, data; numbers by repr, booleans 1/0, width trimmed."""
    rows, meta = workbook_rows(book)
    assert rows == [
        ["Test", "map sweep", "", "", ""],
        ["Date", "2013-05-02", "", "", ""],
        ["EngSpd", "Trq", "Kind", "Brake", "N"],
        ["rpm", "Nm", "", "", ""],
        ["1000", "10.5", "map", "1", "1"],
        ["1500.25", "-3.25", "map", "0", "2"],
        ["2000", "0.1", "motoring", "1", "3"],
    ]
    assert meta["sheet"] == "Data" and meta["sheets"] == ["Data", "Notes", "Raw"]
    assert (meta["n_rows"], meta["n_columns"]) == (7, 5)


def test_workbook_rows_sheet_by_name(book):
    rows, meta = workbook_rows(book, "Notes")
    assert rows == [["Remark"], ["stand 3"]] and meta["sheet"] == "Notes"


def test_workbook_rows_missing_sheet_offers_nearest_and_lists_all(book):
    with pytest.raises(KitError) as e:
        workbook_rows(book, "Note")
    msg = str(e.value)
    assert "nearest: 'Notes'" in msg and "'Data', 'Notes', 'Raw'" in msg and e.value.column == "Note"


def test_workbook_rows_leading_blank_rows_keep_line_numbers(tmp_path):
    """Row 0 is the sheet's row 1 even when the data start lower down (line = index + 1)."""
    import openpyxl

    wb = openpyxl.Workbook()
    ws = wb.active
    ws["B3"] = "speed"
    ws["B4"] = 12.5
    path = tmp_path / "low.xlsx"
    wb.save(path)
    rows, _ = workbook_rows(path)
    assert rows == [["", ""], ["", ""], ["", "speed"], ["", "12.5"]]


def test_workbook_rows_dates_and_durations_as_iso(tmp_path):
    import datetime as dt

    import openpyxl

    wb = openpyxl.Workbook()
    wb.active.append([dt.date(2013, 5, 2), dt.datetime(2013, 5, 2, 10, 30), dt.time(1, 2, 3),
                      dt.timedelta(seconds=90.5), None, "x"])
    path = tmp_path / "dates.xlsx"
    wb.save(path)
    rows, _ = workbook_rows(path)
    assert rows == [["2013-05-02", "2013-05-02T10:30:00", "01:02:03", "PT90.5S", "", "x"]]


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(finite, min_size=1, max_size=20))
@example([0.1 + 0.2, -0.0, 5e-324, 1.7976931348623157e308, 2.0**53 + 2, 3.7485919299680973e18])
def test_workbook_floats_round_trip_bit_exact(tmp_path, values):
    """float(text) gives back the stored double exactly, -0.0 and subnormals included."""
    path = tmp_path / "floats.xlsx"
    write_xlsx(path, pd.DataFrame({"x": values}))
    rows, _ = workbook_rows(path)
    back = [float(r[0]) for r in rows[1:]]
    assert [struct.pack("<d", v) for v in back] == [struct.pack("<d", v) for v in values]


def test_write_xlsx_byte_stable(tmp_path, monkeypatch):
    """Same frame, same bytes, whatever the clock says (zip entry times and document times fixed)."""
    import time

    a, b = tmp_path / "a.xlsx", tmp_path / "b.xlsx"
    write_xlsx(a, MAP, units={"EngSpd": "rpm"})
    real = time.time
    monkeypatch.setattr(time, "time", lambda: real() + 86400 * 400)
    monkeypatch.setattr(time, "localtime", lambda s=None: time.gmtime(real() + 86400 * 400))
    write_xlsx(b, MAP, units={"EngSpd": "rpm"})
    assert a.read_bytes() == b.read_bytes()


def test_workbook_not_a_zip_refused(tmp_path):
    path = tmp_path / "text.xlsx"
    path.write_text("speed_rpm,torque_Nm\n1000,10\n")
    with pytest.raises(KitError, match="a readable .xlsx workbook.*not a zip"):
        workbook_rows(path)


def test_workbook_truncated_refused(book, tmp_path):
    path = tmp_path / "cut.xlsx"
    path.write_bytes(book.read_bytes()[: book.stat().st_size // 2])
    with pytest.raises(KitError, match="a readable .xlsx workbook"):
        workbook_rows(path)


def test_workbook_encrypted_refused(tmp_path):
    """An encrypted workbook is an OLE2 compound file, not a zip."""
    path = tmp_path / "locked.xlsx"  # the test's own folder name has the word: check .found only
    path.write_bytes(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + b"\0" * 504)
    with pytest.raises(KitError) as e:
        workbook_rows(path)
    assert e.value.expected == "a readable .xlsx workbook" and "encrypted" in e.value.found  # not the path's


def test_workbook_zip_without_workbook_refused(tmp_path):
    path = tmp_path / "other.xlsx"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("readme.txt", "hello")
    with pytest.raises(KitError, match="no workbook structure"):
        workbook_rows(path)


def _zip_bomb(path, inflated_bytes):
    """A zip of one entry of zeros: a few KiB on disk, ``inflated_bytes`` when read."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("xl/worksheets/sheet1.xml", "w") as f:
            block = b"\0" * 2**20
            for _ in range(inflated_bytes // 2**20):
                f.write(block)


def test_workbook_zip_bomb_by_ratio_refused_before_parsing(tmp_path, monkeypatch):
    path = tmp_path / "bomb.xlsx"
    _zip_bomb(path, 8 * 2**20)  # 8 MiB of zeros pack ~1000:1
    monkeypatch.setattr(labfiles, "_sheet_parts", lambda *a: pytest.fail("parsed a zip bomb"))
    with pytest.raises(KitError, match="compressed at most 100:1"):
        workbook_rows(path)


def test_workbook_zip_over_size_limit_refused(tmp_path, monkeypatch):
    """The total limit, lowered so the test's file stays small: random bytes do not compress."""
    path = tmp_path / "big.xlsx"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        z.writestr("xl/worksheets/sheet1.xml", np.random.default_rng(0).bytes(3 * 2**20))
    monkeypatch.setattr(labfiles, "MAX_UNCOMPRESSED_BYTES", 2 * 2**20)
    with pytest.raises(KitError, match="at most 2 MiB uncompressed"):
        workbook_rows(path)


def _patch_declared_size(data: bytearray, name: str, size: int, crc: int) -> None:
    """Make the zip's local and central headers of entry ``name`` declare ``size`` and ``crc``."""
    nb = name.encode()
    for sig, name_at, crc_at, size_at in ((b"PK\x03\x04", 30, 14, 22), (b"PK\x01\x02", 46, 16, 24)):
        pos = data.find(sig)
        while pos >= 0:
            n = struct.unpack_from("<H", data, pos + name_at - 4 if sig == b"PK\x03\x04" else pos + 28)[0]
            if data[pos + name_at:pos + name_at + n] == nb:
                struct.pack_into("<I", data, pos + crc_at, crc)
                struct.pack_into("<I", data, pos + size_at, size)
            pos = data.find(sig, pos + 4)


def test_workbook_entry_larger_than_declared_refused(tmp_path):
    """A sheet entry that declares its first bytes (size and CRC) but inflates to 20000 more rows: the
    ratio check sees the small declared size, so the readers must hold the entry to it."""
    small = tmp_path / "small.xlsx"
    write_xlsx(small, pd.DataFrame({"x": [1.0, 2.0]}))
    name = "xl/worksheets/sheet1.xml"
    with zipfile.ZipFile(small) as src:
        real = src.read(name)
        extra = b"".join(b'<row r="%d"><c r="A%d"><v>9</v></c></row>' % (i, i) for i in range(4, 20004))
        inflated = real.replace(b"</sheetData>", extra + b"</sheetData>")
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for info in src.infolist():
                z.writestr(info.filename, inflated if info.filename == name else src.read(info))
    data = bytearray(buf.getvalue())
    _patch_declared_size(data, name, len(real), zlib.crc32(inflated[:len(real)]))
    liar = tmp_path / "liar.xlsx"
    liar.write_bytes(bytes(data))
    with pytest.raises(KitError) as e:
        workbook_rows(liar)
    assert e.value.expected == "a readable .xlsx workbook" and "declared" in e.value.found


def test_workbook_too_many_cells_refused(tmp_path):
    path = tmp_path / "wide.xlsx"
    write_xlsx(path, pd.DataFrame(np.zeros((9, 6))))  # header + 9 rows, 6 columns: 60 cells
    assert len(workbook_rows(path, max_cells=60)[0]) == 10
    with pytest.raises(KitError, match="at most 59 cells"):
        workbook_rows(path, max_cells=59)


def test_workbook_cells_without_references_counted_in_order(tmp_path):
    """Cells and rows may omit ``r`` (readers place them after the previous one): the extent is then
    counted by walking them in order: 10 rows x 6 columns = 60 cells, the same as with references."""
    import re

    path = tmp_path / "wide.xlsx"
    write_xlsx(path, pd.DataFrame(np.arange(54.0).reshape(9, 6)))
    bare = tmp_path / "bare.xlsx"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(bare, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "xl/worksheets/sheet1.xml":
                data = re.sub(rb'(<(?:c|row)) r="[A-Z]*\d+"', rb"\1", data)
                assert b' r="' not in data.split(b"<sheetData>")[1]
            dst.writestr(info.filename, data)
    assert workbook_rows(bare)[0] == workbook_rows(path)[0]
    assert len(workbook_rows(bare, max_cells=60)[0]) == 10
    with pytest.raises(KitError, match="10 rows x 6 columns = 60 cells"):
        workbook_rows(bare, max_cells=59)


def test_workbook_sparse_extent_refused_before_loading(tmp_path, monkeypatch):
    """Two cells at A1 and XFD1048576 span 17 billion cells: refused from the XML scan, never loaded."""
    import openpyxl

    wb = openpyxl.Workbook()
    wb.active["A1"] = 1
    wb.active["XFD1048576"] = 2
    path = tmp_path / "far.xlsx"
    wb.save(path)
    monkeypatch.setattr(labfiles, "_calamine_sheet", lambda *a: pytest.fail("loaded a huge sheet"))
    with pytest.raises(KitError, match="1048576 rows x 16384 columns"):
        workbook_rows(path)


def test_xls_refused_as_unsupported(tmp_path):
    path = tmp_path / "old.xls"
    path.write_bytes(b"\xd0\xcf\x11\xe0" + b"\0" * 100)
    with pytest.raises(KitError, match=r"format not supported: \.xls \(save it as \.xlsx\)"):
        workbook_rows(path)
    with pytest.raises(KitError, match=r"format not supported: \.xls"):
        format_of(path)


# ---------------------------------------------------------------------------
# formats


def test_format_of_by_extension_and_dat_by_content(tmp_path):
    assert [format_of(f"x{e}") for e in (".csv", ".TXT", ".tsv", ".asc")] == ["text"] * 4
    assert [format_of(f"x{e}") for e in (".xlsx", ".xlsm", ".mdf", ".mf4")] == ["xlsx", "xlsx", "mdf", "mdf"]
    text = tmp_path / "log.dat"
    text.write_text("time_s,speed_mph\n0,0\n")
    mdf = tmp_path / "log2.dat"
    write_mf4(mdf, [(pd.DataFrame({"time_s": [0.0, 1.0], "V": [0.0, 1.0]}), {})])
    assert (format_of(text), format_of(mdf)) == ("text", "mdf")
    for ext in (".parquet", ".xyz", ""):
        with pytest.raises(KitError, match="format not supported"):
            format_of(f"x{ext}")


# ---------------------------------------------------------------------------
# MDF logs


T100 = np.arange(0.0, 20.0, 0.01)  # engine: 100 Hz from 0 s
T50 = 0.013 + np.arange(0, 950) * 0.02  # brake: 50 Hz from 0.013 s
T10 = 0.05 + np.arange(0, 198) * 0.1  # fuel and gear: 10 Hz from 0.05 s to 19.75 s
GEAR = (np.arange(len(T10)) // 7 % 6 + 1).astype(np.int8)
BRAKE = (np.arange(len(T50)) // 30 % 2).astype(np.uint8)
FLAG = (np.arange(len(T10)) // 5 % 2).astype(float)  # a 0/1 flag the lab stored as float


def fuel_g_per_s(t):
    return 0.5 + 0.2 * t  # linear: interpolation of it is exact


@pytest.fixture
def log(tmp_path):
    path = tmp_path / "drive.mf4"
    write_mf4(path, [
        (pd.DataFrame({"time_s": T100, "EngSpd": 800 + 50 * np.sin(T100), "EngTrq": 2.0 * T100}),
         {"EngSpd": "rpm", "EngTrq": "Nm"}),
        (pd.DataFrame({"time_s": T50, "Brake": BRAKE}), {}),
        (pd.DataFrame({"time_s": T10, "FuelFlow": fuel_g_per_s(T10), "Gear": GEAR, "Clutch": FLAG}),
         {"FuelFlow": "g/s"}),
    ])
    return path


def _held(t, x, at):
    return x[np.searchsorted(t, at, side="right") - 1]


def test_mdf_merges_onto_fastest_channel_within_common_span(log):
    data, units, meta = mdf_channels(log, ["EngSpd", "FuelFlow", "Gear", "Brake"])
    expected_t = T100[(T100 >= 0.05) & (T100 <= min(T50[-1], T10[-1]))]
    np.testing.assert_array_equal(data["time_s"].to_numpy(), expected_t)
    assert list(data.index) == list(range(1, len(expected_t) + 1)) and data.index.name == "sample"
    assert meta["time_base"] == "EngSpd" and meta["n_samples"] == len(expected_t)
    assert meta["time_start_s"] == pytest.approx(0.05) and meta["time_end_s"] == expected_t[-1]
    ch = meta["channels"]
    assert [ch[n]["group"] for n in ("EngSpd", "Brake", "FuelFlow")] == [0, 1, 2]
    assert ch["EngSpd"]["rate_Hz"] == pytest.approx(100) and ch["Brake"]["rate_Hz"] == pytest.approx(50)
    assert ch["Gear"]["rate_Hz"] == pytest.approx(10) and ch["Gear"]["samples"] == len(T10)
    assert [ch[n]["merge"] for n in ("EngSpd", "FuelFlow", "Gear", "Brake")] == \
        ["interpolated", "interpolated", "held", "held"]


def test_mdf_float_channel_interpolated_to_known_signal(log):
    data, _, _ = mdf_channels(log, ["EngSpd", "FuelFlow"])
    t = data["time_s"].to_numpy()
    np.testing.assert_allclose(data["FuelFlow"].to_numpy(), fuel_g_per_s(t), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(data["EngSpd"].to_numpy(), 800 + 50 * np.sin(t))  # its own nodes: exact


def test_mdf_integer_channels_held_never_fractional(log):
    data, _, _ = mdf_channels(log, ["EngSpd", "Gear", "Brake"])
    t = data["time_s"].to_numpy()
    assert data["Gear"].dtype.kind in "iu" and data["Brake"].dtype.kind in "iu"
    np.testing.assert_array_equal(data["Gear"].to_numpy(), _held(T10, GEAR, t))
    np.testing.assert_array_equal(data["Brake"].to_numpy(), _held(T50, BRAKE, t))
    assert set(data["Brake"].unique()) == {0, 1}


def test_mdf_float_flag_named_integer_is_held(log):
    data, _, meta = mdf_channels(log, ["EngSpd", "Clutch"], integer=["Clutch"])
    t = data["time_s"].to_numpy()
    np.testing.assert_array_equal(data["Clutch"].to_numpy(), _held(T10, FLAG, t))
    assert meta["channels"]["Clutch"]["merge"] == "held"
    interpolated, _, _ = mdf_channels(log, ["EngSpd", "Clutch"])
    assert not np.isin(interpolated["Clutch"].to_numpy(), [0.0, 1.0]).all()  # the truth needs the hold


def test_mdf_time_channel_chosen(log):
    data, _, meta = mdf_channels(log, ["EngSpd", "Gear"], time_channel="Gear")
    np.testing.assert_array_equal(data["time_s"].to_numpy(), T10)
    np.testing.assert_array_equal(data["Gear"].to_numpy(), GEAR)
    assert meta["time_base"] == "Gear"


def test_mdf_units_from_metadata(log):
    _, units, meta = mdf_channels(log, ["EngSpd", "EngTrq", "FuelFlow", "Gear"])
    assert units == {"EngSpd": "rpm", "EngTrq": "Nm", "FuelFlow": "g/s", "Gear": None}
    assert meta["channels"]["FuelFlow"]["unit"] == "g/s"


def test_mdf_loads_only_the_named_channels(log, monkeypatch):
    """asammdf is opened with a load filter of the named channels and asked for their data only."""
    import asammdf

    calls = {}

    class Spy(asammdf.MDF):
        def __init__(self, name=None, *args, **kwargs):
            calls["channels"] = kwargs.get("channels")
            super().__init__(name, *args, **kwargs)

        def select(self, channels, *args, **kwargs):
            calls["select"] = list(channels)
            return super().select(channels, *args, **kwargs)

    monkeypatch.setattr(asammdf, "MDF", Spy)
    mdf_channels(log, ["EngSpd", "Gear"])
    assert set(calls["channels"]) == {"EngSpd", "Gear"}
    assert [c[0] for c in calls["select"]] == ["EngSpd", "Gear"]


def test_mdf_missing_channel_offers_nearest(log):
    with pytest.raises(KitError) as e:
        mdf_channels(log, ["EngSpd", "EngSped"])
    assert "nearest: 'EngSpd'" in str(e.value) and e.value.column == "EngSped"


def test_mdf_ambiguous_channel_and_group_pick(tmp_path):
    path = tmp_path / "twice.mf4"
    t = np.arange(0, 2, 0.1)
    write_mf4(path, [(pd.DataFrame({"time_s": t, "VehSpd": t}), {"VehSpd": "km/h"}),
                     (pd.DataFrame({"time_s": t, "VehSpd": 2 * t}), {"VehSpd": "mph"})])
    with pytest.raises(KitError, match=r"groups 0, 1: name the group as 'VehSpd@<group>'"):
        mdf_channels(path, ["VehSpd"])
    data, units, meta = mdf_channels(path, ["VehSpd@1"])
    np.testing.assert_array_equal(data["VehSpd@1"].to_numpy(), 2 * t)
    assert units == {"VehSpd@1": "mph"} and meta["channels"]["VehSpd@1"]["group"] == 1
    with pytest.raises(KitError, match="in group 5"):
        mdf_channels(path, ["VehSpd@5"])


def test_mdf_no_common_span_refused(tmp_path):
    path = tmp_path / "apart.mf4"
    write_mf4(path, [(pd.DataFrame({"time_s": [0.0, 1.0], "A": [0.0, 1.0]}), {}),
                     (pd.DataFrame({"time_s": [2.0, 3.0], "B": [0.0, 1.0]}), {})])
    with pytest.raises(KitError, match="time spans overlap"):
        mdf_channels(path, ["A", "B"])


def test_mdf_not_mdf_refused(book, tmp_path):
    with pytest.raises(KitError, match="a readable ASAM MDF file.*not an MDF identifier"):
        mdf_channels(book, ["EngSpd"])


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_mdf_truncated_refused(log, tmp_path):
    """(asammdf's half-built reader complains when it is collected: its own noise, silenced here.)"""
    import gc

    path = tmp_path / "cut.mf4"
    path.write_bytes(log.read_bytes()[:400])
    with pytest.raises(KitError, match="a readable ASAM MDF file"):
        mdf_channels(path, ["EngSpd"])
    gc.collect()


def test_mdf3_log_read_alike(log, tmp_path):
    """The same log converted to MDF 3.30: same values, same units, the gear still held."""
    import asammdf

    with asammdf.MDF(log) as m4:
        m3 = m4.convert("3.30")
        path = m3.save(tmp_path / "drive.mdf", overwrite=True)
        m3.close()
    data, units, meta = mdf_channels(path, ["EngSpd", "FuelFlow", "Gear"])
    t = data["time_s"].to_numpy()
    assert meta["version"] == "3.30" and units == {"EngSpd": "rpm", "FuelFlow": "g/s", "Gear": None}
    np.testing.assert_allclose(data["FuelFlow"].to_numpy(), fuel_g_per_s(t), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(data["Gear"].to_numpy(), _held(T10, GEAR, t))


def test_mdf_in_a_dat_file(log, tmp_path):
    path = tmp_path / "drive.dat"
    path.write_bytes(log.read_bytes())
    data, _, _ = mdf_channels(path, ["Gear"])
    np.testing.assert_array_equal(data["Gear"].to_numpy(), GEAR)


def test_write_mf4_byte_stable(tmp_path, monkeypatch):
    import time

    frame = [(pd.DataFrame({"time_s": T10, "Gear": GEAR}), {})]
    write_mf4(tmp_path / "a.mf4", frame)
    real = time.time
    monkeypatch.setattr(time, "time", lambda: real() + 86400 * 400)
    write_mf4(tmp_path / "b.mf4", frame)
    assert (tmp_path / "a.mf4").read_bytes() == (tmp_path / "b.mf4").read_bytes()
