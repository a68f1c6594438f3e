"""Tests of the reconstructed Malibu kit and its generator (kitgen).

Expected values come from the BRIEF (../shared/BRIEF.md: ratings, efficiency
level, inertia, offsets, fuel-meter ratio, accessory mean, test ranges), from
the generator's own parameter table (a synthetic truth the test recovers from
the written files), or from hand calculations given in the docstrings.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from kitgen import driveline_model as dm
from kitgen import engine_model as em
from kitgen import malibu
from kitgen.generators import engine_dyno, transmission_lab, vehicle
from kitgen.malibu_results import ALPHA_MPG, HELD_OUT_MPG, MEASURED_MPG

ROOT = Path(__file__).resolve().parent.parent
FEV = ROOT / "raw" / "fev" / "malibu"
EPA = ROOT / "raw" / "epa" / "malibu"
P = malibu.params()
MPH_MPS = 0.44704


def _csv(name: str) -> pd.DataFrame:
    lab = malibu.KIT_FILES[name][0] if name in malibu.KIT_FILES else "epa"
    return pd.read_csv(ROOT / "raw" / lab / "malibu" / name)


# ---------------------------------------------------------------------------
# committed outputs


def test_regeneration_is_byte_identical(tmp_path):
    """Generating into an empty folder gives exactly the committed files."""
    written = malibu.generate(tmp_path)
    assert len(written) == len(malibu.KIT_FILES) + 2
    for path in written:
        committed = ROOT / path.relative_to(tmp_path)
        assert committed.is_file(), f"{committed} is not committed"
        assert path.read_bytes() == committed.read_bytes(), f"{committed.name} differs from a fresh regeneration"


def test_command_line_writes_under_out(tmp_path):
    from kitgen.__main__ import main

    assert main(["malibu", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "raw" / "fev" / "malibu" / "engine_map.csv").is_file()
    assert (tmp_path / "raw" / "epa" / "malibu" / "provenance.yaml").is_file()
    # the measured part is never written by the generator
    assert not (tmp_path / "raw" / "epa" / "malibu" / "vehicle.yaml").exists()
    assert not (tmp_path / "raw" / "epa" / "malibu" / "test_results.csv").exists()


def test_kit_passes_validation():
    """pipeline.kit.schema.load_kit and pipeline.kit.readers.read accept every file of the kit."""
    from pipeline.kit.schema import KIT_FILES, load_kit
    from pipeline.kit.readers import read, validate

    kit = load_kit("malibu", root=ROOT)
    assert validate(kit) == []
    for kind in KIT_FILES:
        if kind == "vehicle":
            continue
        df, meta = read(kit, kind)
        assert len(df) > 0 and meta["sha256"]


# ---------------------------------------------------------------------------
# the engine truth against the BRIEF


def test_engine_truth_meets_brief_ratings_and_efficiency():
    """BRIEF: 259 Nm (within 1 %), 147 kW (within 2 %), peak brake efficiency 36-37 %.

    The BRIEF's BSFC range (about 235-240 g/kWh) comes from EPA runs whose efficiency and BSFC
    imply an LHV of about 41.7 MJ/kg (shared/data/PROVENANCE.md); on this map's 41.047 MJ/kg
    the same 36-37 % is 3600 / (eff x LHV) = 237.0-243.6 g/kWh, which is what is checked."""
    s = malibu.summary()
    assert abs(s["max_torque_Nm"] / 259.0 - 1) < 0.01
    assert abs(s["max_power_W"] / 147e3 - 1) < 0.02
    assert 0.36 <= s["peak_brake_efficiency"] <= 0.37
    assert 3600 / (0.37 * 41.047) <= s["min_bsfc_g_per_kWh"] <= 3600 / (0.36 * 41.047)
    assert s["min_bsfc_g_per_kWh"] == pytest.approx(3600 / (s["peak_brake_efficiency"] * 41.047), rel=1e-9)
    # the assumed peak speeds (BRIEF: this engine family peaks near 4400 and 6300 rpm)
    assert abs(s["max_torque_speed_rpm"] - 4400) <= 10
    assert abs(s["max_power_speed_rpm"] - 6300) <= 10


def test_max_torque_curve_power_peak_is_analytic():
    """The cubic tail makes dP/dN = 0 at the rated speed: P(6300 ± 50) < P(6300) = 147 kW
    (T(6300) = 147000 / (6300·2π/60) = 222.82 Nm by hand)."""
    t = em.max_torque_Nm(np.array([6250.0, 6300.0, 6350.0]), 259.0, 4400.0, 147e3, 6300.0, 212.4, 1000.0)
    power = t * np.array([6250.0, 6300.0, 6350.0]) * math.pi / 30
    assert t[1] == pytest.approx(222.817, abs=1e-3)
    assert power[1] == pytest.approx(147e3, rel=1e-12)
    assert power[0] < power[1] and power[2] < power[1]


def test_fuel_is_zero_at_or_below_motoring_and_rises_with_torque():
    """Physics invariants: no fuel at or below the motoring torque; fuel grows with load;
    brake efficiency stays in (0, 1)."""
    e = malibu.engine_parameters()
    for n in (650.0, 1000.0, 2500.0, 4000.0, 6500.0):
        t_mot = float(em.motoring_torque_Nm(e, n))
        assert t_mot < 0
        assert em.fuel_rate_g_per_s(e, n, t_mot) == pytest.approx(0.0, abs=1e-12)
        assert em.fuel_rate_g_per_s(e, n, t_mot - 10.0) == 0.0
        t = np.linspace(t_mot + 1.0, float(engine_dyno.max_torque(P, n)), 50)
        fuel = em.fuel_rate_g_per_s(e, n, t)
        assert np.all(np.diff(fuel) > 0)
        eta = em.brake_efficiency(e, n, t[t > 1.0])
        assert np.all((eta > 0) & (eta < 1))


def test_calibration_knobs_act_as_documented():
    """efficiency_scale divides the fuel at fixed IMEP; friction_scale raises motoring drag."""
    base = malibu.params()
    e0 = malibu.engine_parameters(base)
    e1 = malibu.engine_parameters({**base, "efficiency_scale": 1.05})
    e2 = malibu.engine_parameters({**base, "friction_scale": 1.2})
    f0 = em.fuel_rate_g_per_s(e0, 2000.0, 100.0)
    ratio = 1.05 / base["efficiency_scale"]  # from the kit's (calibrated) value to 1.05
    assert em.fuel_rate_g_per_s(e1, 2000.0, 100.0) == pytest.approx(f0 / ratio, rel=1e-12)
    assert em.motoring_torque_Nm(e2, 2000.0) < em.motoring_torque_Nm(e0, 2000.0)


# ---------------------------------------------------------------------------
# the written files against what the study had


def test_engine_map_test_plan():
    """BRIEF: none below 1000 rpm, denser 1000-3000 rpm; full-load points at every speed,
    3-5 derated (torque several % short, throttle below the car's full-load throttle);
    motoring rows (fuel 0, torque < 0, throttle 0) at every speed."""
    df = _csv("engine_map.csv")
    assert df["speed_rpm"].min() >= 1000.0
    fired = df[df["kind"] != "motoring"]
    per_krpm_low = ((fired["speed_rpm"] <= 3050)).sum() / 2.0
    per_krpm_high = ((fired["speed_rpm"] > 3050)).sum() / 3.5
    assert per_krpm_low > 1.5 * per_krpm_high
    fl = df[df["kind"] == "full_load"]
    derated = fl[fl["throttle_pct"] < P["full_load_throttle_pct"]]
    assert 3 <= len(derated) <= 5
    true_max = engine_dyno.max_torque(P, derated["speed_rpm"].to_numpy())
    short = 1 - derated["torque_Nm"].to_numpy() / true_max
    assert np.all((short > 0.03) & (short < 0.10))
    mot = df[df["kind"] == "motoring"]
    assert len(mot) == len(P["map_speeds_rpm"]) == len(fl)
    assert (mot["fuel_g_per_s"] == 0).all() and (mot["torque_Nm"] < 0).all() and (mot["throttle_pct"] == 0).all()


def test_wot_dyno_speeds_match_driveline():
    """Engine speed = v / r · i_g · 2.89 · 60/(2π) with the converter locked, r = 0.98 ·
    (0.2032 + 0.129) m = 0.32556 m (hand calculation for 215/60R16); the held speeds cover
    the derated speeds and the throttle is the car's full-load throttle."""
    df = _csv("wot_dyno.csv")
    assert malibu.rolling_radius_m() == pytest.approx(0.98 * (0.5 * 16 * 0.0254 + 0.215 * 0.60), rel=1e-12)
    ratio = np.array(P["gear_ratios"])[df["gear"] - 1] * 2.89
    expected = df["vehicle_speed_mph"] * MPH_MPS / 0.325556 * ratio * 60 / (2 * math.pi)
    assert np.allclose(df["engine_speed_rpm"], expected, rtol=0.005)
    assert df["engine_speed_rpm"].min() < min(P["derated_speeds_rpm"])
    assert df["engine_speed_rpm"].max() > max(P["derated_speeds_rpm"])
    assert (df["throttle_pct"] >= P["full_load_throttle_pct"]).all()


def test_spindown_implies_brief_inertia():
    """BRIEF: 0.2 kg·m² total. J = ∫T dt / Δω from ignition off to 500 rpm (own fit);
    the log passes below 500 rpm and the CAN torque is negative."""
    df = _csv("engine_spindown.csv")
    assert (df["torque_Nm"] < 0).all()
    assert df["speed_rpm"].max() >= 6000 and df["speed_rpm"].min() < 500
    i1 = int(np.flatnonzero(df["speed_rpm"].to_numpy() < 500)[0])
    t, n, q = (df[c].to_numpy()[: i1 + 1] for c in ("time_s", "speed_rpm", "torque_Nm"))
    impulse = np.trapezoid(q, t)
    d_omega = (n[-1] - n[0]) * 2 * math.pi / 60
    assert impulse / d_omega == pytest.approx(0.2, rel=0.01)


def test_transmission_stand_limits_and_physics():
    """BRIEF: 1st gear only up to 150 Nm; input 25-250 Nm, 500-5000 rpm; 37/93 °C, 5/10 bar.
    Total efficiency in (0, 1), lower with cold oil (same point)."""
    df = _csv("trans_efficiency.csv")
    assert df.loc[df["gear"] == 1, "input_torque_Nm"].max() < 151
    assert df["input_torque_Nm"].between(24, 251).all()
    assert df["input_speed_rpm"].between(495, 5005).all()
    assert set(df["oil_temp_C"]) == {37.0, 93.0} and set(df["line_pressure_bar"]) == {5.0, 10.0}
    eff = df["output_torque_Nm"] * df["output_speed_rpm"] / (df["input_torque_Nm"] * df["input_speed_rpm"])
    assert ((eff > 0) & (eff < 1)).all()
    key = ["gear", "line_pressure_bar", "in_n", "in_t"]
    d = df.assign(eff=eff, in_n=df["input_speed_rpm"].round(-2), in_t=df["input_torque_Nm"].round())
    pair = d.pivot_table(index=key, columns="oil_temp_C", values="eff").dropna()
    assert (pair[37.0] < pair[93.0]).mean() > 0.95
    # the truth's mesh efficiency is 0.96-0.99 at 93 C
    assert all(0.96 <= x <= 0.99 for x in P["mesh_efficiency"])


def test_spin_loss_ranges_and_pump_is_the_common_minimum():
    """BRIEF: spin losses from 500 rpm up to 3000-5000 rpm by gear, both pressures and
    temperatures; the lowest loss common to all gears is close to the pump loss (truth)."""
    df = _csv("trans_spin_loss.csv")
    top = df.groupby("gear")["input_speed_rpm"].max()
    assert top.min() >= 2990 and top.max() <= 5010 and top.nunique() > 1
    assert df["input_speed_rpm"].min() <= 505
    d = df.assign(n=df["input_speed_rpm"].round(-1))
    common = d[d["n"] <= top.min() + 5]
    lowest = common.groupby(["oil_temp_C", "line_pressure_bar", "n"])["loss_torque_Nm"].min().reset_index()
    pump = transmission_lab.trans_pump_loss_truth(P, lowest["oil_temp_C"], lowest["line_pressure_bar"], lowest["n"])
    truth_min = np.min([transmission_lab.trans_spin_loss_truth(P, g, lowest["oil_temp_C"], lowest["line_pressure_bar"],
                                                     lowest["n"]) for g in range(1, 7)], axis=0)
    # the file's common minimum is the truth's (noise sigma about 0.045 Nm; 0.2 Nm is 4.5 sigma) ...
    assert np.allclose(lowest["loss_torque_Nm"], truth_min, atol=0.2)
    # ... and within 15 % of the pump alone (5th gear's drag is small)
    assert np.all(truth_min < 1.15 * pump)
    # more loss in cold oil and at the higher pressure
    hot = df[(df["oil_temp_C"] == 93) & (df["line_pressure_bar"] == 5)]["loss_torque_Nm"].mean()
    cold = df[(df["oil_temp_C"] == 37) & (df["line_pressure_bar"] == 5)]["loss_torque_Nm"].mean()
    high_p = df[(df["oil_temp_C"] == 93) & (df["line_pressure_bar"] == 10)]["loss_torque_Nm"].mean()
    assert cold > hot and high_p > hot


def test_converter_file_only_has_the_tested_sweep():
    """BRIEF: converter points only for SR 0.35-1.0 at 2000 rpm input; torque ratio ≥ about 1
    and falling with SR; K rising with SR."""
    df = _csv("torque_converter.csv")
    assert df["speed_ratio"].between(0.35, 1.0).all()
    assert np.allclose(df["input_speed_rpm"], 2000.0, atol=10.0)
    tr = (df["output_torque_Nm"] / df["input_torque_Nm"]).to_numpy()
    k = (df["input_speed_rpm"] / np.sqrt(df["input_torque_Nm"])).to_numpy()
    low = df["speed_ratio"].to_numpy() < 0.8
    assert np.all(np.diff(tr[low]) < 0)
    assert np.all(np.diff(k) > 0)
    assert tr.min() > 0.95


def test_converter_truth_is_realistic():
    """Assumed: stall K 130-160 rpm/sqrt(Nm), torque ratio 1.9-2.1 at stall, 1 from coupling."""
    assert 130 <= dm.k_factor(0.0, P["tc_stall_k"], P["tc_capacity_exponent"]) <= 160
    assert 1.9 <= dm.torque_ratio(0.0, P["tc_stall_torque_ratio"], P["tc_coupling_speed_ratio"], 1.1) <= 2.1
    assert dm.torque_ratio(0.9, P["tc_stall_torque_ratio"], P["tc_coupling_speed_ratio"], 1.1) == 1.0


def test_line_pressure_log_shows_the_brief_pattern():
    """BRIEF: low in 4th and 6th, high in 5th under load, highest in 1st with the brake
    released, low at a stop with the brake applied; coasting (negative) torque is logged."""
    df = _csv("line_pressure.csv")
    assert (df["engine_torque_Nm"] < 0).any()
    first_released = df[(df["gear"] == 1) & (df["brake"] == 0)]["line_pressure_bar"].mean()
    first_stopped = df[(df["gear"] == 1) & (df["brake"] == 1) & (df["engine_torque_Nm"] > 10)]["line_pressure_bar"]
    loaded = df[(df["brake"] == 0) & (df["engine_torque_Nm"] > 100)].groupby("gear")["line_pressure_bar"].mean()
    assert first_released > df.loc[df["gear"] > 1, "line_pressure_bar"].mean()
    assert first_stopped.mean() < first_released - 3
    assert loaded[5] > loaded[4] + 2 and loaded[5] > loaded[6] + 2


def test_coastdown_implies_brief_offsets():
    """BRIEF: 2.50 N off A and 0.750 N/(m/s) off B. Own inversion: over 10 s windows,
    [m (v1 - v0) + ∫(A + Bv + Cv² + F_spin) dt] / T = ΔA + ΔB (∫v dt)/T, least squares,
    with m = 1.015 · 1814.37 kg and the generator's modelled spin force."""
    df = _csv("coastdown_drive.csv")
    assert (df["test_weight"] == "emissions").all()
    assert df["vehicle_speed_mph"].max() > 79 and df["vehicle_speed_mph"].min() < 11
    t = df["time_s"].to_numpy()
    v = df["vehicle_speed_mph"].to_numpy() * MPH_MPS
    g = df["gear"].to_numpy()
    a, b, c = 38.08 * 4.4482216152605, 0.2259 * 4.4482216152605 / MPH_MPS, 0.01944 * 4.4482216152605 / MPH_MPS**2
    m = 1.015 * 4000 * 0.45359237
    f = a + b * v + c * v**2 + np.array([vehicle.coastdown_spin_force_N(P, x, int(y)) for x, y in zip(v, g)])
    rows, rhs = [], []
    edges = np.arange(0, t.size, 100)
    for i0, i1 in zip(edges[:-1], edges[1:]):
        s = slice(i0, i1 + 1)
        dt = t[i1] - t[i0]
        rows.append([1.0, np.trapezoid(v[s], t[s]) / dt])
        rhs.append((m * (v[i1] - v[i0]) + np.trapezoid(f[s], t[s])) / dt)
    (da, db), *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    assert da == pytest.approx(2.50, abs=0.25)
    assert db == pytest.approx(0.750, abs=0.015)


def test_shift_points_monotone_with_hysteresis():
    """Shift speeds non-decreasing in pedal; each downshift below the upshift of its pair."""
    df = _csv("shift_points.csv")
    assert sorted(df["pedal_pct"].unique()) == list(range(0, 101, 10))
    for (_, fg, tg), grp in df.groupby(["direction", "from_gear", "to_gear"]):
        assert np.all(np.diff(grp.sort_values("pedal_pct")["vehicle_speed_mph"]) >= 0)
    up = df[df["direction"] == "up"].set_index(["from_gear", "pedal_pct"])["vehicle_speed_mph"]
    down = df[df["direction"] == "down"].assign(low=lambda d: d["to_gear"]).set_index(["low", "pedal_pct"])
    assert (down["vehicle_speed_mph"] < up.reindex(down.index)).all()
    assert len(up) == 5 * 11 and len(down) == 5 * 11


def test_accessory_mean_is_brief_491_W():
    """BRIEF: 491 W averaged over the 4,000 lb tests (time-weighted, trapezoidal per test),
    within 0.5 %; higher in the first minutes of UDDS and LA92."""
    df = _csv("accessory_load.csv")
    emis = df[df["test_weight"] == "emissions"]
    energy = duration = 0.0
    for _, g in emis.groupby("test_id"):
        energy += np.trapezoid(g["voltage_V"] * g["current_A"], g["time_s"])
        duration += g["time_s"].iloc[-1] - g["time_s"].iloc[0]
    assert energy / duration == pytest.approx(491.0, rel=0.005)
    power = df["voltage_V"] * df["current_A"]
    for cyc in ("udds", "la92"):
        sel = df["cycle"] == cyc
        assert power[sel & (df["time_s"] < 180)].mean() > power[sel & (df["time_s"] > 600)].mean() + 50
    assert set(df.loc[df["test_weight"] == "emissions", "cycle"]) == {"udds", "hwfet", "us06", "la92"}


def test_fuel_meter_ratio_is_brief():
    """BRIEF: meter read 96.56 % of bag fuel, R² 0.9999 (fit through the origin;
    R² against the mean of the meter readings)."""
    df = _csv("fuel_meter.csv")
    b, y = df["bag_fuel_g"].to_numpy(), df["meter_fuel_g"].to_numpy()
    r = b @ y / (b @ b)
    r2 = 1 - np.sum((y - r * b) ** 2) / np.sum((y - y.mean()) ** 2)
    assert round(r, 4) == 0.9656
    assert r2 >= 0.9999
    assert set(df["test_weight"]) == {"emissions", "fuel_economy"}


# ---------------------------------------------------------------------------
# the measured part and the provenance


def test_test_results_are_the_brief_table():
    """test_results.csv is the BRIEF's 4,000 lb table (e.g. UDDS phase 2 average 26.01 mpg, n_tests
    empty) plus its held-out 3,625 lb table (one set of tests: n_tests 1, min = avg = max, e.g.
    UDDS phase 1 30.40 mpg; no LA92 at that weight), every row naming its BRIEF table."""
    df = pd.read_csv(EPA / "test_results.csv", keep_default_na=False)
    assert list(df.columns) == ["test_weight", "cycle", "phase", "lab", "n_tests", "mpg_min", "mpg_avg", "mpg_max",
                                "source"]
    em = df[df["test_weight"] == "emissions"]
    fe = df[df["test_weight"] == "fuel_economy"]
    assert len(em) + len(fe) == len(df)
    assert (em["n_tests"] == "").all() and (fe["n_tests"] == "1").all()
    got = {(r.test_weight, r.cycle, int(r.phase)): (r.mpg_min, r.mpg_avg, r.mpg_max) for r in em.itertuples()}
    assert got == MEASURED_MPG
    assert got[("emissions", "udds", 2)] == (24.97, 26.01, 26.03)
    held = {(r.test_weight, r.cycle, int(r.phase)): (r.mpg_min, r.mpg_avg, r.mpg_max) for r in fe.itertuples()}
    assert held == {k: (v, v, v) for k, v in HELD_OUT_MPG.items()}
    assert held[("fuel_economy", "udds", 1)] == (30.40, 30.40, 30.40)
    assert not (fe["cycle"] == "la92").any()
    assert em["source"].str.contains("4000 lb").all()
    assert fe["source"].str.contains("Held-out results at 3625 lb").all()


def test_reference_models_are_the_brief_alpha_table():
    """reference_models.csv is ALPHA's model mpg of the BRIEF's held-out section at both weights
    (e.g. 4,000 lb UDDS phase 1 29.55 mpg, -1.10 %; 3,625 lb HWFET 45.92 mpg, -0.10 %)."""
    df = pd.read_csv(EPA / "reference_models.csv")
    assert list(df.columns) == ["model", "test_weight", "cycle", "phase", "mpg", "published_error_pct", "source"]
    assert (df["model"] == "ALPHA").all() and df["source"].str.contains("Held-out results").all()
    got = {(r.test_weight, r.cycle, int(r.phase)): (r.mpg, r.published_error_pct) for r in df.itertuples()}
    assert got == ALPHA_MPG
    assert got[("emissions", "udds", 1)] == (29.55, -1.10)
    assert got[("fuel_economy", "hwfet", 1)] == (45.92, -0.10)


def test_vehicle_yaml_agrees_with_the_parameter_table():
    """The hand-written vehicle.yaml and the generator's table state the same numbers."""
    y = yaml.safe_load((EPA / "vehicle.yaml").read_text())
    assert y["transmission"]["gear_ratios"]["value"] == P["gear_ratios"]
    assert y["transmission"]["final_drive_ratio"]["value"] == P["final_drive_ratio"]
    assert y["engine"]["idle_speed_rpm"]["value"] == P["idle_speed_rpm"]
    assert y["engine"]["displacement_L"]["value"] == P["displacement_L"]
    assert y["engine"]["full_load_throttle_pct"]["value"] == P["full_load_throttle_pct"]
    assert y["engine"]["idle_fuel_g_per_s"]["value"] == round(malibu.idle_fuel_meter_g_per_s(), 4)
    assert y["tire"]["rolling_radius_m"]["value"] == pytest.approx(malibu.rolling_radius_m(), abs=5e-7)
    assert y["tire"]["size"]["value"] == P["tire_size"]
    em_tw = y["test_weights"]["emissions"]
    assert em_tw["etw_lb"]["value"] == P["emissions_etw_lb"]
    assert em_tw["target_A_lbf"]["value"] == P["emissions_target_A_lbf"]
    assert em_tw["target_B_lbf_per_mph"]["value"] == P["emissions_target_B_lbf_per_mph"]
    assert em_tw["target_C_lbf_per_mph2"]["value"] == P["emissions_target_C_lbf_per_mph2"]
    assert y["test_weights"]["fuel_economy"]["etw_lb"]["value"] == P["fuel_economy_etw_lb"]
    assert y["fuels"]["map"]["lhv_MJ_per_kg"]["value"] == P["map_fuel_lhv_MJ_per_kg"]
    assert y["fuels"]["vehicle"]["lhv_MJ_per_kg"]["value"] == P["vehicle_fuel_lhv_MJ_per_kg"]
    assert y["accessories"]["alternator_efficiency"]["value"] == P["alternator_efficiency"]
    for cyc, phases in P["cycle_phases_s"].items():
        assert y["cycles"][cyc]["phases_s"]["value"] == phases
        if cyc in P["cycle_phase_of_segment"]:
            assert y["cycles"][cyc]["phase_of_segment"]["value"] == P["cycle_phase_of_segment"][cyc]
    # every scalar names its source; nothing reconstructed passes for measured
    for key in ("idle_fuel_g_per_s", "full_load_throttle_pct"):
        assert y["engine"][key]["source"].startswith(("assumed:", "reconstructed:"))
    assert y["tire"]["rolling_radius_m"]["source"].startswith("assumed:")


def test_provenance_lists_every_file_and_the_parameter_table():
    """provenance.yaml: one entry per kit file, every generated file reconstructed with a
    notice, and exactly the generator's parameter table (origin brief or assumed)."""
    prov = yaml.safe_load((EPA / "provenance.yaml").read_text())
    from pipeline.kit.schema import KIT_FILES

    names = {fname for _, fname in KIT_FILES.values()}
    assert set(prov["files"]) == names
    for name in malibu.KIT_FILES:
        entry = prov["files"][name]
        assert entry["status"] == "reconstructed" and entry["notice"].startswith("reconstructed")
    assert prov["files"]["test_results.csv"]["status"] == "measured"
    rows = prov["parameters"]
    assert [r["name"] for r in rows] == [p.name for p in malibu.PARAMETERS]
    assert [r["value"] for r in rows] == [p.value for p in malibu.PARAMETERS]
    for r in rows:
        assert r["origin"] in ("brief", "assumed")
        assert r["reason"] if r["origin"] == "assumed" else r["source"].startswith("BRIEF")
    assert prov["files"]["reference_models.csv"]["status"] == "published"
    # the one calibration the simulator issue allows: a global engine parameter, declared with the
    # results it was fitted to (every 4,000 lb phase, never the 3,625 lb ones)
    assert [c["parameter"] for c in prov["calibration"]] == ["efficiency_scale"]
    assert prov["calibration"][0]["value"] == malibu.params()["efficiency_scale"]
    assert prov["calibration"][0]["fitted_to"] == [{"test_weight": "emissions"}]


def test_recorded_calibration_is_the_least_squares_factor():
    """The recorded factor is least_squares_scale of the recorded 'before' errors (to its 4 decimals)."""
    from kitgen.calibrate import least_squares_scale

    c = malibu.CALIBRATION[0]
    before = [float(x.split()[-1]) for x in c["before_pct"].split(",")]
    k = least_squares_scale([1 + e / 100 for e in before], [1.0] * len(before))
    assert c["value"] == pytest.approx(k, abs=5e-5)
    # 'after' is what that factor predicts (mpg scales exactly with efficiency_scale)
    after = [float(x.split()[-1]) for x in c["predicted_after_pct"].split(",")]
    np.testing.assert_allclose(after, [100 * ((1 + e / 100) * c["value"] - 1) for e in before], atol=0.02)


def test_readme_shows_every_parameter():
    text = (EPA / "README.md").read_text()
    for p in malibu.PARAMETERS:
        assert f"`{p.name}`" in text
    assert "efficiency_scale" in text and "friction_scale" in text


def test_parameter_table_rejects_silent_assumptions():
    from kitgen.parameters import Param

    with pytest.raises(ValueError):
        Param("x_Nm", 1.0, "Nm", "assumed", "assumed")
    with pytest.raises(ValueError):
        Param("x_Nm", 1.0, "Nm", "guess", "somewhere")


# ---------------------------------------------------------------------------
# the reusable models against analytical solutions


def test_walther_viscosity_passes_through_its_data_sheet_points():
    """ASTM D341 through (40 °C, 29.5 cSt) and (100 °C, 6.0 cSt) returns them, and falls with temperature."""
    nu = dm.atf_viscosity_cSt(np.array([40.0, 100.0, 37.0, 93.0]), 29.5, 6.0)
    assert nu[0] == pytest.approx(29.5, rel=1e-10) and nu[1] == pytest.approx(6.0, rel=1e-10)
    assert nu[2] > nu[0] > nu[3] > nu[1]


def test_integrators_match_constant_force_solutions():
    """Constant force: v(t) = v0 - F t / m (coastdown with only A); constant torque:
    N(t) = N0 + (60/2π) T t / J (spin-down). Hand: 1000 N on 1000 kg from 20 m/s stops after 20 s;
    -60 Nm on 0.2 kg·m² from 3000 rpm: 3000 / (60/2π · 300) = 1.047 s."""
    t, v = dm.coastdown(20.0, 0.0, 0.1, 1000.0, lambda _v: 1000.0)
    assert np.allclose(v, 20.0 - t, atol=1e-9)
    assert t[-1] == pytest.approx(19.9, abs=1e-9)
    t, n = em.spindown(3000.0, 0.2, lambda _n: -60.0, 0.001)
    assert np.allclose(n, 3000.0 - 60.0 / (2 * math.pi) * 300.0 * t, atol=1e-6)
    assert t[-1] == pytest.approx(3000.0 / (60.0 / (2 * math.pi) * 300.0), abs=0.0015)


def test_pump_loss_grows_with_pressure_and_speed_and_is_the_hydraulic_work():
    """At 0 rpm extrapolated the pressure term is D p / (2π η): 11 cm³ · 10 bar / (2π · 0.85)
    = 1.1e-5 m³ · 1e6 Pa / 5.341 = 2.060 Nm (hand calculation)."""
    assert dm.pump_loss_Nm(0.0, 10.0, 1.0, 11.0, 0.85, 0.08, 0.1) == pytest.approx(2.0596, abs=1e-3)
    t = dm.pump_loss_Nm(np.array([1000.0, 2000.0]), np.array([[5.0], [10.0]]), 1.0, 11.0, 0.85, 0.08, 0.1)
    assert np.all(np.diff(t, axis=0) > 0) and np.all(np.diff(t, axis=1) > 0)
