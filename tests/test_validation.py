"""The V&V 20 comparison (pipeline/uncertainty/validation.py): u_D, u_num, u_method, u_val and the verdict.

Expected values and their sources:

* u_D of a min/avg/max: by hand from ASTM E2587's d2 (d2(2) = 1.128, d2(3) = 1.693, d2(4) = 2.059), with the
  BRIEF's 4,000 lb US06 phase 1 (16.71 / 16.84 / 16.96 mpg: the average is the midpoint within rounding, so
  n = 2) and UDDS phase 2 (24.97 / 26.01 / 26.03: not the midpoint, so n = 3);
* a single test (the BRIEF's 3,625 lb results, one set of tests) takes the same lab's pooled repeatability of
  the same phase, never zero;
* u_val is the root sum of squares of its parts and the verdict compares |E| with k u_val: hand-made rows;
* u_num: the larger of the default step's and half step's errors against the reference (hand-made rows);
* u_method: on synth8 (its nominal set made by the rules' calls), the truth is the derivation's loose surface
  itself at every grid node, not the derivation's own gridding of it, so the set derived from noise-free
  truth data differs from the truth between the test points and the method's bias is seen.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from pipeline.uncertainty import resampling as unc
from pipeline.uncertainty import validation as val
from pipeline.kit.readers import read

ROOT = Path(__file__).resolve().parent.parent


def _measured():
    return pd.DataFrame({
        "test_weight": ["emissions", "emissions", "fuel_economy", "fuel_economy", "emissions"],
        "cycle": ["us06", "udds", "us06", "la92", "hwfet"],
        "phase": [1, 2, 1, 1, 1], "lab": ["epa", "epa", "epa", "epa", "epa"],
        "n_tests": [np.nan, np.nan, 1, 1, 4],
        "mpg_min": [16.71, 24.97, 17.88, 20.0, 41.0], "mpg_avg": [16.84, 26.01, 17.88, 20.0, 42.0],
        "mpg_max": [16.96, 26.03, 17.88, 20.0, 43.0],
        "role": ["calibration", "calibration", "validation", "validation", "calibration"]})


def test_repeatability_of_min_avg_max_by_hand():
    t = val.repeatability(_measured()).set_index(["test_weight", "cycle", "phase"])
    us06 = t.loc[("emissions", "us06", 1)]
    assert us06["n_tests_used"] == 2  # 16.84 is (16.71 + 16.96) / 2 = 16.835 within rounding
    assert us06["sd_one_test_pct"] == pytest.approx(100 * 0.25 / 1.128 / 16.84, rel=1e-9)  # 1.3161 %
    assert us06["u_D_pct"] == pytest.approx(1.3161 / math.sqrt(2), abs=1e-4)
    udds = t.loc[("emissions", "udds", 2)]
    assert udds["n_tests_used"] == 3  # 26.01 is far from the midpoint 25.50
    assert udds["u_D_pct"] == pytest.approx(100 * 1.06 / 1.693 / 26.01 / math.sqrt(3), rel=1e-9)
    stated = t.loc[("emissions", "hwfet", 1)]
    assert stated["n_tests_used"] == 4 and "4 tests' range" in stated["u_D_source"]
    assert stated["u_D_pct"] == pytest.approx(100 * 2.0 / 2.059 / 42.0 / 2.0, rel=1e-9)


def test_a_single_test_takes_the_pooled_repeatability_of_its_phase_not_zero():
    t = val.repeatability(_measured()).set_index(["test_weight", "cycle", "phase"])
    single = t.loc[("fuel_economy", "us06", 1)]
    assert single["u_D_pct"] == pytest.approx(100 * 0.25 / 1.128 / 16.84, rel=1e-9)  # one test: s itself
    assert single["u_D_pct"] > 0 and "pooled" in single["u_D_source"]
    # no repeat of la92 phase 1 by this lab: not estimated, or the declared default
    assert np.isnan(t.loc[("fuel_economy", "la92", 1), "u_D_pct"])
    assert "not estimated" in t.loc[("fuel_economy", "la92", 1), "u_D_source"]
    d = val.repeatability(_measured(), 1.5, "a lab's declared figure").set_index(["test_weight", "cycle", "phase"])
    assert d.loc[("fuel_economy", "la92", 1), "u_D_pct"] == 1.5
    assert "a lab's declared figure" in d.loc[("fuel_economy", "la92", 1), "u_D_source"]


def test_numerical_uncertainty_is_the_larger_of_the_step_and_half_step_errors():
    conv = pd.DataFrame({"test_weight": ["w", "w", "w"], "cycle": ["c", "c", "c"], "phase": ["1", "2", "all"],
                         "diff_pct": [0.02, 0.89, 0.5], "diff_half_pct": [-0.03, 0.08, 0.1]})
    u = val.numerical_uncertainty(conv)
    assert list(u["phase"]) == [1, 2]  # the whole cycle is not a phase
    assert list(u["u_num_pct"]) == [0.03, 0.89]


def _parts():
    keys = {"test_weight": ["w", "w"], "cycle": ["c", "c"], "phase": [1, 2]}
    results = pd.DataFrame({**keys, "mpg": [30.6, 20.0], "mpg_avg": [30.0, 20.0]})
    measured = pd.DataFrame({**keys, "lab": ["l", "l"], "n_tests": [2, 2], "mpg_min": [29.85, 19.9],
                             "mpg_avg": [30.0, 20.0], "mpg_max": [30.15, 20.1],
                             "role": ["validation", "calibration"]})
    u_num = pd.DataFrame({**keys, "u_num_pct": [0.3, 0.0]})
    u_input = pd.DataFrame({**keys, "mpg": [30.6, 20.0], "mpg_sd": [0.0612, 0.0]})  # 0.2 % of 30.6
    u_method = pd.DataFrame({**keys, "u_method_pct": [0.6, 0.0], "method_bias_pct": [-0.6, 0.0]})
    return results, measured, u_num, u_input, u_method


def test_validation_table_by_hand():
    results, measured, u_num, u_input, u_method = _parts()
    t = val.validation_table(results, measured, u_num, u_input, u_method, k=2.0)
    r = t.iloc[0]
    assert r["E_pct"] == pytest.approx(2.0)  # (30.6 - 30.0) / 30.0
    u_d = 100 * 0.3 / 1.128 / 30.0 / math.sqrt(2)  # 0.6269 %
    assert r["u_D_pct"] == pytest.approx(u_d)
    u_val = math.sqrt(0.3**2 + 0.2**2 + 0.6**2 + u_d**2)  # 0.9382 %
    assert r["u_val_pct"] == pytest.approx(u_val)
    assert r["k_u_val_pct"] == pytest.approx(2 * u_val)  # 1.876 % < |E| = 2 %
    assert r["verdict"] == f"model error of about +2.00 ± {2 * u_val:.2f} %"
    assert r["beyond_pct"] == pytest.approx(2.0 - 2 * u_val)
    assert r["role"] == "validation" and t.iloc[1]["role"] == "calibration"
    assert t.iloc[1]["verdict"] == val.WITHIN and t.iloc[1]["beyond_pct"] == 0.0
    # a larger coverage factor puts the same phase within the comparison's uncertainty
    assert val.validation_table(results, measured, u_num, u_input, u_method, k=2.2).iloc[0]["verdict"] == val.WITHIN


def test_a_part_not_computed_is_said_and_left_out_of_u_val():
    results, measured, u_num, _, u_method = _parts()
    t = val.validation_table(results, measured, u_num, None, None)
    assert np.isnan(t.iloc[0]["u_input_pct"]) and np.isnan(t.iloc[0]["u_method_pct"])
    assert t.iloc[0]["parts_missing"] == "u_input;u_method"
    assert "u_input, u_method not computed" in t.iloc[0]["verdict"]
    u_d = 100 * 0.3 / 1.128 / 30.0 / math.sqrt(2)
    assert t.iloc[0]["u_val_pct"] == pytest.approx(math.sqrt(0.3**2 + u_d**2))


def test_u_method_counts_in_u_val():
    """With u_method the first phase (E = 2 %) is inside k u_val at k = 2.2; without it, not."""
    results, measured, u_num, u_input, u_method = _parts()
    with_m = val.validation_table(results, measured, u_num, u_input, u_method, k=2.2).iloc[0]
    without = val.validation_table(results, measured, u_num, u_input, u_method.assign(u_method_pct=0.0),
                                   k=2.2).iloc[0]
    assert with_m["verdict"] == val.WITHIN
    assert without["verdict"].startswith("model error")


def test_truth_is_the_smooth_surface_not_the_derivations_gridding(synth, tmp_path):
    kit, ctx, nominal = synth
    degree = val.method_settings(ctx)
    em_df = read(kit, "engine_map")[0]
    truth_nc = val.method_truth_engine(nominal / "engine.nc", em_df, degree, tmp_path / "truth" / "engine.nc")
    derived = unc.derive_set(kit, {"engine_map": val.method_frames(em_df, degree, None)}, nominal,
                             tmp_path / "noise_free", ctx)
    with xr.open_dataset(truth_nc, engine="netcdf4") as f:
        truth = f["fuel_g_per_s"].load()
    with xr.open_dataset(derived / "engine.nc", engine="netcdf4") as f:
        grid = f["fuel_g_per_s"].load()
    # between the test points the derivation's gridding of the truth's own data is off the truth
    firing = em_df["kind"].astype(str) != "motoring"
    s = em_df.loc[firing, "speed_rpm"]
    inside = (truth.speed_rpm >= s.min()) & (truth.speed_rpm <= s.max()) & (truth > 0.1)
    rel = np.abs((grid / truth - 1.0).where(inside))
    assert float(rel.max()) > 1e-3, "the truth equals the derivation's gridding: the method's bias is hidden"
    # at the firing points, the noise-free data are the truth surface itself
    frames = val.method_frames(em_df, degree, None)
    surf = val.truth_surface(em_df, degree)
    assert np.allclose(frames.loc[firing, "fuel_g_per_s"], surf(s, em_df.loc[firing, "torque_Nm"]))


def test_method_replicates_carry_the_kits_scatter_onto_the_truth(synth):
    kit, ctx, _ = synth
    em_df = read(kit, "engine_map")[0]
    degree = val.method_settings(ctx)
    free = val.method_frames(em_df, degree, None)
    a = val.method_frames(em_df, degree, val.method_rng(1, 0))
    b = val.method_frames(em_df, degree, val.method_rng(1, 0))
    pd.testing.assert_frame_equal(a, b)  # keyed draws: the same bytes again
    firing = em_df["kind"].astype(str) != "motoring"
    rel = (a.loc[firing, "fuel_g_per_s"] / free.loc[firing, "fuel_g_per_s"] - 1.0).to_numpy()
    kit_rel = np.std(em_df.loc[firing, "fuel_g_per_s"] / unc._gcv_fuel_surface(
        *(em_df.loc[firing, c].to_numpy(float) for c in ("speed_rpm", "torque_Nm", "fuel_g_per_s")), 8)[0] - 1)
    assert 0.5 * kit_rel < np.std(rel) < 2.0 * kit_rel  # the kit's scatter, inflated by sqrt(n/(n-p))
    assert (a.loc[~firing] == em_df.loc[~firing]).all().all()


def test_method_summary_bias_spread_and_u_method():
    keys = {"test_weight": ["w"], "cycle": ["c"], "phase": [1]}
    truth = pd.DataFrame({**keys, "mpg": [20.0]})
    reps = pd.DataFrame({"replicate": [0, 1, 2, 3], "test_weight": ["w"] * 4, "cycle": ["c"] * 4, "phase": [1] * 4,
                         "mpg": [20.02, 20.04, 20.06, 20.08]})  # +0.1, +0.2, +0.3, +0.4 %
    s = val.method_summary(reps, truth, pd.DataFrame({**keys, "mpg": [20.05]})).iloc[0]
    assert s["method_bias_pct"] == pytest.approx(0.25)
    sd = np.std([0.1, 0.2, 0.3, 0.4], ddof=1)
    assert s["method_sd_pct"] == pytest.approx(sd)
    assert s["u_method_pct"] == pytest.approx(math.sqrt(0.25**2 + sd**2 / 4))
    assert s["method_noise_free_pct"] == pytest.approx(0.25)


def test_shares_of_u_val_squared_rank_the_parts():
    results, measured, u_num, u_input, u_method = _parts()
    r = val.validation_table(results, measured, u_num, u_input, u_method).iloc[0]
    u_d = 100 * 0.3 / 1.128 / 30.0 / math.sqrt(2)
    total = 0.3**2 + 0.2**2 + 0.6**2 + u_d**2
    assert r["share_method"] == pytest.approx(0.36 / total) and r["share_num"] == pytest.approx(0.09 / total)
    assert sum(r[f"share_{n}"] for n in val.PART_NAMES) == pytest.approx(1.0)
    assert r["largest_part"] == "D"  # 0.627 % against the method's 0.6 %


def test_report_section_names_the_validation_misses_and_the_parts_not_computed():
    from reporting.build import validation_section

    results, measured, u_num, u_input, u_method = _parts()
    vv = val.validation_table(results, measured, u_num, None, u_method)
    sec = validation_section(vv, {"w": 3000.0})
    assert sec["missing"] == ["u_input"]
    assert sec["rows"][0]["u_input"] == "not computed" and sec["rows"][0]["role"] == "validation"
    # phase 1 (validation): E = 2 %, k u_val = 2 sqrt(0.3^2 + 0.6^2 + 0.627^2) = 1.83 %: a miss
    assert sec["misses"] == [f"w (3,000 lb) c phase 1 (E +2.00 %, k·u_val {vv.iloc[0]['k_u_val_pct']:.2f} %)"]
    assert sec["rows"][1]["role"] == "calibration" and not sec["rows"][1]["beyond"]


def test_prediction_interval_by_hand():
    """30 mpg, u_input 0.3 %, u_method 0.4 %: half width 2 x 0.5 % = 1 % -> [29.7, 30.3]."""
    lo, hi = val.prediction_interval([30.0], [0.3], [0.4], k=2.0)
    assert lo[0] == pytest.approx(29.7) and hi[0] == pytest.approx(30.3)
    lo, hi = val.prediction_interval([30.0], [0.3], [np.nan], k=2.0)  # the method not computed: input alone
    assert hi[0] == pytest.approx(30.18)
