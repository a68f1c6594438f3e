"""The forward-looking vehicle model: a numba-compiled loop over fixed time steps, in named stages.

State per step: vehicle speed ``v``, engine (+ impeller) speed ``w_e`` and,
during a shift or in neutral, the free turbine speed ``w_t``; otherwise the
turbine is tied to the wheels through the gear, ``w_t = G v / r``.

Each step calls the stages of :mod:`simulate.stages` (driver, shift
controller, engine, converter, lockup clutch, gearbox, shift, vehicle, audit),
each compiled inline, in this order:

1. the driver compares its target at the end of the step (the schedule's taut
   string within ``driver.speed_band_mph``: :func:`simulate.stages.driver_view_mps`)
   with the present speed and asks for a wheel force (feed-forward from the target
   acceleration and road load, plus PI), which becomes an engine torque
   command or a brake force;
2. the transmission controller (every decision interval) picks a gear with
   the kit's strategy (:mod:`simulate.shift`); a shift frees the turbine,
   whose speed the oncoming clutch brings to the new gear's speed within the
   shift time, and ends by momentum-conserving engagement;
3. the engine delivers the command between its fuelled floor and the
   max-torque curve, or the idle governor's torque, or motoring torque under
   decel fuel cut-off; fuel from the map plus the transient terms;
4. the converter gives impeller and turbine torques from K and torque ratio
   at the speed ratio; the lockup clutch, when allowed, holds a slip target;
5. the transmission turns input torque into output torque with the spin
   loss at the line pressure and the gear efficiency;
6. shafts and vehicle are advanced by explicit Euler, and every energy term
   is accumulated from the same torques and forces with the step-mean speed,
   so the energy balance closes to rounding;
7. in an audited run (:func:`run_audited`), the step is checked against things
   other than that ledger (:mod:`simulate.audit_loop`).

Durations the loop counts by adding the step, and the shift controller's decision
times, are compared with their thresholds within ``stages.CLOCK_TOL_S``: an event
that falls on a threshold in exact arithmetic happens at every step.

Sign and back-drive conventions
-------------------------------
Transmission, with ``T_g = T_in − T_spin`` the torque reaching the gears:
``T_out = T_g · η · G`` when ``T_g >= 0`` and ``T_out = T_g · G / η`` when
``T_g < 0`` (power flowing from the wheels), ``η`` read at ``|T_g|``; so the
gear loss ``T_g ω_in − T_out ω_out`` is never negative. Converter: for SR <= 1
``T_imp = (n_e/K)²`` and ``T_tur = TR · T_imp``; for SR > 1 (back-drive, the
turbine drives) ``T_imp = −(n_e/K)²`` and ``T_tur = T_imp / TR`` — the
tabulated back-drive ratio (0.98) is read as driven over driving torque, so
the converter never creates energy (read literally as turbine = 0.98 ×
impeller it would for 1 < SR < 1/0.98).

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car Using ALPHA.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
from numba import njit

from simulate import audit_loop as al
from simulate import numba_startup  # noqa: F401  (numba's CPU target without its BLAS probe: see there)
from simulate import stages as st
from simulate.params import STEP_S_RANGE
from simulate.lookup import at, at2, at3, interp1_row_near, locate_near, slope
from simulate.shift import choose_gear, initial_gear
from simulate.stages import ACC_NAMES, N_ACC, RPM_PER_RADPS  # noqa: F401  (re-exported: results, sweep)

# ---- the validated step range, enforced at the core's entry (a step set directly in the scalars too)
STEP_MIN_S, STEP_MAX_S = STEP_S_RANGE
STEP_REFUSED = (f"step_s outside the validated range [{STEP_MIN_S:g}, {STEP_MAX_S:g}] s "
                "(simulate.params.STEP_S_RANGE; docs/simulator.md 'Step size')")

# ---- trace columns --------------------------------------------------------------------
TRACE_NAMES = (
    "time_s", "target_speed_mps", "speed_mps", "engine_speed_rpm", "turbine_speed_rpm",
    "gear", "converter_slip_rpm", "engine_torque_Nm", "turbine_torque_Nm",
    "trans_output_torque_Nm", "lockup", "fuel_map_g_per_s", "fuel_g_per_s",
    "cumulative_fuel_g", "pedal_pct", "brake_force_N", "line_pressure_bar", "distance_m",
    "fuel_cut", "shift_power_demand_W",
)
(T_TIME, T_TGT, T_V, T_NE, T_NT, T_GEAR, T_SLIP, T_TE, T_TTB, T_TOUT, T_LOCK, T_FMAP, T_FTOT,
 T_CUM, T_PEDAL, T_BRAKE, T_LP, T_DIST, T_CUT, T_PDEM) = range(len(TRACE_NAMES))
N_TRACE = len(TRACE_NAMES)

# ---- run options (opts array) -----------------------------------------------------------
OPT_NAMES = ("v0_mps", "gear0", "brakes", "neutral", "wot_start_s", "trace_every")
O_V0, O_GEAR0, O_BRAKES, O_NEUTRAL, O_WOT, O_TRACE_EVERY = range(len(OPT_NAMES))
N_OPT = len(OPT_NAMES)


def default_options(*, v0_mps=0.0, gear0=-1, brakes=True, neutral=False, wot_start_s=math.inf, trace_every=10):
    """The ``opts`` array of :func:`run`.

    Parameters
    ----------
    v0_mps : float
        Initial vehicle speed [m/s].
    gear0 : int
        Initial gear, 0-based; -1 lets the strategy choose at t = 0.
    brakes : bool
        Friction brakes available (off for the coastdown check).
    neutral : bool
        Transmission in neutral for the whole run: no torque reaches the wheels.
    wot_start_s : float
        From this time on the pedal is held fully down and the brakes released [s].
    trace_every : int
        Record the trace every this many steps.
    """
    o = np.zeros(N_OPT)
    o[O_V0] = v0_mps
    o[O_GEAR0] = gear0
    o[O_BRAKES] = 1.0 if brakes else 0.0
    o[O_NEUTRAL] = 1.0 if neutral else 0.0
    o[O_WOT] = wot_start_s
    o[O_TRACE_EVERY] = max(int(trace_every), 1)
    return o


@njit(cache=True, inline="always", error_model="numpy")
def target_mps(sched, sched_dt, t):
    """Schedule speed at time ``t``, linear between its points, held after the end [m/s]."""
    x = t / sched_dt
    n = sched.shape[0]
    if x <= 0.0:
        return sched[0]
    i = int(x)
    if i >= n - 1:
        return sched[n - 1]
    f = x - i
    return sched[i] + f * (sched[i + 1] - sched[i])


@njit(cache=True, error_model="numpy")
def record(trace, row, t, tgt0, v, n_e, w_t0, w_e, gear, t_e, t_tb, t_out, locked, f_map, f_tot, cum_fuel,
           t_cmd, t_max, f_b, lp, dist, cut, p_dem):
    """Write one row of the trace (values at the start of the step; see ``TRACE_NAMES``).

    Not inlined: called every ``trace_every`` steps, a real call (the reference-count pair
    numba makes for its one array is pruned in this straight-line body) costs less than the
    reference-count updates an inlined one adds to every step.
    """
    trace[row, T_TIME] = t
    trace[row, T_TGT] = tgt0
    trace[row, T_V] = v
    trace[row, T_NE] = n_e
    trace[row, T_NT] = w_t0 * RPM_PER_RADPS
    trace[row, T_GEAR] = gear + 1
    trace[row, T_SLIP] = (w_e - w_t0) * RPM_PER_RADPS
    trace[row, T_TE] = t_e
    trace[row, T_TTB] = t_tb
    trace[row, T_TOUT] = t_out
    trace[row, T_LOCK] = 1.0 if locked else 0.0
    trace[row, T_FMAP] = f_map
    trace[row, T_FTOT] = f_tot
    trace[row, T_CUM] = cum_fuel
    trace[row, T_PEDAL] = 100.0 * t_cmd / t_max if t_cmd > 0.0 else 0.0
    trace[row, T_BRAKE] = f_b
    trace[row, T_LP] = lp
    trace[row, T_DIST] = dist
    trace[row, T_CUT] = 1.0 if cut else 0.0
    trace[row, T_PDEM] = p_dem


@njit(cache=True, error_model="numpy")
def allocate(dt, phase_bounds_s, opts):
    """Steps, phases, trace interval and the zeroed ledger and trace of a run; refuses a step
    outside ``STEP_S_RANGE`` (a step set directly in the scalars, past the setting's own check)."""
    if not (STEP_MIN_S <= dt <= STEP_MAX_S):
        raise ValueError(STEP_REFUSED)
    n_steps = int(round(phase_bounds_s[phase_bounds_s.shape[0] - 1] / dt))
    n_ph, every = phase_bounds_s.shape[0] - 1, int(opts[O_TRACE_EVERY])
    acc = np.zeros((n_ph, N_ACC))
    trace = np.full(((n_steps - 1) // every + 1, N_TRACE), np.nan)
    return n_steps, n_ph, every, acc, trace


@njit(cache=True, error_model="numpy")
def initial_state(m, p, opts, neutral, sched):
    """Speed [m/s], gear, its overall ratio, turbine and engine speeds [rad/s] at the start of a run
    (the engine at idle or at the turbine's speed, whichever is higher), and the schedule as the
    driver steers by it (:func:`simulate.stages.driver_view_mps`) [m/s]."""
    v = opts[O_V0]
    gear = initial_gear(m, p, v, int(opts[O_GEAR0]), neutral)
    G = m.ratio[gear]
    w_t = 0.0 if neutral else G * v / p.rolling_radius_m
    view = st.driver_view_mps(sched, p.driver_speed_band_mps)
    return v, gear, G, w_t, max(p.idle_speed_rpm / RPM_PER_RADPS, w_t), view


@njit(cache=True, error_model="numpy", _nrt=False)
def decide_gear(m, p, gear, v, p_dem, time_in_gear, w_e, w_t0, w_e_prev, dt):
    """The shift controller's decision (:func:`simulate.shift.choose_gear`), taken every
    ``decision_interval_s``: a real call, so the step loop carries none of its table lookups.

    The converter slip and the engine's rise expected until the next decision [rpm] let the
    strategy shift before its engine-speed limit rather than after it. Compiled without
    reference counting (``_nrt=False``), as :func:`simulate.shift.choose_gear`: reading the
    model's eleven tables here would otherwise take a reference to each, at every decision.
    """
    slip_rpm = max(0.0, w_e - w_t0) * RPM_PER_RADPS
    rise_rpm = max(0.0, w_e - w_e_prev) / dt * p.decision_interval_s * RPM_PER_RADPS
    # the time in gear is a sum of steps: one that equals the strategy's minimum in exact arithmetic
    # (the decisions fall on the controller's own clock) must not fall a few ulp short at one step
    # and not at another (st.CLOCK_TOL_S)
    return choose_gear(p, m.ratio, m.e_n, m.e_t, m.e_fuel, m.e_tmax, m.su_p, m.su_v, m.su_len, m.sd_p, m.sd_v,
                       m.sd_len, gear, v, p_dem, time_in_gear + st.CLOCK_TOL_S, slip_rpm, rise_rpm)


#: the engine.nc reference of an unaudited run (never read: one compiled loop serves both)
_NO_REFERENCE = (np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros((2, 2)), np.zeros(2), np.zeros(2))


def run(m, sched, sched_dt, phase_bounds_s, opts):
    """Simulate one run without the audit's checks (:func:`loop`); returns ``(acc, trace)``."""
    chk, prev = al.new_state(phase_bounds_s.shape[0] - 1)
    acc, trace = loop(m, sched, sched_dt, phase_bounds_s, opts, _NO_REFERENCE, chk, prev, False)
    return acc, trace


def run_audited(m, reference, sched, sched_dt, phase_bounds_s, opts):
    """Simulate one run with the audit's checks of every step (:func:`simulate.audit_loop.check_step`).

    ``reference`` is ``engine.nc`` as the audit read it, ``(speed_rpm, torque_Nm,
    fuel_g_per_s(speed, torque), max_torque_Nm, motoring_torque_Nm)`` (C-contiguous float
    arrays); returns ``(acc, trace, chk)``, ``chk`` the per-segment sums ``audit_loop.CHK_NAMES``.
    """
    chk, prev = al.new_state(phase_bounds_s.shape[0] - 1)
    acc, trace = loop(m, sched, sched_dt, phase_bounds_s, opts, reference, chk, prev, True)
    return acc, trace, chk


@njit(cache=True, error_model="numpy")
def loop(m, sched, sched_dt, phase_bounds_s, opts, ref, chk, prev, audited):
    """Simulate one run: the stages of :mod:`simulate.stages` in order, every step.

    Parameters
    ----------
    m : Model
        The vehicle at one test weight (``simulate.inputs.Model``).
    sched, sched_dt : ndarray, float
        Target speed at ``0, sched_dt, 2 sched_dt, ...`` [m/s], and that step [s].
    phase_bounds_s : ndarray
        Phase boundaries [s]; the run lasts until the last one.
    opts : ndarray
        Run options, see :func:`default_options`.
    ref, chk, prev, audited : tuple, ndarray, ndarray, bool
        The audit's reference, sums and state (:func:`run_audited`); checks only if ``audited``.

    Returns
    -------
    acc : ndarray, shape (n_phases, N_ACC)
        Per-phase sums, columns ``ACC_NAMES``.
    trace : ndarray, shape (n_records, N_TRACE)
        Columns ``TRACE_NAMES``, every ``opts[O_TRACE_EVERY]`` steps.
    """
    p = m.scalars  # the model's arrays as locals: a named-tuple field read in the loop costs a refcount update
    e_n, e_t, e_fuel, e_tmax, e_tmot, ratio = m.e_n, m.e_t, m.e_fuel, m.e_tmax, m.e_tmot, m.ratio
    ef_n, ef_t, ef, sp_p, sp_n, sp, pu_p, pu_n, pu = m.ef_n, m.ef_t, m.ef, m.sp_p, m.sp_n, m.sp, m.pu_p, m.pu_n, m.pu
    c_sr, c_k, c_tr, lp_t, lp_p, lp_len = m.c_sr, m.c_k, m.c_tr, m.lp_t, m.lp_p, m.lp_len
    dt, r = p.step_s, p.rolling_radius_m
    n_steps, n_ph, every, acc, trace = allocate(dt, phase_bounds_s, opts)
    brakes_on, neutral, wot_start = opts[O_BRAKES] > 0.5, opts[O_NEUTRAL] > 0.5, opts[O_WOT]
    # ---- state
    v, gear, G, w_t, w_e, view = initial_state(m, p, opts, neutral, sched)
    shifting, sat, dfco, lu_pedal_ok, w_e_prev = neutral, False, False, True, w_e
    shift_left = shift_sign = time_in_gear = next_decision = drv_i = gov_i = t_air = cum_fuel = dist = 0.0
    pedal_off = cut_time = tip_mass = a_f = f_drive_prev = lu_frac = lu_ref = a_prev = spin_prev = pump_prev = 0.0
    flare_t0, p_filt, lu_sign, tr_prev, eff_prev, ph = -1e30, p.accessory_load_W, 1.0, 1.0, 0.95, 0
    tgt1 = drv1 = target_mps(sched, sched_dt, 0.0)  # the view's ends are the schedule's
    p_audit, (r_n, r_t, r_fuel, r_tmax, r_tmot) = al.audit_scalars(p), ref
    # each axis's last cell, walked from; an int64 from the start (a literal 0 had numba compile each
    # lookup twice, for the literal's type and for int64: half a second of the loop's compile)
    ie = jt = ic = i_lp = i_pp = j_pe = i_sp = j_sn = j_pn = i_en = j_et = np.int64(0)
    for k in range(n_steps):
        t = k * dt
        while ph < n_ph - 1 and t >= phase_bounds_s[ph + 1] - 1e-9:
            ph += 1
        tgt0, tgt1 = tgt1, target_mps(sched, sched_dt, t + dt)
        drv0, drv1 = drv1, target_mps(view, sched_dt, t + dt)
        a_tgt = (drv1 - drv0) / dt
        wot = t >= wot_start - 1e-12
        # ---- shift: the oncoming clutch locks at the end of a shift
        if shifting and not neutral:
            done, v_new, w_new, dke_v, dke_t = st.shift_engagement(p, v, w_t, G, shift_left, shift_sign)
            if done:
                st.audit_engagement(acc, ph, dke_v, dke_t)
                v, w_t, shifting = v_new, w_new, False
        tied = not shifting
        w_t0 = G * v / r if tied else w_t
        # ---- driver
        u, drv_i, hold = st.driver_force_N(p, wot, drv1, v, a_tgt, sat, drv_i, G, dt)
        pedal_off = 0.0 if u > 0.0 else pedal_off + dt
        # ---- shift controller
        p_dem, p_filt = st.shift_power_demand_W(p, wot, drv1, a_tgt, u, v, G, p_filt, dt)
        if not shifting and t >= next_decision - st.CLOCK_TOL_S:
            next_decision += p.decision_interval_s
            new = decide_gear(m, p, gear, v, p_dem, time_in_gear, w_e, w_t0, w_e_prev, dt)
            if new != gear:
                acc[ph, st.A_UP if new > gear else st.A_DOWN] += 1.0
                w_t, gear, G, shifting, tied, time_in_gear = w_t0, new, ratio[new], True, False, 0.0
                shift_left, shift_sign = st.shift_start(p, w_t, v, G)
        # the kick-down flag (pedal from power, hysteresis) opens the lockup clutch; an upshift under it cuts torque
        lu_pedal_ok = st.lockup_pedal_allows(p, p_dem / p.rated_power_W, lu_pedal_ok)
        # ---- engine
        n_e = w_e * RPM_PER_RADPS
        ie, fe = locate_near(e_n, e_n.shape[0], n_e, ie)
        t_max, t_mot = at(e_tmax, ie, fe), at(e_tmot, ie, fe)
        t_acc = p.accessory_load_W / max(w_e, 1.0)
        t_cmd = st.engine_command_Nm(wot, u, t_max, r, G, eff_prev, spin_prev, tr_prev, t_acc + pump_prev)
        n_tgt = st.idle_target_rpm(p, t, flare_t0)
        e_g, t_gov = st.idle_governor_Nm(p, n_tgt, n_e, gov_i)
        dfco, cut_time, tip_mass, gov_i = st.fuel_cut(p, neutral, wot, u, pedal_off, v, n_e, n_tgt, dfco, cut_time,
                                                      tip_mass, gov_i, dt)
        t_air = st.air_path_torque_Nm(p, t_cmd, t_air, n_e, dt)
        t_e, gov_i = st.engine_torque_Nm(p, dfco, t_air, t_gov, gov_i, e_g, t_max, t_mot, dt)
        sat = t_e >= t_max - 1e-9
        jt, ft = locate_near(e_t, e_t.shape[0], t_e, jt)
        f_map = 0.0 if dfco else at2(e_fuel, ie, fe, jt, ft)
        f_map = 0.0 if f_map < 0.0 else f_map
        t_fuel = t_e  # the torque the map's fuel is read at (the upshift cut retards spark, not fuel)
        t_e = st.upshift_torque_Nm(p, t_e, shifting and shift_sign > 0.0 and not neutral and not lu_pedal_ok)
        f_accel, f_tip, tip_mass = st.transient_fuel_g_per_s(p, dfco, f_map, a_f, tip_mass, dt)
        # ---- line pressure and the oil pump, driven by the converter's impeller (engine speed)
        f_b = st.brake_force_N(brakes_on, wot, hold, u, f_drive_prev)
        at_stop = v <= 0.0 and f_b > 0.0
        lp_tab, i_lp = interp1_row_near(lp_t, lp_p, lp_len, gear, t_e, i_lp)
        lp = 0.0 if neutral else p.line_pressure_at_stop_bar if at_stop else lp_tab
        i_pp, f_pp = locate_near(pu_p, pu_p.shape[0], lp, i_pp)
        j_pe, f_pe = locate_near(pu_n, pu_n.shape[0], n_e, j_pe)
        t_pump = 0.0 if neutral else st.pump_loss_Nm(at2(pu, i_pp, f_pp, j_pe, f_pe))
        pump_prev, t_load = t_pump, t_acc + t_pump
        # ---- converter and lockup clutch
        sr = w_t0 / w_e
        ic, fc = locate_near(c_sr, c_sr.shape[0], sr, ic)
        kf, trq = at(c_k, ic, fc), at(c_tr, ic, fc)
        t_imp, k_w = st.converter_torque(sr, kf, slope(c_sr, c_k, ic, sr), w_e, n_e)
        locked, t_cl, held, w_des, lu_frac, lu_ref, lu_sign = st.lockup_clutch(p, neutral, gear, v, shifting, tied,
            lu_pedal_ok, w_e, w_t0, t_e, t_load, t_imp, k_w, G, a_prev, lu_frac, lu_ref, lu_sign, dt)
        w_e1 = st.engine_speed_step(p, held, w_des, w_e, t_e, t_load, t_imp, t_cl, k_w, dt)
        t_imp, t_tb, tr_prev = st.converter_turbine_torque(sr, trq, t_imp, k_w, w_e1, w_e)
        # ---- gearbox (and the oncoming clutch of a shift)
        t_c = t_in = t_spin = t_out = w_in0 = 0.0
        if not neutral:
            w_in0 = G * v / r
            t_c = st.shift_clutch_torque_Nm(p, w_t, w_in0, t_tb, t_cl, shift_left, dt) if shifting else 0.0
            t_in = t_c if shifting else t_tb + t_cl
            n_in = w_in0 * RPM_PER_RADPS
            i_sp, f_sp = locate_near(sp_p, sp_p.shape[0], lp, i_sp)
            j_sn, f_sn = locate_near(sp_n, sp_n.shape[0], n_in, j_sn)
            j_pn, f_pn = locate_near(pu_n, pu_n.shape[0], n_in, j_pn)  # at the pump's pressure cell found above
            t_spin = st.gear_spin_loss_Nm(at3(sp, gear, i_sp, f_sp, j_sn, f_sn), at2(pu, i_pp, f_pp, j_pn, f_pn))
            t_g = t_in - t_spin
            i_en, f_en = locate_near(ef_n, ef_n.shape[0], n_in, i_en)
            j_et, f_et = locate_near(ef_t, ef_t.shape[0], abs(t_g), j_et)
            t_out, eff_prev = st.gear_output_Nm(t_g, at3(ef, gear, i_en, f_en, j_et, f_et), G)
            spin_prev = t_spin
        # ---- vehicle
        f_out = t_out / r
        v1, f_a, f_bb, f_cc, f_b, w_t1 = st.vehicle_step(p, v, t_out, f_b, tied, G, w_t, t_tb, t_cl, t_c, dt)
        # ---- audit
        torques = (t_e, t_acc, t_imp, t_tb, t_cl, t_c, t_in, t_spin, t_pump, t_out)
        f_tot, vm = st.audit_step(acc, ph, p, not neutral, shifting, v, v1, w_e, w_e1, w_t0, w_t1, G, torques,
                                  (f_a, f_bb, f_cc, f_b), (f_map, f_accel, f_tip), tgt1, dfco, locked, dt)
        if audited:
            al.check_step(chk, prev, ph, p_audit, r_n, r_t, r_fuel, r_tmax, r_tmot, not neutral, shifting, v, v1,
                          w_e, w_e1, w_t0, w_t1, G, torques, f_a, f_b, eff_prev, k_w, t_fuel, f_map, dfco, dt)
        cum_fuel, dist = cum_fuel + f_tot * dt, dist + vm * dt
        if k % every == 0:
            record(trace, k // every, t, tgt0, v, n_e, w_t0, w_e, gear, t_e, t_tb, t_out, locked, f_map, f_tot,
                   cum_fuel - f_tot * dt, t_cmd, t_max, f_b, lp, dist - vm * dt, dfco, p_dem)
        # ---- advance
        a_prev = (v1 - v) / dt
        a_f = st.accel_filter_mps2(p, a_f, a_prev, dt)
        if v >= p.flare_trigger_speed_mps and v1 < p.flare_trigger_speed_mps:
            flare_t0 = t + dt
        f_drive_prev, w_e_prev, v, w_e, w_t = f_out, w_e, v1, w_e1, w_t1
        shift_left -= dt if shifting else 0.0
        time_in_gear += dt  # counted from the shift decision, on the controller's own clock
    return acc, trace


def _invalidate_stale_cache() -> None:
    """Drop numba's cached machine code when any jitted source of the package changed.

    numba checks only the modification time of the file defining a cached
    function, not of the functions it calls in other modules (lookups, shift
    strategies, scalar indices), so an edit there would otherwise run stale
    code. A hash over those sources, kept beside the cache, decides.
    """
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in ("core.py", "stages.py", "audit_loop.py", "columns.py", "shift.py", "lookup.py", "scalars.py", "params.py",
                 "inputs.py"):
        h.update((here / name).read_bytes())
    digest = h.hexdigest()
    try:
        cache_dir = Path(loop._cache._cache_path)
    except AttributeError:  # caching unavailable: nothing to invalidate
        return
    marker = cache_dir / "simulate-sources.sha256"
    try:
        if marker.read_text() == digest:
            return
    except OSError:
        pass
    for pattern in ("core.*.nb[ic]", "stages.*.nb[ic]", "audit_loop.*.nb[ic]", "shift.*.nb[ic]", "lookup.*.nb[ic]"):
        for f in cache_dir.glob(pattern):
            f.unlink(missing_ok=True)
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        marker.write_text(digest)
    except OSError:
        pass


_invalidate_stale_cache()
