"""Line pressure per gear: synthetic truth, braked stops, evaluation rule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import KitError
from pipeline.derive.line_pressure import fit_piecewise_linear, line_pressure_bar, line_pressure_fit, pressure_for_gear
from pipeline.workflow.config import DEFAULTS

ROOT = Path(__file__).resolve().parent.parent
N_BREAKPOINTS = DEFAULTS.driveline.line_pressure_breakpoints  # the workflow's default


def p_true(gear, torque_Nm):
    """Synthetic truth [bar]: per gear flat while coasting (torque < 0), rising with torque, and rising
    faster above 80 Nm; constant 4.2 bar at braked stops."""
    base = {1: 9.0, 2: 7.5, 3: 7.0, 4: 5.5, 5: 8.0}[gear]
    slope = {1: 0.020, 2: 0.015, 3: 0.012, 4: 0.005, 5: 0.030}[gear]
    t = np.asarray(torque_Nm, float)
    return base + slope * np.clip(t, 0, None) + 0.02 * np.clip(t - 80.0, 0, None)


def _log(seed=3, drop_gear=None):
    rng = np.random.default_rng(seed)
    rows = []
    t0 = 0.0
    for g in (1, 2, 3, 4, 5):
        if g == drop_gear:
            continue
        n = 3000
        # clustered like a cycle log: coasting near -30 Nm, cruise near 40 Nm, and acceleration
        torque = np.concatenate([rng.normal(-30, 3, n // 3), rng.normal(40, 8, n // 3),
                                 rng.uniform(60, 200, n - 2 * (n // 3))])
        p = p_true(g, torque) + rng.normal(0, 0.15, n)
        rows.append(pd.DataFrame({"time_s": t0 + np.arange(n) * 0.1, "gear": g, "engine_torque_Nm": torque,
                                  "line_pressure_bar": p, "brake": 0}))
        t0 += n * 0.1
    n = 500
    rows.append(pd.DataFrame({"time_s": t0 + np.arange(n) * 0.1, "gear": 1,
                              "engine_torque_Nm": np.abs(rng.normal(20, 2, n)),
                              "line_pressure_bar": 4.2 + rng.normal(0, 0.1, n), "brake": 1}))
    # braking to a stop in 1st: the engine is back-driven, the pressure follows the gear's law
    torque = rng.normal(-30, 3, n)
    rows.append(pd.DataFrame({"time_s": t0 + n * 0.1 + np.arange(n) * 0.1, "gear": 1, "engine_torque_Nm": torque,
                              "line_pressure_bar": p_true(1, torque) + rng.normal(0, 0.15, n), "brake": 1}))
    df = pd.concat(rows, ignore_index=True)
    df.index = np.arange(2, len(df) + 2)
    return df


def test_fit_within_0p3_bar_of_synthetic_truth():
    """Synthetic truth: within 0.3 bar at every logged torque (between the log's clusters the truth is not
    observed, so it is not judged there); also with more breakpoints than the data can carry."""
    df = _log()
    for n_bp in (8, 12, 20):
        part, events = line_pressure_fit(df, n_gears=5, n_breakpoints=n_bp)
        lp = part["line_pressure"]
        for g in range(1, 6):
            stop = (df.gear == 1) & (df.brake == 1) & (df.engine_torque_Nm >= 0)
            t = df.loc[(df.gear == g) & ~stop, "engine_torque_Nm"].to_numpy()
            err = np.abs(pressure_for_gear(lp, g, t) - p_true(g, t))
            assert err.max() < 0.3, (n_bp, g, err.max())
    # braked stops are their own value, not dragging gear 1's curve down
    assert lp["brake_at_stop_bar"] == pytest.approx(4.2, abs=0.05)
    assert abs(pressure_for_gear(lp, 1, 20.0) - p_true(1, 20.0)) < 0.3
    assert any(e.action == "dropped" and "brake" in e.reason for e in events)


def test_constant_beyond_ends():
    """The stored curve is constant beyond its breakpoints (hand check on two knots)."""
    assert line_pressure_bar(-100.0, [0.0, 100.0], [5.0, 10.0]) == 5.0
    assert line_pressure_bar(50.0, [0.0, 100.0], [5.0, 10.0]) == 7.5
    assert line_pressure_bar(500.0, [0.0, 100.0], [5.0, 10.0]) == 10.0


def test_fit_exact_on_piecewise_linear_data():
    """Analytical: data lying exactly on a line are fitted exactly."""
    x = np.linspace(0, 100, 50)
    kx, ky = fit_piecewise_linear(x, 3.0 + 0.05 * x, 4)
    np.testing.assert_allclose(np.interp(x, kx, ky), 3.0 + 0.05 * x, atol=1e-9)


def test_missing_gear_estimated_from_all_gears():
    part, events = line_pressure_fit(_log(drop_gear=4), n_gears=5, n_breakpoints=N_BREAKPOINTS)
    assert "4" in part["line_pressure"]
    assert any(e.action == "estimated" and "gear 4" in e.what for e in events)


def test_bad_gear_names_line():
    df = _log()
    df.loc[7, "gear"] = 9
    with pytest.raises(KitError, match="line 7.*gear"):
        line_pressure_fit(df, n_gears=5, n_breakpoints=N_BREAKPOINTS)


def test_malibu_brief_pattern():
    """BRIEF: low at a braked stop; low in 4th and 6th, high in 5th under load."""
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read

    kit = load_kit("malibu", root=ROOT)
    df, _ = read(kit, "line_pressure")
    lp = line_pressure_fit(df, kit.config.transmission.n_gears, n_breakpoints=N_BREAKPOINTS)[0]["line_pressure"]
    assert lp["brake_at_stop_bar"] < pressure_for_gear(lp, 1, 50.0)
    assert pressure_for_gear(lp, 5, 150.0) > pressure_for_gear(lp, 4, 150.0)
    assert pressure_for_gear(lp, 5, 150.0) > pressure_for_gear(lp, 6, 150.0)
