"""Plausibility in the workflow: an implausible kit stops Snakemake before anything is written, a derived
check stops its own job and leaves no output, and an accepted bound reaches kit_check.json, the derived
file's provenance and the report's audit section."""

from __future__ import annotations

import json
import math

import pytest
from test_plausibility import RPM_PER_RAD_S, add_yaml, rewrite
from test_report import render, stage_outputs
from test_workflow import VEHICLE, hashes, project_copy, run


pytestmark = pytest.mark.slow


def spindown_in_rad_s(work):
    rewrite(work / "raw" / "fev" / VEHICLE / "engine_spindown.csv", "speed_rpm", lambda x: x / RPM_PER_RAD_S)


def test_an_implausible_kit_builds_nothing(tmp_path, cycles_mirror):
    work = project_copy(tmp_path)
    spindown_in_rad_s(work)
    r = run(work, cycles_mirror, f"reports/{VEHICLE}.html")
    assert r.returncode != 0
    out = r.stdout + r.stderr
    assert f"raw/fev/{VEHICLE}/engine_spindown.csv, line 2, column 'speed_rpm'" in out
    assert "columns: {engine_spindown: {speed_rpm: {name: speed_rpm, unit: rad/s}}}" in out
    assert not (work / "derived").exists() or hashes(work / "derived") == {}
    assert not (work / "reports").exists() or hashes(work / "reports") == {}


def test_a_derived_check_fails_its_job_and_leaves_no_output(tmp_path, cycles_mirror):
    """The raw bound accepted (on purpose, for the test): the inertia rule's own check still stops it."""
    work = project_copy(tmp_path)
    spindown_in_rad_s(work)
    add_yaml(work, VEHICLE, "plausibility: {accept: {engine_spindown.start_speed: {reason: \"test: raw bound "
                            "accepted to reach the derived check\"}}}\n")
    part = work / "derived" / VEHICLE / "parts" / "inertia.json"
    r = run(work, cycles_mirror, str(part.relative_to(work)))
    assert r.returncode != 0
    log = (work / "logs" / VEHICLE / "engine_inertia.log").read_text()
    assert "bound inertia.per_litre" in log and "speeds in rad/s under the rpm header" in log
    assert not part.exists() and not part.with_name("inertia.json.prov.json").exists()
    assert not (work / "reports").exists()


def test_an_accepted_bound_is_in_the_audit_trail(tmp_path, cycles_mirror):
    """Map fuel x 0.75: peak efficiency 0.48 and min BSFC 3600 / (0.48 x 43.2) = 174 g/kWh, both accepted."""
    work = project_copy(tmp_path)
    rewrite(work / "raw" / "fev" / VEHICLE / "engine_map.csv", "fuel_g_per_s", lambda x: x * 0.75)
    reason = "test: a prototype engine whose efficiency the lab confirmed"
    add_yaml(work, VEHICLE, "plausibility:\n  accept:\n"
             + "".join(f"    {b}: {{reason: \"{reason}\"}}\n"
                       for b in ("engine_map.peak_brake_efficiency", "engine.peak_efficiency", "engine.min_bsfc")))
    targets = [f"derived/{VEHICLE}/kit_check.json", f"derived/{VEHICLE}/engine.nc"]
    r = run(work, cycles_mirror, *targets)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    check = json.loads((work / targets[0]).read_text())
    accepted = {a["bound"]: a for a in check["plausibility_accepted"]}
    assert accepted["engine_map.peak_brake_efficiency"]["reason"] == reason
    assert math.isclose(float(accepted["engine_map.peak_brake_efficiency"]["found"]), 0.48, rel_tol=0.01)
    events = json.loads((work / f"derived/{VEHICLE}/engine.nc.prov.json").read_text())["events"]
    acc = [e for e in events if e["action"] == "accepted"]
    assert {e["what"] for e in acc} == {"bound engine.peak_efficiency", "bound engine.min_bsfc"}
    assert all(e["reason"] == reason for e in acc)


def test_the_report_lists_accepted_bounds(tmp_path):
    args = stage_outputs(tmp_path)
    args["kit_check"]["plausibility_accepted"] = [
        {"bound": "engine_map.peak_brake_efficiency", "reason": "a race engine, confirmed", "line": 87,
         "file": "raw/fev/testcar/engine_map.csv", "found": "0.48", "expected": "peak brake efficiency in [0.2, 0.45]"}]
    html = render(args)
    assert 'id="plausibility"' in html and "a race engine, confirmed" in html and "line 87" in html
    del args["kit_check"]["plausibility_accepted"]
    assert 'id="plausibility"' not in render(args)
