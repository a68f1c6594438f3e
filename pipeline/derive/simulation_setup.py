"""The simulator's view of a kit: ``derived/<vehicle>/simulation.json``.

The simulator (``simulate/``) reads only ``derived/``; what it needs from
``vehicle.yaml`` is written here once, as plain values:

* ``gear_ratios``, ``final_drive_ratio`` [-];
* ``fuel``: the vehicle-test fuel's ``density_kg_per_L``, ``lhv_MJ_per_kg``,
  ``carbon_weight_fraction``;
* ``test_weights``: a list of ``{"name", "etw_lb", "cycles"}`` in the kit's order;
* ``cycles``: a list of ``{"name", "phases_s", "segment_phases", "schedule"}``
  in the kit's order, ``schedule`` the file a kit's own cycle is read from
  (``cycles/<name>.csv`` beside this file) or ``null`` for an EPA schedule
  (``derived/cycles/<name>.csv``);

(lists, not mappings, because the JSON writer sorts keys and the order of the
kit's test weights is the order of the results' rows).
* ``simulation``: the kit's ``simulation:`` block as written (bare values or
  ``{value, source}``), which the simulator validates with its own model,
  :class:`simulate.params.SimulationParameters` (the defaults live there).

Engine idle speed and inertia are not here: they reach the simulator only
through ``engine.nc`` (attributes ``idle_speed_rpm``, ``inertia_kgm2``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from pipeline.errors import KitError
from pipeline.kit.schema import STANDARD_CYCLES, Kit


def simulation_block(yaml_path: str | Path) -> dict[str, Any]:
    """The ``simulation:`` block of ``vehicle.yaml`` as written (``{}`` when absent)."""
    with open(yaml_path, encoding="utf-8") as f:
        data = yaml.safe_load(f) or {}
    block = data.get("simulation") or {}
    if not isinstance(block, dict):
        raise KitError(yaml_path, "simulation: a mapping", column="simulation", found=block)
    return block


def simulation_setup(kit: Kit) -> dict[str, Any]:
    """The content of ``simulation.json`` for a loaded (validated) kit.

    Returns
    -------
    dict
        See the module docstring; JSON-ready (floats, lists, strings, null).
    """
    cfg = kit.config
    fuel = cfg.fuels["vehicle"]
    cycles = []
    for name, c in cfg.cycles.items():
        own = kit.cycle_file(name) is not None or name not in STANDARD_CYCLES
        cycles.append({
            "name": name,
            "phases_s": [float(b) for b in c.phases_s.value],
            "segment_phases": [int(s) for s in c.segment_phases],
            "schedule": f"cycles/{name}.csv" if own else None,
        })
    return {
        "vehicle": kit.vehicle,
        "gear_ratios": [float(g) for g in cfg.transmission.gear_ratios.value],
        "final_drive_ratio": float(cfg.transmission.final_drive_ratio.value),
        "fuel": {
            "name": fuel.name,
            "density_kg_per_L": float(fuel.density_kg_per_L.value),
            "lhv_MJ_per_kg": float(fuel.lhv_MJ_per_kg.value),
            "carbon_weight_fraction": float(fuel.carbon_weight_fraction.value),
        },
        "test_weights": [{"name": name, "etw_lb": float(tw.etw_lb.value), "cycles": list(tw.cycles.value)}
                         for name, tw in cfg.test_weights.items()],
        "cycles": cycles,
        "simulation": simulation_block(kit.yaml_path),
    }


def setup_sources(kit: Kit) -> dict[str, str | None]:
    """Source strings of the values in ``simulation.json``, for its provenance record."""
    cfg = kit.config
    fuel = cfg.fuels["vehicle"]
    out = {
        "transmission.gear_ratios": cfg.transmission.gear_ratios.source,
        "transmission.final_drive_ratio": cfg.transmission.final_drive_ratio.source,
        "fuels.vehicle.density_kg_per_L": fuel.density_kg_per_L.source,
        "fuels.vehicle.lhv_MJ_per_kg": fuel.lhv_MJ_per_kg.source,
        "fuels.vehicle.carbon_weight_fraction": fuel.carbon_weight_fraction.source,
    }
    for name, tw in cfg.test_weights.items():
        out[f"test_weights.{name}.etw_lb"] = tw.etw_lb.source
    for name, c in cfg.cycles.items():
        out[f"cycles.{name}.phases_s"] = c.phases_s.source
    sim = cfg.simulation
    if hasattr(sim, "sources"):
        out.update({f"simulation.{k}": v for k, v in sim.sources().items()})
    return out
