"""The energy ledger: every term of the energy audit, booked per phase as the step applies it.

Every force's work is booked as :math:`F \\Delta t (v_0 + v_1)/2`, every torque's as
:math:`T \\Delta t (\\omega_0 + \\omega_1)/2`, from the same torques and forces that advanced the
states, and the kinetic energies as :math:`\\tfrac12 m (v_1^2 - v_0^2)` per mass and shaft, so the
sinks add up to the engine's positive work to rounding (``docs/simulator.md``, "Energy audit").
The audit's per-step checks (:mod:`simulate.audit_loop`) are written apart from this ledger.

References
----------
SAE 2015-01-1140 (ALPHA reports an energy audit per run).
"""

from __future__ import annotations

from numba import njit

from simulate.constants import OFF_TRACE_MPS
from simulate.lookup import _u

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


@njit(cache=True, inline="always", error_model="numpy")
def audit_step(acc, ph, p, step, end, applied, fuel, locked):
    """Add the step's energy terms to row ``ph`` of the accumulators; returns (fuel rate [g/s], mean speed [m/s]).

    Parameters
    ----------
    acc : ndarray
        Accumulators (phase, ``ACC_NAMES``).
    ph : int
        The phase (row of ``acc``).
    p : Scalars
        Run scalars (rolling radius [m], mass [kg], inertias [kg m²], fuel LHV [J/g], ``step_s``).
    step : Step
        In gear (not neutral), shifting, vehicle [m/s], engine and turbine [rad/s] speeds at the
        start of the step, overall ratio [-], the schedule's target at its end [m/s].
    end : StepEnd
        Vehicle [m/s], engine and turbine [rad/s] speeds at the end of the step.
    applied : Applied
        The torques [Nm] and forces [N] the step applied.
    fuel : Fuel
        Map, acceleration and tip-in fuel [g/s]; fuel cut.
    locked : bool
        The lockup clutch commanded applied.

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
    in_gear, shifting, ratio, target_mps, dt_s = not step.neutral, step.shifting, step.ratio, step.target_mps, p.step_s
    v, w_e, w_t0 = step.speed_mps, step.engine_radps, step.turbine_radps
    v1, w_e1, w_t1 = end.speed_mps, end.engine_radps, end.turbine_radps
    t_e, t_acc, t_imp, t_tb, t_cl = applied.engine_Nm, applied.accessory_Nm, applied.impeller_Nm, applied.turbine_Nm, \
        applied.lockup_Nm
    t_c, t_in, t_spin, t_pump, t_out = applied.shift_clutch_Nm, applied.input_Nm, applied.spin_Nm, applied.pump_Nm, \
        applied.output_Nm
    f_a, f_bb, f_cc, f_b = applied.road_A_N, applied.road_B_N, applied.road_C_N, applied.brake_N
    f_map, f_accel, f_tip, cut = fuel.map_g_per_s, fuel.accel_g_per_s, fuel.tipin_g_per_s, fuel.cut
    r = p.rolling_radius_m
    vm = 0.5 * (v + v1)
    wem = 0.5 * (w_e + w_e1)
    wtm = 0.5 * (w_t0 + w_t1)
    wom = vm / r
    wim = ratio * wom
    pe = t_e * wem * dt_s
    # every term is added every step, 0 where it does not apply (adding 0 leaves a sum's bits
    # unchanged): a body without branches lets the compiler drop the accumulator's refcount update
    acc[_u(ph), A_ENG_POS] += pe if pe >= 0.0 else 0.0
    acc[_u(ph), A_ENG_MOT] -= pe if pe < 0.0 else 0.0
    acc[_u(ph), A_ACC] += t_acc * wem * dt_s
    acc[_u(ph), A_CONV] += (t_imp * wem - t_tb * wtm) * dt_s
    acc[_u(ph), A_LOCK] += t_cl * (wem - wtm) * dt_s
    acc[_u(ph), A_SHIFT] += t_c * (wtm - wim) * dt_s if in_gear and shifting else 0.0
    acc[_u(ph), A_SPIN] += t_spin * wim * dt_s if in_gear else 0.0
    acc[_u(ph), A_PUMP] += t_pump * wem * dt_s if in_gear else 0.0
    acc[_u(ph), A_GEAR] += ((t_in - t_spin) * wim - t_out * wom) * dt_s if in_gear else 0.0
    acc[_u(ph), A_RL_A] += f_a * vm * dt_s
    acc[_u(ph), A_RL_B] += f_bb * vm * dt_s
    acc[_u(ph), A_RL_C] += f_cc * vm * dt_s
    acc[_u(ph), A_BRAKE] += f_b * vm * dt_s
    acc[_u(ph), A_KE_V] += 0.5 * p.mass_kg * (v1 * v1 - v * v)
    acc[_u(ph), A_KE_E] += 0.5 * p.engine_inertia_kgm2 * (w_e1 * w_e1 - w_e * w_e)
    acc[_u(ph), A_KE_I] += 0.5 * p.impeller_inertia_kgm2 * (w_e1 * w_e1 - w_e * w_e)
    acc[_u(ph), A_KE_T] += 0.5 * p.turbine_inertia_kgm2 * (w_t1 * w_t1 - w_t0 * w_t0)
    f_tot = f_map + f_accel + f_tip
    acc[_u(ph), A_F_MAP] += f_map * dt_s
    acc[_u(ph), A_F_ACC] += f_accel * dt_s
    acc[_u(ph), A_F_TIP] += f_tip * dt_s
    acc[_u(ph), A_FUEL_E] += f_tot * dt_s * p.fuel_lhv_J_per_g
    acc[_u(ph), A_DIST] += vm * dt_s
    acc[_u(ph), A_TIME] += dt_s
    acc[_u(ph), A_OFF] += dt_s if abs(v1 - target_mps) > OFF_TRACE_MPS else 0.0
    acc[_u(ph), A_CUT] += dt_s if cut else 0.0
    acc[_u(ph), A_LOCKT] += dt_s if locked else 0.0
    return f_tot, vm


@njit(cache=True, inline="always", error_model="numpy")
def audit_engagement(acc, ph, dke_vehicle_J, dke_turbine_J):
    """Book a shift's end (:func:`shift_engagement`): the kinetic energy lost is the shift clutch's loss [J]."""
    acc[_u(ph), A_KE_V] += dke_vehicle_J
    acc[_u(ph), A_KE_T] += dke_turbine_J
    acc[_u(ph), A_SHIFT] -= dke_vehicle_J + dke_turbine_J
