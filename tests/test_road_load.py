"""Road-load offsets from a coastdown in drive: analytical, synthetic truth, the Malibu kit."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

from pipeline.errors import KitError, PipelineError
from pipeline.derive.road_load import (
    fit_coastdown_offsets,
    road_load_force_N,
    road_load_part,
    simulate_coastdown,
    wheel_spin_force_N,
)
from pipeline.units import LB_TO_KG, MPH_TO_MPS
from pipeline.workflow.config import DEFAULTS
from simulate.params import SimulationParameters

ROOT = Path(__file__).resolve().parent.parent
RATIOS = [3.5, 2.0, 1.3, 1.0, 0.8]
FD = 3.2
R = 0.31
TARGET = (150.0, 2.0, 0.42)
MASS_FACTOR = SimulationParameters().dynamic_mass_factor  # the kit's default (the study's 1.015)
DA, DB = 2.5, 0.75  # the offsets the synthetic coastdown hides


def spin_Nm(g, n_in):
    """Synthetic spin loss at the input [Nm], per gear, rising with speed."""
    return 2.0 + 0.2 * np.asarray(g) + 1.1 * np.asarray(n_in, float) / 1000.0


def gear_at(v_mps):
    """Synthetic downshift schedule while coasting: 5th above 20 m/s ... 1st below 4 m/s."""
    return 1 + np.searchsorted([4.0, 8.0, 13.0, 20.0], np.asarray(v_mps, float), side="right")


def spin_force(v, g):
    return wheel_spin_force_N(v, g, spin_Nm, RATIOS, FD, R)


@functools.lru_cache(maxsize=8)
def _solution(mass_kg):
    """Integrate m dv/dt = -[(A-dA) + (B-dB) v + C v² + F_spin(v, gear(v))] from 80 mph to 10 mph with
    scipy's RK45 (independent of the code under test)."""
    a, b, c = TARGET

    def rhs(_, y):
        v = y[0]
        return [-((a - DA) + (b - DB) * v + c * v * v + float(spin_force(np.array([v]), gear_at([v]))[0])) / mass_kg]

    stop = lambda _, y: y[0] - 10 * MPH_TO_MPS  # noqa: E731
    stop.terminal = True
    return solve_ivp(rhs, (0, 400), [80 * MPH_TO_MPS], max_step=0.05, rtol=1e-9, atol=1e-9, events=stop,
                     dense_output=True)


def synthetic_coastdown(mass_kg, dt_s=0.1, noise_mph=0.02, seed=4):
    """The synthetic coastdown sampled every dt_s with speed noise."""
    sol = _solution(mass_kg)
    t = np.arange(0.0, sol.t[-1], dt_s)
    v = sol.sol(t)[0]
    rng = np.random.default_rng(seed)
    return t, v + rng.normal(0, noise_mph * MPH_TO_MPS, t.size), gear_at(v)


def test_a_only_coastdown_is_linear_in_time():
    """Analytical: with only A, m dv/dt = -A, so v = v0 - A t / m (here 30 - 200 t / 1500)."""
    t = np.linspace(0, 100, 201)
    v = simulate_coastdown(t, 30.0, 1500.0, 200.0, 0.0, 0.0)
    np.testing.assert_allclose(v, 30.0 - 200.0 * t / 1500.0, atol=1e-9)


def test_offsets_recovered_from_synthetic_coastdown():
    """Synthetic truth: dA = 2.5 N, dB = 0.75 N/(m/s) within 0.3 N and 0.05 N/(m/s), at 10 Hz and at 1 Hz."""
    mass = 4000 * LB_TO_KG * 1.015
    for dt in (0.1, 1.0):
        t, v, g = synthetic_coastdown(mass, dt_s=dt)
        fit = fit_coastdown_offsets(t, v, g, mass, TARGET, spin_force)
        assert fit["offset_A_N"] == pytest.approx(DA, abs=0.3), dt
        assert fit["offset_B_N_per_mps"] == pytest.approx(DB, abs=0.05), dt


def test_road_load_part_applies_offsets_to_every_weight():
    """The coasted weight gets its own offsets; another weight of the kit takes the same ones;
    adjusted = target - offset with C unchanged."""
    mass = 4000 * LB_TO_KG * 1.015
    t, v, g = synthetic_coastdown(mass)
    df = pd.DataFrame({"time_s": t, "vehicle_speed_mph": v / MPH_TO_MPS, "gear": g, "test_weight": "emissions"})
    df.index = np.arange(2, len(df) + 2)
    weights = {"emissions": (4000.0, TARGET), "fuel_economy": (3625.0, (127.3, 1.863, 0.4069))}
    part, fits, events = road_load_part(df, weights, spin_force, mass_factor=MASS_FACTOR)
    rl = part["road_load"]
    for name in weights:
        e = rl[name]
        assert e["offset_N"][2] == 0.0
        np.testing.assert_allclose(e["adjusted_N"], np.subtract(e["target_N"], e["offset_N"]))
        assert e["offset_N"][0] == pytest.approx(DA, abs=0.3)
    assert rl["fuel_economy"]["etw_lb"] == 3625.0
    assert [ev.action for ev in events] == ["estimated"]
    # the model with the adjusted coefficients reproduces the measured coastdown
    a, b, c = rl["emissions"]["adjusted_N"]
    sim = simulate_coastdown(t, v[0], mass, a, b, c, gear=g, spin_force_N=spin_force)
    assert np.max(np.abs(sim - v)) < 0.1


def test_road_load_force_hand_calculation():
    """Hand calc: 150 + 2·20 + 0.42·400 = 358 N."""
    assert road_load_force_N(20.0, 150.0, 2.0, 0.42) == pytest.approx(358.0)


def test_bad_inputs():
    df = pd.DataFrame({"time_s": [0.0, 1.0], "vehicle_speed_mph": [60.0, 59.0], "gear": [5, 5],
                       "test_weight": ["nosuch", "nosuch"]})
    df.index = [2, 3]
    with pytest.raises(KitError, match="test_weight"):
        road_load_part(df, {"emissions": (4000.0, TARGET)}, spin_force, mass_factor=MASS_FACTOR)
    with pytest.raises(PipelineError):
        fit_coastdown_offsets([0.0, 1.0], [27.0, 26.9], [5, 5], 1800.0, TARGET, spin_force)


def test_malibu_offsets_brief():
    """BRIEF: 2.50 N off A and 0.750 N/(m/s) off B, from the kit's raw files through the whole chain (the
    coasting engine torque from the stand's motoring points, as the rule takes it from engine.nc)."""
    from pipeline.kit.schema import load_kit
    from pipeline.derive.line_pressure import line_pressure_fit
    from pipeline.kit.readers import read
    from pipeline.derive.road_load import coast_spin_force
    from pipeline.derive.tire import rolling_radius_m
    from pipeline.derive.transmission import transmission_tables

    kit = load_kit("malibu", root=ROOT)
    tr = kit.config.transmission
    e, _ = read(kit, "trans_efficiency")
    s, _ = read(kit, "trans_spin_loss")
    lp_df, _ = read(kit, "line_pressure")
    ds, _, _ = transmission_tables(e, s, tr.gear_ratios.value, tr.final_drive_ratio.value,
                                   pressure_range_bar=(lp_df.line_pressure_bar.min(), lp_df.line_pressure_bar.max()),
                                   **DEFAULTS.driveline.transmission_params())
    lp = line_pressure_fit(lp_df, tr.n_gears,
                           n_breakpoints=DEFAULTS.driveline.line_pressure_breakpoints)[0]["line_pressure"]
    tire = kit.config.tire
    r = rolling_radius_m(tire.size.value if tire.size else None,
                         given_m=tire.rolling_radius_m.value if tire.rolling_radius_m else None,
                         factor=DEFAULTS.driveline.rolling_radius_factor)
    em, _ = read(kit, "engine_map")
    mot = em.loc[em["kind"] == "motoring"].sort_values("speed_rpm")
    force, _ = coast_spin_force(ds, lp, tr.gear_ratios.value, tr.final_drive_ratio.value, r,
                                oil_temp_C=SimulationParameters().oil_temp_C,
                                engine_torque_Nm=lambda n: np.interp(n, mot["speed_rpm"], mot["torque_Nm"]))
    coast, _ = read(kit, "coastdown_drive")
    weights = {n: (w.etw_lb.value, w.road_load_SI()) for n, w in kit.config.test_weights.items()}
    part, fits, _ = road_load_part(coast, weights, force, mass_factor=MASS_FACTOR)
    for name in fits:
        off = part["road_load"][name]["offset_N"]
        assert off[0] == pytest.approx(2.50, abs=0.3)
        assert off[1] == pytest.approx(0.750, abs=0.05)


def test_two_runs_at_one_weight():
    """Two coastdowns of one weight (the kit's optional run column, clock not restarted): each run starts its
    own integration, and the offsets are those of the synthetic truth."""
    mass = 4000 * LB_TO_KG * 1.015
    t1, v1, g1 = synthetic_coastdown(mass, seed=5)
    t2, v2, g2 = synthetic_coastdown(mass, seed=6)
    df = pd.DataFrame({"time_s": np.concatenate([t1, t2 + t1[-1] + 30.0]),
                       "vehicle_speed_mph": np.concatenate([v1, v2]) / MPH_TO_MPS,
                       "gear": np.concatenate([g1, g2]), "test_weight": "emissions",
                       "run": np.repeat([1, 2], [t1.size, t2.size])})
    df.index = np.arange(2, len(df) + 2)
    part, fits, _ = road_load_part(df, {"emissions": (4000.0, TARGET)}, spin_force, mass_factor=MASS_FACTOR)
    off = part["road_load"]["emissions"]["offset_N"]
    assert off[0] == pytest.approx(DA, abs=0.3) and off[1] == pytest.approx(DB, abs=0.05)


def test_split_runs_by_run_number_and_clock():
    """Hand check: runs split where the run number changes (clock running on) and where time restarts."""
    from pipeline.derive.road_load import split_runs

    parts = split_runs([0.0, 1.0, 2.0, 3.0, 4.0, 0.0, 1.0], run=[1, 1, 1, 2, 2, 2, 2])
    assert [p.tolist() for p in parts] == [[0, 1, 2], [3, 4], [5, 6]]


def test_a_only_offset_from_linear_coastdown():
    """Analytical: a measured coastdown v = 30 - 150 t / 1500 (a car with only A = 150 N, no driveline drag)
    against targets A = 155 N, B = C = 0 and no modelled spin loss gives dA = 5 N and dB = 0."""
    t = np.arange(0.0, 200.0, 0.5)
    v = 30.0 - 150.0 * t / 1500.0
    fit = fit_coastdown_offsets(t, v, np.ones(t.size, int), 1500.0, (155.0, 0.0, 0.0),
                                lambda s, g: np.zeros(np.shape(s)))
    assert fit["offset_A_N"] == pytest.approx(5.0, abs=1e-6)
    assert fit["offset_B_N_per_mps"] == pytest.approx(0.0, abs=1e-6)
