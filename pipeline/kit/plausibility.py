"""Physical plausibility of a kit and of what the pipeline derives from it.

A kit can pass its contract (columns, types, wide ranges) and still be wrong:
a spin-down logged in rad/s under the ``rpm`` header, fuel in kg/h under
``g/s``. Each :class:`Bound` below is a range that a spark-ignition passenger
car's data must fall in, drawn from physics and the literature (never from
one car's numbers), with its reason and source; ``docs/plausibility.md``
prints the table.

Where the checks run:

* **raw files**: :func:`check_file` on every :func:`pipeline.kit.readers.read`,
  so ``python -m pipeline check``, the workflow's DAG-time validation and
  every rule that reads a file apply them;
* **across files and vehicle.yaml**: :func:`check_kit`, from
  :func:`pipeline.kit.readers.validate` (every rule depends on it);
* **derived inputs**: ``check_engine``, ``check_inertia``, ... called by the
  scripts that write ``derived/<vehicle>/`` before they write, so a method
  that goes wrong on odd data stops its own job.

A value outside its bound raises :class:`~pipeline.errors.KitError` naming the
file, column, line, what was found and what was expected; where the value fits
a known unit mistake (rad/s for rpm, kg/h for g/s, lbf·ft for N·m, °F for °C,
km/h for mph, kW for W, psi for bar, kg for g) the message says so and shows
the ``columns:`` entry that fixes it. A kit may accept a bound on purpose
(``plausibility: {accept: {<bound>: {reason: ...}}}`` in ``vehicle.yaml``):
the check then records the finding with the reason instead of failing.
Nothing else silences a bound.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from pipeline import units
from pipeline.errors import KitError
from pipeline.provenance import Event

G_MPS2 = 9.80665  # standard gravity [m/s²]
AIR_DENSITY_KG_PER_M3 = 1.2  # at 20 °C, 1 atm (road-load C to a drag area)
HEYWOOD = "Heywood, Internal Combustion Engine Fundamentals, 2nd ed., McGraw-Hill 2018"
NAUNHEIMER = "Naunheimer et al., Automotive Transmissions, 2nd ed., Springer 2011"


@dataclasses.dataclass(frozen=True)
class Bound:
    """One plausibility bound.

    Parameters
    ----------
    name : str
        Its name, as ``plausibility.accept`` keys name it (``"engine_map.peak_brake_efficiency"``).
    where : str
        The file kind it reads (``"engine_map"``), ``"vehicle.yaml"``, or ``"derived"``.
    checks : str
        The quantity, in words.
    low, high : float or None
        Inclusive limits, in ``unit``.
    unit : str
        Unit of the limits.
    reason : str
        Why a real car lies inside, in one line.
    source : str
        The physics or literature the limits come from.
    of : {"each", "max", "min"}
        Whether every value, or the largest or smallest, must lie inside.
    columns : tuple of str
        Raw columns whose unit mistakes are tried for a hint.
    other_columns : tuple of (str, str)
        ``(file kind, column)`` of the other files whose unit mistakes are tried too.
    needs : tuple of str
        Other kit files the bound reads (checked by :func:`check_kit`).
    """

    name: str
    where: str
    checks: str
    low: float | None
    high: float | None
    unit: str
    reason: str
    source: str
    of: str = "each"
    columns: tuple[str, ...] = ()
    needs: tuple[str, ...] = ()
    other_columns: tuple[tuple[str, str], ...] = ()

    def expected(self) -> str:
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        unit = "" if self.unit == "-" else f" {self.unit}"
        return f"{self.checks} in [{lo}, {hi}]{unit} (bound {self.name}: {self.reason})"

    def inside(self, x: float) -> bool:
        return (self.low is None or x >= self.low) and (self.high is None or x <= self.high)


B = Bound
BOUNDS: dict[str, Bound] = {b.name: b for b in [
    # --- engine_map.csv
    B("engine_map.max_speed", "engine_map", "highest speed of the map", 3000.0, 12000.0, "rpm",
      "SI passenger-car engines are rated between ~4500 (large V8) and ~9000 rpm; the map must reach towards it",
      f"{HEYWOOD}, ch. 2 (rated speeds of SI engines)", of="max", columns=("speed_rpm",)),
    B("engine_map.peak_brake_efficiency", "engine_map", "peak brake efficiency of the firing points, "
      "torque x speed / (fuel x LHV of the map fuel)", 0.20, 0.45, "-",
      "no production SI engine exceeds 41-43 %; even old carburetted engines peak above 25 %",
      f"{HEYWOOD}, ch. 15 (best BSFC of SI engines ~ 225-300 g/kWh); Toyota Dynamic Force press release "
      "2016-12 (40 %, 41 % hybrid: the highest production figures)", of="max", columns=("fuel_g_per_s", "torque_Nm", "speed_rpm")),
    B("engine_map.fuel_per_rev_per_litre", "engine_map", "largest fuel per revolution per litre of displacement", 0.015,
      0.2, "g/(rev L)",
      "a 4-stroke cylinder takes at most ~3.5 bar abs x 1.2 g/L of air every second revolution, at an "
      "air-fuel ratio of 11 or leaner; a map that reaches full load takes at least ~1/4 of a NA charge",
      f"physics: air density 1.2 g/L, boost <= 3.5 bar abs, AFR >= 11 ({HEYWOOD}, ch. 7 and 13)", of="max",
      columns=("fuel_g_per_s", "speed_rpm")),
    B("engine_map.peak_torque_per_litre", "engine_map", "peak brake torque per litre (BMEP / 4 pi)", 40.0, 280.0,
      "Nm/L", "BMEP 5-35 bar: from a weak NA engine to the highest-boost production turbo (~31 bar)",
      f"{HEYWOOD}, ch. 2 (NA SI 8.5-13 bar, turbo SI up to ~25 bar); torque/L = BMEP x 1e5 / (4 pi) / 1000",
      of="max", columns=("torque_Nm",)),
    B("engine_map.motoring_torque_per_litre", "engine_map", "largest motoring (non-firing) torque magnitude per litre",
      2.0, 50.0, "Nm/L", "friction plus pumping mean effective pressure of a motored SI engine is ~0.3-6 bar",
      f"{HEYWOOD}, ch. 13 (FMEP/PMEP correlations); torque/L = MEP x 1e5 / (4 pi) / 1000", of="max",
      columns=("torque_Nm",)),
    # --- engine_spindown.csv
    B("engine_spindown.start_speed", "engine_spindown", "spin-down start (highest) speed / highest speed of the engine map",
      0.3, 1.5, "-", "the engine is revved towards its governed speed, inside (or past, if the map stops short) the "
      "mapped range",
      "method: BRIEF inertia test (spin to governed speed in park); park rev limiters sit at ~1/3 of rated speed "
      "or above", of="max", columns=("speed_rpm",),
      needs=("engine_map",), other_columns=(("engine_map", "speed_rpm"),)),
    B("engine_spindown.friction_torque_per_litre", "engine_spindown", "largest CAN friction torque magnitude per "
      "litre", 2.0, 60.0, "Nm/L", "the ignition-off drag of an engine is its motoring friction and pumping, "
      "~0.3-7.5 bar MEP", f"{HEYWOOD}, ch. 13", of="max", columns=("torque_Nm",)),
    # --- transmission stand
    B("trans_efficiency.oil_temp", "trans_efficiency", "stand oil temperature", -40.0, 150.0, "C",
      "ATF above ~150 °C breaks down; no stand runs there", f"{NAUNHEIMER}, ch. on oil and cooling",
      columns=("oil_temp_C",)),
    B("trans_spin_loss.oil_temp", "trans_spin_loss", "stand oil temperature", -40.0, 150.0, "C",
      "ATF above ~150 °C breaks down; no stand runs there", f"{NAUNHEIMER}, ch. on oil and cooling",
      columns=("oil_temp_C",)),
    B("trans_efficiency.line_pressure", "trans_efficiency", "stand line pressure", 0.5, 40.0, "bar",
      "automatic transmission line pressures are ~2-25 bar (clutch apply pressure)",
      f"{NAUNHEIMER}, ch. on hydraulic control", columns=("line_pressure_bar",)),
    B("trans_spin_loss.line_pressure", "trans_spin_loss", "stand line pressure", 0.5, 40.0, "bar",
      "automatic transmission line pressures are ~2-25 bar (clutch apply pressure)",
      f"{NAUNHEIMER}, ch. on hydraulic control", columns=("line_pressure_bar",)),
    B("trans_spin_loss.loss_vs_stand_torque", "trans_spin_loss", "largest spin loss / largest stand input torque",
      0.002, 0.25, "-", "drag of an unloaded automatic is a few percent of the torque it is built to carry",
      f"{NAUNHEIMER}, ch. on efficiency (no-load losses); physics: a loss of 1/4 of rated torque would boil the oil",
      of="max", columns=("loss_torque_Nm",), needs=("trans_efficiency",)),
    # --- torque converter
    B("torque_converter.k_factor", "torque_converter", "smallest capacity factor K = input speed / sqrt(input torque) at the "
      "lowest speed ratio tested", 50.0, 600.0, "rpm/sqrt(Nm)",
      "T = lambda rho omega^2 D^5 with D 0.20-0.32 m, ATF 850 kg/m3, lambda 1e-3 to 5e-3 at stall",
      f"physics: converter similarity law ({NAUNHEIMER}, ch. on hydrodynamic converters)", of="min",
      columns=("input_speed_rpm", "input_torque_Nm")),
    B("torque_converter.coupling_torque_ratio", "torque_converter", "torque ratio of the points at speed ratio 0.85 "
      "or more: their output torque summed over their input torque summed (named at the first of them)", 0.92, 1.08,
      "-",
      "past the coupling point (speed ratio ~0.85-0.9) the stator freewheels and a converter transmits torque 1:1",
      f"physics: moment balance on a freewheeling stator ({NAUNHEIMER}, ch. on hydrodynamic converters)",
      columns=("input_torque_Nm", "output_torque_Nm")),
    # --- chassis dyno and car
    B("wot_dyno.torque_vs_map", "wot_dyno", "full-pedal torque / the engine map's full-load torque at the same speed",
      0.8, 1.3, "-", "the same engine at full load on two dynamometers; a derated map point may read lower",
      "method: BRIEF max-torque curve (map full-load points derated, re-measured on the chassis dyno)", of="each",
      columns=("engine_torque_Nm",), needs=("engine_map",), other_columns=(("engine_map", "torque_Nm"),)),
    B("line_pressure.pressure", "line_pressure", "logged line pressure", 0.5, 40.0, "bar",
      "automatic transmission line pressures are ~2-25 bar (clutch apply pressure)",
      f"{NAUNHEIMER}, ch. on hydraulic control", columns=("line_pressure_bar",)),
    B("coastdown_drive.start_speed", "coastdown_drive", "highest speed of a coastdown", 40.0, 100.0, "mph",
      "a coastdown starts near 70-80 mph so the fit sees aerodynamic drag; no chassis dyno coastdown starts above "
      "100 mph", "SAE J2263 and 40 CFR 1066.301-310 (coastdown from ~ 80 mph to 15 mph)", of="max",
      columns=("vehicle_speed_mph",)),
    B("coastdown_drive.deceleration_vs_road_load", "coastdown_drive", "mean measured deceleration / mean target "
      "road-load deceleration at the same speeds", 0.6, 2.0, "-",
      "in drive the car decelerates by its road load plus driveline drag; the target already holds most of it",
      "physics: m dv/dt = -(A + B v + C v^2) - driveline drag (SAE J2263)", of="each", columns=("vehicle_speed_mph",)),
    B("accessory_load.voltage", "accessory_load", "electrical system voltage", 6.0, 60.0, "V",
      "12 V systems run 11-15 V (dips to ~7 V at crank), 48 V mild hybrids up to ~54 V",
      "SAE J1113 / ISO 16750-2 (12 V supply ranges), VDA 320 (48 V)", columns=("voltage_V",)),
    B("accessory_load.mean_power", "accessory_load", "mean electrical load of a test (voltage x current)", 20.0, 3000.0,
      "W", "a passenger car's average electrical load is 200-800 W and an alternator supplies at most ~3 kW",
      "BRIEF (491 W for one car); alternator ratings 1-3 kW (Bosch Automotive Handbook)", of="each",
      columns=("current_A", "voltage_V")),
    B("fuel_meter.ratio", "fuel_meter", "meter fuel / bag fuel of a test", 0.85, 1.15, "-",
      "a calibrated flow meter agrees with carbon-balance fuel within a few percent",
      "BRIEF (0.9656 for one car, R² 0.9999); 40 CFR 1066 fuel-flow meter accuracy", columns=("meter_fuel_g", "bag_fuel_g")),
    B("test_results.mpg", "test_results", "measured fuel economy", 5.0, 150.0, "mpg",
      "SI passenger cars on certification cycles, from a heavy V8 in US06 to a hybrid on the highway",
      "EPA fuel economy guide ranges (fueleconomy.gov)", columns=()),
    # --- vehicle.yaml
    B("vehicle.displacement", "vehicle.yaml", "engine displacement", 0.6, 8.5, "L",
      "passenger-car SI engines run from ~0.66 L kei cars to ~8.4 L V10s", "manufacturers' data"),
    B("vehicle.idle_speed", "vehicle.yaml", "idle speed", 400.0, 1500.0, "rpm",
      "warm SI idle is 500-900 rpm; a cold or high idle up to ~1500 rpm", f"{HEYWOOD}, ch. 2"),
    B("vehicle.gear_count", "vehicle.yaml", "forward gear count", 3.0, 10.0, "-",
      "stepped automatics from 3 to 10 speeds (CVTs are not stepped gear sets)", f"{NAUNHEIMER}"),
    B("vehicle.first_gear_ratio", "vehicle.yaml", "first gear ratio", 2.0, 7.0, "-",
      "launch ratios of stepped automatics span ~2.4 (old 3-speed) to ~5.5 (10-speed)", f"{NAUNHEIMER}"),
    B("vehicle.top_gear_ratio", "vehicle.yaml", "top gear ratio", 0.4, 1.3, "-",
      "direct drive (1.0) or an overdrive down to ~0.6", f"{NAUNHEIMER}"),
    B("vehicle.final_drive_ratio", "vehicle.yaml", "final drive ratio", 1.8, 6.0, "-",
      "passenger-car axle ratios are ~2.2-4.6", f"{NAUNHEIMER}"),
    B("vehicle.converter_diameter", "vehicle.yaml", "torque converter diameter", 0.15, 0.40, "m",
      "passenger-car converters are 0.2-0.32 m across", f"{NAUNHEIMER}, ch. on hydrodynamic converters"),
    B("vehicle.fuel_lhv", "vehicle.yaml", "lower heating value of the fuels", 26.0, 46.0, "MJ/kg",
      "SI fuels: E85 ~29, E10 ~41-42, E0 ~43.5 MJ/kg", f"{HEYWOOD}, appendix D"),
    B("vehicle.mechanical_accessory", "vehicle.yaml", "mechanical accessory load, if any", 5.0, 3000.0, "W",
      "belt-driven accessories draw tens to hundreds of watts; 0 W (none) is accepted too",
      "BRIEF (50 W for one car); power steering pump and A/C clutch ratings"),
    B("vehicle.alternator_efficiency", "vehicle.yaml", "alternator efficiency", 0.4, 0.9, "-",
      "claw-pole alternators run 50-80 %", "Bosch Automotive Handbook (alternators)"),
    B("vehicle.road_load_A_per_weight", "vehicle.yaml", "target A / (test mass x g)", 0.004, 0.03, "-",
      "A is mostly tire rolling resistance, coefficient 0.006-0.015 for passenger tires, plus bearing drag",
      "Wong, Theory of Ground Vehicles, 4th ed., Wiley 2008, ch. 1 (rolling resistance coefficients)"),
    B("vehicle.road_load_drag_area", "vehicle.yaml", "drag area 2 C / rho_air", 0.3, 2.0, "m2",
      "Cd x frontal area: ~0.5 m2 for the sleekest cars, ~1.5 m2 for large pickups",
      "Hucho, Aerodynamics of Road Vehicles, 4th ed., SAE 1998 (Cd 0.25-0.45, area 1.9-3.3 m2)"),
    B("vehicle.road_load_at_50mph_per_weight", "vehicle.yaml", "target road load at 50 mph / (test mass x g)",
      0.012, 0.07, "-", "A + B v + C v^2 at 50 mph is 1.5-5 % of the car's weight for passenger cars and light "
      "trucks", "physics: Crr 0.006-0.015 plus CdA 0.3-2 m2 at 22.35 m/s over 900-3500 kg"),
    # --- derived inputs
    B("engine.peak_efficiency", "derived", "peak brake efficiency of the gridded map", 0.20, 0.45, "-",
      "no production SI engine exceeds 41-43 %; even old carburetted engines peak above 25 %",
      f"{HEYWOOD}, ch. 15; Toyota Dynamic Force press release 2016-12"),
    B("engine.min_bsfc", "derived", "minimum BSFC of the gridded map, in the map fuel", 180.0, 450.0, "g/kWh",
      "3600 / (efficiency x LHV) for efficiency 0.20-0.45 and gasoline LHV 41-44 MJ/kg; an E85 map "
      "(LHV ~29) below 28 % efficiency needs an accept",
      f"{HEYWOOD}, ch. 15"),
    B("inertia.per_litre", "derived", "fitted engine + converter impeller inertia per litre of displacement", 0.015,
      0.4, "kg m2/L", "crank train, flexplate and impeller of 1-6 L engines weigh in at 0.1-0.4 kg m2",
      "physics: steel flywheel/flexplate discs of 0.25-0.35 m; BRIEF (0.2 kg m2 for a 2.5 L)"),
    B("transmission.gear_efficiency", "derived", "gear efficiency where the stand measured it", 0.80, 1.0, "-",
      "gear meshes lose 1-2 % each and an automatic meshes 2-4 sets per gear",
      f"{NAUNHEIMER}, ch. on efficiency (0.98-0.99 per mesh)"),
    B("torque_converter.stall_k_factor", "derived", "K factor at stall", 50.0, 600.0, "rpm/sqrt(Nm)",
      "T = lambda rho omega^2 D^5 with D 0.20-0.32 m, ATF 850 kg/m3, lambda 1e-3 to 5e-3 at stall",
      f"physics: converter similarity law ({NAUNHEIMER})"),
    B("torque_converter.stall_torque_ratio", "derived", "torque ratio at stall", 1.3, 3.5, "-",
      "passenger-car converters multiply torque 1.6-2.8 times at stall", f"{NAUNHEIMER}, ch. on converters"),
    B("road_load.offset", "derived", "driveline-drag offset force at 50 mph / target road load at 50 mph", -0.3,
      0.3, "-", "the drag a coastdown in drive adds over the target is a small part of road load",
      "physics: spin losses of a few Nm at the input against a road load of hundreds of N"),
    B("fuel_meter.mean_ratio", "derived", "fitted meter/bag fuel ratio", 0.85, 1.15, "-",
      "a calibrated flow meter agrees with carbon-balance fuel within a few percent",
      "BRIEF (0.9656 for one car); 40 CFR 1066"),
    B("accessories.electrical_W", "derived", "mean electrical load", 20.0, 3000.0, "W",
      "a passenger car's average electrical load is 200-800 W and an alternator supplies at most ~3 kW",
      "Bosch Automotive Handbook (alternators)"),
]}
del B

#: unit mistakes tried for a hint, by our unit: the lab's numbers were in this unit under our header
MISTAKES: dict[str, tuple[str, ...]] = {
    "rpm": ("rad/s",), "g_per_s": ("kg/h",), "Nm": ("lbf.ft",), "C": ("degF",), "mph": ("km/h",),
    "W": ("kW",), "bar": ("psi", "kPa"), "g": ("kg",), "V": ("mV",), "A": ("mA",),
}


# ---------------------------------------------------------------------------
# raw-file measures: each returns a Series of values indexed by file line

def _lhv_map(kit) -> float:
    c = kit.config
    return float(c.fuels[c.engine.map_fuel.value].lhv_MJ_per_kg.value)


def _litres(kit) -> float:
    return float(kit.config.engine.displacement_L.value)


def _firing(df):
    return df[df["kind"].astype(str) != "motoring"]


def _m_brake_eff(df, kit, others):
    f = _firing(df)
    f = f[f["torque_Nm"] > 0]
    power_W = f["torque_Nm"] * f["speed_rpm"] * (2.0 * math.pi / 60.0)
    return power_W / (f["fuel_g_per_s"] * 1e-3 * _lhv_map(kit) * 1e6)


def _m_fuel_per_rev(df, kit, others):
    f = _firing(df)
    return f["fuel_g_per_s"] / (f["speed_rpm"] / 60.0) / _litres(kit)


def _m_torque_per_litre(df, kit, others):
    return _firing(df)["torque_Nm"] / _litres(kit)


def _m_motoring_per_litre(df, kit, others):
    m = df[df["kind"].astype(str) == "motoring"]
    return m["torque_Nm"].abs() / _litres(kit)


def _m_max_speed(df, kit, others):
    return df["speed_rpm"]


def _m_spindown_start(df, kit, others):
    return df["speed_rpm"] / float(others["engine_map"]["speed_rpm"].max())


def _m_friction_per_litre(df, kit, others):
    return df["torque_Nm"].abs() / _litres(kit)


def _m_col(col):
    return lambda df, kit, others: df[col]


def _m_spin_vs_stand(df, kit, others):
    return df["loss_torque_Nm"] / float(others["trans_efficiency"]["input_torque_Nm"].max())


def _m_k_factor(df, kit, others):
    low = df[df["speed_ratio"] == df["speed_ratio"].min()]
    return low["input_speed_rpm"] / np.sqrt(low["input_torque_Nm"])


def _m_coupling(df, kit, others):
    """The torque-weighted torque ratio past the coupling point, at the line of the first point there.

    Pooled, not the highest speed ratio's point alone: there the impeller takes a few Nm, so the
    stand's torque noise moves that one ratio by several percent (synth8 generated with 210 other noise
    seeds: 15 fell outside [0.92, 1.08] on that point alone, none pooled), while a unit mistake of
    either torque column moves the pooled ratio as much as it moved the point.
    """
    past = df[df["speed_ratio"] >= 0.85]
    if past.empty:
        return pd.Series(dtype=float)
    return pd.Series([float(past["output_torque_Nm"].sum() / past["input_torque_Nm"].sum())], index=[past.index[0]])


def _m_wot_vs_map(df, kit, others):
    fl = others["engine_map"]
    fl = fl[fl["kind"].astype(str) == "full_load"].sort_values("speed_rpm")
    if len(fl) < 2:
        return pd.Series(dtype=float)
    s = df["engine_speed_rpm"]
    inside = (s >= fl["speed_rpm"].min()) & (s <= fl["speed_rpm"].max())
    ref = np.interp(s[inside], fl["speed_rpm"].to_numpy(float), fl["torque_Nm"].to_numpy(float))
    return df.loc[inside, "engine_torque_Nm"] / ref


def _groups(df, by):
    by = [c for c in by if c in df]
    return [df] if not by else [g for _, g in df.groupby(by, sort=False)]


def _m_coast_start(df, kit, others):
    return pd.concat([g["vehicle_speed_mph"] for g in _groups(df, ["test_weight", "run"])])


def _m_coast_decel(df, kit, others):
    """Per run: mean measured deceleration over mean target road-load deceleration (line of the run's start)."""
    out = {}
    for g in _groups(df, ["test_weight", "run"]):
        tw = kit.config.test_weights.get(str(g["test_weight"].iloc[0]))
        if tw is None or len(g) < 3:
            continue
        a_N, b_N, c_N = tw.road_load_SI()
        v = g["vehicle_speed_mph"].to_numpy(float) * units.MPH_TO_MPS
        t = g["time_s"].to_numpy(float)
        measured = (v[0] - v[-1]) / (t[-1] - t[0])
        target = float(np.trapezoid(a_N + b_N * v + c_N * v**2, t)) / (t[-1] - t[0]) / tw.etw_kg
        out[int(g.index[0])] = measured / target if target > 0 else np.nan
    return pd.Series(out, dtype=float)


def _m_mean_power(df, kit, others):
    out = {}
    for g in _groups(df, ["test_id"]):
        out[int(g.index[0])] = float((g["voltage_V"] * g["current_A"]).mean())
    return pd.Series(out, dtype=float)


def _m_fuel_ratio(df, kit, others):
    return df["meter_fuel_g"] / df["bag_fuel_g"]


def _m_mpg(df, kit, others):
    return df["mpg_avg"]


MEASURES: dict[str, Callable] = {
    "engine_map.peak_brake_efficiency": _m_brake_eff,
    "engine_map.fuel_per_rev_per_litre": _m_fuel_per_rev,
    "engine_map.peak_torque_per_litre": _m_torque_per_litre,
    "engine_map.motoring_torque_per_litre": _m_motoring_per_litre,
    "engine_map.max_speed": _m_max_speed,
    "engine_spindown.start_speed": _m_spindown_start,
    "engine_spindown.friction_torque_per_litre": _m_friction_per_litre,
    "trans_efficiency.oil_temp": _m_col("oil_temp_C"),
    "trans_spin_loss.oil_temp": _m_col("oil_temp_C"),
    "trans_efficiency.line_pressure": _m_col("line_pressure_bar"),
    "trans_spin_loss.line_pressure": _m_col("line_pressure_bar"),
    "trans_spin_loss.loss_vs_stand_torque": _m_spin_vs_stand,
    "torque_converter.k_factor": _m_k_factor,
    "torque_converter.coupling_torque_ratio": _m_coupling,
    "wot_dyno.torque_vs_map": _m_wot_vs_map,
    "line_pressure.pressure": _m_col("line_pressure_bar"),
    "coastdown_drive.start_speed": _m_coast_start,
    "coastdown_drive.deceleration_vs_road_load": _m_coast_decel,
    "accessory_load.voltage": _m_col("voltage_V"),
    "accessory_load.mean_power": _m_mean_power,
    "fuel_meter.ratio": _m_fuel_ratio,
    "test_results.mpg": _m_mpg,
}


# ---------------------------------------------------------------------------
# evaluation


def _violation(b: Bound, values: pd.Series):
    """``(line, value)`` of the worst value outside the bound, or ``None``."""
    v = pd.Series(values, dtype=float).dropna()
    if v.empty:
        return None
    if b.of == "max":
        v = v.loc[[v.idxmax()]]
    elif b.of == "min":
        v = v.loc[[v.idxmin()]]
    if b.low is not None and (v < b.low).any():
        ln = v.idxmin()
        return ln, float(v[ln])
    if b.high is not None and (v > b.high).any():
        ln = v.idxmax()
        return ln, float(v[ln])
    return None


def _as_if(df: pd.DataFrame, col: str, meta: Mapping, unit: str) -> pd.DataFrame:
    """The table had ``col``'s numbers (as the lab wrote them) been in ``unit``."""
    ours = units.unit_of(col)
    declared = (meta.get("units") or {}).get(col)
    scale_d, off_d = units.conversion(ours, declared) if declared else (1.0, 0.0)
    scale_c, off_c = units.conversion_or_raise(ours, unit)
    out = df.copy()
    raw = (df[col].astype(float) - off_d) / scale_d
    out[col] = raw * scale_c + off_c
    return out


def _unit_hint(b: Bound, df, kit, others, meta, kind: str, other_metas: Mapping | None = None) -> str:
    """Every known unit mistake (:data:`MISTAKES`) that would put the values inside the bound, as a fix."""
    tries = [(kind, col) for col in b.columns] + list(b.other_columns if others else ())
    hints = []
    for file_kind, col in tries:
        table = df if file_kind == kind else others[file_kind]
        m = meta if file_kind == kind else (other_metas or {}).get(file_kind, {})
        if col not in table:
            continue
        ours = units.unit_of(col)
        declared = (m.get("units") or {}).get(col)
        if isinstance(declared, list):  # files in different units: no one mistake explains them
            continue
        for cand in MISTAKES.get(ours, ()):
            if declared and units.conversion(ours, declared) == units.conversion(ours, cand):
                continue
            if file_kind == kind:
                values = MEASURES[b.name](_as_if(df, col, m, cand), kit, others)
            else:
                values = MEASURES[b.name](df, kit, {**others, file_kind: _as_if(table, col, m, cand)})
            if _violation(b, values) is not None:
                continue
            theirs = (m.get("columns") or {}).get(col, col)
            where = "" if file_kind == kind else f" of {file_kind}"
            hints.append(f"the values fit {cand} {_as_written(ours, declared)} of '{theirs}'"
                         f"{where} (read as {cand}, {_summary(b, values)}): if the lab logged {cand}, declare "
                         f"it in vehicle.yaml as columns: {{{file_kind}: {{{col}: {{name: {theirs}, unit: {cand}}}}}}}")
    return ("; " + "; or ".join(hints)) if hints else ""


def _as_written(ours: str, declared: str | None) -> str:
    return f"declared as {declared} in vehicle.yaml" if declared else f"written under the {units.OUR_SPELLING[ours]} header"


def _summary(b: Bound, values: pd.Series) -> str:
    """The values a hint would give, in words."""
    v = pd.Series(values, dtype=float).dropna()
    if b.of == "max":
        return f"the largest is {_found(float(v.max()), b)}"
    if b.of == "min":
        return f"the smallest is {_found(float(v.min()), b)}"
    return f"they lie in {_found(float(v.min()), b)} to {_found(float(v.max()), b)}"


def _found(value: float, b: Bound) -> str:
    return f"{value:.4g} {b.unit}".rstrip(" -")


def _accepted(kit, name: str):
    acc = getattr(kit.config, "plausibility", None)
    return None if acc is None else acc.accept.get(name)


def _record(b: Bound, reason: str, file, found: str, line=None) -> dict:
    return {"bound": b.name, "reason": reason, "file": Path(file).as_posix(), "line": line,
            "expected": b.expected(), "found": found}


def check_file(kit, kind: str, df: pd.DataFrame, meta: Mapping, others: Mapping | None = None,
               other_metas: Mapping | None = None) -> list[dict]:
    """Apply the bounds of one raw file kind; raise on the first value outside its bound.

    Without ``others`` the bounds of the file alone run (as every read does); with ``others`` (the other
    files they read) only the bounds across files run (:func:`check_kit`).

    Returns
    -------
    list of dict
        The accepted findings (a bound outside its limits that ``vehicle.yaml`` accepts), with the reason.

    Raises
    ------
    KitError
        Naming the file, column, line, found and expected, with a unit hint where one fits; further
        problems of the same file in ``.others``.
    """
    accepted, problems = [], []
    for b in BOUNDS.values():
        if b.where != kind or bool(b.needs) != (others is not None):
            continue
        if others is not None and not all(n in others for n in b.needs):
            continue
        values = MEASURES[b.name](df, kit, others)
        bad = _violation(b, values)
        if bad is None:
            continue
        line, value = bad
        acc = _accepted(kit, b.name)
        if acc is not None:
            accepted.append(_record(b, acc.reason, meta["file"], _found(value, b), int(line)))
            continue
        column = b.columns[0] if b.columns else None
        problems.append(KitError(meta["file"], b.expected() + _unit_hint(b, df, kit, others, meta, kind, other_metas),
                                 column=column, line=int(line), found=_found(value, b)))
    if problems:
        problems[0].others = problems[1:]
        raise problems[0]
    return accepted


# ---------------------------------------------------------------------------
# vehicle.yaml


def _yaml_lines(path: Path) -> dict[tuple, int]:
    try:
        node = yaml.compose(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError, UnicodeDecodeError):
        return {}
    out: dict[tuple, int] = {}

    def walk(n, p):
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                out[p + (k.value,)] = k.start_mark.line + 1
                walk(v, p + (k.value,))

    if node is not None:
        walk(node, ())
    return out


def _yaml_values(kit) -> list[tuple[str, str, float, tuple[tuple[str, float], ...]]]:
    """``(bound, key path, value, hints)`` for every vehicle.yaml bound; a hint is (text, factor on the value)."""
    c = kit.config
    tr = c.transmission
    out = [
        ("vehicle.displacement", "engine.displacement_L", c.engine.displacement_L.value,
         (("cm³ (cc) written under _L: divide by 1000", 1e-3),)),
        ("vehicle.idle_speed", "engine.idle_speed_rpm", c.engine.idle_speed_rpm.value,
         (("rad/s written under _rpm: multiply by 60/(2 pi)", 60 / (2 * math.pi)),)),
        ("vehicle.gear_count", "transmission.gear_ratios", float(tr.n_gears), ()),
        ("vehicle.first_gear_ratio", "transmission.gear_ratios", tr.gear_ratios.value[0], ()),
        ("vehicle.top_gear_ratio", "transmission.gear_ratios", tr.gear_ratios.value[-1], ()),
        ("vehicle.final_drive_ratio", "transmission.final_drive_ratio", tr.final_drive_ratio.value, ()),
        ("vehicle.converter_diameter", "torque_converter.diameter_m", c.torque_converter.diameter_m.value,
         (("mm written under _m: divide by 1000", 1e-3),)),
        ("vehicle.alternator_efficiency", "accessories.alternator_efficiency",
         c.accessories.alternator_efficiency.value, ()),
    ]
    for name, fuel in c.fuels.items():
        out.append(("vehicle.fuel_lhv", f"fuels.{name}.lhv_MJ_per_kg", fuel.lhv_MJ_per_kg.value, ()))
    mech = c.accessories.mechanical_W.value
    if mech != 0:
        out.append(("vehicle.mechanical_accessory", "accessories.mechanical_W", mech,
                    (("kW written under _W: multiply by 1000", 1e3),)))
    for name, tw in c.test_weights.items():
        a_N, b_N, c_N = tw.road_load_SI()
        weight_N = tw.etw_kg * G_MPS2
        si = tw.target_A_N is not None
        a_key = f"test_weights.{name}.target_A_{'N' if si else 'lbf'}"
        c_key = f"test_weights.{name}.target_C_{'N_per_mps2' if si else 'lbf_per_mph2'}"
        a_hint = (("lbf written under target_A_N: use target_A_lbf", units.LBF_TO_N),) if si else \
            (("N written under target_A_lbf: use target_A_N", 1 / units.LBF_TO_N),)
        c_factor = units.lbf_per_mph2_to_N_per_mps2(1.0)
        c_hint = (("lbf/mph² written under target_C_N_per_mps2: use target_C_lbf_per_mph2", c_factor),) if si else \
            (("N/(m/s)² written under target_C_lbf_per_mph2: use target_C_N_per_mps2", 1 / c_factor),)
        out.append(("vehicle.road_load_A_per_weight", a_key, a_N / weight_N, a_hint))
        out.append(("vehicle.road_load_drag_area", c_key, 2 * c_N / AIR_DENSITY_KG_PER_M3, c_hint))
        v = 50 * units.MPH_TO_MPS
        out.append(("vehicle.road_load_at_50mph_per_weight", f"test_weights.{name}",
                    (a_N + b_N * v + c_N * v**2) / weight_N, ()))
    return out


def check_vehicle_yaml(kit) -> tuple[list[KitError], list[dict]]:
    """Bounds on ``vehicle.yaml`` values; returns ``(problems, accepted findings)``."""
    lines = None
    problems, accepted = [], []
    for name, key, value, hints in _yaml_values(kit):
        b = BOUNDS[name]
        if b.inside(float(value)):
            continue
        acc = _accepted(kit, name)
        if acc is not None:
            accepted.append(_record(b, acc.reason, kit.yaml_path, f"{value:.4g} {b.unit}".rstrip(" -")))
            continue
        lines = _yaml_lines(kit.yaml_path) if lines is None else lines
        fits = [text for text, factor in hints if b.inside(float(value) * factor)]
        hint = ("; the value fits " + "; or ".join(fits)) if fits else ""
        problems.append(KitError(kit.yaml_path, b.expected() + hint, column=key,
                                 line=lines.get(tuple(key.split("."))), found=_found(float(value), b)))
    return problems, accepted


def check_kit(kit, frames: Mapping[str, pd.DataFrame], metas: Mapping[str, Mapping]) -> list[KitError]:
    """``vehicle.yaml`` bounds and the bounds that read two files; every problem found.

    ``frames``/``metas`` hold the files that read without a problem (:func:`pipeline.kit.readers.validate`).
    """
    return _kit_findings(kit, frames, metas)[0]


def _kit_findings(kit, frames, metas) -> tuple[list[KitError], list[dict]]:
    problems, accepted = check_vehicle_yaml(kit)
    for kind in dict.fromkeys(b.where for b in BOUNDS.values() if b.needs):
        if kind not in frames:
            continue
        others = {n: frames[n] for b in BOUNDS.values() if b.where == kind for n in b.needs if n in frames}
        try:
            accepted += check_file(kit, kind, frames[kind], metas[kind], others, metas)
        except KitError as e:
            problems.append(e)
    return problems, accepted


def audit(kit, frames: Mapping[str, pd.DataFrame], metas: Mapping[str, Mapping]) -> list[dict]:
    """Every bound the kit accepts that its raw files or vehicle.yaml actually exceed, with the reason.

    ``metas`` are the readers' metadata (each holds its file's accepted findings under
    ``"plausibility_accepted"``).
    """
    found = [r for m in metas.values() for r in m.get("plausibility_accepted", [])]
    return found + _kit_findings(kit, frames, metas)[1]


def audit_kit(kit) -> list[dict]:
    """:func:`audit` of a kit read afresh; empty (and reading nothing) when the kit accepts no bound."""
    if not kit.config.plausibility.accept:
        return []
    from pipeline.kit.kinds import OPTIONAL_FILES, SPECS
    from pipeline.kit.readers import read  # the readers check files with this module's bounds: import at use

    frames, metas = {}, {}
    for kind in SPECS:
        if kind in ("cycle", "trace") or (kind in OPTIONAL_FILES and not kit.has(kind)):
            continue
        frames[kind], metas[kind] = read(kit, kind)
    found = audit(kit, frames, metas)
    for name, acc in kit.config.plausibility.accept.items():
        if any(r["bound"] == name for r in found):
            continue
        b = BOUNDS[name]
        note = ("checked where the derived file is made; its provenance records the value" if b.where == "derived"
                else "inside the bound: this kit does not need the accept")
        found.append({"bound": name, "reason": acc.reason, "file": None, "line": None, "expected": b.expected(),
                      "found": note})
    return found


# ---------------------------------------------------------------------------
# derived inputs: each check returns the accepted findings as provenance events


def _derived(kit, name: str, value: float, file, *, column: str, hints=()) -> list[Event]:
    """Check one derived number; raise KitError naming the raw file it came from, or return accept events.

    ``hints`` are ``(text, factor)``: the value times ``factor`` is what it would be without that mistake.
    """
    b = BOUNDS[name]
    value = float(value)
    if b.inside(value):
        return []
    acc = _accepted(kit, name)
    if acc is not None:
        return [Event("accepted", f"bound {name}", acc.reason,
                      {"found": value, "low": b.low, "high": b.high, "unit": b.unit, "file": Path(file).as_posix()})]
    fits = [text for text, factor in hints if b.inside(value * factor)]
    hint = ("; the value fits " + "; or ".join(fits)) if fits else ""
    raise KitError(file, b.expected() + hint, column=column, found=_found(value, b))


def _yaml_entry(kind: str, col: str, unit: str) -> str:
    return f"columns: {{{kind}: {{{col}: {{name: {col}, unit: {unit}}}}}}}"


def check_engine(kit, key_numbers: Mapping[str, float], file) -> list[Event]:
    """Peak efficiency and min BSFC of the gridded map (``engine_map.key_numbers``); see :func:`_derived`."""
    kg_h = f"fuel in kg/h under the g/s header ({_yaml_entry('engine_map', 'fuel_g_per_s', 'kg/h')})"
    return (_derived(kit, "engine.peak_efficiency", key_numbers["peak_efficiency"], file,
                     column="peak_efficiency (gridded map)", hints=((kg_h, 3.6),))
            + _derived(kit, "engine.min_bsfc", key_numbers["min_bsfc_map_fuel_g_per_kWh"], file,
                       column="min_bsfc_map_fuel_g_per_kWh (gridded map)", hints=((kg_h, 1 / 3.6),)))


def check_inertia(kit, total_kgm2: float, file) -> list[Event]:
    """The spin-down's fitted inertia per litre of displacement."""
    rad_s = (f"speeds in rad/s under the rpm header ({_yaml_entry('engine_spindown', 'speed_rpm', 'rad/s')})",
             2 * math.pi / 60)
    return _derived(kit, "inertia.per_litre", total_kgm2 / _litres(kit), file,
                    column="fitted inertia per litre (total_kgm2 / displacement_L)", hints=(rad_s,))


def check_transmission(kit, ds, file) -> list[Event]:
    """Gear efficiency over the stand's measured region of ``transmission.nc`` (worst value)."""
    eff = ds["gear_efficiency"]
    if "gear_efficiency_extrapolated" in ds:
        eff = eff.where(ds["gear_efficiency_extrapolated"] == 0)
    lo, hi = float(eff.min()), float(eff.max())
    b = BOUNDS["transmission.gear_efficiency"]
    worst = lo if not b.inside(lo) else hi
    return _derived(kit, "transmission.gear_efficiency", worst, file, column="gear_efficiency (measured region)")


def check_converter(kit, ds, file) -> list[Event]:
    """Stall K and stall torque ratio of ``torque_converter.nc``."""
    tr0 = float(ds["torque_ratio"].sel(speed_ratio=0.0, method="nearest"))
    rad_s = (f"input speed in rad/s ({_yaml_entry('torque_converter', 'input_speed_rpm', 'rad/s')})",
             60 / (2 * math.pi))
    return (_derived(kit, "torque_converter.stall_k_factor", ds.attrs["stall_k_factor"], file,
                     column="stall_k_factor", hints=(rad_s,))
            + _derived(kit, "torque_converter.stall_torque_ratio", tr0, file, column="torque_ratio at speed ratio 0"))


def check_road_load(kit, road_load: Mapping, file) -> list[Event]:
    """Offsets of ``parts/road_load.json`` against the target road load, at 50 mph, per test weight."""
    v = 50 * units.MPH_TO_MPS
    events = []
    for name, entry in road_load.items():
        a, b, c = entry["target_N"]
        da, db, dc = entry["offset_N"]
        ratio = (da + db * v + dc * v**2) / (a + b * v + c * v**2)
        events += _derived(kit, "road_load.offset", ratio, file, column=f"road_load.{name}.offset_N")
    return events


def check_fuel_meter(kit, ratio: float, file) -> list[Event]:
    """The fitted meter/bag fuel ratio."""
    kg = (f"meter fuel in kg ({_yaml_entry('fuel_meter', 'meter_fuel_g', 'kg')})", 1e3)
    return _derived(kit, "fuel_meter.mean_ratio", ratio, file, column="fuel_meter_ratio", hints=(kg,))


def check_accessories(kit, electrical_W: float, file) -> list[Event]:
    """The mean electrical load of ``parts/accessories.json``."""
    return _derived(kit, "accessories.electrical_W", electrical_W, file, column="electrical_W")


def _own_bounds_pass(kind: str, column: str, frame: pd.DataFrame) -> bool:
    """Whether the plausibility bounds of ``kind`` that read ``column`` alone pass on ``frame``."""
    for b in BOUNDS.values():
        if b.where != kind or b.needs or column not in b.columns:
            continue
        try:
            values = MEASURES[b.name](frame, None, None)
        except (KeyError, AttributeError, TypeError):
            continue  # the bound needs more than this column
        if _violation(b, values) is not None:
            return False
    return True


def range_hint(kind: str, column: str, values: pd.Series, low: float | None, high: float | None,
               declared: str | None = None, theirs: str | None = None) -> str:
    """A unit-mistake hint for a value outside a reader's wide range (``pipeline.kit.readers`` column bounds).

    Returns ``""`` unless reading ``column``'s numbers in one of :data:`MISTAKES` puts every value inside
    ``[low, high]``.
    """
    ours = units.unit_of(column)
    if ours is None:
        return ""
    meta = {"units": {column: declared} if declared else {}}
    frame = pd.DataFrame({column: pd.Series(values, dtype=float)})
    fits = []
    for cand in MISTAKES.get(ours, ()):
        if declared and units.conversion(ours, declared) == units.conversion(ours, cand):
            continue
        v = _as_if(frame, column, meta, cand)[column]
        if (low is None or (v >= low).all()) and (high is None or (v <= high).all()) and \
                _own_bounds_pass(kind, column, v.to_frame()):
            name = theirs or column
            fits.append(f"the values fit {cand} {_as_written(ours, declared)} of '{name}' "
                        f"(read as {cand}, they lie in {v.min():.4g} to {v.max():.4g} {units.OUR_SPELLING[ours]}): "
                        f"if the lab logged {cand}, declare it in vehicle.yaml as "
                        f"columns: {{{kind}: {{{column}: {{name: {name}, unit: {cand}}}}}}}")
    return ("; " + "; or ".join(fits)) if fits else ""
