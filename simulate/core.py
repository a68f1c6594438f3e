"""The forward-looking vehicle model: one numba-compiled loop over fixed time steps.

State per step: vehicle speed ``v``, engine (+ impeller) speed ``w_e`` and,
during a shift or in neutral, the free turbine speed ``w_t``; otherwise the
turbine is tied to the wheels through the gear, ``w_t = G v / r``.

Each step:

1. the driver compares the target speed at the end of the step with the
   present speed and asks for a wheel force (feed-forward from the target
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
   so the energy balance closes to rounding.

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

from simulate.inputs import (
    S_ACC_W,
    S_BRAKE_STOP_BAR,
    S_CLUTCH_CAP,
    S_DECISION_DT,
    S_DF_DELAY,
    S_DF_DRPM,
    S_DF_EN,
    S_DF_MPS,
    S_DR_HOLD,
    S_DR_ILIM,
    S_DR_KI,
    S_DR_KP,
    S_DT,
    S_FL_DUR,
    S_FL_MPS,
    S_FL_RPM,
    S_GOV_KI,
    S_GOV_KP,
    S_IDLE_RPM,
    S_J_ENGINE,
    S_J_IMPELLER,
    S_J_TURBINE,
    S_LHV_J_PER_G,
    S_LU_MIN_GEAR,
    S_LU_MIN_MPS,
    S_LU_REL,
    S_LU_SLIP,
    S_LU_TAU,
    S_LU_UNLOCK_SHIFT,
    S_MASS,
    S_RADIUS,
    S_RL_A,
    S_RL_B,
    S_RL_C,
    S_SH_TAU,
    S_SHIFT_DUR,
    S_STRATEGY,
    S_TA_EN,
    S_TA_GAIN,
    S_TA_TAU,
    S_TA_THR,
    S_TT_EN,
    S_TT_G,
    S_TT_MIN,
    S_TT_TAU,
)
from simulate.lookup import at, at2, bilinear, bilinear3, interp1_row, locate
from simulate.shift import alphashift_gear, table_gear

RPM_PER_RADPS = 30.0 / math.pi
MPH_TO_MPS = 0.44704
OFF_TRACE_MPS = 2.0 * MPH_TO_MPS
#: engine torque net of accessories beyond which the lockup slip target changes sign [Nm]
LOCKUP_SIGN_BAND_NM = 5.0

# ---- per-phase accumulators (energies in J, fuel in g) -------------------------------
ACC_NAMES = (
    "fuel_energy_J", "engine_positive_work_J", "engine_motoring_work_J", "accessory_J",
    "converter_loss_J", "lockup_clutch_loss_J", "shift_clutch_loss_J", "gear_loss_J",
    "spin_loss_J", "pump_loss_J", "road_load_A_J", "road_load_B_J", "road_load_C_J",
    "brake_J", "ke_vehicle_J", "ke_engine_J", "ke_impeller_J", "ke_turbine_J",
    "fuel_map_g", "fuel_accel_g", "fuel_tipin_g", "distance_m", "time_s",
    "time_off_trace_s", "upshifts", "downshifts", "fuel_cut_time_s", "lockup_time_s",
)
(A_FUEL_E, A_ENG_POS, A_ENG_MOT, A_ACC, A_CONV, A_LOCK, A_SHIFT, A_GEAR, A_SPIN, A_PUMP,
 A_RL_A, A_RL_B, A_RL_C, A_BRAKE, A_KE_V, A_KE_E, A_KE_I, A_KE_T, A_F_MAP, A_F_ACC, A_F_TIP,
 A_DIST, A_TIME, A_OFF, A_UP, A_DOWN, A_CUT, A_LOCKT) = range(len(ACC_NAMES))
N_ACC = len(ACC_NAMES)

# ---- trace columns --------------------------------------------------------------------
TRACE_NAMES = (
    "time_s", "target_speed_mps", "speed_mps", "engine_speed_rpm", "turbine_speed_rpm",
    "gear", "converter_slip_rpm", "engine_torque_Nm", "turbine_torque_Nm",
    "trans_output_torque_Nm", "lockup", "fuel_map_g_per_s", "fuel_g_per_s",
    "cumulative_fuel_g", "pedal_pct", "brake_force_N", "line_pressure_bar", "distance_m",
)
(T_TIME, T_TGT, T_V, T_NE, T_NT, T_GEAR, T_SLIP, T_TE, T_TTB, T_TOUT, T_LOCK, T_FMAP, T_FTOT,
 T_CUM, T_PEDAL, T_BRAKE, T_LP, T_DIST) = range(len(TRACE_NAMES))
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
def _target(sched, sched_dt, t):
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
def run(m, sched, sched_dt, phase_bounds_s, opts):
    """Simulate one run; returns per-phase accumulators and the trace.

    Parameters
    ----------
    m : Model
        The vehicle at one test weight (``simulate.inputs.Model``).
    sched : ndarray
        Target speed at ``0, sched_dt, 2 sched_dt, ...`` [m/s].
    sched_dt : float
        Schedule step [s].
    phase_bounds_s : ndarray
        Phase boundaries [s]; the run lasts until the last one.
    opts : ndarray
        Run options, see :func:`default_options`.

    Returns
    -------
    acc : ndarray, shape (n_phases, N_ACC)
        Per-phase sums, columns ``ACC_NAMES``.
    trace : ndarray, shape (n_records, N_TRACE)
        Columns ``TRACE_NAMES``, every ``opts[O_TRACE_EVERY]`` steps.
    """
    # the model's arrays as locals: reading a named-tuple field in the loop costs a
    # reference-count update each time
    sc = m.sc
    e_n, e_t, e_fuel, e_tmax, e_tmot = m.e_n, m.e_t, m.e_fuel, m.e_tmax, m.e_tmot
    c_sr, c_k, c_tr = m.c_sr, m.c_k, m.c_tr
    ratio = m.ratio
    ef_n, ef_t, ef = m.ef_n, m.ef_t, m.ef
    sp_p, sp_n, sp = m.sp_p, m.sp_n, m.sp
    pu_p, pu_n, pu = m.pu_p, m.pu_n, m.pu
    lp_t, lp_p, lp_len = m.lp_t, m.lp_p, m.lp_len
    su_p, su_v, su_len = m.su_p, m.su_v, m.su_len
    sd_p, sd_v, sd_len = m.sd_p, m.sd_v, m.sd_len
    dt = sc[S_DT]
    t_end = phase_bounds_s[phase_bounds_s.shape[0] - 1]
    n_steps = int(round(t_end / dt))
    n_ph = phase_bounds_s.shape[0] - 1
    every = int(opts[O_TRACE_EVERY])
    n_rec = (n_steps - 1) // every + 1
    acc = np.zeros((n_ph, N_ACC))
    trace = np.full((n_rec, N_TRACE), np.nan)

    mass = sc[S_MASS]
    r = sc[S_RADIUS]
    rl_a = sc[S_RL_A]
    rl_b = sc[S_RL_B]
    rl_c = sc[S_RL_C]
    j_e = sc[S_J_ENGINE]
    j_i = sc[S_J_IMPELLER]
    j_t = sc[S_J_TURBINE]
    j_ei = j_e + j_i
    idle_rpm = sc[S_IDLE_RPM]
    p_acc = sc[S_ACC_W]
    brakes_on = opts[O_BRAKES] > 0.5
    neutral = opts[O_NEUTRAL] > 0.5
    wot_start = opts[O_WOT]
    strategy = int(sc[S_STRATEGY])
    n_gears = ratio.shape[0]

    # ---- state
    v = opts[O_V0]
    gear = int(opts[O_GEAR0])
    if gear < 0:
        gear = 0
        if v > 0.0 and not neutral:
            p_guess = (rl_a + rl_b * v + rl_c * v * v) * v / 0.9 + p_acc
            if strategy == 0:
                gear = alphashift_gear(ratio, sc, e_n, e_t, e_fuel, e_tmax, 0, v, p_guess, 1e9)
            else:
                for _ in range(n_gears):
                    g2 = table_gear(sc, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, v, p_guess)
                    if g2 == gear:
                        break
                    gear = g2
    if gear > n_gears - 1:
        gear = n_gears - 1
    G = ratio[gear]
    w_idle = idle_rpm / RPM_PER_RADPS
    w_t = 0.0 if neutral else G * v / r
    w_e = max(w_idle, w_t)
    shifting = neutral
    shift_left = 0.0
    shift_sign = 0.0
    time_in_gear = 0.0
    next_decision = 0.0
    drv_i = 0.0
    gov_i = 0.0
    sat = False
    dfco = False
    pedal_off = 0.0
    cut_time = 0.0
    tip_mass = 0.0
    a_f = 0.0
    flare_t0 = -1e30
    f_drive_prev = 0.0
    p_filt = p_acc
    lu_sign = 1.0
    lu_frac = 0.0
    lu_ref = 0.0
    a_prev = 0.0
    tr_prev = 1.0
    eff_prev = 0.95
    spin_prev = 0.0
    cum_fuel = 0.0
    dist = 0.0
    ph = 0
    n_en = e_n.shape[0]
    n_et = e_t.shape[0]
    n_sr = c_sr.shape[0]
    tgt1 = _target(sched, sched_dt, 0.0)

    for k in range(n_steps):
        t = k * dt
        while ph < n_ph - 1 and t >= phase_bounds_s[ph + 1] - 1e-9:
            ph += 1
        tgt0 = tgt1
        tgt1 = _target(sched, sched_dt, t + dt)
        a_tgt = (tgt1 - tgt0) / dt
        wot = t >= wot_start - 1e-12

        # ---- end of a shift: the oncoming clutch locks, conserving momentum
        if shifting and not neutral:
            w_sync = G * v / r
            slip_s = w_t - w_sync
            if shift_left <= 1e-12 or abs(slip_s) < 0.5 or slip_s * shift_sign <= 0.0:
                jr = j_t * G / r
                v_new = (mass * v + jr * w_t) / (mass + jr * G / r)
                w_new = G * v_new / r
                dke_v = 0.5 * mass * (v_new * v_new - v * v)
                dke_t = 0.5 * j_t * (w_new * w_new - w_t * w_t)
                acc[ph, A_KE_V] += dke_v
                acc[ph, A_KE_T] += dke_t
                acc[ph, A_SHIFT] -= dke_v + dke_t
                v = v_new
                w_t = w_new
                shifting = False
        tied = not shifting
        w_t0 = G * v / r if tied else w_t

        # ---- driver: wheel force asked [N]
        hold = False
        if wot:
            u = 1e12
            drv_i = 0.0
        elif tgt1 <= 0.0 and v < 0.5:
            u = -mass * sc[S_DR_HOLD]
            drv_i = 0.0
            hold = True
        else:
            e = tgt1 - v
            if not (sat and e > 0.0):
                drv_i += e * dt
                lim = sc[S_DR_ILIM]
                if drv_i > lim:
                    drv_i = lim
                elif drv_i < -lim:
                    drv_i = -lim
            rl_t = rl_a + rl_b * tgt1 + rl_c * tgt1 * tgt1 if tgt1 > 0.0 else 0.0
            m_d = mass + (j_ei + j_t) * G * G / (r * r)
            u = m_d * (a_tgt + sc[S_DR_KP] * e + sc[S_DR_KI] * drv_i) + rl_t
        if u > 0.0:
            pedal_off = 0.0
        else:
            pedal_off += dt
        # the controller reads the driver's intent (feed-forward on the target) or, when the
        # car lags it, the driver's actual demand low-pass filtered: not the raw PI output,
        # so gear choice does not chase step-to-step driver noise
        rl_1 = rl_a + rl_b * tgt1 + rl_c * tgt1 * tgt1 if tgt1 > 0.0 else 0.0
        f_int = (mass + (j_ei + j_t) * G * G / (r * r)) * a_tgt + rl_1
        p_int = (f_int * tgt1 / 0.9 if f_int > 0.0 else 0.0) + p_acc
        p_act = (u * max(v, tgt1) / 0.9 if u > 0.0 else 0.0) + p_acc
        if wot:
            p_act = p_int
        fd = dt / sc[S_SH_TAU]
        if fd > 1.0:
            fd = 1.0
        p_filt += (p_act - p_filt) * fd
        p_dem = max(p_int, p_filt)
        if wot:
            p_dem = 1e12

        # ---- transmission controller
        if not shifting and t >= next_decision - 1e-12:
            next_decision += sc[S_DECISION_DT]
            if strategy == 0:
                new = alphashift_gear(ratio, sc, e_n, e_t, e_fuel, e_tmax, gear, v, p_dem, time_in_gear)
            else:
                new = table_gear(sc, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, v, p_dem)
            if new != gear:
                if new > gear:
                    acc[ph, A_UP] += 1.0
                else:
                    acc[ph, A_DOWN] += 1.0
                w_t = w_t0
                gear = new
                G = ratio[gear]
                shifting = True
                tied = False
                shift_left = sc[S_SHIFT_DUR]
                shift_sign = 1.0 if w_t - G * v / r >= 0.0 else -1.0
                time_in_gear = 0.0

        # ---- engine
        n_e = w_e * RPM_PER_RADPS
        ie, fe = locate(e_n, n_en, n_e)
        t_max = at(e_tmax, ie, fe)
        t_mot = at(e_tmot, ie, fe)
        t_acc = p_acc / max(w_e, 1.0)
        if wot:
            t_cmd = t_max
        elif u > 0.0:
            t_cmd = (u * r / (G * eff_prev) + spin_prev) / tr_prev + t_acc
        else:
            t_cmd = 0.0
        # idle target with the flare started when the car slowed through the trigger speed
        since = t - flare_t0
        dur = sc[S_FL_DUR]
        if since < dur:
            flare = sc[S_FL_RPM]
        elif since < 2.0 * dur:
            flare = sc[S_FL_RPM] * (2.0 - since / dur)
        else:
            flare = 0.0
        n_tgt = idle_rpm + flare
        e_g = n_tgt - n_e
        t_gov = sc[S_GOV_KP] * e_g + gov_i
        cut = (sc[S_DF_EN] > 0.5 and not neutral and not wot and u <= 0.0 and pedal_off >= sc[S_DF_DELAY]
               and v >= sc[S_DF_MPS] and n_e >= n_tgt + sc[S_DF_DRPM])
        if cut:
            cut_time = cut_time + dt if dfco else dt
            gov_i = 0.0
        elif dfco:
            if sc[S_TT_EN] > 0.5 and cut_time >= sc[S_TT_MIN]:
                tip_mass += sc[S_TT_G]
            cut_time = 0.0
        dfco = cut
        if dfco:
            t_e = t_mot
        else:
            gov_i += sc[S_GOV_KI] * e_g * dt
            if gov_i < 0.0:
                gov_i = 0.0
            elif gov_i > t_max:
                gov_i = t_max
            t_e = max(t_cmd, t_gov)
            # a fuelled engine with the pedal released makes no less than zero brake torque
            floor = max(0.0, t_mot)
            if t_e < floor:
                t_e = floor
            if t_e > t_max:
                t_e = t_max
        sat = t_e >= t_max - 1e-9
        if dfco:
            f_map = 0.0
        else:
            jt, ft = locate(e_t, n_et, t_e)
            f_map = at2(e_fuel, ie, fe, jt, ft)
            if f_map < 0.0:
                f_map = 0.0
        f_accel = 0.0
        f_tip = 0.0
        if not dfco:
            if sc[S_TA_EN] > 0.5 and a_f > sc[S_TA_THR]:
                f_accel = f_map * sc[S_TA_GAIN] * (a_f - sc[S_TA_THR])
            if tip_mass > 0.0:
                f_tip = tip_mass / sc[S_TT_TAU]
                if f_tip * dt > tip_mass:
                    f_tip = tip_mass / dt
                tip_mass -= f_tip * dt

        # ---- torque converter
        sr = w_t0 / w_e
        ic, fc = locate(c_sr, n_sr, sr)
        kf = at(c_k, ic, fc)
        trq = at(c_tr, ic, fc)
        t_i = (n_e / kf) ** 2
        # stiffness of the impeller torque in engine speed at fixed turbine speed,
        # dT/dω_e = (2T/ω_e)(1 + SR K'/K): near SR 1 the converter is stiff enough that an
        # explicit engine-speed step loses accuracy, so the step is linearly implicit in it
        if sr > c_sr[0] and sr < c_sr[n_sr - 1]:
            dk = (c_k[ic + 1] - c_k[ic]) / (c_sr[ic + 1] - c_sr[ic])
        else:
            dk = 0.0
        k_w = 2.0 * t_i / w_e * (1.0 + sr * dk / kf)
        if sr <= 1.0:
            t_imp = t_i
        else:
            t_imp = -t_i
            k_w = -k_w
        if k_w < 0.0:
            k_w = 0.0

        # ---- lockup clutch with slip control
        t_cl = 0.0
        locked = (not neutral and gear + 1 >= sc[S_LU_MIN_GEAR] and v >= sc[S_LU_MIN_MPS]
                  and not (shifting and sc[S_LU_UNLOCK_SHIFT] > 0.5))
        held = False
        releasing = not locked and lu_frac > 0.0
        if releasing:
            # a released clutch loses its capacity over release_time_s, not at once
            lu_frac -= dt / sc[S_LU_REL]
            if lu_frac < 0.0:
                lu_frac = 0.0
        if locked or releasing:
            # the slip target's sign follows the power flow, with a hysteresis band so
            # that it does not flip back and forth around zero torque
            net = t_e - t_acc
            if net > LOCKUP_SIGN_BAND_NM:
                lu_sign = 1.0
            elif net < -LOCKUP_SIGN_BAND_NM:
                lu_sign = -1.0
            s_tgt = sc[S_LU_SLIP] * lu_sign
            frac = dt / sc[S_LU_TAU]
            if frac > 1.0:
                frac = 1.0
            # the turbine keeps accelerating with the car: aim at where it will be at the
            # end of the step, or the slip lags the target by (turbine acceleration × τ)
            dw_t = G * a_prev / r * dt if tied else 0.0
            w_des = w_e + dw_t + (w_t0 + s_tgt - w_e) * frac
            t_cl = t_e - t_acc - (t_imp + k_w * (w_des - w_e)) - j_ei * (w_des - w_e) / dt
            held = True
            slip0 = w_e - w_t0
            if t_cl * slip0 < 0.0:
                t_cl = 0.0
                held = False
            cap = sc[S_CLUTCH_CAP] if locked else lu_frac * lu_ref
            if t_cl > cap:
                t_cl = cap
                held = False
            elif t_cl < -cap:
                t_cl = -cap
                held = False
            if locked:
                lu_frac = 1.0
                lu_ref = abs(t_cl)
        if held:
            w_e1 = w_des
        else:
            w_e1 = w_e + (t_e - t_acc - t_imp - t_cl) * dt / (j_ei + dt * k_w)
        # the impeller torque the step applied (at the end-of-step engine speed, linearised)
        t_imp = t_imp + k_w * (w_e1 - w_e)
        if sr <= 1.0:
            t_tb = trq * t_imp
            tr_prev = trq if trq > 1.0 else 1.0
        else:
            t_tb = t_imp / trq
            tr_prev = 1.0

        # ---- brake force asked [N]
        f_b = 0.0
        if brakes_on and not wot:
            if hold:
                f_b = -u
            elif u < 0.0:
                f_b = -u + min(0.0, f_drive_prev)
                if f_b < 0.0:
                    f_b = 0.0

        # ---- transmission
        t_c = 0.0
        t_in = 0.0
        t_spin = 0.0
        t_pump = 0.0
        t_out = 0.0
        if neutral:
            w_in0 = 0.0
            lp = 0.0
        else:
            w_in0 = G * v / r
            if v <= 0.0 and f_b > 0.0:
                lp = sc[S_BRAKE_STOP_BAR]
            else:
                lp = interp1_row(lp_t, lp_p, lp_len, gear, t_e)
            if shifting:
                frac = dt / shift_left if shift_left > dt else 1.0
                w_des_t = w_t + (w_in0 - w_t) * frac
                t_c = t_tb + t_cl - j_t * (w_des_t - w_t) / dt
                if t_c * (w_t - w_in0) < 0.0:
                    t_c = 0.0
                t_in = t_c
            else:
                t_in = t_tb + t_cl
            n_in = w_in0 * RPM_PER_RADPS
            t_spin = bilinear3(sp_p, sp_n, sp, gear, lp, n_in)
            t_pump = bilinear(pu_p, pu_n, pu, lp, n_in)
            if t_spin < 0.0:
                t_spin = 0.0
            if t_pump > t_spin:
                t_pump = t_spin
            if t_pump < 0.0:
                t_pump = 0.0
            t_g = t_in - t_spin
            eff = bilinear3(ef_n, ef_t, ef, gear, n_in, abs(t_g))
            if eff > 1.0:
                eff = 1.0
            elif eff < 0.05:
                eff = 0.05
            if t_g >= 0.0:
                t_out = t_g * eff * G
            else:
                t_out = t_g * G / eff
            eff_prev = eff
            spin_prev = t_spin

        # ---- vehicle
        f_out = t_out / r
        if v > 0.0:
            f_a = rl_a
            f_bb = rl_b * v
            f_cc = rl_c * v * v
        else:
            f_a = rl_a
            f_bb = 0.0
            f_cc = 0.0
        m_eff = mass + (j_t * G * G / (r * r) if tied else 0.0)
        v1 = v + (f_out - f_a - f_bb - f_cc - f_b) * dt / m_eff
        if v1 < 0.0:
            # the car stops within the step: brakes and static rolling resistance take what is needed
            v1 = 0.0
            rest = f_out - f_bb - f_cc + m_eff * v / dt
            if rest >= f_a:
                f_b = rest - f_a
            else:
                f_b = 0.0
                f_a = rest
        if tied:
            w_t1 = G * v1 / r
        else:
            w_t1 = w_t + (t_tb + t_cl - t_c) * dt / j_t

        # ---- energy accounting with step-mean speeds (closes exactly)
        vm = 0.5 * (v + v1)
        wem = 0.5 * (w_e + w_e1)
        wtm = 0.5 * (w_t0 + w_t1)
        wom = vm / r
        wim = G * wom
        pe = t_e * wem * dt
        if pe >= 0.0:
            acc[ph, A_ENG_POS] += pe
        else:
            acc[ph, A_ENG_MOT] -= pe
        acc[ph, A_ACC] += t_acc * wem * dt
        acc[ph, A_CONV] += (t_imp * wem - t_tb * wtm) * dt
        acc[ph, A_LOCK] += t_cl * (wem - wtm) * dt
        if not neutral:
            if shifting:
                acc[ph, A_SHIFT] += t_c * (wtm - wim) * dt
            acc[ph, A_SPIN] += (t_spin - t_pump) * wim * dt
            acc[ph, A_PUMP] += t_pump * wim * dt
            acc[ph, A_GEAR] += ((t_in - t_spin) * wim - t_out * wom) * dt
        acc[ph, A_RL_A] += f_a * vm * dt
        acc[ph, A_RL_B] += f_bb * vm * dt
        acc[ph, A_RL_C] += f_cc * vm * dt
        acc[ph, A_BRAKE] += f_b * vm * dt
        acc[ph, A_KE_V] += 0.5 * mass * (v1 * v1 - v * v)
        acc[ph, A_KE_E] += 0.5 * j_e * (w_e1 * w_e1 - w_e * w_e)
        acc[ph, A_KE_I] += 0.5 * j_i * (w_e1 * w_e1 - w_e * w_e)
        acc[ph, A_KE_T] += 0.5 * j_t * (w_t1 * w_t1 - w_t0 * w_t0)
        f_tot = f_map + f_accel + f_tip
        acc[ph, A_F_MAP] += f_map * dt
        acc[ph, A_F_ACC] += f_accel * dt
        acc[ph, A_F_TIP] += f_tip * dt
        acc[ph, A_FUEL_E] += f_tot * dt * sc[S_LHV_J_PER_G]
        acc[ph, A_DIST] += vm * dt
        acc[ph, A_TIME] += dt
        if abs(v1 - tgt1) > OFF_TRACE_MPS:
            acc[ph, A_OFF] += dt
        if dfco:
            acc[ph, A_CUT] += dt
        if locked:
            acc[ph, A_LOCKT] += dt
        cum_fuel += f_tot * dt
        dist += vm * dt

        if k % every == 0:
            row = k // every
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
            trace[row, T_CUM] = cum_fuel - f_tot * dt
            trace[row, T_PEDAL] = 100.0 * t_cmd / t_max if t_cmd > 0.0 else 0.0
            trace[row, T_BRAKE] = f_b
            trace[row, T_LP] = lp
            trace[row, T_DIST] = dist - vm * dt

        # ---- advance
        a = (v1 - v) / dt
        a_prev = a
        fa = dt / sc[S_TA_TAU]
        if fa > 1.0:
            fa = 1.0
        a_f += (a - a_f) * fa
        if v >= sc[S_FL_MPS] and v1 < sc[S_FL_MPS]:
            flare_t0 = t + dt
        f_drive_prev = f_out
        v = v1
        w_e = w_e1
        w_t = w_t1
        if shifting:
            shift_left -= dt
        # counted from the shift decision, on the controller's own clock
        time_in_gear += dt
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
    for name in ("core.py", "shift.py", "lookup.py", "inputs.py"):
        h.update((here / name).read_bytes())
    digest = h.hexdigest()
    try:
        cache_dir = Path(run._cache._cache_path)
    except AttributeError:  # caching unavailable: nothing to invalidate
        return
    marker = cache_dir / "simulate-sources.sha256"
    try:
        if marker.read_text() == digest:
            return
    except OSError:
        pass
    for pattern in ("core.*.nb[ic]", "shift.*.nb[ic]", "lookup.*.nb[ic]"):
        for f in cache_dir.glob(pattern):
            f.unlink(missing_ok=True)
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        marker.write_text(digest)
    except OSError:
        pass


_invalidate_stale_cache()
