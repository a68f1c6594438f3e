"""The TRUTH model inputs of the synthetic kit ``synth8``, in the derived files' format.

The pipeline turns the kit's noisy, partial lab data into ``engine.nc``,
``transmission.nc``, ``torque_converter.nc`` and ``vehicle.json``
(``docs/architecture.md``). This module writes the same four files evaluated
directly from the models that generated the kit (:mod:`kitgen.synthetic`), so
the two can be compared table by table, and a simulation on each can be
compared run by run: any difference is the derivation's error.

What no kit file measures follows the pipeline's documented conventions, so
that a comparison measures the derivation and not a convention:

* converter back-drive (SR > 1): torque ratio 0.98, K the drive K mirrored
  about SR 1 and raised 70 %; K at SR 1 is 7.5 x the drive K at the highest
  tested speed ratio, capacity (1/K²) linear between them (the study's rule);
* the fuel grid's extent and steps are those of the engine rules' defaults
  (idle speed a node, 0 Nm a node);
* the transmission grid's speeds (0-7000 rpm), torques (0-400 Nm) and
  pressures cover what a car reaches.

Run ``python -m kitgen.truth OUT_FOLDER``.

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
Using ALPHA (the derived inputs' content and the back-drive rule).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from kitgen import engine_model as em
from kitgen import synthetic as syn
from pipeline.provenance import Event, write_json, write_netcdf, write_provenance
from pipeline.units import J_PER_KWH

__all__ = ["engine_dataset", "transmission_dataset", "converter_dataset", "line_pressure_knots",
           "vehicle_json", "write_truth", "main"]

GENERATOR = Path(syn.__file__)
#: grid conventions (the pipeline's rule defaults, docs/engine.md and workflow/rules/driveline.smk)
ENGINE_SPEED_STEP_RPM = 50.0
ENGINE_TORQUE_STEP_NM = 5.0
TRANS_SPEED_MAX_RPM = 7000.0
TRANS_SPEED_STEP_RPM = 250.0
TRANS_TORQUE_MAX_NM = 400.0
TRANS_TORQUE_STEP_NM = 10.0
SPEED_RATIO_STEP = 0.01
BACKDRIVE_TORQUE_RATIO = syn.BACKDRIVE_TORQUE_RATIO
BACKDRIVE_K_GAIN = syn.BACKDRIVE_K_GAIN
COUPLING_K_MULTIPLE = syn.COUPLING_K_MULTIPLE


def _attrs(units: str, long_name: str) -> dict:
    return {"units": units, "long_name": long_name}


def engine_dataset(p: dict | None = None) -> xr.Dataset:
    """True ``engine.nc``: fuel map (vehicle-test fuel), BSFC, max and motoring torque.

    Notes
    -----
    Fuel from :func:`kitgen.engine_model.fuel_rate_g_per_s` in the map fuel,
    converted by energy, zero at and below the motoring torque:

    .. math:: \\dot m_{veh} = \\dot m_{map}\\, LHV_{map} / LHV_{veh}, \\qquad
              BSFC = 3.6\\times10^6\\, \\dot m_{veh} / (T \\omega)

    Grid: speed from 0.9 x idle (rounded down to a step, idle a node) to 1.05
    x the top mapped speed; torque from the lowest motoring torque to the
    highest full-load torque, each widened by 5 % of the span.
    """
    p = syn.P if p is None else p
    e = syn.engine_parameters(p)
    idle = float(p["idle_speed_rpm"])
    ds_n = ENGINE_SPEED_STEP_RPM
    n_lo = idle - ds_n * math.ceil((idle - 0.9 * idle) / ds_n - 1e-9)
    n_hi = ds_n * math.ceil(1.05 * max(p["map_speeds_rpm"]) / ds_n)
    speeds = np.round(np.arange(n_lo, n_hi + 0.5 * ds_n, ds_n), 6)
    tmax = np.asarray(syn.max_torque_Nm(speeds, p), dtype=float)
    tmot = np.asarray(em.motoring_torque_Nm(e, speeds), dtype=float)
    span = tmax.max() - tmot.min()
    dt = ENGINE_TORQUE_STEP_NM
    t_lo = dt * math.floor((tmot.min() - 0.05 * span) / dt)
    t_hi = dt * math.ceil((tmax.max() + 0.05 * span) / dt)
    torques = np.round(np.arange(t_lo, t_hi + 0.5 * dt, dt), 6)
    nn, tt = np.meshgrid(speeds, torques, indexing="ij")
    lhv_map = p["map_fuel"]["lhv_MJ_per_kg"]
    lhv_veh = p["vehicle_fuel"]["lhv_MJ_per_kg"]
    fuel = np.asarray(em.fuel_rate_g_per_s(e, nn, tt), dtype=float) * lhv_map / lhv_veh
    fuel = np.where(tt <= tmot[:, None], 0.0, np.maximum(fuel, 0.0))
    power_W = tt * nn * math.pi / 30.0
    with np.errstate(divide="ignore", invalid="ignore"):
        bsfc = np.where(power_W > 0, J_PER_KWH * fuel / power_W, np.nan)
    inside = (tt <= tmax[:, None]) & (nn >= min(p["map_speeds_rpm"])) & (nn <= max(p["map_speeds_rpm"]))
    b_in = np.where(inside, bsfc, np.nan)
    i = int(np.nanargmin(b_in))
    j, j_imp, _ = syn.converter_inertia_kgm2(p)
    peak_power = tmax * speeds * math.pi / 30.0
    attrs = {
        "title": f"{p['vehicle_name']}: TRUE engine tables (kitgen.truth)",
        "vehicle": syn.VEHICLE, "truth": "kitgen.synthetic engine model, evaluated directly",
        "fuel_name": p["vehicle_fuel"]["name"], "fuel_lhv_MJ_per_kg": lhv_veh,
        "map_fuel_name": p["map_fuel"]["name"], "map_fuel_lhv_MJ_per_kg": lhv_map,
        "idle_speed_rpm": idle,
        "idle_fuel_g_per_s": float(em.fuel_rate_g_per_s(e, idle, p["idle_torque_Nm"])) * lhv_map / lhv_veh,
        "inertia_kgm2": p["total_inertia_kgm2"] - j_imp, "inertia_total_kgm2": p["total_inertia_kgm2"],
        "displacement_L": p["displacement_L"], "full_load_throttle_pct": p["full_load_throttle_pct"],
        "peak_torque_Nm": float(tmax.max()), "peak_torque_speed_rpm": float(speeds[tmax.argmax()]),
        "peak_power_kW": float(peak_power.max() / 1000.0), "peak_power_speed_rpm": float(speeds[peak_power.argmax()]),
        "min_bsfc_g_per_kWh": float(b_in.flat[i]),
        "min_bsfc_map_fuel_g_per_kWh": float(b_in.flat[i]) * lhv_veh / lhv_map,
        "min_bsfc_speed_rpm": float(nn.flat[i]), "min_bsfc_torque_Nm": float(tt.flat[i]),
        "peak_efficiency": float(3600.0 / (b_in.flat[i] * lhv_veh)),
    }
    return xr.Dataset(
        {
            "fuel_g_per_s": (("speed_rpm", "torque_Nm"), fuel, _attrs("g/s", "fuel flow, vehicle-test fuel")),
            "bsfc_g_per_kWh": (("speed_rpm", "torque_Nm"), bsfc, _attrs("g/kWh", "brake specific fuel consumption")),
            "max_torque_Nm": ("speed_rpm", tmax, _attrs("Nm", "maximum brake torque")),
            "motoring_torque_Nm": ("speed_rpm", tmot, _attrs("Nm", "non-firing (motoring) torque")),
        },
        coords={"speed_rpm": ("speed_rpm", speeds, _attrs("rpm", "engine speed")),
                "torque_Nm": ("torque_Nm", torques, _attrs("Nm", "engine brake torque"))},
        attrs=attrs,
    )


def _pressure_grid(p) -> np.ndarray:
    lo = math.floor(p["line_pressure_min_bar"])
    hi = math.ceil(max(p["line_pressure_max_bar"], max(p["line_pressures_bar"])))
    return np.arange(float(lo), hi + 0.5, 1.0)


def transmission_dataset(p: dict | None = None) -> xr.Dataset:
    """True ``transmission.nc``: gear efficiency, spin loss (pump included) and pump loss.

    Notes
    -----
    Same convention as :mod:`pipeline.derive.transmission`, for input torque > 0:

    .. math:: T_{out} = (T_{in} - T_{spin}(g, \\vartheta, p, N))\\,\\eta_g(g, \\vartheta)\\, i_g i_{fd}

    The truth's gear efficiency does not depend on speed or torque (mesh loss
    proportional to torque), so each gear's table is constant at a temperature.
    """
    p = syn.P if p is None else p
    n_g = len(p["gear_ratios"])
    gears = np.arange(1, n_g + 1)
    temps = np.asarray(sorted(p["oil_temps_C"]), dtype=float)
    speeds = np.arange(0.0, TRANS_SPEED_MAX_RPM + 0.5, TRANS_SPEED_STEP_RPM)
    torques = np.arange(0.0, TRANS_TORQUE_MAX_NM + 0.5, TRANS_TORQUE_STEP_NM)
    press = _pressure_grid(p)
    g4, th4 = np.meshgrid(gears, temps, indexing="ij")
    eta = np.asarray(syn.gear_efficiency_truth(g4, th4, p), dtype=float)
    eff = np.broadcast_to(eta[:, :, None, None], (n_g, temps.size, speeds.size, torques.size)).copy()
    gg, tt, pp, nn = np.meshgrid(gears, temps, press, speeds, indexing="ij")
    spin = np.asarray(syn.spin_loss_truth_Nm(gg, tt, pp, nn, p), dtype=float)
    t3, p3, n3 = np.meshgrid(temps, press, speeds, indexing="ij")
    pump = np.asarray(syn.pump_loss_truth_Nm(t3, p3, n3, p), dtype=float)
    ds = xr.Dataset(
        {
            "gear_efficiency": (("gear", "oil_temp_C", "input_speed_rpm", "input_torque_Nm"), eff,
                                _attrs("1", "gear efficiency (after the spin loss)")),
            "spin_loss_Nm": (("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm"), spin,
                             _attrs("Nm", "spin loss at the input, pump included")),
            "pump_loss_Nm": (("oil_temp_C", "line_pressure_bar", "input_speed_rpm"), pump,
                             _attrs("Nm", "oil pump loss at the input (part of spin_loss_Nm)")),
            "gear_efficiency_extrapolated": (("gear", "oil_temp_C", "input_speed_rpm", "input_torque_Nm"),
                                             np.zeros(eff.shape, dtype=np.int8),
                                             _attrs("1", "0: the truth is known everywhere")),
        },
        coords={
            "gear": ("gear", gears, _attrs("1", "forward gear, 1 = first")),
            "gear_ratio": ("gear", np.asarray(p["gear_ratios"], dtype=float), _attrs("1", "gear ratio")),
            "oil_temp_C": ("oil_temp_C", temps, _attrs("degC", "oil temperature")),
            "input_speed_rpm": ("input_speed_rpm", speeds, _attrs("rpm", "transmission input speed")),
            "input_torque_Nm": ("input_torque_Nm", torques, _attrs("Nm", "transmission input torque")),
            "line_pressure_bar": ("line_pressure_bar", press, _attrs("bar", "line pressure")),
        },
        attrs={"final_drive_ratio": float(p["final_drive_ratio"]), "truth": "kitgen.synthetic driveline model",
               "convention": "for input torque > 0: output_torque = (input_torque - spin_loss_Nm) * "
                             "gear_efficiency * gear_ratio * final_drive_ratio; output at the half-shafts; "
                             "pump_loss_Nm is part of spin_loss_Nm"},
    )
    return ds


def converter_dataset(p: dict | None = None) -> xr.Dataset:
    """True ``torque_converter.nc`` on the speed-ratio axis 0..2.

    Notes
    -----
    Drive, up to the highest tested speed ratio :math:`SR_t`:
    :math:`K = K_0/\\sqrt{1 - SR^m}`, torque ratio from
    :func:`kitgen.driveline_model.torque_ratio`. Above it (no data, the
    pipeline's convention): capacity :math:`1/K^2` linear to
    :math:`K(1) = 7.5\\,K(SR_t)`; back-drive :math:`K(1+x) = 1.7\\,K(1-x)`,
    torque ratio 0.98.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (back-drive rule, coupling K).
    """
    p = syn.P if p is None else p
    n_steps = int(round(1.0 / SPEED_RATIO_STEP))
    grid = np.round(np.arange(2 * n_steps + 1) / n_steps, 12)
    drive = grid[: n_steps + 1]
    sr_top = float(max(p["tc_speed_ratios"]))
    k_top = float(syn.k_factor_truth(sr_top, p))
    k_coupling = COUPLING_K_MULTIPLE * k_top
    k = np.empty(grid.size)
    tr = np.empty(grid.size)
    known = drive <= sr_top
    k[: n_steps + 1][known] = syn.k_factor_truth(drive[known], p)
    tr[: n_steps + 1][known] = syn.torque_ratio_truth(drive[known], p)
    gap = ~known
    cap = np.interp(drive[gap], [sr_top, 1.0], [1.0 / k_top**2, 1.0 / k_coupling**2])
    k[: n_steps + 1][gap] = 1.0 / np.sqrt(cap)
    k[n_steps] = k_coupling
    tr[: n_steps + 1][gap] = syn.torque_ratio_truth(np.minimum(drive[gap], sr_top), p)
    k[n_steps + 1:] = BACKDRIVE_K_GAIN * k[: n_steps][::-1]
    tr[n_steps + 1:] = BACKDRIVE_TORQUE_RATIO
    stall = float(k[0])
    tested = np.zeros(grid.size, dtype=np.int8)
    tested[: n_steps + 1][(drive >= min(p["tc_speed_ratios"])) & known] = 1
    return xr.Dataset(
        {
            "k_factor_norm": ("speed_ratio", k / stall, _attrs("1", "K factor / K factor at stall")),
            "torque_ratio": ("speed_ratio", tr, _attrs("1", "turbine torque / impeller torque")),
            "k_factor": ("speed_ratio", k, _attrs("rpm/sqrt(Nm)", "impeller speed / sqrt(impeller torque)")),
            "tested": ("speed_ratio", tested, _attrs("1", "1 inside the kit's tested speed-ratio range")),
        },
        coords={"speed_ratio": ("speed_ratio", grid,
                                _attrs("1", "turbine speed / impeller speed (<= 1 drive, > 1 back-drive)"))},
        attrs={"stall_k_factor": stall, "stall_k_factor_units": "rpm/sqrt(Nm)",
               "backdrive_torque_ratio": BACKDRIVE_TORQUE_RATIO, "backdrive_k_gain": BACKDRIVE_K_GAIN,
               "coupling_k_multiple": COUPLING_K_MULTIPLE, "truth": "kitgen.synthetic converter model",
               "tested_speed_ratio_min": float(min(p["tc_speed_ratios"])), "tested_speed_ratio_max": sr_top},
    )


def line_pressure_knots(gear: int, p: dict | None = None, torque_range_Nm=(-150.0, 400.0)):
    """Breakpoints that reproduce the true line-pressure law exactly over a torque range.

    Parameters
    ----------
    gear : int
        1-based.
    p : dict, optional
        Parameter table (default :data:`kitgen.synthetic.P`).
    torque_range_Nm : (float, float)
        Ends of the curve [Nm]; the stored curve is constant beyond them.

    Returns
    -------
    torque_Nm, pressure_bar : list of float

    Notes
    -----
    The law :math:`p = \\mathrm{clip}(p_0 + k T, p_{min}, p_{max})` is
    piecewise linear with kinks where it meets the floor or the ceiling, so
    knots at the range ends and at the kinks inside it are exact.
    """
    p = syn.P if p is None else p
    base = p["line_pressure_base_bar"][gear - 1]
    slope = p["line_pressure_slope_bar_per_Nm"][gear - 1]
    lo, hi = torque_range_Nm
    knots = {float(lo), float(hi)}
    for bound in (p["line_pressure_min_bar"], p["line_pressure_max_bar"]):
        t = (bound - base) / slope
        if lo < t < hi:
            knots.add(float(t))
    x = np.array(sorted(knots))
    y = np.asarray(syn.line_pressure_truth_bar(gear, x, p), dtype=float)
    return x.tolist(), y.tolist()


def vehicle_json(p: dict | None = None) -> dict:
    """True ``vehicle.json``: radius, inertias, road load, line pressure, shifts, accessories, meter."""
    p = syn.P if p is None else p
    n_g = len(p["gear_ratios"])
    a, b, c, _ = syn.road_load_SI(p)
    da, db = p["road_load_offset_A_N"], p["road_load_offset_B_N_per_mps"]
    j, j_imp, j_tur = syn.converter_inertia_kgm2(p)
    lp = {}
    for g in range(1, n_g + 1):
        x, y = line_pressure_knots(g, p)
        lp[str(g)] = {"engine_torque_Nm": x, "line_pressure_bar": y}
    lp["brake_at_stop_bar"] = float(p["line_pressure_stop_bar"])
    pedal = np.arange(0.0, 100.5, 1.0)  # the schedule is smooth in pedal: a fine table
    shift = {"up": {}, "down": {}}
    for g in range(1, n_g):
        shift["up"][str(g)] = {"pedal_pct": pedal.tolist(),
                               "vehicle_speed_mph": np.asarray(syn.shift_speed_mph("up", g, pedal, p)).tolist()}
    for g in range(2, n_g + 1):
        shift["down"][str(g)] = {"pedal_pct": pedal.tolist(),
                                 "vehicle_speed_mph": np.asarray(syn.shift_speed_mph("down", g, pedal, p)).tolist()}
    el = float(p["electrical_load_W"])
    return {
        "rolling_radius_m": syn.rolling_radius_m(p),
        "inertia": {"total_kgm2": p["total_inertia_kgm2"], "engine_kgm2": p["total_inertia_kgm2"] - j_imp,
                    "tc_total_kgm2": j, "tc_impeller_kgm2": j_imp, "tc_turbine_kgm2": j_tur},
        "fuel_meter_ratio": float(p["fuel_meter_ratio"]),
        "road_load": {p["test_weight_name"]: {"etw_lb": float(p["etw_lb"]), "target_N": [a, b, c],
                                              "offset_N": [da, db, 0.0], "adjusted_N": [a - da, b - db, c]}},
        "line_pressure": lp,
        "shift_table": shift,
        "accessories": {"electrical_W": el, "alternator_efficiency": float(p["alternator_efficiency"]),
                        "mechanical_W": float(p["mechanical_accessory_W"]),
                        "engine_load_W": el / p["alternator_efficiency"] + p["mechanical_accessory_W"]},
    }


def write_truth(folder: str | Path, p: dict | None = None, *, variant: str | None = None) -> list[Path]:
    """Write the four true model inputs into ``folder``, each with its provenance record.

    ``p`` is the parameter table (default: that of ``variant``, one of
    :data:`kitgen.synthetic.VARIANTS`, or synth8's).

    Returns
    -------
    list of Path
        ``engine.nc``, ``transmission.nc``, ``torque_converter.nc``, ``vehicle.json``.
    """
    folder = Path(folder)
    p = syn.variant(variant) if p is None and variant is not None else p
    items = (("engine.nc", engine_dataset), ("transmission.nc", transmission_dataset),
             ("torque_converter.nc", converter_dataset))
    written = []
    for name, fn in items:
        path = folder / name
        write_netcdf(path, fn(p))
        written.append(path)
    path = folder / "vehicle.json"
    write_json(path, vehicle_json(p))
    written.append(path)
    pp = syn.P if p is None else p
    sr_top = float(max(pp["tc_speed_ratios"]))
    events = {"torque_converter.nc": [
        Event("added", f"speed ratio above {sr_top:g} to 1 (coupling)",
              f"no kit data there: capacity linear to K(1) = {COUPLING_K_MULTIPLE:g} x K({sr_top:g}), the "
              "pipeline's convention, so a comparison measures the derivation only", {}),
        Event("added", "speed ratio above 1 (back-drive)",
              f"no kit data there: K mirrored about SR 1 x {BACKDRIVE_K_GAIN:g}, torque ratio "
              f"{BACKDRIVE_TORQUE_RATIO:g} (the pipeline's convention)", {}),
    ]}
    for path, fn in zip(written, [f for _, f in items] + [vehicle_json]):
        write_provenance(path, rule="kitgen.truth", function=f"kitgen.truth.{fn.__name__}",
                         inputs={"generator": GENERATOR},
                         params={"vehicle": syn.VEHICLE, **({"variant": variant} if variant else {})},
                         events=events.get(path.name, ()),
                         sources={"all": "synthetic: kitgen/synthetic.py PARAMETERS (the truth itself)"})
    return written


def main(argv: list[str] | None = None) -> int:
    """``python -m kitgen.truth OUT``: write the synth8 truth into OUT."""
    parser = argparse.ArgumentParser(prog="python -m kitgen.truth",
                                     description="Write the synth8 kit's true model inputs (derived-file format).")
    parser.add_argument("out", type=Path, help="folder to write engine.nc, transmission.nc, "
                                               "torque_converter.nc and vehicle.json into")
    parser.add_argument("--variant", choices=[*syn.VARIANTS, *syn.ENGINE_VARIANTS], default=None,
                        help="the truth of one of kitgen.synthetic.VARIANTS or ENGINE_VARIANTS "
                             "(default: synth8 itself)")
    args = parser.parse_args(argv)
    for path in write_truth(args.out, variant=args.variant):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
