"""Delimited lab text as test cells write it (pipeline.kit.labtext) and the reader's handling of what it finds.

Every expected value is the table the test wrote: the same rows come back whatever the dialect, and a file
that can be read two ways is an error that says what to state, never a guess.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import hypothesis.strategies as st
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings

from datapaths import ROOT
from pipeline.kit import labtext, readers
from pipeline.errors import KitError
from pipeline.kit.schema import ColumnMap, FileSource, load_kit

ROWS = [("1500", "45.5", "1.25", "map"), ("2000", "80.25", "2.5", "full_load"), ("2500", "-10.5", "0", "motoring")]


def write(path: Path, text: str, encoding: str = "utf-8") -> Path:
    path.write_bytes(text.encode(encoding))
    return path


def test_units_row_and_preamble_are_found(tmp_path):
    """A DAQ export: two metadata lines, a blank line, the header, a units row, then data (lines 6-8)."""
    p = write(tmp_path / "m.txt", "Test: sweep\r\nDate: 2013-05-02\r\n\r\nSpeed\tTorque\tFuel\tKind\r\n"
                                  "rpm\tNm\tkg/h\t-\r\n" + "".join("\t".join(r) + "\r\n" for r in ROWS))
    t = labtext.read_delimited(p)
    assert list(t.cells.columns) == ["Speed", "Torque", "Fuel", "Kind"]
    assert list(t.cells.index) == [6, 7, 8]
    assert t.units == {"Speed": "rpm", "Torque": "Nm", "Fuel": "kg/h", "Kind": None}
    assert t.metadata == {"Test": "sweep", "Date": "2013-05-02"}
    assert t.where["delimiter"] == {"value": "tab", "how": "detected"}
    assert t.where["header_line"] == 4 and t.where["units_line"] == 5 and t.where["line_endings"] == "CRLF"
    assert t.cells.loc[7, "Torque"] == "80.25"


def test_units_row_is_not_data(tmp_path):
    """The units row read as a data row would make 'rpm' a speed: the reader takes it as units instead."""
    p = write(tmp_path / "m.csv", "Speed,Torque\nrpm,Nm\n1500,45\n2000,60\n")
    t = labtext.read_delimited(p)
    assert list(t.cells["Speed"]) == ["1500", "2000"]
    with pytest.raises(KitError, match="line 2.*expected a number; found 'rpm'"):
        labtext_as_data(p)


def labtext_as_data(p: Path):
    """The same file with the units row stated absent: its first data row is 'rpm'."""
    t = labtext.read_delimited(p, {"units_row": False, "header_line": 1})
    num = pd.to_numeric(t.cells["Speed"], errors="coerce")
    if num.isna().any():
        ln = int(num.index[num.isna()][0])
        raise KitError(p, "a number", line=ln, found=t.cells.loc[ln, "Speed"])


@pytest.mark.parametrize("header, name, unit", [
    ("Engine Speed [1/min]", "Engine Speed", "1/min"), ("Torque (Nm)", "Torque", "Nm"),
    ("Eng_Spd__rpm", "Eng_Spd", "rpm"), ("speed_rpm", "speed_rpm", None), ("Oil [°C]", "Oil", "°C")])
def test_units_in_header_names(header, name, unit):
    assert labtext.header_unit(header) == ((name, unit) if unit else (header, None))


def test_semicolon_decimal_comma_latin1(tmp_path):
    """A German export: ';', decimal commas and a Windows-1252 degree sign, all detected."""
    body = "Drehzahl [1/min];Öl [°C];Moment [Nm]\n1500;90,5;45,25\n2000;91;80,125\n"
    t = labtext.read_delimited(write(tmp_path / "g.csv", body, "cp1252"))
    assert t.where["encoding"]["value"] == "cp1252" and t.where["decimal"]["value"] == ","
    assert list(t.cells["Moment [Nm]"]) == ["45.25", "80.125"] and list(t.cells["Öl [°C]"]) == ["90.5", "91"]
    assert t.units["Öl [°C]"] == "°C"


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "utf-16-be", "utf-8-sig"])
def test_utf16_and_bom(tmp_path, encoding):
    t = labtext.read_delimited(write(tmp_path / "u.txt", "a\tb\n1\t2,5\n", encoding))
    assert t.cells.loc[2, "b"] == "2.5"


def test_undecodable_bytes_ask_for_the_encoding(tmp_path):
    """0x81 is no character of Windows-1252 (and not UTF-8): the message says to state the encoding."""
    p = tmp_path / "x.csv"
    p.write_bytes(b"a,b\n1,2\n3,\x81\n")
    with pytest.raises(KitError, match=r"line 3.*state it as files: <kind>: \{dialect: \{encoding"):
        labtext.read_delimited(p)
    assert labtext.read_delimited(p, {"encoding": "latin-1"}).cells.loc[3, "b"] == "\x81"


def test_two_delimiters_that_fit_are_an_error(tmp_path):
    """Every line splits into two fields on ',' and on ';': state which."""
    p = write(tmp_path / "a.csv", "a,x;b,y\n1,5;2,5\n3,5;4,5\n")
    with pytest.raises(KitError, match="one delimiter that fits the file.*comma or semicolon"):
        labtext.read_delimited(p)
    t = labtext.read_delimited(p, {"delimiter": ";", "decimal": ","})
    assert list(t.cells.columns) == ["a,x", "b,y"] and t.cells.loc[2, "b,y"] == "2.5"


def test_both_decimal_marks_are_an_error(tmp_path):
    p = write(tmp_path / "d.csv", "a;b\n1,5;2.5\n")
    with pytest.raises(KitError, match="one decimal mark"):
        labtext.read_delimited(p)


def test_half_units_row_asks_what_it_is(tmp_path):
    """Under the header a row of 'rpm' and 'Nm' and two words pint does not know: a units row or not? State it."""
    p = write(tmp_path / "h.csv", "Speed,Torque,Cell,Op\nrpm,Nm,TC4,smith\n1500,40,1,2\n")
    with pytest.raises(KitError, match="units_row: true"):
        labtext.read_delimited(p)


def test_stated_header_line_wins_over_detection(tmp_path):
    """A setpoint table above the data: detection takes its header; the stated header line reads the data."""
    p = write(tmp_path / "s.csv", "Setpoint,Speed\nNominal,0\n\nspeed_rpm,loss_Nm\n1000,1.5\n2000,2.5\n")
    assert list(labtext.read_delimited(p).cells.columns) == ["Setpoint", "Speed"]
    assert list(labtext.read_delimited(p, {"header_line": 4}).cells.columns) == ["speed_rpm", "loss_Nm"]


def test_ragged_line_is_named(tmp_path):
    p = write(tmp_path / "r.csv", "a;b\n1;2\n3;4;5\n")
    with pytest.raises(KitError, match="line 3.*same number of fields"):
        labtext.read_delimited(p)


@pytest.fixture()
def kit_root(tmp_path):
    for d in ("raw/epa/synth8", "raw/fev/synth8"):
        shutil.copytree(ROOT / d, tmp_path / d)
    return tmp_path


def _engine_map_text(kit_root) -> pd.DataFrame:
    return pd.read_csv(kit_root / "raw/fev/synth8/engine_map.csv", dtype=str)


def test_unit_stated_twice_must_agree(kit_root):
    """The file says kg/h in its header, vehicle.yaml says g/s: an error naming both."""
    df = _engine_map_text(kit_root).rename(columns={"fuel_g_per_s": "Fuel [kg/h]"})
    p = kit_root / "raw/fev/synth8/engine_map.csv"
    df.to_csv(p, index=False)
    kit = load_kit("synth8", kit_root)
    with pytest.raises(KitError, match=r"vehicle.yaml says 'g/s' and the file 'kg/h'"):
        readers.read_csv(p, "engine_map", kit, {"fuel_g_per_s": ColumnMap(name="Fuel", unit="g/s")})
    same, _ = readers.read_csv(p, "engine_map", kit, {"fuel_g_per_s": ColumnMap(name="Fuel", unit="kg/hr")})
    theirs, _ = readers.read_csv(p, "engine_map", kit, {"fuel_g_per_s": ColumnMap(name="Fuel")})
    assert (same["fuel_g_per_s"] == theirs["fuel_g_per_s"]).all()
    plain = pd.to_numeric(_engine_map_text(kit_root)["Fuel [kg/h]"]) / 3.6  # kg/h -> g/s by hand
    assert theirs["fuel_g_per_s"].to_numpy() == pytest.approx(plain.to_numpy(), rel=1e-12)


def test_units_row_pint_cannot_read_names_the_cell(kit_root):
    p = kit_root / "raw/fev/synth8/engine_map.csv"
    lines = p.read_text().splitlines()
    lines.insert(1, "rpm,Nm,gramz/sec,%,-")
    p.write_text("\n".join(lines) + "\n")
    kit = load_kit("synth8", kit_root)
    with pytest.raises(KitError, match=r"line 2: expected a units row or data on line 2"):  # 4 of 5 cells units
        readers.read_csv(p, "engine_map", kit)
    stated = FileSource(path=p.name, dialect={"units_row": True})
    with pytest.raises(KitError, match=r"line 2, column 'fuel_g_per_s': expected a unit pint can read.*"
                                       r"found 'gramz/sec'"):
        readers.read_csv(p, "engine_map", kit, None, stated)


def test_a_value_neither_mapped_nor_valid_is_named(kit_root):
    """A value map for the point kind; a code the map does not know is named with its file and line."""
    df = _engine_map_text(kit_root)
    df["kind"] = df["kind"].map({"map": "Kennfeld", "full_load": "Volllast", "motoring": "Schlepp"})
    df.loc[4, "kind"] = "Leerlauf"  # idle: not a kind of the contract, and not mapped
    p = kit_root / "raw/fev/synth8/engine_map.csv"
    df.to_csv(p, index=False)
    kit = load_kit("synth8", kit_root)
    vm = {"kind": ColumnMap(values={"Kennfeld": "map", "Volllast": "full_load", "Schlepp": "motoring"})}
    with pytest.raises(KitError, match=r"engine_map.csv, line 6, column 'kind': expected one of map, full_load, "
                                       r"motoring \(or a value mapped.*found 'Leerlauf'"):
        readers.read_csv(p, "engine_map", kit, vm)


def test_empty_glob_and_unknown_format_are_errors(kit_root):
    y = kit_root / "raw/epa/synth8/vehicle.yaml"
    y.write_text(y.read_text().replace("files: {}", "files: {accessory_load: {path: 'elec/*.csv'}}"))
    kit = load_kit("synth8", kit_root)
    with pytest.raises(KitError, match=r"files.accessory_load.*elec/\*.csv matches no file"):
        readers.read(kit, "accessory_load")
    p = kit_root / "raw/epa/synth8/x.parquet"
    p.write_bytes(b"PAR1")
    with pytest.raises(KitError, match="format not supported: .parquet"):
        readers.read_csv(p, "fuel_meter", kit)


def test_file_source_stated_dialect_reaches_the_reader(kit_root):
    """A stated dialect in a files: entry (delimiter, decimal) is used as given."""
    p = kit_root / "raw/epa/synth8/shift_points.csv"
    df = pd.read_csv(p, dtype=str)
    (kit_root / "raw/epa/synth8/shifts.txt").write_text(
        "\n".join([";".join(df.columns)] + [";".join(r).replace(".", ",") for r in df.itertuples(index=False)]))
    kit = load_kit("synth8", kit_root)
    src = FileSource(path="shifts.txt", dialect={"delimiter": ";", "decimal": ","})
    got, meta = readers.read_csv(kit_root / "raw/epa/synth8/shifts.txt", "shift_points", kit, None, src)
    assert meta["sources"][0]["read_as"]["delimiter"] == {"value": "semicolon", "how": "stated"}
    assert got["vehicle_speed_mph"].tolist() == pd.to_numeric(df["vehicle_speed_mph"]).tolist()


CELL = st.one_of(st.integers(-10**6, 10**6).map(str),
                 st.floats(-1e6, 1e6, allow_nan=False).map(lambda x: repr(float(x))))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(st.tuples(CELL, CELL, CELL), min_size=1, max_size=20),
       delimiter=st.sampled_from([",", ";", "\t", "|"]), comma=st.booleans(),
       encoding=st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "cp1252"]),
       ending=st.sampled_from(["\n", "\r\n", "\r"]), units=st.booleans(), preamble=st.booleans())
def test_any_dialect_reads_back_the_same_numbers(tmp_path, rows, delimiter, comma, encoding, ending, units,
                                                  preamble):
    """Random numbers written in a random dialect read back as the same numbers (the written table is the truth)."""
    comma = comma and delimiter != ","
    def cell(c):
        return c.replace(".", ",") if comma else c
    lines = (["Rig: T1", ""] if preamble else []) + [delimiter.join(["a_rpm", "b [Nm]", "c"])]
    if units:
        lines.append(delimiter.join(["rpm", "Nm", "-"]))
    lines += [delimiter.join(cell(c) for c in r) for r in rows]
    p = tmp_path / "t.txt"
    p.write_bytes((ending.join(lines) + ending).encode(encoding))
    t = labtext.read_delimited(p)
    got = t.cells.map(float).to_numpy().tolist()
    assert got == [[float(c) for c in r] for r in rows]
