"""Shift table, accessories, fuel meter and tire: the small vehicle inputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.derive.accessories import accessory_part, engine_accessory_load_W, mean_electrical_power_W
from pipeline.errors import KitError, PipelineError
from pipeline.derive.fuel_meter import fuel_meter_part, fuel_meter_ratio
from pipeline.derive.shifts import isotonic_increasing, shift_table
from pipeline.derive.tire import parse_tire_size, rolling_radius_m, unloaded_radius_m

ROOT = Path(__file__).resolve().parent.parent
MALIBU = ROOT / "raw" / "epa" / "malibu" / "vehicle.yaml"


def _lines(df):
    df.index = np.arange(2, len(df) + 2)
    return df


# --- fuel meter -------------------------------------------------------------

def test_fuel_meter_ratio_recovers_synthetic_truth():
    """Synthetic truth: meter = 0.9656 × bag plus ±0.2 g noise → ratio 0.9656 within 1e-3."""
    rng = np.random.default_rng(1)
    bag = rng.uniform(300, 1500, 40)
    meter = 0.9656 * bag + rng.normal(0, 0.2, bag.size)
    ratio, r2 = fuel_meter_ratio(bag, meter)
    assert ratio == pytest.approx(0.9656, abs=1e-3)
    assert 0.999 < r2 <= 1.0


def test_fuel_meter_hand_calculation():
    """Hand calc: bag (1, 2), meter (1, 3): r = (1+6)/(1+4) = 1.4; residuals -0.4, 0.2;
    SS_res 0.2, SS_tot 2 → R² = 0.9."""
    ratio, r2 = fuel_meter_ratio([1.0, 2.0], [1.0, 3.0])
    assert ratio == pytest.approx(1.4)
    assert r2 == pytest.approx(0.9)


def test_fuel_meter_bad_input_names_line():
    df = _lines(pd.DataFrame({"bag_fuel_g": [100.0, -1.0, 50.0], "meter_fuel_g": [97.0, 1.0, 48.0]}))
    with pytest.raises(KitError, match="line 3.*bag_fuel_g"):
        fuel_meter_part(df)
    with pytest.raises(PipelineError):
        fuel_meter_ratio([100.0], [97.0])


# --- accessories ------------------------------------------------------------

def _acc_df():
    """Two tests: A 100 s at 14 V × 30 A = 420 W; B 300 s at 14 V, current ramp 30→50 A
    (mean 40 A, 560 W). Time-weighted mean = (420·100 + 560·300)/400 = 525 W."""
    ta = np.arange(0, 101, 1.0)
    tb = np.arange(0, 301, 1.0)
    a = pd.DataFrame({"test_id": "A", "test_weight": "emissions", "cycle": "udds", "time_s": ta,
                      "voltage_V": 14.0, "current_A": 30.0})
    b = pd.DataFrame({"test_id": "B", "test_weight": "emissions", "cycle": "hwfet", "time_s": tb,
                      "voltage_V": 14.0, "current_A": 30.0 + 20.0 * tb / 300.0})
    c = pd.DataFrame({"test_id": "C", "test_weight": "other", "cycle": "udds", "time_s": ta,
                      "voltage_V": 14.0, "current_A": 90.0})
    return _lines(pd.concat([a, b, c], ignore_index=True))


def test_accessory_mean_is_time_weighted():
    part, per_test = accessory_part(_acc_df(), "emissions", 0.66, 50.0)
    acc = part["accessories"]
    assert acc["electrical_W"] == pytest.approx(525.0, rel=0.01)
    assert [p["test_id"] for p in per_test] == ["A", "B"]
    # hand calc: 525/0.66 + 50 = 845.45 W
    assert acc["engine_load_W"] == pytest.approx(525.0 / 0.66 + 50.0, rel=0.01)


def test_accessory_mean_noisy_synthetic_within_1pct():
    """Synthetic truth: 491 W mean power (BRIEF figure) with ripple and recharge at start."""
    rng = np.random.default_rng(2)
    rows = []
    for k, dur in enumerate([1369, 765, 600, 1435]):
        t = np.arange(0.0, dur + 0.1, 0.1)
        v = 14.2 + rng.normal(0, 0.05, t.size)
        extra = 300.0 * np.exp(-t / 120.0)
        extra -= extra.mean()  # zero-mean recharge shape: mean stays 491 W
        p = 491.0 + extra + rng.normal(0, 20, t.size)
        rows.append(pd.DataFrame({"test_id": f"t{k}", "test_weight": "emissions", "cycle": "x",
                                  "time_s": t, "voltage_V": v, "current_A": p / v}))
    w, _ = mean_electrical_power_W(_lines(pd.concat(rows, ignore_index=True)))
    assert w == pytest.approx(491.0, rel=0.01)


def test_engine_accessory_load_brief_numbers():
    """BRIEF: 491 W electrical, alternator 66 %, 50 W mechanical → 491/0.66 + 50 = 793.94 W."""
    assert engine_accessory_load_W(491.0, 0.66, 50.0) == pytest.approx(793.94, abs=0.01)


def test_accessory_errors():
    df = _acc_df()
    with pytest.raises(PipelineError, match="nosuch"):
        accessory_part(df, "nosuch", 0.66, 50.0)
    bad = df.copy()
    bad.loc[5, "time_s"] = 0.0
    with pytest.raises(KitError, match="line 5"):
        mean_electrical_power_W(bad.loc[bad["test_id"] == "A"])


# --- tire -------------------------------------------------------------------

def test_tire_radius_hand_calculation():
    """Hand calc 215/60R16: 16·0.0254/2 + 0.215·0.60 = 0.2032 + 0.129 = 0.3322 m; × 0.98 = 0.325556 m."""
    assert parse_tire_size("215/60R16") == (215.0, 60.0, 16.0)
    assert parse_tire_size("P215/60 ZR16") == (215.0, 60.0, 16.0)
    assert unloaded_radius_m(215, 60, 16) == pytest.approx(0.3322)
    assert rolling_radius_m("215/60R16", factor=0.98) == pytest.approx(0.325556)
    assert rolling_radius_m("215/60R16", given_m=0.33, factor=0.98) == 0.33


def test_tire_bad_size():
    with pytest.raises(KitError, match="tire.size"):
        rolling_radius_m("two-fifteen", factor=0.98)


# --- shifts -----------------------------------------------------------------

def test_isotonic_hand_example():
    """Hand calc: [1, 3, 2, 4] → the violating pair (3, 2) pools to 2.5."""
    np.testing.assert_allclose(isotonic_increasing([1, 3, 2, 4]), [1, 2.5, 2.5, 4])


def _shift_df():
    rows = []
    for g in (1, 2, 3):  # a synthetic 4-speed: up speeds rise with pedal and gear
        for p in (0, 25, 50, 75, 100):
            rows.append((p, "up", g, g + 1, 10.0 * g + 0.2 * p))
            rows.append((p, "down", g + 1, g, 10.0 * g - 4.0 + 0.1 * p))
    rows.append((50, "down", 4, 2, 20.0))  # a skip shift
    df = pd.DataFrame(rows, columns=["pedal_pct", "direction", "from_gear", "to_gear", "vehicle_speed_mph"])
    return _lines(df)


def test_shift_table_synthetic_truth_and_monotone():
    df = _shift_df()
    # break monotonicity at one point: 2→3 upshift at 50 % below its 25 % neighbour
    i = df.index[(df.direction == "up") & (df.from_gear == 2) & (df.pedal_pct == 50)][0]
    df.loc[i, "vehicle_speed_mph"] = 24.0  # truth 30; neighbours 25 (25 %), 35 (75 %)
    table, events = shift_table(df, n_gears=4)
    assert sorted(table["up"]) == ["1", "2", "3"] and sorted(table["down"]) == ["2", "3", "4"]
    np.testing.assert_allclose(table["up"]["1"]["vehicle_speed_mph"], [10, 15, 20, 25, 30])
    np.testing.assert_allclose(table["down"]["4"]["vehicle_speed_mph"], [26, 28.5, 31, 33.5, 36])
    s = np.array(table["up"]["2"]["vehicle_speed_mph"])
    assert np.all(np.diff(s) >= 0)
    # pooled value: (25 + 24)/2 = 24.5 for 25 % and 50 %
    np.testing.assert_allclose(s, [20, 24.5, 24.5, 35, 40])
    actions = sorted(e.action for e in events)
    assert actions == ["dropped", "replaced"]


def test_shift_table_bad_gear():
    df = _shift_df()
    df.loc[df.index[0], "to_gear"] = 7
    with pytest.raises(KitError, match="line 2.*to_gear"):
        shift_table(df, n_gears=4)


# --- the Malibu kit ---------------------------------------------------------

def test_malibu_fuel_meter_and_accessories_brief():
    """BRIEF: meter reads 96.56 % of bag fuel (R² 0.9999); electrical load 491 W."""
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read

    kit = load_kit("malibu", root=ROOT)
    df, meta = read(kit, "fuel_meter")
    part = fuel_meter_part(df, file=str(meta["file"]))
    assert part["fuel_meter_ratio"] == pytest.approx(0.9656, abs=5e-4)
    assert part["fuel_meter_r2"] == pytest.approx(0.9999, abs=1e-4)
    acc_df, meta = read(kit, "accessory_load")
    a = kit.config.accessories
    acc, _ = accessory_part(acc_df, a.electrical_load_from.value, a.alternator_efficiency.value, a.mechanical_W.value)
    assert acc["accessories"]["electrical_W"] == pytest.approx(491.0, rel=0.01)
