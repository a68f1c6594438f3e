"""Load a vehicle's derived inputs into the flat arrays the simulator core runs on.

The simulator reads only ``derived/`` (the contract of ``docs/architecture.md``):
``derived/<vehicle>/`` ``simulation.json`` (its view of ``vehicle.yaml``: gear
ratios, fuel, test weights, cycles and the ``simulation:`` block),
``engine.nc``, ``transmission.nc``, ``torque_converter.nc``, ``vehicle.json``,
``targets.csv`` (measured speed traces), and the schedules in
``derived/cycles/`` (or ``derived/<vehicle>/cycles/`` for a kit's own).
Everything is turned here, once per run setup, into a :class:`Model`: a
named tuple of float arrays on the tables' own (regular or not) grids plus
the run's scalars (:mod:`simulate.scalars`). The core does its own lookups on
those arrays, so no library is called per step.

Tables depending on the oil temperature are interpolated linearly to the
run's temperature here (held at the end values outside the tested range).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from simulate.errors import InputError, SimulationError
from simulate.params import SimulationParameters
from simulate.scalars import Scalars, build_scalars

MPH_TO_MPS = 0.44704
LB_TO_KG = 0.45359237
RPM_TO_RADPS = math.pi / 30.0

@dataclasses.dataclass(frozen=True)
class VehicleSetup:
    """What the simulator needs from the kit, as plain values (``simulation.json``).

    Attributes
    ----------
    gear_ratios : tuple of float
        Transmission ratios, first gear first [-].
    final_drive_ratio : float
        Final drive ratio [-].
    fuel_density_kg_per_L, fuel_lhv_MJ_per_kg, fuel_carbon_weight_fraction : float
        The vehicle-test fuel [kg/L], [MJ/kg], [-].
    test_weights : dict
        Name -> ``(etw_lb, cycles)``.
    cycles : dict
        Name -> phase boundaries [s] (first 0, last the cycle's end).
    cycle_files : dict
        Name -> path of a kit's own schedule; absent names use ``derived/cycles``.
    segment_phases : dict
        Name -> the phase (1-based) of each segment between boundaries; absent
        names number the segments 1, 2, ... (``vehicle.yaml`` ``phase_of_segment``).
    """

    gear_ratios: tuple[float, ...]
    final_drive_ratio: float
    fuel_density_kg_per_L: float
    fuel_lhv_MJ_per_kg: float
    fuel_carbon_weight_fraction: float
    test_weights: Mapping[str, tuple[float, tuple[str, ...]]]
    cycles: Mapping[str, tuple[float, ...]]
    cycle_files: Mapping[str, str] = dataclasses.field(default_factory=dict)
    segment_phases: Mapping[str, tuple[int, ...]] = dataclasses.field(default_factory=dict)


def setup_from_dict(data: Mapping, base_dir: str | Path = ".", file="simulation.json"
                    ) -> tuple[VehicleSetup, SimulationParameters]:
    """The :class:`VehicleSetup` and the validated ``simulation:`` block from ``simulation.json`` content.

    Parameters
    ----------
    data : mapping
        The file's content (``pipeline.derive.simulation_setup.simulation_setup``).
    base_dir : path
        Folder a kit's own schedule path (``cycles.<name>.schedule``) is relative to.
    file : str
        Named in errors.

    Raises
    ------
    InputError
        A key is missing or the ``simulation`` block does not validate.
    """
    try:
        fuel = data["fuel"]
        setup = VehicleSetup(
            gear_ratios=tuple(float(g) for g in data["gear_ratios"]),
            final_drive_ratio=float(data["final_drive_ratio"]),
            fuel_density_kg_per_L=float(fuel["density_kg_per_L"]),
            fuel_lhv_MJ_per_kg=float(fuel["lhv_MJ_per_kg"]),
            fuel_carbon_weight_fraction=float(fuel["carbon_weight_fraction"]),
            test_weights={tw["name"]: (float(tw["etw_lb"]), tuple(tw["cycles"])) for tw in data["test_weights"]},
            cycles={c["name"]: tuple(float(b) for b in c["phases_s"]) for c in data["cycles"]},
            cycle_files={c["name"]: str(Path(base_dir) / c["schedule"]) for c in data["cycles"] if c.get("schedule")},
            segment_phases={c["name"]: tuple(int(x) for x in c["segment_phases"]) for c in data["cycles"]
                            if c.get("segment_phases")},
        )
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(file, "gear_ratios, final_drive_ratio, fuel, test_weights and cycles as the pipeline "
                         "writes them", found=repr(exc)) from exc
    try:
        params = SimulationParameters.model_validate(data.get("simulation") or {})
    except ValueError as exc:
        raise InputError(file, "a simulation block valid for simulate.params.SimulationParameters",
                         column="simulation", found=str(exc).replace("\n", "; ")) from exc
    return setup, params


def read_setup(path: str | Path) -> tuple[VehicleSetup, SimulationParameters]:
    """Read ``derived/<vehicle>/simulation.json``; see :func:`setup_from_dict`."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(path, "a readable JSON object (run the pipeline's simulation_setup rule)",
                         found=str(exc)) from exc
    return setup_from_dict(data, path.parent, file=path)


class Model(NamedTuple):
    """Everything the core needs for one vehicle at one test weight, as arrays.

    Grids are 1-D increasing float arrays; tables are indexed
    ``[gear, x, y]`` or ``[x, y]`` in the order of their grid names. Padded
    per-gear curves carry their valid length in ``*_len``. ``scalars`` holds the
    scalars, named by the table :data:`simulate.scalars.SCALARS`.
    """

    e_n: np.ndarray        # engine speed grid [rpm]
    e_t: np.ndarray        # engine torque grid [Nm]
    e_fuel: np.ndarray     # fuel [g/s], (speed, torque)
    e_tmax: np.ndarray     # max torque on e_n [Nm]
    e_tmot: np.ndarray     # motoring torque on e_n [Nm]
    c_sr: np.ndarray       # converter speed-ratio grid [-]
    c_k: np.ndarray        # K = k_norm · stall K [rpm/sqrt(Nm)]
    c_tr: np.ndarray       # torque ratio [-]
    ratio: np.ndarray      # gear ratio × final drive, per gear [-]
    ef_n: np.ndarray       # efficiency speed grid [rpm]
    ef_t: np.ndarray       # efficiency torque grid [Nm]
    ef: np.ndarray         # gear efficiency (gear, speed, torque) [-]
    sp_p: np.ndarray       # spin pressure grid [bar]
    sp_n: np.ndarray       # spin speed grid [rpm]
    sp: np.ndarray         # spin loss incl. pump (gear, pressure, speed) [Nm]
    pu_p: np.ndarray       # pump pressure grid [bar]
    pu_n: np.ndarray       # pump speed grid [rpm]
    pu: np.ndarray         # pump loss (pressure, speed) [Nm]
    lp_t: np.ndarray       # line-pressure fit torque points (gear, k) [Nm]
    lp_p: np.ndarray       # line-pressure fit pressures (gear, k) [bar]
    lp_len: np.ndarray     # valid points per gear
    su_p: np.ndarray       # upshift table pedal (from gear, k) [%]
    su_v: np.ndarray       # upshift speed (from gear, k) [mph]
    su_len: np.ndarray
    sd_p: np.ndarray       # downshift table pedal (from gear, k) [%]
    sd_v: np.ndarray       # downshift speed (from gear, k) [mph]
    sd_len: np.ndarray
    scalars: Scalars       # see simulate.scalars.SCALARS


#: the rank of each array of a :class:`Model` (all float64, C-ordered): with the scalars' types, all
#: numba compiles the core for (``simulate.compiled`` compiles it ahead of any vehicle from these)
MODEL_NDIM = {
    "e_n": 1, "e_t": 1, "e_fuel": 2, "e_tmax": 1, "e_tmot": 1, "c_sr": 1, "c_k": 1, "c_tr": 1, "ratio": 1,
    "ef_n": 1, "ef_t": 1, "ef": 3, "sp_p": 1, "sp_n": 1, "sp": 3, "pu_p": 1, "pu_n": 1, "pu": 2,
    "lp_t": 2, "lp_p": 2, "lp_len": 1, "su_p": 2, "su_v": 2, "su_len": 1, "sd_p": 2, "sd_v": 2, "sd_len": 1,
}


def _f(x) -> np.ndarray:
    # always a fresh, writable, C-ordered float64 array: numba types read-only arrays apart,
    # and a second array type means a second compile of the whole core
    return np.array(x, dtype=np.float64, order="C", copy=True)


def _grid(file, name, values) -> np.ndarray:
    g = _f(values)
    if g.ndim != 1 or g.size < 2 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0):
        raise SimulationError(file, f"coordinate '{name}' must be at least two finite, strictly increasing values")
    return g


def _finite(file, name, arr) -> np.ndarray:
    a = _f(arr)
    if not np.all(np.isfinite(a)):
        raise SimulationError(file, f"variable '{name}' has non-finite values; the simulator needs complete tables")
    return a


def _refuse(file, name, values, bad, expected, *coords):
    """Raise :class:`InputError` naming the file, the variable and the first physically impossible value.

    Parameters
    ----------
    file, name : str
        The derived file and its variable.
    values, bad : ndarray
        The variable and where it is impossible (same shape).
    expected : str
        What physics requires, in words.
    coords : tuple of (str, ndarray)
        The variable's coordinates in its dimension order, to say where the value is.
    """
    bad = np.asarray(bad)
    if not bad.any():
        return
    at = np.unravel_index(int(np.flatnonzero(bad)[0]), bad.shape)
    where = ", ".join(f"{c}={float(v[i]):g}" for (c, v), i in zip(coords, at))
    raise InputError(file, expected, column=name, found=f"{float(np.asarray(values)[at]):g} at {where}")


class _Table(NamedTuple):
    """One netCDF variable as read: its dimension names and its values (CF-decoded)."""

    dims: tuple[str, ...]
    values: np.ndarray


class _NetCDF(NamedTuple):
    """A netCDF file's variables (coordinates included) and global attributes."""

    variables: dict[str, _Table]
    coords: frozenset
    attrs: dict


def _read_netcdf(path) -> _NetCDF:
    """Every variable and global attribute of a netCDF file, read with the netCDF4 library.

    Values are decoded as xarray's ``open_dataset`` decodes them for the
    pipeline's files: ``_FillValue`` (and ``missing_value``) to NaN, then
    ``scale_factor`` and ``add_offset``. The coordinates are the variables
    named after a dimension. (xarray itself, and the pandas it loads, cost a
    new process about 0.2 s: more than reading all three tables.)
    """
    import netCDF4

    try:
        ds = netCDF4.Dataset(path, "r")
    except OSError as exc:
        raise InputError(path, "a readable netCDF-4 file (run the pipeline rules first)", found=str(exc)) from exc
    with ds:
        variables = {}
        for name, var in ds.variables.items():
            var.set_auto_maskandscale(True)
            vals = var[...]
            if np.ma.isMaskedArray(vals):
                vals = vals.filled(np.nan) if vals.dtype.kind == "f" else np.ma.getdata(vals)
            variables[name] = _Table(tuple(var.dimensions), np.asarray(vals))
        coords = frozenset(name for name in variables if name in ds.dimensions)
        attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
    return _NetCDF(variables, coords, attrs)


def _var(ds: _NetCDF, file, name, dims) -> _Table:
    if name not in ds.variables:
        raise InputError(file, f"a variable '{name}{tuple(dims)}'", column=name)
    da = ds.variables[name]
    if set(da.dims) != set(dims):
        raise InputError(file, f"'{name}' with dimensions {tuple(dims)}", column=name, found=tuple(da.dims))
    return _Table(tuple(dims), np.transpose(da.values, [da.dims.index(d) for d in dims]))


def _coord(ds: _NetCDF, file, name) -> np.ndarray:
    if name not in ds.coords:
        raise InputError(file, f"a coordinate '{name}'", column=name)
    return ds.variables[name].values


def _at_temperature(da: _Table, temps, temp_C: float):
    """Linear interpolation in ``oil_temp_C`` (values ``temps``), held constant outside the tested range."""
    temps = np.asarray(temps, dtype=float)
    axis = da.dims.index("oil_temp_C")
    if temps.size == 1:
        return np.take(da.values, 0, axis=axis)
    order = np.argsort(temps)
    temps = temps[order]
    vals = np.asarray(da.values)[:, order] if axis != 0 else np.asarray(da.values)[order]
    t = min(max(temp_C, temps[0]), temps[-1])
    i = int(np.clip(np.searchsorted(temps, t) - 1, 0, temps.size - 2))
    w = (t - temps[i]) / (temps[i + 1] - temps[i])
    if axis == 0:
        return (1 - w) * vals[i] + w * vals[i + 1]
    return (1 - w) * vals[:, i] + w * vals[:, i + 1]


def _padded_curves(file, table: Mapping, keys: Sequence[str], xkey: str, ykey: str):
    """Pack per-gear piecewise-linear curves into padded 2-D arrays."""
    n = max([len(table[k][xkey]) for k in keys if k in table] + [2])
    xs = np.zeros((len(keys), n))
    ys = np.zeros((len(keys), n))
    lens = np.zeros(len(keys))
    for i, k in enumerate(keys):
        if k not in table:
            continue
        x = _f(table[k][xkey])
        y = _f(table[k][ykey])
        if x.shape != y.shape or x.size < 1 or not np.all(np.isfinite(x)) or not np.all(np.isfinite(y)):
            raise InputError(file, f"'{xkey}' and '{ykey}' of equal length, finite", column=k)
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
        if x.size == 1:  # a single point is a constant
            x, y = np.array([x[0], x[0] + 1.0]), np.array([y[0], y[0]])
        if np.any(np.diff(x) <= 0):
            raise InputError(file, f"strictly increasing '{xkey}'", column=k, found=x.tolist())
        xs[i, : x.size] = x
        ys[i, : y.size] = y
        lens[i] = x.size
    return xs, ys, lens


def read_engine(path: str | Path) -> dict[str, np.ndarray]:
    """Engine tables from ``engine.nc`` as arrays (see :class:`Model`)."""
    ds = _read_netcdf(path)
    e_n = _grid(path, "speed_rpm", _coord(ds, path, "speed_rpm"))
    e_t = _grid(path, "torque_Nm", _coord(ds, path, "torque_Nm"))
    fuel = _finite(path, "fuel_g_per_s", _var(ds, path, "fuel_g_per_s", ("speed_rpm", "torque_Nm")).values)
    _refuse(path, "fuel_g_per_s", fuel, fuel < 0, "fuel_g_per_s >= 0 (a negative fuel rate creates fuel energy)",
            ("speed_rpm", e_n), ("torque_Nm", e_t))
    tmax = _finite(path, "max_torque_Nm", _var(ds, path, "max_torque_Nm", ("speed_rpm",)).values)
    tmot = _finite(path, "motoring_torque_Nm", _var(ds, path, "motoring_torque_Nm", ("speed_rpm",)).values)
    if np.any(tmax <= 0) or np.any(tmot >= tmax):
        raise SimulationError(path, "max_torque_Nm must be positive and above motoring_torque_Nm at every speed")
    attrs = dict(ds.attrs)
    return {"e_n": e_n, "e_t": e_t, "e_fuel": fuel, "e_tmax": tmax, "e_tmot": tmot, "attrs": attrs,
            "file": str(path)}


def read_converter(path: str | Path) -> dict[str, np.ndarray]:
    """Converter K [rpm/sqrt(Nm)] and torque ratio on the speed-ratio grid."""
    ds = _read_netcdf(path)
    if "speed_ratio" not in ds.coords:
        raise InputError(path, "a coordinate 'speed_ratio' (0..2)", column="speed_ratio")
    sr = _grid(path, "speed_ratio", ds.variables["speed_ratio"].values)
    if "stall_k_factor" not in ds.attrs:
        raise InputError(path, "a global attribute 'stall_k_factor' [rpm/sqrt(Nm)]", column="stall_k_factor")
    k = _finite(path, "k_factor_norm", _var(ds, path, "k_factor_norm", ("speed_ratio",)).values)
    k = k * float(ds.attrs["stall_k_factor"])
    tr = _finite(path, "torque_ratio", _var(ds, path, "torque_ratio", ("speed_ratio",)).values)
    if np.any(k <= 0) or np.any(tr <= 0):
        raise SimulationError(path, "k_factor_norm, stall_k_factor and torque_ratio must be positive")
    # the converter never creates energy: drive efficiency TR * SR <= 1 (SR <= 1); in back-drive the
    # tabulated ratio is driven over driving torque (simulate.core), so TR <= 1
    _refuse(path, "torque_ratio", tr, (sr <= 1.0) & (tr * sr > 1.0 + 1e-12),
            "a drive efficiency torque_ratio x speed_ratio <= 1 (speed_ratio <= 1)", ("speed_ratio", sr))
    _refuse(path, "torque_ratio", tr, (sr > 1.0) & (tr > 1.0 + 1e-12),
            "a back-drive torque_ratio <= 1 (speed_ratio > 1)", ("speed_ratio", sr))
    if sr[0] > 0 or sr[-1] < 1.0:
        raise SimulationError(path, f"speed_ratio must span at least 0..1 (found {sr[0]}..{sr[-1]})")
    return {"c_sr": sr, "c_k": k, "c_tr": tr}


def read_transmission(path: str | Path, n_gears: int, oil_temp_C: float) -> dict[str, np.ndarray]:
    """Gear efficiency, spin and pump loss at one oil temperature."""
    ds = _read_netcdf(path)
    eff_da = _var(ds, path, "gear_efficiency", ("gear", "oil_temp_C", "input_speed_rpm", "input_torque_Nm"))
    spin_da = _var(ds, path, "spin_loss_Nm", ("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm"))
    pump_da = _var(ds, path, "pump_loss_Nm", ("oil_temp_C", "line_pressure_bar", "input_speed_rpm"))
    c = {name: _coord(ds, path, name) for name in ("gear", "oil_temp_C", "input_speed_rpm", "input_torque_Nm",
                                                   "line_pressure_bar")}
    gears = np.asarray(c["gear"]).astype(int).tolist()
    if gears != list(range(1, n_gears + 1)):
        raise InputError(path, f"gears 1..{n_gears} (as many as vehicle.yaml's gear_ratios)", column="gear", found=gears)
    raw = _finite(path, "gear_efficiency", eff_da.values)
    _refuse(path, "gear_efficiency", raw, (raw <= 0) | (raw > 1), "gear_efficiency in (0, 1]",
            ("gear", c["gear"]), ("oil_temp_C", c["oil_temp_C"]),
            ("input_speed_rpm", c["input_speed_rpm"]), ("input_torque_Nm", c["input_torque_Nm"]))
    ef = _finite(path, "gear_efficiency", _at_temperature(eff_da, c["oil_temp_C"], oil_temp_C))
    sp = _finite(path, "spin_loss_Nm", _at_temperature(spin_da, c["oil_temp_C"], oil_temp_C))
    pu = _finite(path, "pump_loss_Nm", _at_temperature(pump_da, c["oil_temp_C"], oil_temp_C))
    return {
        "ef_n": _grid(path, "input_speed_rpm", c["input_speed_rpm"]),
        "ef_t": _grid(path, "input_torque_Nm", c["input_torque_Nm"]),
        "ef": _f(ef),
        "sp_p": _grid(path, "line_pressure_bar", c["line_pressure_bar"]),
        "sp_n": _grid(path, "input_speed_rpm", c["input_speed_rpm"]),
        "sp": _f(sp),
        "pu_p": _grid(path, "line_pressure_bar", c["line_pressure_bar"]),
        "pu_n": _grid(path, "input_speed_rpm", c["input_speed_rpm"]),
        "pu": _f(pu),
    }


def read_vehicle_json(path: str | Path) -> dict:
    """The merged ``vehicle.json``; raises InputError when a key the simulator needs is absent."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(path, "a readable JSON object", found=str(exc)) from exc
    for key in ("rolling_radius_m", "road_load", "line_pressure", "accessories"):
        if key not in data:
            raise InputError(path, f"a key '{key}'", column=key)
    return data


def accessory_load_W(acc: Mapping, file="vehicle.json") -> float:
    """Mechanical load of the accessories on the crank [W].

    Notes
    -----
    ``engine_load_W`` when given, else ``electrical_W / alternator_efficiency
    + mechanical_W``.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car Using ALPHA
    (electrical load through the alternator efficiency plus a mechanical load).
    """
    if "engine_load_W" in acc:
        return float(acc["engine_load_W"])
    try:
        return float(acc["electrical_W"]) / float(acc["alternator_efficiency"]) + float(acc.get("mechanical_W", 0.0))
    except (KeyError, ZeroDivisionError, TypeError) as exc:
        raise InputError(file, "accessories with engine_load_W, or electrical_W and alternator_efficiency",
                       column="accessories") from exc


def tipin_fuel_g(params: SimulationParameters, engine_attrs: Mapping, engine_file="engine.nc") -> float:
    """Tip-in fuel owed when fuelling resumes after a long enough cut [g].

    ``simulation.transient_fuel.tipin_fuel_g`` when the kit sets it; otherwise
    ``tipin_fuel_g_per_L`` times the engine's displacement (``engine.nc``
    attribute ``displacement_L``), so a kit that says nothing gets a wall film
    in proportion to its engine, not the 2.5 L engine the default was sized for.

    Raises
    ------
    InputError
        The per-litre figure applies and ``engine.nc`` has no positive ``displacement_L``.
    """
    tf = params.transient_fuel
    if tf.tipin_fuel_g is not None:
        return float(tf.tipin_fuel_g)
    litres = float(engine_attrs.get("displacement_L", math.nan))
    if not (math.isfinite(litres) and litres > 0):
        raise InputError(engine_file, "a positive global attribute 'displacement_L' (the tip-in fuel "
                         "simulation.transient_fuel.tipin_fuel_g_per_L is per litre; or set tipin_fuel_g)",
                         column="displacement_L", found=engine_attrs.get("displacement_L"))
    return float(tf.tipin_fuel_g_per_L) * litres


def build_model(
    engine: Mapping, converter: Mapping, trans: Mapping, vehicle: Mapping, setup: VehicleSetup,
    test_weight: str, params: SimulationParameters, *, vehicle_file="vehicle.json",
) -> Model:
    """Assemble a :class:`Model` from loaded tables, ``vehicle.json`` and the parameters.

    Parameters
    ----------
    engine, converter, trans : mapping
        Outputs of :func:`read_engine`, :func:`read_converter`, :func:`read_transmission`.
    vehicle : mapping
        ``vehicle.json`` content.
    setup : VehicleSetup
        The kit's scalars.
    test_weight : str
        Which ``road_load`` entry (and ETW) to use.
    params : SimulationParameters
        The ``simulation:`` block.

    Notes
    -----
    Dynamic mass :math:`m = \\mathrm{ETW} \\cdot f_{dyn}` (``dynamic_mass_factor``, 1.015).
    """
    n_gears = len(setup.gear_ratios)
    keys = [str(g) for g in range(1, n_gears + 1)]
    rl = vehicle["road_load"]
    if test_weight not in rl:
        raise InputError(vehicle_file, f"road_load for test weight '{test_weight}'", column="road_load",
                       found=sorted(rl))
    entry = rl[test_weight]
    adj = entry.get("adjusted_N")
    if adj is None or len(adj) != 3:
        raise InputError(vehicle_file, "road_load.<weight>.adjusted_N as [A, B, C]", column=f"road_load.{test_weight}")
    etw_lb = float(entry.get("etw_lb", setup.test_weights.get(test_weight, (math.nan,))[0]))
    if not math.isfinite(etw_lb) or etw_lb <= 0:
        raise InputError(vehicle_file, "a positive etw_lb", column=f"road_load.{test_weight}.etw_lb", found=etw_lb)

    lp = vehicle["line_pressure"]
    lp_t, lp_p, lp_len = _padded_curves(vehicle_file, lp, keys, "engine_torque_Nm", "line_pressure_bar")
    if np.any(lp_len == 0):
        raise InputError(vehicle_file, f"a line_pressure fit for every gear 1..{n_gears}", column="line_pressure")
    st = vehicle.get("shift_table", {"up": {}, "down": {}})
    su_p, su_v, su_len = _padded_curves(vehicle_file, st.get("up", {}), keys, "pedal_pct", "vehicle_speed_mph")
    sd_p, sd_v, sd_len = _padded_curves(vehicle_file, st.get("down", {}), keys, "pedal_pct", "vehicle_speed_mph")
    if params.shift_strategy == "table" and (np.any(su_len[:-1] == 0) or np.any(sd_len[1:] == 0)):
        raise InputError(vehicle_file, "shift_table up for gears 1..n-1 and down for gears 2..n (strategy 'table')",
                       column="shift_table")

    inertia = vehicle.get("inertia", {})
    attrs = engine.get("attrs", {})
    engine_file = engine.get("file", "engine.nc")
    # one route per scalar: the engine's idle speed and inertia come from engine.nc only
    for name in ("idle_speed_rpm", "inertia_kgm2"):
        val = float(attrs.get(name, math.nan))
        if not (math.isfinite(val) and val > 0):
            raise InputError(engine_file, f"a positive global attribute '{name}'", column=name,
                             found=attrs.get(name))
    j_eng = float(attrs["inertia_kgm2"])
    idle = float(attrs["idle_speed_rpm"])
    tipin_g = tipin_fuel_g(params, attrs, engine_file)
    j_imp = float(inertia.get("tc_impeller_kgm2", math.nan))
    j_tur = float(inertia.get("tc_turbine_kgm2", math.nan))
    for name, j in (("tc_impeller_kgm2", j_imp), ("tc_turbine_kgm2", j_tur)):
        if not (math.isfinite(j) and j > 0):
            raise InputError(vehicle_file, f"a positive inertia.{name}", column=f"inertia.{name}", found=j)
    lhv = float(setup.fuel_lhv_MJ_per_kg)

    e_n, tmax = engine["e_n"], engine["e_tmax"]
    pmax = float(np.max(tmax * e_n * RPM_TO_RADPS))
    ratio = np.array([g * setup.final_drive_ratio for g in setup.gear_ratios], dtype=float)
    a = params.alphashift
    radius = float(vehicle["rolling_radius_m"])
    if not (radius > 0):
        raise InputError(vehicle_file, "a positive rolling_radius_m", column="rolling_radius_m")
    derived = {
        "mass_kg": etw_lb * LB_TO_KG * params.dynamic_mass_factor,
        "rolling_radius_m": radius,
        "road_load_A_N": float(adj[0]), "road_load_B_N_per_mps": float(adj[1]),
        "road_load_C_N_per_mps2": float(adj[2]),
        "engine_inertia_kgm2": j_eng, "impeller_inertia_kgm2": j_imp, "turbine_inertia_kgm2": j_tur,
        "idle_speed_rpm": idle,
        "accessory_load_W": accessory_load_W(vehicle["accessories"], vehicle_file),
        "rated_power_W": pmax,
        "shift_max_engine_speed_rpm": a.max_engine_speed_fraction * float(e_n[-1]),
        "shift_min_engine_speed_rpm": a.min_engine_speed_factor * idle,
        "line_pressure_at_stop_bar": float(lp.get("brake_at_stop_bar", np.min(lp_p[0, : int(lp_len[0])]))),
        "n_gears": n_gears,
        "fuel_lhv_J_per_g": lhv * 1e3,
        "lockup_capacity_Nm": 2.0 * float(np.max(tmax)),
        "tipin_fuel_g": tipin_g,
    }
    scalars = build_scalars(params, derived, file=vehicle_file)

    return Model(
        e_n=e_n, e_t=engine["e_t"], e_fuel=engine["e_fuel"], e_tmax=tmax, e_tmot=engine["e_tmot"],
        c_sr=converter["c_sr"], c_k=converter["c_k"], c_tr=converter["c_tr"],
        ratio=_f(ratio),
        ef_n=trans["ef_n"], ef_t=trans["ef_t"], ef=trans["ef"],
        sp_p=trans["sp_p"], sp_n=trans["sp_n"], sp=trans["sp"],
        pu_p=trans["pu_p"], pu_n=trans["pu_n"], pu=trans["pu"],
        lp_t=_f(lp_t), lp_p=_f(lp_p), lp_len=_f(lp_len),
        su_p=_f(su_p), su_v=_f(su_v), su_len=_f(su_len),
        sd_p=_f(sd_p), sd_v=_f(sd_v), sd_len=_f(sd_len),
        scalars=scalars,
    )


@dataclasses.dataclass
class DerivedInputs:
    """The derived tables of one vehicle, read once, reused for every test weight."""

    engine: dict
    converter: dict
    trans: dict
    vehicle: dict
    files: dict[str, Path]

    def model(self, setup: VehicleSetup, test_weight: str, params: SimulationParameters) -> Model:
        return build_model(self.engine, self.converter, self.trans, self.vehicle, setup, test_weight, params,
                           vehicle_file=self.files["vehicle_json"])


def load_derived(derived_dir: str | Path, setup: VehicleSetup, params: SimulationParameters) -> DerivedInputs:
    """Read ``engine.nc``, ``transmission.nc``, ``torque_converter.nc`` and ``vehicle.json``.

    Raises
    ------
    InputError
        A file is missing or lacks a variable, coordinate or key.
    SimulationError
        A table is incomplete (NaN) or physically unusable.
    """
    d = Path(derived_dir)
    files = {"engine": d / "engine.nc", "transmission": d / "transmission.nc",
             "torque_converter": d / "torque_converter.nc", "vehicle_json": d / "vehicle.json"}
    for f in files.values():
        if not f.is_file():
            raise InputError(f, "the derived file to exist (run the pipeline rules first)")
    return DerivedInputs(
        engine=read_engine(files["engine"]),
        converter=read_converter(files["torque_converter"]),
        trans=read_transmission(files["transmission"], len(setup.gear_ratios), params.oil_temp_C),
        vehicle=read_vehicle_json(files["vehicle_json"]),
        files=files,
    )


def load_vehicle(derived_dir: str | Path) -> tuple[VehicleSetup, SimulationParameters, DerivedInputs]:
    """Everything of one vehicle from ``derived/<vehicle>/``: its setup, parameters and tables."""
    d = Path(derived_dir)
    setup, params = read_setup(d / "simulation.json")
    return setup, params, load_derived(d, setup, params)


def cycle_path(setup: VehicleSetup, cycle: str, cycles_dir: str | Path) -> Path:
    """Schedule file of a cycle: the kit's own, or ``<cycles_dir>/<cycle>.csv``."""
    if cycle in setup.cycle_files:
        return Path(setup.cycle_files[cycle])
    return Path(cycles_dir) / f"{cycle}.csv"


def _read_csv_columns(path: Path, columns: Sequence[str]) -> tuple[dict[str, list[str]], list[int]]:
    """The named columns of a CSV file as text, and each data row's line number (blank lines skipped).

    The csv module, not pandas: pandas is most of a new process's import time
    (about 0.16 s), and a schedule is two columns of numbers.

    Raises
    ------
    InputError
        The file is unreadable or empty, a column is missing, or a row has more fields than the header.
    """
    expected = f"a CSV with columns {', '.join(columns)}"
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            rows = [(n, row) for n, row in enumerate(csv.reader(fh), start=1) if row]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(path, expected, found=str(exc)) from exc
    if not rows:
        raise InputError(path, expected, found="an empty file")
    header = rows[0][1]
    for col in columns:
        if col not in header:
            raise InputError(path, f"columns {', '.join(columns)}", column=col, found=header)
    width = len(header)
    for n, row in rows[1:]:
        if len(row) > width:
            raise InputError(path, f"{width} fields a row, as the header", line=n, found=len(row))
    where = {col: header.index(col) for col in columns}
    values = {col: [row[i] if i < len(row) else "" for _, row in rows[1:]] for col, i in where.items()}
    return values, [n for n, _ in rows[1:]]


def _numbers(texts: Sequence[str]) -> np.ndarray:
    """Decimal numbers from text, NaN where a text is not one (float's grammar, without '_' separators)."""
    out = np.empty(len(texts))
    for i, text in enumerate(texts):
        try:
            out[i] = math.nan if "_" in text else float(text)
        except ValueError:
            out[i] = math.nan
    return out


def read_cycle(path: str | Path) -> tuple[float, np.ndarray]:
    """A drive schedule ``time_s,speed_mph`` at a uniform step, as target speeds.

    Returns
    -------
    step_s : float
        The schedule's time step [s] (1 for EPA schedules).
    speed_mps : ndarray
        Target speed at ``0, step_s, 2·step_s, ...`` [m/s].
    """
    path = Path(path)
    cols, lines = _read_csv_columns(path, ("time_s", "speed_mph"))
    t, v = (_numbers(cols[c]) for c in ("time_s", "speed_mph"))
    for col, arr in (("time_s", t), ("speed_mph", v)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InputError(path, "a number", column=col, line=lines[bad[0]], found=cols[col][bad[0]])
    if t.size < 2 or t[0] != 0:
        raise InputError(path, "at least two rows starting at time_s 0", column="time_s", line=2, found=t[:1].tolist())
    dt = np.diff(t)
    step = float(dt[0])
    bad = np.flatnonzero(np.abs(dt - step) > 1e-6 * max(step, 1.0))
    if step <= 0 or bad.size:
        line = lines[int(bad[0]) + 1] if bad.size else lines[1]
        raise InputError(path, f"uniformly spaced time_s (step {step} s)", column="time_s", line=line)
    neg = np.flatnonzero(v < 0)
    if neg.size:
        raise InputError(path, "speed_mph >= 0", column="speed_mph", line=lines[neg[0]], found=float(v[neg[0]]))
    return step, _f(v * MPH_TO_MPS)


TARGET_COLUMNS = ("test_weight", "cycle", "test_id", "step_s", "time_s", "speed_mps")


def read_targets(path: str | Path) -> dict[tuple[str, str], tuple[str, float, np.ndarray]]:
    """Measured speed targets from ``derived/<vehicle>/targets.csv`` (made by the pipeline's targets rule).

    Returns
    -------
    dict
        ``(test_weight, cycle) -> (test_id, step_s, speed_mps)``, speeds at
        ``0, step_s, 2 step_s, ...`` [m/s]; empty for a kit without traces.

    Raises
    ------
    InputError
        A column is missing, a value is not a finite number, or a target's
        rows are not one uniformly stepped trace from 0 s.
    """
    import pandas as pd

    path = Path(path)
    try:
        df = pd.read_csv(path, dtype={"test_weight": str, "cycle": str, "test_id": str})
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(path, f"a CSV with columns {', '.join(TARGET_COLUMNS)}", found=str(exc)) from exc
    for col in TARGET_COLUMNS:
        if col not in df.columns:
            raise InputError(path, f"columns {', '.join(TARGET_COLUMNS)}", column=col, found=list(df.columns))
    out: dict[tuple[str, str], tuple[str, float, np.ndarray]] = {}
    for (tw, cyc), g in df.groupby(["test_weight", "cycle"], sort=False):
        line = int(g.index[0]) + 2
        vals = g[["step_s", "time_s", "speed_mps"]].to_numpy(float)
        if not np.all(np.isfinite(vals)) or np.any(vals[:, 2] < 0):
            raise InputError(path, "finite step_s, time_s and speed_mps >= 0", column="speed_mps", line=line)
        step = float(vals[0, 0])
        t = vals[:, 1]
        if step <= 0 or t[0] != 0 or np.any(np.abs(np.diff(t) - step) > 1e-6 * max(step, 1.0)) or g["test_id"].nunique() != 1:
            raise InputError(path, f"one trace per test weight and cycle, from 0 s at its step_s ({tw}/{cyc})",
                             column="time_s", line=line)
        out[str(tw), str(cyc)] = (str(g["test_id"].iloc[0]), step, _f(vals[:, 2]))
    return out
