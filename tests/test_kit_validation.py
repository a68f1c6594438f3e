"""The kit contract: a valid kit passes; each corruption fails with a message
that names the file, the column, the line and what was expected.

The base kit is ``tests/kitfixture.py`` (valid by construction); every case
below edits one thing and states the message it must produce.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kitfixture import VEHICLE
from pipeline.errors import KitError
from pipeline.kit.schema import load_kit
from pipeline.kit.readers import read, validate


def fev(root: Path, name: str) -> Path:
    return root / "raw" / "fev" / VEHICLE / name


def epa(root: Path, name: str) -> Path:
    return root / "raw" / "epa" / VEHICLE / name


def edit_csv(path: Path, fn) -> None:
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    df = fn(df)
    df.to_csv(path, index=False, lineterminator="\n")


def set_cell(path: Path, row: int, col: str, value) -> None:
    """Set data row ``row`` (0-based; file line ``row + 2``)."""

    def fn(df):
        df.loc[row, col] = str(value)
        return df

    edit_csv(path, fn)


def edit_yaml(root: Path, old: str, new: str) -> None:
    p = epa(root, "vehicle.yaml")
    text = p.read_text()
    assert old in text, old
    p.write_text(text.replace(old, new, 1))


def problems(root: Path) -> list[str]:
    kit = load_kit(VEHICLE, root)
    return [str(e) for e in validate(kit)]


def the_error(root: Path) -> str:
    """The single message a corrupted kit produces (vehicle.yaml or one file)."""
    try:
        found = problems(root)
    except KitError as e:
        return str(e)
    assert len(found) == 1, found
    return found[0]


def test_valid_kit_passes(tiny_kit):
    assert problems(tiny_kit) == []


def test_reader_indexes_rows_by_file_line(tiny_kit):
    df, meta = read(load_kit(VEHICLE, tiny_kit), "engine_map")
    assert df.index[0] == 2  # header is line 1
    assert meta["sha256"] and len(meta["sha256"]) == 64


# (name, corruption, regexes the message must match)
CASES = [
    ("missing file", lambda r: fev(r, "engine_map.csv").unlink(),
     [r"engine_map\.csv", r"no such file"]),
    ("missing column", lambda r: edit_csv(fev(r, "engine_map.csv"), lambda d: d.drop(columns="fuel_g_per_s")),
     [r"engine_map\.csv", r"column 'fuel_g_per_s'", r"\[g/s\]"]),
    ("column in another unit, unmapped", lambda r: edit_csv(
        fev(r, "engine_map.csv"), lambda d: d.rename(columns={"fuel_g_per_s": "fuel_kg_per_h"})),
     [r"column 'fuel_g_per_s'", r"fuel_kg_per_h", r"columns: in vehicle\.yaml"]),
    ("mapped unit not convertible", lambda r: (
        edit_csv(fev(r, "engine_map.csv"), lambda d: d.rename(columns={"fuel_g_per_s": "Fuel"})),
        edit_yaml(r, "columns", "columns") if False else epa(r, "vehicle.yaml").open("a").write(
            "columns:\n  engine_map:\n    fuel_g_per_s: {name: Fuel, unit: bar}\n")),
     [r"vehicle\.yaml", r"columns\.engine_map\.fuel_g_per_s\.unit", r"convertible to g/s", r"'bar'"]),
    ("mapped column absent", lambda r: epa(r, "vehicle.yaml").open("a").write(
        "columns:\n  engine_map:\n    fuel_g_per_s: {name: FuelFlow, unit: kg/h}\n"),
     [r"engine_map\.csv", r"column 'FuelFlow'", r"maps it to our 'fuel_g_per_s'"]),
    ("NaN", lambda r: set_cell(fev(r, "engine_map.csv"), 2, "torque_Nm", "NaN"),
     [r"engine_map\.csv", r"line 4", r"column 'torque_Nm'", r"a value \(not empty or NaN\)"]),
    ("empty cell", lambda r: set_cell(epa(r, "wot_dyno.csv"), 1, "engine_torque_Nm", ""),
     [r"wot_dyno\.csv", r"line 3", r"column 'engine_torque_Nm'", r"a value"]),
    ("text in a number column", lambda r: set_cell(fev(r, "engine_map.csv"), 0, "speed_rpm", "1000rpm"),
     [r"line 2", r"column 'speed_rpm'", r"a number", r"1000rpm"]),
    ("negative fuel", lambda r: set_cell(fev(r, "engine_map.csv"), 1, "fuel_g_per_s", "-0.2"),
     [r"engine_map\.csv", r"line 3", r"column 'fuel_g_per_s'", r"fuel_g_per_s >= 0 g/s", r"-0\.2"]),
    ("motoring row with fuel", lambda r: set_cell(fev(r, "engine_map.csv"), 4, "fuel_g_per_s", "0.3"),
     [r"line 6", r"column 'fuel_g_per_s'", r"fuel 0 g/s on a motoring"]),
    ("motoring row with positive torque", lambda r: set_cell(fev(r, "engine_map.csv"), 4, "torque_Nm", "12"),
     [r"line 6", r"column 'torque_Nm'", r"negative torque on a motoring row"]),
    ("unknown map kind", lambda r: set_cell(fev(r, "engine_map.csv"), 0, "kind", "partload"),
     [r"line 2", r"column 'kind'", r"one of map, full_load, motoring", r"partload"]),
    ("non-monotonic time", lambda r: set_cell(fev(r, "engine_spindown.csv"), 3, "time_s", "0.9"),
     [r"engine_spindown\.csv", r"line 5", r"column 'time_s'", r"strictly increasing"]),
    ("positive spin-down torque", lambda r: set_cell(fev(r, "engine_spindown.csv"), 2, "torque_Nm", "15"),
     [r"engine_spindown\.csv", r"line 4", r"column 'torque_Nm'", r"<= 0 Nm"]),
    ("unknown gear", lambda r: set_cell(fev(r, "trans_spin_loss.csv"), 0, "gear", "7"),
     [r"trans_spin_loss\.csv", r"line 2", r"column 'gear'", r"a gear 1\.\.4"]),
    ("fractional gear", lambda r: set_cell(fev(r, "trans_spin_loss.csv"), 0, "gear", "1.5"),
     [r"line 2", r"column 'gear'", r"a whole number"]),
    # 2**63 is whole but no int64: the cast raised a TypeError (found by tests/test_readers_fuzz.py)
    ("whole number beyond int64", lambda r: set_cell(fev(r, "trans_spin_loss.csv"), 0, "gear", "9.223372036854776e+18"),
     [r"trans_spin_loss\.csv", r"line 2", r"column 'gear'", r"a whole number below 2\*\*53"]),
    ("duplicate rows", lambda r: edit_csv(fev(r, "trans_spin_loss.csv"), lambda d: pd.concat([d, d.iloc[[2]]])),
     [r"trans_spin_loss\.csv", r"line 10", r"line 10 repeats line 4"]),
    ("efficiency above 1", lambda r: set_cell(fev(r, "trans_efficiency.csv"), 0, "output_torque_Nm", "1400"),
     [r"trans_efficiency\.csv", r"line 2", r"total efficiency .* in \(0, 1\]"]),
    ("speed inconsistent with gear", lambda r: set_cell(fev(r, "trans_efficiency.csv"), 0, "output_speed_rpm", "100"),
     [r"line 2", r"column 'output_speed_rpm'", r"gear 1's ratio x final drive"]),
    ("speed ratio above 1", lambda r: set_cell(fev(r, "torque_converter.csv"), 0, "speed_ratio", "1.2"),
     [r"torque_converter\.csv", r"line 2", r"column 'speed_ratio'", r"<= 1"]),
    ("unknown test weight", lambda r: set_cell(epa(r, "test_results.csv"), 0, "test_weight", "heavy"),
     [r"test_results\.csv", r"line 2", r"column 'test_weight'", r"a test weight of vehicle\.yaml \(light\)"]),
    ("phase out of range", lambda r: set_cell(epa(r, "test_results.csv"), 2, "phase", "2"),
     [r"test_results\.csv", r"line 4", r"column 'phase'", r"a phase 1\.\.1 of hwfet"]),
    ("mpg out of order", lambda r: set_cell(epa(r, "test_results.csv"), 0, "mpg_min", "31.5"),
     [r"line 2", r"mpg_min <= mpg_avg <= mpg_max"]),
    ("brake not 0/1", lambda r: set_cell(epa(r, "line_pressure.csv"), 1, "brake", "2"),
     [r"line_pressure\.csv", r"line 3", r"column 'brake'", r"one of 0, 1"]),
    ("shift direction", lambda r: set_cell(epa(r, "shift_points.csv"), 0, "direction", "sideways"),
     [r"shift_points\.csv", r"line 2", r"column 'direction'", r"one of up, down"]),
    ("upshift to a lower gear", lambda r: set_cell(epa(r, "shift_points.csv"), 0, "to_gear", "1"),
     [r"shift_points\.csv", r"line 2", r"column 'to_gear'", r"above from_gear"]),
    ("accessory time backwards within a test",
     lambda r: set_cell(epa(r, "accessory_load.csv"), 4, "time_s", "0"),
     [r"accessory_load\.csv", r"line 6", r"column 'time_s'", r"strictly increasing"]),
    ("duplicate fuel-meter test", lambda r: set_cell(epa(r, "fuel_meter.csv"), 1, "test_id", "t1"),
     [r"fuel_meter\.csv", r"line 3 repeats line 2"]),
    ("coastdown at an unknown weight", lambda r: set_cell(epa(r, "coastdown_drive.csv"), 5, "test_weight", "x"),
     [r"coastdown_drive\.csv", r"line 7", r"column 'test_weight'"]),
    ("ragged row", lambda r: epa(r, "wot_dyno.csv").open("a").write("60,4,3000,150,98,7\n"),
     [r"wot_dyno\.csv", r"line 4", r"same number of fields"]),
    ("empty file", lambda r: epa(r, "fuel_meter.csv").write_text(""),
     [r"fuel_meter\.csv", r"an empty file"]),
    ("yaml key typo", lambda r: edit_yaml(r, "idle_speed_rpm", "idle_sped_rpm"),
     [r"vehicle\.yaml", r"line 5", r"column 'engine\.idle_sped_rpm'", r"did you mean 'idle_speed_rpm'"]),
    ("yaml negative weight", lambda r: edit_yaml(r, "etw_lb: 3000", "etw_lb: -3000"),
     [r"vehicle\.yaml", r"line 19", r"test_weights\.light\.etw_lb", r"greater than 0"]),
    ("yaml cycle not declared", lambda r: edit_yaml(r, "cycles: [udds, hwfet]", "cycles: [udds, hwfet, us06]"),
     [r"vehicle\.yaml", r"cycle 'us06' declared under cycles"]),
    ("yaml mixed road-load systems", lambda r: edit_yaml(r, "target_A_N: 110.0", "target_A_lbf: 25.0"),
     [r"vehicle\.yaml", r"test_weights\.light", r"one system"]),
    ("yaml bad tire size", lambda r: edit_yaml(r, "195/65R15", "195-65-15"),
     [r"vehicle\.yaml", r"tire\.size", r"like 215/60R16"]),
    ("yaml efficiency as percent", lambda r: edit_yaml(r, "alternator_efficiency: 0.65", "alternator_efficiency: 65"),
     [r"vehicle\.yaml", r"accessories\.alternator_efficiency", r"less than or equal to 1", r"65"]),
    ("yaml missing", lambda r: epa(r, "vehicle.yaml").rename(epa(r, "vehicle.yml")),
     [r"vehicle\.yaml", r"no such file"]),
    # the lab-export cases of issue 11 (each: file, line, column, expected, found)
    ("latin-1 degree sign in a header", lambda r: fev(r, "trans_spin_loss.csv").write_bytes(
        fev(r, "trans_spin_loss.csv").read_bytes().replace(b"oil_temp_C", b"oil_temp_\xb0C", 1)),
     # read as Windows-1252 (Latin-1): the header then names another column, and the message says how it read
     [r"trans_spin_loss\.csv, column 'oil_temp_C': expected column 'oil_temp_C'", r"'oil_temp_\u00b0C' looks like it",
      r"not UTF-8 and was read as Windows-1252/Latin-1"]),
    ("latin-1 in a data row", lambda r: epa(r, "shift_points.csv").write_bytes(
        epa(r, "shift_points.csv").read_bytes() + b"50,up,1,2,20 \xe9\n"),
     [r"shift_points\.csv, line 6, column 'vehicle_speed_mph': expected a number", r"found '20 \u00e9'"]),
    ("latin-1 in vehicle.yaml", lambda r: epa(r, "vehicle.yaml").write_bytes(
        epa(r, "vehicle.yaml").read_bytes().replace(b"Tiny test car", b"Tiny test car \xb0")),
     [r"vehicle\.yaml, line 1: expected UTF-8 text", r"found 'byte 0xb0'"]),
    ("yaml .nan", lambda r: edit_yaml(r, "target_B_N_per_mps: 1.5", "target_B_N_per_mps: .nan"),
     [r"vehicle\.yaml, line 21, column 'test_weights\.light\.target_B_N_per_mps'",
      r"expected a finite number \(not NaN or infinity\)", r"found '\.nan'"]),
    ("yaml .inf", lambda r: edit_yaml(r, "etw_lb: 3000", "etw_lb: .inf"),
     [r"vehicle\.yaml, line 19, column 'test_weights\.light\.etw_lb'", r"a finite number", r"found '\.inf'"]),
    ("yaml NaN as text", lambda r: edit_yaml(r, "displacement_L: 1.6", "displacement_L: NaN"),
     [r"vehicle\.yaml, line 4, column 'engine\.displacement_L'", r"a finite number", r"found 'NaN'"]),
    ("yaml NaN text in the simulation block", lambda r: epa(r, "vehicle.yaml").open("a").write(
        "simulation: {oil_temp_C: NaN}\n"),
     [r"vehicle\.yaml, line 28, column 'simulation\.oil_temp_C'", r"a finite number", r"found 'NaN'"]),
    ("yaml -Infinity text", lambda r: edit_yaml(r, "mechanical_W: 40", "mechanical_W: -Infinity"),
     [r"vehicle\.yaml, line 24, column 'accessories\.mechanical_W'", r"a finite number", r"found '-Infinity'"]),
    ("yaml nan inside a list", lambda r: edit_yaml(r, "[3.5, 2.0, 1.3, 0.9]", "[3.5, 2.0, .NaN, 0.9]"),
     [r"vehicle\.yaml, line 11, column 'transmission\.gear_ratios\.2'", r"a finite number", r"found '\.NaN'"]),
    ("yaml duplicate key", lambda r: edit_yaml(r, "  final_drive_ratio: 3.9", "  final_drive_ratio: 3.9\n  final_drive_ratio: 4.1"),
     [r"vehicle\.yaml, line 13, column 'transmission\.final_drive_ratio'",
      r"expected each key once in its mapping \(first given on line 12\)", r"found 'final_drive_ratio repeated'"]),
    ("yaml gear ratios not decreasing", lambda r: edit_yaml(r, "[3.5, 2.0, 1.3, 0.9]", "[3.5, 2.0, 2.1, 0.9]"),
     [r"vehicle\.yaml, line 11, column 'transmission\.gear_ratios'", r"gear ratios strictly decreasing",
      r"found 2\.1 for gear 3"]),
    ("duplicate csv header", lambda r: fev(r, "torque_converter.csv").write_text(
        fev(r, "torque_converter.csv").read_text().replace("output_torque_Nm", "input_torque_Nm", 1)),
     [r"torque_converter\.csv, line 1, column 'input_torque_Nm'", r"unique column names in the header "
      r"\(fields 3 and 4 are both named so\)", r"found 'input_torque_Nm'"]),
    ("mapped column beside ours", lambda r: (
        edit_csv(fev(r, "engine_map.csv"), lambda d: d.assign(Fuel=d["fuel_g_per_s"])),
        epa(r, "vehicle.yaml").open("a").write("columns:\n  engine_map:\n    fuel_g_per_s: {name: Fuel, unit: g/s}\n")),
     [r"engine_map\.csv, line 1, column 'fuel_g_per_s'", r"vehicle\.yaml maps 'Fuel' to it"]),
    ("time-reversed coastdown", lambda r: edit_csv(epa(r, "coastdown_drive.csv"), lambda d: d.assign(
        vehicle_speed_mph=d["vehicle_speed_mph"].iloc[::-1].to_numpy())),
     # tinycar's coastdown is 60 - 0.7 t mph for t = 0..19 s; reversed, line 2 holds 60 - 0.7*19 = 46.7
     # and line 3 60 - 0.7*18 = 47.4, which rises 0.7 > 0.5 mph above it
     [r"coastdown_drive\.csv, line 3, column 'vehicle_speed_mph'", r"vehicle speed falling through a coastdown",
      r"46\.7 mph on line 2", r"time-reversed", r"found 47\.4"]),
    ("provenance.yaml bad status", lambda r: epa(r, "provenance.yaml").write_text(
        "files:\n  engine_map.csv: {status: guessed}\n"),
     [r"provenance\.yaml, line 2, column 'files\.engine_map\.csv\.status'", r"'measured', 'published', 'reconstructed'",
      r"found 'guessed'"]),
    ("provenance.yaml python tag", lambda r: epa(r, "provenance.yaml").write_text(
        "files: {}\nparameters:\n  - !!python/object/apply:os.system [echo hi]\n"),
     [r"provenance\.yaml, line 3: expected valid YAML", r"python/object"]),
    ("provenance.yaml unknown file", lambda r: epa(r, "provenance.yaml").write_text(
        "files:\n  engine_mapp.csv: {status: measured}\n"),
     [r"provenance\.yaml, line 2, column 'files\.engine_mapp\.csv'", r"did you mean 'engine_map\.csv'"]),
    ("provenance.yaml unknown section", lambda r: epa(r, "provenance.yaml").write_text("file: {}\n"),
     [r"provenance\.yaml, line 1, column 'file'", r"one of the keys files, parameters, calibration"]),
]


@pytest.mark.parametrize("name, corrupt, expected", CASES, ids=[c[0] for c in CASES])
def test_corruption_is_named(tiny_kit, name, corrupt, expected):
    corrupt(tiny_kit)
    msg = the_error(tiny_kit)
    for pattern in expected:
        assert re.search(pattern, msg), f"{name}: {pattern!r} not in {msg!r}"


def test_at_least_25_distinct_corruptions():
    assert len({c[0] for c in CASES}) >= 25


def test_optional_test_results_may_be_absent(tiny_kit):
    epa(tiny_kit, "test_results.csv").unlink()
    assert problems(tiny_kit) == []


def test_lab_column_names_and_units_are_mapped(tiny_kit):
    """A lab logging fuel in kg/h under its own name: 3.6 kg/h is 1.0 g/s (hand calculation)."""
    path = fev(tiny_kit, "engine_map.csv")
    base, _ = read(load_kit(VEHICLE, tiny_kit), "engine_map")
    edit_csv(path, lambda d: d.assign(fuel_g_per_s=(d["fuel_g_per_s"].astype(float) * 3.6).map(repr))
             .rename(columns={"fuel_g_per_s": "Fuel_kgph"}))
    with epa(tiny_kit, "vehicle.yaml").open("a") as f:
        f.write("columns:\n  engine_map:\n    fuel_g_per_s: {name: Fuel_kgph, unit: kg/h}\n")
    df, meta = read(load_kit(VEHICLE, tiny_kit), "engine_map")
    np.testing.assert_allclose(df["fuel_g_per_s"], base["fuel_g_per_s"], rtol=1e-12)
    assert meta["columns"]["fuel_g_per_s"] == "Fuel_kgph"
    assert meta["units"] == {"fuel_g_per_s": "kg/h"}


def test_extra_columns_are_kept(tiny_kit):
    edit_csv(fev(tiny_kit, "engine_map.csv"), lambda d: d.assign(lambda_ratio="1.0"))
    df, _ = read(load_kit(VEHICLE, tiny_kit), "engine_map")
    assert "lambda_ratio" in df.columns


def test_validation_never_modifies_the_kit(tiny_kit):
    before = {p: p.read_bytes() for p in (tiny_kit / "raw").rglob("*") if p.is_file()}
    problems(tiny_kit)
    after = {p: p.read_bytes() for p in (tiny_kit / "raw").rglob("*") if p.is_file()}
    assert before == after


def test_check_command_exit_codes(tiny_kit, capsys):
    from pipeline.__main__ import main

    assert main(["check", VEHICLE, "--root", str(tiny_kit)]) == 0
    assert "kit is valid" in capsys.readouterr().out
    set_cell(fev(tiny_kit, "engine_map.csv"), 1, "fuel_g_per_s", "-1")
    set_cell(epa(tiny_kit, "line_pressure.csv"), 1, "brake", "5")
    assert main(["check", VEHICLE, "--root", str(tiny_kit)]) == 1
    out = capsys.readouterr().out
    assert "engine_map.csv, line 3" in out and "line_pressure.csv, line 3" in out  # every problem listed


def test_check_marks_a_failing_file_fail(tiny_kit, capsys):
    from pipeline.__main__ import main

    set_cell(fev(tiny_kit, "engine_map.csv"), 1, "fuel_g_per_s", "-1")
    assert main(["check", VEHICLE, "--root", str(tiny_kit)]) == 1
    listing = {line[5:]: line[:4] for line in capsys.readouterr().out.splitlines() if not line.startswith("FAIL ")
               or line.count(",") == 0}
    assert listing[fev(tiny_kit, "engine_map.csv").as_posix()] == "FAIL"
    assert listing[fev(tiny_kit, "engine_spindown.csv").as_posix()] == "ok  "
    assert listing[epa(tiny_kit, "provenance.yaml").as_posix()] == "--  "  # optional, absent


def test_non_utf8_file_does_not_stop_the_listing(tiny_kit):
    """A Latin-1 header in one file (read as Windows-1252, so it names no column of ours), a bad value in
    another: both are listed."""
    p = fev(tiny_kit, "trans_spin_loss.csv")
    p.write_bytes(p.read_bytes().replace(b"oil_temp_C", b"oil_temp_\xb0C", 1))
    set_cell(epa(tiny_kit, "line_pressure.csv"), 1, "brake", "5")
    found = problems(tiny_kit)
    assert len(found) == 2
    assert any("trans_spin_loss.csv, column 'oil_temp_C': expected column 'oil_temp_C'" in f and
               "read as Windows-1252" in f for f in found)
    assert any("line_pressure.csv, line 3, column 'brake'" in f for f in found)


def test_valid_provenance_yaml_passes(tiny_kit):
    epa(tiny_kit, "provenance.yaml").write_text(
        "files:\n  engine_map.csv: {status: measured, source: lab 1}\n  vehicle.yaml: {status: mixed}\n"
        "parameters:\n  - {name: x, value: 1, unit: '-', origin: assumed, source: s, reason: r}\ncalibration: []\n")
    assert problems(tiny_kit) == []


def test_mapped_and_extra_columns_reach_the_audit_trail(tiny_kit, tmp_path):
    """docs/kit.md: a mapped column keeps the lab's name and unit, extra columns are kept in the audit trail."""
    import json

    from pipeline.provenance import write_provenance

    edit_csv(fev(tiny_kit, "engine_map.csv"), lambda d: d.assign(
        fuel_g_per_s=(d["fuel_g_per_s"].astype(float) * 3.6).map(repr), lambda_ratio="1.0")
        .rename(columns={"fuel_g_per_s": "Fuel_kgph"}))
    with epa(tiny_kit, "vehicle.yaml").open("a") as f:
        f.write("columns:\n  engine_map:\n    fuel_g_per_s: {name: Fuel_kgph, unit: kg/h}\n")
    kit = load_kit(VEHICLE, tiny_kit)
    _, meta = read(kit, "engine_map")
    assert meta["extra_columns"] == ["lambda_ratio"]
    out = tmp_path / "engine.nc"
    out.write_text("x")
    write_provenance(out, rule="engine_map", function="f", inputs={"engine_map": kit.path("engine_map"),
                                                                    "vehicle": kit.yaml_path})
    rec = json.loads((tmp_path / "engine.nc.prov.json").read_text())
    assert rec["inputs"]["engine_map"][0]["columns"] == {
        "mapped": {"fuel_g_per_s": {"name": "Fuel_kgph", "unit": "kg/h"}}, "extra": ["lambda_ratio"]}
    assert "columns" not in rec["inputs"]["vehicle"][0]  # not a table: nothing to map


def test_scaffold_writes_a_kit_that_passes_check(tmp_path, capsys):
    from pipeline.__main__ import main
    from pipeline.kit.schema import KIT_FILES, OPTIONAL_FILES

    assert main(["new", "newcar", "--root", str(tmp_path), "--gears", "8"]) == 0
    for kind, (lab, name) in KIT_FILES.items():
        assert (tmp_path / "raw" / lab / "newcar" / name).is_file() == (kind not in OPTIONAL_FILES)
    capsys.readouterr()
    assert main(["check", "newcar", "--root", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "newcar: kit is valid" in out
    assert "still carry the example source" in out  # it says the values are examples
    kit = load_kit("newcar", tmp_path)
    assert kit.config.transmission.n_gears == 8  # 8 gears asked for
    assert kit.config.transmission.gear_ratios.source.startswith("example:")
    prov = (tmp_path / "raw" / "epa" / "newcar" / "provenance.yaml").read_text()
    assert "status: measured" not in prov and "status: synthetic" in prov  # the report says: not measured
    # never overwrites a kit
    assert main(["new", "newcar", "--root", str(tmp_path)]) == 1


def test_scaffold_refuses_a_name_that_leaves_raw(tmp_path, capsys):
    from pipeline.__main__ import main

    project = tmp_path / "a" / "b"
    project.mkdir(parents=True)
    assert main(["new", "../../escape", "--root", str(project)]) == 1
    assert "vehicle name '../../escape'" in capsys.readouterr().out
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []  # nothing written anywhere
