"""The stages of one simulation step, in the order the step loop calls them.

Each stage is a small numba function compiled inline into
:func:`simulate.core.run` (``inline="always"``: no call overhead, the same
machine arithmetic as one long loop). A stage takes plain floats, the run's
scalar vector ``sc`` (read by name, ``p.step_s``: see :mod:`simulate.scalars`) and the table arrays it looks up,
and returns floats; none keeps state of its own, the loop carries it.

=====================  ==============================================================
stage                  functions
=====================  ==============================================================
driver                 :func:`driver_view_mps` (once per run), :func:`driver_force_N`, :func:`brake_force_N`
shift controller       :func:`shift_power_demand_W`, :func:`simulate.shift.choose_gear`
engine                 :func:`idle_target_rpm`, :func:`idle_governor_Nm`, :func:`fuel_cut`,
                       :func:`engine_command_Nm`, :func:`air_path_torque_Nm`, :func:`engine_torque_Nm`,
                       :func:`upshift_torque_Nm`, :func:`transient_fuel_g_per_s`,
                       :func:`accel_filter_mps2`
converter              :func:`converter_torque`, :func:`converter_turbine_torque`
lockup clutch          :func:`lockup_pedal_allows`, :func:`lockup_clutch`, :func:`engine_speed_step`
gearbox                :func:`pump_loss_Nm`, :func:`gear_spin_loss_Nm`, :func:`gear_output_Nm`
shift                  :func:`shift_start`, :func:`shift_clutch_torque_Nm`, :func:`shift_engagement`,
                       :func:`audit_engagement`
vehicle                :func:`vehicle_step`
audit                  :func:`audit_step`
=====================  ==============================================================

Units are SI inside (speeds of shafts in rad/s, torques in Nm, forces in N)
except where a name says ``_rpm``. Each expression keeps the arithmetic order
of the loop it was taken from, so results are byte-identical to it.

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car Using ALPHA
(the ALPHA model's subsystems: driver, engine, torque converter, transmission, vehicle).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


RPM_PER_RADPS = 30.0 / math.pi
MPH_TO_MPS = 0.44704
#: speed error counted as off the trace (2 mph) [m/s]
OFF_TRACE_MPS = 2.0 * MPH_TO_MPS
#: engine torque net of accessories beyond which the lockup slip target changes sign [Nm]
LOCKUP_SIGN_BAND_NM = 5.0
#: driveline efficiency assumed when turning a wheel power into an engine power demand [-]
DEMAND_EFFICIENCY = 0.9
#: durations the loop counts by adding the step (closed pedal, time in cut, in gear) are
#: compared with their thresholds this much early [s]: a duration that equals a threshold in
#: exact arithmetic (the schedule's knots fall on the step grid, so a pedal lift and a press
#: can be exactly 2 s apart) must count as reached at every step, not fall a few ulp short at
#: one step and not at another; far below any step (0.0005 s)
CLOCK_TOL_S = 1e-9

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


# ---- driver ------------------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def road_load_N(p, speed_mps):
    """Road load at a target speed, :math:`A + Bv + Cv^2` (0 at rest) [N]."""
    if speed_mps > 0.0:
        return p.road_load_A_N + p.road_load_B_N_per_mps * speed_mps + p.road_load_C_N_per_mps2 * speed_mps * speed_mps
    return 0.0


@njit(cache=True, inline="always", error_model="numpy")
def driver_mass_kg(p, ratio):
    """Mass the driver accelerates: the car plus the rotating inertias through the gear,
    :math:`m + (J_e + J_i + J_t) G^2 / r^2` [kg]."""
    r = p.rolling_radius_m
    return p.mass_kg + (p.engine_inertia_kgm2 + p.impeller_inertia_kgm2 + p.turbine_inertia_kgm2) * ratio * ratio / (r * r)


@njit(cache=True, inline="always", error_model="numpy")
def driver_force_N(p, wot, target_mps, speed_mps, target_accel_mps2, saturated, integral_m, ratio, dt_s):
    """Wheel force the driver asks for: feed-forward on the target plus PI on the speed error.

    Parameters
    ----------
    p : Scalars
        Run scalars (mass, road load, inertias, driver gains).
    wot : bool
        Pedal held fully down (performance runs): a force no powertrain can give.
    target_mps, speed_mps : float
        Target at the end of the step and present speed [m/s].
    target_accel_mps2 : float
        Target acceleration over the step [m/s²].
    saturated : bool
        The engine was at full torque last step (the integral does not wind up then).
    integral_m : float
        Integrated speed error [m/s·s].
    ratio : float
        Overall gear ratio (gear × final drive) [-].
    dt_s : float
        Step [s].

    Returns
    -------
    force_N : float
        Wheel force asked (negative: braking) [N].
    integral_m : float
        The updated integral [m/s·s].
    hold : bool
        The car is held at rest by the brakes.

    Notes
    -----
    .. math:: F = m_d (a_{tgt} + k_p e + k_i \\int e\\,dt) + F_{RL}(v_{tgt}),
              \\quad m_d = m + (J_e + J_i + J_t) G^2 / r^2

    with :math:`e = v_{tgt} - v` and the integral bounded by
    ``driver_integral_limit_mps_s``. At a zero target below 0.5 m/s the brakes
    hold the car with ``brake_hold_mps2`` × m.

    References
    ----------
    SAE 2015-01-1140 (ALPHA's driver model: a PI controller on the speed trace).
    """
    if wot:
        return 1e12, 0.0, False
    mass = p.mass_kg
    if target_mps <= 0.0 and speed_mps < 0.5:
        return -mass * p.brake_hold_mps2, 0.0, True
    e = target_mps - speed_mps
    if not (saturated and e > 0.0):
        integral_m += e * dt_s
        lim = p.driver_integral_limit_mps_s
        if integral_m > lim:
            integral_m = lim
        elif integral_m < -lim:
            integral_m = -lim
    u = (driver_mass_kg(p, ratio) * (target_accel_mps2 + p.driver_kp_per_s * e + p.driver_ki_per_s2 * integral_m)
         + road_load_N(p, target_mps))
    return u, integral_m, False


@njit(cache=True, error_model="numpy")
def driver_view_mps(sched_mps, band_mps):
    """The speed trace the driver steers by: the taut string through the band ``±band_mps`` of the schedule [m/s].

    Parameters
    ----------
    sched_mps : ndarray
        Target speeds at uniform times (the schedule, linear between samples) [m/s].
    band_mps : float
        Half-width of the band the driver keeps the car in [m/s]; 0 gives the schedule itself.

    Returns
    -------
    ndarray
        The driver's target at the same times (linear between them, as the schedule) [m/s].

    Notes
    -----
    Of all speed curves staying within :math:`[v_i - \\delta, v_i + \\delta]` at every
    sample (at least 0; exactly the schedule where it is 0 and at both ends), the
    taut string is the shortest; it is piecewise linear with corners only where it
    touches the band, and it minimises :math:`\\int f(\\dot v)\\,dt` for every convex
    :math:`f`, so also the acceleration effort :math:`\\int a^2 dt`. A driver following
    it holds speed (and torque) through wiggles of the schedule smaller than the band
    and follows every larger change. Computed by string pulling: from the last corner,
    the band of feasible slopes narrows sample by sample until a bound of the next
    sample falls outside it; the string then bends at the sample that set the violated
    slope bound, which becomes the next corner.

    References
    ----------
    P. L. Davies and A. Kovac, Local extremes, runs, strings and multiresolution,
    Annals of Statistics 29 (2001) 1-65 (the taut string and its minimising property).
    """
    n = sched_mps.shape[0]
    out = sched_mps.copy()
    if band_mps <= 0.0 or n < 3:
        return out
    lo = np.empty(n)
    hi = np.empty(n)
    for i in range(n):
        if sched_mps[i] <= 0.0 or i == 0 or i == n - 1:
            lo[i] = hi[i] = max(sched_mps[i], 0.0)
        else:
            lo[i] = max(sched_mps[i] - band_mps, 0.0)
            hi[i] = sched_mps[i] + band_mps
    a, ya = 0, lo[0]
    while a < n - 1:
        s_lo, s_hi, k_lo, k_hi = -np.inf, np.inf, a + 1, a + 1
        corner, y_corner, slope = n - 1, 0.0, 0.0
        j = a + 1
        while j < n:
            d = float(j - a)
            sl, sh = (lo[j] - ya) / d, (hi[j] - ya) / d
            if sl > s_hi:          # the next lower bound is above every feasible slope: bend down at k_hi
                corner, y_corner, slope = k_hi, hi[k_hi], s_hi
                break
            if sh < s_lo:          # the next upper bound is below: bend up at k_lo
                corner, y_corner, slope = k_lo, lo[k_lo], s_lo
                break
            if sl >= s_lo:
                s_lo, k_lo = sl, j
            if sh <= s_hi:
                s_hi, k_hi = sh, j
            j += 1
        if j == n:                 # the pinned last sample is reached: one straight piece
            corner, y_corner, slope = n - 1, lo[n - 1], (lo[n - 1] - ya) / float(n - 1 - a)
        for i in range(a + 1, corner):
            out[i] = ya + slope * (i - a)
        out[corner] = y_corner
        a, ya = corner, y_corner
    return out


@njit(cache=True, inline="always", error_model="numpy")
def brake_force_N(brakes_on, wot, hold, force_N, drive_force_prev_N):
    """Friction brake force from the driver's (negative) force request [N].

    Notes
    -----
    :math:`F_b = -F + \\min(0, F_{drive,prev})`, at least 0: the brakes take
    what the powertrain's own drag (last step's wheel force, when negative)
    does not already give. Holding at rest: :math:`F_b = -F`.
    """
    f_b = 0.0
    if brakes_on and not wot:
        if hold:
            f_b = -force_N
        elif force_N < 0.0:
            f_b = -force_N + min(0.0, drive_force_prev_N)
            if f_b < 0.0:
                f_b = 0.0
    return f_b


# ---- shift controller --------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def shift_power_demand_W(p, wot, target_mps, target_accel_mps2, force_N, speed_mps, ratio, filtered_W, dt_s):
    """Engine power the shift strategy reads, and the updated filtered demand [W].

    Returns
    -------
    demand_W : float
        ``max(intent, filtered actual)`` (1e12 at full pedal) [W].
    filtered_W : float
        Low-pass filtered actual demand [W].

    Notes
    -----
    Intent :math:`P_i = F_i v_{tgt} / 0.9 + P_{acc}`, :math:`F_i = m_d a_{tgt} + F_{RL}(v_{tgt})`
    (only when positive); actual :math:`P_a = F \\max(v, v_{tgt}) / 0.9 + P_{acc}`
    filtered with time constant ``shift_demand_filter_s``. The controller
    reads the driver's intent, or when the car lags it the filtered demand,
    not the raw PI output, so the gear does not chase step-to-step noise.
    """
    p_acc = p.accessory_load_W
    f_int = driver_mass_kg(p, ratio) * target_accel_mps2 + road_load_N(p, target_mps)
    p_int = (f_int * target_mps / DEMAND_EFFICIENCY if f_int > 0.0 else 0.0) + p_acc
    p_act = (force_N * max(speed_mps, target_mps) / DEMAND_EFFICIENCY if force_N > 0.0 else 0.0) + p_acc
    if wot:
        p_act = p_int
    fd = dt_s / p.shift_demand_filter_s
    if fd > 1.0:
        fd = 1.0
    filtered_W += (p_act - filtered_W) * fd
    p_dem = max(p_int, filtered_W)
    if wot:
        p_dem = 1e12
    return p_dem, filtered_W


# ---- engine ------------------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def idle_target_rpm(p, t_s, flare_start_s):
    """Idle speed target with the flare started when the car slowed through the trigger speed [rpm].

    Notes
    -----
    :math:`n = n_{idle} + \\Delta n` for :math:`t - t_0 < D`, then
    :math:`n_{idle} + \\Delta n (2 - (t - t_0)/D)` until :math:`2D`, then :math:`n_{idle}`.

    References
    ----------
    SAE 2015-01-1140 (BRIEF: a brief idle flare near 3 mph when slowing to a stop).
    """
    since = t_s - flare_start_s
    dur = p.flare_duration_s
    if since < dur:
        flare = p.flare_rpm
    elif since < 2.0 * dur:
        flare = p.flare_rpm * (2.0 - since / dur)
    else:
        flare = 0.0
    return p.idle_speed_rpm + flare


@njit(cache=True, inline="always", error_model="numpy")
def idle_governor_Nm(p, target_rpm, engine_rpm, integral_Nm):
    """Speed error [rpm] and the idle governor's torque :math:`T = k_p e + I` [Nm]."""
    e_g = target_rpm - engine_rpm
    return e_g, p.governor_kp_Nm_per_rpm * e_g + integral_Nm


@njit(cache=True, inline="always", error_model="numpy")
def fuel_cut(p, neutral, wot, force_N, pedal_off_s, speed_mps, engine_rpm, target_rpm, cut, cut_time_s,
             tipin_g, governor_integral_Nm, dt_s):
    """Decel fuel cut-off decision, and the tip-in fuel owed when fuelling resumes.

    Returns
    -------
    cut : bool
        Fuel is cut this step.
    cut_time_s, tipin_g, governor_integral_Nm : float
        Updated time in cut [s], tip-in fuel still to deliver [g], governor integral [Nm].

    Notes
    -----
    Cut when enabled, in gear, pedal released for ``fuel_cut_delay_s``, at or
    above ``fuel_cut_min_speed_mps`` and with the engine at least
    ``fuel_cut_min_rpm_above_idle`` above its idle target. Leaving a cut that
    lasted at least ``tipin_min_cut_s`` owes ``tipin_fuel_g`` (wall-film refill).

    References
    ----------
    SAE 2015-01-1140 (BRIEF: decel fuel cut and extra fuel on tip-in).
    """
    now = (p.fuel_cut_enabled > 0.5 and not neutral and not wot and force_N <= 0.0
           and pedal_off_s >= p.fuel_cut_delay_s - CLOCK_TOL_S and speed_mps >= p.fuel_cut_min_speed_mps
           and engine_rpm >= target_rpm + p.fuel_cut_min_rpm_above_idle)
    if now:
        cut_time_s = cut_time_s + dt_s if cut else dt_s
        governor_integral_Nm = 0.0
    elif cut:
        if p.tipin_fuel_enabled > 0.5 and cut_time_s >= p.tipin_min_cut_s - CLOCK_TOL_S:
            tipin_g += p.tipin_fuel_g
        cut_time_s = 0.0
    return now, cut_time_s, tipin_g, governor_integral_Nm


@njit(cache=True, inline="always", error_model="numpy")
def engine_command_Nm(wot, force_N, max_torque_Nm, r_m, ratio, eff_prev, spin_prev_Nm, tr_prev, accessory_Nm):
    """Engine torque command for a wheel force, through last step's driveline [Nm].

    Notes
    -----
    :math:`T_{cmd} = (F r / (G \\eta) + T_{spin}) / TR + T_{acc}` with last
    step's efficiency, spin loss and converter torque ratio; the max-torque
    curve at full pedal; 0 when the driver brakes.
    """
    if wot:
        return max_torque_Nm
    if force_N > 0.0:
        return (force_N * r_m / (ratio * eff_prev) + spin_prev_Nm) / tr_prev + accessory_Nm
    return 0.0


@njit(cache=True, inline="always", error_model="numpy")
def air_path_torque_Nm(p, command_Nm, air_Nm, engine_rpm, dt_s):
    """The torque command as the intake manifold lets it through [Nm].

    Parameters
    ----------
    command_Nm : float
        Torque asked this step [Nm].
    air_Nm : float
        Last step's air-limited torque [Nm].
    engine_rpm : float
        Engine speed [rpm].

    Notes
    -----
    A rising command is followed with the manifold filling time constant
    :math:`\\tau = N_{rev} \\cdot 60 / n` (``torque_response_revolutions``
    :math:`N_{rev} = 2 V_m / (\\eta_v V_d)`, speed floored at idle):
    :math:`T_{air} \\mathrel{+}= (T_{cmd} - T_{air}) \\min(1, \\Delta t / \\tau)`;
    a falling command acts at once (spark retard and fuel cut are fast). The
    idle governor's torque is not delayed.

    References
    ----------
    Hendricks, E. and Sorenson, S. C., Mean Value Modelling of Spark Ignition
    Engines, SAE 900616 (1990); Heywood, J. B., Internal Combustion Engine
    Fundamentals, McGraw-Hill (1988): manifold filling,
    :math:`\\tau = 120 V_m / (\\eta_v V_d n)`.
    """
    if command_Nm <= air_Nm or p.torque_response_revolutions <= 0.0:
        return command_Nm
    n = engine_rpm if engine_rpm > p.idle_speed_rpm else p.idle_speed_rpm
    f = dt_s * n / (60.0 * p.torque_response_revolutions)
    if f > 1.0:
        f = 1.0
    return air_Nm + (command_Nm - air_Nm) * f


@njit(cache=True, inline="always", error_model="numpy")
def engine_torque_Nm(p, cut, command_Nm, governor_Nm, governor_integral_Nm, speed_error_rpm,
                     max_torque_Nm, motoring_torque_Nm, dt_s):
    """Engine brake torque and the updated governor integral [Nm].

    Notes
    -----
    In fuel cut the engine gives its motoring torque. Otherwise
    :math:`T = \\min(T_{max}, \\max(T_{cmd}, T_{gov}, \\max(0, T_{mot})))`: a
    fuelled engine with the pedal released makes no less than zero brake
    torque. The governor integral :math:`I \\mathrel{+}= k_i e \\Delta t` is
    held in :math:`[0, T_{max}]`.
    """
    if cut:
        return motoring_torque_Nm, governor_integral_Nm
    governor_integral_Nm += p.governor_ki_Nm_per_rpm_s * speed_error_rpm * dt_s
    if governor_integral_Nm < 0.0:
        governor_integral_Nm = 0.0
    elif governor_integral_Nm > max_torque_Nm:
        governor_integral_Nm = max_torque_Nm
    t_e = max(command_Nm, governor_Nm)
    floor = max(0.0, motoring_torque_Nm)
    if t_e < floor:
        t_e = floor
    if t_e > max_torque_Nm:
        t_e = max_torque_Nm
    return t_e, governor_integral_Nm


@njit(cache=True, inline="always", error_model="numpy")
def upshift_torque_Nm(p, engine_Nm, upshifting):
    """Brake torque the engine delivers during an upshift's inertia phase [Nm].

    Parameters
    ----------
    engine_Nm : float
        Torque the air charge gives (the fuel map is read at it) [Nm].
    upshifting : bool
        An upshift under a kick-down is in progress (the turbine above the new
        gear's speed, the pedal above ``lockup_max_pedal``: see
        :func:`lockup_pedal_allows`).

    Notes
    -----
    :math:`T = (1 - r) T_e` for positive :math:`T_e` during an upshift
    (``upshift_torque_reduction``), else :math:`T_e`. The reduction is spark
    retard: the air and fuel stay, the difference leaves as exhaust heat.
    """
    if upshifting and engine_Nm > 0.0:
        return engine_Nm * (1.0 - p.upshift_torque_reduction)
    return engine_Nm


@njit(cache=True, inline="always", error_model="numpy")
def transient_fuel_g_per_s(p, cut, map_g_per_s, accel_filtered_mps2, tipin_g, dt_s):
    """Fuel beyond the map: the acceleration and tip-in terms [g/s], and the tip-in fuel left [g].

    Parameters
    ----------
    cut : bool
        Fuel is cut this step (no transient fuel).
    map_g_per_s : float
        Map fuel rate of the step [g/s].
    accel_filtered_mps2 : float
        Low-pass filtered vehicle acceleration [m/s²].
    tipin_g : float
        Tip-in fuel still owed [g].

    Returns
    -------
    accel_g_per_s, tipin_g_per_s, tipin_g : float

    Notes
    -----
    Acceleration term :math:`\\dot m_{map} k (a_f - a_0)` above the threshold
    :math:`a_0`. Tip-in: the owed mass delivered at :math:`m / \\tau`, never
    more than is left.

    References
    ----------
    SAE 2015-01-1140 (BRIEF: extra fuel under hard acceleration and on tip-in).
    """
    f_accel = 0.0
    f_tip = 0.0
    if not cut:
        thr = p.accel_fuel_threshold_mps2
        if p.accel_fuel_enabled > 0.5 and accel_filtered_mps2 > thr:
            f_accel = map_g_per_s * p.accel_fuel_gain_per_mps2 * (accel_filtered_mps2 - thr)
        if tipin_g > 0.0:
            f_tip = tipin_g / p.tipin_decay_s
            if f_tip * dt_s > tipin_g:
                f_tip = tipin_g / dt_s
            tipin_g -= f_tip * dt_s
    return f_accel, f_tip, tipin_g


@njit(cache=True, inline="always", error_model="numpy")
def accel_filter_mps2(p, filtered_mps2, accel_mps2, dt_s):
    """First-order low-pass of the vehicle acceleration the transient fuel term reads [m/s²].

    Notes
    -----
    :math:`a_f \\mathrel{+}= (a - a_f) \\min(1, \\Delta t / \\tau)`.
    """
    fa = dt_s / p.accel_fuel_filter_s
    if fa > 1.0:
        fa = 1.0
    return filtered_mps2 + (accel_mps2 - filtered_mps2) * fa


# ---- torque converter --------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def converter_torque(speed_ratio, k_factor, dk_dsr, engine_radps, engine_rpm):
    """Impeller torque and its stiffness in engine speed at the present speeds.

    Parameters
    ----------
    speed_ratio : float
        :math:`SR = \\omega_t / \\omega_e` [-].
    k_factor : float
        K at SR [rpm/sqrt(Nm)].
    dk_dsr : float
        Slope of K in SR there (0 outside the table) [rpm/sqrt(Nm)].
    engine_radps, engine_rpm : float
        Engine speed [rad/s] and [rpm].

    Returns
    -------
    impeller_Nm : float
        :math:`T_i = \\pm (n_e / K)^2` (negative in back-drive, SR > 1) [Nm].
    stiffness_Nm_s : float
        :math:`\\partial T_i / \\partial \\omega_e = (2 T_i/\\omega_e)(1 + SR K'/K)` at fixed
        turbine speed, floored at 0 [Nm·s]; makes the engine-speed step linearly implicit.

    Notes
    -----
    Near SR 1 the converter is stiff enough that an explicit engine-speed step
    loses accuracy. See the sign conventions in :mod:`simulate.core`.

    References
    ----------
    SAE 2015-01-1140 (converter K factor and torque ratio against speed ratio).
    """
    t_i = (engine_rpm / k_factor) ** 2
    k_w = 2.0 * t_i / engine_radps * (1.0 + speed_ratio * dk_dsr / k_factor)
    if speed_ratio <= 1.0:
        t_imp = t_i
    else:
        t_imp = -t_i
        k_w = -k_w
    if k_w < 0.0:
        k_w = 0.0
    return t_imp, k_w


@njit(cache=True, inline="always", error_model="numpy")
def converter_turbine_torque(speed_ratio, torque_ratio, impeller_Nm, stiffness_Nm_s, engine1_radps, engine_radps):
    """Impeller torque the step applied, turbine torque, and the torque ratio the next command uses.

    Notes
    -----
    :math:`T_i' = T_i + k (\\omega_{e,1} - \\omega_e)`; drive (SR ≤ 1):
    :math:`T_t = TR\\,T_i'`; back-drive: :math:`T_t = T_i' / TR` (driven over
    driving torque, so the converter never creates energy).
    """
    t_imp = impeller_Nm + stiffness_Nm_s * (engine1_radps - engine_radps)
    if speed_ratio <= 1.0:
        t_tb = torque_ratio * t_imp
        tr_next = torque_ratio if torque_ratio > 1.0 else 1.0
    else:
        t_tb = t_imp / torque_ratio
        tr_next = 1.0
    return t_imp, t_tb, tr_next


# ---- lockup clutch -----------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def lockup_pedal_allows(p, pedal, allowed):
    """Whether the pedal lets the lockup clutch apply, with hysteresis.

    Parameters
    ----------
    pedal : float
        Pedal read from the engine power asked (the shift controller's demand)
        over rated power [-]: the study found pedal tracks engine power.
    allowed : bool
        The previous step's answer.

    Notes
    -----
    Released above ``lockup_max_pedal``; applied again only below
    ``lockup_max_pedal − lockup_pedal_hysteresis``; in between the previous
    state holds. A kick-down opens the converter, which then multiplies torque.

    References
    ----------
    SAE 2015-01-1140 (BRIEF: pedal position tracks engine power).
    """
    if pedal > p.lockup_max_pedal:
        return False
    if pedal < p.lockup_max_pedal - p.lockup_pedal_hysteresis:
        return True
    return allowed


@njit(cache=True, inline="always", error_model="numpy")
def lockup_clutch(p, neutral, gear, speed_mps, shifting, tied, pedal_allows, engine_radps, turbine_radps, engine_Nm,
                  accessory_Nm, impeller_Nm, stiffness_Nm_s, ratio, accel_prev_mps2, frac, ref_Nm, sign, dt_s):
    """Lockup clutch with slip control: applied or releasing, its torque and the engine speed it holds.

    Returns
    -------
    locked : bool
        The clutch is commanded applied.
    clutch_Nm : float
        Torque through the clutch, engine to turbine [Nm].
    held : bool
        The clutch holds the engine at ``engine_target_radps`` (within capacity).
    engine_target_radps : float
        End-of-step engine speed the slip target asks for [rad/s].
    frac, ref_Nm, sign : float
        Remaining capacity fraction while releasing [-], torque carried when
        last applied [Nm], slip sign (follows power flow, 5 Nm band) [-].

    Notes
    -----
    Applied from ``lockup_min_gear`` and ``lockup_min_speed_mps`` while the
    pedal allows it (:func:`lockup_pedal_allows`), released through shifts.
    Target :math:`\\omega_{des} = \\omega_e + \\Delta\\omega_t
    + (\\omega_t + s - \\omega_e)\\min(1, \\Delta t/\\tau)`; the clutch torque is
    what the engine's torque balance needs to reach it,
    :math:`T_{cl} = T_e - T_{acc} - (T_i + k\\Delta\\omega) - (J_e+J_i)\\Delta\\omega/\\Delta t`,
    zero when it would oppose the slip, bounded by the capacity (2 × peak
    torque applied; decaying linearly over ``lockup_release_time_s`` from the
    last carried torque when released).

    References
    ----------
    SAE 2015-01-1140 (BRIEF: this car's lockup clutch almost always slips a little).
    """
    locked = (not neutral and gear + 1 >= p.lockup_min_gear and speed_mps >= p.lockup_min_speed_mps
              and pedal_allows and not (shifting and p.lockup_unlock_during_shifts > 0.5))
    t_cl = 0.0
    held = False
    w_des = engine_radps
    releasing = not locked and frac > 0.0
    if releasing:
        frac -= dt_s / p.lockup_release_time_s
        if frac < 0.0:
            frac = 0.0
    if locked or releasing:
        net = engine_Nm - accessory_Nm
        if net > LOCKUP_SIGN_BAND_NM:
            sign = 1.0
        elif net < -LOCKUP_SIGN_BAND_NM:
            sign = -1.0
        s_tgt = p.lockup_slip_target_radps * sign
        f = dt_s / p.lockup_time_constant_s
        if f > 1.0:
            f = 1.0
        # the turbine keeps accelerating with the car: aim at where it will be at the
        # end of the step, or the slip lags the target by (turbine acceleration × τ)
        dw_t = ratio * accel_prev_mps2 / p.rolling_radius_m * dt_s if tied else 0.0
        w_des = engine_radps + dw_t + (turbine_radps + s_tgt - engine_radps) * f
        j_ei = p.engine_inertia_kgm2 + p.impeller_inertia_kgm2
        t_cl = (engine_Nm - accessory_Nm - (impeller_Nm + stiffness_Nm_s * (w_des - engine_radps))
                - j_ei * (w_des - engine_radps) / dt_s)
        held = True
        slip0 = engine_radps - turbine_radps
        if t_cl * slip0 < 0.0:
            t_cl = 0.0
            held = False
        cap = p.lockup_capacity_Nm if locked else frac * ref_Nm
        if t_cl > cap:
            t_cl = cap
            held = False
        elif t_cl < -cap:
            t_cl = -cap
            held = False
        if locked:
            frac = 1.0
            ref_Nm = abs(t_cl)
    return locked, t_cl, held, w_des, frac, ref_Nm, sign


@njit(cache=True, inline="always", error_model="numpy")
def engine_speed_step(p, held, engine_target_radps, engine_radps, engine_Nm, accessory_Nm, impeller_Nm,
                      clutch_Nm, stiffness_Nm_s, dt_s):
    """Engine (+ impeller) speed at the end of the step [rad/s].

    Notes
    -----
    Held by the lockup clutch: its target. Otherwise linearly implicit Euler,
    :math:`\\omega_1 = \\omega + (T_e - T_{acc} - T_i - T_{cl})\\Delta t / (J_e + J_i + \\Delta t\\,k)`.
    """
    if held:
        return engine_target_radps
    j_ei = p.engine_inertia_kgm2 + p.impeller_inertia_kgm2
    return engine_radps + (engine_Nm - accessory_Nm - impeller_Nm - clutch_Nm) * dt_s / (j_ei + dt_s * stiffness_Nm_s)


# ---- gearbox -----------------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def pump_loss_Nm(pump_table_Nm):
    """Oil-pump drag on the engine shaft [Nm] (the tabulated pump loss, floored at 0).

    Notes
    -----
    The pump is driven by the converter's impeller hub, so it turns at engine
    speed (also at a stop in drive, with the turbine held) and its torque is
    read at engine speed and the line pressure, and taken from the engine
    shaft: :math:`P_{pump} = T_{pump}(p, n_e)\\,\\omega_e`. On the stand the
    converter was locked, input speed = impeller speed, so the table applies
    as measured.

    References
    ----------
    SAE 2015-01-1140 (pump loss: the lowest spin loss common to all gears).
    """
    if pump_table_Nm < 0.0:
        return 0.0
    return pump_table_Nm


@njit(cache=True, inline="always", error_model="numpy")
def gear_spin_loss_Nm(spin_table_Nm, pump_table_Nm):
    """Spin loss of the gearbox itself, the pump's share taken out [Nm].

    Notes
    -----
    :math:`T_{spin} = \\max(0, T_{spin,tab}(p, n_{in}) - T_{pump,tab}(p, n_{in}))`
    at the gearbox input speed: the tabulated spin loss includes the pump,
    which :func:`pump_loss_Nm` charges on the engine shaft instead.
    """
    t_spin = spin_table_Nm
    if pump_table_Nm > 0.0:
        t_spin -= pump_table_Nm
    if t_spin < 0.0:
        t_spin = 0.0
    return t_spin


@njit(cache=True, inline="always", error_model="numpy")
def gear_output_Nm(gears_Nm, efficiency_table, ratio):
    """Transmission output torque from the torque reaching the gears, and the efficiency used.

    Parameters
    ----------
    gears_Nm : float
        :math:`T_g = T_{in} - T_{spin}` [Nm].
    efficiency_table : float
        Gear efficiency read at (input speed, :math:`|T_g|`) [-].
    ratio : float
        Overall ratio :math:`G` [-].

    Returns
    -------
    output_Nm, efficiency : float

    Notes
    -----
    :math:`T_{out} = T_g \\eta G` when :math:`T_g \\ge 0`, :math:`T_g G / \\eta`
    otherwise (power from the wheels), :math:`\\eta` held in [0.05, 1]; so the
    gear loss :math:`T_g \\omega_{in} - T_{out} \\omega_{out}` is never negative.

    References
    ----------
    SAE 2015-01-1140 (gear efficiency and spin loss from the stand tests).
    """
    eff = efficiency_table
    if eff > 1.0:
        eff = 1.0
    elif eff < 0.05:
        eff = 0.05
    if gears_Nm >= 0.0:
        return gears_Nm * eff * ratio, eff
    return gears_Nm * ratio / eff, eff


# ---- shift -------------------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def shift_start(p, turbine_radps, speed_mps, new_ratio):
    """Time left and direction of a shift that starts now: ``(shift_duration_s, ±1)``.

    The sign is that of the turbine's speed above the new gear's synchronous speed
    :math:`G' v / r`.
    """
    sign = 1.0 if turbine_radps - new_ratio * speed_mps / p.rolling_radius_m >= 0.0 else -1.0
    return p.shift_duration_s, sign


@njit(cache=True, inline="always", error_model="numpy")
def shift_clutch_torque_Nm(p, turbine_radps, sync_radps, turbine_Nm, clutch_Nm, shift_left_s, dt_s):
    """Torque of the oncoming clutch that brings the free turbine to the new gear's speed [Nm].

    Notes
    -----
    Aims at :math:`\\omega_t + (\\omega_{sync} - \\omega_t)\\min(1, \\Delta t / t_{left})`:
    :math:`T_c = T_t + T_{cl} - J_t \\Delta\\omega / \\Delta t`, zero when it would
    push the turbine away from synchronous speed.
    """
    frac = dt_s / shift_left_s if shift_left_s > dt_s else 1.0
    w_des_t = turbine_radps + (sync_radps - turbine_radps) * frac
    t_c = turbine_Nm + clutch_Nm - p.turbine_inertia_kgm2 * (w_des_t - turbine_radps) / dt_s
    if t_c * (turbine_radps - sync_radps) < 0.0:
        t_c = 0.0
    return t_c


@njit(cache=True, inline="always", error_model="numpy")
def shift_engagement(p, speed_mps, turbine_radps, ratio, shift_left_s, shift_sign):
    """End of a shift: the oncoming clutch locks, conserving momentum.

    Returns
    -------
    done : bool
        Time is up, the slip is below 0.5 rad/s, or the turbine crossed synchronous speed.
    speed_mps, turbine_radps : float
        After engagement (unchanged when not done).
    dke_vehicle_J, dke_turbine_J : float
        Kinetic-energy changes of the engagement (their sum is the clutch's loss) [J].

    Notes
    -----
    :math:`v' = (m v + J_t (G/r) \\omega_t) / (m + J_t G^2 / r^2)`, :math:`\\omega_t' = G v' / r`.
    """
    r = p.rolling_radius_m
    mass = p.mass_kg
    j_t = p.turbine_inertia_kgm2
    w_sync = ratio * speed_mps / r
    slip_s = turbine_radps - w_sync
    if shift_left_s <= 1e-12 or abs(slip_s) < 0.5 or slip_s * shift_sign <= 0.0:
        jr = j_t * ratio / r
        v_new = (mass * speed_mps + jr * turbine_radps) / (mass + jr * ratio / r)
        w_new = ratio * v_new / r
        dke_v = 0.5 * mass * (v_new * v_new - speed_mps * speed_mps)
        dke_t = 0.5 * j_t * (w_new * w_new - turbine_radps * turbine_radps)
        return True, v_new, w_new, dke_v, dke_t
    return False, speed_mps, turbine_radps, 0.0, 0.0


# ---- vehicle -----------------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def vehicle_step(p, speed_mps, output_Nm, brake_N, tied, ratio, turbine_radps, turbine_Nm, clutch_Nm,
                 shift_clutch_Nm, dt_s):
    """Vehicle speed and turbine speed at the end of the step, and the road-load forces applied.

    Returns
    -------
    speed1_mps : float
    road_A_N, road_B_N, road_C_N, brake_N : float
        Forces of the step (static rolling resistance and brakes take only what
        stopping needs when the car stops within the step) [N].
    turbine1_radps : float

    Notes
    -----
    :math:`v_1 = v + (T_{out}/r - A - Bv - Cv^2 - F_b)\\Delta t / m_{eff}`, with
    :math:`m_{eff} = m + J_t G^2/r^2` when the turbine is tied to the wheels;
    a free turbine (shift, neutral) follows :math:`J_t \\dot\\omega_t = T_t + T_{cl} - T_c`.
    B and C act only while moving.

    References
    ----------
    SAE J2263 / 40 CFR 1066 road load :math:`A + Bv + Cv^2`.
    """
    r = p.rolling_radius_m
    mass = p.mass_kg
    j_t = p.turbine_inertia_kgm2
    f_out = output_Nm / r
    f_a = p.road_load_A_N
    if speed_mps > 0.0:
        f_bb = p.road_load_B_N_per_mps * speed_mps
        f_cc = p.road_load_C_N_per_mps2 * speed_mps * speed_mps
    else:
        f_bb = 0.0
        f_cc = 0.0
    m_eff = mass + (j_t * ratio * ratio / (r * r) if tied else 0.0)
    v1 = speed_mps + (f_out - f_a - f_bb - f_cc - brake_N) * dt_s / m_eff
    if v1 < 0.0:
        # the car stops within the step: brakes and static rolling resistance take what is needed
        v1 = 0.0
        rest = f_out - f_bb - f_cc + m_eff * speed_mps / dt_s
        if rest >= f_a:
            brake_N = rest - f_a
        else:
            brake_N = 0.0
            f_a = rest
    if tied:
        w_t1 = ratio * v1 / r
    else:
        w_t1 = turbine_radps + (turbine_Nm + clutch_Nm - shift_clutch_Nm) * dt_s / j_t
    return v1, f_a, f_bb, f_cc, brake_N, w_t1


# ---- audit -------------------------------------------------------------------------------
@njit(cache=True, inline="always", error_model="numpy")
def audit_step(acc, ph, p, in_gear, shifting, v, v1, w_e, w_e1, w_t0, w_t1, ratio, torques_Nm, forces_N,
               fuel_g_per_s, target_mps, cut, locked, dt_s):
    """Add the step's energy terms to row ``ph`` of the accumulators; returns (fuel rate [g/s], mean speed [m/s]).

    Parameters
    ----------
    acc : ndarray
        Accumulators (phase, ``ACC_NAMES``).
    v, v1, w_e, w_e1, w_t0, w_t1 : float
        Vehicle [m/s], engine and turbine [rad/s] speeds at the start and end of the step.
    torques_Nm : tuple
        ``(engine, accessory, impeller, turbine, lockup clutch, shift clutch, gearbox input,
        spin, pump, output)`` [Nm].
    forces_N : tuple
        ``(road load A, B v, C v², brake)`` [N].
    fuel_g_per_s : tuple
        ``(map, acceleration, tip-in)`` [g/s].

    Notes
    -----
    Every term uses the torques and forces the step applied and the step-mean
    speeds (:math:`\\bar v = (v + v_1)/2`, likewise for the shafts), so that
    :math:`\\sum` sinks :math:`= W_{eng}^+` to rounding:
    engine work :math:`T_e \\bar\\omega_e \\Delta t` (positive or motoring),
    converter :math:`(T_i \\bar\\omega_e - T_t \\bar\\omega_t)\\Delta t`, lockup
    :math:`T_{cl}(\\bar\\omega_e - \\bar\\omega_t)\\Delta t`, shift clutch
    :math:`T_c(\\bar\\omega_t - \\bar\\omega_{in})\\Delta t`, gear
    :math:`((T_{in} - T_{spin})\\bar\\omega_{in} - T_{out}\\bar\\omega_{out})\\Delta t`,
    road load and brakes :math:`F \\bar v \\Delta t`, kinetic energies as differences.

    References
    ----------
    SAE 2015-01-1140 (ALPHA reports an energy audit per run).
    """
    t_e, t_acc, t_imp, t_tb, t_cl, t_c, t_in, t_spin, t_pump, t_out = torques_Nm
    f_a, f_bb, f_cc, f_b = forces_N
    f_map, f_accel, f_tip = fuel_g_per_s
    r = p.rolling_radius_m
    vm = 0.5 * (v + v1)
    wem = 0.5 * (w_e + w_e1)
    wtm = 0.5 * (w_t0 + w_t1)
    wom = vm / r
    wim = ratio * wom
    pe = t_e * wem * dt_s
    # every term is added every step, 0 where it does not apply (adding 0 leaves a sum's bits
    # unchanged): a body without branches lets the compiler drop the accumulator's refcount update
    acc[ph, A_ENG_POS] += pe if pe >= 0.0 else 0.0
    acc[ph, A_ENG_MOT] -= pe if pe < 0.0 else 0.0
    acc[ph, A_ACC] += t_acc * wem * dt_s
    acc[ph, A_CONV] += (t_imp * wem - t_tb * wtm) * dt_s
    acc[ph, A_LOCK] += t_cl * (wem - wtm) * dt_s
    acc[ph, A_SHIFT] += t_c * (wtm - wim) * dt_s if in_gear and shifting else 0.0
    acc[ph, A_SPIN] += t_spin * wim * dt_s if in_gear else 0.0
    acc[ph, A_PUMP] += t_pump * wem * dt_s if in_gear else 0.0
    acc[ph, A_GEAR] += ((t_in - t_spin) * wim - t_out * wom) * dt_s if in_gear else 0.0
    acc[ph, A_RL_A] += f_a * vm * dt_s
    acc[ph, A_RL_B] += f_bb * vm * dt_s
    acc[ph, A_RL_C] += f_cc * vm * dt_s
    acc[ph, A_BRAKE] += f_b * vm * dt_s
    acc[ph, A_KE_V] += 0.5 * p.mass_kg * (v1 * v1 - v * v)
    acc[ph, A_KE_E] += 0.5 * p.engine_inertia_kgm2 * (w_e1 * w_e1 - w_e * w_e)
    acc[ph, A_KE_I] += 0.5 * p.impeller_inertia_kgm2 * (w_e1 * w_e1 - w_e * w_e)
    acc[ph, A_KE_T] += 0.5 * p.turbine_inertia_kgm2 * (w_t1 * w_t1 - w_t0 * w_t0)
    f_tot = f_map + f_accel + f_tip
    acc[ph, A_F_MAP] += f_map * dt_s
    acc[ph, A_F_ACC] += f_accel * dt_s
    acc[ph, A_F_TIP] += f_tip * dt_s
    acc[ph, A_FUEL_E] += f_tot * dt_s * p.fuel_lhv_J_per_g
    acc[ph, A_DIST] += vm * dt_s
    acc[ph, A_TIME] += dt_s
    acc[ph, A_OFF] += dt_s if abs(v1 - target_mps) > OFF_TRACE_MPS else 0.0
    acc[ph, A_CUT] += dt_s if cut else 0.0
    acc[ph, A_LOCKT] += dt_s if locked else 0.0
    return f_tot, vm


@njit(cache=True, inline="always", error_model="numpy")
def audit_engagement(acc, ph, dke_vehicle_J, dke_turbine_J):
    """Book a shift's end (:func:`shift_engagement`): the kinetic energy lost is the shift clutch's loss [J]."""
    acc[ph, A_KE_V] += dke_vehicle_J
    acc[ph, A_KE_T] += dke_turbine_J
    acc[ph, A_SHIFT] -= dke_vehicle_J + dke_turbine_J
