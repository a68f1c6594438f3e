"""Lab data as labs write it: the synthetic kits exported as other labs would (``kitgen.export``) read back to
the plain kit's data, and derive the same model inputs.

The truth each test compares with is the plain kit itself (synth8 and its 5- and 10-speed variants, written
by ``kitgen.synthetic`` in the kit's own dialect): an exported kit holds the same numbers in another dialect,
names, units and layout, so whatever the pipeline reads from it must equal what it reads from the plain kit
(exactly where no unit was converted; within 1e-12 where one was).
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from datapaths import ROOT
from kitgen import export
from kitgen import synthetic as syn
from pipeline.kit import readers
from pipeline.errors import KitError
from pipeline.kit.schema import KIT_FILES, load_kit
from pipeline.provenance import noted_columns

#: the styles whose files hold the plain kit's rows as they are (not continuous stand logs)
TEXT_STYLES = [name for name, s in export.STYLES.items() if "log" not in s.formats.values()]
KINDS = [k for k in KIT_FILES if k not in ("vehicle", "test_results", "reference_models")]


@pytest.fixture(scope="module")
def plain_root(tmp_path_factory):
    """A project folder with synth8 and its two gearbox variants, each as its own plain kit."""
    root = tmp_path_factory.mktemp("plain")
    for d in ("raw/epa/synth8", "raw/fev/synth8"):
        shutil.copytree(ROOT / d, root / d)
    for variant in ("5-speed", "10-speed"):
        tmp = tmp_path_factory.mktemp(f"v{variant}")
        syn.generate(tmp, variant=variant)
        name = f"synth8v{variant.split('-')[0]}"
        for lab in ("epa", "fev"):
            shutil.copytree(tmp / "raw" / lab / "synth8", root / "raw" / lab / name)
    return root


def _exported(root, vehicle, style) -> str:
    name = f"{vehicle}_{style}"
    if not (root / "raw" / "epa" / name / "vehicle.yaml").is_file():
        export.export_kit(root, vehicle, name, style)
    return name


def _ours(df: pd.DataFrame, kind: str) -> pd.DataFrame:
    cols = [c.name for c in readers.SPECS[kind].columns if c.name in df.columns]
    return df[cols].reset_index(drop=True)


#: every style on synth8; on the gearbox variants (other gear counts in every gear column and value map) the
#: styles that code gears or carry them in other formats (mixed: German text, workbooks, an MDF log, per test)
CASES = [(s, "synth8") for s in TEXT_STYLES] + [(s, v) for v in ("synth8v5", "synth8v10")
                                                 for s in ("german_csv", "daq_ascii", "mixed")]


@pytest.mark.parametrize("style, vehicle", CASES)
def test_exported_kit_reads_back_as_the_plain_kit(plain_root, style, vehicle):
    """Every file of the exported kit reads to the plain kit's columns and values (the plain kit is the truth),
    for synth8 and its 5- and 10-speed variants (other gear counts in every gear column and value map)."""
    name = _exported(plain_root, vehicle, style)
    kit, plain = load_kit(name, plain_root), load_kit(vehicle, plain_root)
    assert readers.validate(kit) == []
    exact = export.STYLES[style].exact
    for kind in KINDS:
        a, _ = readers.read(kit, kind)
        b, _ = readers.read(plain, kind)
        a, b = _ours(a, kind), _ours(b, kind)
        if "test_id" in b.columns:  # one file per test: the files' order, not the plain file's
            a = a.sort_values(["test_id", "time_s"] if "time_s" in a else ["test_id"]).reset_index(drop=True)
            b = b.sort_values(["test_id", "time_s"] if "time_s" in b else ["test_id"]).reset_index(drop=True)
        assert list(a.columns) == list(b.columns), (style, kind)
        if exact:
            pd.testing.assert_frame_equal(a, b, check_exact=True, check_dtype=False, obj=f"{style} {kind}")
        else:
            pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=1e-12, atol=1e-12, check_dtype=False,
                                          obj=f"{style} {kind}")


def _derived(kit, out):
    from pipeline.uncertainty import resampling as unc
    from pipeline.workflow.config import DEFAULTS

    return unc.derive_nominal(kit, out, unc.derivation_context(DEFAULTS, kit))


# German text exactly: the workflow test below (the mixed style); here one file per test and converted units
@pytest.mark.parametrize("style", ["per_test", "german_units"])
def test_exported_kit_derives_the_same_model_inputs(plain_root, tmp_path, style):
    """The model inputs derived from the exported kit (the rules' own calls, derive_nominal) equal the plain
    kit's: byte for byte in every variable where no unit was converted, within 1e-9 where one was."""
    kit, plain = load_kit(_exported(plain_root, "synth8", style), plain_root), load_kit("synth8", plain_root)
    a, b = _derived(kit, tmp_path / "lab"), _derived(plain, tmp_path / "plain")
    exact = export.STYLES[style].exact
    for name in ("engine.nc", "transmission.nc", "torque_converter.nc"):
        with xr.open_dataset(a / name) as x, xr.open_dataset(b / name) as y:
            assert set(x.data_vars) == set(y.data_vars)
            for v in y.data_vars:
                if exact:
                    assert np.array_equal(x[v].values, y[v].values, equal_nan=True), (name, v)
                else:
                    np.testing.assert_allclose(x[v].values, y[v].values, rtol=1e-9, atol=1e-12, err_msg=v)
    ja, jb = (json.loads((d / "vehicle.json").read_text()) for d in (a, b))
    if exact:
        assert ja == jb
    else:
        assert ja.keys() == jb.keys()


def test_detected_dialect_is_in_the_audit_trail(plain_root):
    """A German export: semicolon, decimal comma and Windows-1252 are detected and recorded with the value map."""
    kit = load_kit(_exported(plain_root, "synth8", "german_csv"), plain_root)
    df, meta = readers.read(kit, "engine_map")
    read_as = meta["sources"][0]["read_as"]
    assert read_as["delimiter"] == {"value": "semicolon", "how": "detected"}
    assert read_as["decimal"] == {"value": ",", "how": "detected"}
    assert read_as["encoding"]["value"] == "utf-8"  # the engine map's German names are plain ASCII
    spin = readers.read(kit, "trans_spin_loss")[1]["sources"][0]
    assert spin["read_as"]["encoding"]["value"] == "cp1252"  # "Öltemperatur [°C]" in Windows-1252
    assert spin["units_in_file"]["oil_temp_C"] == "°C"
    assert meta["sources"][0]["value_maps"]["kind"] == {"Kennfeld": "map", "Volllast": "full_load",
                                                         "Schlepp": "motoring"}
    assert meta["sources"][0]["units_in_file"]["speed_rpm"] == "rpm"
    note = noted_columns(meta["files"][0])
    assert note["mapped"]["speed_rpm"]["name"] == "Drehzahl [rpm]"
    assert note["read_as"]["read_as"]["delimiter"]["value"] == "semicolon"


def test_volumetric_fuel_is_converted_with_the_map_fuel_density(plain_root):
    """Fuel in l/h: g/s = l/h / 3600 * density [kg/L] * 1000 with the map fuel's density (synth8: 0.74 kg/L)."""
    kit = load_kit(_exported(plain_root, "synth8", "german_units"), plain_root)
    df, meta = readers.read(kit, "engine_map")
    conv = meta["sources"][0]["fuel_volume_to_mass"][0]
    assert conv["fuel"] == "map" and conv["density_kg_per_L"] == 0.74
    assert conv["g/s per unit"] == pytest.approx(0.74 * 1000 / 3600, rel=1e-12)
    plain = readers.read(load_kit("synth8", plain_root), "engine_map")[0]
    assert df["fuel_g_per_s"].to_numpy() == pytest.approx(plain["fuel_g_per_s"].to_numpy(), rel=1e-12)


def test_stated_dialect_wins(plain_root):
    """The 'stated' style's files carry a setpoint table above the header that detection would take for the
    header; the stated header line reads them, and detection alone does not."""
    name = _exported(plain_root, "synth8", "stated")
    kit = load_kit(name, plain_root)
    assert readers.validate(kit) == []
    path = kit.paths("shift_points")[0]
    with pytest.raises(KitError):
        readers.read_csv(path, "shift_points", kit)  # the same file, no dialect stated


def test_one_file_per_test_names_its_own_file_and_line(plain_root):
    """Rows joined from one file per test: a bad value is named in its own file, at its own line."""
    name = _exported(plain_root, "synth8", "per_test")
    kit = load_kit(name, plain_root)
    files = kit.paths("accessory_load")
    assert len(files) == 4
    target = files[2]
    lines = target.read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("cycle") or "Time" in line)
    cells = lines[header + 3].split(";")
    cells[-1] = "-7000"  # the alternator current, far outside its range
    lines[header + 3] = ";".join(cells)
    target.write_text("\n".join(lines) + "\n", encoding="utf-8")
    try:
        with pytest.raises(KitError) as e:
            readers.read(kit, "accessory_load")
        assert e.value.file == target.as_posix() and e.value.line == header + 4, str(e.value)
    finally:
        shutil.rmtree(plain_root / "raw" / "epa" / name)  # the next test exports it anew


STAND_KINDS = ("engine_map", "trans_efficiency", "trans_spin_loss", "torque_converter")


@pytest.mark.parametrize("vehicle", ["synth8"])  # the finder is blind to the gear count (test_steady_state)
def test_stand_logs_recover_the_points_and_reject_the_drifting_one(plain_root, vehicle):
    """Each stand file as a 10 Hz log (ramps, settling, holds; kitgen.export_logs): the steady windows average
    back to the plain kit's points within the generator's noise, the one point whose channel drifts is rejected
    with its reason, and every window (accepted or not) is in the audit trail with its span and statistics."""
    from kitgen.export_logs import default_noise
    from pipeline.kit.readers import STEADY_ROLES

    kit, plain = load_kit(_exported(plain_root, vehicle, "stand_logs"), plain_root), load_kit(vehicle, plain_root)
    for kind in STAND_KINDS:
        pts, meta = readers.read(kit, kind)
        truth = readers.read(plain, kind)[0].reset_index(drop=True)
        steady = meta["sources"][0]["steady"]
        rejected = [w for w in steady["windows"] if w["status"] == "rejected"]
        drifting = STEADY_ROLES[kind]["monitor"][0]
        assert len(rejected) == 1 and rejected[0]["reason"].startswith(f"drift: {drifting}"), (kind, rejected)
        assert len(pts) == len(truth) - 1
        keep = truth.drop(index=len(truth) // 2).reset_index(drop=True)  # the generator drifted the middle point
        for w in steady["windows"]:
            assert {"start_s", "end_s", "n_samples", "mean", "std", "first_line", "last_line"} <= set(w)
        for col in [c for c in keep.columns if c in pts.columns and c not in ("kind", "gear")]:
            n = np.array([w["n_samples"] for w in steady["windows"] if w["status"] == "accepted"])
            sigma = default_noise(col, keep[col].to_numpy(float))
            err = np.abs(pts[col].to_numpy(float) - keep[col].to_numpy(float))
            assert (err <= 6 * sigma / np.sqrt(n) + 1e-9 + 0.002 * np.abs(keep[col].to_numpy(float))).all(), (kind, col)
        for col in ("kind", "gear"):
            if col in keep.columns:
                assert list(pts[col].astype(str)) == list(keep[col].astype(str)), (kind, col)


def test_stand_log_mutant_guard_drifting_window_would_pass_without_the_check(plain_root, monkeypatch):
    """With the drift limit relaxed (a kit's own steady: criteria), the drifting point comes back: the
    rejection above is the criteria's doing, not the generator's."""
    import yaml

    name = _exported(plain_root, "synth8", "stand_logs")
    y = plain_root / "raw" / "epa" / name / "vehicle.yaml"
    text = y.read_text(encoding="utf-8")
    try:
        config = yaml.safe_load(text)
        entry = config["files"]["engine_map"]
        config["files"]["engine_map"] = {**(entry if isinstance(entry, dict) else {"path": entry}),
                                         "steady": {"drift_pct": 50.0}}
        y.write_text(yaml.safe_dump(config, sort_keys=False, allow_unicode=True), encoding="utf-8")
        pts, meta = readers.read(load_kit(name, plain_root), "engine_map")
        assert meta["sources"][0]["steady"]["rejected"] == 0 and len(pts) == 156
        assert meta["sources"][0]["steady"]["criteria"]["drift_pct"] == 50.0
    finally:
        y.write_text(text, encoding="utf-8")


@pytest.mark.slow
def test_workflow_on_a_lab_export_gives_the_plain_kits_results_and_names_the_lab_files(tmp_path, cycles_mirror):
    """The whole workflow on synth8 and on synth8 as the 'mixed' lab writes it (German text with value maps,
    two workbooks, an MDF log, one file per test): the same model inputs and results.csv byte for byte, and the
    report's audit section names each raw file as the lab wrote it (sheet, channels, dialect, value maps)."""
    from test_workflow import project_copy, run

    work = project_copy(tmp_path)
    export.export_kit(work, "synth8", "synth8_mixed", "mixed")
    r = run(work, cycles_mirror, "reports/synth8/results.csv", "reports/synth8_mixed.html")
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    for name in ("engine.nc", "transmission.nc", "torque_converter.nc"):
        with xr.open_dataset(work / "derived/synth8" / name) as a, \
                xr.open_dataset(work / "derived/synth8_mixed" / name) as b:
            for v in a.data_vars:
                assert np.array_equal(a[v].values, b[v].values, equal_nan=True), (name, v)
    assert (work / "reports/synth8/results.csv").read_bytes() == (work / "reports/synth8_mixed/results.csv").read_bytes()
    check = json.loads((work / "derived/synth8_mixed/kit_check.json").read_text())
    assert check["files"]["engine_map"]["columns"]["read_as"]["read_as"]["sheet"] == "Data"
    assert "accessory_load (1/4)" in check["files"]
    html = (work / "reports/synth8_mixed.html").read_text(encoding="utf-8")
    assert "read as xlsx workbook, sheet <code>Data</code>" in html
    assert "read as ASAM MDF" in html and "<code>Gang</code> [-," in html  # the logger's channel, held
    assert "<code>Volllast</code>→<code>full_load</code>" in html
    assert "delimiter <code>semicolon</code> (detected)" in html
