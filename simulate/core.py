"""The forward-looking vehicle model: a numba-compiled loop over fixed time steps, one pass through the car a step.

State per step: vehicle speed ``v``, engine (+ impeller) speed ``w_e`` and,
during a shift or in neutral, the free turbine speed ``w_t``; otherwise the
turbine is tied to the wheels through the gear, ``w_t = G v / r``. Each
component keeps its own state as a named record (``docs/architecture.md``,
"The step loop as components"), and the step hands the others a
:data:`simulate.records.Step` (the step at its start), then what it applied.

Each step calls the components, each compiled inline, in the order of the car:

1. the gearbox ends a shift whose oncoming clutch has locked
   (:func:`simulate.gearbox.shift_engagement`, momentum-conserving);
2. the driver (:mod:`simulate.driver`) compares its target at the end of the step
   (the schedule's taut string within ``driver.speed_band_mph``:
   :func:`simulate.driver.driver_view_mps`) with the present speed and asks for a
   wheel force (feed-forward from the target acceleration and road load, plus PI),
   which becomes an engine torque command or a brake force;
3. the transmission controller (:mod:`simulate.shift`) reads the engine power asked
   and, every decision interval, picks a gear with the kit's strategy; a shift
   frees the turbine, whose speed the oncoming clutch brings to the new gear's speed
   within the shift time; the lockup clutch's kick-down flag follows the pedal;
4. the engine (:mod:`simulate.engine`) delivers the command between its fuelled
   floor and the max-torque curve, or the idle governor's torque, or motoring torque
   under decel fuel cut-off; fuel from the map plus the transient terms;
5. the oil pump at the line pressure; the converter (:mod:`simulate.converter`)
   gives impeller and turbine torques from K and torque ratio at the speed ratio;
   the lockup clutch (:mod:`simulate.lockup`), when allowed, holds a slip target;
   the engine shaft is advanced, linearly implicit in the impeller's stiffness;
6. the gearbox (:mod:`simulate.gearbox`) turns input torque into output torque with
   the spin loss at the line pressure and the gear efficiency;
7. the vehicle (:mod:`simulate.vehicle`) and a free turbine are advanced by explicit
   Euler, and every energy term is booked (:mod:`simulate.ledger`) from the same
   torques and forces with the step-mean speed, so the energy balance closes to rounding;
8. in an audited run (:func:`run_audited`), the step is checked against things
   other than that ledger (:mod:`simulate.audit_loop`).

The table lookups stay in the loop, between the components' calls (an array handed to
an inlined function costs a reference-count update a step). Durations the loop counts
by adding the step, and the shift controller's decision times, are compared with their
thresholds within ``constants.CLOCK_TOL_S``: an event that falls on a threshold in
exact arithmetic happens at every step.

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
from collections import namedtuple
from pathlib import Path

import numpy as np
from numba import njit

from simulate import audit_loop as al
from simulate import converter, driver, engine, gearbox, ledger, lockup, shift, vehicle
from simulate import numba_startup  # noqa: F401  (numba's CPU target without its BLAS probe: see there)
from simulate.constants import RPM_PER_RADPS
from simulate.ledger import A_DOWN, A_UP, ACC_NAMES, N_ACC  # noqa: F401  (ACC_NAMES, N_ACC re-exported: results, sweep)
from simulate.lookup import _ONE, _u, at, at2, at3, interp1_row_near, locate_near, same_grid, slope
from simulate.params import STEP_S_RANGE
from simulate.records import Applied, Feedback, Step, StepEnd
from simulate.shift import initial_gear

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
    u = _u(i)
    return sched[u] + f * (sched[u + _ONE] - sched[u])


#: what the trace shows beside the step's records: the schedule's target at the step's start [m/s],
#: the total fuel rate [g/s], cumulative fuel [g] and distance [m] at the step's start, the torque
#: command and the max-torque curve [Nm], line pressure [bar], the power the shift controller read [W],
#: the lockup clutch applied
TraceExtra = namedtuple("TraceExtra", ("target_mps", "fuel_g_per_s", "cumulative_fuel_g", "distance_m",
                                       "command_Nm", "max_torque_Nm", "line_pressure_bar", "power_demand_W",
                                       "locked"))


@njit(cache=True, error_model="numpy")
def record(trace, row, step, applied, fuel, extra):
    """Write one row of the trace (values at the start of the step; see ``TRACE_NAMES``).

    Parameters
    ----------
    trace : ndarray
        The trace (rows, ``TRACE_NAMES``).
    row : int
        The row written.
    step : Step
        The step at its start (time [s], speeds [m/s, rad/s, rpm], gear).
    applied : Applied
        The torques [Nm] and the brake force [N] the step applied.
    fuel : Fuel
        The map fuel [g/s] and the fuel cut.
    extra : TraceExtra
        The rest of the row.

    Notes
    -----
    Not inlined: called every ``trace_every`` steps, a real call (the reference-count pair
    numba makes for its one array is pruned in this straight-line body) costs less than the
    reference-count updates an inlined one adds to every step.
    """
    trace[row, T_TIME] = step.time_s
    trace[row, T_TGT] = extra.target_mps
    trace[row, T_V] = step.speed_mps
    trace[row, T_NE] = step.engine_rpm
    trace[row, T_NT] = step.turbine_radps * RPM_PER_RADPS
    trace[row, T_GEAR] = step.gear + 1
    trace[row, T_SLIP] = (step.engine_radps - step.turbine_radps) * RPM_PER_RADPS
    trace[row, T_TE] = applied.engine_Nm
    trace[row, T_TTB] = applied.turbine_Nm
    trace[row, T_TOUT] = applied.output_Nm
    trace[row, T_LOCK] = 1.0 if extra.locked else 0.0
    trace[row, T_FMAP] = fuel.map_g_per_s
    trace[row, T_FTOT] = extra.fuel_g_per_s
    trace[row, T_CUM] = extra.cumulative_fuel_g
    trace[row, T_PEDAL] = 100.0 * extra.command_Nm / extra.max_torque_Nm if extra.command_Nm > 0.0 else 0.0
    trace[row, T_BRAKE] = applied.brake_N
    trace[row, T_LP] = extra.line_pressure_bar
    trace[row, T_DIST] = extra.distance_m
    trace[row, T_CUT] = 1.0 if fuel.cut else 0.0
    trace[row, T_PDEM] = extra.power_demand_W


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
    driver steers by it (:func:`simulate.driver.driver_view_mps`) [m/s].

    Parameters
    ----------
    m : Model
        The vehicle.
    p : Scalars
        Its run scalars.
    opts : ndarray
        Run options (:func:`default_options`: start speed, gear).
    neutral : bool
        The run in neutral.
    sched : ndarray
        The schedule [m/s].
    """
    v = opts[O_V0]
    gear = initial_gear(m, p, v, int(opts[O_GEAR0]), neutral)
    G = m.ratio[gear]
    w_t = 0.0 if neutral else G * v / p.rolling_radius_m
    view = driver.driver_view_mps(sched, p.driver_speed_band_mps)
    return v, gear, G, w_t, max(p.idle_speed_rpm / RPM_PER_RADPS, w_t), view


#: the engine.nc reference of an unaudited run (never read: one compiled loop serves both)
_NO_REFERENCE = (np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros((2, 2)), np.zeros(2), np.zeros(2))


def run(m, sched, sched_dt, phase_bounds_s, opts):
    """Simulate one run without the audit's checks (:func:`loop`); returns ``(acc, trace)``.

    Parameters
    ----------
    m : Model
        The vehicle at one test weight (``simulate.inputs.Model``).
    sched : ndarray
        Target speed at ``0, sched_dt, 2 sched_dt, ...`` [m/s].
    sched_dt : float
        The schedule's step [s].
    phase_bounds_s : ndarray
        Phase boundaries [s].
    opts : ndarray
        Run options (:func:`default_options`).
    """
    chk, prev = al.new_state(phase_bounds_s.shape[0] - 1)
    acc, trace = loop(m, sched, sched_dt, phase_bounds_s, opts, _NO_REFERENCE, chk, prev, False)
    return acc, trace


def run_audited(m, reference, sched, sched_dt, phase_bounds_s, opts):
    """Simulate one run with the audit's checks of every step (:func:`simulate.audit_loop.check_step`).

    Parameters
    ----------
    m, sched, sched_dt, phase_bounds_s, opts
        As :func:`run` (the vehicle, the schedule [m/s] and its step [s], the phase boundaries [s], the options).
    reference : tuple of ndarray
        ``engine.nc`` as the audit read it (below).

    Notes
    -----
    ``reference`` is ``engine.nc`` as the audit read it, ``(speed_rpm, torque_Nm,
    fuel_g_per_s(speed, torque), max_torque_Nm, motoring_torque_Nm)`` (C-contiguous float
    arrays); returns ``(acc, trace, chk)``, ``chk`` the per-segment sums ``audit_loop.CHK_NAMES``.
    """
    chk, prev = al.new_state(phase_bounds_s.shape[0] - 1)
    acc, trace = loop(m, sched, sched_dt, phase_bounds_s, opts, reference, chk, prev, True)
    return acc, trace, chk


@njit(cache=True, error_model="numpy")
def loop(m, sched, sched_dt, phase_bounds_s, opts, ref, chk, prev, audited):
    """Simulate one run: one pass through the car every step (driver, shift controller, engine,
    converter, lockup clutch, gearbox, vehicle, ledger, audit).

    Parameters
    ----------
    m : Model
        The vehicle at one test weight (``simulate.inputs.Model``).
    sched : ndarray
        Target speed at ``0, sched_dt, 2 sched_dt, ...`` [m/s].
    sched_dt : float
        The schedule's step [s].
    phase_bounds_s : ndarray
        Phase boundaries [s]; the run lasts until the last one.
    opts : ndarray
        Run options, see :func:`default_options`.
    ref : tuple of ndarray
        ``engine.nc`` as the audit read it (:func:`run_audited`).
    chk, prev : ndarray
        The audit's per-segment sums and its previous-step state (:func:`simulate.audit_loop.new_state`).
    audited : bool
        Check every step (:func:`simulate.audit_loop.check_step`).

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
    # ---- the car's states: speeds, and each component's own record
    v, gear, G, w_t, w_e, view = initial_state(m, p, opts, neutral, sched)
    drv, ctl, eng = driver.DriverState(0.0, 0.0), shift.initial_controller(p), engine.initial_state()
    lu, box = lockup.initial_state(), gearbox.initial_state(gear, G, neutral)
    last = Feedback(gear_efficiency=0.95, spin_Nm=0.0, torque_ratio=1.0, pump_Nm=0.0, wheel_force_N=0.0,
                    accel_mps2=0.0, engine_radps=w_e)
    cum_fuel, dist, ph = 0.0, 0.0, 0
    tgt1 = drv1 = target_mps(sched, sched_dt, 0.0)  # the view's ends are the schedule's
    p_audit = al.audit_scalars(p)
    # each axis's last cell, walked from (tables on axes equal bit for bit share one: lookup.same_grid); an
    # int64 from the start (a literal 0 had numba compile each lookup twice: half a second of compile)
    ie = jt = ic = i_lp = i_pp = j_pe = i_sp = j_sn = j_pn = i_en = j_et = np.int64(0)
    spin_p_is_pump, spin_n_is_pump, eff_n_is_pump = same_grid(sp_p, pu_p), same_grid(sp_n, pu_n), same_grid(ef_n, pu_n)
    for k in range(n_steps):
        t = k * dt
        while ph < n_ph - 1 and t >= phase_bounds_s[ph + 1] - 1e-9:
            ph += 1
        tgt0, tgt1 = tgt1, target_mps(sched, sched_dt, t + dt)
        drv0, drv1 = drv1, target_mps(view, sched_dt, t + dt)
        a_tgt = (drv1 - drv0) / dt
        wot = t >= wot_start - 1e-12
        # ---- gearbox: the oncoming clutch locks at the end of a shift
        if box.shifting and not neutral:
            done, v_new, w_new, dke_v, dke_t = gearbox.shift_engagement(p, box, v, w_t)
            if done:
                ledger.audit_engagement(acc, ph, dke_v, dke_t)
                v, w_t, box = v_new, w_new, gearbox.engaged(box)
        w_t0 = box.ratio * v / r if not box.shifting else w_t
        # ---- driver
        drv, ask = driver.step(p, drv, wot, drv1, a_tgt, v, box.ratio, eng.saturated)
        # ---- shift controller
        ctl, p_dem = shift.demand_step(p, ctl, wot, drv1, a_tgt, ask.force_N, v, box.ratio)
        if shift.decision_due(ctl, box.shifting, t):
            new = shift.decide_gear(m, ctl, box.gear, v, p_dem, w_e, w_t0, last.engine_radps)
            ctl = shift.decided(p, ctl, new != box.gear)
            if new != box.gear:
                acc[ph, A_UP if new > box.gear else A_DOWN] += 1.0
                w_t, box = w_t0, gearbox.shift_start(p, w_t0, v, new, ratio[new])
        # the kick-down flag (pedal from power, hysteresis) opens the lockup clutch; an upshift under it cuts torque
        lu = lockup.pedal_step(p, lu, p_dem)
        s = Step(time_s=t, target_mps=tgt1, wot=wot, neutral=neutral, speed_mps=v, engine_radps=w_e,
                 engine_rpm=w_e * RPM_PER_RADPS, turbine_radps=w_t0, gear=box.gear, ratio=box.ratio,
                 shifting=box.shifting, tied=not box.shifting)
        # ---- engine
        ie, fe = locate_near(e_n, e_n.shape[0], s.engine_rpm, ie)
        t_max, t_mot = at(e_tmax, ie, fe), at(e_tmot, ie, fe)
        eng, t_acc, t_cmd, t_e = engine.torque_step(p, eng, s, ask, t_max, t_mot, last)
        jt, ft = locate_near(e_t, e_t.shape[0], t_e, jt)
        f_map = 0.0 if eng.cut else at2(e_fuel, ie, fe, jt, ft)
        f_map = 0.0 if f_map < 0.0 else f_map
        t_fuel = t_e  # the torque the map's fuel is read at (the upshift cut retards spark, not fuel)
        t_e = engine.upshift_torque_Nm(p, t_e, s.shifting and box.shift_sign > 0.0 and not neutral
                                       and not lu.pedal_allows)
        eng, fuel = engine.fuel_step(p, eng, t_fuel, f_map)
        # ---- line pressure and the oil pump, driven by the converter's impeller (engine speed)
        f_b = driver.brake_force_N(brakes_on, wot, ask.hold, ask.force_N, last.wheel_force_N)
        at_stop = v <= 0.0 and f_b > 0.0
        lp_tab, i_lp = interp1_row_near(lp_t, lp_p, lp_len, s.gear, t_e, i_lp)
        lp = 0.0 if neutral else p.line_pressure_at_stop_bar if at_stop else lp_tab
        i_pp, f_pp = locate_near(pu_p, pu_p.shape[0], lp, i_pp)
        j_pe, f_pe = locate_near(pu_n, pu_n.shape[0], s.engine_rpm, j_pe)
        t_pump = 0.0 if neutral else gearbox.pump_loss_Nm(at2(pu, i_pp, f_pp, j_pe, f_pe))
        t_load = t_acc + t_pump
        # ---- converter and lockup clutch
        sr = w_t0 / w_e
        ic, fc = locate_near(c_sr, c_sr.shape[0], sr, ic)
        kf, trq = at(c_k, ic, fc), at(c_tr, ic, fc)
        t_imp, k_w = converter.converter_torque(sr, kf, slope(c_sr, c_k, ic, sr), w_e, s.engine_rpm)
        lu, clutch = lockup.lockup_clutch(p, lu, s, last, t_e, t_load, t_imp, k_w)
        w_e1 = engine.engine_speed_step(p, clutch, w_e, t_e, t_load, t_imp, k_w)
        t_imp, t_tb, tr = converter.converter_turbine_torque(sr, trq, t_imp, k_w, w_e1, w_e)
        # ---- gearbox (and the oncoming clutch of a shift)
        t_c = t_in = t_spin = t_out = 0.0
        eff, spin = last.gear_efficiency, last.spin_Nm
        if not neutral:
            w_in0 = s.ratio * v / r
            t_c, t_in = gearbox.input_torque_Nm(p, box, w_t, w_in0, t_tb, clutch.torque_Nm)
            n_in = w_in0 * RPM_PER_RADPS
            i_sp, f_sp = (i_pp, f_pp) if spin_p_is_pump else locate_near(sp_p, sp_p.shape[0], lp, i_sp)
            j_pn, f_pn = locate_near(pu_n, pu_n.shape[0], n_in, j_pn)  # at the pump's pressure cell found above
            j_sn, f_sn = (j_pn, f_pn) if spin_n_is_pump else locate_near(sp_n, sp_n.shape[0], n_in, j_sn)
            t_spin = gearbox.gear_spin_loss_Nm(at3(sp, s.gear, i_sp, f_sp, j_sn, f_sn), at2(pu, i_pp, f_pp, j_pn, f_pn))
            t_g = t_in - t_spin
            i_en, f_en = (j_pn, f_pn) if eff_n_is_pump else locate_near(ef_n, ef_n.shape[0], n_in, i_en)
            j_et, f_et = locate_near(ef_t, ef_t.shape[0], abs(t_g), j_et)
            t_out, eff = gearbox.gear_output_Nm(t_g, at3(ef, s.gear, i_en, f_en, j_et, f_et), s.ratio)
            spin = t_spin
        # ---- vehicle
        v1, f_a, f_bb, f_cc, f_b, w_t1 = vehicle.vehicle_step(p, s, t_out, f_b, t_tb, clutch.torque_Nm, t_c)
        # ---- ledger and audit
        applied = Applied(engine_Nm=t_e, accessory_Nm=t_acc, impeller_Nm=t_imp, turbine_Nm=t_tb,
                          lockup_Nm=clutch.torque_Nm, shift_clutch_Nm=t_c, input_Nm=t_in, spin_Nm=t_spin,
                          pump_Nm=t_pump, output_Nm=t_out, road_A_N=f_a, road_B_N=f_bb, road_C_N=f_cc, brake_N=f_b,
                          gear_efficiency=eff, impeller_stiffness_Nm_s=k_w)
        end = StepEnd(speed_mps=v1, engine_radps=w_e1, turbine_radps=w_t1)
        f_tot, vm = ledger.audit_step(acc, ph, p, s, end, applied, fuel, clutch.locked)
        if audited:
            al.check_step(chk, prev, ph, p_audit, ref, s, end, applied, fuel)
        cum_fuel, dist = cum_fuel + f_tot * dt, dist + vm * dt
        if k % every == 0:
            extra = TraceExtra(target_mps=tgt0, fuel_g_per_s=f_tot, cumulative_fuel_g=cum_fuel - f_tot * dt,
                               distance_m=dist - vm * dt, command_Nm=t_cmd, max_torque_Nm=t_max, line_pressure_bar=lp,
                               power_demand_W=p_dem, locked=clutch.locked)
            record(trace, k // every, s, applied, fuel, extra)
        # ---- advance
        a1 = (v1 - v) / dt
        eng = engine.advance(p, eng, s, v1, a1)
        last = Feedback(gear_efficiency=eff, spin_Nm=spin, torque_ratio=tr, pump_Nm=t_pump, wheel_force_N=t_out / r,
                        accel_mps2=a1, engine_radps=w_e)
        v, w_e, w_t = v1, w_e1, w_t1
        box, ctl = gearbox.advance(p, box), shift.advance(p, ctl)  # time in gear counted from the shift decision
    return acc, trace


#: the package's sources the compiled loop depends on (its callees, their constants and records)
JITTED_SOURCES = ("core.py", "driver.py", "shift.py", "engine.py", "converter.py", "lockup.py", "gearbox.py",
                  "vehicle.py", "ledger.py", "records.py", "constants.py", "audit_loop.py", "columns.py", "lookup.py",
                  "scalars.py", "params.py", "inputs.py")


def _invalidate_stale_cache() -> None:
    """Drop numba's cached machine code when any jitted source of the package changed.

    numba checks only the modification time of the file defining a cached
    function, not of the functions it calls in other modules (lookups, shift
    strategies, scalar indices), so an edit there would otherwise run stale
    code. A hash over those sources, kept beside the cache, decides.
    """
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in JITTED_SOURCES:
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
    for pattern in [f"{n.removesuffix('.py')}.*.nb[ic]" for n in JITTED_SOURCES]:
        for f in cache_dir.glob(pattern):
            f.unlink(missing_ok=True)
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        marker.write_text(digest)
    except OSError:
        pass


_invalidate_stale_cache()
