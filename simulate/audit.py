"""The energy audit that can fail: every run checked after the fact against things other than its ledger.

The in-loop ledger (:func:`simulate.stages.audit_step`) books every sink with the
torques and forces that update the states, so its closure is an identity of
the integrator: a component that creates energy (a turbine torque too high, a
gear efficiency above 1) still closes at 100 %. This module checks each run
from its per-step record (``simulate.core.AUDIT_TRACE_NAMES``, kept in memory,
never written to ``traces/*.nc``) against independent references:

* **fuel side** (:func:`fuel_checks`): the map fuel at every fuelled step's
  operating point, looked up here in ``engine.nc`` as read from disk
  (:func:`read_engine_reference`, not the loop's arrays), against the loop's
  map fuel; and the fuel-side closure, the loop's fuel energy through the
  map's efficiency at each operating point against the engine's work;
* **recomputation** (:func:`recompute_sinks`): every sink integrated again
  from the recorded states: the torque held over each step times the
  trapezoid of its shaft's speed samples at the step's two ends (exact for the
  model's piecewise-linear speeds); road-load forces recomputed from the speed
  samples and the road-load coefficients, not the forces the stage returned;
  kinetic energies from the first and last speed samples of the phase;
  shift-engagement losses from the jumps of the speed samples; distance from
  the speeds. Compared with the ledger within a rounding bound
  (:func:`rounding_tolerance_J`);
* **invariants** (:data:`INVARIANTS`): checked at every step, each a counted
  violation: no component creates energy, efficiency in (0, 1], engine torque
  within the motoring and max-torque curves of ``engine.nc``, engine speed
  within its cap.

:func:`check_run` gives the per-phase columns appended to ``audit.csv``;
:func:`failures` the messages of a run that fails.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd

from simulate.errors import InputError
from simulate.scalars import Scalars

#: the shaft whose torque balance carries the transmission's pump loss in the step loop
#: (``"impeller"``: the pump turns with the converter's impeller hub and is taken from the
#: engine shaft, :func:`simulate.stages.pump_loss_Nm`; ``"transmission_input"``: the pump torque
#: as part of the spin loss at the gearbox input, as the loop charged it before). The
#: recomputation charges the pump at this shaft's speed; a ledger charging it at the other fails.
PUMP_SHAFT = "impeller"
PUMP_SHAFTS = ("transmission_input", "impeller")

EPS = float(np.finfo(np.float64).eps)
#: relative tolerance of an invariant: rounding of the products compared (a few ulp) [-]
INVARIANT_REL_TOL = 1e-9
#: the fuel-side checks compare two bilinear lookups of the same table, one in the loop and
#: one here: they agree to rounding [-]
FUEL_REL_TOL = 1e-9

#: the ledger terms recomputed, in ``audit.csv`` order
RECOMPUTED = (
    "engine_positive_work_J", "engine_motoring_work_J", "accessory_J", "converter_loss_J",
    "lockup_clutch_loss_J", "shift_clutch_loss_J", "gear_loss_J", "spin_loss_J", "pump_loss_J",
    "road_load_A_J", "road_load_B_J", "road_load_C_J", "brake_J", "ke_vehicle_J", "ke_engine_J",
    "ke_impeller_J", "ke_turbine_J",
)

#: invariant name -> what it checks (each a count of violating steps in ``audit.csv``)
INVARIANTS = {
    "converter_creates_energy": "converter output power above its input power at the table's impeller torque "
                                "(drive or back-drive)",
    "gearbox_creates_energy": "gearbox output power above the power reaching the gears",
    "spin_loss_negative": "spin or pump loss torque below zero",
    "lockup_clutch_creates_energy": "lockup clutch torque with the slip (dissipation below zero)",
    "shift_clutch_creates_energy": "oncoming clutch torque with its slip, or an engagement gaining energy",
    "efficiency_out_of_range": "gear efficiency applied outside (0, 1]",
    "engine_torque_above_max": "engine torque above engine.nc max_torque_Nm at its speed",
    "engine_torque_below_motoring": "engine torque below engine.nc motoring_torque_Nm at its speed",
    "engine_speed_above_cap": "engine speed above its cap, the highest speed of engine.nc",
    "fuel_during_cut": "map fuel while the fuel is cut",
}
#: invariants about energy: each also sums the energy the component created [J]; every invariant
#: fails the run on any violating step
ENERGY_INVARIANTS = ("converter_creates_energy", "gearbox_creates_energy", "lockup_clutch_creates_energy",
                     "shift_clutch_creates_energy")
#: counted and reported, not failing: steps above the shift strategy's upper engine speed
#: (``shift_max_engine_speed_rpm``, a controller setting rather than a limit of the engine), and
#: steps where the converter's impeller torque, linearised to the end-of-step engine speed,
#: changed sign against the table's so that the applied torques create energy (an artifact of
#: the linearly implicit engine-speed step, ``simulate.stages.converter_turbine_torque``)
REPORTED = {"engine_speed_above_shift_limit": "engine speed above shift_max_engine_speed_rpm",
            "converter_linearised_creates_energy": "converter output power above its input power at the "
                                                   "linearised (applied) impeller torque"}


@dataclasses.dataclass(frozen=True)
class EngineReference:
    """``engine.nc`` as the audit reads it, apart from the loop's arrays.

    Attributes
    ----------
    file : str
    speed_rpm, torque_Nm : ndarray
        Grids [rpm], [Nm].
    fuel_g_per_s : ndarray
        Fuel (speed, torque) [g/s].
    max_torque_Nm, motoring_torque_Nm : ndarray
        Curves on ``speed_rpm`` [Nm].
    """

    file: str
    speed_rpm: np.ndarray
    torque_Nm: np.ndarray
    fuel_g_per_s: np.ndarray
    max_torque_Nm: np.ndarray
    motoring_torque_Nm: np.ndarray


def read_engine_reference(path: str | Path) -> EngineReference:
    """Read the fuel map and torque curves of ``engine.nc`` for the audit."""
    from simulate.inputs import _read_netcdf, _var

    ds = _read_netcdf(path)
    try:
        fuel = _var(ds, path, "fuel_g_per_s", ("speed_rpm", "torque_Nm")).values.astype(float)
        v = {name: ds.variables[name].values.astype(float)
             for name in ("speed_rpm", "torque_Nm", "max_torque_Nm", "motoring_torque_Nm")}
    except (KeyError, ValueError, InputError) as exc:
        raise InputError(path, "fuel_g_per_s(speed_rpm, torque_Nm), max_torque_Nm and motoring_torque_Nm",
                         found=str(exc)) from exc
    return EngineReference(str(path), v["speed_rpm"], v["torque_Nm"], fuel, v["max_torque_Nm"],
                           v["motoring_torque_Nm"])


def bilinear(x_grid, y_grid, table, x, y):
    """Bilinear interpolation on increasing grids, held at the edges (vectorised).

    Notes
    -----
    Written apart from :mod:`simulate.lookup` (the loop's lookup) so that the
    audit's reading of a table does not share the code it checks.
    """
    x = np.clip(np.asarray(x, float), x_grid[0], x_grid[-1])
    y = np.clip(np.asarray(y, float), y_grid[0], y_grid[-1])
    i = np.clip(np.searchsorted(x_grid, x, side="right") - 1, 0, x_grid.size - 2)
    j = np.clip(np.searchsorted(y_grid, y, side="right") - 1, 0, y_grid.size - 2)
    fx = (x - x_grid[i]) / (x_grid[i + 1] - x_grid[i])
    fy = (y - y_grid[j]) / (y_grid[j + 1] - y_grid[j])
    return ((1 - fx) * (1 - fy) * table[i, j] + fx * (1 - fy) * table[i + 1, j]
            + (1 - fx) * fy * table[i, j + 1] + fx * fy * table[i + 1, j + 1])


def rounding_tolerance_J(magnitudes_J: np.ndarray) -> float:
    """Bound on the difference of two float64 sums of the same ``n`` step terms [J].

    Notes
    -----
    Each of two recursive sums of :math:`n` terms errs by at most
    :math:`n \\epsilon \\sum |e_k|` (Higham, *Accuracy and Stability of
    Numerical Algorithms*, 2nd ed., §4.2), so the two differ by at most
    :math:`2 n \\epsilon \\sum_k m_k`, with :math:`m_k` the step's magnitude (the
    sum of the absolute values of the products forming the term), plus the
    same for the recomputation's own products.
    """
    m = np.asarray(magnitudes_J, float)
    return float(4.0 * max(m.size, 1) * EPS * np.sum(np.abs(m)))


def _cols(tr: pd.DataFrame) -> dict[str, np.ndarray]:
    return {c: tr[c].to_numpy(float) for c in tr.columns}


def _previous(end: np.ndarray, start: np.ndarray) -> np.ndarray:
    """The state each step started from before any jump: the previous step's end (first: its own start)."""
    prev = np.empty_like(start)
    prev[0] = start[0]
    prev[1:] = end[:-1]
    return prev


def step_energies(c: dict[str, np.ndarray], p: Scalars, dt: float) -> tuple[dict, dict]:
    """Every recomputed term per step [J], and its rounding magnitude per step [J].

    Kinetic energies are per step here too; :func:`recompute_sinks` sums them
    (a telescoping sum, the first and last speed samples of the phase).
    """
    r = p.rolling_radius_m
    v, v1 = c["speed_mps"], c["speed_end_mps"]
    we, we1 = c["engine_speed_radps"], c["engine_speed_end_radps"]
    wt, wt1 = c["turbine_speed_radps"], c["turbine_speed_end_radps"]
    g, in_gear, shifting = c["overall_ratio"], c["in_gear"] > 0.5, c["shifting"] > 0.5
    vm, wem, wtm = 0.5 * (v + v1), 0.5 * (we + we1), 0.5 * (wt + wt1)
    wom = vm / r
    wim = g * wom
    t_e, t_acc, t_imp = c["engine_torque_Nm"], c["accessory_torque_Nm"], c["impeller_torque_Nm"]
    t_tb, t_cl, t_c = c["turbine_torque_Nm"], c["lockup_clutch_torque_Nm"], c["shift_clutch_torque_Nm"]
    t_in, t_spin, t_pump, t_out = (c["gear_input_torque_Nm"], c["spin_torque_Nm"], c["pump_torque_Nm"],
                                   c["trans_output_torque_Nm"])
    pump_w = wim if PUMP_SHAFT == "transmission_input" else wem
    # road load from the speed samples and the coefficients (a stop within the step: the static
    # rolling resistance takes only what stopping needs, as recorded)
    stop = (v1 <= 0.0) & (v > 0.0)
    f_a = np.where(stop, c["road_load_A_N"], p.road_load_A_N)
    moving = v > 0.0
    f_b = np.where(moving, p.road_load_B_N_per_mps * v, 0.0)
    f_c = np.where(moving, p.road_load_C_N_per_mps2 * v * v, 0.0)
    # shift engagement: the jump of the speed samples between a step's end and the next one's start
    v_prev, wt_prev = _previous(v1, v), _previous(wt1, wt)
    dke_v_jump = 0.5 * p.mass_kg * (v * v - v_prev * v_prev)
    dke_t_jump = 0.5 * p.turbine_inertia_kgm2 * (wt * wt - wt_prev * wt_prev)
    pe = t_e * wem * dt
    gear_on = in_gear.astype(float)
    e = {
        "engine_positive_work_J": np.where(pe >= 0.0, pe, 0.0),
        "engine_motoring_work_J": np.where(pe < 0.0, -pe, 0.0),
        "accessory_J": t_acc * wem * dt,
        "converter_loss_J": (t_imp * wem - t_tb * wtm) * dt,
        "lockup_clutch_loss_J": t_cl * (wem - wtm) * dt,
        "shift_clutch_loss_J": np.where(in_gear & shifting, t_c * (wtm - wim) * dt, 0.0) - dke_v_jump - dke_t_jump,
        "gear_loss_J": gear_on * ((t_in - t_spin) * wim - t_out * wom) * dt,
        # the recorded spin torque is the gearbox's own (the pump's share charged apart, on PUMP_SHAFT)
        "spin_loss_J": gear_on * t_spin * wim * dt,
        "pump_loss_J": gear_on * t_pump * pump_w * dt,
        "road_load_A_J": f_a * vm * dt,
        "road_load_B_J": f_b * vm * dt,
        "road_load_C_J": f_c * vm * dt,
        "brake_J": c["brake_force_N"] * vm * dt,
        "ke_vehicle_J": 0.5 * p.mass_kg * (v1 * v1 - v_prev * v_prev),
        "ke_engine_J": 0.5 * p.engine_inertia_kgm2 * (we1 * we1 - _previous(we1, we) ** 2),
        "ke_impeller_J": 0.5 * p.impeller_inertia_kgm2 * (we1 * we1 - _previous(we1, we) ** 2),
        "ke_turbine_J": 0.5 * p.turbine_inertia_kgm2 * (wt1 * wt1 - wt_prev * wt_prev),
    }
    mag = {
        "engine_positive_work_J": np.abs(pe), "engine_motoring_work_J": np.abs(pe),
        "accessory_J": np.abs(e["accessory_J"]),
        "converter_loss_J": (np.abs(t_imp * wem) + np.abs(t_tb * wtm)) * dt,
        "lockup_clutch_loss_J": np.abs(t_cl) * (np.abs(wem) + np.abs(wtm)) * dt,
        # a jump term is exactly 0 where the speeds did not jump: its rounding counts only at engagements
        "shift_clutch_loss_J": (np.abs(t_c) * (np.abs(wtm) + np.abs(wim)) * dt
                                + np.where((v != v_prev) | (wt != wt_prev),
                                           0.5 * p.mass_kg * (v * v + v_prev * v_prev)
                                           + 0.5 * p.turbine_inertia_kgm2 * (wt * wt + wt_prev * wt_prev), 0.0)),
        "gear_loss_J": (np.abs(t_in * wim) + np.abs(t_spin * wim) + np.abs(t_out * wom)) * dt,
        "spin_loss_J": (np.abs(t_spin) + np.abs(t_pump)) * np.abs(wim) * dt,
        "pump_loss_J": np.abs(t_pump) * (np.abs(wim) + np.abs(wem)) * dt,
        "road_load_A_J": np.abs(e["road_load_A_J"]), "road_load_B_J": np.abs(e["road_load_B_J"]),
        "road_load_C_J": np.abs(e["road_load_C_J"]), "brake_J": np.abs(e["brake_J"]),
        "ke_vehicle_J": 0.5 * p.mass_kg * (v1 * v1 + v * v + v_prev * v_prev),
        "ke_engine_J": 0.5 * p.engine_inertia_kgm2 * (we1 * we1 + we * we),
        "ke_impeller_J": 0.5 * p.impeller_inertia_kgm2 * (we1 * we1 + we * we),
        "ke_turbine_J": 0.5 * p.turbine_inertia_kgm2 * (wt1 * wt1 + wt * wt + wt_prev * wt_prev),
    }
    return e, mag


def invariant_violations(c: dict[str, np.ndarray], p: Scalars, ref: EngineReference
                         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per step, whether each invariant of :data:`INVARIANTS` (and :data:`REPORTED`) is violated,
    and for :data:`ENERGY_INVARIANTS` the power created [W] (0 where none)."""
    tol = INVARIANT_REL_TOL
    in_gear, shifting = c["in_gear"] > 0.5, c["shifting"] > 0.5
    we, wt = c["engine_speed_radps"], c["turbine_speed_radps"]
    v, r, g = c["speed_mps"], p.rolling_radius_m, c["overall_ratio"]
    t_imp, t_tb = c["impeller_torque_Nm"], c["turbine_torque_Nm"]
    # converter: loss T_i w_e - T_t w_t >= 0 at the speeds the step's torques were read at (drive:
    # impeller power in, turbine power out; back-drive: both negative, the turbine drives)
    p_i, p_t = t_imp * we, t_tb * wt
    conv_lin = p_t - p_i > tol * (np.abs(p_i) + np.abs(p_t)) + 1e-9
    # the table's impeller torque (before the step's linearisation to the end-of-step speed)
    # through the torque ratio the stage applied
    t_tab = t_imp - c["impeller_stiffness_Nm_s"] * (c["engine_speed_end_radps"] - we)
    ratio_applied = np.divide(t_tb, t_imp, out=np.zeros_like(t_tb), where=t_imp != 0.0)
    q_i, q_t = t_tab * we, ratio_applied * t_tab * wt
    conv = q_t - q_i > tol * (np.abs(q_i) + np.abs(q_t)) + 1e-9
    # gearbox: T_g w_in - T_out w_out = w_in (T_g - T_out / G) >= 0 (drive and back-drive alike)
    t_g = c["gear_input_torque_Nm"] - c["spin_torque_Nm"]
    t_o = c["trans_output_torque_Nm"] / g
    gearbox = in_gear & (t_o - t_g > tol * (np.abs(t_g) + np.abs(t_o)) + 1e-12)
    t_spin, t_pump = c["spin_torque_Nm"], c["pump_torque_Nm"]
    spin = in_gear & ((t_spin < 0.0) | (t_pump < 0.0))
    t_cl = c["lockup_clutch_torque_Nm"]
    lock = t_cl * (we - wt) < -tol * np.abs(t_cl) * (np.abs(we) + np.abs(wt)) - 1e-12
    w_in = g * v / r
    t_c = c["shift_clutch_torque_Nm"]
    v_prev, wt_prev = _previous(c["speed_end_mps"], v), _previous(c["turbine_speed_end_radps"], wt)
    jump = (0.5 * p.mass_kg * (v * v - v_prev * v_prev) + 0.5 * p.turbine_inertia_kgm2 * (wt * wt - wt_prev * wt_prev))
    jump_mag = 0.5 * p.mass_kg * (v * v + v_prev * v_prev) + 0.5 * p.turbine_inertia_kgm2 * (wt * wt + wt_prev * wt_prev)
    shift = ((in_gear & shifting & (t_c * (wt - w_in) < -tol * np.abs(t_c) * (np.abs(wt) + np.abs(w_in)) - 1e-12))
             | (jump > 8.0 * EPS * jump_mag + 1e-12))
    eff = c["gear_efficiency"]
    eff_bad = in_gear & ~((eff > 0.0) & (eff <= 1.0))
    n_e = c["engine_speed_rpm"]
    t_e = c["engine_torque_Nm"]
    t_max = np.interp(n_e, ref.speed_rpm, ref.max_torque_Nm)
    t_mot = np.interp(n_e, ref.speed_rpm, ref.motoring_torque_Nm)
    above = t_e > t_max + tol * np.abs(t_max) + 1e-9
    below = t_e < t_mot - tol * np.abs(t_mot) - 1e-9
    cap = n_e > ref.speed_rpm[-1] * (1 + tol)
    cut_fuel = (c["fuel_cut"] > 0.5) & (c["fuel_map_g_per_s"] > 0.0)
    created = {
        "converter_creates_energy": np.where(conv, q_t - q_i, 0.0),
        "converter_linearised_creates_energy": np.where(conv_lin, p_t - p_i, 0.0),
        "gearbox_creates_energy": np.where(gearbox, w_in * (t_o - t_g), 0.0),
        "lockup_clutch_creates_energy": np.where(lock, -t_cl * (we - wt), 0.0),
        "shift_clutch_creates_energy": np.where(shift, np.where(jump > 0, jump / p.step_s, 0.0)
                                                + np.maximum(-t_c * (wt - w_in), 0.0) * (in_gear & shifting), 0.0),
    }
    return {
        "engine_speed_above_shift_limit": n_e > p.shift_max_engine_speed_rpm * (1 + tol),
        "converter_linearised_creates_energy": conv_lin,
        "converter_creates_energy": conv, "gearbox_creates_energy": gearbox, "spin_loss_negative": spin,
        "lockup_clutch_creates_energy": lock, "shift_clutch_creates_energy": shift,
        "efficiency_out_of_range": eff_bad, "engine_torque_above_max": above,
        "engine_torque_below_motoring": below, "engine_speed_above_cap": cap, "fuel_during_cut": cut_fuel,
    }, created


def fuel_checks(c: dict[str, np.ndarray], p: Scalars, ref: EngineReference, dt: float) -> dict[str, np.ndarray]:
    """Per-step terms of the fuel-side checks.

    Returns
    -------
    dict
        ``map_g`` (the loop's map fuel of the step [g]), ``ref_g`` (engine.nc's at the
        step's operating point, 0 in a cut [g]), ``work_J`` (engine work at the operating
        point over the step, fuelled steps with positive torque [J]) and ``through_map_J``
        (the loop's fuel energy through the map's efficiency at that point [J]).

    Notes
    -----
    Fuel-side closure: with :math:`\\eta(n, T) = T \\omega / (\\dot m_{map}(n, T)\\,LHV)`
    the map's brake efficiency at the operating point,
    :math:`\\sum \\dot m_{loop} LHV \\eta \\Delta t = \\sum T \\omega \\Delta t`
    when the loop burns what the map says; a fuel map scaled by k in the loop gives k × 100 %.
    :math:`T` is the torque the fuel was read at (``fuel_torque_Nm``): an upshift's torque
    reduction retards the spark and keeps the fuel (:func:`simulate.stages.upshift_torque_Nm`),
    so the brake torque then sits below it and the difference leaves as exhaust heat (the
    realised efficiency of the phase drops; it can never rise above the map's).
    """
    n_e, t_e = c["engine_speed_rpm"], c["fuel_torque_Nm"]
    cut = c["fuel_cut"] > 0.5
    f_loop = c["fuel_map_g_per_s"]
    f_ref = np.maximum(bilinear(ref.speed_rpm, ref.torque_Nm, ref.fuel_g_per_s, n_e, t_e), 0.0)
    f_ref = np.where(cut, 0.0, f_ref)
    w = c["engine_speed_radps"]
    ok = ~cut & (t_e > 0.0) & (f_ref > 0.0)
    work = np.where(ok, t_e * w * dt, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(ok, t_e * w / (f_ref * p.fuel_lhv_J_per_g), 0.0)
    through = np.where(ok, f_loop * p.fuel_lhv_J_per_g * eta * dt, 0.0)
    return {"map_g": f_loop * dt, "ref_g": f_ref * dt, "work_J": work, "through_map_J": through}


def peak_efficiency(ref: EngineReference, lhv_J_per_g: float) -> float:
    """Best brake efficiency of the map at any node [-]."""
    n, t = np.meshgrid(ref.speed_rpm, ref.torque_Nm, indexing="ij")
    # over every node: between nodes the ratio of two bilinear functions is monotone along each
    # axis, so no interpolated operating point is more efficient than the best node
    ok = (t > 0) & (ref.fuel_g_per_s > 0)
    eta = np.where(ok, t * n * math.pi / 30.0 / np.where(ok, ref.fuel_g_per_s, 1.0) / lhv_J_per_g, 0.0)
    return float(eta.max())


def check_run(fine: pd.DataFrame, acc: pd.DataFrame, p: Scalars, ref: EngineReference,
              phase_of_step: np.ndarray) -> pd.DataFrame:
    """The audit's check columns of one run, one row per phase (index as ``acc``) plus ``"all"``.

    Parameters
    ----------
    fine : DataFrame
        Every step's record (``simulate.core.TRACE_NAMES``).
    acc : DataFrame
        The in-loop ledger per phase (``simulate.core.ACC_NAMES``), index = phase.
    p : Scalars
    ref : EngineReference
    phase_of_step : ndarray
        The phase (``acc``'s index) of each row of ``fine``.

    Returns
    -------
    DataFrame
        Per phase: ``<term>_recompute_diff_J`` (ledger − recomputed) and
        ``<term>_recompute_tol_J`` for each of :data:`RECOMPUTED`,
        ``recompute_ok``; ``fuel_map_check_g``, ``fuel_map_check_diff_pct``,
        ``fuel_side_closure_pct``, ``engine_efficiency_pct``,
        ``engine_peak_efficiency_pct``, ``fuel_ok``; ``<invariant>_steps``
        for each of :data:`INVARIANTS`, ``invariants_ok``; ``audit_ok``.
    """
    dt = float(p.step_s)
    c = _cols(fine)
    e, mag = step_energies(c, p, dt)
    inv, created = invariant_violations(c, p, ref)
    fuel = fuel_checks(c, p, ref, dt)
    eta_peak = peak_efficiency(ref, p.fuel_lhv_J_per_g)
    groups = {ph: np.flatnonzero(phase_of_step == ph) for ph in acc.index}
    groups["all"] = np.arange(phase_of_step.size)
    rows = {}
    for ph, idx in groups.items():
        led = acc.sum(axis=0) if ph == "all" else acc.loc[ph]
        row: dict[str, float] = {}
        ok = True
        for name in RECOMPUTED:
            diff = float(led[name]) - float(np.sum(e[name][idx]))
            tol = rounding_tolerance_J(mag[name][idx]) + 1e-9
            row[f"{name}_recompute_diff_J"] = diff
            row[f"{name}_recompute_tol_J"] = tol
            ok &= abs(diff) <= tol
        row["recompute_ok"] = bool(ok)
        ref_g = float(np.sum(fuel["ref_g"][idx]))
        work = float(np.sum(fuel["work_J"][idx]))
        through = float(np.sum(fuel["through_map_J"][idx]))
        loop_g = float(led["fuel_map_g"])
        row["fuel_map_check_g"] = ref_g
        row["fuel_map_check_diff_pct"] = 100.0 * (loop_g - ref_g) / ref_g if ref_g > 0 else 0.0
        row["fuel_side_closure_pct"] = 100.0 * through / work if work > 0 else 100.0
        fuel_e = loop_g * p.fuel_lhv_J_per_g
        row["engine_efficiency_pct"] = 100.0 * work / fuel_e if fuel_e > 0 else 0.0
        row["engine_peak_efficiency_pct"] = 100.0 * eta_peak
        row["fuel_ok"] = bool(abs(loop_g - ref_g) <= FUEL_REL_TOL * max(ref_g, loop_g) + 1e-9
                              and abs(through - work) <= FUEL_REL_TOL * work + 1e-9
                              and row["engine_efficiency_pct"] <= row["engine_peak_efficiency_pct"] * (1 + FUEL_REL_TOL))
        inv_ok = True
        for name in INVARIANTS:
            k = int(np.count_nonzero(inv[name][idx]))
            row[f"{name}_steps"] = k
            if name in ENERGY_INVARIANTS:
                row[f"{name}_J"] = float(np.sum(created[name][idx])) * dt
            inv_ok &= k == 0
        for name in REPORTED:
            row[f"{name}_steps"] = int(np.count_nonzero(inv[name][idx]))
            if name in created:
                row[f"{name}_J"] = float(np.sum(created[name][idx])) * dt
        row["invariants_ok"] = bool(inv_ok)
        row["engine_work_sampled_diff_pct"] = sampled_work_diff_pct(c, idx, dt)
        row["audit_ok"] = bool(row["recompute_ok"] and row["fuel_ok"] and row["invariants_ok"])
        rows[str(ph)] = row
    return pd.DataFrame.from_dict(rows, orient="index")


def sampled_work_diff_pct(c: dict[str, np.ndarray], idx: np.ndarray, dt: float) -> float:
    """Net engine work by the trapezoid of the sampled power against the model's own, over steps ``idx`` [%].

    Notes
    -----
    The model holds each torque over its step (:math:`\\sum T_k \\bar\\omega_k \\Delta t`); the
    trapezoid of the power samples :math:`P_k = T_k \\omega_k` reads the torque as varying
    linearly between steps instead. The two differ by
    :math:`\\tfrac{1}{2}\\Delta t \\sum_k (T_{k+1} - T_k)\\,\\omega_{k+1}`: how much the result
    depends on resolving the torque within a step, a figure of the step's discretisation
    (reported, not a pass/fail check; the step-size study judges the step).
    """
    if idx.size == 0:
        return 0.0
    t_e, we, we1 = c["engine_torque_Nm"][idx], c["engine_speed_radps"][idx], c["engine_speed_end_radps"][idx]
    held = float(np.sum(t_e * 0.5 * (we + we1)) * dt)
    power = np.append(t_e * we, t_e[-1] * we1[-1])
    sampled = float(np.sum(0.5 * (power[:-1] + power[1:])) * dt)
    return 100.0 * (sampled - held) / abs(held) if held else 0.0


def failures(audit: pd.DataFrame) -> list[str]:
    """One message per failed check of an audit table (``audit.csv``): empty when every run passes."""
    if "audit_ok" not in audit:
        return []
    out = []
    for _, r in audit.loc[~audit["audit_ok"].astype(bool)].iterrows():
        where = f"{r['test_weight']}/{r['cycle']} phase {r['phase']}"
        if not r["recompute_ok"]:
            worst = max(RECOMPUTED, key=lambda n: abs(r[f"{n}_recompute_diff_J"]) / r[f"{n}_recompute_tol_J"])
            out.append(f"{where}: {worst} differs from its recomputation from the states by "
                       f"{r[f'{worst}_recompute_diff_J']:.6g} J (tolerance {r[f'{worst}_recompute_tol_J']:.3g} J)")
        if not r["fuel_ok"]:
            out.append(f"{where}: fuel side does not close: map fuel {r['fuel_map_check_diff_pct']:+.6f} % against "
                       f"engine.nc at the operating points, fuel-side closure {r['fuel_side_closure_pct']:.6f} %, "
                       f"engine efficiency {r['engine_efficiency_pct']:.3f} % (map peak "
                       f"{r['engine_peak_efficiency_pct']:.3f} %)")
        bad = [f"{n} ({int(r[f'{n}_steps'])} steps" + (f", {r[f'{n}_J']:.6g} J created)" if n in ENERGY_INVARIANTS
                                                       else ")") for n in INVARIANTS if r[f"{n}_steps"] > 0]
        if bad:
            out.append(f"{where}: invariants violated: {', '.join(bad)}")
    return out


def check_columns() -> tuple[str, ...]:
    """The columns :func:`check_run` appends to ``audit.csv``, in order."""
    cols = []
    for name in RECOMPUTED:
        cols += [f"{name}_recompute_diff_J", f"{name}_recompute_tol_J"]
    cols += ["recompute_ok", "fuel_map_check_g", "fuel_map_check_diff_pct", "fuel_side_closure_pct",
             "engine_efficiency_pct", "engine_peak_efficiency_pct", "fuel_ok"]
    for name in INVARIANTS:
        cols += [f"{name}_steps"] + ([f"{name}_J"] if name in ENERGY_INVARIANTS else [])
    for name in REPORTED:
        cols += [f"{name}_steps"] + ([f"{name}_J"] if name == "converter_linearised_creates_energy" else [])
    cols += ["invariants_ok", "engine_work_sampled_diff_pct", "audit_ok"]
    return tuple(cols)
