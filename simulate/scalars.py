"""The simulator's scalar parameters: one declared table, from which the core's named tuple is made.

Each row of :data:`SCALARS` names one scalar the step loop reads, its unit,
where its value comes from and its default:

* ``source`` ``"simulation.<field>"``: a field of the ``simulation:`` block
  (:class:`simulate.params.SimulationParameters`, which holds the default and
  documents it), turned into the core's unit by ``convert``;
* any other ``source``: a value :func:`simulate.inputs.build_model` computes
  from the derived files (``default`` NaN: it must be given).

:class:`Scalars` is a :func:`collections.namedtuple` with one float field
per row, in the table's order; numba compiles ``p.step_s`` to a read of a
register or stack slot, as fast as the numbered array slots it replaces.
A new scalar is one row here and its use in a stage.
"""

from __future__ import annotations

import math
from collections import namedtuple
from collections.abc import Callable, Mapping
from typing import NamedTuple

from simulate.errors import InputError
from simulate.params import SHIFT_STRATEGIES, SimulationParameters

MPH_TO_MPS = 0.44704
RPM_TO_RADPS = math.pi / 30.0


def _same(x):
    return float(x)


def _pct(x):
    return x / 100.0


def _mph(x):
    return x * MPH_TO_MPS


def _rpm_to_radps(x):
    return x * RPM_TO_RADPS


def _flag(x):
    return 1.0 if x else 0.0


def _strategy_code(x):
    return float(SHIFT_STRATEGIES.index(x))


class Scalar(NamedTuple):
    """One row of the parameter table."""

    name: str
    unit: str
    source: str
    default: float = math.nan
    convert: Callable[[object], float] | None = None


_D = "derived"
SCALARS: tuple[Scalar, ...] = (
    Scalar("mass_kg", "kg", f"{_D}: vehicle.json road_load.<test weight>.etw_lb x simulation.dynamic_mass_factor"),
    Scalar("rolling_radius_m", "m", f"{_D}: vehicle.json rolling_radius_m"),
    Scalar("road_load_A_N", "N", f"{_D}: vehicle.json road_load.<test weight>.adjusted_N[0]"),
    Scalar("road_load_B_N_per_mps", "N/(m/s)", f"{_D}: vehicle.json road_load.<test weight>.adjusted_N[1]"),
    Scalar("road_load_C_N_per_mps2", "N/(m/s)^2", f"{_D}: vehicle.json road_load.<test weight>.adjusted_N[2]"),
    Scalar("engine_inertia_kgm2", "kg m^2", f"{_D}: engine.nc attribute inertia_kgm2"),
    Scalar("impeller_inertia_kgm2", "kg m^2", f"{_D}: vehicle.json inertia.tc_impeller_kgm2"),
    Scalar("turbine_inertia_kgm2", "kg m^2", f"{_D}: vehicle.json inertia.tc_turbine_kgm2"),
    Scalar("idle_speed_rpm", "rpm", f"{_D}: engine.nc attribute idle_speed_rpm"),
    Scalar("accessory_load_W", "W", f"{_D}: vehicle.json accessories (engine_load_W, or electrical / alternator + mechanical)"),
    Scalar("rated_power_W", "W", f"{_D}: engine.nc max over speed of max_torque_Nm x speed"),
    Scalar("shift_max_engine_speed_rpm", "rpm",
           f"{_D}: simulation.alphashift.max_engine_speed_fraction x engine.nc last speed_rpm"),
    Scalar("shift_min_engine_speed_rpm", "rpm", f"{_D}: simulation.alphashift.min_engine_speed_factor x idle_speed_rpm"),
    Scalar("step_s", "s", "simulation.step_s", convert=_same),
    Scalar("shift_duration_s", "s", "simulation.shift_duration_s", convert=_same),
    Scalar("upshift_torque_reduction", "1", "simulation.upshift_torque_reduction_pct", convert=_pct),
    Scalar("shift_strategy_code", "1", "simulation.shift_strategy", convert=_strategy_code),
    Scalar("torque_reserve", "1", "simulation.alphashift.torque_reserve_pct", convert=_pct),
    Scalar("torque_reserve_hysteresis", "1", "simulation.alphashift.torque_reserve_hysteresis_pct", convert=_pct),
    Scalar("fuel_hysteresis", "1", "simulation.alphashift.hysteresis_pct", convert=_pct),
    Scalar("min_time_in_gear_s", "s", "simulation.alphashift.min_time_in_gear_s", convert=_same),
    Scalar("decision_interval_s", "s", "simulation.alphashift.decision_interval_s", convert=_same),
    Scalar("lockup_min_gear", "1", "simulation.lockup.min_gear", convert=_same),
    Scalar("lockup_min_speed_mps", "m/s", "simulation.lockup.min_speed_mph", convert=_mph),
    Scalar("lockup_slip_target_radps", "rad/s", "simulation.lockup.slip_target_rpm", convert=_rpm_to_radps),
    Scalar("lockup_time_constant_s", "s", "simulation.lockup.time_constant_s", convert=_same),
    Scalar("lockup_unlock_during_shifts", "1", "simulation.lockup.unlock_during_shifts", convert=_flag),
    Scalar("flare_rpm", "rpm", "simulation.idle.flare_rpm", convert=_same),
    Scalar("flare_duration_s", "s", "simulation.idle.flare_duration_s", convert=_same),
    Scalar("flare_trigger_speed_mps", "m/s", "simulation.idle.flare_trigger_speed_mph", convert=_mph),
    Scalar("governor_kp_Nm_per_rpm", "Nm/rpm", "simulation.idle.governor_kp_Nm_per_rpm", convert=_same),
    Scalar("governor_ki_Nm_per_rpm_s", "Nm/(rpm s)", "simulation.idle.governor_ki_Nm_per_rpm_s", convert=_same),
    Scalar("fuel_cut_enabled", "1", "simulation.decel_fuel_cut.enabled", convert=_flag),
    Scalar("fuel_cut_min_speed_mps", "m/s", "simulation.decel_fuel_cut.min_vehicle_speed_mph", convert=_mph),
    Scalar("fuel_cut_min_rpm_above_idle", "rpm", "simulation.decel_fuel_cut.min_engine_speed_above_idle_rpm",
           convert=_same),
    Scalar("fuel_cut_delay_s", "s", "simulation.decel_fuel_cut.delay_s", convert=_same),
    Scalar("accel_fuel_enabled", "1", "simulation.transient_fuel.accel_enabled", convert=_flag),
    Scalar("accel_fuel_threshold_mps2", "m/s^2", "simulation.transient_fuel.accel_threshold_mps2", convert=_same),
    Scalar("accel_fuel_gain_per_mps2", "1/(m/s^2)", "simulation.transient_fuel.accel_gain_per_mps2", convert=_same),
    Scalar("accel_fuel_filter_s", "s", "simulation.transient_fuel.accel_filter_s", convert=_same),
    Scalar("tipin_fuel_enabled", "1", "simulation.transient_fuel.tipin_enabled", convert=_flag),
    Scalar("tipin_fuel_g", "g", f"{_D}: simulation.transient_fuel.tipin_fuel_g if set, else tipin_fuel_g_per_L "
           "x engine.nc attribute displacement_L"),
    Scalar("tipin_decay_s", "s", "simulation.transient_fuel.tipin_decay_s", convert=_same),
    Scalar("tipin_min_cut_s", "s", "simulation.transient_fuel.tipin_min_cut_s", convert=_same),
    Scalar("driver_kp_per_s", "1/s", "simulation.driver.kp_per_s", convert=_same),
    Scalar("driver_ki_per_s2", "1/s^2", "simulation.driver.ki_per_s2", convert=_same),
    Scalar("driver_integral_limit_mps_s", "m", "simulation.driver.integral_limit_mps_s", convert=_same),
    Scalar("brake_hold_mps2", "m/s^2", "simulation.driver.brake_hold_mps2", convert=_same),
    Scalar("driver_speed_band_mps", "m/s", "simulation.driver.speed_band_mph", convert=_mph),
    Scalar("line_pressure_at_stop_bar", "bar",
           f"{_D}: vehicle.json line_pressure.brake_at_stop_bar (else the lowest first-gear pressure)"),
    Scalar("n_gears", "1", f"{_D}: simulation.json gear_ratios (count)"),
    Scalar("fuel_lhv_J_per_g", "J/g", f"{_D}: simulation.json fuel.lhv_MJ_per_kg x 1000"),
    Scalar("lockup_capacity_Nm", "Nm", f"{_D}: 2 x engine.nc max of max_torque_Nm"),
    Scalar("shift_demand_filter_s", "s", "simulation.shift_demand_filter_s", convert=_same),
    Scalar("lockup_release_time_s", "s", "simulation.lockup.release_time_s", convert=_same),
    Scalar("torque_response_revolutions", "rev", "simulation.engine.torque_response_revolutions", convert=_same),
    Scalar("lockup_max_pedal", "1", "simulation.lockup.max_pedal_pct", convert=_pct),
    Scalar("lockup_pedal_hysteresis", "1", "simulation.lockup.pedal_hysteresis_pct", convert=_pct),
)

#: the core's scalars, one float field per row of :data:`SCALARS`
Scalars = namedtuple("Scalars", [s.name for s in SCALARS])
Scalars.__doc__ = "Scalars of one run setup, fields and units as in ``simulate.scalars.SCALARS``."


def _field(params: SimulationParameters, dotted: str):
    obj = params
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def _default_of(dotted: str):
    """The documented default of a ``simulation:`` field (from :class:`SimulationParameters`)."""
    return _field(SimulationParameters(), dotted)


def build_scalars(params: SimulationParameters, derived: Mapping[str, float], file="derived") -> Scalars:
    """The :class:`Scalars` of one run setup.

    Parameters
    ----------
    params : SimulationParameters
        The ``simulation:`` block (every ``simulation.*`` row).
    derived : mapping
        Name -> value of every other row [the row's unit].
    file : str
        Named in the error when a value is missing or not finite.

    Raises
    ------
    InputError
        A row without a value, or a name the table does not declare.
    """
    unknown = sorted(set(derived) - {s.name for s in SCALARS})
    if unknown:
        raise InputError(file, "scalars of simulate.scalars.SCALARS", column=unknown[0], found=unknown[0])
    values = []
    for s in SCALARS:
        if s.convert is not None:
            v = s.convert(_field(params, s.source.removeprefix("simulation.")))
        else:
            v = float(derived.get(s.name, s.default))
        if not math.isfinite(v):
            raise InputError(file, f"a finite value for {s.name} [{s.unit}] ({s.source})", column=s.name, found=v)
        values.append(v)
    return Scalars(*values)


def table_markdown() -> str:
    """The table as Markdown (``docs/simulator.md`` shows it)."""
    rows = ["| name | unit | source | default |", "| --- | --- | --- | --- |"]
    for s in SCALARS:
        default = _default_of(s.source.removeprefix("simulation.")) if s.convert is not None else "(required)"
        rows.append(f"| `{s.name}` | {s.unit} | {s.source} | {default} |")
    return "\n".join(rows)
