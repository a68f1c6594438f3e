"""The simulator against analytical solutions, hand calculations and physics invariants.

All runs use the synthetic derived inputs of ``tests/simfixtures.py`` (five
gears, analytic maps) and the EPA schedules of the shared mirror; nothing
here depends on the pipeline. The compiled core is shared (numba cache) and
the four-cycle runs are made once per module.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import simfixtures as fx
from datapaths import require_cycles_mirror
from simulate.params import SimulationParameters
from simulate import core, inputs, results
from simulate.inputs import MPH_TO_MPS, RPM_TO_RADPS

CYCLES = ("udds", "hwfet", "us06", "la92")
LOSS_TERMS = ("converter_loss_J", "lockup_clutch_loss_J", "shift_clutch_loss_J", "gear_loss_J",
              "spin_loss_J", "pump_loss_J", "road_load_A_J", "road_load_B_J", "road_load_C_J", "brake_J",
              "accessory_J", "engine_motoring_work_J")


@pytest.fixture(scope="module")
def derived_dir(tmp_path_factory):
    return fx.write_derived(tmp_path_factory.mktemp("derived"))


def _model(derived_dir, **kw):
    p = SimulationParameters(**kw)
    d = inputs.load_derived(derived_dir, fx.SETUP, p)
    return d.model(fx.SETUP, "heavy", p), p, d


@pytest.fixture(scope="module")
def runs(derived_dir):
    """Every cycle at the default step and at half of it, for both strategies."""
    require_cycles_mirror()  # fails, never skips, without the schedules
    out = {}
    for strategy in ("alphashift", "table"):
        for step in (0.01, 0.005):
            p = SimulationParameters(step_s=step, shift_strategy=strategy)
            d = inputs.load_derived(derived_dir, fx.SETUP, p)
            out[strategy, step] = results.simulate_vehicle(d, fx.SETUP, p, fx.CYCLES_MIRROR)
    return out


# ---------------------------------------------------------------- analytical cases

def test_coast_in_neutral_matches_closed_form_road_load(derived_dir):
    """Coast from 60 mph, brakes off, in neutral: m dv/dt = −(A + Bv + Cv²).

    Closed form with D = 4AC − B² > 0 (here D = 4·140·0.42 − 2² = 231.2):
    t(v) = 2m/√D · [atan((2Cv₀+B)/√D) − atan((2Cv+B)/√D)], so
    v(t) = (√D · tan(atan((2Cv₀+B)/√D) − t√D/(2m)) − B) / (2C), and the stop time
    T = 2m/√D · [atan((2Cv₀+B)/√D) − atan(B/√D)].
    m = 3500 lb · 0.45359237 · 1.015 = 1611.4 kg.
    """
    model, p, _ = _model(derived_dir)
    a, b, c = fx.ROAD_LOAD
    m = fx.ETW_LB * inputs.LB_TO_KG * 1.015
    v0 = 60 * MPH_TO_MPS
    rd = math.sqrt(4 * a * c - b * b)
    th0 = math.atan((2 * c * v0 + b) / rd)
    t_stop = 2 * m / rd * (th0 - math.atan(b / rd))
    n = int(t_stop) + 20
    opts = core.default_options(v0_mps=v0, brakes=False, neutral=True, trace_every=1)
    run = results.simulate_run(model, 1.0, np.zeros(n + 1), [0.0, float(n)], opts=opts)
    tr = run.trace
    moving = tr["speed_mps"] > 1.0
    t = tr.loc[moving, "time_s"].to_numpy()
    v_exact = (rd * np.tan(th0 - t * rd / (2 * m)) - b) / (2 * c)
    np.testing.assert_allclose(tr.loc[moving, "speed_mps"].to_numpy(), v_exact, rtol=2e-3)
    t_sim = tr.loc[tr["speed_mps"] <= 0.0, "time_s"].iloc[0]
    assert abs(t_sim - t_stop) < 0.05
    # distance against the integral of the closed form (trapezoid on the exact v at 0.01 s)
    tt = np.arange(0.0, t_stop, 0.01)
    d_exact = np.trapezoid((rd * np.tan(th0 - tt * rd / (2 * m)) - b) / (2 * c), tt)
    assert run.acc["distance_m"].sum() == pytest.approx(d_exact, rel=2e-3)
    # with no drive, the road load absorbs the car's kinetic energy exactly
    assert run.acc["road_load_A_J"].sum() + run.acc["road_load_B_J"].sum() + run.acc["road_load_C_J"].sum() \
        == pytest.approx(0.5 * m * v0**2, rel=1e-9)


def _steady_fuel_by_hand(speed_mps, gear, oil_temp_C, slip_rpm):
    """Steady cruise in a locked (slipping) gear from the fixture's closed forms.

    Wheel torque T_out = (A + Bv + Cv²) r; gear input T_g = T_out / (η G);
    T_in = T_g + T_spin(p, n_t) − T_pump(p, n_t) (the gearbox's own drag); the converter
    at SR > 0.85 has TR = 1, and the oil pump turns with the impeller at engine speed, so
    the engine makes T_e = T_in + T_pump(p, n_e) + P_acc/ω_e;
    n_e = n_t + slip; p = 5 + 7 T_e/200 couples spin loss back to T_e (fixed point);
    fuel = k (n_e/1000)(T_e − T_mot).
    """
    a, b, c = fx.ROAD_LOAD
    g = fx.GEAR_RATIOS[gear - 1] * fx.FINAL_DRIVE
    w = (oil_temp_C - fx.TEMPS_C[0]) / (fx.TEMPS_C[1] - fx.TEMPS_C[0])
    eta = fx.EFF_COLD + min(max(w, 0), 1) * (fx.EFF_WARM - fx.EFF_COLD)
    t_out = (a + b * speed_mps + c * speed_mps**2) * fx.RADIUS_M
    n_t = g * speed_mps / fx.RADIUS_M / RPM_TO_RADPS
    n_e = n_t + slip_rpm
    t_e = 0.0
    for _ in range(50):
        p = float(fx.line_pressure_bar(t_e))
        t_in = t_out / (eta * g) + float(fx.spin_loss_Nm(oil_temp_C, p, n_t) - fx.pump_loss_Nm(oil_temp_C, p, n_t))
        t_e = t_in + float(fx.pump_loss_Nm(oil_temp_C, p, n_e)) + fx.ENGINE_LOAD_W / (n_e * RPM_TO_RADPS)
    return float(fx.fuel_g_per_s(n_e, t_e)), t_e, n_e


def test_steady_cruise_fuel_matches_hand_calculation(derived_dir):
    """50 mph cruise, oil at 65 °C (half way between the tested 40 and 90 °C): fuel per the maps.

    Expected value: :func:`_steady_fuel_by_hand` (the fixture's closed forms,
    not the simulator's lookups); the lockup clutch holds its 30 rpm slip.
    """
    model, p, _ = _model(derived_dir, oil_temp_C=65.0)
    v = 50 * MPH_TO_MPS
    n = 90
    opts = core.default_options(v0_mps=v, trace_every=10)
    run = results.simulate_run(model, 1.0, np.full(n + 1, v), [0.0, float(n)], opts=opts)
    last = run.trace.loc[run.trace["time_s"] >= n - 20]
    gear = int(last["gear"].iloc[-1])
    assert (last["gear"] == gear).all() and (last["lockup"] == 1).all()
    expected, t_e, n_e = _steady_fuel_by_hand(v, gear, 65.0, p.lockup.slip_target_rpm)
    assert last["engine_speed_rpm"].mean() == pytest.approx(n_e, rel=1e-3)
    assert last["engine_torque_Nm"].mean() == pytest.approx(t_e, rel=2e-3)
    assert last["fuel_g_per_s"].mean() == pytest.approx(expected, rel=2e-3)
    assert last["speed_mps"].mean() == pytest.approx(v, abs=0.01)


def test_oil_pump_turns_with_the_engine_at_a_stop_in_drive(derived_dir):
    """At rest in drive, brake on, idling: the pump still turns with the impeller.

    Hand calculation from the fixture's closed forms: oil at 93 °C is held at the
    90 °C table (cold factor 1); line pressure with the brake on at a stop 4 bar
    (``brake_at_stop_bar``); engine at idle, 700 rpm. T_pump = 1 + 0.1·4 + 0.0005·700
    = 1.75 Nm; P = 1.75 · 700 π/30 = 128.28 W. (Charged at turbine speed, as before
    the fix, it would be 0 W: the turbine stands still.)
    """
    model, _, _ = _model(derived_dir)
    n = 30
    run = results.simulate_run(model, 1.0, np.zeros(n + 1), [0.0, 20.0, float(n)],
                               opts=core.default_options(trace_every=10))
    settled = run.acc.iloc[1]
    assert (run.trace.loc[run.trace["time_s"] >= 20.0, "speed_mps"] == 0.0).all()
    assert settled["pump_loss_J"] / settled["time_s"] == pytest.approx(1.75 * 700.0 * math.pi / 30.0, rel=5e-3)


def test_lockup_stays_open_at_full_pedal(derived_dir):
    """A full-pedal standing start passes through every gear from the lockup gear up, above the lockup
    speed, but the pedal (100 % > lockup.max_pedal_pct 70 %) keeps the converter open throughout:
    lockup time 0 (before the pedal condition it was locked about half the run in third and above)."""
    from simulate import performance

    model, p, _ = _model(derived_dir)
    ss = performance.standing_start(model, 40.0)
    eligible = (ss["gear"] >= p.lockup.min_gear) & (ss["speed_mps"] >= p.lockup.min_speed_mph * MPH_TO_MPS)
    assert eligible.mean() > 0.5
    assert (ss.loc[eligible, "lockup"] == 0.0).all()


def test_full_pedal_torque_builds_up_with_the_manifold_filling_time(derived_dir):
    """Full pedal from idle: the engine torque follows the max-torque curve with τ = 2.2 rev · 60 / n.

    Bounds by hand: the engine stays below 1000 rpm for the first 0.05 s (it starts at the
    700 rpm idle), so the command has closed at most 1 − exp(−0.05 · 1000 / 132) = 31.5 % of
    the step; with the idle governor's ~10 Nm that is under half the 158 Nm max torque at
    700 rpm. By 1 s (n ≥ 700 rpm throughout, so ≥ 5.3 time constants) it is within 1 % of the
    curve. (Before the fix the full curve was delivered on the first step.)
    """
    from simulate import performance

    model, _, _ = _model(derived_dir)
    ss = performance.standing_start(model, 2.0)
    early = ss.loc[(ss["time_s"] > 0.0) & (ss["time_s"] <= 0.05)]
    assert (early["engine_torque_Nm"] < 0.5 * fx.max_torque_Nm(early["engine_speed_rpm"])).all()
    at_1s = ss.loc[(ss["time_s"] - 1.0).abs().idxmin()]
    assert at_1s["engine_torque_Nm"] == pytest.approx(float(fx.max_torque_Nm(at_1s["engine_speed_rpm"])), rel=0.01)


def test_full_pedal_upshifts_keep_the_engine_below_the_strategy_speed_limit(derived_dir):
    """alphashift's upper limit (0.9 × the map's 6500 rpm top = 5850 rpm) holds for the engine itself.

    At full pedal the open converter slips a few hundred rpm, and the engine climbs about
    150 rpm per 0.1 s decision interval; a limit checked on the slip-free gear speed let the
    engine reach 6194 rpm in this run (and 6,415 rpm in the Malibu's 1→2 shift). Allowed:
    0.5 % over the limit (one step's rise after the decision).
    """
    from simulate import performance

    model, _, _ = _model(derived_dir)
    ss = performance.standing_start(model, 40.0)
    limit = model.scalars.shift_max_engine_speed_rpm
    assert limit == pytest.approx(0.9 * 6500.0)
    assert ss["gear"].max() >= 4
    assert ss["engine_speed_rpm"].max() <= 1.005 * limit


def test_upshifts_at_full_pedal_reduce_torque_but_not_fuel(derived_dir):
    """On the first step of each full-pedal upshift the engine gives (1 − 0.3) of its full-load torque,
    while the map fuel is that of the unreduced torque (spark retard keeps air and fuel).

    Expected by hand from the fixture: T = 0.7 · T_max(n) with T_max = 150 + 80(1 − ((n − 4000)/3500)²);
    fuel = 0.0056 · n/1000 · (T/0.7 + 30) g/s (bilinear interpolation is exact for this map).
    """
    from simulate import performance

    model, p, _ = _model(derived_dir)
    assert p.upshift_torque_reduction_pct == 30.0
    ss = performance.standing_start(model, 40.0).reset_index(drop=True)
    first = ss.index[ss["gear"].diff() > 0]
    assert len(first) >= 3
    rows = ss.loc[first]
    t_full = fx.max_torque_Nm(rows["engine_speed_rpm"].to_numpy())
    np.testing.assert_allclose(rows["engine_torque_Nm"].to_numpy(), 0.7 * t_full, rtol=0.02)
    np.testing.assert_allclose(rows["fuel_map_g_per_s"].to_numpy(),
                               fx.fuel_g_per_s(rows["engine_speed_rpm"].to_numpy(), rows["engine_torque_Nm"] / 0.7),
                               rtol=1e-6)


def test_full_pedal_launch_cannot_beat_the_power_bound(derived_dir):
    """0-60 mph at full pedal takes at least ½ m v² / P_max (all rated power into kinetic energy)."""
    from simulate import performance

    model, p, _ = _model(derived_dir)
    perf = performance.performance_times(model)
    m = model.scalars.mass_kg
    bound = 0.5 * m * (60 * MPH_TO_MPS) ** 2 / model.scalars.rated_power_W
    assert perf["t_0_60_mph_s"] > bound
    assert perf["t_0_60_mph_s"] < 4 * bound  # and it does get there
    assert perf["t_30_50_mph_s"] > 0 and perf["t_50_70_mph_s"] > perf["t_30_50_mph_s"] * 0.8
    # quarter mile: slower than constant acceleration at the 0-60 average
    a_avg = 60 * MPH_TO_MPS / perf["t_0_60_mph_s"]
    assert perf["quarter_mile_s"] > math.sqrt(2 * 402.336 / (4 * a_avg))
    assert perf["quarter_mile_mph"] > 60


# ---------------------------------------------------------------- the four cycles

def test_energy_closes_on_every_cycle_and_phase(runs):
    """|closure − 100| ≤ 0.01 % on every run and phase (issue 6; ALPHA reports ~0.016 %)."""
    for key, vr in runs.items():
        c = vr.audit["energy_conservation_pct"].to_numpy()
        assert np.all(np.abs(c - 100.0) <= 0.01), (key, c)
        assert set(vr.audit["cycle"]) == set(CYCLES)


def test_losses_are_losses(runs):
    """Every loss and road-load term is non-negative per phase; the engine is less than 100 % efficient."""
    for key, vr in runs.items():
        a = vr.audit
        for term in LOSS_TERMS:
            assert (a[term] >= -1e-6 * a["engine_positive_work_J"]).all(), (key, term)
        assert (a["engine_loss_J"] > 0).all()
        assert (a["fuel_energy_J"] > a["engine_brake_work_J"]).all()
        # fuel energy is map fuel plus the reported transient terms, times the LHV
        r = vr.results
        assert np.allclose(r["fuel_g"], r["fuel_map_g"] + r["fuel_accel_g"] + r["fuel_tipin_g"])


def test_halving_the_step_changes_each_cycles_fuel_by_less_than_a_tenth_percent(runs):
    """Issue 6: halving the default 0.01 s step changes any cycle's fuel by < 0.1 %."""
    for strategy in ("alphashift", "table"):
        f1 = runs[strategy, 0.01].results.groupby("cycle")["fuel_g"].sum()
        f2 = runs[strategy, 0.005].results.groupby("cycle")["fuel_g"].sum()
        change = (100 * (f2 / f1 - 1)).abs()
        assert (change < 0.1).all(), (strategy, change.to_dict())


def test_driver_stays_within_2_mph_for_99_percent_of_each_cycle(runs):
    for key, vr in runs.items():
        for cyc in CYCLES:
            run = next(r for r in vr.runs if r.cycle == cyc)
            off = run.acc["time_off_trace_s"].sum() / run.acc["time_s"].sum()
            assert off <= 0.01, (key, cyc, off)


def _shift_times(trace):
    g = trace["gear"].to_numpy()
    return trace["time_s"].to_numpy()[1:][np.diff(g) != 0]


@pytest.mark.parametrize("strategy", ["alphashift", "table"])
def test_shifting_is_sensible(runs, strategy):
    """No hunting: at most 10 shifts in any 10 s; launch in first; top gear on the highway;
    first gear whenever stopped; engine never above the map's top speed."""
    vr = runs[strategy, 0.01]
    ng = len(fx.GEAR_RATIOS)
    for run in vr.runs:
        tr = run.trace
        ts = _shift_times(tr)
        if ts.size:
            in_window = np.searchsorted(ts, ts + 10.0, side="left") - np.arange(ts.size)
            assert in_window.max() <= 10, (run.cycle, in_window.max())
        stopped = (tr["speed_mps"] <= 0) & (tr["time_s"] > 5)
        assert (tr.loc[stopped, "gear"] <= 2).all(), run.cycle
        assert tr["engine_speed_rpm"].max() <= 6500 * 1.02
        assert int(tr["gear"].iloc[0]) == 1
    hwy = next(r for r in vr.runs if r.cycle == "hwfet").trace
    assert hwy["gear"].max() == ng
    # the shift counts reported are the shifts in the trace
    total = vr.results["upshifts"].sum() + vr.results["downshifts"].sum()
    assert total == sum(_shift_times(r.trace).size for r in vr.runs)


def test_table_strategy_upshifts_at_the_table_speed_at_full_pedal(derived_dir):
    """Full pedal maps to 100 % pedal; the fixture table upshifts from gear g at 28·g mph."""
    model, p, _ = _model(derived_dir, shift_strategy="table")
    opts = core.default_options(wot_start_s=0.0, trace_every=1)
    run = results.simulate_run(model, 1.0, np.zeros(61), [0.0, 60.0], opts=opts)
    tr = run.trace
    g = tr["gear"].to_numpy()
    for gear in (1, 2):
        i = np.flatnonzero((g[:-1] == gear) & (g[1:] == gear + 1))[0]
        v_mph = tr["speed_mps"].iloc[i + 1] / MPH_TO_MPS  # the speed the decision saw
        # decisions come every 0.1 s, so the speed may pass the line by one decision interval
        assert 28 * gear <= v_mph + 1e-9 < 28 * gear + 0.1 * 9.81 / MPH_TO_MPS, (gear, v_mph)


def test_transient_terms_switch_off_and_report_separately(derived_dir, runs):
    model, p, d = _model(derived_dir, transient_fuel={"accel_enabled": False, "tipin_enabled": False})
    off = results.simulate_vehicle(d, fx.SETUP, p, fx.CYCLES_MIRROR, only={"heavy": ["us06"]}).results
    on = runs["alphashift", 0.01].results
    on = on.loc[on["cycle"] == "us06"]
    assert (off["fuel_accel_g"] == 0).all() and (off["fuel_tipin_g"] == 0).all()
    assert on["fuel_accel_g"].sum() > 0 and on["fuel_tipin_g"].sum() > 0
    assert on["fuel_g"].sum() > off["fuel_g"].sum()


def test_same_inputs_same_results(derived_dir, runs):
    model, p, d = _model(derived_dir)
    again = results.simulate_vehicle(d, fx.SETUP, p, fx.CYCLES_MIRROR, only={"heavy": ["udds"]})
    first = runs["alphashift", 0.01]
    a = results.format_table(again.results)
    b = results.format_table(first.results.loc[first.results["cycle"] == "udds"])
    assert a == b


def test_tip_in_fuel_is_per_litre_of_the_engine_unless_the_kit_sets_it(derived_dir, tmp_path):
    """The default wall film is 0.06 g/L x the engine's displacement (0.15 g for 2.5 L, as it was
    sized): 0.12 g for the fixture's 2.0 L engine and 0.072 g for a 1.2 L one; a kit's own
    ``tipin_fuel_g`` replaces it whatever the engine; without a displacement the default cannot
    apply and the run is refused naming engine.nc's attribute."""
    _, p, d = _model(derived_dir)
    assert d.model(fx.SETUP, "heavy", p).scalars.tipin_fuel_g == pytest.approx(0.12, rel=1e-12)
    small = fx.engine_dataset()
    small.attrs["displacement_L"] = 1.2
    assert inputs.tipin_fuel_g(p, small.attrs) == pytest.approx(0.072, rel=1e-12)
    assert inputs.tipin_fuel_g(SimulationParameters(), {"displacement_L": 2.5}) == 0.15
    own = SimulationParameters(transient_fuel={"tipin_fuel_g": 0.2})
    d_own = inputs.load_derived(derived_dir, fx.SETUP, own)
    assert d_own.model(fx.SETUP, "heavy", own).scalars.tipin_fuel_g == 0.2
    assert inputs.tipin_fuel_g(own, {}) == 0.2
    with pytest.raises(inputs.InputError, match=r"engine.nc, column 'displacement_L'.*tipin_fuel_g_per_L"):
        inputs.tipin_fuel_g(p, {"idle_speed_rpm": 700.0})


def test_decel_fuel_cut_tip_in_and_idle_flare(derived_dir):
    """Hold 40 mph, slow at 1 m/s² to rest, idle.

    Expected from the parameters: fuel is cut (zero fuel, motoring torque) during the lift;
    each cut longer than tipin_min_cut_s adds the tip-in fuel (0.06 g/L x 2.0 L = 0.12 g) once fuel resumes (the
    coast downshifts open the lockup clutch, so the engine drops out of the cut-off band and
    back: the cuts are counted from the trace);
    crossing 3 mph raises the idle target to idle + flare_rpm (700 + 150 rpm) for
    flare_duration_s, back to idle over as long again.
    """
    model, p, _ = _model(derived_dir)
    v0 = 40 * MPH_TO_MPS
    t_dec = v0 / 1.0
    n = 10 + int(math.ceil(t_dec)) + 20
    t = np.arange(n + 1.0)
    sched = np.clip(v0 - np.maximum(t - 10.0, 0.0) * 1.0, 0.0, None)
    opts = core.default_options(v0_mps=v0, trace_every=1)
    run = results.simulate_run(model, 1.0, sched, [0.0, float(n)], opts=opts)
    tr, acc = run.trace, run.acc.iloc[0]
    assert acc["fuel_cut_time_s"] > 5.0
    cut = tr["fuel_g_per_s"] == 0
    assert np.allclose(tr.loc[cut, "engine_torque_Nm"], fx.MOTORING_NM)
    edges = np.diff(np.r_[0, cut.to_numpy(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    long_cuts = int(np.sum((ends - starts) * p.step_s >= p.transient_fuel.tipin_min_cut_s - 1e-9))
    assert long_cuts >= 1
    assert acc["fuel_tipin_g"] == pytest.approx(long_cuts * 0.06 * fx.DISPLACEMENT_L, rel=1e-3)
    t3 = tr.loc[tr["speed_mps"] < p.idle.flare_trigger_speed_mph * MPH_TO_MPS, "time_s"].iloc[0]
    dur = p.idle.flare_duration_s
    window = tr.loc[(tr["time_s"] > t3 + 0.5 * dur) & (tr["time_s"] < t3 + dur)]
    assert window["engine_speed_rpm"].mean() == pytest.approx(fx.IDLE_RPM + p.idle.flare_rpm, abs=15)
    late = tr.loc[tr["time_s"] > t3 + 2 * dur + 5]
    assert late["engine_speed_rpm"].mean() == pytest.approx(fx.IDLE_RPM, abs=5)
    assert (late["speed_mps"] == 0).all() and (late["gear"] == 1).all()
