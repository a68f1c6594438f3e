"""Tests of pipeline.derive.engine_map: gridding, max torque, idle point, fuels, BSFC.

Most expectations come from a synthetic engine whose truth the tests build
(``truth_fuel_g_per_s``): a Willans-type fuel model with speed- and
load-dependent indicated efficiency, full-load enrichment, measurement noise,
and two derated full-load points that a chassis-dyno curve corrects.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import RegularGridInterpolator

from pipeline.derive.engine_map import build as em_build
from pipeline.derive.engine_map import curves, fuels, gridding, surfaces
from pipeline.errors import KitError, PipelineError
from pipeline.workflow.config import DEFAULTS

ROOT = Path(__file__).resolve().parent.parent
LHV_MAP = 41.047  # BRIEF: 87 AKI E10
LHV_VEH = 43.012  # BRIEF: Tier II Indolene
IDLE_RPM = 650.0
DERATED_RPM = (2500, 3000)
GRID = em_build.GridSettings(**DEFAULTS.engine.grid_params())  # the workflow's defaults


# ----------------------------------------------------------------------------
# the synthetic engine (truth built here)


def friction_Nm(n, scale_n=1.0, scale_t=1.0):
    n = np.asarray(n, float) / scale_n
    return scale_t * (12 + 0.002 * n + 0.5e-6 * n**2)


def max_torque_truth_Nm(n, scale_n=1.0, scale_t=1.0):
    n = np.asarray(n, float) / scale_n
    return scale_t * (240 - 60 * ((n - 4000) / 3000) ** 2)


def truth_fuel_g_per_s(n, t, scale_n=1.0, scale_t=1.0):
    """Map-fuel flow [g/s]: omega (T + T_f) / (eta_i LHV), enriched near full load."""
    n = np.asarray(n, float)
    t = np.asarray(t, float)
    w = n * 2 * np.pi / 60
    tf = friction_Nm(n, scale_n, scale_t)
    nn = n / scale_n
    eta = 0.40 - 0.04 * ((nn - 3000) / 3000) ** 2 - 0.06 * np.exp(-(t + tf) / (60 * scale_t))
    enrich = 1 + 2.0 * np.maximum(0, t / max_torque_truth_Nm(n, scale_n, scale_t) - 0.85) ** 2
    return w * (t + tf) / (eta * LHV_MAP * 1e3) * enrich


def synthetic_engine(seed=0, noise=0.005, scale_n=1.0, scale_t=1.0, derated=DERATED_RPM, wot=True):
    """engine_map.csv and wot_dyno.csv of the synthetic engine (index = file line)."""
    rng = np.random.default_rng(seed)
    rows = []
    speeds = np.arange(1000, 6001, 500) * scale_n
    for n in speeds:
        tmax = float(max_torque_truth_Nm(n, scale_n, scale_t))
        for t in np.arange(10 * scale_t, 0.95 * tmax, 20 * scale_t):
            t = 5.0 * round(t / 5.0)  # on 5 Nm nodes, so exactness can be checked on the grid
            rows.append((n, t, truth_fuel_g_per_s(n, t, scale_n, scale_t), 40.0, "map"))
        if round(n / scale_n) in derated:
            t = 0.88 * tmax
            rows.append((n, t, truth_fuel_g_per_s(n, t, scale_n, scale_t), 80.0, "full_load"))
        else:
            rows.append((n, tmax, truth_fuel_g_per_s(n, tmax, scale_n, scale_t), 100.0, "full_load"))
        rows.append((n, -float(friction_Nm(n, scale_n, scale_t)), 0.0, 0.0, "motoring"))
    df = pd.DataFrame(rows, columns=["speed_rpm", "torque_Nm", "fuel_g_per_s", "throttle_pct", "kind"])
    firing = (df["kind"] != "motoring").to_numpy()
    df.loc[firing, "fuel_g_per_s"] = df.loc[firing, "fuel_g_per_s"] * (1 + noise * rng.standard_normal(firing.sum()))
    df.index = pd.RangeIndex(2, 2 + len(df))
    if not wot:
        return df, None
    ws = np.arange(1500, 5501, 500.0) * scale_n
    wot_df = pd.DataFrame({"vehicle_speed_mph": 30.0, "gear": 3, "engine_speed_rpm": ws,
                           "engine_torque_Nm": max_torque_truth_Nm(ws, scale_n, scale_t)
                           * (1 + 0.003 * rng.standard_normal(len(ws))),
                           "throttle_pct": 99.0})
    return df, wot_df


def build(df, wot, **kw):
    """The synthetic engine gridded with the workflow's defaults; ``kw`` replaces kit values or settings."""
    engine = em_build.KitEngine(idle_speed_rpm=IDLE_RPM, idle_fuel_map_g_per_s=float(truth_fuel_g_per_s(IDLE_RPM, 0.0)),
                                full_load_throttle_pct=99.0, map_fuel_lhv_MJ_per_kg=LHV_MAP,
                                vehicle_fuel_lhv_MJ_per_kg=LHV_VEH)
    kit_keys = {f.name for f in dataclasses.fields(em_build.KitEngine)}
    engine = dataclasses.replace(engine, **{k: v for k, v in kw.items() if k in kit_keys})
    grid = dataclasses.replace(GRID, **{k: v for k, v in kw.items() if k not in kit_keys})
    return em_build.build_engine_map(df, wot, engine, grid)


@pytest.fixture(scope="module")
def synth():
    df, wot = synthetic_engine()
    return df, wot, build(df, wot)


def lookup(ds, speed_rpm, torque_Nm, var="fuel_g_per_s"):
    """Bilinear lookup, as the simulator does on the grid."""
    g = RegularGridInterpolator((ds["speed_rpm"].values, ds["torque_Nm"].values), ds[var].values)
    return g(np.c_[speed_rpm, torque_Nm])


# ----------------------------------------------------------------------------
# fuels, BSFC, efficiency (hand calculations)


def test_convert_fuel_by_energy_hand_calc():
    """1 g/s of E10 (41.047 MJ/kg) carries 41.047 kJ/s = 0.954315 g/s of Indolene (43.012 MJ/kg)."""
    assert fuels.convert_fuel_by_energy(1.0, LHV_MAP, LHV_VEH) == pytest.approx(41.047 / 43.012, rel=1e-12)
    assert fuels.convert_fuel_by_energy(1.0, LHV_MAP, LHV_VEH) == pytest.approx(0.954315, rel=1e-6)
    np.testing.assert_allclose(fuels.convert_fuel_by_energy(np.array([0.0, 2.0]), 40.0, 40.0), [0.0, 2.0])


def test_idle_fuel_from_fuel_meter_hand_calc():
    """0.21 g/s on the meter (vehicle fuel) / 0.9656 (BRIEF meter/bag) = 0.217481 g/s bag;
    x 43.012 / 41.047 = 0.227893 g/s E10."""
    got = fuels.idle_fuel_on_map_basis(0.21, instrument="fuel_meter", fuel_lhv_MJ_per_kg=LHV_VEH,
                                    map_fuel_lhv_MJ_per_kg=LHV_MAP, fuel_meter_ratio=0.9656)
    assert got == pytest.approx(0.21 / 0.9656 * 43.012 / 41.047, rel=1e-12)
    assert got == pytest.approx(0.227893, rel=1e-5)


def test_idle_fuel_bag_and_dyno_need_no_ratio():
    """A bag or engine-dyno figure in the map fuel is taken as it is."""
    for instrument in ("bag", "engine_dyno"):
        assert fuels.idle_fuel_on_map_basis(0.25, instrument=instrument, fuel_lhv_MJ_per_kg=LHV_MAP,
                                         map_fuel_lhv_MJ_per_kg=LHV_MAP) == 0.25
    with pytest.raises(ValueError, match="meter/bag ratio"):
        fuels.idle_fuel_on_map_basis(0.25, instrument="fuel_meter", fuel_lhv_MJ_per_kg=LHV_MAP,
                                  map_fuel_lhv_MJ_per_kg=LHV_MAP)


def test_bsfc_hand_calc():
    """1 g/s at 3000 rpm, 100 Nm: P = 100 * 314.159 = 31.4159 kW; BSFC = 3600 / 31.4159 = 114.592 g/kWh."""
    b = fuels.bsfc_g_per_kWh(np.array([1.0, 1.0, 1.0]), 3000.0, np.array([100.0, 0.0, -10.0]))
    assert b[0] == pytest.approx(114.5916, rel=1e-5)
    assert np.isnan(b[1]) and np.isnan(b[2])


def test_brake_efficiency_hand_calc():
    """240 g/kWh of E10: eta = 3600 / (240 * 41.047) = 0.36544 (the BRIEF's 36-37 % band)."""
    assert fuels.brake_efficiency(240.0, LHV_MAP) == pytest.approx(0.365435, rel=1e-5)


# ----------------------------------------------------------------------------
# the synthetic engine


def test_interior_fuel_within_1p5pct_rms(synth):
    """Held-out random interior points (none measured), bilinear on the grid vs the built truth."""
    _, _, r = synth
    rng = np.random.default_rng(7)
    n = rng.uniform(1100, 5900, 3000)
    t = rng.uniform(20, 0.9 * max_torque_truth_Nm(n))
    got_map_fuel = lookup(r.dataset, n, t) * LHV_VEH / LHV_MAP
    err = got_map_fuel / truth_fuel_g_per_s(n, t) - 1
    assert math.sqrt(np.mean(err**2)) < 0.015


def test_held_out_measured_points_within_1p5pct_rms():
    """Every fifth interior map point is removed before gridding; the grid at those points vs the truth."""
    df, wot = synthetic_engine(seed=8)
    interior = df.index[(df["kind"] == "map") & df["speed_rpm"].between(1250, 5750) & (df["torque_Nm"] > 10)]
    held = interior[::5]
    r = build(df.drop(index=held), wot)
    h = df.loc[held]
    got_map_fuel = lookup(r.dataset, h["speed_rpm"], h["torque_Nm"]) * LHV_VEH / LHV_MAP
    err = got_map_fuel / truth_fuel_g_per_s(h["speed_rpm"], h["torque_Nm"]) - 1
    assert len(held) >= 15
    assert math.sqrt(np.mean(err**2)) < 0.015


def test_max_torque_at_derated_speeds_within_2pct(synth):
    """The derated stand points (0.88 x truth) are replaced by the chassis-dyno curve."""
    _, _, r = synth
    for n in DERATED_RPM:
        got = float(r.dataset["max_torque_Nm"].sel(speed_rpm=n))
        assert got == pytest.approx(float(max_torque_truth_Nm(n)), rel=0.02)


def test_derated_points_dropped_and_listed(synth):
    """Exactly the two throttle-80 % full-load rows are dropped, each named by its line."""
    df, _, r = synth
    dropped = [e for e in r.events if e.action == "dropped"]
    expected_lines = df.index[(df["kind"] == "full_load") & (df["throttle_pct"] < 90)].tolist()
    assert sorted(e.data["line"] for e in dropped) == sorted(expected_lines)
    assert all(f"line {e.data['line']}" in e.what for e in dropped)
    kept = set(zip(r.points["speed_rpm"], r.points["torque_Nm"]))
    for line in expected_lines:
        assert (df.loc[line, "speed_rpm"], df.loc[line, "torque_Nm"]) not in kept


def test_fuel_on_new_max_torque_curve_extrapolated(synth):
    """Fuel added at the chassis-dyno max torque is within 3 % of the truth there."""
    _, _, r = synth
    mt = r.points.loc[r.points["origin"] == "max_torque"]
    assert len(mt) >= len(DERATED_RPM)
    err = mt["fuel_g_per_s"] / truth_fuel_g_per_s(mt["speed_rpm"], mt["torque_Nm"]) - 1
    assert np.abs(err).max() < 0.03
    assert {e.action for e in r.events} >= {"dropped", "added", "extrapolated", "estimated"}


def test_zero_fuel_at_or_below_motoring_and_positive_above(synth):
    """Invariant: no fuel at or below motoring torque; fuel > 0 on the firing nodes of the measured range."""
    _, _, r = synth
    ds = r.dataset
    f = ds["fuel_g_per_s"].values
    below = ds["torque_Nm"].values[None, :] <= ds["motoring_torque_Nm"].values[:, None]
    assert below.any()
    assert np.all(f[below] == 0.0)
    s = ds["speed_rpm"].values[:, None]
    t = ds["torque_Nm"].values[None, :]
    firing = (s >= 1000) & (s <= 6000) & (t >= 10) & (t <= ds["max_torque_Nm"].values[:, None])
    assert np.all(f[firing] > 0)
    assert np.all(f >= 0)


def test_exact_at_measured_points(synth):
    """Map points lie on grid nodes (multiples of 50 rpm, 5 Nm): the grid returns them exactly
    (after the energy conversion), and the idle point too."""
    df, _, r = synth
    ds = r.dataset
    pts = df.loc[df["kind"] == "map"]
    got = ds["fuel_g_per_s"].sel(speed_rpm=xr_index(pts["speed_rpm"]), torque_Nm=xr_index(pts["torque_Nm"]))
    want = fuels.convert_fuel_by_energy(pts["fuel_g_per_s"].to_numpy(), LHV_MAP, LHV_VEH)
    np.testing.assert_allclose(got.values, want, rtol=1e-9)
    idle = float(ds["fuel_g_per_s"].sel(speed_rpm=IDLE_RPM, torque_Nm=0.0))
    assert idle == pytest.approx(float(truth_fuel_g_per_s(IDLE_RPM, 0.0)) * LHV_MAP / LHV_VEH, rel=1e-9)


def xr_index(values):
    import xarray as xr

    return xr.DataArray(np.asarray(values, float), dims="point")


def test_grid_covers_every_operating_point_and_is_regular(synth):
    """Speed from below idle to above the top mapped speed; torque from below motoring to above max torque;
    a regular rectilinear grid with no NaN in fuel."""
    df, wot, r = synth
    ds = r.dataset
    s, t = ds["speed_rpm"].values, ds["torque_Nm"].values
    assert s[0] <= 0.9 * IDLE_RPM and s[-1] > df["speed_rpm"].max()
    assert t[0] < ds["motoring_torque_Nm"].min() and t[-1] > ds["max_torque_Nm"].max()
    assert t[0] < df["torque_Nm"].min() and t[-1] > wot["engine_torque_Nm"].max()
    np.testing.assert_allclose(np.diff(s), 50.0)
    np.testing.assert_allclose(np.diff(t), 5.0)
    assert not np.isnan(ds["fuel_g_per_s"].values).any()
    for v in ds.variables.values():
        assert v.attrs.get("units") and v.attrs.get("long_name")


def test_bsfc_on_grid_nan_where_no_power(synth):
    _, _, r = synth
    ds = r.dataset
    b = ds["bsfc_g_per_kWh"].values
    t = ds["torque_Nm"].values
    assert np.isnan(b[:, t <= 0]).all()
    pos = t > 0
    want = fuels.bsfc_g_per_kWh(ds["fuel_g_per_s"].values[:, pos], ds["speed_rpm"].values[:, None], t[None, pos])
    np.testing.assert_allclose(b[:, pos], want)


def test_key_numbers_match_truth(synth):
    """Peak torque 240 Nm at 4000 rpm (truth); peak power from the truth curve evaluated finely;
    peak efficiency of the truth model over the measured range."""
    df, _, r = synth
    k = em_build.key_numbers(r.dataset, fuel_lhv_MJ_per_kg=LHV_VEH, map_fuel_lhv_MJ_per_kg=LHV_MAP,
                       max_torque=r.max_torque, firing_speed_range_rpm=(1000.0, 6000.0))
    assert k["peak_torque_Nm"] == pytest.approx(240.0, rel=0.01)
    n = np.arange(1000.0, 6001.0)
    p = max_torque_truth_Nm(n) * n * 2 * np.pi / 60
    assert k["peak_power_kW"] == pytest.approx(p.max() / 1000, rel=0.02)
    ss, tt = np.meshgrid(np.arange(1000.0, 6001.0, 50), np.arange(5.0, 240.0, 5))
    ok = tt <= max_torque_truth_Nm(ss)
    eff = (tt * ss * 2 * np.pi / 60) / (truth_fuel_g_per_s(ss, tt) * LHV_MAP * 1e3)
    assert k["peak_efficiency"] == pytest.approx(eff[ok].max(), rel=0.02)
    assert k["min_bsfc_map_fuel_g_per_kWh"] == pytest.approx(k["min_bsfc_g_per_kWh"] * LHV_VEH / LHV_MAP)


def test_grid_resolution_is_a_parameter():
    df, wot = synthetic_engine(seed=1)
    r = build(df, wot, speed_step_rpm=100.0, torque_step_Nm=10.0)
    np.testing.assert_allclose(np.diff(r.dataset["speed_rpm"].values), 100.0)
    np.testing.assert_allclose(np.diff(r.dataset["torque_Nm"].values), 10.0)
    assert not np.isnan(r.dataset["fuel_g_per_s"].values).any()


def test_deterministic():
    df, wot = synthetic_engine(seed=2)
    a, b = build(df, wot).dataset, build(df, wot).dataset
    assert a.identical(b)


def test_other_engine_without_chassis_dyno():
    """A different engine (speeds x0.6, torques x1.8: a large low-revving engine), no wot_dyno.csv and
    no derating: the grid still covers it, has no NaN, and fits within 1.5 % RMS."""
    sn, stq = 0.6, 1.8
    df, _ = synthetic_engine(seed=3, scale_n=sn, scale_t=stq, derated=(), wot=False)
    idle = 550.0
    engine = em_build.KitEngine(idle_speed_rpm=idle,
                                idle_fuel_map_g_per_s=float(truth_fuel_g_per_s(idle, 0.0, sn, stq)),
                                full_load_throttle_pct=99.0,
                                map_fuel_lhv_MJ_per_kg=LHV_MAP,
                                vehicle_fuel_lhv_MJ_per_kg=LHV_MAP)
    r = em_build.build_engine_map(df, None, engine, GRID)
    ds = r.dataset
    assert ds["speed_rpm"].values[0] <= 0.9 * idle and ds["speed_rpm"].values[-1] > 6000 * sn
    assert not np.isnan(ds["fuel_g_per_s"].values).any()
    rng = np.random.default_rng(11)
    n = rng.uniform(1100 * sn, 5900 * sn, 2000)
    t = rng.uniform(20 * stq, 0.9 * max_torque_truth_Nm(n, sn, stq))
    err = lookup(ds, n, t) / truth_fuel_g_per_s(n, t, sn, stq) - 1
    assert math.sqrt(np.mean(err**2)) < 0.015
    np.testing.assert_allclose(ds["max_torque_Nm"].sel(speed_rpm=3000 * sn).item(),
                               max_torque_truth_Nm(3000 * sn, sn, stq), rtol=1e-9)


@settings(max_examples=15, deadline=None)
@given(a=st.floats(0.1, 5.0), b=st.floats(-1e-4, 1e-3), c=st.floats(0.0, 0.05), seed=st.integers(0, 10_000))
def test_delaunay_reproduces_planes(a, b, c, seed):
    """Invariant: piecewise-linear interpolation reproduces a plane exactly wherever the hull covers."""
    rng = np.random.default_rng(seed)
    s = np.r_[rng.uniform(1000, 5000, 30), 1000, 1000, 5000, 5000]
    t = np.r_[rng.uniform(-50, 250, 30), -50, 250, -50, 250]
    sx, tx = np.arange(1000.0, 5001.0, 250.0), np.arange(-50.0, 251.0, 25.0)
    grid = gridding.delaunay_fuel_grid(s, t, a + b * s + c * t, sx, tx)
    np.testing.assert_allclose(grid, a + b * sx[:, None] + c * tx[None, :], rtol=1e-9, atol=1e-9)


@settings(max_examples=8, deadline=None)
@given(scale_n=st.floats(0.5, 1.6), scale_t=st.floats(0.3, 3.0), idle_frac=st.floats(0.4, 0.9),
       seed=st.integers(0, 1000), with_wot=st.booleans())
def test_invariants_hold_for_any_engine(scale_n, scale_t, idle_frac, seed, with_wot):
    """Invariants on random engine sizes and speed ranges: a regular grid covering idle and every point,
    no NaN, fuel >= 0, zero at or below motoring, max torque above motoring, exact at the idle point."""
    df, wot = synthetic_engine(seed=seed, scale_n=scale_n, scale_t=scale_t, wot=with_wot)
    idle = idle_frac * 1000 * scale_n
    idle_fuel = float(truth_fuel_g_per_s(idle, 0.0, scale_n, scale_t))
    engine = em_build.KitEngine(idle_speed_rpm=idle,
                                idle_fuel_map_g_per_s=idle_fuel,
                                full_load_throttle_pct=99.0,
                                map_fuel_lhv_MJ_per_kg=LHV_MAP,
                                vehicle_fuel_lhv_MJ_per_kg=LHV_MAP)
    r = em_build.build_engine_map(df, wot, engine, GRID)
    ds = r.dataset
    s, t, f = ds["speed_rpm"].values, ds["torque_Nm"].values, ds["fuel_g_per_s"].values
    assert s[0] <= 0.9 * idle and s[-1] > df["speed_rpm"].max()
    assert t[0] < df["torque_Nm"].min() and t[-1] > ds["max_torque_Nm"].max()
    assert np.allclose(np.diff(s), 50.0) and np.allclose(np.diff(t), 5.0)
    assert not np.isnan(f).any() and np.all(f >= 0)
    assert np.all(f[t[None, :] <= ds["motoring_torque_Nm"].values[:, None]] == 0)
    assert np.all(ds["max_torque_Nm"].values > ds["motoring_torque_Nm"].values)
    # idle speed is a node, so the simulator's bilinear lookup at idle returns the idle point exactly
    assert np.any(np.isclose(s, idle, rtol=0, atol=1e-9))
    assert float(lookup(ds, [idle], [0.0])[0]) == pytest.approx(idle_fuel, rel=1e-9)


def test_max_torque_curve_prefers_chassis_dyno_inside_its_span():
    """Chassis-dyno points replace stand points inside 2000-4000 rpm; stand points stay outside;
    two dyno points 10 rpm apart (two gears) are averaged."""
    fl = pd.DataFrame({"speed_rpm": [1000.0, 2000, 3000, 5000], "torque_Nm": [150.0, 180, 170, 200]})
    wot = pd.DataFrame({"engine_speed_rpm": [2000.0, 2990, 3010, 4000], "engine_torque_Nm": [200.0, 210, 214, 230]})
    c = curves.max_torque_curve(fl, wot, DEFAULTS.engine.wot_merge_tol_rpm)
    assert c["speed_rpm"].tolist() == [1000.0, 2000.0, 3000.0, 4000.0, 5000.0]
    assert c["torque_Nm"].tolist() == [150.0, 200.0, 212.0, 230.0, 200.0]
    assert c["source"].tolist() == ["engine_map", "wot_dyno", "wot_dyno", "wot_dyno", "engine_map"]


def test_curve_on_axis_extrapolates_linearly_and_clips():
    """Analytical: through (1000, -10) and (2000, -20), the line gives -5 at 500 and -30 at 3000;
    clipped to upper -8 it gives -8 at 500."""
    out, ext = curves.curve_on_axis([1000.0, 2000.0], [-10.0, -20.0], [500.0, 1500.0, 3000.0])
    np.testing.assert_allclose(out, [-5.0, -15.0, -30.0])
    assert ext.tolist() == [True, False, True]
    out, _ = curves.curve_on_axis([1000.0, 2000.0], [-10.0, -20.0], [500.0], upper_Nm=-8.0)
    assert out[0] == -8.0


def test_converter_to_vehicle_fuel_scales_grid(synth):
    """The grid holds vehicle fuel: building it in map fuel (vehicle LHV = map LHV) differs by LHV ratio."""
    df, wot, r = synth
    same = build(df, wot, vehicle_fuel_lhv_MJ_per_kg=LHV_MAP).dataset
    np.testing.assert_allclose(r.dataset["fuel_g_per_s"].values, same["fuel_g_per_s"].values * LHV_MAP / LHV_VEH,
                               rtol=1e-12)


def test_extrapolate_fuel_is_exact_for_a_willans_plane():
    """Analytical: fuel per revolution q = 0.01 + 2e-4 T + 1e-7 n (a plane) is reproduced exactly by the
    local plane, also beyond the points (at 280 Nm, above all of them)."""
    rng = np.random.default_rng(5)
    n = rng.uniform(1000, 5000, 40)
    t = rng.uniform(10, 250, 40)
    q = lambda n, t: 0.01 + 2e-4 * t + 1e-7 * n  # noqa: E731
    got = surfaces.extrapolate_fuel([2000.0, 4000.0], [280.0, 260.0], n, t, q(n, t) * n / 60,
                              DEFAULTS.engine.n_neighbours)
    np.testing.assert_allclose(got, q(np.array([2000.0, 4000.0]), np.array([280.0, 260.0]))
                               * np.array([2000.0, 4000.0]) / 60, rtol=1e-9)


def test_delaunay_rejects_collinear_points_and_uncovered_nodes():
    with pytest.raises(PipelineError, match="triangulated"):
        gridding.delaunay_fuel_grid([1000.0, 2000, 3000], [10.0, 20, 30], [1.0, 2, 3], [1000.0, 2000], [10.0, 20])
    with pytest.raises(PipelineError, match="outside"):
        gridding.delaunay_fuel_grid([1000.0, 2000, 1000], [0.0, 0, 100], [1.0, 2, 3], [1000.0, 2000], [0.0, 100])


# ----------------------------------------------------------------------------
# bad engine data


def _rows(rows):
    df = pd.DataFrame(rows, columns=["speed_rpm", "torque_Nm", "fuel_g_per_s", "throttle_pct", "kind"])
    df.index = pd.RangeIndex(2, 2 + len(df))
    return df


MOTORING = [(1000, -15.0, 0.0, 0, "motoring"), (3000, -25.0, 0.0, 0, "motoring")]


def test_too_few_points_for_a_triangulation():
    df = _rows([(1000, 50.0, 0.5, 20, "map"), (2000, 60.0, 1.0, 30, "map")] + MOTORING)
    with pytest.raises(PipelineError, match="triangulation"):
        build(df, None)


def test_all_points_at_one_speed():
    df = _rows([(2000, t, 0.01 * t, 20, "map") for t in (20.0, 60.0, 100.0, 140.0)]
               + [(2000, 180.0, 2.0, 100, "full_load")] + MOTORING)
    with pytest.raises(PipelineError, match="one speed"):
        build(df, None)


def test_motoring_row_with_fuel_names_the_line():
    df, _ = synthetic_engine(seed=4)
    line = df.index[df["kind"] == "motoring"][3]
    df.loc[line, "fuel_g_per_s"] = 0.3
    with pytest.raises(KitError, match=f"line {line}") as e:
        build(df, None)
    assert e.value.column == "fuel_g_per_s" and e.value.line == line


def test_missing_column_and_unknown_kind():
    df, _ = synthetic_engine(seed=5)
    with pytest.raises(KitError, match="throttle_pct"):
        build(df.drop(columns="throttle_pct"), None)
    bad = df.copy()
    bad.loc[bad.index[0], "kind"] = "firing"
    with pytest.raises(KitError, match="kind"):
        build(bad, None)


def test_no_motoring_rows():
    df, _ = synthetic_engine(seed=6)
    with pytest.raises(PipelineError, match="motoring"):
        build(df.loc[df["kind"] != "motoring"], None)


# ----------------------------------------------------------------------------
# the Malibu kit


def _malibu():
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read

    return load_kit("malibu", ROOT), read


def _malibu_map():
    kit, read = _malibu()
    df, _ = read(kit, "engine_map")
    wot, _ = read(kit, "wot_dyno")
    eng = kit.config.engine
    kit_fuels = kit.config.fuels
    map_lhv = kit_fuels[eng.map_fuel.value].lhv_MJ_per_kg.value
    idle = eng.idle_fuel_g_per_s
    ratio = 0.9656  # BRIEF: the meter read 96.56 % of the bag fuel
    idle_map = fuels.idle_fuel_on_map_basis(idle.value, instrument=idle.instrument,
                                         fuel_lhv_MJ_per_kg=kit_fuels[idle.fuel].lhv_MJ_per_kg.value,
                                         map_fuel_lhv_MJ_per_kg=map_lhv, fuel_meter_ratio=ratio)
    engine = em_build.KitEngine(idle_speed_rpm=eng.idle_speed_rpm.value,
                                idle_fuel_map_g_per_s=idle_map,
                                full_load_throttle_pct=eng.full_load_throttle_pct.value,
                                map_fuel_lhv_MJ_per_kg=map_lhv,
                                vehicle_fuel_lhv_MJ_per_kg=kit_fuels["vehicle"].lhv_MJ_per_kg.value)
    r = em_build.build_engine_map(df, wot, engine, GRID)
    return kit, df, r


def test_malibu_grid_covers_and_has_no_nan():
    """BRIEF: idle about 650 rpm; the grid spans idle to the top mapped speed and motoring to max torque."""
    kit, df, r = _malibu_map()
    eng = kit.config.engine
    ds = r.dataset
    s, t = ds["speed_rpm"].values, ds["torque_Nm"].values
    assert eng.idle_speed_rpm.value == pytest.approx(650, abs=50)
    assert s[0] < eng.idle_speed_rpm.value and s[-1] >= df["speed_rpm"].max()
    assert t[0] <= df.loc[df["kind"] == "motoring", "torque_Nm"].min()
    assert t[-1] >= ds["max_torque_Nm"].max()
    assert not np.isnan(ds["fuel_g_per_s"].values).any()
    f = ds["fuel_g_per_s"].values
    assert np.all(f[t[None, :] <= ds["motoring_torque_Nm"].values[:, None]] == 0.0)


def test_malibu_key_numbers_match_brief():
    """BRIEF: rated 259 Nm and 147 kW; peak brake efficiency about 36-37 %, min BSFC about 235-240 g/kWh on E10
    (tolerances: 2 % on torque, 3 % on power, the BRIEF's band widened by 1 point / 5 g/kWh for 'about')."""
    kit, df, r = _malibu_map()
    kit_fuels = kit.config.fuels
    firing = df.loc[df["kind"] != "motoring", "speed_rpm"]
    k = em_build.key_numbers(r.dataset, fuel_lhv_MJ_per_kg=kit_fuels["vehicle"].lhv_MJ_per_kg.value,
                       map_fuel_lhv_MJ_per_kg=kit_fuels[kit.config.engine.map_fuel.value].lhv_MJ_per_kg.value,
                       max_torque=r.max_torque, firing_speed_range_rpm=(firing.min(), firing.max()))
    assert k["peak_torque_Nm"] == pytest.approx(259.0, rel=0.02)
    assert k["peak_power_kW"] == pytest.approx(147.0, rel=0.03)
    assert 0.35 <= k["peak_efficiency"] <= 0.38
    assert 230.0 <= k["min_bsfc_map_fuel_g_per_kWh"] <= 245.0


# ----------------------------------------------------------------------------
# gridding methods (GRIDDING_METHODS)


@settings(max_examples=10, deadline=None)
@given(a=st.floats(0.1, 5.0), b=st.floats(-1e-4, 1e-3), c=st.floats(0.0, 0.05), seed=st.integers(0, 10_000))
def test_clough_tocher_reproduces_planes(a, b, c, seed):
    """Invariant: a cubic Clough-Tocher patch reproduces a plane, to the tolerance of scipy's iterative
    vertex-gradient estimate (tol 1e-6)."""
    rng = np.random.default_rng(seed)
    s = np.r_[rng.uniform(1000, 5000, 30), 1000, 1000, 5000, 5000]
    t = np.r_[rng.uniform(-50, 250, 30), -50, 250, -50, 250]
    sx, tx = np.arange(1000.0, 5001.0, 250.0), np.arange(-50.0, 251.0, 25.0)
    grid = gridding.clough_tocher_fuel_grid(s, t, a + b * s + c * t, sx, tx)
    np.testing.assert_allclose(grid, a + b * sx[:, None] + c * tx[None, :], rtol=1e-6, atol=1e-6)


def test_clough_tocher_is_exact_at_points_and_smoother_than_linear():
    """Analytical: on a smooth quadratic surface sampled on a jittered lattice, both methods return the
    points' own values at coinciding nodes, and the C1 cubic patches sit closer to the surface between
    points than the linear triangles (a quadratic is not piecewise linear)."""
    def f(s, t):
        return 1.0 + (s / 2000.0) ** 2 + (t / 150.0) ** 2 + 0.5 * (s / 2000.0) * (t / 150.0)

    rng = np.random.default_rng(7)
    ss, tt = np.meshgrid(np.arange(1000.0, 5001.0, 500.0), np.arange(0.0, 201.0, 50.0), indexing="ij")
    s = ss.ravel() + np.where((ss.ravel() > 1000) & (ss.ravel() < 5000), rng.uniform(-100, 100, ss.size), 0)
    t = tt.ravel() + np.where((tt.ravel() > 0) & (tt.ravel() < 200), rng.uniform(-10, 10, tt.size), 0)
    sx, tx = np.arange(1000.0, 5001.0, 100.0), np.arange(0.0, 201.0, 5.0)
    truth = f(sx[:, None], tx[None, :])
    lin = gridding.GRIDDING_METHODS["delaunay_linear"](s, t, f(s, t), sx, tx)
    ct = gridding.GRIDDING_METHODS["clough_tocher"](s, t, f(s, t), sx, tx)
    for grid in (lin, ct):  # the corners are points and grid nodes
        for i, j in ((0, 0), (0, -1), (-1, 0), (-1, -1)):
            assert grid[i, j] == pytest.approx(truth[i, j], rel=1e-12)
    err_lin, err_ct = np.abs(lin - truth).max(), np.abs(ct - truth).max()
    assert err_ct < 0.5 * err_lin, f"Clough-Tocher max error {err_ct:.4g}, linear {err_lin:.4g}"


def _quadratic_q(s, t):
    """An analytic fuel per revolution [g]: convex in torque and curved in speed (a hand-made truth)."""
    return 0.004 + 0.06e-3 * t + 0.08e-6 * t**2 + 0.3e-3 * (s / 3000.0 - 1.0) ** 2


def _jittered_lattice(seed=3):
    rng = np.random.default_rng(seed)
    ss, tt = np.meshgrid(np.arange(1000.0, 5001.0, 500.0), np.arange(0.0, 201.0, 40.0), indexing="ij")
    s = ss.ravel() + np.where((ss.ravel() > 1000) & (ss.ravel() < 5000), rng.uniform(-80, 80, ss.size), 0)
    t = tt.ravel() + np.where((tt.ravel() > 0) & (tt.ravel() < 200), rng.uniform(-8, 8, tt.size), 0)
    return s, t, np.arange(1000.0, 5001.0, 50.0), np.arange(0.0, 201.0, 5.0)


def test_surface_residual_carries_the_surface_between_points():
    """Analytic: points of a surface that is convex in torque and curved in speed, with that surface as the
    loose fit. The residuals are zero, so the grid is the surface at every node, between points too (to
    rounding); the linear triangles read high between points of a convex surface (chords lie above it)."""
    s, t, sx, tx = _jittered_lattice()
    truth = _quadratic_q(sx[:, None], tx[None, :])
    grid = gridding.surface_residual_fuel_grid(s, t, _quadratic_q(s, t), sx, tx, surface=_quadratic_q)
    np.testing.assert_allclose(grid, truth, rtol=1e-12, atol=1e-15)
    lin = gridding.delaunay_fuel_grid(s, t, _quadratic_q(s, t), sx, tx)
    assert (lin - truth).min() > -1e-15 and (lin - truth).max() > 1e-5  # never below, visibly above


def test_surface_residual_is_exact_at_the_points_whatever_the_surface():
    """Invariant: with a surface that does not fit (a plane) and point values on no surface (the analytic one
    times a bump), the grid returns each point's own value at its node (the jittered lattice is put on the
    grid's 50 rpm x 5 Nm nodes here)."""
    s, t, sx, tx = _jittered_lattice()
    s, t = 50.0 * np.round(s / 50.0), 5.0 * np.round(t / 5.0)
    f = _quadratic_q(s, t) * (1.0 + 0.05 * np.sin(s / 700.0) * np.cos(t / 50.0))

    def plane(a, b):
        return 0.004 + 0.07e-3 * np.asarray(b, float) + 0.0 * np.asarray(a, float)

    grid = gridding.surface_residual_fuel_grid(s, t, f, sx, tx, surface=plane)
    i = np.round((s - sx[0]) / 50.0).astype(int)
    j = np.round((t - tx[0]) / 5.0).astype(int)
    np.testing.assert_allclose(grid[i, j], f, rtol=1e-12)


def test_willans_linear_reproduces_a_willans_plane():
    """Analytic: fuel power linear in speed and brake power, m = a + b n + c T n (a Willans line whose
    friction part grows with speed). Interpolated in (speed, brake power), the method returns it at every
    node; the plain triangles in (speed, torque) do not (m / n is not linear in n, T)."""
    s, t, sx, tx = _jittered_lattice()

    def fuel_per_rev(n, tq):
        n = np.asarray(n, float)
        return (0.02 + 1e-5 * n + 2.5e-5 * np.asarray(tq, float) * n) / (n / 60.0)

    truth = fuel_per_rev(sx[:, None], tx[None, :])
    grid = gridding.willans_fuel_grid(s, t, fuel_per_rev(s, t), sx, tx)
    np.testing.assert_allclose(grid, truth, rtol=1e-9)
    lin = gridding.delaunay_fuel_grid(s, t, fuel_per_rev(s, t), sx, tx)
    assert np.abs(lin / truth - 1).max() > 1e-4


@pytest.mark.parametrize("method", ["clough_tocher", "surface_residual", "willans_linear", "willans_residual"])
def test_build_with_the_new_methods_keeps_the_map_invariants(synth, method):
    """Each other method through the whole build: no NaN, fuel >= 0, zero at or below motoring, the same grid
    and curves as the default, exact at the measured points that lie on nodes and at the idle point
    (the synthetic engine's points are on 50 rpm x 5 Nm nodes), and a map that differs from the study's."""
    df, wot, _ = synth
    default = build(df, wot, gridding_method="delaunay_linear")
    r = build(df, wot, gridding_method=method)
    ds, d0 = r.dataset, default.dataset
    f = ds["fuel_g_per_s"].values
    assert not np.isnan(f).any() and np.all(f >= 0)
    assert np.all(f[ds["torque_Nm"].values[None, :] <= ds["motoring_torque_Nm"].values[:, None]] == 0)
    for name in ("speed_rpm", "torque_Nm", "max_torque_Nm", "motoring_torque_Nm"):
        np.testing.assert_array_equal(ds[name].values, d0[name].values)
    pts = df.loc[df["kind"] == "map"]
    got = ds["fuel_g_per_s"].sel(speed_rpm=xr_index(pts["speed_rpm"]), torque_Nm=xr_index(pts["torque_Nm"]))
    np.testing.assert_allclose(got.values, fuels.convert_fuel_by_energy(pts["fuel_g_per_s"].to_numpy(), LHV_MAP,
                                                                      LHV_VEH), rtol=1e-9)
    idle_vehicle = fuels.convert_fuel_by_energy(float(truth_fuel_g_per_s(IDLE_RPM, 0.0)), LHV_MAP, LHV_VEH)
    assert ds["fuel_g_per_s"].sel(speed_rpm=IDLE_RPM, torque_Nm=0.0).item() == pytest.approx(idle_vehicle,
                                                                                             rel=1e-9)
    assert not np.array_equal(f, d0["fuel_g_per_s"].values)


def test_willans_surface_is_zero_on_motoring_and_recovers_a_willans_engine():
    """Analytic: fuel per revolution q = (T - T_mot(n)) (a + b n + c (T - T_mot)) with T_mot(n) = -10 - 0.004 n
    is a degree-1 Willans surface: the fit returns it everywhere (to rounding), and zero on the motoring curve."""
    def tmot(n):
        return -10.0 - 0.004 * np.asarray(n, float)

    def q(n, t):
        d = np.asarray(t, float) - tmot(n)
        return d * (2e-4 + 1e-8 * np.asarray(n, float) - 1e-7 * d)

    rng = np.random.default_rng(5)
    n = rng.uniform(1000, 5000, 60)
    t = rng.uniform(5, 200, 60)
    surface, used = surfaces.fit_willans_surface(n, t, q(n, t) * n / 60.0, tmot, 1)
    assert used == 1
    nn, tt = np.meshgrid(np.linspace(700, 6000, 12), np.linspace(0, 250, 11), indexing="ij")
    np.testing.assert_allclose(surface(nn, tt), q(nn, tt) * nn / 60.0, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(surface(nn[:, 0], tmot(nn[:, 0])), 0.0, atol=1e-15)


def test_willans_residual_follows_the_willans_bend_below_the_lowest_mapped_load():
    """Synthetic truth (this module's engine, no noise): between the motoring curve and the lowest mapped
    load (10 Nm here), where fuel per revolution is concave (the light-load efficiency loss), the plain
    triangles read low; the Willans residual method reads closer to the truth there (mean error; when
    written -0.91 % against -0.22 %)."""
    df, wot = synthetic_engine(seed=2, noise=0.0)
    lin, wr = build(df, wot, gridding_method="delaunay_linear"), build(df, wot, gridding_method="willans_residual")
    n = np.repeat(np.arange(1100.0, 5901.0, 100.0), 4)
    t = np.tile([0.0, 2.5, 5.0, 7.5], n.size // 4)
    truth = truth_fuel_g_per_s(n, t)
    err_lin = lookup(lin.dataset, n, t) * LHV_VEH / LHV_MAP / truth - 1
    err_wr = lookup(wr.dataset, n, t) * LHV_VEH / LHV_MAP / truth - 1
    assert err_lin.mean() < 0
    assert abs(err_wr.mean()) < abs(err_lin.mean())


def test_surface_residual_beats_linear_between_points_of_the_synthetic_engine():
    """Synthetic truth (this module's engine, no noise): between measured points (random interior points, no
    two on a measured speed line) the residual method's error against the built truth has a smaller mean
    bias than the linear triangles' (the planes read high between points on this engine: mean +0.12 %
    against +0.04 % for the residual method when written)."""
    df, wot = synthetic_engine(seed=2, noise=0.0)
    lin, res = build(df, wot, gridding_method="delaunay_linear"), build(df, wot, gridding_method="surface_residual")
    rng = np.random.default_rng(11)
    n = rng.uniform(1100, 5900, 4000)
    t = rng.uniform(20, 0.95 * max_torque_truth_Nm(n))
    truth = truth_fuel_g_per_s(n, t)
    err_lin = lookup(lin.dataset, n, t) * LHV_VEH / LHV_MAP / truth - 1
    err_res = lookup(res.dataset, n, t) * LHV_VEH / LHV_MAP / truth - 1
    assert abs(err_res.mean()) < abs(err_lin.mean())


def test_a_method_that_needs_the_surface_refuses_to_run_without_it(synth):
    """``grid_fuel`` with ``surface_residual`` and no surface stops with a message, not a silent plain grid."""
    _, _, r = synth
    extent = em_build.GridExtent(r.dataset["speed_rpm"].values, r.dataset["torque_Nm"].values,
                           r.dataset["max_torque_Nm"].values, r.dataset["motoring_torque_Nm"].values, [])
    with pytest.raises(ValueError, match="surface_residual.*surface"):
        em_build.grid_fuel(r.points, extent, gridding_method="surface_residual")
    with pytest.raises(ValueError, match="willans_residual.*willans_surface"):
        em_build.grid_fuel(r.points, extent, gridding_method="willans_residual", surfaces={"surface": lambda n, t: n})


def test_unknown_gridding_method_fails_before_any_work(synth):
    df, wot, _ = synth
    with pytest.raises(ValueError, match="unknown gridding method 'spline'.*clough_tocher.*delaunay_linear"):
        build(df, wot, gridding_method="spline")


def test_max_torque_below_the_lowest_full_load_speed_is_the_end_segment_line_and_an_event(synth):
    """Below the lowest full-load speed (to the grid's low end, below idle) max torque is the line
    through the curve's two lowest points (hand calculation from ``r.max_torque``), clipped to
    [half the lowest, the highest] measured max torque, and the provenance has an ``extrapolated``
    event naming those grid speeds and values (issue 13: the launch reads torque there)."""
    _, _, r = synth
    ds = r.dataset
    curve = r.max_torque.sort_values("speed_rpm")
    s0, s1 = curve["speed_rpm"].iloc[:2].to_numpy(float)
    t0, t1 = curve["torque_Nm"].iloc[:2].to_numpy(float)
    speed = ds["speed_rpm"].values
    low = speed < s0
    assert low.sum() >= 2
    expected = np.clip(t0 + (t1 - t0) / (s1 - s0) * (speed[low] - s0),
                       0.5 * curve["torque_Nm"].min(), curve["torque_Nm"].max())
    np.testing.assert_allclose(ds["max_torque_Nm"].values[low], expected, rtol=1e-12)
    ev = [e for e in r.events if e.action == "extrapolated" and e.what.startswith("max torque at")]
    assert len(ev) == 1
    np.testing.assert_allclose(np.asarray(ev[0].data["speed_rpm"])[: low.sum()], speed[low])
    np.testing.assert_allclose(np.asarray(ev[0].data["torque_Nm"])[: low.sum()], expected, rtol=1e-12)
