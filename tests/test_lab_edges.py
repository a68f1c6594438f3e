"""Lab exports at the edges of what the reader detects: thousands separators, angle units for a percentage,
spreadsheet markers, unit spellings, tables that start in column B, quoted line breaks.

Every expected value is what the test wrote into its file (a German ``1.500`` is 1500 rpm, a US ``1,500`` is
1500 rpm, 1 psi is 6894.757293168 Pa = 0.06894757 bar by definition); a file that could be read two ways is
an error that names the line, the column, the cell and the key to state, never a guess.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline import units
from pipeline.errors import KitError
from pipeline.kit import readers
from pipeline.kit.schema import ColumnMap, FileSource

#: the engine map's columns in a German test cell's names
DE = {"speed_rpm": ColumnMap(name="Drehzahl"), "torque_Nm": ColumnMap(name="Moment"),
      "fuel_g_per_s": ColumnMap(name="Kraftstoff"), "throttle_pct": ColumnMap(name="Drosselklappe"),
      "kind": ColumnMap(name="Messart", values={"Kennfeld": "map", "Volllast": "full_load"})}
DE_HEADER = "Drehzahl [1/min];Moment [Nm];Kraftstoff [g/h];Drosselklappe [%];Messart\n"


def en_columns(speed: str = "Speed") -> dict:
    """The engine map's columns in an English-speaking lab's names (units in the header)."""
    return {"speed_rpm": ColumnMap(name=speed), "torque_Nm": ColumnMap(name="Torque"),
            "fuel_g_per_s": ColumnMap(name="Fuel"), "throttle_pct": ColumnMap(name="Throttle"),
            "kind": ColumnMap(name="Kind")}


def write(path: Path, text: str, encoding: str = "utf-8") -> Path:
    path.write_bytes(text.encode(encoding))
    return path


def read(path: Path, kind: str = "engine_map", columns=None, **dialect):
    frame, _ = readers.read_csv(path, kind, None, columns if columns is not None else DE,
                                FileSource(path=path.name, dialect=dialect))
    return frame


# --- thousands separators -----------------------------------------------------------------------------------

def test_a_thousands_dot_under_a_stated_decimal_comma_is_refused_not_read_as_a_decimal_point(tmp_path):
    """``1.000`` in a decimal-comma file is 1000 rpm to the lab and 1.0 to a number parser: the reader must stop
    at that cell and say which key reads it."""
    p = write(tmp_path / "Kennfeld.csv", DE_HEADER + "1.000;45,5;1.250,0;20;Kennfeld\n1.500;80,25;2.500,5;45;Kennfeld\n"
                                                     "2.000;90,0;3.100,0;100;Volllast\n", "cp1252")
    with pytest.raises(KitError) as e:
        read(p, decimal=",")
    msg = str(e.value)
    assert "line 2" in msg and "'speed_rpm'" in msg and "found '1.000'" in msg
    assert "thousands: '.'" in msg and "engine_map" in msg


def test_a_stated_thousands_separator_is_removed_where_it_groups(tmp_path):
    p = write(tmp_path / "Kennfeld.csv", DE_HEADER + "1.000;45,5;1.250,0;20;Kennfeld\n1.500;80,25;12.345,5;45;Kennfeld\n"
                                                     "2.000;90,0;3.100;100;Volllast\n", "cp1252")
    m = read(p, decimal=",", thousands=".")
    assert m["speed_rpm"].tolist() == [1000.0, 1500.0, 2000.0]
    assert m["torque_Nm"].tolist() == [45.5, 80.25, 90.0]
    np.testing.assert_allclose(m["fuel_g_per_s"], np.array([1250.0, 12345.5, 3100.0]) / 3600.0, rtol=1e-15)


def test_a_stated_thousands_separator_out_of_its_groups_is_refused(tmp_path):
    """``1.50`` is no thousands group (two digits after the dot): with thousands '.' stated it is neither 150 nor 1.5."""
    p = write(tmp_path / "Kennfeld.csv", DE_HEADER + "1.000;45,5;1,25;20;Kennfeld\n1.50;80,25;2,5;45;Kennfeld\n"
                                                     "2.000;90,0;3,1;100;Volllast\n")
    with pytest.raises(KitError, match=r"line 3, column 'speed_rpm'.*found '1\.50'"):
        read(p, decimal=",", thousands=".")


def test_numbers_all_shaped_like_a_thousands_group_leave_the_decimal_mark_unsure(tmp_path):
    """A tab file whose only comma numbers are ``1,500``, ``2,000``: 1.5 with a decimal comma, 1500 with a US
    thousands comma. Detection must not pick one."""
    text = "Drehzahl [rpm]\tMoment [Nm]\tKraftstoff [g/h]\tDrosselklappe [%]\tMessart\n" \
           "1,500\t45\t1,234\t20\tKennfeld\n2,000\t80\t2,468\t40\tKennfeld\n3,000\t90\t3,000\t100\tVolllast\n"
    p = write(tmp_path / "map.txt", text)
    with pytest.raises(KitError, match=r"every number with a ',' is of the form 1,500.*thousands: ','.*found '1,500'"):
        read(p)
    m = read(p, decimal=".", thousands=",")
    assert m["speed_rpm"].tolist() == [1500.0, 2000.0, 3000.0]
    np.testing.assert_allclose(m["fuel_g_per_s"], np.array([1234.0, 2468.0, 3000.0]) / 3600.0, rtol=1e-15)
    with pytest.raises(KitError, match=r"line 2, column 'speed_rpm'.*thousands: ','.*found '1,500'"):
        read(p, decimal=".")  # the comma left in: named, with the key that reads it


def test_a_comma_number_that_cannot_be_a_group_makes_the_decimal_comma_sure(tmp_path):
    """``0,500`` (a leading zero) and ``45,5`` are no thousands groups: the decimal comma is detected and ``1,500``
    beside them is 1.5."""
    text = "Drehzahl [rpm]\tMoment [Nm]\tKraftstoff [g/s]\tDrosselklappe [%]\tMessart\n" \
           "1500\t1,500\t0,500\t20\tKennfeld\n2000\t45,5\t1,250\t40\tKennfeld\n3000\t90\t2\t100\tVolllast\n"
    m = read(write(tmp_path / "map.txt", text))
    assert m["torque_Nm"].tolist() == [1.5, 45.5, 90.0]
    assert m["fuel_g_per_s"].tolist() == [0.5, 1.25, 2.0]


def test_a_thousands_separator_is_refused_for_a_workbook(tmp_path):
    """A sheet's stored numbers are rendered with '.' (2.125 stays 2.125): stripping '.' there would read 2125."""
    from kitgen.export_binary import write_xlsx
    import pandas as pd

    p = write_xlsx(tmp_path / "m.xlsx", pd.DataFrame({"Drehzahl": [1500.0, 2000.0], "Moment": [2.125, 45.5],
                                                      "Kraftstoff": [1.0, 2.0], "Drosselklappe": [20.0, 100.0],
                                                      "Messart": ["Kennfeld", "Volllast"]}))
    with pytest.raises(KitError, match=r"m\.xlsx \(sheet 'Data'\).*no thousands separator for a workbook"):
        read(p, decimal=",", thousands=".")


# --- units ----------------------------------------------------------------------------------------------------

def test_an_angle_is_no_percentage():
    """pint takes a radian as dimensionless, so 20 deg would pass as 34.9 % of a throttle's travel."""
    for unit in ("deg", "°", "grad", "rad", "arcmin"):
        with pytest.raises(units.UnitError, match="is an angle"):
            units.conversion_or_raise("pct", unit)
    assert units.conversion_or_raise("pct", "%") == (1.0, 0.0)
    assert units.conversion_or_raise("pct", "fraction") == (100.0, 0.0)


def test_a_throttle_angle_column_is_refused_naming_the_file_and_column(tmp_path):
    p = write(tmp_path / "m.csv", "Speed [rpm],Torque [Nm],Fuel [g/s],Throttle [deg],Kind\n"
                                  "1500,45.5,1.25,20,map\n2000,80.25,2.5,45,map\n2500,90,3,60,full_load\n")
    cols = en_columns()
    with pytest.raises(KitError) as e:
        read(p, columns=cols)
    assert str(e.value).startswith(p.as_posix()) and "'throttle_pct'" in str(e.value) and "is an angle" in str(e.value)


def test_upper_case_unit_spellings_read_as_their_units(tmp_path):
    """Test-cell software writes RPM, PSI, KPA, KG/H; pint is case-sensitive."""
    assert units.conversion_or_raise("rpm", "RPM") == (1.0, 0.0)
    assert units.conversion_or_raise("bar", "PSI")[0] == pytest.approx(6894.757293168 / 1e5, rel=1e-12)
    assert units.conversion_or_raise("bar", "KPA")[0] == pytest.approx(0.01, rel=1e-12)
    assert units.conversion_or_raise("g_per_s", "KG/H")[0] == pytest.approx(1000.0 / 3600.0, rel=1e-12)
    p = write(tmp_path / "m.csv", "N [RPM],T [Nm],Fuel [KG/H],Throttle [%],Kind\n1500,45.5,3.6,20,map\n"
                                  "2000,80.25,7.2,40,map\n2500,90,10.8,100,full_load\n")
    cols = {"speed_rpm": ColumnMap(name="N"), "torque_Nm": ColumnMap(name="T"), "fuel_g_per_s": ColumnMap(name="Fuel"),
            "throttle_pct": ColumnMap(name="Throttle"), "kind": ColumnMap(name="Kind")}
    m = read(p, columns=cols)
    assert m["speed_rpm"].tolist() == [1500.0, 2000.0, 2500.0]
    np.testing.assert_allclose(m["fuel_g_per_s"], [1.0, 2.0, 3.0], rtol=1e-12)


def test_a_units_row_and_a_header_may_spell_one_unit_two_ways(tmp_path):
    """``rpm`` in the header and ``1/min`` in the units row are one unit (docs/kit.md); ``Nm`` under ``rpm`` is not."""
    head = "Speed [rpm],Torque [Nm],Fuel [g/s],Throttle [%],Kind\n"
    body = "1500,45.5,1.25,20,map\n2000,80.25,2.5,40,map\n2500,90,3,100,full_load\n"
    cols = en_columns()
    m = read(write(tmp_path / "a.csv", head + "1/min,N.m,g/s,%,-\n" + body), columns=cols)
    assert m["speed_rpm"].tolist() == [1500.0, 2000.0, 2500.0] and m["torque_Nm"].tolist() == [45.5, 80.25, 90.0]
    with pytest.raises(KitError, match=r"line 2.*one unit for column 'Speed \[rpm\]'.*found 'Nm'"):
        read(write(tmp_path / "b.csv", head + "Nm,Nm,g/s,%,-\n" + body), columns=cols)


def test_a_unit_the_file_states_wrongly_is_the_files_error(tmp_path):
    """``bar(g)`` (gauge) is no unit pint reads as a pressure: the message names the file and its units row, not
    vehicle.yaml, which stated nothing."""
    p = write(tmp_path / "spin.csv", "Gang,Temp,Druck,Drehzahl,Verlust\n-,degC,bar(g),rpm,Nm\n"
                                     "1,40,6,1000,2.5\n1,40,6,2000,3.5\n")
    cols = {"gear": ColumnMap(name="Gang"), "oil_temp_C": ColumnMap(name="Temp"),
            "line_pressure_bar": ColumnMap(name="Druck"), "input_speed_rpm": ColumnMap(name="Drehzahl"),
            "loss_torque_Nm": ColumnMap(name="Verlust")}
    with pytest.raises(KitError) as e:
        read(p, "trans_spin_loss", cols)
    msg = str(e.value)
    assert msg.startswith(p.as_posix() + ", line 2, column 'line_pressure_bar'"), msg
    assert "vehicle.yaml" not in msg.split(";")[0] and "the unit the file gives column 'Druck'" in msg


# --- cells and layout -----------------------------------------------------------------------------------------

def test_spreadsheet_missing_markers_are_missing(tmp_path):
    """A trace's engine speed is optional: ``#N/A`` (Excel), ``#NV`` (German Excel), ``---`` (a DAQ) are gaps."""
    for marker in ("#N/A", "#NV", "---", "n/a"):
        p = write(tmp_path / "t.csv", f"time_s,vehicle_speed_mph,engine_speed_rpm\n0,0,700\n1,1.5,{marker}\n2,3.0,900\n")
        t = read(p, "trace", {})
        assert t["engine_speed_rpm"].isna().tolist() == [False, True, False], marker
        assert t["vehicle_speed_mph"].tolist() == [0.0, 1.5, 3.0]
    p = write(tmp_path / "r.csv", "time_s,vehicle_speed_mph\n0,0\n1,#N/A\n2,3.0\n")
    with pytest.raises(KitError, match=r"line 3, column 'vehicle_speed_mph': expected a value.*found '#N/A'"):
        read(p, "trace", {})


def test_a_table_that_starts_in_the_second_column_is_read(tmp_path):
    """A line-leading delimiter, and a sheet whose table starts in B1 under a title in A1."""
    import openpyxl

    cols = en_columns()
    p = write(tmp_path / "m.csv", ",Speed [rpm],Torque [Nm],Fuel [g/s],Throttle [%],Kind\n"
                                  ",1500,45.5,1.25,20,map\n,2000,80.25,2.5,40,map\n,2500,90,3,100,full_load\n")
    m = read(p, columns=cols)
    assert m["speed_rpm"].tolist() == [1500.0, 2000.0, 2500.0] and list(m.index) == [2, 3, 4]
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Data"
    ws["A1"] = "Engine map, cell 3"
    for j, h in enumerate(["Speed [rpm]", "Torque [Nm]", "Fuel [g/s]", "Throttle [%]", "Kind"]):
        ws.cell(row=2, column=2 + j, value=h)
    for i, row in enumerate([(1500, 45.5, 1.25, 20, "map"), (2000, 80.25, 2.5, 40, "map"),
                             (2500, 90, 3, 100, "full_load")]):
        for j, v in enumerate(row):
            ws.cell(row=3 + i, column=2 + j, value=v)
    wb.save(tmp_path / "m.xlsx")
    x = read(tmp_path / "m.xlsx", columns=cols)
    assert x["torque_Nm"].tolist() == [45.5, 80.25, 90.0] and list(x.index) == [3, 4, 5]


def test_a_header_with_a_quoted_line_break_keeps_the_line_numbers(tmp_path):
    """The header spans lines 1-2, so the third data row, with the bad kind, is line 5 of the file."""
    p = write(tmp_path / "m.csv", '"Engine Speed\n[rpm]",Torque [Nm],Fuel [g/s],Throttle [%],Kind\n'
                                  "1500,45.5,1.25,20,map\n2000,80.25,2.5,45,full_load\n2500,-10.5,0,0,bogus\n")
    cols = en_columns(speed="Engine Speed")
    with pytest.raises(KitError, match=r"line 5, column 'kind'.*found 'bogus'"):
        read(p, columns=cols)


def test_a_workbooks_layout_error_names_the_sheet_and_counts_rows(tmp_path):
    from kitgen.export_binary import write_xlsx
    import pandas as pd

    frame = pd.DataFrame({"Speed": [1500.0, 2000.0], "Torque": [45.5, 80.0], "Speed ": [1.0, 2.0]})
    frame.columns = ["Speed", "Torque", "Speed"]
    p = write_xlsx(tmp_path / "m.xlsx", frame)
    with pytest.raises(KitError) as e:
        read(p, columns={})
    assert str(e.value).startswith(f"{p.as_posix()} (sheet 'Data'), row 1"), str(e.value)


def test_a_trailing_delimiter_on_the_data_lines_or_the_header_only(tmp_path):
    """Spreadsheet exports end some lines with a delimiter: the data lines only, or the header only."""
    cols = en_columns()
    head = "Speed [rpm],Torque [Nm],Fuel [g/s],Throttle [%],Kind"
    rows = ["1500,45.5,1.25,20,map", "2000,80.25,2.5,40,map", "2500,90,3,100,full_load"]
    for name, text in [("data.csv", head + "\n" + "".join(r + ",\n" for r in rows)),
                       ("header.csv", head + ",\n" + "".join(r + "\n" for r in rows)),
                       ("units.csv", "Speed,Torque,Fuel,Throttle,Kind\nrpm,Nm,g/s,%,-\n" + "".join(r + ",\n" for r in rows))]:
        m = read(write(tmp_path / name, text), columns=cols)
        assert m["speed_rpm"].tolist() == [1500.0, 2000.0, 2500.0], name
        assert m["torque_Nm"].tolist() == [45.5, 80.25, 90.0], name
    with pytest.raises(KitError):  # a sixth field that holds a value is no trailing delimiter
        read(write(tmp_path / "extra.csv", head + "\n" + "".join(r + ",7\n" for r in rows)), columns=cols)


def test_a_sheets_text_decimal_comma_is_named_with_the_key_that_reads_it(tmp_path):
    from kitgen.export_binary import write_xlsx
    import pandas as pd

    frame = pd.DataFrame({"Speed": ["1500", "2000", "2500"], "Torque": ["45,5", "80,25", "90"],
                          "Fuel": ["1,25", "2,5", "3"], "Throttle": ["20", "40", "100"],
                          "Kind": ["map", "map", "full_load"]})
    p = write_xlsx(tmp_path / "m.xlsx", frame)
    cols = en_columns()
    with pytest.raises(KitError, match=r"row 2, column 'torque_Nm'.*decimal: ','.*found '45,5'"):
        read(p, columns=cols)
    assert read(p, columns=cols, decimal=",")["torque_Nm"].tolist() == [45.5, 80.25, 90.0]


def test_clock_times_are_seconds_after_the_first_sample(tmp_path):
    """A DAQ's time of day, across midnight, and ISO 8601 stamps; a units row naming the format."""
    p = write(tmp_path / "t.csv", "Time,Speed\nhh:mm:ss.sss,mph\n23:59:59.500,0\n00:00:00.500,1.5\n00:00:01.500,3\n")
    frame, info = readers.read_csv(p, "trace", None, {"time_s": ColumnMap(name="Time"),
                                                      "vehicle_speed_mph": ColumnMap(name="Speed")})
    assert frame["time_s"].tolist() == [0.0, 1.0, 2.0]
    assert frame["vehicle_speed_mph"].tolist() == [0.0, 1.5, 3.0]
    assert info["sources"][0]["time_from_clock"] == {"column": "time_s", "read_as": "clock time hh:mm:ss",
                                                   "zero_at": "23:59:59.500"}
    p = write(tmp_path / "i.csv", "time_s;vehicle_speed_mph\n2024-03-12T09:00:00,000;0\n2024-03-12T09:00:00,250;1,5\n"
                                  "2024-03-12T09:00:01,250;3\n")
    assert read(p, "trace", {})["time_s"].tolist() == [0.0, 0.25, 1.25]
    p = write(tmp_path / "bad.csv", "time_s,vehicle_speed_mph\n09:00:00,0\nlater,1\n09:00:02,3\n")
    with pytest.raises(KitError, match=r"line 2, column 'time_s': expected a number; found '09:00:00'"):
        read(p, "trace", {})  # a column only partly of clock times is not read as one


# --- logs, several files, volumes ---------------------------------------------------------------------------

def test_an_mdf_samples_invalidation_bits_make_it_missing(tmp_path):
    """MDF 4 flags samples the logger could not measure; before, their stored 0 Nm was read as a torque."""
    from asammdf import MDF, Signal

    t = np.round(np.arange(0.0, 20.0, 0.01), 6)
    torque = 60.0 + 10.0 * np.sin(t)
    invalid = np.zeros(len(t), dtype=bool)
    invalid[500:600] = True
    torque[invalid] = 0.0
    log = MDF(version="4.10")
    log.append([Signal(torque, t, name="EngTrq", unit="Nm", invalidation_bits=invalid),
                Signal(5.0 + 0.01 * torque, t, name="LinePrs", unit="bar"),
                Signal(np.full(len(t), 3, dtype=np.int8), t, name="Gear"),
                Signal(np.zeros(len(t), dtype=np.uint8), t, name="BrkSw")])
    p = tmp_path / "lp.mf4"
    log.save(p, overwrite=True)
    log.close()
    cols = {"gear": ColumnMap(name="Gear"), "engine_torque_Nm": ColumnMap(name="EngTrq"),
            "line_pressure_bar": ColumnMap(name="LinePrs"), "brake": ColumnMap(name="BrkSw")}
    with pytest.raises(KitError, match=r"lp\.mf4, sample 501, column 'engine_torque_Nm': expected a value"):
        readers.read_csv(p, "line_pressure", None, cols, FileSource(path=p.name))
    from pipeline.kit.labfiles import mdf_channels

    frame, _, meta = mdf_channels(p, ["EngTrq", "LinePrs"])
    assert meta["channels"]["EngTrq"]["invalid_samples"] == 100
    assert frame["EngTrq"].isna().sum() == 100 and "invalid_samples" not in meta["channels"]["LinePrs"]
    np.testing.assert_allclose(frame["EngTrq"].dropna(), 60.0 + 10.0 * np.sin(t[~invalid]))


def test_a_stand_log_too_slow_for_its_steady_window_has_it_widened_and_says_so():
    """At 1 Hz the 5 s default window holds 5 samples: noise split one hold into two points before (6 points from
    the probe's 4 holds). The window is widened to 10 samples, never a hold split, and the trail says why."""
    from kitgen.export_logs import stand_log
    from pipeline.kit.steady_state import find_steady_points
    import pandas as pd

    points = pd.DataFrame({"gear": [1, 1, 1, 1], "oil_temp_C": [40.0] * 4, "line_pressure_bar": [6.0] * 4,
                           "input_speed_rpm": [500.0, 1000.0, 1500.0, 2000.0], "loss_torque_Nm": [1.5, 2.5, 3.2, 3.9]})
    kw = dict(hold=["input_speed_rpm"], monitor=["loss_torque_Nm", "oil_temp_C", "line_pressure_bar"],
              setpoints=["gear"], file="spin.csv")
    for seed in range(8):
        slow = find_steady_points(stand_log(points, hold=["input_speed_rpm"], rate_Hz=1.0, hold_s=60.0, seed=seed), **kw)
        speeds = slow.points["input_speed_rpm"].round(-2).tolist()
        assert len(speeds) == len(set(speeds)) and set(speeds) <= {500.0, 1000.0, 1500.0, 2000.0}, (seed, speeds)
        assert slow.min_window_raised["stated_s"] == 5.0 and slow.min_window_raised["used_s"] == 10.0
        assert slow.criteria["min_window_s"] == 10.0
    fast = find_steady_points(stand_log(points, hold=["input_speed_rpm"], rate_Hz=10.0, hold_s=60.0, seed=1), **kw)
    assert fast.min_window_raised is None and fast.criteria["min_window_s"] == 5.0
    assert fast.points["input_speed_rpm"].round(-2).tolist() == [500.0, 1000.0, 1500.0, 2000.0]


def test_a_file_name_field_takes_a_known_value_with_its_underscore(tmp_path):
    """``{test_weight}_{cycle}.csv`` on ``fuel_economy_udds.csv``: the known test weight, not ``fuel``."""
    import shutil

    from datapaths import ROOT
    from pipeline.kit.schema import load_kit

    for d in ("raw/epa/synth8", "raw/fev/synth8"):
        shutil.copytree(ROOT / d, tmp_path / d)
    yaml = tmp_path / "raw/epa/synth8/vehicle.yaml"
    yaml.write_text(yaml.read_text().replace("\n  etw:\n", "\n  fuel_economy:\n", 1)
                    .replace('electrical_load_from: {value: "etw"', 'electrical_load_from: {value: "fuel_economy"'))
    kit = load_kit("synth8", tmp_path)
    assert "fuel_economy" in kit.config.test_weights
    p = write(tmp_path / "fuel_economy_udds.csv", "test_id,time_s,voltage_V,current_A\nT1,0,14.0,30\nT1,1,14.1,31\n")
    frame, _ = readers.read_files([p], "accessory_load", kit, {},
                                  FileSource(path=p.name, from_name="{test_weight}_{cycle}.csv"))
    assert set(frame["test_weight"]) == {"fuel_economy"} and set(frame["cycle"]) == {"udds"}


def test_logs_in_several_files_each_from_zero(tmp_path):
    """Two line-pressure logs each start at 0 s: two logs. Two coastdown days of one test weight: the message
    names the file where the time restarts and the key that tells the runs apart; a duplicate across files
    names both files' own lines."""
    rows = "".join(f"{0.5 * k:.1f},2,{50 + k},{5 + 0.01 * k:.2f},0\n" for k in range(20))
    a = write(tmp_path / "lp1.csv", "time_s,gear,engine_torque_Nm,line_pressure_bar,brake\n" + rows)
    b = write(tmp_path / "lp2.csv", "time_s,gear,engine_torque_Nm,line_pressure_bar,brake\n" + rows)
    frame, _ = readers.read_files([a, b], "line_pressure", None, {}, FileSource(path=[a.name, b.name]))
    assert len(frame) == 40 and frame["engine_torque_Nm"].tolist() == 2 * [50.0 + k for k in range(20)]
    days = []
    for d in (1, 2):
        text = "".join(f"{0.2 * k:.1f},{75 - 0.1 * k - 0.01 * d:.3f},8,etw\n" for k in range(60))
        days.append(write(tmp_path / f"day{d}.csv", "time_s,vehicle_speed_mph,gear,test_weight\n" + text))
    with pytest.raises(KitError) as e:
        readers.read_files(days, "coastdown_drive", None, {}, FileSource(path=[p.name for p in days]))
    msg = str(e.value)
    assert msg.startswith(f"{days[1].as_posix()}, line 2, column 'time_s'"), msg
    assert f"line 61 of {days[0].as_posix()} has 11.8" in msg and 'from_name: "day{run}.csv"' in msg
    frame, _ = readers.read_files(days, "coastdown_drive", None, {},
                                  FileSource(path=[p.name for p in days], from_name="day{run}.csv"))
    assert frame.groupby("run").size().to_dict() == {1: 60, 2: 60}
    up = write(tmp_path / "up.csv", "test_id,test_weight,cycle,bag_fuel_g,meter_fuel_g\nA,etw,udds,600,590\n"
                                    "B,etw,udds,610,600\n")
    down = write(tmp_path / "down.csv", "test_id,test_weight,cycle,bag_fuel_g,meter_fuel_g\nC,etw,hwfet,500,490\n"
                                        "B,etw,udds,610,600\n")
    with pytest.raises(KitError, match=rf"down\.csv, line 3, column 'test_id': expected one row per \(test_id\); "
                                       rf"line 3 of {down.as_posix()} repeats line 3 of {up.as_posix()}"):
        readers.read_files([up, down], "fuel_meter", None, {}, FileSource(path=[up.name, down.name]))


def test_cubic_centimetre_spellings_are_volumes():
    """1 cm³/min of a 0.75 kg/L fuel is 1e-3 L / 60 s x 750 g/L = 0.0125 g/s; 1 dm³/h is 1 L/h = 0.2083 g/s."""
    for unit in ("cm3/min", "ccm/min", "cc/min", "cm³/min"):
        assert units.is_volume_for("g_per_s", unit), unit
        assert units.volume_to_mass(np.array([1.0]), "g_per_s", unit, 0.75)[1] == pytest.approx(0.0125, rel=1e-12)
    assert units.volume_to_mass(np.array([1.0]), "g_per_s", "dm3/h", 0.75)[1] == pytest.approx(750 / 3600, rel=1e-12)
    assert not units.is_volume_for("g_per_s", "kg/h")


def test_a_neutral_hold_in_a_stand_log_is_set_aside_and_listed(tmp_path):
    """A spin-loss log that holds neutral (gear 0) between its gear-1 points: the contract has no gear 0, so the
    window is set aside with its reason; the log was refused whole before."""
    from kitgen.export_logs import stand_log
    import pandas as pd

    points = pd.DataFrame({"gear": [1, 0, 1], "oil_temp_C": [40.0, 40.0, 40.0], "line_pressure_bar": [6.0, 6.0, 6.0],
                           "input_speed_rpm": [500.0, 800.0, 1500.0], "loss_torque_Nm": [1.5, 1.0, 3.5]})
    p = tmp_path / "spin.csv"
    stand_log(points, hold=["input_speed_rpm"], seed=1).to_csv(p, index=False)
    frame, meta = readers.read_csv(p, "trans_spin_loss", None, {}, FileSource(path=p.name))
    assert frame["gear"].tolist() == [1, 1]
    assert frame["input_speed_rpm"].round(-2).tolist() == [500.0, 1500.0]
    windows = meta["sources"][0]["steady"]["windows"]
    aside = [w for w in windows if w["status"] == "set aside"]
    assert len(aside) == 1 and aside[0]["reason"] == "gear 0 (neutral): no gear of the contract"
    assert round(aside[0]["mean"]["input_speed_rpm"], -2) == 800.0


def test_files_in_different_units_keep_each_files_unit_in_the_audit_trail(tmp_path):
    """2000 rpm in one file and 2000 rpm written as 209.43951 rad/s (2000 x 2 pi / 60) in the other: both read as
    2000 rpm, and the trail gives each file's unit, not the last file's alone."""
    a = write(tmp_path / "wot_a.csv", "Speed [mph],Gear,Engine Speed [rpm],Torque [Nm],Throttle [%]\n"
                                      "20,2,2000,150,99\n30,2,3000,160,99\n")
    b = write(tmp_path / "wot_b.csv", "Speed [mph];Gear;Engine Speed [rad/s];Torque [Nm];Throttle [%]\n"
                                      "20;3;209,43951;150,5;99\n30;3;314,15927;161,5;99\n")
    cols = {"vehicle_speed_mph": ColumnMap(name="Speed"), "gear": ColumnMap(name="Gear"),
            "engine_speed_rpm": ColumnMap(name="Engine Speed"), "engine_torque_Nm": ColumnMap(name="Torque"),
            "throttle_pct": ColumnMap(name="Throttle")}
    frame, meta = readers.read_files([a, b], "wot_dyno", None, cols, FileSource(path=[a.name, b.name]))
    np.testing.assert_allclose(frame["engine_speed_rpm"], [2000.0, 3000.0, 2000.0, 3000.0], rtol=1e-7)  # 8 digits written
    assert meta["units"]["engine_speed_rpm"] == ["rpm", "rad/s"]
    assert meta["units"]["engine_torque_Nm"] == "Nm"


def test_a_cell_formatted_as_a_percentage_reads_as_the_percentage_shown(tmp_path):
    """Excel stores 20 % as 0.2 under a percent format; the lab's number, and the header's [%], is 20."""
    import openpyxl

    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Data"
    ws.append(["Speed [rpm]", "Torque [Nm]", "Fuel [g/s]", "Throttle [%]", "Kind"])
    for row in [(1500, 45.5, 1.25, 0.2, "map"), (2000, 80.25, 2.5, 0.45, "map"), (2500, 90, 3, 1, "full_load")]:
        ws.append(row)
    for r in range(2, 5):
        ws.cell(row=r, column=4).number_format = "0%" if r < 4 else "0.00%"
    ws.cell(row=2, column=2).number_format = "0.00"  # another format: untouched
    wb.save(tmp_path / "m.xlsx")
    cols = en_columns()
    frame, meta = readers.read_csv(tmp_path / "m.xlsx", "engine_map", None, cols, FileSource(path="m.xlsx"))
    assert frame["throttle_pct"].tolist() == [20.0, 45.0, 100.0]
    assert frame["torque_Nm"].tolist() == [45.5, 80.25, 90.0] and frame["fuel_g_per_s"].tolist() == [1.25, 2.5, 3.0]
    assert meta["sources"][0]["read_as"]["percent_cells_as_shown"] == 3


# --- rows of descriptions under the header ------------------------------------------------------------------

#: a test-cell export: names, units, a row of descriptions (as many automation systems write), then data
DESCRIBED = ("Drehzahl;Moment;Kraftstoff;Drosselklappe;Messart\n"
             "1/min;Nm;g/h;%;-\n"
             "Motordrehzahl;Effektives Moment;Kraftstoffmassenstrom (Coriolis);Drosselklappenstellung;Punktart\n"
             "1500;45,5;1250;20;Kennfeld\n2000;80,25;2500;45;Kennfeld\n2500;90;3100;100;Volllast\n")


def test_a_stated_row_of_descriptions_is_skipped_and_kept_in_the_audit_trail(tmp_path):
    """With dialect.description_rows: 1 the names (line 1), units (line 2) and data (lines 4-6) are read as
    written (1500 rpm; 1250 g/h = 1250 / 3600 g/s), and line 3 is listed as skipped. The same with a preamble
    and the header line stated (header on line 3, descriptions on line 5, data from line 6)."""
    p = write(tmp_path / "Kennfeld.csv", DESCRIBED, "cp1252")
    frame, meta = readers.read_csv(p, "engine_map", None, DE, FileSource(path=p.name, dialect={"description_rows": 1}))
    assert frame["speed_rpm"].tolist() == [1500.0, 2000.0, 2500.0] and list(frame.index) == [4, 5, 6]
    assert frame["torque_Nm"].tolist() == [45.5, 80.25, 90.0]
    np.testing.assert_allclose(frame["fuel_g_per_s"], np.array([1250.0, 2500.0, 3100.0]) / 3600.0, rtol=1e-15)
    assert meta["sources"][0]["read_as"]["description_lines"] == [3]
    q = write(tmp_path / "K2.csv", "Prüfstand: 3\nDatum: 12.03.2024\n" + DESCRIBED, "cp1252")
    frame2, meta2 = readers.read_csv(q, "engine_map", None, DE,
                                     FileSource(path=q.name, dialect={"header_line": 3, "description_rows": 1}))
    assert frame2["speed_rpm"].tolist() == [1500.0, 2000.0, 2500.0] and list(frame2.index) == [6, 7, 8]
    assert meta2["sources"][0]["read_as"]["description_lines"] == [5]


def test_an_unstated_row_of_descriptions_is_refused_with_the_key_to_state(tmp_path):
    """Without the key the description row reads as the header (the last number-free row above the data); the
    mapped name is then missing, and the error says which keys read the file."""
    p = write(tmp_path / "Kennfeld.csv", DESCRIBED, "cp1252")
    with pytest.raises(KitError) as e:
        read(p)
    msg = str(e.value)
    assert "column 'Drehzahl'" in msg and "line 3" in msg and "description_rows" in msg


def test_a_workbooks_row_of_descriptions_is_skipped_when_stated(tmp_path):
    import openpyxl

    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Data"
    ws.append(["Speed", "Torque", "Fuel", "Throttle", "Kind"])
    ws.append(["rpm", "Nm", "g/s", "%", "-"])
    ws.append(["engine speed", "brake torque", "fuel flow, Coriolis", "throttle position", "point type"])
    for row in [(1500, 45.5, 1.25, 20, "map"), (2000, 80.25, 2.5, 45, "map"), (2500, 90, 3, 100, "full_load")]:
        ws.append(row)
    wb.save(tmp_path / "m.xlsx")
    frame, meta = readers.read_csv(tmp_path / "m.xlsx", "engine_map", None, en_columns(),
                                   FileSource(path="m.xlsx", dialect={"description_rows": 1}))
    assert frame["torque_Nm"].tolist() == [45.5, 80.25, 90.0] and list(frame.index) == [4, 5, 6]
    assert meta["sources"][0]["read_as"]["description_lines"] == [3]


def test_an_mdf_channel_of_text_is_read_through_its_coded_values(tmp_path):
    """A gear logged as raw 1 and 2 with a value-to-text conversion (as a CAN database gives it: D1, D2):
    asammdf returns the texts. Mapped with ``values: {D1: 1, D2: 2}`` they read as gears 1 (first 5 s) and 2,
    held between samples; unmapped, the first text is refused at its sample. Before, any text channel was
    refused as not numeric."""
    from asammdf import MDF, Signal

    t = np.round(np.arange(0.0, 10.0, 0.1), 6)
    raw = np.where(t < 5.0, 1, 2).astype(np.uint8)
    log = MDF(version="4.10")
    log.append([Signal(50.0 + t, t, name="EngTrq", unit="Nm"), Signal(np.full(len(t), 5.0), t, name="LinePrs", unit="bar"),
                Signal(raw, t, name="Gear", conversion={"val_0": 1, "text_0": b"D1", "val_1": 2, "text_1": b"D2",
                                                        "default": b"N"}),
                Signal(np.zeros(len(t), dtype=np.uint8), t, name="BrkSw")])
    p = tmp_path / "lp.mf4"
    log.save(p, overwrite=True)
    log.close()
    cols = {"gear": ColumnMap(name="Gear", values={"D1": 1, "D2": 2}), "engine_torque_Nm": ColumnMap(name="EngTrq"),
            "line_pressure_bar": ColumnMap(name="LinePrs"), "brake": ColumnMap(name="BrkSw")}
    frame, _ = readers.read_csv(p, "line_pressure", None, cols, FileSource(path=p.name))
    assert frame["gear"].tolist() == [1] * 50 + [2] * 50
    np.testing.assert_allclose(frame["engine_torque_Nm"], 50.0 + t)
    from pipeline.kit.labfiles import mdf_channels

    _, _, meta = mdf_channels(p, ["Gear", "EngTrq"])
    assert meta["channels"]["Gear"]["text"] is True and meta["channels"]["Gear"]["merge"] == "held"
    cols["gear"] = ColumnMap(name="Gear")
    with pytest.raises(KitError, match=r"lp\.mf4, sample 1, column 'gear': expected a number; found 'D1'"):
        readers.read_csv(p, "line_pressure", None, cols, FileSource(path=p.name))
