"""``python -m simulate run`` on a synthetic kit (tests/simfixtures.py) in a temporary project."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import simfixtures as fx
from simulate import inputs
from simulate.__main__ import main

KIT_YAML = """
name: synthetic five-speed
engine:
  displacement_L: 2.0
  idle_speed_rpm: 700
  idle_fuel_g_per_s: {value: 0.2, source: "assumed: test"}
  full_load_throttle_pct: 99
  map_fuel: map
torque_converter: {mass_kg: 10.0, diameter_m: 0.25, impeller_share: 0.6667}
transmission:
  gear_ratios: [3.5, 2.1, 1.4, 1.0, 0.75]
  final_drive_ratio: 3.2
tire: {size: 205/55R16, rolling_radius_m: 0.31}
fuels:
  vehicle: {name: test fuel, density_kg_per_L: 0.74, lhv_MJ_per_kg: 43.0, carbon_weight_fraction: 0.86}
  map: {name: map fuel, density_kg_per_L: 0.75, lhv_MJ_per_kg: 41.0, carbon_weight_fraction: 0.83}
test_weights:
  heavy: {etw_lb: 3500, target_A_N: 142.0, target_B_N_per_mps: 2.5, target_C_N_per_mps2: 0.42, cycles: [hwfet]}
accessories: {alternator_efficiency: 0.7, mechanical_W: 50, electrical_load_from: heavy}
cycles:
  hwfet: {phases_s: [0, 765]}
simulation:
  lockup: {slip_target_rpm: {value: 40, source: "assumed: test"}}
"""


def _write_contract(root):
    """What the pipeline's simulation_setup and targets rules write for the kit at ``root``."""
    from pipeline.kit.schema import load_kit
    from pipeline.provenance import write_json, write_text
    from pipeline.derive.simulation_setup import simulation_setup
    from pipeline.derive.targets import kit_trace_targets, targets_csv, targets_table

    kit = load_kit("fixkit", root=root)
    d = root / "derived" / "fixkit"
    write_json(d / "simulation.json", simulation_setup(kit))
    targets, unmatched = kit_trace_targets(kit)
    write_text(d / "targets.csv", targets_csv(targets_table(targets)))
    return targets, unmatched


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    root = tmp_path_factory.mktemp("proj")
    (root / "raw" / "epa" / "fixkit").mkdir(parents=True)
    (root / "raw" / "epa" / "fixkit" / "vehicle.yaml").write_text(KIT_YAML)
    fx.write_derived(root / "derived" / "fixkit")
    _write_contract(root)
    return root


def test_simulation_json_carries_what_the_simulator_needs_from_vehicle_yaml(project):
    """The values of KIT_YAML above reach the simulator through derived/fixkit/simulation.json only."""
    s, params = inputs.read_setup(project / "derived" / "fixkit" / "simulation.json")
    assert s.gear_ratios == fx.GEAR_RATIOS and s.final_drive_ratio == fx.FINAL_DRIVE
    assert s.test_weights == {"heavy": (3500.0, ("hwfet",))}
    assert s.cycles["hwfet"] == (0.0, 765.0) and s.segment_phases["hwfet"] == (1,)
    assert (s.fuel_density_kg_per_L, s.fuel_lhv_MJ_per_kg, s.fuel_carbon_weight_fraction) == (0.74, 43.0, 0.86)
    assert params.lockup.slip_target_rpm == 40.0
    assert params.sources()["lockup.slip_target_rpm"] == "assumed: test"
    assert inputs.read_targets(project / "derived" / "fixkit" / "targets.csv") == {}


def test_a_bad_simulation_block_in_simulation_json_names_the_file(tmp_path):
    """A misspelt key of the simulation block is refused by the simulator's own model."""
    import json

    from simulate.errors import InputError

    data = {"gear_ratios": [3.0, 1.0], "final_drive_ratio": 3.0,
            "fuel": {"density_kg_per_L": 0.74, "lhv_MJ_per_kg": 43.0, "carbon_weight_fraction": 0.86},
            "test_weights": [{"name": "w", "etw_lb": 3000, "cycles": ["hwfet"]}],
            "cycles": [{"name": "hwfet", "phases_s": [0, 765], "segment_phases": [1], "schedule": None}],
            "simulation": {"step_sz": 0.01}}
    (tmp_path / "simulation.json").write_text(json.dumps(data))
    with pytest.raises(InputError, match=r"simulation.json, column 'simulation'.*step_sz"):
        inputs.read_setup(tmp_path / "simulation.json")


def test_run_writes_reports(project, capsys):
    rc = main(["run", "fixkit", "--root", str(project), "--cycles", str(fx.CYCLES_MIRROR), "--write"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "hwfet" in out and "100.000000" in out
    res = pd.read_csv(project / "reports" / "fixkit" / "results.csv")
    assert list(res["cycle"]) == ["hwfet"]
    assert res["distance_mi"].iloc[0] == pytest.approx(10.26, abs=0.02)  # HWFET is 10.26 mi
    assert (project / "reports" / "fixkit" / "traces" / "heavy_hwfet.nc").is_file()
    perf = pd.read_csv(project / "reports" / "fixkit" / "performance.csv")
    assert perf["t_0_60_mph_s"].iloc[0] > 0


def test_missing_derived_file_is_a_clean_error(project, tmp_path, capsys):
    args = ["run", "fixkit", "--root", str(project), "--derived", str(tmp_path), "--cycles", str(fx.CYCLES_MIRROR)]
    assert main(args) == 1
    assert "simulation.json" in capsys.readouterr().err
    (tmp_path / "simulation.json").write_text((project / "derived" / "fixkit" / "simulation.json").read_text())
    assert main(args) == 1
    assert "engine.nc" in capsys.readouterr().err


def test_measured_trace_replaces_the_schedule(project):
    """A kit trace tied to (heavy, hwfet) by fuel_meter.csv is followed instead of the schedule:
    the trace is the HWFET schedule at 95 % speed, so the distance is 95 % of 10.26 mi."""
    from simulate import results
    from simulate.params import SimulationParameters

    kit_dir = project / "raw" / "epa" / "fixkit"
    sched = pd.read_csv(fx.CYCLES_MIRROR / "hwfet.csv")
    (kit_dir / "traces").mkdir(exist_ok=True)
    pd.DataFrame({"time_s": sched["time_s"], "vehicle_speed_mph": 0.95 * sched["speed_mph"]}).to_csv(
        kit_dir / "traces" / "t1.csv", index=False)
    sched.rename(columns={"speed_mph": "vehicle_speed_mph"}).to_csv(kit_dir / "traces" / "orphan.csv", index=False)
    (kit_dir / "fuel_meter.csv").write_text(
        "test_id,test_weight,cycle,bag_fuel_g,meter_fuel_g\nt1,heavy,hwfet,700,680\nt2,heavy,hwfet,701,681\n")
    try:
        made, unmatched = _write_contract(project)
        assert list(made) == [("heavy", "hwfet")] and unmatched == ["orphan"]
        targets = inputs.read_targets(project / "derived" / "fixkit" / "targets.csv")
        assert list(targets) == [("heavy", "hwfet")] and targets["heavy", "hwfet"][0] == "t1"
        # the CSV holds the pipeline's resampled target to the last bit
        assert targets["heavy", "hwfet"][1] == made["heavy", "hwfet"][1]
        np.testing.assert_array_equal(targets["heavy", "hwfet"][2], made["heavy", "hwfet"][2])
        p = SimulationParameters()
        d = inputs.load_derived(project / "derived" / "fixkit", fx.SETUP, p)
        vr = results.simulate_vehicle(d, fx.SETUP, p, fx.CYCLES_MIRROR, only={"heavy": ["hwfet"]}, targets=targets)
        r = vr.results.iloc[0]
        assert r["target"] == "trace:t1"
        assert r["distance_mi"] == pytest.approx(0.95 * 10.257, rel=2e-3)
    finally:
        for f in ("traces/t1.csv", "traces/orphan.csv", "fuel_meter.csv"):
            (kit_dir / f).unlink()
        _write_contract(project)


def test_trace_target_resamples_to_its_median_step():
    """Samples at 0, 0.5, 1.0, 1.5 s of 0, 1, 2, 3 mph: step 0.5 s, speeds × 0.44704 m/s per mph."""
    from pipeline.derive.targets import trace_target

    step, v = trace_target([0.0, 0.5, 1.0, 1.5], [0.0, 1.0, 2.0, 3.0])
    assert step == 0.5
    assert v == pytest.approx([0.0, 0.44704, 0.89408, 1.34112])


def test_diagnose_prints_every_measure_per_test_weight(project, capsys):
    """``diagnose --json`` on the fixture kit: one test weight, its cycle, every measure present;
    shift counts as the run's own counters (results.csv upshifts/downshifts of the same run)."""
    import json

    from datapaths import require_cycles_mirror

    require_cycles_mirror()
    assert main(["diagnose", "fixkit", "--root", str(project), "--cycles", str(fx.CYCLES_MIRROR), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    w = d["test_weights"]["heavy"]
    assert set(w["acceleration"]) >= {"t_0_60_mph_s", "t_30_50_mph_s", "t_50_70_mph_s"}
    c = w["cycles"]["hwfet"]
    assert c["shifts"] == c["audit_shifts"]
    assert set(c["dfco"]) >= {"coverage_pct", "fuel_braking_moving_pct"} and c["cruise"]["stretches"] > 0
    assert w["pump_loss_at_stop"]["table_at_engine_speed_W"] > 0
    assert main(["diagnose", "fixkit", "--root", str(project), "--cycles", str(fx.CYCLES_MIRROR)]) == 0
    assert "0-60 mph" in capsys.readouterr().out


def test_convergence_prints_each_phase_against_the_fine_reference(project, capsys):
    from datapaths import require_cycles_mirror

    require_cycles_mirror()
    assert main(["convergence", "fixkit", "--root", str(project), "--cycles", str(fx.CYCLES_MIRROR),
                 "--fine-factor", "4"]) == 0
    out = capsys.readouterr().out
    assert "reference at 0.0025 s" in out and "hwfet" in out and " all " in out
