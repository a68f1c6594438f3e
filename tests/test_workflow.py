"""The workflow end to end on the small synthetic kit: bad input stops it before anything is
written, the same inputs give the same bytes, an interrupted run leaves no partial file and
resumes, and a change to one raw file reruns only what reads it."""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
VEHICLE = "synth8"
pytestmark = pytest.mark.slow


def project_copy(dst: Path) -> Path:
    for item in ("Snakefile", "workflow", "config", "profiles", "pipeline", "simulate", "reporting"):
        src = ROOT / item
        if src.is_dir():
            shutil.copytree(src, dst / item, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, dst / item)
    for lab in ("fev", "epa"):
        shutil.copytree(ROOT / "raw" / lab / VEHICLE, dst / "raw" / lab / VEHICLE)
    return dst


def snakemake_cmd(mirror: Path, *targets: str) -> list[str]:
    exe = Path(sys.executable).with_name("snakemake")
    return [str(exe), "--cores", "2", *targets, "--config", f"cycles_mirror={mirror}"]


def run(work: Path, mirror: Path, *targets: str, extra=()) -> subprocess.CompletedProcess:
    cmd = snakemake_cmd(mirror, *targets)
    cmd[3:3] = list(extra)  # options before the targets and --config
    return subprocess.run(cmd, cwd=work, capture_output=True,
                          text=True, timeout=600)


def hashes(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


DERIVED = [f"derived/{VEHICLE}/{n}" for n in ("engine.nc", "transmission.nc", "torque_converter.nc", "vehicle.json")]


def test_invalid_kit_stops_the_workflow_before_anything_is_written(tmp_path, cycles_mirror):
    work = project_copy(tmp_path)
    p = work / "raw" / "fev" / VEHICLE / "trans_spin_loss.csv"
    lines = p.read_text().splitlines()
    lines[3] = "9" + lines[3][lines[3].index(","):]  # gear 9 of an 8-speed
    p.write_text("\n".join(lines) + "\n")
    r = run(work, cycles_mirror, f"reports/{VEHICLE}/results.csv")
    assert r.returncode != 0
    out = r.stdout + r.stderr
    assert "trans_spin_loss.csv, line 4, column 'gear': expected a gear 1..8" in out
    assert not (work / "derived" / VEHICLE).exists()


def test_same_inputs_same_bytes_and_resume_after_interrupt(tmp_path, cycles_mirror):
    work = project_copy(tmp_path)
    # an interrupted run: stop Snakemake as soon as the first derived part appears
    proc = subprocess.Popen(snakemake_cmd(cycles_mirror, *DERIVED), cwd=work, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    parts = work / "derived" / VEHICLE / "parts"
    t0 = time.time()
    while time.time() - t0 < 120 and proc.poll() is None and not (parts.is_dir() and any(parts.glob("*.json"))):
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=120)
    derived = work / "derived" / VEHICLE
    # no half-written file: every output present is complete and has its record
    assert not list(derived.rglob("*.part"))
    for f in derived.rglob("*"):
        if f.is_file() and not f.name.endswith(".prov.json"):
            assert f.with_name(f.name + ".prov.json").is_file(), f
    r = run(work, cycles_mirror, *DERIVED, extra=["--rerun-incomplete"])
    assert r.returncode == 0, r.stderr[-3000:]
    first = hashes(derived)
    shutil.rmtree(derived)
    r = run(work, cycles_mirror, *DERIVED)
    assert r.returncode == 0, r.stderr[-3000:]
    second = hashes(derived)
    assert first == second  # byte-identical, provenance records included


def test_a_raw_change_reruns_only_its_dependents(tmp_path, cycles_mirror):
    work = project_copy(tmp_path)
    assert run(work, cycles_mirror, f"derived/{VEHICLE}/vehicle.json").returncode == 0
    p = work / "raw" / "epa" / VEHICLE / "shift_points.csv"
    lines = p.read_text().splitlines()
    head, row = lines[0].split(","), lines[1].split(",")
    col = head.index("vehicle_speed_mph")
    row[col] = f"{float(row[col]) + 0.1:.3f}"
    lines[1] = ",".join(row)
    p.write_text("\n".join(lines) + "\n")
    r = run(work, cycles_mirror, f"derived/{VEHICLE}/vehicle.json", extra=["-n"])
    assert r.returncode == 0, r.stderr[-2000:]
    out = r.stdout + r.stderr
    assert "driveline_shift_table" in out and "vehicle_json" in out
    for untouched in ("engine_map", "driveline_transmission", "driveline_road_load", "driveline_torque_converter"):
        assert untouched not in out, out


def test_editing_a_method_reruns_the_rules_that_use_it(tmp_path, cycles_mirror):
    """Snakemake does not see imported modules; each rule lists its code as input, so an edit reruns it."""
    work = project_copy(tmp_path)
    assert run(work, cycles_mirror, f"derived/{VEHICLE}/vehicle.json").returncode == 0
    with open(work / "pipeline" / "derive" / "shifts.py", "a", encoding="utf-8") as f:
        f.write("\n# an edit\n")
    r = run(work, cycles_mirror, f"derived/{VEHICLE}/vehicle.json", extra=["-n"])
    out = r.stdout + r.stderr
    assert r.returncode == 0 and "driveline_shift_table" in out and "vehicle_json" in out
    assert "engine_map" not in out and "driveline_transmission" not in out


def test_a_kit_schedule_of_its_own_runs_through(tmp_path, cycles_mirror):
    """A cycle that is not one of EPA's: the kit's cycles/<name>.csv, declared with its file and phases."""
    import pandas as pd

    work = project_copy(tmp_path)
    epa = work / "raw" / "epa" / VEHICLE
    (epa / "cycles").mkdir()
    udds = pd.read_csv(cycles_mirror / "udds.csv").iloc[:301]  # a 300 s city schedule of the kit's own
    udds.loc[udds.index[-8:], "speed_mph"] = 0.0  # ends at rest
    udds.to_csv(epa / "cycles" / "city300.csv", index=False)
    y = epa / "vehicle.yaml"
    text = y.read_text()
    text = text.replace('cycles: {value: ["udds", "hwfet", "us06", "la92"]', 'cycles: {value: ["city300"]')
    text = text.replace("cycles:\n  udds:", "cycles:\n  city300: {phases_s: [0, 120, 300], file: cycles/city300.csv}\n  udds:")
    y.write_text(text)
    r = run(work, cycles_mirror, f"reports/{VEHICLE}/results.csv")
    assert r.returncode == 0, r.stderr[-3000:]
    res = pd.read_csv(work / "reports" / VEHICLE / "results.csv")
    assert res["cycle"].tolist() == ["city300", "city300"] and res["phase"].tolist() == [1, 2]
    assert (work / "derived" / VEHICLE / "cycles" / "city300.csv.prov.json").is_file()
    assert not (work / "derived" / "cycles").exists()  # no EPA schedule was needed


def test_kit_converter_constants_and_config_values_reach_their_rules(tmp_path, cycles_mirror):
    """The kit's own converter constants reach the converter table and the inertia estimate, and a
    changed workflow setting reruns the rule that uses it and no other.

    Hand calculation: synth8's converter, 10.2 kg and 0.245 m, with inertia_k 0.5:
    J = 0.5 * 10.2 * 0.1225^2 = 0.07653 kg m2; torque ratio above SR 1 = the kit's 0.9.
    """
    import json

    import xarray as xr

    work = project_copy(tmp_path)
    yml = work / "raw" / "epa" / VEHICLE / "vehicle.yaml"
    text = yml.read_text(encoding="utf-8")
    for key, old, new in (("inertia_k", "0.25", "0.5"), ("backdrive_torque_ratio", "0.98", "0.9")):
        assert f"  {key}: {{value: {old}," in text
        text = text.replace(f"  {key}: {{value: {old},", f"  {key}: {{value: {new},")
    yml.write_text(text, encoding="utf-8")
    targets = [f"derived/{VEHICLE}/torque_converter.nc", f"derived/{VEHICLE}/parts/inertia.json"]
    r = run(work, cycles_mirror, *targets)
    assert r.returncode == 0, r.stderr[-3000:]
    with xr.open_dataset(work / targets[0], engine="netcdf4") as ds:
        tr = ds["torque_ratio"].where(ds["speed_ratio"] > 1.0, drop=True).to_numpy()
    assert tr.size and (tr == 0.9).all()
    inertia = json.loads((work / targets[1]).read_text(encoding="utf-8"))["inertia"]
    assert inertia["tc_total_kgm2"] == pytest.approx(0.5 * 10.2 * 0.1225**2, rel=1e-12)

    config = work / "config" / "config.yaml"
    config.write_text(config.read_text(encoding="utf-8").replace("\nengine: {}\n",
                                                                 "\nengine: {spindown_end_speed_rpm: 600.0}\n"))
    dry = run(work, cycles_mirror, *targets, extra=["-n"])
    assert dry.returncode == 0, dry.stderr[-3000:]
    out = dry.stdout + dry.stderr
    assert "engine_inertia" in out and "driveline_torque_converter" not in out, out[-3000:]


# ---------------------------------------------------------------------------------------------
# Untrusted kits (issue 11): each stops the workflow with the file and line named, nothing written

def _alias_bomb(p: Path) -> None:
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 10) + "]")
    p.write_text("\n".join(lines) + "\n")


def _replace(p: Path, old: str, new: str) -> None:
    text = p.read_text()
    assert old in text, old
    p.write_text(text.replace(old, new, 1))


def _reverse_coastdown(p: Path) -> None:
    lines = p.read_text().splitlines()
    head = lines[0].split(",")
    col = head.index("vehicle_speed_mph")
    rows = [r.split(",") for r in lines[1:]]
    speeds = [r[col] for r in rows][::-1]
    for r, v in zip(rows, speeds):
        r[col] = v
    p.write_text("\n".join([lines[0]] + [",".join(r) for r in rows]) + "\n")


UNTRUSTED = [
    ("alias bomb", lambda e, f: _alias_bomb(e / "vehicle.yaml"),
     "vehicle.yaml, line 2: expected valid YAML; found 'no YAML aliases (found *a)"),
    ("files: outside the kit", lambda e, f: _replace(e / "vehicle.yaml", "\nfiles: {}", "\nfiles: {wot_dyno: /etc/passwd}"),
     "column 'files.wot_dyno': expected a file inside the kit's own folders"),
    ("Latin-1 header", lambda e, f: (f / "trans_spin_loss.csv").write_bytes(
        (f / "trans_spin_loss.csv").read_bytes().replace(b"oil_temp_C", b"oil_temp_\xb0C", 1)),
     # read as Windows-1252 (docs/kit.md, lab formats): the header then names no column of ours
     "trans_spin_loss.csv, column 'oil_temp_C': expected column 'oil_temp_C' [C] ('oil_temp_\u00b0C' looks like it"),
    ("duplicate yaml key", lambda e, f: _replace(e / "vehicle.yaml", "\nengine:", "\nname: again\nengine:"),
     "column 'name': expected each key once in its mapping (first given on line"),
    ("time-reversed coastdown", lambda e, f: _reverse_coastdown(e / "coastdown_drive.csv"),
     "column 'vehicle_speed_mph': expected vehicle speed falling through a coastdown"),  # the line: unit test
    ("provenance.yaml bad status", lambda e, f: _replace(e / "provenance.yaml", "status: synthetic", "status: made-up"),
     "provenance.yaml, line 5, column 'files.vehicle.yaml.status'"),
]


@pytest.mark.parametrize("name, corrupt, message", UNTRUSTED, ids=[c[0] for c in UNTRUSTED])
def test_untrusted_kit_stops_before_anything_is_written(tmp_path, cycles_mirror, name, corrupt, message):
    work = project_copy(tmp_path)
    corrupt(work / "raw" / "epa" / VEHICLE, work / "raw" / "fev" / VEHICLE)
    before = {k: v for k, v in hashes(work).items() if "__pycache__" not in k}
    r = run(work, cycles_mirror, f"reports/{VEHICLE}/results.csv")
    assert r.returncode != 0
    out = r.stdout + r.stderr
    assert message in out, out[-3000:]
    for bare in ("UnicodeDecodeError", "ComposerError", "ConstructorError", "TypeError", "MemoryError"):
        assert bare not in out  # the kit's message, not a bare Python exception
    assert not (work / "derived").exists() and not (work / "reports").exists()
    after = {k: v for k, v in hashes(work).items()
             if not k.startswith((".snakemake/", "logs/")) and "__pycache__" not in k}
    assert after == before  # nothing new, nothing the user gave modified


def test_a_stray_folder_does_not_break_the_other_kits(tmp_path, cycles_mirror):
    """raw/epa/a(b/ once made every target fail (its name went into a regex); now it is ignored with a warning."""
    work = project_copy(tmp_path)
    for lab in ("epa", "fev"):
        (work / "raw" / lab / "a(b").mkdir()
    (work / "raw" / "epa" / "a(b" / "vehicle.yaml").write_text("name: stray\n")
    r = run(work, cycles_mirror, f"reports/{VEHICLE}/results.csv", extra=["-n"])
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    assert "raw/*/a(b/ ignored: not a kit name" in r.stderr


def test_validation_is_remembered_and_a_byte_change_is_caught(tmp_path, cycles_mirror):
    """A no-op run reads no kit file (the record in .snakemake/kit_check/); a one-byte edit is still caught."""
    work = project_copy(tmp_path)
    target = f"derived/{VEHICLE}/parts/fuel_meter.json"
    assert run(work, cycles_mirror, target, extra=["-n"]).returncode == 0
    record = work / ".snakemake" / "kit_check" / f"{VEHICLE}.json"
    assert record.is_file()
    first = record.read_bytes()
    assert run(work, cycles_mirror, target, extra=["-n"]).returncode == 0
    assert record.read_bytes() == first  # nothing re-validated, nothing refreshed
    p = work / "raw" / "epa" / VEHICLE / "accessory_load.csv"
    st = p.stat()
    lines = p.read_text().split("\n")
    row = lines[2].split(",")
    col = lines[0].split(",").index("voltage_V")
    row[col] = "-" + row[col][1:]  # 14.19 V -> -4.19 V: one byte, same size, below the 0 V bound
    lines[2] = ",".join(row)
    p.write_text("\n".join(lines))
    assert p.stat().st_size == st.st_size
    os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns))  # even with its mtime put back
    r = run(work, cycles_mirror, target, extra=["-n"])
    assert r.returncode != 0
    assert "accessory_load.csv, line 3, column 'voltage_V'" in r.stdout + r.stderr


def test_a_failed_fetch_keeps_the_cached_schedule(tmp_path, cycles_mirror):
    """Offline, without the mirror: a good cached schedule is used, not refetched; a rerun that fails restores it."""
    work = project_copy(tmp_path)
    target = "derived/cycles/udds.csv"
    assert run(work, cycles_mirror, target).returncode == 0
    cached = {p: (work / p).read_bytes() for p in (target, target + ".prov.json")}
    exe = Path(sys.executable).with_name("snakemake")
    r = subprocess.run([str(exe), "--cores", "1", "-n", target], cwd=work, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "Nothing to be done" in r.stdout + r.stderr, r.stdout + r.stderr
    # a real rerun (its code changed) whose fetch fails: an empty mirror folder stands for being offline
    with open(work / "pipeline" / "kit" / "cycles.py", "a", encoding="utf-8") as f:
        f.write("\n# an edit\n")
    (tmp_path / "empty").mkdir()
    r = run(work, tmp_path / "empty", target)
    assert r.returncode != 0
    assert "the mirrored udds schedule" in r.stdout + r.stderr
    assert {p: (work / p).read_bytes() for p in cached} == cached  # the good cache survived


def test_lab_column_names_and_extra_columns_reach_the_audit_trail(tmp_path, cycles_mirror):
    """docs/kit.md: a mapped column shows the lab's name and unit, extra columns are kept (derived records, kit_check)."""
    import json

    import pandas as pd

    work = project_copy(tmp_path)
    epa = work / "raw" / "epa" / VEHICLE
    df = pd.read_csv(epa / "fuel_meter.csv", dtype=str)
    df["meter_fuel_g"] = (df["meter_fuel_g"].astype(float) / 1000).map(repr)
    df = df.rename(columns={"meter_fuel_g": "MeterFuel"}).assign(operator="JD")
    df.to_csv(epa / "fuel_meter.csv", index=False)
    _replace(epa / "vehicle.yaml", "\ncolumns: {}", "\ncolumns: {fuel_meter: {meter_fuel_g: {name: MeterFuel, unit: kg}}}")
    targets = (f"derived/{VEHICLE}/parts/fuel_meter.json", f"derived/{VEHICLE}/kit_check.json")
    r = run(work, cycles_mirror, *targets)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    expected = {"mapped": {"meter_fuel_g": {"name": "MeterFuel", "unit": "kg"}}, "extra": ["operator"]}
    prov = json.loads((work / (targets[0] + ".prov.json")).read_text())
    entries = [f for lst in prov["inputs"].values() for f in lst if f["path"].endswith("fuel_meter.csv")]
    assert entries and entries[0]["columns"] == expected
    check = json.loads((work / targets[1]).read_text())
    assert check["files"]["fuel_meter"]["columns"] == expected
