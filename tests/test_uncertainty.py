"""Uncertainty (pipeline/uncertainty/resampling.py): the bootstraps, the rederivation, the summary, the report's use.

Expected values and their sources:

* residual bootstrap of a straight line: the bootstrap variance of the OLS slope
  is s^2 / Sxx with s^2 = sum(e^2) / (n - 2) (the inflation by n / (n - p) makes
  the residuals' plug-in variance the unbiased one; Efron & Tibshirani 1993,
  sec. 9.5, analytically: Var*(b) = Sxx^-1 * mean(e*^2));
* case bootstrap of a mean: Var*(mean) = (1/n) * (1/n) sum (x - xbar)^2 exactly
  (the plug-in variance of the mean, Efron & Tibshirani 1993, sec. 5.2);
* an unchanged replicate (nothing resampled) rederives the nominal files' values
  exactly: the rule scripts' calls, with the rules' arguments;
* shares sum to 1 on every row by construction (summarise's Notes);
* the scatter a resampler redraws is the test cell's: on synth8 the stand and
  meter noise are the generator's own (kitgen/synthetic.py ``noise_tc_torque_Nm``,
  ``noise_tc_torque_rel``, ``noise_fuel_g_per_s``, ``noise_fuel_rel``), so a
  residual about a fit that follows the curve is that noise (times the inflation
  sqrt(n/(n-p)) <= 1.3 here), while a fit that misses the curve adds its misfit.

The synthetic kit synth8 (raw/*/synth8, kitgen/synthetic.py) is the kit under test;
its nominal derived set is made in the test by ``derive_nominal`` (no Snakemake).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parent.parent

from pipeline.uncertainty import resampling as unc  # noqa: E402
from pipeline.kit.readers import read  # noqa: E402


def test_residual_bootstrap_slope_variance_is_s2_over_sxx():
    rng = np.random.default_rng(1)
    n = 8  # few points, so the inflation n / (n - 2) = 1.33 is far outside the Monte-Carlo error
    x = np.linspace(0.0, 10.0, n)
    y = 2.0 + 0.5 * x + rng.normal(0.0, 0.3, n)
    b, a = np.polyfit(x, y, 1)
    fit = a + b * x
    e = y - fit
    s2 = float(e @ e) / (n - 2)
    sxx = float(((x - x.mean()) ** 2).sum())
    draws = rng.integers(0, 2**31, 4000)
    slopes = [np.polyfit(x, unc.residual_bootstrap(y, fit, np.random.default_rng(d), n_params=2), 1)[0]
              for d in draws]
    # Monte-Carlo error of a variance from 4000 draws: sqrt(2/4000) = 2.2 %; 8 % is 3.5 sigma
    assert np.var(slopes) == pytest.approx(s2 / sxx, rel=0.08)
    assert np.mean(slopes) == pytest.approx(b, abs=3 * np.sqrt(s2 / sxx / 4000))


def test_relative_residuals_scale_with_the_fit():
    """y = f (1 + e): relative residuals keep each point's scatter proportional to its value."""
    f = np.array([1.0, 10.0, 100.0, 1000.0])
    y = f * np.array([1.01, 0.99, 1.02, 0.98])
    out = unc.residual_bootstrap(y, f, np.random.default_rng(0), relative=True)
    assert set(np.round(out / f - 1.0, 12)) <= {0.01, -0.01, 0.02, -0.02}


def test_case_bootstrap_of_a_mean_has_the_plug_in_variance():
    x = np.array([3.0, 5.0, 6.0, 10.0, 11.0])
    means = [x[np.concatenate(unc.case_bootstrap(np.arange(x.size), np.random.default_rng(d)))].mean()
             for d in range(8000)]
    expected = ((x - x.mean()) ** 2).mean() / x.size  # 2.96 / ... hand: var_pop 9.2, / 5 = 1.84
    assert expected == pytest.approx(1.84)
    assert np.var(means) == pytest.approx(expected, rel=0.08)


def test_case_bootstrap_stays_in_its_stratum():
    groups = np.array(["a1", "a1", "a2", "b1", "b2", "b2"])
    strata = np.array(["a", "a", "a", "b", "b", "b"])
    for d in range(20):
        rows = unc.case_bootstrap(groups, np.random.default_rng(d), strata=strata)
        drawn = [set(strata[r]) for r in rows]
        assert sorted(s.pop() for s in drawn) == ["a", "a", "b", "b"]


def test_draws_are_keyed_by_seed_replicate_and_input():
    a = unc.input_rng(7, 3, "engine_map").random(3)
    assert np.array_equal(a, unc.input_rng(7, 3, "engine_map").random(3))
    assert not np.array_equal(a, unc.input_rng(7, 4, "engine_map").random(3))
    assert not np.array_equal(a, unc.input_rng(7, 3, "fuel_meter").random(3))


def test_gcv_fit_follows_a_bent_curve_so_its_residuals_are_the_noise():
    """The converter's output torque (the generator's true K and torque ratio, bent at coupling) plus noise of
    known size: the GCV-chosen polynomial's residual scale is that noise; a cubic's is twice it (misfit)."""
    from kitgen import synthetic as syn

    sr = np.linspace(0.3, 0.99, 60)
    t_in = (1800.0 / syn.k_factor_truth(sr)) ** 2
    y0 = syn.torque_ratio_truth(sr) * t_in
    sigma = 0.3  # [Nm]
    y = y0 + np.random.default_rng(3).normal(0.0, sigma, sr.size)
    fit, p = unc.gcv_polynomial_fit(sr, y, unc.CONVERTER_MAX_DEGREE)
    s = np.sqrt(np.sum((y - fit) ** 2) / (y.size - p))
    # a noise scale from ~55 degrees of freedom has a relative standard error of 1/sqrt(2*55) = 10 %
    assert s == pytest.approx(sigma, rel=0.3)
    cubic, p3 = unc.polynomial_fit([sr], y, 3)
    assert np.sqrt(np.sum((y - cubic) ** 2) / (y.size - p3)) > 1.8 * sigma


def _noise_ratio(reps: np.ndarray, measured: np.ndarray, sd: np.ndarray) -> float:
    """RMS over points of the replicates' spread about the measured values over the generator's noise."""
    return float(np.sqrt(np.mean(np.mean((reps - measured) ** 2, axis=0) / sd**2)))


def test_converter_resampling_redraws_the_stands_noise_not_the_fits_misfit(synth):
    """synth8's converter sweep: the wild bootstrap moves a point by 0 or 2|e| (half the draws each), so the
    mean square departure is 2 e^2; its RMS over the generator's flange noise is sqrt(2) x (about 1 x the
    inflation sqrt(17/10) = 1.3 at most). Found: 0.97 (input), 1.58 (output torque: the fit still misses the
    bend a little); with the cubic it replaced, 5.5 (output), the misfit near coupling."""
    from kitgen import synthetic as syn

    kit, ctx, _ = synth
    df = read(kit, "torque_converter")[0]
    ratios = []
    for col in ("input_torque_Nm", "output_torque_Nm"):
        y = df[col].to_numpy(float)
        reps = np.array([unc.resample_converter(df, np.random.default_rng(k), ctx)[col].to_numpy(float)
                         for k in range(200)])
        sd = np.hypot(syn.P["noise_tc_torque_Nm"], syn.P["noise_tc_torque_rel"] * y)
        ratios.append(_noise_ratio(reps, y, sd) / np.sqrt(2.0))
    assert max(ratios) < 1.8, ratios


def test_engine_map_resampling_redraws_the_meters_noise_not_the_fits_misfit(synth):
    """synth8's engine map: the replicates' fuel spread about the measured points over the generator's meter
    noise is sqrt(2) x (about 1 x the inflation, 1.2 here; more where speed and torque noise enter the fuel).
    Found: 1.42; with the degree-4 surface it replaced, 3.6 (its misfit)."""
    from kitgen import synthetic as syn

    kit, ctx, _ = synth
    df = read(kit, "engine_map")[0]
    firing = (df["kind"].astype(str) != "motoring").to_numpy()
    q = df.loc[firing, "fuel_g_per_s"].to_numpy(float)
    reps = np.array([unc.resample_engine_map(df, np.random.default_rng(k), ctx)["fuel_g_per_s"].to_numpy(float)
                     [firing] for k in range(60)])
    sd = np.hypot(syn.P["noise_fuel_g_per_s"], syn.P["noise_fuel_rel"] * q)
    assert _noise_ratio(reps, q, sd) / np.sqrt(2.0) < 1.8


def test_every_input_is_resampled_and_keeps_the_file_layout(synth):
    kit, ctx, _ = synth
    for spec in unc.INPUTS:
        if not kit.has(spec.kind):
            continue
        df = read(kit, spec.kind)[0]
        new = spec.resample(df, unc.input_rng(1, 0, spec.name), ctx)
        assert list(new.columns) == list(df.columns), spec.name
        if spec.name in ("fuel_meter", "accessory_load"):  # whole tests drawn
            assert set(new.index) <= set(df.index)
            continue
        assert new.index.equals(df.index), spec.name
        numeric = df.select_dtypes("number").columns
        changed = [c for c in numeric if not np.allclose(new[c].to_numpy(float), df[c].to_numpy(float))]
        assert changed, f"{spec.name}: the replicate equals the measurement"


def test_unchanged_replicate_rederives_the_nominal_exactly(synth, tmp_path):
    """Nothing resampled, everything rederived: the same values as the nominal files (the rules' calls)."""
    kit, ctx, nominal = synth
    frames = {i.kind: read(kit, i.kind)[0] for i in unc.INPUTS if kit.has(i.kind)}
    out = unc.derive_set(kit, frames, nominal, tmp_path / "rep", ctx)
    for name in ("engine.nc", "transmission.nc", "torque_converter.nc"):
        with xr.open_dataset(out / name) as a, xr.open_dataset(nominal / name) as b:
            for v in b.data_vars:
                assert np.array_equal(a[v].values, b[v].values, equal_nan=True), (name, v)
    assert json.loads((out / "vehicle.json").read_text()) == json.loads((nominal / "vehicle.json").read_text())


def test_a_replicate_changes_only_what_depends_on_its_input(synth, tmp_path):
    kit, ctx, nominal = synth
    frames = unc.resample_frames(kit, ["torque_converter"], 5, 0, ctx)
    out = unc.derive_set(kit, frames, nominal, tmp_path / "rep", ctx)
    assert (out / "engine.nc").read_bytes() == (nominal / "engine.nc").read_bytes()
    assert (out / "transmission.nc").read_bytes() == (nominal / "transmission.nc").read_bytes()
    assert json.loads((out / "vehicle.json").read_text()) == json.loads((nominal / "vehicle.json").read_text())
    with xr.open_dataset(out / "torque_converter.nc") as a, xr.open_dataset(nominal / "torque_converter.nc") as b:
        assert not np.allclose(a["k_factor_norm"].values, b["k_factor_norm"].values)


def _replicates(sets: dict[str, np.ndarray]) -> pd.DataFrame:
    rows = []
    for s, values in sets.items():
        for r, v in enumerate(values):
            rows.append({"set": s, "replicate": r, "test_weight": "w", "cycle": "c", "phase": 1, "mpg": v})
    return pd.DataFrame(rows)


def test_summary_interval_and_shares():
    """Two additive inputs with known spreads: shares 0.8 / 0.2 (variances 4 : 1), interval from the joint."""
    rng = np.random.default_rng(3)
    a = rng.normal(0, 2.0, 4000)
    b = rng.normal(0, 1.0, 4000)
    reps = _replicates({"joint": 30 + a + b, "engine_map": 30 + a, "fuel_meter": 30 + b})
    nominal = pd.DataFrame({"test_weight": ["w"], "cycle": ["c"], "phase": [1], "mpg": [30.0]})
    out = unc.summarise(nominal, reps, ["engine_map", "fuel_meter"])
    row = out.iloc[0]
    assert row["share_engine_map"] + row["share_fuel_meter"] == pytest.approx(1.0, abs=1e-12)
    assert row["share_engine_map"] == pytest.approx(0.8, abs=0.02)
    assert row["additivity"] == pytest.approx(1.0, abs=0.05)
    # N(30, sqrt 5): 95 % between 30 -/+ 1.96 sqrt(5) = 25.62 .. 34.38
    assert row["mpg_lo95"] == pytest.approx(30 - 1.96 * np.sqrt(5), abs=0.15)
    assert row["mpg_hi95"] == pytest.approx(30 + 1.96 * np.sqrt(5), abs=0.15)
    assert row["mpg_lo95"] < row["mpg"] < row["mpg_hi95"]


def test_basic_interval_reflects_the_percentiles_about_the_nominal():
    """Hand calculation: nominal 10, percentiles 9 and 12 -> [2*10 - 12, 2*10 - 9] = [8, 11]."""
    lo, hi = unc.basic_interval([10.0], [9.0], [12.0])
    assert (lo[0], hi[0]) == (8.0, 11.0)


def test_summary_reports_the_replicates_shift():
    """Replicates 1 % below the nominal on average: bias_pct -1; the percentile interval is centred on the
    replicates (29.7), the basic one reflected about the nominal (30.3)."""
    rng = np.random.default_rng(4)
    a = rng.normal(-0.3, 0.1, 4000)
    reps = _replicates({"joint": 30 + a, "engine_map": 30 + a})
    nominal = pd.DataFrame({"test_weight": ["w"], "cycle": ["c"], "phase": [1], "mpg": [30.0]})
    row = unc.summarise(nominal, reps, ["engine_map"]).iloc[0]
    assert row["bias_pct"] == pytest.approx(-1.0, abs=0.02)
    assert (row["mpg_lo95"] + row["mpg_hi95"]) / 2 == pytest.approx(29.7, abs=0.01)
    assert (row["mpg_basic_lo95"] + row["mpg_basic_hi95"]) / 2 == pytest.approx(30.3, abs=0.01)


def test_summary_refuses_a_missing_set():
    reps = _replicates({"joint": np.array([1.0, 2.0, 3.0])})
    nominal = pd.DataFrame({"test_weight": ["w"], "cycle": ["c"], "phase": [1], "mpg": [2.0]})
    with pytest.raises(Exception, match="engine_map"):
        unc.summarise(nominal, reps, ["engine_map"])


def test_propagated_replicates_have_width_and_stay_near_the_nominal(synth, tmp_path, cycles_mirror):
    """Through the simulator: 8 joint replicates of synth8 move every phase's mpg (a resampler that resamples
    nothing gives zero width), and their mean stays within 1 % of the nominal: issue 8 holds the derived
    inputs' mpg within 0.5 % of the truth's (test_synthetic_e2e), and a replicate is another draw of the same
    noise, so it can sit at most about twice that from the nominal (the basic interval of summarise reflects
    such a shift about the nominal)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from interval_coverage import simulate_set

    kit, ctx, nominal = synth
    cycles = {c: Path(cycles_mirror) / f"{c}.csv" for c in ("udds", "hwfet", "us06", "la92")}
    nom = simulate_set(nominal, cycles)
    reps = []
    for r in range(8):
        frames = unc.resample_frames(kit, unc.present_inputs(kit), 11, r, ctx)
        reps.append(simulate_set(unc.derive_set(kit, frames, nominal, tmp_path / "rep", ctx), cycles))
    mpg = np.vstack([r["mpg"].to_numpy() for r in reps])
    lo, hi = mpg.min(axis=0), mpg.max(axis=0)
    assert np.all(hi - lo > 1e-3 * nom["mpg"].to_numpy()), "the replicates do not move mpg: nothing resampled"
    assert np.all(np.abs(mpg.mean(axis=0) / nom["mpg"].to_numpy() - 1) < 0.01)


def test_verdict_says_when_a_measurement_is_outside_the_interval():
    from reporting.verdict import dominant_inputs, with_intervals

    table = pd.DataFrame({"test_weight": ["w", "w", "w"], "cycle": ["c", "c", "c"], "phase": [1, 2, 3],
                          "mpg": [30.0, 20.0, 10.0], "mpg_avg": [31.0, 20.1, np.nan],
                          "mpg_min": [30.8, 19.0, np.nan], "mpg_max": [31.2, 20.2, np.nan]})
    u = pd.DataFrame({"test_weight": ["w", "w", "w"], "cycle": ["c", "c", "c"], "phase": [1, 2, 3],
                      "mpg_lo95": [29.5, 19.8, 9.0], "mpg_hi95": [30.5, 20.4, 11.0],
                      "share_engine_map": [0.7, 0.1, 0.5], "share_fuel_meter": [0.3, 0.9, 0.5]})
    t = with_intervals(table, u)
    assert "above the model's 95 % interval [29.50, 30.50]" in t.loc[0, "interval_note"]
    assert "reaches beyond" in t.loc[1, "interval_note"]  # average inside, min 19.0 below 19.8
    assert t.loc[2, "interval_note"] == ""  # not measured: nothing to say
    d = dominant_inputs(u)
    assert list(d["dominant_input"]) == ["engine_map", "fuel_meter", "engine_map"]


def test_report_shows_intervals_and_the_sensitivity_chart():
    from reporting.build import error_chart_uri, uncertainty_section

    unc_table = pd.DataFrame({"test_weight": ["w"], "cycle": ["c"], "phase": [1], "mpg": [30.0],
                              "mpg_lo95": [29.0], "mpg_hi95": [31.0], "n_replicates": [10], "additivity": [1.0],
                              "share_engine_map": [0.6], "share_fuel_meter": [0.4]})
    sec = uncertainty_section(unc_table, {"w": 3000.0})
    assert sec["rows"][0]["weight"] == "w (3,000 lb)"
    assert sec["rows"][0]["dominant"] == "engine_map" and sec["rows"][0]["half_pct"] == "3.33"
    assert sec["chart"].startswith("data:image/png;base64,")
    table = unc_table.assign(mpg_avg=30.5, mpg_min=30.0, mpg_max=31.0, error_pct=-1.64, role="validation")
    assert error_chart_uri(table).startswith("data:image/png;base64,")
