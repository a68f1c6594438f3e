"""Tests of pipeline.derive.inertia: spin-down fit and converter inertia estimate."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

from pipeline.derive import inertia as inr
from pipeline.errors import KitError, PipelineError

ROOT = Path(__file__).resolve().parent.parent
RPM = 2 * math.pi / 60


def drag_Nm(w_radps):
    """Synthetic friction of an unfired engine: 8 Nm + viscous + windage terms."""
    return -(8.0 + 0.02 * w_radps + 4e-5 * w_radps**2)


def synthetic_spindown(j_kgm2=0.2, n0_rpm=2600.0, dt_s=0.05, seed=0, hold_s=1.0, speed_noise_rpm=2.0,
                       torque_noise_Nm=0.5):
    """A spin-down whose truth is known: held at governed speed for ``hold_s`` (CAN torque ~0), then
    J dw/dt = drag(w) integrated to 30 rpm, sampled every ``dt_s`` with noise on speed and torque."""
    sol = solve_ivp(lambda t, w: [drag_Nm(w[0]) / j_kgm2], (0, 60), [n0_rpm * RPM], rtol=1e-10, atol=1e-10,
                    dense_output=True, events=lambda t, w: w[0] - 30 * RPM)
    t_end = sol.t_events[0][0]
    tt = np.arange(0, t_end, dt_s)
    w = sol.sol(tt)[0]
    rng = np.random.default_rng(seed)
    t_hold = np.arange(-hold_s, 0, dt_s)
    time = np.r_[t_hold, tt] + hold_s
    speed = np.r_[np.full(len(t_hold), n0_rpm - 0.5), w / RPM] + speed_noise_rpm * rng.standard_normal(len(time))
    torque = np.r_[np.zeros(len(t_hold)), drag_Nm(w)] + torque_noise_Nm * rng.standard_normal(len(time))
    return time, speed, torque


def test_converter_inertia_reproduces_brief():
    """BRIEF: 12.568 kg, 0.273 m -> 0.0585 kg m2; with k = 0.25: 12.568 * 0.1365^2 / 4 = 0.058542."""
    j = inr.converter_inertia_kgm2(12.568, 0.273, k=0.25)
    assert j == pytest.approx(12.568 * 0.1365**2 * 0.25, rel=1e-12)
    assert j == pytest.approx(0.0585, rel=0.002)
    assert inr.converter_inertia_kgm2(12.568, 0.273, k=0.5) == pytest.approx(2 * j)


def test_split_and_engine_alone_reproduce_brief():
    """BRIEF: split 2/3 impeller, 1/3 turbine; engine alone 0.2 - 2/3 * 0.0585 = 0.161 kg m2."""
    e = inr.inertia_entries(0.2, 0.0585, 2 / 3)
    assert e["tc_impeller_kgm2"] == pytest.approx(0.039, rel=1e-9)
    assert e["tc_turbine_kgm2"] == pytest.approx(0.0195, rel=1e-9)
    assert e["engine_kgm2"] == pytest.approx(0.161, abs=0.0005)
    assert e["tc_impeller_kgm2"] + e["tc_turbine_kgm2"] == pytest.approx(e["tc_total_kgm2"])
    assert set(e) == {"total_kgm2", "engine_kgm2", "tc_total_kgm2", "tc_impeller_kgm2", "tc_turbine_kgm2"}


def test_simulate_constant_torque_is_linear():
    """Analytical: J = 0.2, T = -10 Nm -> dw/dt = -50 rad/s^2, so after 2 s the speed fell 100 rad/s."""
    t = np.linspace(0, 2, 21)
    n = inr.simulate_spindown(t, np.full_like(t, -10.0), 0.2, 3000.0)
    np.testing.assert_allclose(n, 3000.0 - 50.0 * t / RPM, rtol=1e-12)


@pytest.mark.parametrize("j_true", [0.2, 0.08, 0.6])
def test_fit_recovers_synthetic_inertia_within_3pct(j_true):
    t, n, q = synthetic_spindown(j_kgm2=j_true, seed=int(j_true * 100))
    fit = inr.fit_spindown_inertia(t, n, q, end_speed_rpm=500.0)
    assert fit.inertia_kgm2 == pytest.approx(j_true, rel=0.03)
    assert n[fit.end_index] >= 500.0 > n[fit.end_index + 1]
    assert fit.rms_error_rpm < 30.0


def test_fit_ignores_what_comes_after_500_rpm():
    """Garbage below 500 rpm (the CAN torque drops out near stall) does not move the fit."""
    t, n, q = synthetic_spindown(seed=3)
    clean = inr.fit_spindown_inertia(t, n, q).inertia_kgm2
    q2 = q.copy()
    q2[n < 450] = 0.0
    assert inr.fit_spindown_inertia(t, n, q2).inertia_kgm2 == pytest.approx(clean, rel=1e-12)


def test_never_reaches_500_rpm():
    t, n, q = synthetic_spindown()
    keep = n > 700
    with pytest.raises(PipelineError, match="never falls below 500 rpm"):
        inr.fit_spindown_inertia(t[keep], n[keep], q[keep])


def test_torque_that_does_not_decelerate():
    t, n, q = synthetic_spindown()
    with pytest.raises(PipelineError, match="does not decelerate"):
        inr.fit_spindown_inertia(t, n, -q)


def test_check_spindown_names_the_line():
    df = pd.DataFrame({"time_s": [0.0, 0.1, 0.1, 0.3], "speed_rpm": [2000.0, 1900, 1800, 1700],
                       "torque_Nm": [-20.0, -20, -20, -20]}, index=pd.RangeIndex(2, 6))
    with pytest.raises(KitError, match="line 4"):
        inr.check_spindown(df)
    with pytest.raises(KitError, match="speed_rpm"):
        inr.check_spindown(df.drop(columns="speed_rpm"))


def test_malibu_inertias_match_brief():
    """BRIEF: 0.2 kg m2 total, converter 0.0585 kg m2, engine alone about 0.161 kg m2."""
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read

    kit = load_kit("malibu", ROOT)
    df, _ = read(kit, "engine_spindown")
    fit = inr.fit_spindown_inertia(df["time_s"], df["speed_rpm"], df["torque_Nm"])
    tc = kit.config.torque_converter
    e = inr.inertia_entries(fit.inertia_kgm2, inr.converter_inertia_kgm2(tc.mass_kg.value, tc.diameter_m.value, tc.inertia_k.value),
                            tc.impeller_share.value)
    assert e["total_kgm2"] == pytest.approx(0.2, rel=0.03)
    assert e["tc_total_kgm2"] == pytest.approx(0.0585, rel=0.002)
    assert e["engine_kgm2"] == pytest.approx(0.161, rel=0.03)
