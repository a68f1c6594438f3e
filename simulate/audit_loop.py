"""The audit's per-step checks, run inside the step loop on what the step applied.

:func:`check_step` is called by :func:`simulate.core.run` once a step, after the
ledger (:func:`simulate.ledger.audit_step`) has booked it, with the states at the
step's two ends and the torques and forces the step applied. It adds to its own
per-phase sums (``CHK_NAMES``), never reading the ledger:

* every sink recomputed from the states: the torque held over the step times
  the trapezoid of its shaft's speed samples; road-load forces from the speed
  sample and the road-load coefficients, not the forces the vehicle stage
  returned; kinetic energies as differences of the speed samples across steps
  (so a shift's engagement, a jump of the samples between steps, counts);
  with each term its rounding magnitude;
* the fuel side: ``engine.nc``'s fuel at the step's operating point, read
  from the table the audit loaded from disk (:func:`simulate.audit.read_engine_reference`,
  not the loop's arrays) with its own lookup (:func:`_bilinear`, not
  :mod:`simulate.lookup`), the engine's work and the loop's fuel through the map's
  efficiency there;
* the invariants, each a counted violating step (and the power created for
  the energy ones).

The sums are per loop segment; :func:`simulate.audit.check_table` turns them into
``audit.csv``'s columns (their names: :mod:`simulate.columns`). Only numpy and numba here: the
loop imports this module.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from simulate.columns import ENERGY_INVARIANTS, INVARIANTS, RECOMPUTED, REPORTED  # noqa: F401
from simulate.constants import RPM_PER_RADPS
from simulate.lookup import _ONE, _u

EPS = float(np.finfo(np.float64).eps)
#: relative tolerance of an invariant: rounding of the products compared (a few ulp) [-]
INVARIANT_REL_TOL = 1e-9
#: the shaft whose torque balance carries the transmission's pump loss in the step loop
#: (``"impeller"``: the pump turns with the converter's impeller hub and is taken from the
#: engine shaft, :func:`simulate.gearbox.pump_loss_Nm`; ``"transmission_input"``: the pump torque
#: as part of the spin loss at the gearbox input, as the loop charged it before). The
#: recomputation charges the pump at this shaft's speed; a ledger charging it at the other fails.
PUMP_SHAFT = "impeller"
PUMP_SHAFTS = ("transmission_input", "impeller")
_PUMP_ON_ENGINE = PUMP_SHAFT == "impeller"

N_REC = len(RECOMPUTED)
#: counted conditions, in ``CHK_NAMES`` order (the loop's order of evaluation below)
COUNTED = tuple(INVARIANTS) + tuple(REPORTED)
#: conditions that also sum the power they create [W · s = J]
CREATED = ENERGY_INVARIANTS + ("converter_linearised_creates_energy",)

#: per-segment sums of :func:`check_step`: each recomputed term and its rounding magnitude [J],
#: the fuel side [g, J], counted steps, energy created [J], the sampled-work terms, steps
CHK_NAMES = (tuple(RECOMPUTED) + tuple(f"{n}_mag" for n in RECOMPUTED)
             + ("fuel_ref_g", "fuel_work_J", "fuel_through_map_J")
             + tuple(f"{n}_steps" for n in COUNTED) + tuple(f"{n}_J" for n in CREATED)
             + ("held_power_W", "sampled_power_W", "first_power_W", "last_end_power_W", "steps"))
N_CHK = len(CHK_NAMES)
C_MAG, C_FUEL = N_REC, 2 * N_REC
C_COUNT = C_FUEL + 3
C_CREATED = C_COUNT + len(COUNTED)
C_HELD = C_CREATED + len(CREATED)
C_SAMPLED, C_FIRST, C_LAST, C_STEPS = C_HELD + 1, C_HELD + 2, C_HELD + 3, C_HELD + 4
#: what the checks carry from step to step: the previous step's end speeds (vehicle [m/s],
#: engine, turbine [rad/s]) and the cells of engine.nc's speed and torque grids last read
N_PREV = 5
#: the run scalars the checks read (fields of ``simulate.scalars.Scalars``, same names): the call
#: passes these eleven, not the whole scalar tuple, every step
AuditScalars = namedtuple("AuditScalars", (
    "mass_kg", "rolling_radius_m", "road_load_A_N", "road_load_B_N_per_mps", "road_load_C_N_per_mps2",
    "engine_inertia_kgm2", "impeller_inertia_kgm2", "turbine_inertia_kgm2", "step_s",
    "shift_max_engine_speed_rpm", "fuel_lhv_J_per_g"))


@njit(cache=True, error_model="numpy")
def audit_scalars(p):
    """The :data:`AuditScalars` of the run scalars ``p``."""
    return AuditScalars(p.mass_kg, p.rolling_radius_m, p.road_load_A_N, p.road_load_B_N_per_mps,
                        p.road_load_C_N_per_mps2, p.engine_inertia_kgm2, p.impeller_inertia_kgm2,
                        p.turbine_inertia_kgm2, p.step_s, p.shift_max_engine_speed_rpm, p.fuel_lhv_J_per_g)


@njit(cache=True, inline="always", error_model="numpy")
def _cell(grid, x, hint):
    """Index ``i`` in ``[0, n - 2]`` of the last grid point at or below ``x`` (0 below the grid).

    Searched from ``hint`` (the previous step's cell): the operating point moves little
    between steps, so this costs a comparison or two where a bisection costs several
    unpredictable branches.
    """
    n = grid.shape[0]
    i = min(max(int(hint), 0), n - 2)
    while i > 0 and grid[_u(i)] > x:
        i -= 1
    while i < n - 2 and grid[_u(i) + _ONE] <= x:
        i += 1
    return i


@njit(cache=True, inline="always", error_model="numpy")
def _interp(grid, values, i, x):
    """Linear interpolation held at the ends, as ``numpy.interp`` computes it, in cell ``i``."""
    if x <= grid[0]:
        return values[0]
    if x >= grid[grid.shape[0] - 1]:
        return values[grid.shape[0] - 1]
    u = _u(i)
    return (values[u + _ONE] - values[u]) / (grid[u + _ONE] - grid[u]) * (x - grid[u]) + values[u]


@njit(cache=True, inline="always", error_model="numpy")
def _bilinear(x_grid, y_grid, table, i, j, x, y):
    """Bilinear interpolation in cell ``(i, j)``, held at the edges; written apart from :mod:`simulate.lookup`."""
    x = min(max(x, x_grid[0]), x_grid[x_grid.shape[0] - 1])
    y = min(max(y, y_grid[0]), y_grid[y_grid.shape[0] - 1])
    a, b = _u(i), _u(j)  # unsigned indices: no wraparound test (simulate.lookup._u)
    a1, b1 = a + _ONE, b + _ONE
    fx = (x - x_grid[a]) / (x_grid[a1] - x_grid[a])
    fy = (y - y_grid[b]) / (y_grid[b1] - y_grid[b])
    return ((1 - fx) * (1 - fy) * table[a, b] + fx * (1 - fy) * table[a1, b]
            + (1 - fx) * fy * table[a, b1] + fx * fy * table[a1, b1])


@njit(cache=True, error_model="numpy")
def new_state(n_segments):
    """Zeroed per-segment sums ``(n_segments, N_CHK)`` and the previous-step state (NaN: none yet)."""
    prev = np.full(N_PREV, np.nan)
    prev[3] = prev[4] = 0.0
    return np.zeros((n_segments, N_CHK)), prev


@njit(cache=True, inline="always", error_model="numpy")
def _add(chk, ph, j, term, mag):
    chk[_u(ph), j] += term
    chk[_u(ph), C_MAG + j] += mag


@njit(cache=True, inline="always", error_model="numpy")
def recompute(chk, ph, prev, p, step, end, applied):
    """Add each sink recomputed from the step's states and torques, and its rounding magnitude [J].

    Parameters
    ----------
    chk, prev : ndarray
        The checks' sums and the previous step's end speeds (:func:`check_step`).
    ph : int
        The segment.
    p : AuditScalars
        The run scalars the checks read.
    step, end, applied
        As :func:`check_step`'s. Of the forces applied only the static rolling resistance and
        the brake force are read, and only for a stop within the step.

    Returns
    -------
    jump_J, jump_mag_J : float
        The kinetic energy a shift's engagement gained between the last step's end and this
        one's start [J], and its rounding magnitude [J].
    """
    in_gear, shifting, ratio, dt = not step.neutral, step.shifting, step.ratio, p.step_s
    v, w_e, w_t, v1, w_e1, w_t1 = (step.speed_mps, step.engine_radps, step.turbine_radps, end.speed_mps,
                                   end.engine_radps, end.turbine_radps)
    t_e, t_acc, t_imp, t_tb, t_cl = applied.engine_Nm, applied.accessory_Nm, applied.impeller_Nm, applied.turbine_Nm, \
        applied.lockup_Nm
    t_c, t_in, t_spin, t_pump, t_out = applied.shift_clutch_Nm, applied.input_Nm, applied.spin_Nm, applied.pump_Nm, \
        applied.output_Nm
    road_A_N, brake_N = applied.road_A_N, applied.brake_N
    v_p, we_p, wt_p = (v, w_e, w_t) if np.isnan(prev[0]) else (prev[0], prev[1], prev[2])
    vm, wem, wtm = 0.5 * (v + v1), 0.5 * (w_e + w_e1), 0.5 * (w_t + w_t1)
    wom = vm / p.rolling_radius_m
    wim = ratio * wom
    moving = v > 0.0
    f_a = road_A_N if v1 <= 0.0 and moving else p.road_load_A_N
    f_b = p.road_load_B_N_per_mps * v if moving else 0.0
    f_c = p.road_load_C_N_per_mps2 * v * v if moving else 0.0
    m, j_t = p.mass_kg, p.turbine_inertia_kgm2
    jump_v, jump_t = 0.5 * m * (v * v - v_p * v_p), 0.5 * j_t * (w_t * w_t - wt_p * wt_p)
    jumped = v != v_p or w_t != wt_p
    pe = t_e * wem * dt
    _add(chk, ph, 0, pe if pe >= 0.0 else 0.0, abs(pe))
    _add(chk, ph, 1, -pe if pe < 0.0 else 0.0, abs(pe))
    e_acc = t_acc * wem * dt
    _add(chk, ph, 2, e_acc, abs(e_acc))
    _add(chk, ph, 3, (t_imp * wem - t_tb * wtm) * dt, (abs(t_imp * wem) + abs(t_tb * wtm)) * dt)
    _add(chk, ph, 4, t_cl * (wem - wtm) * dt, abs(t_cl) * (abs(wem) + abs(wtm)) * dt)
    e_c = t_c * (wtm - wim) * dt if in_gear and shifting else 0.0
    mag_jump = 0.5 * m * (v * v + v_p * v_p) + 0.5 * j_t * (w_t * w_t + wt_p * wt_p) if jumped else 0.0
    _add(chk, ph, 5, e_c - jump_v - jump_t, abs(t_c) * (abs(wtm) + abs(wim)) * dt + mag_jump)
    g = 1.0 if in_gear else 0.0
    _add(chk, ph, 6, g * ((t_in - t_spin) * wim - t_out * wom) * dt,
         (abs(t_in * wim) + abs(t_spin * wim) + abs(t_out * wom)) * dt)
    _add(chk, ph, 7, g * t_spin * wim * dt, (abs(t_spin) + abs(t_pump)) * abs(wim) * dt)
    _add(chk, ph, 8, g * t_pump * (wem if _PUMP_ON_ENGINE else wim) * dt, abs(t_pump) * (abs(wim) + abs(wem)) * dt)
    e_a, e_b, e_cc, e_br = f_a * vm * dt, f_b * vm * dt, f_c * vm * dt, brake_N * vm * dt
    _add(chk, ph, 9, e_a, abs(e_a))
    _add(chk, ph, 10, e_b, abs(e_b))
    _add(chk, ph, 11, e_cc, abs(e_cc))
    _add(chk, ph, 12, e_br, abs(e_br))
    _add(chk, ph, 13, 0.5 * m * (v1 * v1 - v_p * v_p), 0.5 * m * (v1 * v1 + v * v + v_p * v_p))
    _add(chk, ph, 14, 0.5 * p.engine_inertia_kgm2 * (w_e1 * w_e1 - we_p * we_p),
         0.5 * p.engine_inertia_kgm2 * (w_e1 * w_e1 + w_e * w_e))
    _add(chk, ph, 15, 0.5 * p.impeller_inertia_kgm2 * (w_e1 * w_e1 - we_p * we_p),
         0.5 * p.impeller_inertia_kgm2 * (w_e1 * w_e1 + w_e * w_e))
    _add(chk, ph, 16, 0.5 * j_t * (w_t1 * w_t1 - wt_p * wt_p), 0.5 * j_t * (w_t1 * w_t1 + w_t * w_t + wt_p * wt_p))
    return jump_v + jump_t, mag_jump


@njit(cache=True, inline="always", error_model="numpy")
def _count(chk, ph, k, violated, created_W=0.0, created_slot=-1):
    # added every step, 0 where nothing is violated: a body without branches lets the compiler
    # drop the sums' reference-count updates (as in simulate.ledger.audit_step)
    chk[_u(ph), C_COUNT + k] += 1.0 if violated else 0.0
    if created_slot >= 0:
        chk[_u(ph), C_CREATED + created_slot] += created_W if violated else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def invariants(chk, ph, p, step, end, applied, fuel, curves, jump):
    """Count the step's violated invariants (``COUNTED`` order) and add the power each energy one created [W].

    Parameters
    ----------
    chk : ndarray
        The checks' sums.
    ph : int
        The segment.
    p : AuditScalars
        The run scalars the checks read.
    step, end, applied, fuel
        As :func:`check_step`'s.
    curves : tuple of float
        ``engine.nc``'s max-torque and motoring torque at the step's engine speed [Nm] and its
        top speed [rpm].
    jump : tuple of float
        The kinetic energy a shift's engagement gained [J] and its rounding magnitude [J]
        (:func:`recompute`).
    """
    tol = INVARIANT_REL_TOL
    in_gear, shifting, ratio, v = not step.neutral, step.shifting, step.ratio, step.speed_mps
    w_e, w_e1, w_t = step.engine_radps, end.engine_radps, step.turbine_radps
    t_e, t_imp, t_tb, t_cl = applied.engine_Nm, applied.impeller_Nm, applied.turbine_Nm, applied.lockup_Nm
    t_c, t_in, t_spin, t_pump, t_out = applied.shift_clutch_Nm, applied.input_Nm, applied.spin_Nm, applied.pump_Nm, \
        applied.output_Nm
    efficiency, stiffness_Nm_s = applied.gear_efficiency, applied.impeller_stiffness_Nm_s
    fuel_map_g_per_s, cut = fuel.map_g_per_s, fuel.cut
    t_max, t_mot, n_top = curves
    jump_J, jump_mag_J = jump
    # converter: loss T_i w_e - T_t w_t >= 0 at the speeds the step's torques were read at, with the
    # table's impeller torque (before its linearisation to the end-of-step speed) through the
    # torque ratio the stage applied
    t_tab = t_imp - stiffness_Nm_s * (w_e1 - w_e)
    q_i, q_t = t_tab * w_e, (t_tb / t_imp if t_imp != 0.0 else 0.0) * t_tab * w_t
    _count(chk, ph, 0, q_t - q_i > tol * (abs(q_i) + abs(q_t)) + 1e-9, q_t - q_i, 0)
    # gearbox: T_g w_in - T_out w_out = w_in (T_g - T_out / G) >= 0 (drive and back-drive alike)
    w_in = ratio * v / p.rolling_radius_m
    t_g, t_o = t_in - t_spin, t_out / ratio
    _count(chk, ph, 1, in_gear and t_o - t_g > tol * (abs(t_g) + abs(t_o)) + 1e-12, w_in * (t_o - t_g), 1)
    _count(chk, ph, 2, in_gear and (t_spin < 0.0 or t_pump < 0.0))
    _count(chk, ph, 3, t_cl * (w_e - w_t) < -tol * abs(t_cl) * (abs(w_e) + abs(w_t)) - 1e-12, -t_cl * (w_e - w_t), 2)
    sliding = in_gear and shifting and t_c * (w_t - w_in) < -tol * abs(t_c) * (abs(w_t) + abs(w_in)) - 1e-12
    gained = jump_J > 8.0 * EPS * jump_mag_J + 1e-12
    created = ((jump_J / p.step_s if jump_J > 0 else 0.0)
               + (max(-t_c * (w_t - w_in), 0.0) if in_gear and shifting else 0.0))
    _count(chk, ph, 4, sliding or gained, created, 3)
    _count(chk, ph, 5, in_gear and not (0.0 < efficiency <= 1.0))
    n_e = w_e * RPM_PER_RADPS
    _count(chk, ph, 6, t_e > t_max + tol * abs(t_max) + 1e-9)
    _count(chk, ph, 7, t_e < t_mot - tol * abs(t_mot) - 1e-9)
    _count(chk, ph, 8, n_e > n_top * (1 + tol))
    _count(chk, ph, 9, cut and fuel_map_g_per_s > 0.0)
    _count(chk, ph, 10, n_e > p.shift_max_engine_speed_rpm * (1 + tol))
    p_i, p_t = t_imp * w_e, t_tb * w_t
    _count(chk, ph, 11, p_t - p_i > tol * (abs(p_i) + abs(p_t)) + 1e-9, p_t - p_i, 4)


# a call, not inlined (a third off the compile); without numba's reference counting (``_nrt=False``:
# it allocates nothing), since counting the arrays it is passed cost two atomic updates each, every step
@njit(cache=True, error_model="numpy", _nrt=False)
def check_step(chk, prev, ph, p, ref, step, end, applied, fuel):
    """Add one step's checks to segment ``ph`` of ``chk`` and remember its end speeds in ``prev``.

    Parameters
    ----------
    chk, prev : ndarray
        Per-segment sums (``CHK_NAMES``) and the previous step's end speeds (:func:`new_state`).
    ph : int
        The segment (row of ``chk``).
    p : AuditScalars
        The run scalars the checks read (:func:`audit_scalars`; ``step_s`` [s] among them).
    ref : tuple of ndarray
        ``engine.nc`` as the audit read it: speed [rpm] and torque [Nm] grids, fuel
        (speed, torque) [g/s], max-torque and motoring curves [Nm].
    step : Step
        The step at its start (after a shift's engagement; ``simulate.records.Step``): in gear (not
        neutral), shifting, vehicle [m/s], engine and turbine [rad/s] speeds, overall ratio [-].
    end : StepEnd
        Vehicle [m/s], engine and turbine [rad/s] speeds at the end of the step.
    applied : Applied
        The torques [Nm] and forces [N] the step applied, its gear efficiency [-] and impeller
        stiffness [Nm s] (the static rolling resistance and brake force are read only for a stop
        within the step, where they take what stopping needs).
    fuel : Fuel
        The torque the map fuel was read at [Nm], the loop's map fuel [g/s], fuel cut.

    Notes
    -----
    A real call, not inlined: the loop's own arithmetic stays free of the checks'
    register pressure, and the call costs less than the record of every step it replaces.
    Compiled without reference counting (``_nrt=False``): numba otherwise takes a reference
    to each array argument on entry and drops it on return, an atomic update each, which
    was a third of an audited run's time (``tests/test_refcounts.py``).
    """
    ref_n, ref_t, ref_fuel, ref_tmax, ref_tmot = ref
    dt, w_e, w_e1 = p.step_s, step.engine_radps, end.engine_radps
    fuel_torque_Nm, fuel_map_g_per_s, cut = fuel.torque_Nm, fuel.map_g_per_s, fuel.cut
    jump_J, jump_mag = recompute(chk, ph, prev, p, step, end, applied)
    n_e = w_e * RPM_PER_RADPS
    i_n = _cell(ref_n, n_e, prev[3])
    curves = (_interp(ref_n, ref_tmax, i_n, n_e), _interp(ref_n, ref_tmot, i_n, n_e), ref_n[ref_n.shape[0] - 1])
    invariants(chk, ph, p, step, end, applied, fuel, curves, (jump_J, jump_mag))
    # fuel side: engine.nc's fuel at the operating point; the loop's fuel through its efficiency there
    j_t = _cell(ref_t, fuel_torque_Nm, prev[4])
    f_ref = 0.0 if cut else max(_bilinear(ref_n, ref_t, ref_fuel, i_n, j_t, n_e, fuel_torque_Nm), 0.0)
    chk[_u(ph), C_FUEL] += f_ref * dt
    fuelled = not cut and fuel_torque_Nm > 0.0 and f_ref > 0.0
    eta = fuel_torque_Nm * w_e / (f_ref * p.fuel_lhv_J_per_g) if fuelled else 0.0
    chk[_u(ph), C_FUEL + 1] += fuel_torque_Nm * w_e * dt if fuelled else 0.0
    chk[_u(ph), C_FUEL + 2] += fuel_map_g_per_s * p.fuel_lhv_J_per_g * eta * dt if fuelled else 0.0
    # the held and sampled engine work (a figure of the step's discretisation)
    t_e = applied.engine_Nm
    chk[_u(ph), C_HELD] += t_e * 0.5 * (w_e + w_e1)
    chk[_u(ph), C_SAMPLED] += t_e * w_e
    chk[_u(ph), C_FIRST] = t_e * w_e if chk[_u(ph), C_STEPS] == 0.0 else chk[_u(ph), C_FIRST]
    chk[_u(ph), C_LAST] = t_e * w_e1
    chk[_u(ph), C_STEPS] += 1.0
    prev[0], prev[1], prev[2], prev[3], prev[4] = end.speed_mps, w_e1, end.turbine_radps, i_n, j_t
