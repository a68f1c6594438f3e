"""Transmission tables: a synthetic stand whose truth the test builds, invariants, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import write_netcdf
from pipeline.derive.transmission import interp_spin_loss_Nm, total_efficiency, transmission_tables
from pipeline.workflow.config import DEFAULTS

ROOT = Path(__file__).resolve().parent.parent
RATIOS = [3.5, 2.0, 1.3, 1.0, 0.8]  # a synthetic 5-speed: nothing may assume six gears
FD = 3.2
TABLES = DEFAULTS.driveline.transmission_params()  # the workflow's defaults
VISC = {40.0: 2.5, 90.0: 1.0}  # oil viscosity relative to warm


def spin_true(g, th, p, n):
    """Truth [Nm]: pump torque proportional to pressure, rising with speed, plus per-gear drag."""
    v = np.vectorize(VISC.get)(th) if np.ndim(th) else VISC[th]
    n_k = np.asarray(n, float) / 1000.0
    return 0.35 * np.asarray(p, float) * (1 + 0.05 * n_k) + (0.4 + 0.1 * np.asarray(g)) * np.sqrt(v) * n_k


def eta_g_true(g, th, n, t):
    """Truth gear efficiency: constant drag, mesh loss ∝ torque, a speed term and a small
    curvature in torque the fitted model does not have."""
    v = np.vectorize(VISC.get)(th) if np.ndim(th) else VISC[th]
    t = np.asarray(t, float)
    loss = 0.5 * v**0.3 + (0.015 + 0.003 * np.asarray(g)) * t + 0.002 * t * np.asarray(n, float) / 1000 + 1e-5 * t**2
    return 1.0 - loss / t


def eta_total_true(g, th, p, n, t):
    return (t - spin_true(g, th, p, n)) / t * eta_g_true(g, th, n, t)


def max_speed(g):
    return {1: 3000, 2: 4000}.get(g, 5000)


def stand(seed=0):
    rng = np.random.default_rng(seed)
    eff, spin = [], []
    for g in range(1, len(RATIOS) + 1):
        for th in VISC:
            for p in (5.0, 10.0):
                for n in range(500, max_speed(g) + 1, 500):
                    spin.append((g, th, p, n, spin_true(g, th, p, n) + rng.normal(0, 0.01)))
                    for t in range(25, 251, 25):
                        if g == 1 and t > 150:
                            continue  # the stand could not load 1st gear beyond 150 Nm
                        r = RATIOS[g - 1] * FD
                        t_out = (t - spin_true(g, th, p, n)) * eta_g_true(g, th, n, t) * r
                        eff.append((g, th, p, n, t, n / r, t_out * (1 + rng.normal(0, 2e-4))))
    e = pd.DataFrame(eff, columns=["gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm", "input_torque_Nm",
                                   "output_speed_rpm", "output_torque_Nm"])
    s = pd.DataFrame(spin, columns=["gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm", "loss_torque_Nm"])
    e.index = np.arange(2, len(e) + 2)
    s.index = np.arange(2, len(s) + 2)
    return e, s


@pytest.fixture(scope="module")
def tables():
    e, s = stand()
    ds, points, events = transmission_tables(e, s, RATIOS, FD, pressure_range_bar=(3.0, 16.0), **TABLES)
    return e, s, ds, points, events


def test_total_efficiency_rebuilt_where_tested(tables):
    """Synthetic truth: total efficiency rebuilt from the split tables within 0.5 points at every stand point."""
    e, _, ds, _, _ = tables
    rebuilt = total_efficiency(ds, e.gear, e.oil_temp_C, e.line_pressure_bar, e.input_speed_rpm, e.input_torque_Nm)
    truth = eta_total_true(e.gear.to_numpy(), e.oil_temp_C.to_numpy(), e.line_pressure_bar.to_numpy(),
                           e.input_speed_rpm.to_numpy(), e.input_torque_Nm.to_numpy())
    assert np.max(np.abs(rebuilt - truth)) < 0.005


def test_total_efficiency_where_extrapolated(tables):
    """Synthetic truth, within 1.5 points: 1st gear above 150 Nm, every gear above its top tested speed,
    and line pressures beyond the 5 and 10 bar tests."""
    _, _, ds, _, _ = tables
    cases = []
    for n in (1000, 2000, 3000):
        for t in (175, 200, 250, 300):
            cases.append((1, 90.0, 8.0, n, t))
    for g in range(1, 6):
        for n in (max_speed(g) + 500, 6000):
            for t in (50, 150):
                cases.append((g, 90.0, 8.0, n, t))
    for p in (3.0, 15.0):
        cases.append((3, 40.0, p, 2500, 100))
    g, th, p, n, t = map(np.array, zip(*cases))
    rebuilt = total_efficiency(ds, g, th, p, n, t)
    assert np.max(np.abs(rebuilt - eta_total_true(g, th, p, n, t))) < 0.015
    # those cells are flagged as extrapolated
    assert int(ds.gear_efficiency_extrapolated.sel(gear=1, oil_temp_C=90.0, input_speed_rpm=2000,
                                                   input_torque_Nm=200)) == 1
    assert int(ds.gear_efficiency_extrapolated.sel(gear=3, oil_temp_C=90.0, input_speed_rpm=2000,
                                                   input_torque_Nm=100)) == 0


def test_spin_loss_linear_in_pressure_beyond_tests(tables):
    """Synthetic truth is linear in pressure: the table's value at 3 and 16 bar (beyond the tests) matches it."""
    _, _, ds, _, _ = tables
    for p in (3.0, 16.0):
        got = interp_spin_loss_Nm(ds.spin_loss_Nm, 2, 90.0, p, 2000.0)
        assert float(got) == pytest.approx(float(spin_true(2, 90.0, p, 2000.0)), abs=0.05)


def test_one_tested_pressure_is_held_constant_and_said_so():
    """A stand that ran the spin loss at one line pressure only (10 bar): the table is that pressure's
    loss at every pressure of the grid (the documented choice: no pressure dependence can be derived),
    and each spin-loss event says it was held constant rather than extended along a line."""
    e, s = stand()
    s1 = s.loc[s["line_pressure_bar"] == 10.0]
    ds, _, events = transmission_tables(e, s1, RATIOS, FD, pressure_range_bar=(3.0, 16.0), **TABLES)
    for p in (3.0, 10.0, 16.0):
        got = interp_spin_loss_Nm(ds.spin_loss_Nm, 2, 90.0, p, 2000.0)
        assert float(got) == pytest.approx(float(spin_true(2, 90.0, 10.0, 2000.0)), abs=0.05)
    spin_events = [ev for ev in events if ev.what.startswith("spin loss gear")]
    assert len(spin_events) == len(RATIOS) * len(VISC)
    assert all("held constant in pressure (one tested pressure" in ev.reason for ev in spin_events)
    assert not any("straight line in pressure" in ev.reason for ev in spin_events)


def test_two_tested_pressures_are_extended_along_a_line(tables):
    """With two tested pressures the spin-loss events say the loss runs along a line in pressure."""
    spin_events = [ev for ev in tables[4] if ev.what.startswith("spin loss gear")]
    assert spin_events and all("straight line in pressure beyond the tested pressures" in ev.reason
                               for ev in spin_events)


def test_invariants(tables):
    """Physics invariants: efficiency in (0, 1] and finite on the whole grid; pump ≤ spin everywhere; pump is
    the per-cell minimum over gears; grids reach 7000 rpm and twice the tested torque."""
    _, _, ds, _, events = tables
    eta = ds.gear_efficiency.to_numpy()
    assert np.all(np.isfinite(eta)) and np.all(eta > 0) and np.all(eta <= 1)
    assert np.all(ds.pump_loss_Nm <= ds.spin_loss_Nm)
    np.testing.assert_array_equal(ds.pump_loss_Nm, ds.spin_loss_Nm.min("gear"))
    assert float(ds.input_speed_rpm.max()) >= 7000 and float(ds.input_torque_Nm.max()) >= 500
    assert list(ds.gear.values) == [1, 2, 3, 4, 5]
    ext = [e for e in events if e.action == "extrapolated" and "gear efficiency gear 1" in e.what]
    assert ext and ext[0].data["regions"], "extrapolated cells are listed as regions"


def test_deterministic_bytes(tmp_path):
    e, s = stand()
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    write_netcdf(a, transmission_tables(e, s, RATIOS, FD, **TABLES)[0])
    write_netcdf(b, transmission_tables(e, s, RATIOS, FD, **TABLES)[0])
    assert a.read_bytes() == b.read_bytes()


def test_bad_input():
    e, s = stand()
    bad = e.copy()
    bad.loc[10, "gear"] = 6
    with pytest.raises(KitError, match="line 10.*gear"):
        transmission_tables(bad, s, RATIOS, FD, **TABLES)
    bad = s.loc[~((s.gear == 4) & (s.oil_temp_C == 40.0))]
    with pytest.raises(PipelineError, match="gear 4 at 40"):
        transmission_tables(e, bad, RATIOS, FD, **TABLES)


def test_malibu_tables_physics():
    """Physics on the Malibu kit: efficiency in (0, 1], pump ≤ spin, finite everywhere; the tables rebuild the
    stand's total efficiency to within its scatter (mean 0.25 points, 95 % of points 0.75 points: the stand's
    25 Nm points scatter by about 1 point between their 5 and 10 bar repeats, which the table averages)."""
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read

    kit = load_kit("malibu", root=ROOT)
    e, _ = read(kit, "trans_efficiency")
    s, _ = read(kit, "trans_spin_loss")
    t = kit.config.transmission
    ds, _, _ = transmission_tables(e, s, t.gear_ratios.value, t.final_drive_ratio.value, **TABLES)
    eta = ds.gear_efficiency.to_numpy()
    assert np.all(np.isfinite(eta)) and np.all((eta > 0) & (eta <= 1))
    assert np.all(ds.pump_loss_Nm <= ds.spin_loss_Nm)
    rebuilt = total_efficiency(ds, e.gear, e.oil_temp_C, e.line_pressure_bar, e.input_speed_rpm, e.input_torque_Nm)
    measured = e.output_torque_Nm * e.output_speed_rpm / (e.input_torque_Nm * e.input_speed_rpm)
    dev = np.abs(rebuilt - measured)
    assert dev.mean() < 0.0025 and np.percentile(dev, 95) < 0.0075


def test_interpolation_exact_at_grid_nodes(tables):
    """Invariant (hypothesis): the spin-loss lookup returns the table's own value at any grid node."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    _, _, ds, _, _ = tables
    sl = ds.spin_loss_Nm

    @settings(max_examples=60, deadline=None)
    @given(st.integers(0, sl.sizes["gear"] - 1), st.integers(0, sl.sizes["oil_temp_C"] - 1),
           st.integers(0, sl.sizes["line_pressure_bar"] - 1), st.integers(0, sl.sizes["input_speed_rpm"] - 1))
    def check(gi, ti, pi, ni):
        node = sl.isel(gear=gi, oil_temp_C=ti, line_pressure_bar=pi, input_speed_rpm=ni)
        got = interp_spin_loss_Nm(sl, int(node.gear), float(node.oil_temp_C), float(node.line_pressure_bar),
                                  float(node.input_speed_rpm))
        assert float(got) == pytest.approx(float(node), abs=1e-12)

    check()
