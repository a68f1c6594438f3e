"""Inputs, lookups and result tables of the simulator: hand calculations and bad input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import simfixtures as fx
from simulate.errors import InputError, SimulationError
from simulate.params import SimulationParameters
from simulate import core, inputs, lookup, results


@pytest.fixture(scope="module")
def derived_dir(tmp_path_factory):
    return fx.write_derived(tmp_path_factory.mktemp("derived"))


# ---------------------------------------------------------------- lookups

GRID_X = np.array([0.0, 1.0, 2.5, 4.0, 7.0])
GRID_Y = np.array([-3.0, 0.0, 3.0])


@given(st.floats(-10, 20), st.floats(-10, 10))
@settings(max_examples=200, deadline=None)
def test_bilinear_is_exact_for_bilinear_functions_and_holds_at_edges(x, y):
    """z = 2 + 3x − y + 0.5xy is bilinear, so interpolation reproduces it inside the grid;
    outside, the query is clamped to the edge."""
    f = lambda a, b: 2 + 3 * a - b + 0.5 * a * b  # noqa: E731
    z = f(GRID_X[:, None], GRID_Y[None, :])
    xc = min(max(x, GRID_X[0]), GRID_X[-1])
    yc = min(max(y, GRID_Y[0]), GRID_Y[-1])
    assert lookup.bilinear(GRID_X, GRID_Y, z, x, y) == pytest.approx(f(xc, yc), abs=1e-9)
    z3 = np.stack([z, 2 * z])
    assert lookup.bilinear3(GRID_X, GRID_Y, z3, 1, x, y) == pytest.approx(2 * f(xc, yc), abs=1e-9)


@given(st.floats(-5, 12))
@settings(max_examples=200, deadline=None)
def test_interp1_matches_numpy(x):
    y = np.array([1.0, -2.0, 5.0, 5.5, 0.0])
    assert lookup.interp1(GRID_X, y, x) == pytest.approx(np.interp(x, GRID_X, y), abs=1e-12)
    pad_x = np.zeros((2, 7))
    pad_y = np.zeros((2, 7))
    pad_x[1, :5], pad_y[1, :5] = GRID_X, y
    assert lookup.interp1_row(pad_x, pad_y, np.array([0.0, 5.0]), 1, x) == pytest.approx(np.interp(x, GRID_X, y))


def test_lookups_exact_at_nodes():
    z = np.arange(15.0).reshape(5, 3) ** 1.5
    for i, x in enumerate(GRID_X):
        for j, y in enumerate(GRID_Y):
            assert lookup.bilinear(GRID_X, GRID_Y, z, x, y) == z[i, j]


# ---------------------------------------------------------------- inputs

def test_oil_temperature_interpolates_between_tested_tables(derived_dir):
    """Efficiency 0.92 at 40 °C, 0.96 at 90 °C: 0.94 at 65 °C, held at 0.96 at 93 °C."""
    tr = inputs.read_transmission(derived_dir / "transmission.nc", 5, 65.0)
    assert np.allclose(tr["ef"], 0.94)
    tr = inputs.read_transmission(derived_dir / "transmission.nc", 5, 93.0)
    assert np.allclose(tr["ef"], 0.96)
    # spin loss at 65 °C: (1 + 0.5·25/50)·(2 + 0.2·8 + 0.001·1000) = 1.25·4.6
    i = list(tr["sp_p"]).index(8.0)
    j = list(tr["sp_n"]).index(1000.0)
    tr65 = inputs.read_transmission(derived_dir / "transmission.nc", 5, 65.0)
    assert tr65["sp"][2, i, j] == pytest.approx(1.25 * 4.6)


def test_model_scalars_from_the_kit(derived_dir):
    """Dynamic mass 3500 lb · 0.45359237 · 1.015; accessory load 450/0.7 + 50 W."""
    p = SimulationParameters()
    m = inputs.load_derived(derived_dir, fx.SETUP, p).model(fx.SETUP, "heavy", p)
    assert m.scalars.mass_kg == pytest.approx(3500 * 0.45359237 * 1.015)
    assert m.scalars.accessory_load_W == pytest.approx(450 / 0.7 + 50)
    assert np.allclose(m.ratio, np.array(fx.GEAR_RATIOS) * fx.FINAL_DRIVE)
    assert m.c_k[0] == pytest.approx(fx.STALL_K)


def test_missing_and_broken_inputs_name_the_file(derived_dir, tmp_path):
    bad = fx.write_derived(tmp_path / "bad")
    ds = fx.engine_dataset().drop_vars("max_torque_Nm")
    ds.to_netcdf(bad / "engine.nc", engine="netcdf4")
    with pytest.raises(InputError, match="engine.nc.*max_torque_Nm"):
        inputs.load_derived(bad, fx.SETUP, SimulationParameters())
    ds = fx.engine_dataset()
    ds["fuel_g_per_s"][3, 4] = np.nan
    ds.to_netcdf(bad / "engine.nc", engine="netcdf4")
    with pytest.raises(SimulationError, match="fuel_g_per_s"):  # non-finite: incomplete, not impossible
        inputs.load_derived(bad, fx.SETUP, SimulationParameters())
    (bad / "engine.nc").unlink()
    with pytest.raises(InputError, match="engine.nc"):
        inputs.load_derived(bad, fx.SETUP, SimulationParameters())


def test_wrong_gear_count_and_unknown_test_weight(derived_dir):
    setup4 = inputs.VehicleSetup(**{**fx.SETUP.__dict__, "gear_ratios": fx.GEAR_RATIOS[:4]})
    with pytest.raises(InputError, match="gears 1..4"):
        inputs.load_derived(derived_dir, setup4, SimulationParameters())
    p = SimulationParameters()
    d = inputs.load_derived(derived_dir, fx.SETUP, p)
    with pytest.raises(InputError, match="road_load"):
        d.model(fx.SETUP, "light", p)


def test_table_strategy_needs_a_shift_table(derived_dir, tmp_path):
    bad = fx.write_derived(tmp_path / "noshift")
    vj = fx.vehicle_json()
    del vj["shift_table"]["up"]["2"]
    (bad / "vehicle.json").write_text(json.dumps(vj))
    p = SimulationParameters(shift_strategy="table")
    with pytest.raises(InputError, match="shift_table"):
        inputs.load_derived(bad, fx.SETUP, p).model(fx.SETUP, "heavy", p)


@pytest.mark.parametrize("text, line", [
    ("time_s,speed_mph\n0,0\n1,x\n", 3),
    ("time_s,speed_mph\n0,0\n1,1\n3,2\n", 4),
    ("time_s,speed_mph\n0,0\n1,-1\n", 3),
])
def test_bad_schedules_name_the_line(tmp_path, text, line):
    f = tmp_path / "c.csv"
    f.write_text(text)
    with pytest.raises(InputError) as err:
        inputs.read_cycle(f)
    assert err.value.line == line


@pytest.mark.parametrize("text, expected", [
    ("", "an empty file"),
    ("time_s\n0\n1\n", "columns time_s, speed_mph"),
    ("time_s,speed_mph\n0,0\n1,2,3\n", "2 fields a row"),
    ("time_s,speed_mph\n0,0\n1,\n", "a number"),
    ("time_s,speed_mph\n0,0\n1,1_000\n", "a number"),
])
def test_bad_schedule_files_say_what_was_expected(tmp_path, text, expected):
    f = tmp_path / "c.csv"
    f.write_text(text)
    with pytest.raises(InputError, match=expected):
        inputs.read_cycle(f)


def test_schedule_lines_are_counted_in_the_file():
    """Blank lines are skipped but counted: the bad value below is on line 5 of the file; a BOM is not a header."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "c.csv"
        f.write_bytes("\ufefftime_s,speed_mph\n0,0\n\n1,1\n2,x\n".encode("utf-8"))
        with pytest.raises(InputError) as err:
            inputs.read_cycle(f)
    assert err.value.line == 5


@given(st.lists(st.floats(0.0, 200.0), min_size=2, max_size=30))
@settings(max_examples=100, deadline=None)
def test_schedule_values_are_the_written_numbers(speeds_mph):
    """Each speed written with repr (the shortest text that rounds back to it) reads back as that float,
    converted by the one constant MPH_TO_MPS: the reader adds no rounding of its own."""
    import tempfile
    from pathlib import Path

    text = "time_s,speed_mph\n" + "".join(f"{i},{v!r}\n" for i, v in enumerate(speeds_mph))
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "c.csv"
        f.write_text(text, encoding="utf-8")
        dt, v = inputs.read_cycle(f)
    assert dt == 1.0
    assert v.tobytes() == (np.asarray(speeds_mph) * inputs.MPH_TO_MPS).tobytes()


def test_schedule_in_mps():
    dt, v = inputs.read_cycle(fx.CYCLES_MIRROR / "udds.csv")
    assert dt == 1.0 and v.size == 1370
    # BRIEF/mirror: UDDS distance 7.45 mi
    assert np.trapezoid(v, dx=1.0) / 1609.344 == pytest.approx(7.45, abs=0.005)


# ---------------------------------------------------------------- result tables

def test_fuel_economy_hand_calculation():
    """1000 g of a 0.742 kg/L fuel over 10 mi: 1/0.742/3.785411784 = 0.356027 gal -> 28.0878 mpg;
    CO₂ = 1000 · 0.8646 · 44.0095/12.011 / 10 = 316.80 g/mi (BRIEF's Indolene properties)."""
    gal, mpg, co2 = results.fuel_economy(1000.0, 10 * 1609.344, 0.742, 0.8646)
    assert gal == pytest.approx(0.356027, rel=1e-5)
    assert mpg == pytest.approx(28.0878, rel=1e-5)
    assert co2 == pytest.approx(316.80, rel=1e-4)


def _fake_run():
    acc = np.zeros((2, core.N_ACC))
    names = core.ACC_NAMES
    acc[:, names.index("fuel_map_g")] = [300.0, 400.0]
    acc[:, names.index("fuel_accel_g")] = [2.0, 0.0]
    acc[:, names.index("fuel_tipin_g")] = [1.0, 1.0]
    acc[:, names.index("distance_m")] = [3.5 * 1609.344, 4.0 * 1609.344]
    acc[:, names.index("time_s")] = [500.0, 800.0]
    acc[:, names.index("time_off_trace_s")] = [5.0, 0.0]
    acc[:, names.index("engine_positive_work_J")] = [1000.0, 2000.0]
    acc[:, names.index("brake_J")] = [600.0, 1500.0]
    acc[:, names.index("ke_vehicle_J")] = [400.0, 400.0]
    df = pd.DataFrame(acc, columns=list(names), index=pd.RangeIndex(1, 3, name="phase"))
    return results.RunResult("heavy", "udds", (0.0, 505.0, 1369.0), df, pd.DataFrame())


def test_phase_results_join_measured_and_compute_error():
    """Phase 1: 303 g over 3.5 mi at 0.74 kg/L -> 0.108171 gal, 32.3562 mpg; measured 30 -> +7.854 %."""
    measured = pd.DataFrame({"test_weight": ["heavy"], "cycle": ["udds"], "phase": [1], "lab": ["x"],
                             "n_tests": [3], "mpg_min": [29.0], "mpg_avg": [30.0], "mpg_max": [31.0]})
    out = results.phase_results(_fake_run(), fx.SETUP, measured)
    r1 = out.loc[out["phase"] == 1].iloc[0]
    assert r1["fuel_g"] == 303.0
    assert r1["mpg"] == pytest.approx(3.5 / (0.303 / 0.74 / 3.785411784), rel=1e-12)
    assert r1["error_pct"] == pytest.approx(100 * (r1["mpg"] / 30.0 - 1))
    assert r1["pct_time_off_trace_2mph"] == pytest.approx(1.0)
    assert np.isnan(out.loc[out["phase"] == 2, "error_pct"].iloc[0])


def test_audit_closure_and_engine_loss():
    """Phase 1 sinks 600 + 400 = 1000 J of 1000 J: 100 %; phase 2 1900 of 2000 J: 95 %."""
    a = results.audit_table(_fake_run())
    c = a.set_index("phase")["energy_conservation_pct"]
    assert c["1"] == pytest.approx(100.0) and c["2"] == pytest.approx(95.0)
    assert c["all"] == pytest.approx(100 * 2900 / 3000)
    assert not results.closure_ok(a)


def test_trace_dataset_has_units(derived_dir):
    p = SimulationParameters()
    m = inputs.load_derived(derived_dir, fx.SETUP, p).model(fx.SETUP, "heavy", p)
    run = results.simulate_run(m, 1.0, np.full(21, 10.0), [0.0, 20.0], test_weight="heavy", cycle="x")
    ds = results.trace_dataset(run)
    assert ds.sizes["time_s"] == 200  # 20 s at 10 Hz
    for name, var in ds.data_vars.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    assert float(ds["fuel_transient_g_per_s"].min()) >= 0


def test_schedule_shorter_than_its_phases_is_a_kit_error(derived_dir, tmp_path):
    (tmp_path / "udds.csv").write_text("time_s,speed_mph\n" + "".join(f"{i},0\n" for i in range(100)))
    p = SimulationParameters()
    d = inputs.load_derived(derived_dir, fx.SETUP, p)
    with pytest.raises(InputError, match="udds.csv.*1369"):
        results.simulate_vehicle(d, fx.SETUP, p, tmp_path, only={"heavy": ["udds"]})


def test_a_stalling_engine_is_a_pipeline_error(derived_dir):
    """A converter 100 times too tight loads the idling engine far beyond its torque: it stalls."""
    p = SimulationParameters()
    d = inputs.load_derived(derived_dir, fx.SETUP, p)
    m = d.model(fx.SETUP, "heavy", p)
    m = m._replace(c_k=m.c_k / 100.0)
    with pytest.raises(SimulationError, match="stalled"):
        results.simulate_run(m, 1.0, np.zeros(31), [0.0, 30.0], test_weight="heavy", cycle="x")


def test_points_beyond_a_table_become_provenance_events(derived_dir):
    """The fixture's line pressure starts at 5 bar; a spin-loss table starting at 9 bar is
    read at its 9 bar edge, and that shows as an 'extrapolated' event."""
    p = SimulationParameters()
    m = inputs.load_derived(derived_dir, fx.SETUP, p).model(fx.SETUP, "heavy", p)
    run = results.simulate_run(m, 1.0, np.full(31, 15.0), [0.0, 30.0], test_weight="heavy", cycle="x",
                               opts=core.default_options(v0_mps=15.0))
    assert results.table_range_events(run, m) == []
    shifted = m._replace(sp_p=np.array([9.0, 10.0, 14.0]))
    run = results.simulate_run(shifted, 1.0, np.full(31, 15.0), [0.0, 30.0], test_weight="heavy", cycle="x",
                               opts=core.default_options(v0_mps=15.0))
    ev = results.table_range_events(run, shifted)
    assert [e[0] for e in ev] == ["extrapolated"]
    action, what, reason, data = ev[0]
    assert "line pressure below" in what and data["edge"] == 9.0
