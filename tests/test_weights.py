"""The change of the fuel economy between test weights, split into mass and road load (simulate.weights).

Expected values: identities of the construction (a test weight that differs from the base only in
its mass has no road-load part, and the reverse; both swapped is the other weight's own model), the
physics' sign (a lighter car with less road load goes further per gallon), a hand calculation of
the measured change, and the verdict's reference change from the BRIEF's ALPHA figures.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

import simfixtures as fx
from datapaths import require_cycles_mirror
from reporting import verdict as V
from simulate import inputs, results, weights
from simulate.params import SimulationParameters

CYCLES = ("udds", "hwfet")


def _kit(tmp_path, light_etw_lb, light_road_load):
    """The fixture's derived files with a second test weight, ``light``: its ETW and adjusted road load."""
    folder = fx.write_derived(tmp_path / "derived")
    vj = fx.vehicle_json()
    vj["road_load"]["light"] = {"etw_lb": light_etw_lb, "adjusted_N": list(light_road_load),
                                "target_N": list(light_road_load), "offset_N": [0.0, 0.0, 0.0]}
    (folder / "vehicle.json").write_text(json.dumps(vj))
    setup = dataclasses.replace(fx.SETUP, test_weights={"heavy": (fx.ETW_LB, CYCLES), "light": (light_etw_lb, CYCLES)})
    params = SimulationParameters()
    return inputs.load_derived(folder, setup, params), setup, params


def _sensitivity(tmp_path, etw_lb, road_load, measured=None):
    require_cycles_mirror()  # fails, never skips, without the schedules
    d, setup, params = _kit(tmp_path, etw_lb, road_load)
    return weights.weight_sensitivity(d, setup, params, fx.CYCLES_MIRROR, measured), (d, setup, params)


def test_a_weight_that_differs_only_in_mass_has_no_road_load_part(tmp_path):
    df, _ = _sensitivity(tmp_path, 3000.0, fx.ROAD_LOAD)
    assert len(df) == 3  # udds 2 phases + hwfet 1, base "heavy" (the kit's first weight) to "light"
    assert (df["base_weight"] == "heavy").all() and (df["test_weight"] == "light").all()
    assert (df["road_load_change_pct"] == 0.0).all()
    assert (df["mass_change_pct"] == df["model_change_pct"]).all()
    assert (df["interaction_pct"] == 0.0).all()
    assert (df["mass_change_pct"] > 0.0).all()  # 500 lb lighter: more miles per gallon on every phase


def test_a_weight_that_differs_only_in_road_load_has_no_mass_part(tmp_path):
    a, b, c = fx.ROAD_LOAD
    df, _ = _sensitivity(tmp_path, fx.ETW_LB, (0.75 * a, 0.8 * b, 0.9 * c))
    assert (df["mass_change_pct"] == 0.0).all()
    assert (df["road_load_change_pct"] == df["model_change_pct"]).all()
    assert (df["road_load_change_pct"] > 0.0).all()
    # the highway phase, mostly road load, gains more from it than the stop-and-go city phases
    hw = df.loc[df["cycle"] == "hwfet", "road_load_change_pct"].iloc[0]
    assert hw > df.loc[df["cycle"] == "udds", "road_load_change_pct"].max()


def test_both_swapped_is_the_other_weights_own_run_and_the_measured_change_by_hand(tmp_path):
    """The mass and road-load scalars are all a test weight changes: the base's model with both
    taken from the other is the other's model, so its mpg is the workflow's own for that weight."""
    a, b, c = fx.ROAD_LOAD
    measured = pd.DataFrame({"test_weight": ["heavy", "light"], "cycle": ["hwfet", "hwfet"], "phase": [1, 1],
                             "mpg_min": [29.5, 30.4], "mpg_avg": [29.87, 30.40], "mpg_max": [30.2, 30.4]})
    df, (d, setup, params) = _sensitivity(tmp_path, 3000.0, (0.75 * a, 0.8 * b, 0.9 * c), measured)
    base, other = d.model(setup, "heavy", params), d.model(setup, "light", params)
    both = weights.with_scalars_of(base, other, weights.MASS + weights.ROAD_LOAD)
    assert both.scalars == other.scalars
    vr = results.simulate_vehicle(d, setup, params, fx.CYCLES_MIRROR)
    wf = vr.results.set_index(["test_weight", "cycle", "phase"])["mpg"]
    for r in df.itertuples():
        assert r.model_mpg == wf["light", r.cycle, int(r.phase)]
        assert r.model_mpg_base == wf["heavy", r.cycle, int(r.phase)]
        assert r.interaction_pct == pytest.approx(r.model_change_pct - r.mass_change_pct - r.road_load_change_pct,
                                                  abs=1e-12)
    hw = df.loc[df["cycle"] == "hwfet"].iloc[0]
    assert hw["measured_change_pct"] == pytest.approx(100 * (30.40 / 29.87 - 1), rel=1e-12)  # +1.774 %
    assert df.loc[df["cycle"] == "udds", "measured_change_pct"].isna().all()  # not measured


def test_runs_passed_in_are_not_simulated_again_and_give_the_same_table(tmp_path, monkeypatch):
    """The workflow passes its own runs: each weight's run on the schedule is the base's or the other's
    here. Expected: the table simulated in full (above), and only the mass and road-load variants
    simulated (2 cycles x 2). A run that followed a measured trace is not the schedule's run: simulated."""
    a, b, c = fx.ROAD_LOAD
    full, (d, setup, params) = _sensitivity(tmp_path, 3000.0, (0.75 * a, 0.8 * b, 0.9 * c))
    vr = results.simulate_vehicle(d, setup, params, fx.CYCLES_MIRROR)
    calls = []
    real = results.simulate_run
    monkeypatch.setattr(results, "simulate_run", lambda *a_, **k: calls.append(k["test_weight"]) or real(*a_, **k))
    reused = weights.weight_sensitivity(d, setup, params, fx.CYCLES_MIRROR, runs=vr.runs)
    pd.testing.assert_frame_equal(reused, full, check_exact=True)
    assert calls == ["light"] * 4  # mass and road load, each cycle; base and other came from vr
    calls.clear()
    traced = [dataclasses.replace(r, target="trace:T1") if r.test_weight == "light" else r for r in vr.runs]
    pd.testing.assert_frame_equal(weights.weight_sensitivity(d, setup, params, fx.CYCLES_MIRROR, runs=traced),
                                  full, check_exact=True)
    assert calls == ["light"] * 6  # the light weight's own run simulated again on the schedule


def test_one_test_weight_gives_the_columns_only(tmp_path):
    folder = fx.write_derived(tmp_path / "derived")
    params = SimulationParameters()
    df = weights.weight_sensitivity(inputs.load_derived(folder, fx.SETUP, params), fx.SETUP, params,
                                    fx.CYCLES_MIRROR)
    assert len(df) == 0 and tuple(df.columns) == weights.COLUMNS


def test_verdict_adds_each_reference_models_change_and_the_gap():
    """BRIEF, 'Held-out results': ALPHA's UDDS phase 1 is 29.55 mpg at 4,000 lb and 30.69 at 3,625 lb,
    +3.86 %; the measured averages 29.87 and 30.40, +1.77 %."""
    sens = pd.DataFrame([{"base_weight": "emissions", "test_weight": "fuel_economy", "cycle": "udds", "phase": 1,
                          "model_change_pct": 8.0, "measured_change_pct": 100 * (30.40 / 29.87 - 1)},
                         {"base_weight": "emissions", "test_weight": "fuel_economy", "cycle": "la92", "phase": 1,
                          "model_change_pct": 7.0, "measured_change_pct": np.nan}])
    ref = pd.DataFrame({"model": ["ALPHA", "ALPHA"], "test_weight": ["emissions", "fuel_economy"],
                        "cycle": ["udds", "udds"], "phase": [1, 1], "mpg": [29.55, 30.69], "source": ["", ""]})
    out = V.weight_changes(sens, ref)
    assert out.loc[0, "ALPHA_change_pct"] == pytest.approx(100 * (30.69 / 29.55 - 1), rel=1e-12)
    assert out.loc[0, "gap_pct"] == pytest.approx(8.0 - 1.7743555, abs=1e-6)
    assert np.isnan(out.loc[1, "ALPHA_change_pct"]) and np.isnan(out.loc[1, "gap_pct"])
