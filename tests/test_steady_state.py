"""Steady points from continuous stand logs (pipeline.kit.steady_state) against logs whose truth the test built.

Every log here comes from :func:`kitgen.export_logs.stand_log` run on known
steady points (synth8's own stand files, or points a test writes), so the
expected value of each recovered point is the row it was generated from, and
its expected error is the generator's noise over the square root of the
window's sample count. Rejections are provoked by construction (a drift, a
short hold, a noisy hold) and expected with their reason.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from conftest import ROOT
from kitgen.export_logs import Drift, default_noise, stand_log
from pipeline.errors import KitError
from pipeline.kit.steady_state import SteadyCriteria, find_steady_points

SYNTH8 = ROOT / "raw" / "fev" / "synth8"

#: file kind -> (hold, monitor, setpoints), the roles the pipeline gives each stand file
ROLES = {
    "engine_map": (("speed_rpm", "torque_Nm"), ("fuel_g_per_s", "throttle_pct"), ("kind",)),
    "trans_efficiency": (("input_speed_rpm", "input_torque_Nm"),
                         ("output_speed_rpm", "output_torque_Nm", "oil_temp_C", "line_pressure_bar"), ("gear",)),
    "trans_spin_loss": (("input_speed_rpm",), ("loss_torque_Nm", "oil_temp_C", "line_pressure_bar"), ("gear",)),
    "torque_converter": (("input_speed_rpm", "speed_ratio"), ("input_torque_Nm", "output_torque_Nm"), ()),
}


def synth8(kind: str, rows: slice = slice(None)) -> pd.DataFrame:
    return pd.read_csv(SYNTH8 / f"{kind}.csv").iloc[rows].reset_index(drop=True)


def reduce(kind: str, log: pd.DataFrame, criteria: SteadyCriteria = SteadyCriteria()):
    hold, monitor, setpoints = ROLES[kind]
    return find_steady_points(log, hold=hold, monitor=monitor, setpoints=setpoints, criteria=criteria,
                              file=f"{kind}_log.csv")


def z_scores(result, truth: pd.DataFrame, channels) -> np.ndarray:
    """(recovered - truth) / (sigma / sqrt(n)) per accepted point and channel; sigma from the generator's noise.

    A channel the generator leaves noiseless (zero at that point) must come back exact: its z is 0 if it does.
    """
    accepted = [w for w in result.windows if w["status"] == "accepted"]
    z = []
    for (_, row), w in zip(truth.iterrows(), accepted):
        for ch in channels:
            sigma = float(default_noise(ch, np.array([row[ch]]))[0]) / math.sqrt(w["n_samples"])
            err = w["mean"][ch] - row[ch]
            z.append(err / sigma if sigma > 0 else (0.0 if abs(err) < 1e-6 else np.inf))
    return np.array(z)


def assert_recovers(kind: str, truth: pd.DataFrame, result) -> None:
    """Every point back, in order, with its setpoints, each channel within the noise of its mean."""
    hold, monitor, setpoints = ROLES[kind]
    assert len(result.points) == len(truth), [w["reason"] for w in result.windows if w["status"] != "accepted"]
    assert result.points.index.is_unique and result.points.index.is_monotonic_increasing
    for sp in setpoints:
        assert result.points[sp].tolist() == truth[sp].tolist()
    z = z_scores(result, truth, (*hold, *monitor))
    # 4 x (a few hundred) normal deviates: the largest is about 3.5; a bias of half a sigma moves the RMS to 1.1
    assert np.max(np.abs(z)) < 5.0
    assert 0.75 < math.sqrt(np.mean(z**2)) < 1.25
    # 30 s holds: after the ramp, at most 2.5 s of quiet test and 5 s of settling, more than 15 s is left,
    # so every window is the last 15 s of its hold: 150 samples at 10 Hz
    assert {w["n_samples"] for w in result.windows} == {150}


def test_engine_map_points_recovered_from_a_log_of_synth8():
    """synth8's 156 engine-map rows, run as a 10 Hz log, come back as 156 points within the noise."""
    truth = synth8("engine_map")
    result = reduce("engine_map", stand_log(truth, hold=ROLES["engine_map"][0], seed=1))
    assert_recovers("engine_map", truth, result)
    assert list(result.points.columns) == list(truth.columns)


def test_trans_efficiency_points_recovered_with_gear_as_setpoint():
    """120 rows of synth8's gearbox-efficiency stand (gears 1 and 2, two held channels, four monitored)."""
    truth = synth8("trans_efficiency", slice(0, 120))
    assert truth["gear"].nunique() > 1
    result = reduce("trans_efficiency", stand_log(truth, hold=ROLES["trans_efficiency"][0], seed=2))
    assert_recovers("trans_efficiency", truth, result)


def test_spin_loss_points_recovered_with_one_held_channel():
    truth = synth8("trans_spin_loss", slice(0, 60))
    result = reduce("trans_spin_loss", stand_log(truth, hold=ROLES["trans_spin_loss"][0], seed=3))
    assert_recovers("trans_spin_loss", truth, result)


def test_converter_points_recovered_with_speed_ratio_held():
    """All 17 converter rows: held input speed is the same for all, so the speed ratio alone separates them."""
    truth = synth8("torque_converter")
    result = reduce("torque_converter", stand_log(truth, hold=ROLES["torque_converter"][0], seed=4))
    assert_recovers("torque_converter", truth, result)


def test_drifting_point_rejected_with_its_reason():
    """Fuel rising 5 % through point 5's 30 s hold: across the last 15 s it changes 5 % x 15/30 = 2.5 %."""
    truth = synth8("engine_map", slice(0, 12))
    log = stand_log(truth, hold=ROLES["engine_map"][0], drift=Drift(5, "fuel_g_per_s", 0.05), seed=5)
    result = reduce("engine_map", log)
    rejected = [w for w in result.windows if w["status"] == "rejected"]
    assert len(rejected) == 1 and len(result.points) == 11
    reason = rejected[0]["reason"]
    change = float(re.fullmatch(r"drift: fuel_g_per_s changed ([\d.]+) % across the window \(limit 1 %\)",
                                reason).group(1))
    assert 2.0 < change < 3.0
    assert rejected[0]["mean"]["speed_rpm"] == pytest.approx(truth.loc[5, "speed_rpm"], abs=2)
    (event,) = result.events()
    assert event.action == "dropped" and event.reason == reason
    assert f"lines {rejected[0]['first_line']}-{rejected[0]['last_line']}" in event.what


def hold_intervals(n: int, ramp_s: float, hold_s: float) -> list[tuple[float, float]]:
    """[start, end) [s] of each hold of a stand_log: point 0 holds from 0, each later one after its ramp."""
    return [(0.0, hold_s)] + [(hold_s + k * (ramp_s + hold_s) + ramp_s, hold_s + (k + 1) * (ramp_s + hold_s))
                              for k in range(n - 1)]


def test_ramps_yield_no_point():
    """Every candidate window lies inside one of the generator's holds, never on a ramp."""
    truth = synth8("engine_map", slice(0, 20))
    result = reduce("engine_map", stand_log(truth, hold=ROLES["engine_map"][0], ramp_s=8.0, hold_s=25.0, seed=6))
    holds = hold_intervals(len(truth), 8.0, 25.0)
    for w in result.windows:
        assert any(a <= w["start_s"] and w["end_s"] < b for a, b in holds), w


@pytest.mark.parametrize("ramp_s", [5.0, 20.0, 40.0, 80.0])
def test_slow_ramps_yield_no_point(ramp_s):
    """A 6 Nm torque step (3 bands) ramped over up to 80 s: every accepted window is a held level, never the ramp.

    Ramps this slow are not told from holds by the quiet test; what the walk-back leaves of them is too short or
    trends across its window (by b x window / piece length, at least b/2 for pieces of 10-30 s), so it is rejected.
    """
    truth = pd.DataFrame({"speed_rpm": [2000.0, 2000.0, 2600.0], "torque_Nm": [50.0, 56.0, 56.0],
                          "fuel_g_per_s": [1.0, 1.1, 1.4], "throttle_pct": [20.0, 22.0, 25.0], "kind": "map"})
    log = stand_log(truth, hold=ROLES["engine_map"][0], ramp_s=ramp_s, seed=13)
    # no monitored channel, so no fuel drift can reject a window on the ramp: the held channels alone must
    result = find_steady_points(log, hold=ROLES["engine_map"][0], setpoints=("kind",), file="log.csv")
    holds = hold_intervals(len(truth), ramp_s, 30.0)
    for w in result.windows:
        if w["status"] == "accepted":
            # a window may end up to 1 s into a ramp this slow: 6 Nm / 80 s x 1 s = 0.075 Nm, b/25
            assert any(a <= w["start_s"] and w["end_s"] < b + 1.0 for a, b in holds), w
    for a, b in holds:  # no hold vanishes into its neighbour: each is a point or a listed rejection
        assert any(a <= w["start_s"] < b for w in result.windows), (a, b, result.windows)
    assert len(result.points) >= 2


def test_a_log_of_ramps_only_has_no_steady_window():
    """Two points 60 s of ramp apart, each held 1 s: nothing is steady, and the error says so."""
    truth = synth8("engine_map", slice(0, 1)).assign(kind="map")
    pair = pd.concat([truth, truth.assign(speed_rpm=4000.0, torque_Nm=120.0)], ignore_index=True)
    log = stand_log(pair, hold=ROLES["engine_map"][0], ramp_s=60.0, hold_s=1.0)
    with pytest.raises(KitError, match="at least one steady window"):
        reduce("engine_map", log)


def test_too_short_hold_rejected_as_too_short():
    """Point 2 held 9 s: after the ramp, the quiet test and 5 s of settling, less than 5 s is left."""
    truth = synth8("engine_map", slice(20, 25))
    log = stand_log(truth, hold=ROLES["engine_map"][0], hold_s=[30, 30, 9, 30, 30], seed=7)
    result = reduce("engine_map", log)
    (short,) = [w for w in result.windows if w["status"] == "rejected"]
    steady = float(re.fullmatch(r"too short: ([\d.]+) s steady \(at least 5 s\)", short["reason"]).group(1))
    assert steady < 5
    assert short["mean"]["torque_Nm"] == pytest.approx(truth.loc[2, "torque_Nm"], abs=1)
    assert len(result.points) == 4


def test_noisy_hold_rejected_outside_limits():
    """Speed noise of 6 rpm on one hold at 1000 rpm (band ±10 rpm): among its 150 samples, the largest deviation
    from the mean is about 2.8 sigma = 17 rpm, and the chance that all lie within ±10 rpm is 0.9^150 ~ 1e-7."""
    truth = synth8("engine_map", slice(0, 5))
    log = stand_log(truth, hold=ROLES["engine_map"][0], seed=8)
    a, b = hold_intervals(len(truth), 5.0, 30.0)[2]
    inside = (log["time_s"] >= a) & (log["time_s"] < b)
    noise = np.random.default_rng(0).normal(0, 6.0, int(inside.sum()))
    log.loc[inside, "speed_rpm"] = log.loc[inside, "speed_rpm"] + noise
    result = reduce("engine_map", log)
    (noisy,) = [w for w in result.windows if w["status"] == "rejected"]
    m = re.match(r"outside limits: speed_rpm band ±([\d.]+) rpm \(limit ±([\d.]+)\)", noisy["reason"])
    assert float(m.group(1)) > float(m.group(2)) == pytest.approx(10.0, abs=0.1)
    assert a <= noisy["start_s"] < b
    assert len(result.points) == 4


def test_oil_still_warming_rejected_outside_limits():
    """Oil rising 10 C through point 3's 30 s hold: across the last 15 s it spans 5 C, ±2.5 C about its mean
    (the band is ±2 C); the loss torque and speed of that point stay steady."""
    truth = synth8("trans_spin_loss", slice(0, 8))
    drift = Drift(3, "oil_temp_C", 10.0 / truth.loc[3, "oil_temp_C"])
    result = reduce("trans_spin_loss", stand_log(truth, hold=ROLES["trans_spin_loss"][0], drift=drift, seed=12))
    (warming,) = [w for w in result.windows if w["status"] == "rejected"]
    m = re.fullmatch(r"outside limits: oil_temp_C band ±([\d.]+) C \(limit ±2\)", warming["reason"])
    assert float(m.group(1)) == pytest.approx(2.5, abs=0.3)
    assert len(result.points) == 7


def test_setpoint_change_splits_a_hold():
    """Two points equal in every signal, only kind differs, no excursion between: two points, not one."""
    row = synth8("engine_map", slice(30, 31))
    pair = pd.concat([row.assign(kind="map"), row.assign(kind="full_load")], ignore_index=True)
    log = stand_log(pair, hold=ROLES["engine_map"][0], excursion=0.0, seed=9)
    result = reduce("engine_map", log)
    assert result.points["kind"].tolist() == ["map", "full_load"]
    assert [w["setpoints"] for w in result.windows] == [{"kind": "map"}, {"kind": "full_load"}]


def test_repeated_point_comes_back_twice():
    """A point run twice in a row: the generator's excursion between them keeps them two holds."""
    row = synth8("engine_map", slice(30, 31))
    log = stand_log(pd.concat([row, row], ignore_index=True), hold=ROLES["engine_map"][0], seed=10)
    assert len(reduce("engine_map", log).points) == 2


def test_settling_is_dropped_before_averaging():
    """Fuel lags its step by a first-order 10 % transient (time constant 1.5 s) at the start of the hold.

    With the 60 s window the whole steady part is averaged. After the 5 s settling the transient is below
    10 % e^(-5/1.5) = 0.36 %, so the point passes the 1 % drift limit and its mean is within 0.1 % of the truth;
    averaged from the start of the hold it would change by several percent across the window.
    """
    t = np.arange(0, 40, 0.1)
    ramp = np.clip(t / 5, 0, 1)
    after = np.clip(t - 5, 0, None)
    fuel = 1.0 + 1.0 * ramp - np.where(t >= 5, 0.2 * np.exp(-after / 1.5), 0.0)
    log = pd.DataFrame({"time_s": t, "speed_rpm": 1000 + 1000 * ramp, "torque_Nm": 50 + 50 * ramp,
                        "fuel_g_per_s": fuel, "throttle_pct": 10 + 10 * ramp, "kind": "map"},
                       index=pd.RangeIndex(2, len(t) + 2, name="line"))
    result = reduce("engine_map", log, SteadyCriteria(max_window_s=60))
    assert result.windows[-1]["status"] == "accepted", result.windows[-1]["reason"]
    assert result.points["fuel_g_per_s"].iloc[-1] == pytest.approx(2.0, rel=1e-3)
    assert result.windows[-1]["start_s"] >= result.windows[-1]["hold_start_s"] + 5 - 0.05


def test_non_increasing_time_names_the_line():
    truth = synth8("engine_map", slice(0, 3))
    log = stand_log(truth, hold=ROLES["engine_map"][0])
    log.loc[500, "time_s"] = log.loc[499, "time_s"]
    with pytest.raises(KitError, match="strictly increasing") as err:
        reduce("engine_map", log)
    assert err.value.line == 500 and err.value.column == "time_s"
    assert "line 500" in str(err.value)


def test_nan_in_a_held_channel_names_the_line():
    truth = synth8("engine_map", slice(0, 3))
    log = stand_log(truth, hold=ROLES["engine_map"][0])
    log.loc[321, "torque_Nm"] = np.nan
    with pytest.raises(KitError) as err:
        reduce("engine_map", log)
    assert (err.value.line, err.value.column) == (321, "torque_Nm")


def test_empty_monitored_sample_rejects_its_window():
    """A fuel sample left empty in point 1's window: that window is rejected as missing, the others stand."""
    truth = synth8("engine_map", slice(0, 3))
    log = stand_log(truth, hold=ROLES["engine_map"][0])
    a, b = hold_intervals(len(truth), 5.0, 30.0)[1]
    line = int(log.index[(log["time_s"] >= b - 2)][0])
    log.loc[line, "fuel_g_per_s"] = np.nan
    result = reduce("engine_map", log)
    assert [w["reason"] for w in result.windows] == ["", "missing: fuel_g_per_s has 1 empty samples in the window", ""]


def test_windows_and_criteria_are_json_and_round_trip():
    truth = synth8("trans_spin_loss", slice(0, 8))
    result = reduce("trans_spin_loss", stand_log(truth, hold=ROLES["trans_spin_loss"][0], seed=11))
    text = json.dumps({"windows": result.windows, "criteria": result.criteria})
    assert json.loads(text)["windows"][0]["setpoints"] == {"gear": 1}
    assert SteadyCriteria(**result.criteria) == SteadyCriteria()
    assert {"start_s", "end_s", "first_line", "last_line", "n_samples", "status", "reason", "mean", "std"} <= set(
        result.windows[0])


def test_criteria_are_strict_and_frozen():
    with pytest.raises(ValidationError):
        SteadyCriteria(settle_seconds=10)  # a typo is an error, not a silent default
    with pytest.raises(ValidationError):
        SteadyCriteria(min_window_s=20, max_window_s=10)
    criteria = SteadyCriteria(settle_s=10)
    with pytest.raises(ValidationError):
        criteria.settle_s = 3


def test_generator_is_deterministic_and_its_holds_average_to_the_points():
    """Same seed, same log; the held part of each hold averages to the point (the generator's own truth)."""
    truth = synth8("torque_converter", slice(0, 4))
    one, two = (stand_log(truth, hold=ROLES["torque_converter"][0], seed=3) for _ in range(2))
    pd.testing.assert_frame_equal(one, two)
    assert not one.equals(stand_log(truth, hold=ROLES["torque_converter"][0], seed=4))
    a, b = hold_intervals(len(truth), 5.0, 30.0)[2]
    late = one[(one["time_s"] >= a + 10) & (one["time_s"] < b)]
    assert late["input_torque_Nm"].mean() == pytest.approx(truth.loc[2, "input_torque_Nm"], abs=0.05)


def test_generator_ramp_and_transient_by_hand():
    """Noiseless, 5 % overshoot, time constant 1 s: the ramp into point 1 ends at b + 0.05 (b - a), and the
    hold's samples decay as b + 0.05 (b - a) e^(-tau / 1 s); the discrete kind switches at mid-ramp."""
    truth = synth8("engine_map", slice(0, 2)).assign(kind=["map", "full_load"])
    quiet = {c: 0.0 for c in ("speed_rpm", "torque_Nm", "fuel_g_per_s", "throttle_pct")}
    log = stand_log(truth, hold=ROLES["engine_map"][0], noise=quiet, hold_s=10.0, ramp_s=2.0)
    a, b = truth.loc[0, "torque_Nm"], truth.loc[1, "torque_Nm"]
    at = log.set_index("time_s")
    assert at.loc[0.0, "torque_Nm"] == pytest.approx(a)
    assert at.loc[11.9, "torque_Nm"] == pytest.approx(b + 0.05 * (b - a))  # last ramp sample (10 s + 2 s)
    assert at.loc[13.9, "torque_Nm"] == pytest.approx(b + 0.05 * (b - a) * math.exp(-2.0))
    assert at.loc[10.9, "kind"] == "map" and at.loc[11.1, "kind"] == "full_load"


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(levels=st.lists(st.tuples(st.integers(10, 60), st.integers(2, 18)), min_size=2, max_size=6, unique=True),
       speed_noise=st.floats(0.5, 3.0), seed=st.integers(0, 2**16))
def test_random_holds_recovered(levels, speed_noise, seed):
    """Random speed/torque levels on a 100 rpm x 10 Nm lattice (steps far beyond the bands), random speed noise."""
    truth = pd.DataFrame({"speed_rpm": [100.0 * s for s, _ in levels], "torque_Nm": [10.0 * q for _, q in levels],
                          "fuel_g_per_s": [1e-4 * s * q for s, q in levels], "throttle_pct": 20.0, "kind": "map"})
    log = stand_log(truth, hold=ROLES["engine_map"][0], noise={"speed_rpm": speed_noise}, seed=seed)
    result = reduce("engine_map", log)
    assert len(result.points) == len(truth)
    n = np.array([w["n_samples"] for w in result.windows])
    err = (result.points["speed_rpm"].to_numpy() - truth["speed_rpm"].to_numpy()) / (speed_noise / np.sqrt(n))
    assert np.max(np.abs(err)) < 5
