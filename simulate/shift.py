"""The transmission controller: the engine power it reads, its decisions, and the shift strategies.

Every step the controller reads the engine power asked (:func:`demand_step`: the larger of the
driver's intent and its filtered actual demand, :func:`shift_power_demand_W`); every
``decision_interval_s`` (:func:`decision_due`) it decides the gear (:func:`decide_gear`, a real
call, and :func:`choose_gear`); its state is a :data:`ControllerState`. The shift itself (the freed
turbine, the oncoming clutch, the engagement) is the gearbox's (:mod:`simulate.gearbox`).

The strategies, chosen by the kit (``simulation.shift_strategy``; their names
are registered once, in :data:`simulate.params.SHIFT_STRATEGIES`, and
:func:`choose_gear` dispatches on the position of the name there):

* :func:`alphashift_gear` (default): among the gears that keep engine speed
  and torque reserve within limits, the one burning least fuel for the
  engine power asked, with a fuel hysteresis, an extra torque-reserve margin
  for leaving the present gear and a minimum time in gear;
* :func:`table_gear`: the derived shift table (upshift and downshift vehicle
  speed against pedal), the pedal taken from the engine power asked, as the
  study found the car does.

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car Using ALPHA
(shift table with pedal tracking engine power; the parametric "ALPHAshift" strategy).
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from simulate.constants import CLOCK_TOL_S, MPH_TO_MPS, RPM_PER_RADPS
from simulate.driver import driver_mass_kg, road_load_N
from simulate.lookup import at, at2, interp1, interp1_row, locate_spaced
from simulate.params import SHIFT_STRATEGIES

#: codes of the strategies (``Scalars.shift_strategy_code``): their place in SHIFT_STRATEGIES
ALPHASHIFT = SHIFT_STRATEGIES.index("alphashift")
TABLE = SHIFT_STRATEGIES.index("table")

#: driveline efficiency assumed when turning a wheel power into an engine power demand [-]
DEMAND_EFFICIENCY = 0.9

#: the transmission controller's state: the driver's demand low-pass filtered [W], the time of the
#: next decision [s], the time since the last shift decision [s]
ControllerState = namedtuple("ControllerState", ("demand_filtered_W", "next_decision_s", "time_in_gear_s"))


@njit(cache=True, inline="always", error_model="numpy")
def initial_controller(p):
    """The controller at the start of a run: the demand filter at the accessories' power, a decision now."""
    return ControllerState(p.accessory_load_W, 0.0, 0.0)


@njit(cache=True, inline="always", error_model="numpy")
def demand_step(p, state, wot, target_mps, target_accel_mps2, force_N, speed_mps, ratio):
    """The engine power the controller reads this step (:func:`shift_power_demand_W`), and its state.

    Parameters
    ----------
    p : Scalars
        Run scalars (mass, road load, inertias, accessories, ``shift_demand_filter_s``, ``step_s``).
    state : ControllerState
    wot : bool
        Pedal held fully down.
    target_mps, target_accel_mps2 : float
        The driver's target at the end of the step [m/s] and its acceleration [m/s²].
    force_N : float
        The wheel force the driver asks [N].
    speed_mps : float
        Vehicle speed [m/s].
    ratio : float
        Overall ratio of the present gear [-].

    Returns
    -------
    state : ControllerState
        The filtered demand updated.
    demand_W : float
    """
    p_dem, filtered = shift_power_demand_W(p, wot, target_mps, target_accel_mps2, force_N, speed_mps, ratio,
                                           state.demand_filtered_W, p.step_s)
    return ControllerState(filtered, state.next_decision_s, state.time_in_gear_s), p_dem


@njit(cache=True, inline="always", error_model="numpy")
def decision_due(state, shifting, t_s):
    """A decision falls in this step (at time ``t_s`` [s]): none during a shift; the controller's clock
    is compared within ``CLOCK_TOL_S``."""
    return not shifting and t_s >= state.next_decision_s - CLOCK_TOL_S


@njit(cache=True, inline="always", error_model="numpy")
def decided(p, state, shifted):
    """The controller after a decision: the next one an interval on; the time in gear restarted if it shifted."""
    return ControllerState(state.demand_filtered_W, state.next_decision_s + p.decision_interval_s,
                           0.0 if shifted else state.time_in_gear_s)


@njit(cache=True, inline="always", error_model="numpy")
def advance(p, state):
    """The controller at the next step: the time in gear counted on by the step."""
    return ControllerState(state.demand_filtered_W, state.next_decision_s, state.time_in_gear_s + p.step_s)


@njit(cache=True, inline="always", error_model="numpy")
def shift_power_demand_W(p, wot, target_mps, target_accel_mps2, force_N, speed_mps, ratio, filtered_W, dt_s):
    """Engine power the shift strategy reads, and the updated filtered demand [W].

    Parameters
    ----------
    p : Scalars
        Run scalars (``simulate.scalars``).
    wot : bool
        Pedal held fully down.
    target_mps, target_accel_mps2 : float
        The driver's target at the end of the step [m/s] and its acceleration [m/s²].
    force_N : float
        The wheel force the driver asks [N].
    speed_mps : float
        Vehicle speed [m/s].
    ratio : float
        Overall ratio of the present gear [-].
    filtered_W : float
        The filtered actual demand so far [W].
    dt_s : float
        Step [s].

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


@njit(cache=True, error_model="numpy", _nrt=False)
def decide_gear(m, state, gear, speed_mps, demand_W, engine_radps, turbine_radps, engine_prev_radps):
    """The shift controller's decision (:func:`choose_gear`), taken every ``decision_interval_s``:
    a real call, so the step loop carries none of its table lookups.

    Parameters
    ----------
    m : Model
        The vehicle (``simulate.inputs.Model``: its scalars and tables).
    state : ControllerState
        The time since the last shift decision [s].
    gear : int
        Present gear, 0-based.
    speed_mps : float
        Vehicle speed [m/s].
    demand_W : float
        Engine power asked (:func:`demand_step`) [W].
    engine_radps, turbine_radps : float
        Engine and turbine speeds [rad/s] (the converter slip).
    engine_prev_radps : float
        Engine speed a step earlier [rad/s] (the rise expected until the next decision).

    Notes
    -----
    The converter slip and the engine's rise expected until the next decision [rpm] let the
    strategy shift before its engine-speed limit rather than after it. Compiled without
    reference counting (``_nrt=False``), as :func:`choose_gear`: reading the
    model's eleven tables here would otherwise take a reference to each, at every decision.
    """
    p = m.scalars
    slip_rpm = max(0.0, engine_radps - turbine_radps) * RPM_PER_RADPS
    rise_rpm = max(0.0, engine_radps - engine_prev_radps) / p.step_s * p.decision_interval_s * RPM_PER_RADPS
    # the time in gear is a sum of steps: one that equals the strategy's minimum in exact arithmetic
    # (the decisions fall on the controller's own clock) must not fall a few ulp short at one step
    # and not at another (CLOCK_TOL_S)
    return choose_gear(p, m.ratio, m.e_n, m.e_t, m.e_fuel, m.e_tmax, m.su_p, m.su_v, m.su_len, m.sd_p, m.sd_v,
                       m.sd_len, gear, speed_mps, demand_W, state.time_in_gear_s + CLOCK_TOL_S, slip_rpm, rise_rpm)


@njit(cache=True, inline="always", error_model="numpy")
def gear_engine_speed_rpm(ratio, p, gear, speed_mps):
    """Engine speed gear ``gear`` (0-based) would give at ``speed_mps``, floored at idle for first gear [rpm].

    Notes
    -----
    :math:`n = G_g v / r \\cdot 30/\\pi`, with the converter slip ignored; in
    first gear the open converter keeps the engine at least at idle.
    """
    n = ratio[gear] * speed_mps / p.rolling_radius_m * RPM_PER_RADPS
    if gear == 0 and n < p.idle_speed_rpm:
        n = p.idle_speed_rpm
    return n


@njit(cache=True, inline="always", error_model="numpy")
def max_power_gear(ratio, p, e_n, e_tmax, speed_mps, gear=-1, slip_rpm=0.0, rise_rpm=0.0):
    """The gear giving most engine power at ``speed_mps`` without exceeding the speed limit.

    Ties go to the lower gear. Used when no gear can deliver the power asked
    with the torque reserve (full pedal, steep demand). The speed limit is
    applied to the engine's own speed: each gear's speed plus the present
    converter slip ``slip_rpm``, and for the present gear ``gear`` also the
    rise ``rise_rpm`` expected before the next decision.
    """
    ng = int(p.n_gears)
    best = ng - 1
    best_p = -1.0
    for j in range(ng):
        n = gear_engine_speed_rpm(ratio, p, j, speed_mps)
        if n + slip_rpm + (rise_rpm if j == gear else 0.0) > p.shift_max_engine_speed_rpm:
            continue
        pw = interp1(e_n, e_tmax, n) * n / RPM_PER_RADPS
        if pw > best_p * (1.0 + 1e-9):
            best_p = pw
            best = j
    return best


@njit(cache=True, error_model="numpy", _nrt=False)
def gear_point(ratio, p, e_n, e_tmax, gear, speed_mps, engine_power_W):
    """What gear ``gear`` (0-based) would ask of the engine at ``speed_mps`` and ``engine_power_W``.

    Returns
    -------
    tuple
        Engine speed [rpm] (:func:`gear_engine_speed_rpm`), torque asked :math:`P/\\omega` [Nm]
        (0 at standstill with no power asked, infinite with power), the max-torque curve there [Nm],
        and the engine-speed cell ``(i, f)`` (:func:`simulate.lookup.locate`), which serves the fuel map too.

    Notes
    -----
    This, :func:`gear_fuel`, :func:`neighbour_saves` and :func:`alphashift_every_gear` are plain
    compiled functions without reference counting (``_nrt=False``, as :func:`choose_gear`, which they
    are part of), not inlined by numba, as :mod:`simulate.lookup`'s are: numba types each once rather
    than at each call site. Compiling :func:`choose_gear` took 4.6 s with all four inlined and 2.3 s
    without (1.9 s before they existed), on the path of a cold build; the four cycles' bare runs took
    about 1.5 % longer without.
    """
    n = gear_engine_speed_rpm(ratio, p, gear, speed_mps)
    w = n / RPM_PER_RADPS
    tq = engine_power_W / w if w > 0.0 else (0.0 if engine_power_W <= 0.0 else math.inf)
    i_n, f_n = locate_spaced(e_n, e_n.shape[0], n)
    return n, tq, at(e_tmax, i_n, f_n), i_n, f_n


@njit(cache=True, error_model="numpy", _nrt=False)
def gear_fuel(e_t, e_fuel, i_n, f_n, torque_Nm):
    """Map fuel [g/s] at the engine-speed cell ``(i_n, f_n)`` of :func:`gear_point` and ``torque_Nm``."""
    j_t, f_t = locate_spaced(e_t, e_t.shape[0], torque_Nm)
    return at2(e_fuel, i_n, f_n, j_t, f_t)


@njit(cache=True, inline="always", error_model="numpy")
def alphashift_gear(ratio, p, e_n, e_t, e_fuel, e_tmax, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, speed_mps,
                    engine_power_W, time_in_gear_s, slip_rpm=0.0, rise_rpm=0.0):
    """Least-fuel gear for the engine power asked, within speed and torque-reserve limits and the kit's shift lines.

    Parameters
    ----------
    ratio, p, e_n, e_t, e_fuel, e_tmax, su_p, su_v, su_len, sd_p, sd_v, sd_len : ndarray
        Fields of ``simulate.inputs.Model`` (passed apart: a numba call taking the
        whole named tuple pays a reference-count update per array).
    gear : int
        Present gear, 0-based.
    speed_mps : float
        Vehicle speed [m/s].
    engine_power_W : float
        Engine brake power asked by the driver [W] (>= 0).
    time_in_gear_s : float
        Time since the last shift ended [s].
    slip_rpm : float
        Present converter slip, engine minus turbine, at least 0 [rpm]: the
        speed limit applies to the engine, so to each gear's speed plus it.
    rise_rpm : float
        Engine speed rise expected before the next decision, at least 0 [rpm]:
        the present gear must stay within the limit until then, or the engine
        overshoots it before the shift is even decided.

    Returns
    -------
    int
        The gear to be in, 0-based.

    Notes
    -----
    Gear :math:`g` is feasible when :math:`n_{min} \\le n_g \\le n_{max}`
    (first gear exempt from :math:`n_{min}`: the converter slips) and
    :math:`P/\\omega_g \\le (1 - r) T_{max}(n_g)`, with reserve :math:`r`
    raised by the reserve hysteresis for gears other than the present one.
    Among the feasible gears the one with least :math:`\\dot m_f(n_g, P/\\omega_g)`
    wins. Then, as a transmission controller does:

    * **kick-down**: a present gear unable to deliver the power, or to deliver it
      with the reserve, is left at once for that gear, downwards by as many gears
      as it takes (the only skip shift);
    * a present gear outside the engine-speed limits is left at once, one gear
      towards them;
    * otherwise one gear at a time, and only inside the band the kit's own shift
      lines leave open at this pedal (:func:`pedal_from_power_pct`): never above the
      upshift line of the present gear (the gear is left there, whatever the fuel,
      if the next one is feasible), never below its downshift line; a fuel-motivated
      shift waits ``min_time_in_gear_s``, needs ``hysteresis_pct`` of saving, and
      goes up only at or above the next gear's downshift line and down only at or
      below the lower gear's upshift line, so that the controller never picks a gear
      its own lines would leave at once. The lines' gap is the hysteresis between
      an upshift and the downshift that undoes it. Gears without a curve in the table
      are not bounded by it.

    Evaluation order (the result is that of :func:`alphashift_every_gear`, which evaluates every
    gear first; ``tests/test_shift_controller.py`` compares the two over a grid of decisions): the
    present gear is evaluated first. Above its speed limit it is left at once. Able to deliver with
    the reserve and within the limits, it is kept without looking at any other gear while the
    minimum time in gear runs (no kick-down, no limit, and a fuel-motivated shift waits); after it,
    only the next gear up and down can be shifted to, each only if its fuel saving and its line
    allow, so when neither does the gear is kept. Anything else (a kick-down, a gear below the limit,
    a neighbour that would be chosen) evaluates every gear. The decision, every
    ``decision_interval_s``, was a fifth of the step loop's time with every gear evaluated at each.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car Using ALPHA
    (the parametric strategy; the car's up- and downshift lines measured at fixed pedal).
    """
    ng = int(p.n_gears)
    base = p.torque_reserve
    n, tq, t_max, i_n, f_n = gear_point(ratio, p, e_n, e_tmax, gear, speed_mps, engine_power_W)
    if n + slip_rpm + rise_rpm > p.shift_max_engine_speed_rpm:
        return min(gear + 1, ng - 1)
    settled = tq <= t_max and tq <= (1.0 - base) * t_max and not (gear > 0 and n < p.shift_min_engine_speed_rpm)
    if settled and time_in_gear_s < p.min_time_in_gear_s:
        return gear
    if settled:
        keep = (1.0 - p.fuel_hysteresis) * gear_fuel(e_t, e_fuel, i_n, f_n, tq)
        up = gear + 1 < ng and neighbour_saves(ratio, p, e_n, e_t, e_fuel, e_tmax, gear + 1, speed_mps,
                                               engine_power_W, slip_rpm, keep)
        down = gear > 0 and neighbour_saves(ratio, p, e_n, e_t, e_fuel, e_tmax, gear - 1, speed_mps,
                                            engine_power_W, slip_rpm, keep)
        v_mph = speed_mps / MPH_TO_MPS
        pedal = pedal_from_power_pct(p, engine_power_W)
        up = up and (sd_len[gear + 1] <= 0 or v_mph >= interp1_row(sd_p, sd_v, sd_len, gear + 1, pedal))
        down = down and (su_len[gear - 1] <= 0 or v_mph <= interp1_row(su_p, su_v, su_len, gear - 1, pedal))
        if not (up or down):
            return gear
    return alphashift_every_gear(ratio, p, e_n, e_t, e_fuel, e_tmax, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear,
                                 speed_mps, engine_power_W, time_in_gear_s, slip_rpm, rise_rpm)


@njit(cache=True, error_model="numpy", _nrt=False)
def neighbour_saves(ratio, p, e_n, e_t, e_fuel, e_tmax, j, speed_mps, engine_power_W, slip_rpm, keep_fuel):
    """Whether gear ``j``, next to the present one, is a candidate burning less than ``keep_fuel`` [g/s].

    A candidate as :func:`alphashift_every_gear` counts one for a fuel-motivated shift: within the
    engine-speed limits (the present slip added), able to deliver with the reserve plus its hysteresis.
    """
    n, tq, t_max, i_n, f_n = gear_point(ratio, p, e_n, e_tmax, j, speed_mps, engine_power_W)
    if n + slip_rpm > p.shift_max_engine_speed_rpm or (j > 0 and n < p.shift_min_engine_speed_rpm):
        return False
    if not (tq <= t_max and tq <= (1.0 - (p.torque_reserve + p.torque_reserve_hysteresis)) * t_max):
        return False
    return gear_fuel(e_t, e_fuel, i_n, f_n, tq) < keep_fuel


@njit(cache=True, error_model="numpy", _nrt=False)
def alphashift_every_gear(ratio, p, e_n, e_t, e_fuel, e_tmax, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, speed_mps,
                          engine_power_W, time_in_gear_s, slip_rpm=0.0, rise_rpm=0.0):
    """:func:`alphashift_gear` by its definition: every gear evaluated, then the decision.

    Called by :func:`alphashift_gear` for the decisions its shortcuts do not settle; the reference
    its shortcuts are tested against.
    """
    ng = int(p.n_gears)
    base = p.torque_reserve
    best = -1          # least fuel among gears meeting the reserve
    best_fuel = math.inf
    able = -1          # least fuel among gears that can deliver the power at all
    able_fuel = math.inf
    cur_able = False
    cur_reserve = False
    cur_fuel = math.inf
    over = False       # the present gear above the engine-speed limit
    under = False      # ... below it
    fuel_up = math.inf
    fuel_down = math.inf
    for j in range(ng):
        n, tq, t_max, i_n, f_n = gear_point(ratio, p, e_n, e_tmax, j, speed_mps, engine_power_W)
        if j == gear:
            cur_able = tq <= t_max
            cur_reserve = tq <= (1.0 - base) * t_max
        if n + slip_rpm + (rise_rpm if j == gear else 0.0) > p.shift_max_engine_speed_rpm:
            over = over or j == gear
            continue
        if j > 0 and n < p.shift_min_engine_speed_rpm:
            under = under or j == gear
            continue
        if tq > t_max:
            continue
        f = gear_fuel(e_t, e_fuel, i_n, f_n, tq)
        if j == gear:
            cur_fuel = f
        if f < able_fuel:
            able_fuel = f
            able = j
        reserve = base if j == gear else base + p.torque_reserve_hysteresis
        if tq <= (1.0 - reserve) * t_max:
            if f < best_fuel:
                best_fuel = f
                best = j
            if j == gear + 1:
                fuel_up = f
            if j == gear - 1:
                fuel_down = f
    if over:
        return min(gear + 1, ng - 1)
    pedal = pedal_from_power_pct(p, engine_power_W)
    v_mph = speed_mps / MPH_TO_MPS
    down_line = -math.inf    # the table's downshift speed out of the present gear at this pedal
    if gear > 0 and sd_len[gear] > 0:
        down_line = interp1_row(sd_p, sd_v, sd_len, gear, pedal)
    if not cur_able or (not cur_reserve and (best >= 0 or under) and (under or v_mph < down_line)):
        # kick-down: the power asked needs a lower gear now, skipping gears if it takes that
        pick = best if best >= 0 else able
        if pick < 0:
            pick = max_power_gear(ratio, p, e_n, e_tmax, speed_mps, gear, slip_rpm, rise_rpm)
        if pick > gear:
            return gear + 1
        return pick
    if under and gear > 0:
        return gear - 1
    if time_in_gear_s < p.min_time_in_gear_s or best == gear or best < 0:
        return gear
    if best > gear:
        # the next gear, if the car's own lines would hold it here
        hold = -math.inf if sd_len[gear + 1] <= 0 else interp1_row(sd_p, sd_v, sd_len, gear + 1, pedal)
        if v_mph >= hold and fuel_up < cur_fuel * (1.0 - p.fuel_hysteresis):
            return gear + 1
        return gear
    hold = math.inf if su_len[gear - 1] <= 0 else interp1_row(su_p, su_v, su_len, gear - 1, pedal)
    if v_mph <= hold and fuel_down < cur_fuel * (1.0 - p.fuel_hysteresis):
        return gear - 1
    return gear


@njit(cache=True, inline="always", error_model="numpy")
def pedal_from_power_pct(p, engine_power_W):
    """Pedal position the shift table is read at: engine power asked over rated power [%].

    Notes
    -----
    :math:`p = 100 \\min(1, P / P_{max})`; the study found pedal tracks engine power.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car Using ALPHA.
    """
    x = 100.0 * engine_power_W / p.rated_power_W
    if x < 0.0:
        return 0.0
    if x > 100.0:
        return 100.0
    return x


@njit(cache=True, inline="always", error_model="numpy")
def table_gear(p, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, speed_mps, engine_power_W):
    """Next gear from the derived shift table (one step at a time), 0-based.

    Upshift when the vehicle speed exceeds the upshift speed of the present
    gear at the present pedal; downshift when it falls below the downshift
    speed; gears without a curve never shift that way.
    """
    ng = int(p.n_gears)
    pedal = pedal_from_power_pct(p, engine_power_W)
    v_mph = speed_mps / 0.44704
    if gear < ng - 1 and su_len[gear] > 0:
        if v_mph > interp1_row(su_p, su_v, su_len, gear, pedal):
            return gear + 1
    if gear > 0 and sd_len[gear] > 0:
        if v_mph < interp1_row(sd_p, sd_v, sd_len, gear, pedal):
            return gear - 1
    return gear


@njit(cache=True, error_model="numpy", _nrt=False)
def choose_gear(p, ratio, e_n, e_t, e_fuel, e_tmax, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, speed_mps,
                engine_power_W, time_in_gear_s, slip_rpm=0.0, rise_rpm=0.0):
    """The gear the kit's strategy picks at a controller decision, 0-based.

    Parameters
    ----------
    p : Scalars
        Run scalars; ``p.shift_strategy_code`` selects the strategy.
    ratio, e_n, e_t, e_fuel, e_tmax, su_p, su_v, su_len, sd_p, sd_v, sd_len : ndarray
        Fields of ``simulate.inputs.Model`` (passed apart: reading a named-tuple
        field in the loop costs a reference-count update).
    gear : int
        Present gear, 0-based.
    speed_mps : float
        Vehicle speed [m/s].
    engine_power_W : float
        Engine power asked [W].
    time_in_gear_s : float
        Time since the last shift decision [s].
    slip_rpm, rise_rpm : float
        Converter slip now, and the engine's rise expected before the next
        decision, each at least 0 [rpm] (``alphashift``'s speed limit).

    Notes
    -----
    A new strategy is a function in this file, one branch here and its name in
    :data:`simulate.params.SHIFT_STRATEGIES` (with its parameters there, if any).
    It must not allocate: this function is compiled without numba's reference counting
    (``_nrt=False``), which otherwise took and dropped a reference to each of the eleven
    arrays at every decision, two atomic updates each (a tenth of the loop's time;
    ``tests/test_refcounts.py``).
    """
    code = int(p.shift_strategy_code)
    if code == TABLE:
        return table_gear(p, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, speed_mps, engine_power_W)
    return alphashift_gear(ratio, p, e_n, e_t, e_fuel, e_tmax, su_p, su_v, su_len, sd_p, sd_v, sd_len, gear, speed_mps,
                           engine_power_W, time_in_gear_s, slip_rpm, rise_rpm)


@njit(cache=True, inline="always", error_model="numpy")
def initial_gear(m, p, speed_mps, gear0, neutral):
    """The gear a run starts in, 0-based: ``gear0`` when given (>= 0), else the strategy's choice.

    Notes
    -----
    At rest or in neutral: first gear. Moving: the strategy's gear for the
    road-load power at that speed, :math:`P = (A + Bv + Cv^2) v / 0.9 + P_{acc}`;
    each strategy is stepped from first gear (``alphashift`` with no minimum time in
    gear pending) until it stops shifting.
    """
    n_gears = m.ratio.shape[0]
    gear = gear0
    if gear < 0:
        gear = 0
        if speed_mps > 0.0 and not neutral:
            v = speed_mps
            p_guess = (p.road_load_A_N + p.road_load_B_N_per_mps * v + p.road_load_C_N_per_mps2 * v * v) * v / 0.9 \
                + p.accessory_load_W
            for _ in range(n_gears):
                g2 = choose_gear(p, m.ratio, m.e_n, m.e_t, m.e_fuel, m.e_tmax, m.su_p, m.su_v, m.su_len, m.sd_p,
                                 m.sd_v, m.sd_len, int(gear), v, p_guess, 1e9, 0.0, 0.0)
                if g2 == gear:
                    break
                gear = g2
    return min(gear, n_gears - 1)
