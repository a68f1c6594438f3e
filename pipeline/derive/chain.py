"""The derivation chain, once: one adapter per derived piece, kit and settings in, the piece out.

Each adapter takes the kit (for its ``vehicle.yaml`` scalars), the kit files
it derives from as the readers give them (``pipeline.kit.readers.read``) and the
rule's settings (the validated workflow block, ``pipeline.workflow.config``),
and returns the piece with what its provenance record lists. The rule scripts
(``workflow/scripts/``) call them on the kit's files and write the pieces with
their records; the uncertainty step (:func:`pipeline.uncertainty.resampling.derive_set`)
calls the same adapters on resampled files. Nothing else builds the chain, so
a change to a derivation is made here once and reaches both.

The adapters do not apply the plausibility bounds of derived numbers
(``pipeline.kit.plausibility.check_*``): the rule scripts do, on the nominal
pieces; a resampled replicate is not a kit to accept or refuse.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd
import xarray as xr

from pipeline.derive.engine_map import build as em
from pipeline.derive import inertia as inertia_mod
from pipeline.derive.accessories import accessory_part
from pipeline.derive.fuel_meter import fuel_meter_part
from pipeline.derive.line_pressure import line_pressure_fit
from pipeline.derive.road_load import coast_engine_torque, coast_spin_force, road_load_part
from pipeline.derive.torque_converter import converter_table
from pipeline.derive.transmission import transmission_tables


def inertia_piece(kit, spindown: pd.DataFrame, end_speed_rpm: float, file: str = ""):
    """``parts/inertia.json``: the spin-down inertia fit and the converter estimate, split engine / converter.

    Parameters
    ----------
    kit : pipeline.kit.schema.Kit
    spindown : pandas.DataFrame
        ``engine_spindown`` as read (``time_s``, ``speed_rpm``, ``torque_Nm``).
    end_speed_rpm : float
        Lowest speed the fit matches [rpm] (the engine block's ``spindown_end_speed_rpm``).
    file : str
        The raw file, for messages.

    Returns
    -------
    part : dict
        ``{"inertia": entries}`` (:func:`pipeline.derive.inertia.inertia_entries`).
    fit : pipeline.derive.inertia.SpindownFit
    tc_total_kgm2 : float
        The converter's estimated inertia [kg m²], ``J = k m r²``.
    """
    fit = inertia_mod.fit_spindown_inertia(spindown["time_s"], spindown["speed_rpm"], spindown["torque_Nm"],
                                           end_speed_rpm, *([file] if file else []))
    tc = kit.config.torque_converter
    tc_total = inertia_mod.converter_inertia_kgm2(tc.mass_kg.value, tc.diameter_m.value, tc.inertia_k.value)
    entries = inertia_mod.inertia_entries(fit.inertia_kgm2, tc_total, tc.impeller_share.value)
    return {"inertia": entries}, fit, tc_total


def fuel_meter_piece(fuel_meter: pd.DataFrame, file: str = "") -> dict:
    """``parts/fuel_meter.json``: the meter / bag fuel ratio (:func:`pipeline.derive.fuel_meter.fuel_meter_part`)."""
    return fuel_meter_part(fuel_meter, **({"file": file} if file else {}))


def fuel_meter_ratio(kit, parts: Mapping[str, Any]) -> float | None:
    """The meter/bag ratio the engine map needs: only when the kit's idle fuel came from the car's fuel meter."""
    if kit.config.engine.idle_fuel_g_per_s.instrument != "fuel_meter":
        return None
    return float(parts["fuel_meter"]["fuel_meter_ratio"])


def engine_piece(kit, engine_map: pd.DataFrame, wot_dyno: pd.DataFrame, inertia: Mapping, grid: Mapping,
                 ratio: float | None, file: str = "", wot_file: str = ""):
    """``engine.nc``: :func:`pipeline.derive.engine_map.build.kit_engine_map` (the gridded map, torque curves, idle point).

    Parameters
    ----------
    kit : pipeline.kit.schema.Kit
    engine_map, wot_dyno : pandas.DataFrame
        The kit's files as read.
    inertia : mapping
        ``parts/inertia.json``'s ``inertia`` entries.
    grid : mapping
        The engine block's gridding settings as the rule passes them (``EngineConfig.grid_params()``), made
        the method's record here (:class:`pipeline.derive.engine_map.build.GridSettings`).
    ratio : float or None
        The meter/bag fuel ratio (:func:`fuel_meter_ratio`).
    file, wot_file : str
        The raw files, for messages and events.

    Returns
    -------
    result, keys, idle_map_g_per_s
        As :func:`pipeline.derive.engine_map.build.kit_engine_map`.
    """
    kw = {"file": file, "wot_file": wot_file} if file else {}
    return em.kit_engine_map(kit, engine_map, wot_dyno, inertia=inertia, grid=em.GridSettings(**grid),
                             fuel_meter_ratio=ratio, **kw)


def transmission_piece(kit, efficiency: pd.DataFrame, spin_loss: pd.DataFrame, line_pressure: pd.DataFrame,
                       tables: Mapping, eff_file: str = "", spin_file: str = ""):
    """``transmission.nc``: :func:`pipeline.derive.transmission.transmission_tables` over the logged pressure range.

    Parameters
    ----------
    kit : pipeline.kit.schema.Kit
    efficiency, spin_loss, line_pressure : pandas.DataFrame
        The kit's ``trans_efficiency``, ``trans_spin_loss`` and ``line_pressure`` as read.
    tables : mapping
        The driveline block's table settings (``DrivelineConfig.transmission_params()``).
    eff_file, spin_file : str
        The raw files, for messages and events.

    Returns
    -------
    ds : xarray.Dataset
    points : pandas.DataFrame
        The measured gear efficiencies (for the figure).
    events : list of Event
    pressure_range_bar : tuple of float
        The line pressure the car logged [bar], min and max.
    """
    p_range = (float(line_pressure["line_pressure_bar"].min()), float(line_pressure["line_pressure_bar"].max()))
    tr = kit.config.transmission
    kw = {"eff_file": eff_file, "spin_file": spin_file} if eff_file else {}
    ds, points, events = transmission_tables(efficiency, spin_loss, tr.gear_ratios.value, tr.final_drive_ratio.value,
                                             pressure_range_bar=p_range, **kw, **dict(tables))
    ds.attrs["line_pressure_range_logged_bar"] = f"{p_range[0]:g} to {p_range[1]:g}"
    return ds, points, events, p_range


def converter_settings(kit, converter: Mapping) -> dict:
    """The converter table's parameters: the workflow's method settings and the car's own converter constants."""
    tc = kit.config.torque_converter
    return {**converter, "backdrive_torque_ratio": tc.backdrive_torque_ratio.value,
            "backdrive_k_gain": tc.backdrive_k_gain.value, "coupling_k_multiple": tc.coupling_k_multiple.value}


def converter_piece(kit, sweep: pd.DataFrame, converter: Mapping, file: str = ""):
    """``torque_converter.nc``: :func:`pipeline.derive.torque_converter.converter_table`.

    Returns
    -------
    ds : xarray.Dataset
    events : list of Event
    params : dict
        The parameters used (:func:`converter_settings`), for the record.
    """
    params = converter_settings(kit, converter)
    ds, events = converter_table(sweep, **({"file": file} if file else {}), **params)
    return ds, events, params


def line_pressure_piece(kit, log: pd.DataFrame, breakpoints: int, file: str = ""):
    """``parts/line_pressure.json``: :func:`pipeline.derive.line_pressure.line_pressure_fit` per gear.

    Returns ``(part, events)``.
    """
    return line_pressure_fit(log, kit.config.transmission.n_gears, n_breakpoints=breakpoints,
                             **({"file": file} if file else {}))


def accessories_piece(kit, logs: pd.DataFrame, file: str = ""):
    """``parts/accessories.json``: :func:`pipeline.derive.accessories.accessory_part` at the declared test weight.

    Returns ``(part, per_test)``.
    """
    acc = kit.config.accessories
    return accessory_part(logs, acc.electrical_load_from.value, acc.alternator_efficiency.value,
                          acc.mechanical_W.value, **({"file": file} if file else {}))


def road_load_piece(kit, coastdown: pd.DataFrame, transmission: xr.Dataset, line_pressure: Mapping,
                    rolling_radius_m: float, engine_nc: str | Path, settings: Mapping, file: str = ""):
    """``parts/road_load.json``: the dyno-set offsets from the coastdown in drive against the model's own drag.

    Parameters
    ----------
    kit : pipeline.kit.schema.Kit
    coastdown : pandas.DataFrame
        ``coastdown_drive`` as read.
    transmission : xarray.Dataset
        ``transmission.nc``.
    line_pressure : mapping
        ``parts/line_pressure.json``'s ``line_pressure`` fit.
    rolling_radius_m : float
        [m].
    engine_nc : path
        ``engine.nc`` (its motoring torque drives the coast unless a torque is set).
    settings : mapping
        ``coast_engine_torque_Nm`` (``None``: the motoring curve). The oil temperature and the dynamic mass
        factor are the kit's ``simulation:`` values (``oil_temp_C``, ``dynamic_mass_factor``), the simulator's
        own, so the coastdown is fitted with the drag and mass the simulator will run.
    file : str
        The raw file, for messages and events.

    Returns
    -------
    part, fits, events, force, pressures
        As :func:`pipeline.derive.road_load.road_load_part`, with the coast spin force and the line pressures
        at the speed nodes of :func:`pipeline.derive.road_load.coast_spin_force`.
    """
    tr, sim = kit.config.transmission, kit.config.simulation
    coast_torque = coast_engine_torque(engine_nc, settings["coast_engine_torque_Nm"])
    force, pressures = coast_spin_force(transmission, line_pressure, tr.gear_ratios.value, tr.final_drive_ratio.value,
                                        rolling_radius_m, oil_temp_C=sim.oil_temp_C, engine_torque_Nm=coast_torque)
    weights = {n: (w.etw_lb.value, w.road_load_SI()) for n, w in kit.config.test_weights.items()}
    part, fits, events = road_load_part(coastdown, weights, force, mass_factor=sim.dynamic_mass_factor,
                                        **({"file": file} if file else {}))
    return part, fits, events, force, pressures
