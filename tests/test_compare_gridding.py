"""The scoring of kitgen.compare_gridding (fast; the comparison itself runs the workflow and is not a test).

Expected values come from the synthetic truth (kitgen.truth's engine of synth8) and hand calculations on
it: a map equal to the truth has no error on its own nodes; a map 1 % richer everywhere is 1 % rich along
any operating points, each region contributing its own share of the fuel times 1 %.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest


@pytest.fixture(scope="module")
def truth():
    from kitgen import truth

    return truth.engine_dataset()


def _run(cycle, speed_rpm, torque_Nm, fuel, cut=None):
    n = len(speed_rpm)
    trace = pd.DataFrame({"time_s": np.arange(n, dtype=float), "engine_speed_rpm": speed_rpm,
                          "engine_torque_Nm": torque_Nm, "fuel_map_g_per_s": fuel,
                          "fuel_cut": np.zeros(n, int) if cut is None else cut})
    return SimpleNamespace(cycle=cycle, phases_s=(0.0, n / 2.0, float(n)), trace=trace)


def test_region_split_of_a_uniformly_richer_map(truth):
    """Hand calculation: a map 1 % above the truth everywhere reads 1 % high along any points; each region
    (below the lowest mapped speed, below the lowest mapped load, between points) contributes its share of
    the true fuel times 1 %, the shares add up to 100 %, and fuel-cut rows count nowhere."""
    from kitgen import compare_gridding as cg
    from kitgen import synthetic as syn

    rng = np.random.default_rng(4)
    n = np.r_[np.full(50, 700.0), rng.uniform(1000, 4000, 300)]
    t = np.r_[rng.uniform(5, 30, 50), rng.uniform(-10, 5, 100), rng.uniform(8, 120, 200)]
    cut = np.zeros(n.size, int)
    cut[::17] = 1
    runs = [_run("udds", n, t, np.ones(n.size), cut)]
    richer = truth.assign(fuel_g_per_s=truth["fuel_g_per_s"] * 1.01)
    split = cg.trace_map_error_by_region_pct(runs, richer, truth, min(syn.P["map_speeds_rpm"]),
                                             syn.P["map_min_torque_Nm"])
    shares = [split[f"{k}_share_pct"] for k in ("below_speed", "below_load", "between")]
    assert sum(shares) == pytest.approx(100.0, abs=1e-9)
    assert all(s > 0 for s in shares)
    for k in ("below_speed", "below_load", "between"):
        assert split[f"{k}_error_pct"] == pytest.approx(0.01 * split[f"{k}_share_pct"], rel=1e-9)
    per_phase = cg.trace_map_error_pct(runs, richer, truth)
    np.testing.assert_allclose(per_phase.to_numpy(), 1.0, rtol=1e-9)


def test_the_truth_scores_zero_on_its_own_nodes(truth):
    """Synthetic truth: the true engine.nc against the true engine has no error over the operating region
    (its nodes are the truth itself), and at the held-out points only the bilinear lookup's (under 0.5 %)."""
    from kitgen import compare_gridding as cg

    e = cg.map_errors_pct(truth)
    assert e["region_rms_pct"] == pytest.approx(0.0, abs=1e-9)
    assert e["region_n"] > 1000
    assert e["held_out_rms_pct"] < 0.5


def test_summary_scores_steady_phases_apart_from_knife_edges():
    """Hand-built scores: three phases of one method, one of them on a decision (the truth's own mpg moves
    by 1.2 % under a nudge, above KNIFE_EDGE_PCT) with the largest error. Over all phases the worst is that
    phase's +1.6 % and the mean (0.02 - 0.04 + 1.6) / 3 = 0.5267 %; over the steady two the worst is
    -0.04 % and the mean -0.01 %, and one phase is counted as a knife edge."""
    from kitgen import compare_gridding as cg

    mpg = pd.DataFrame({"kit": "k", "method": "m", "cycle": ["udds", "udds", "us06"], "phase": ["1", "2", "2"],
                        "mpg_truth": 30.0, "truth_jitter_pct": [0.001, 0.0, 1.2],
                        "trace_fuel_error_pct": 0.0, "swap_error_pct": [0.02, -0.04, 1.6],
                        "derived_error_pct": 0.0})
    maps = pd.DataFrame({"kit": ["k"], "method": ["m"], "held_out_rms_pct": [0.3], "held_out_max_pct": [1.0],
                         "region_rms_pct": [0.5], "region_mean_pct": [0.1]})
    row = cg.summary(maps, mpg).loc["m"]
    assert row["swap_worst_pct"] == pytest.approx(1.6)
    assert row["swap_mean_pct"] == pytest.approx((0.02 - 0.04 + 1.6) / 3)
    assert row["knife_edge_phases"] == 1
    assert row["steady_swap_worst_pct"] == pytest.approx(-0.04)
    assert row["steady_swap_mean_pct"] == pytest.approx(-0.01)


@pytest.mark.parametrize("kit", ["synth8 no noise lesson plan", "turbo-1.5 no noise lesson plan",
                                 "na-3.5 no noise lesson plan"])
def test_lesson_plan_maps_idle_and_zero_torque_at_every_speed(kit):
    """The BRIEF's lesson ("map idle, loaded idle and zero torque at every speed") as a test plan: without
    set-point noise, the engine dyno writes part-load points at the kit's own idle speed (700 rpm in each
    table, below the default plan's lowest 1000 rpm) and a 0 Nm point at every mapped speed; the rest of
    the default plan is kept (its speeds follow the idle speed, and its first load set point above 0 Nm is the
    table's own load step)."""
    from kitgen import compare_gridding as cg
    from kitgen import synthetic as syn

    default = cg.kit_table(cg.LESSON_KITS[kit])
    p = cg.kit_table(kit)
    assert p["map_speeds_rpm"] == [default["idle_speed_rpm"], *default["map_speeds_rpm"]]
    rows = syn.gen_engine_map(p)
    part = rows.loc[rows["kind"] == "map"]
    assert sorted(set(part["speed_rpm"])) == sorted(p["map_speeds_rpm"])
    assert (part.loc[part["speed_rpm"] == 700.0, "torque_Nm"].min()) == 0.0
    for n in p["map_speeds_rpm"]:
        at_n = part.loc[part["speed_rpm"] == n, "torque_Nm"]
        assert at_n.min() == 0.0, n
        assert sorted(at_n)[1] == pytest.approx(default["map_torque_step_low_Nm"] if n <= default["map_dense_until_rpm"]
                                                else default["map_torque_step_high_Nm"]), n
