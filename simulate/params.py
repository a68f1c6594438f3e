"""Parameters of the bundled simulator: the ``simulation:`` block of ``vehicle.yaml``.

This is the simulator's own model (it lives with the simulator); the
pipeline imports it to validate ``vehicle.yaml`` (``pipeline.kit.schema``) and
passes the block through to ``derived/<vehicle>/simulation.json``.

Every field has a default, and its description says where the default comes
from: the issue that specifies the simulator, SAE 2015-01-1140 (as summarised
in the project's BRIEF), or ``assumed: why`` when neither gives a number. A
kit with ``simulation: {}`` gets every default; a kit may override any field,
bare (``step_s: 0.005``) or with its own source
(``step_s: {value: 0.005, source: "assumed: finer check"}``), as every other
scalar of ``vehicle.yaml``. :meth:`SimulationParameters.sources` lists the
source of every value in effect, for the provenance records.

Unknown keys are errors (``extra="forbid"``), so a misspelt key can never be
silently ignored.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator

__all__ = [
    "SHIFT_STRATEGIES",
    "AlphaShiftParameters",
    "DecelFuelCutParameters",
    "DriverParameters",
    "IdleParameters",
    "LockupParameters",
    "SimulationParameters",
    "TransientFuelParameters",
]


#: the shift strategies, registered once: a name here and its function in ``simulate/shift.py``
#: (``choose_gear`` dispatches on the position in this tuple)
SHIFT_STRATEGIES = ("alphashift", "table")

#: the integration steps whose fuel was checked against a fine reference [s] (docs/simulator.md,
#: "Step size"; ``python -m simulate convergence``), on the Malibu and the synthetic 8-speed kit: down
#: to 0.0005 s, up to the largest step at which every UDDS and HWFET phase stays within 0.1 % of a
#: 0.000625 s reference on both (0.025 s: at most 0.091 %; 0.05 s: 0.158 %). US06 does not converge
#: with the step (its shift count moves): phases up to 0.64 % off at 0.01 s, 1.08 % at 0.02 s, 1.18 %
#: at 0.025 s. The model refuses a step outside; so does the core's entry (a step set directly in the
#: scalars).
STEP_S_RANGE = (0.0005, 0.025)


class _Block(BaseModel):
    """A block of parameters accepting ``{value, source}`` or bare values."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    _given_sources: dict[str, str] = PrivateAttr(default_factory=dict)

    @model_validator(mode="wrap")
    @classmethod
    def _unwrap(cls, data: Any, handler: Any) -> Any:
        # A kit writes scalars bare or as {value, source}; validate the value
        # and keep the source for the audit trail.
        sources: dict[str, str] = {}
        if isinstance(data, Mapping):
            out = {}
            for key, val in data.items():
                if isinstance(val, Mapping) and "value" in val and set(val) <= {"value", "source"}:
                    out[key] = val["value"]
                    if val.get("source"):
                        sources[key] = str(val["source"])
                else:
                    out[key] = val
            data = out
        model = handler(data)
        if sources:
            model._given_sources.update(sources)
        return model

    def sources(self, prefix: str = "") -> dict[str, str]:
        """Source of every field in effect: the kit's own, or the default's documentation.

        Returns
        -------
        dict
            Dotted field name -> source text. A field the kit set without a
            source reads ``"kit: vehicle.yaml (no source given)"``.
        """
        out: dict[str, str] = {}
        for name, info in type(self).model_fields.items():
            val = getattr(self, name)
            key = f"{prefix}{name}"
            if isinstance(val, _Block):
                out.update(val.sources(prefix=key + "."))
                continue
            if name in self._given_sources:
                out[key] = self._given_sources[name]
            elif name in self.model_fields_set:
                out[key] = "kit: vehicle.yaml (no source given)"
            else:
                desc = info.description or ""
                out[key] = "default: " + desc.split("Source: ", 1)[-1] if "Source: " in desc else "default"
        return out


class DriverParameters(_Block):
    """Driver model: feed-forward from the target acceleration and road load, plus PI."""

    kp_per_s: float = Field(
        2.0, gt=0,
        description="Proportional gain on the speed error, as wheel force per mass per speed error [1/s]. "
                    "Source: assumed: a 0.5 s time constant, quick enough to stay within 2 mph and slow "
                    "enough not to excite the converter and idle control at the 0.01 s step.",
    )
    ki_per_s2: float = Field(
        0.5, ge=0,
        description="Integral gain on the speed error [1/s²]. Source: assumed: removes the steady error "
                    "left by the approximate feed-forward within a few seconds, without overshoot.",
    )
    integral_limit_mps_s: float = Field(
        2.0, gt=0,
        description="Anti-windup bound on the integrated speed error [m/s·s]. Source: assumed: 2 m/s·s "
                    "at ki 0.5 gives at most 1 m/s² of integral action.",
    )
    speed_band_mph: float = Field(
        0.0, ge=0, le=2.0,
        description="Half-width of a band around the schedule within which the driver steers by the taut "
                    "string (the shortest speed curve inside the band) rather than by every sample [mph]; 0 "
                    "follows every sample (the schedule, linear between its points). Source: assumed: 0, as a "
                    "certification driver reproduces the trace's inertial work: SAE J2951's inertial work "
                    "rating must stay within -2 % to +4 % (WLTP drive-trace criteria, JARI WLTP-18-06e), and "
                    "a band of 0.1 mph already removes 3-6 % of it on the EPA schedules (0.5 mph: 10-18 %; "
                    "docs/simulator.md, 'Driver'). A band > 0 models a smoother driver, for studies.",
    )
    brake_hold_mps2: float = Field(
        3.0, gt=0,
        description="Deceleration-equivalent brake force that holds the car at rest while the target "
                    "is zero [m/s²]. Source: assumed: ample to hold against idle creep.",
    )


class AlphaShiftParameters(_Block):
    """The parametric, fuel-optimal shift strategy (the study's ALPHAshift idea)."""

    min_engine_speed_factor: float = Field(
        1.7, gt=1.0,
        description="Lowest engine speed a gear above the first may run at, as a multiple of the kit's "
                    "idle speed [-]. Source: assumed: keeps the engine away from lugging, derived from the "
                    "kit's own idle speed (1.7 x 650 = 1105 rpm for the Malibu) rather than a fixed rpm.",
    )
    max_engine_speed_fraction: float = Field(
        0.9, gt=0.3, le=1.0,
        description="Highest engine speed any gear may run at, as a fraction of the highest speed of the "
                    "engine map [-]. Source: assumed: leaves a margin below the map's end for full-load "
                    "acceleration.",
    )
    torque_reserve_pct: float = Field(
        20.0, ge=0, lt=100,
        description="Torque the chosen gear must leave unused at its engine speed, in percent of the "
                    "max-torque curve [%]. Source: assumed: a drivability reserve typical of production "
                    "calibrations.",
    )
    torque_reserve_hysteresis_pct: float = Field(
        5.0, ge=0, lt=100,
        description="Extra torque reserve a gear other than the present one must offer before the "
                    "strategy moves to it [percentage points]. Source: assumed: keeps a gear that just "
                    "met the reserve from being left and re-entered (hunting).",
    )
    hysteresis_pct: float = Field(
        4.0, ge=0,
        description="Fuel saving another gear must offer, in percent of the present gear's fuel rate, "
                    "before the strategy shifts to it [%]. Source: assumed: prevents shifting on "
                    "map noise.",
    )
    min_time_in_gear_s: float = Field(
        2.0, ge=0,
        description="Minimum time in a gear before a fuel-motivated shift [s]; a shift forced by the "
                    "speed or torque limits is always allowed. Source: assumed: prevents hunting "
                    "(at most one shift per 2 s from fuel alone).",
    )
    decision_interval_s: float = Field(
        0.1, gt=0,
        description="How often the strategy re-evaluates the gear [s]. Source: assumed: a transmission "
                    "controller's 10 Hz task rate; also keeps the per-step cost low.",
    )


class LockupParameters(_Block):
    """Torque-converter lockup clutch with limited-slip control."""

    min_gear: int = Field(
        3, ge=1,
        description="Lowest gear in which the lockup clutch may apply. Source: assumed: typical of a "
                    "6-speed automatic; low gears keep the converter open for launch.",
    )
    min_speed_mph: float = Field(
        20.0, ge=0,
        description="Vehicle speed below which the lockup clutch is released [mph]. Source: assumed: "
                    "the converter stays open at low speed, as the issue requires.",
    )
    max_pedal_pct: float = Field(
        70.0, gt=0, le=100,
        description="Pedal (engine power asked over rated power, as the shift table reads it) above which "
                    "the lockup clutch "
                    "is released, so the open converter multiplies torque under hard acceleration [%]. "
                    "Source: assumed: production calibrations open the converter clutch on a kick-down; "
                    "no figure is published for this car.",
    )
    pedal_hysteresis_pct: float = Field(
        10.0, ge=0, lt=100,
        description="The pedal must fall this far below max_pedal_pct before the clutch applies again "
                    "[percentage points]. Source: assumed: keeps the clutch from cycling on pedal noise.",
    )
    slip_target_rpm: float = Field(
        30.0, gt=0,
        description="Slip the clutch controller holds when applied, engine speed minus turbine speed "
                    "[rpm] (sign follows the power flow). Source: assumed: the BRIEF says this car's "
                    "clutch almost always slips a little, also at cruise; no figure is given.",
    )
    time_constant_s: float = Field(
        0.3, gt=0,
        description="Time constant with which the slip controller pulls engine speed to the slip "
                    "target [s]. Source: assumed: a smooth apply without a speed flare.",
    )
    release_time_s: float = Field(
        0.2, gt=0,
        description="Time over which a released lockup clutch loses its torque capacity (from the torque "
                    "it last carried to zero) [s]. Source: assumed: a hydraulic release takes a fraction of "
                    "a second; an instantaneous release at full load makes the engine flare within one step.",
    )
    unlock_during_shifts: bool = Field(
        True,
        description="Release the lockup clutch through every shift. Source: issue 6 (unlocked through "
                    "shifts).",
    )


class IdleParameters(_Block):
    """Idle speed control and the idle flare when the car slows to a stop."""

    flare_rpm: float = Field(
        150.0, ge=0,
        description="Size of the idle-speed flare above the kit's idle speed [rpm]. Source: assumed: "
                    "the BRIEF reports a brief flare near 3 mph without its size.",
    )
    flare_duration_s: float = Field(
        2.0, ge=0,
        description="Length of the flare; the target then returns linearly to idle over the same time "
                    "[s]. Source: assumed: 'briefly' in the BRIEF.",
    )
    flare_trigger_speed_mph: float = Field(
        3.0, ge=0,
        description="Vehicle speed whose crossing while slowing starts the flare [mph]. Source: BRIEF "
                    "(SAE 2015-01-1140): near 3 mph.",
    )
    governor_kp_Nm_per_rpm: float = Field(
        0.2, gt=0,
        description="Idle governor proportional gain [Nm/rpm]. Source: assumed: a 0.1 s response with "
                    "about 0.2 kg·m² on the crank, stable at the 0.01 s step.",
    )
    governor_ki_Nm_per_rpm_s: float = Field(
        1.0, ge=0,
        description="Idle governor integral gain [Nm/(rpm·s)]. Source: assumed: removes the steady "
                    "droop of the proportional term within about a second.",
    )


class EngineResponseParameters(_Block):
    """How fast the engine's torque follows a rising command (intake-manifold filling)."""

    torque_response_revolutions: float = Field(
        2.2, ge=0,
        description="Time constant of the engine torque's rise towards a higher command, in crank "
                    "revolutions (0: instantaneous) [rev]. Source: mean-value manifold filling, "
                    "tau = 120 V_m / (eta_v V_d n) s (Hendricks & Sorenson, SAE 900616; Heywood, Internal "
                    "Combustion Engine Fundamentals, 1988), i.e. 2 V_m / (eta_v V_d) revolutions; assumed "
                    "V_m/V_d = 1 (plenum and runners about the displacement) and eta_v = 0.9: 2.2 "
                    "revolutions, 0.20 s at 650 rpm, 0.07 s at 2000 rpm.",
    )


class DecelFuelCutParameters(_Block):
    """Decel fuel shut-off (DFCO)."""

    enabled: bool = Field(True, description="Cut fuel on closed-pedal deceleration. Source: issue 6.")
    min_vehicle_speed_mph: float = Field(
        10.0, ge=0,
        description="Lowest vehicle speed with fuel cut [mph]. Source: assumed: production calibrations "
                    "resume fuel before the converter opens.",
    )
    min_engine_speed_above_idle_rpm: float = Field(
        300.0, ge=0,
        description="Fuel is cut only while the engine runs this far above its idle target [rpm]. "
                    "Source: assumed: leaves room to recover idle without a stall.",
    )
    delay_s: float = Field(
        1.0, ge=0,
        description="Closed pedal time before fuel is cut [s]. Source: assumed: a typical delay that "
                    "avoids cutting on short lifts.",
    )


class TransientFuelParameters(_Block):
    """Fuel beyond the steady-state map: hard acceleration and tip-in after fuel cut.

    Both are reported separately from the map fuel. The defaults are set
    before any comparison with test results and are not tuned to them.
    """

    accel_enabled: bool = Field(True, description="Add the acceleration term. Source: issue 6; BRIEF.")
    accel_threshold_mps2: float = Field(
        1.2, ge=0,
        description="Vehicle acceleration above which extra fuel is added [m/s²]. Source: assumed: the "
                    "BRIEF says the extra fuel shows under hard acceleration; 1.2 m/s² (2.7 mph/s) is "
                    "above the UDDS peak (1.48 m/s² only briefly) and well inside US06.",
    )
    accel_gain_per_mps2: float = Field(
        0.10, ge=0,
        description="Extra fuel as a fraction of the map fuel rate per m/s² of acceleration above the "
                    "threshold [1/(m/s²)]. Source: assumed: an enrichment of the order of 10 % at "
                    "2.2 m/s²; the BRIEF gives no figure.",
    )
    accel_filter_s: float = Field(
        0.5, gt=0,
        description="Time constant of the low-pass filter on the acceleration the term uses [s]. "
                    "Source: assumed: follows the vehicle, not step-to-step noise.",
    )
    tipin_enabled: bool = Field(True, description="Add the tip-in term after fuel cut. Source: issue 6; BRIEF.")
    tipin_fuel_g_per_L: float = Field(
        0.06, ge=0,
        description="Extra fuel mass added when fuelling resumes after a fuel cut, per litre of the "
                    "engine's displacement (``engine.displacement_L``) [g/L] (wall-film refill; the film "
                    "wets the ports and chambers, so it is taken in proportion to the swept volume). "
                    "Source: assumed: a port/chamber film of the order of 0.1 g for a 2.5 L engine, "
                    "0.15 g there; the BRIEF gives no figure.",
    )
    tipin_fuel_g: float | None = Field(
        None, ge=0,
        description="Extra fuel mass added when fuelling resumes after a fuel cut [g]; when given, it "
                    "replaces tipin_fuel_g_per_L x the engine's displacement. Source: none: "
                    "tipin_fuel_g_per_L x engine.displacement_L applies.",
    )
    tipin_decay_s: float = Field(
        1.0, gt=0,
        description="Time constant over which the tip-in fuel is delivered [s]. Source: assumed.",
    )
    tipin_min_cut_s: float = Field(
        1.0, ge=0,
        description="Shortest fuel cut after which the tip-in term applies [s]. Source: assumed: a "
                    "short cut does not dry the film.",
    )


class SimulationParameters(_Block):
    """The ``simulation:`` block of ``vehicle.yaml``: every model parameter of the simulator.

    Examples
    --------
    >>> SimulationParameters().shift_strategy
    'alphashift'
    >>> SimulationParameters(step_s={"value": 0.005, "source": "assumed: check"}).sources()["step_s"]
    'assumed: check'
    """

    step_s: float = Field(
        0.01, ge=STEP_S_RANGE[0], le=STEP_S_RANGE[1],
        description="Integration step [s], within the validated range STEP_S_RANGE. Source: issue 6 "
                    "(default 0.01 s; halving it must change fuel by less than 0.1 %), kept by issue 14: "
                    "0.02 s halves the time within 0.1 % on UDDS and HWFET, but the kit's calibration was "
                    "fitted at 0.01 s and US06 moves most; the range: the convergence check against a fine "
                    "step (docs/simulator.md, 'Step size').",
    )
    shift_strategy: Literal[SHIFT_STRATEGIES] = Field(  # type: ignore[valid-type]
        "alphashift",
        description="'alphashift': the parametric least-fuel strategy; 'table': the derived shift "
                    "table with the pedal mapped from engine power. Source: issue 6 (alphashift is the "
                    "default); BRIEF (SAE 2015-01-1140): only the parametric strategy matched all cycles.",
    )
    shift_duration_s: float = Field(
        0.5, gt=0, le=3.0,
        description="Time a shift takes to bring the turbine to the new gear's speed [s]. Source: "
                    "assumed: typical of a 6-speed planetary automatic.",
    )
    upshift_torque_reduction_pct: float = Field(
        30.0, ge=0, lt=100,
        description="Engine torque taken away (by spark retard) during an upshift at high pedal "
                    "(above lockup.max_pedal_pct), while the oncoming clutch pulls the turbine down to "
                    "the new gear's speed [%]; fuel stays that of the torque the air charge would give. "
                    "Source: assumed: transmission controllers ask for a torque reduction in the inertia "
                    "phase of a loaded upshift to shorten it and spare the clutch; no figure is published "
                    "for this car. (Applied to every upshift it cost 1.2-1.9 % mpg on the city phases.)",
    )
    shift_demand_filter_s: float = Field(
        0.5, gt=0,
        description="Time constant of the low-pass filter on the driver's actual power demand that "
                    "both shift strategies read when it exceeds the feed-forward intent [s]. Source: "
                    "assumed: follows a kick-down within half a second without chasing the PI "
                    "correction step by step.",
    )
    oil_temp_C: float = Field(
        93.0,
        description="Transmission oil temperature; tables are interpolated linearly between the "
                    "tested temperatures and held at the end values beyond [°C]. Source: BRIEF "
                    "(SAE 2015-01-1140): the warm stand tests were at 93 °C.",
    )
    dynamic_mass_factor: float = Field(
        1.015, ge=1.0, le=1.2,
        description="Dynamic mass = ETW x this factor (wheel and axle inertia) [-]. Source: issue 6.",
    )
    target_speed: Literal["measured_if_present", "schedule"] = Field(
        "measured_if_present",
        description="What the driver follows: a measured trace of the kit (traces/<test_id>.csv, the "
                    "test tied to its test weight and cycle by fuel_meter.csv or accessory_load.csv) "
                    "where one exists, else the nominal schedule; or always the schedule. Source: issue 6; "
                    "BRIEF (SAE 2015-01-1140): the validation runs followed each test's measured speed.",
    )
    driver: DriverParameters = Field(default_factory=DriverParameters)
    alphashift: AlphaShiftParameters = Field(default_factory=AlphaShiftParameters)
    lockup: LockupParameters = Field(default_factory=LockupParameters)
    idle: IdleParameters = Field(default_factory=IdleParameters)
    engine: EngineResponseParameters = Field(default_factory=EngineResponseParameters)
    decel_fuel_cut: DecelFuelCutParameters = Field(default_factory=DecelFuelCutParameters)
    transient_fuel: TransientFuelParameters = Field(default_factory=TransientFuelParameters)
