"""How the fuel economy changes from one test weight to another, and what in the vehicle moves it.

A kit's test weights differ in two things the simulator reads: the mass (the equivalent test
weight, ``mass_kg``) and the dyno's road load (``road_load_A_N``, ``road_load_B_N_per_mps``,
``road_load_C_N_per_mps2``); nothing else of :func:`simulate.inputs.build_model` depends on the
test weight. :func:`weight_sensitivity` runs each cycle that two test weights share four ways:
the base weight, the other weight, the base with the other's mass only, and the base with the
other's road load only (the first two are the workflow's own runs where they followed the
schedule, passed in rather than simulated again). The change of each from the base splits the model's change into its
mass and road-load parts; what is left is their interaction (the engine and gearbox running at
other loads when both change). Beside it, the measured change of the same phases.

Why it is in the report: a calibration fitted at one test weight sets the level there. How the
fuel changes between weights is the physics' (mass, road load, the efficiency of the engine and
driveline at the other load), so a model that matches one weight and misses another shows it
here, phase by phase, and which of the two changes carries the model's part.

Every run follows the schedule (``target`` ``"schedule"``), also where the workflow's runs follow
a measured trace (``target_speed: measured_if_present``): the comparison is of the vehicles, not of
the traces driven.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from simulate import results
from simulate.inputs import DerivedInputs, Model, VehicleSetup, cycle_path, read_cycle
from simulate.params import SimulationParameters

#: the scalars in which two test weights of one kit differ (simulate.inputs.build_model)
MASS = ("mass_kg",)
ROAD_LOAD = ("road_load_A_N", "road_load_B_N_per_mps", "road_load_C_N_per_mps2")

COLUMNS = ("base_weight", "test_weight", "cycle", "phase", "target", "model_mpg_base", "model_mpg",
           "model_change_pct", "mass_change_pct", "road_load_change_pct", "interaction_pct",
           "measured_mpg_base", "measured_mpg", "measured_change_pct")


def with_scalars_of(base: Model, other: Model, names) -> Model:
    """``base`` with the scalars ``names`` taken from ``other`` (every table kept)."""
    return base._replace(scalars=base.scalars._replace(**{n: getattr(other.scalars, n) for n in names}))


def _change_pct(mpg, mpg_base):
    return 100.0 * (np.asarray(mpg, float) / np.asarray(mpg_base, float) - 1.0)


def _phase_mpg(model: Model, setup: VehicleSetup, tw: str, cyc: str, sched_dt: float, sched) -> pd.Series:
    run = results.simulate_run(model, sched_dt, sched, list(setup.cycles[cyc]), test_weight=tw, cycle=cyc,
                               segment_phases=setup.segment_phases.get(cyc))
    return _run_mpg(run, setup)


def _run_mpg(run: results.RunResult, setup: VehicleSetup) -> pd.Series:
    """A run's mpg by phase name."""
    table = results.phase_results(run, setup, None)
    return pd.Series(table["mpg"].to_numpy(float), index=table["phase"].astype(str).to_numpy())


def _measured_mpg(measured: pd.DataFrame | None) -> dict[tuple[str, str, str], float]:
    if measured is None:
        return {}
    return {(str(r.test_weight), str(r.cycle), str(r.phase)): float(r.mpg_avg) for r in measured.itertuples()}


def weight_sensitivity(derived: DerivedInputs, setup: VehicleSetup, params: SimulationParameters,
                       cycles: str | Path | Mapping[str, str | Path],
                       measured: pd.DataFrame | None = None,
                       runs: Sequence[results.RunResult] = ()) -> pd.DataFrame:
    """The change of every phase's mpg from the kit's first test weight to each other one.

    Parameters
    ----------
    derived, setup, params
        As :func:`simulate.results.simulate_vehicle`.
    cycles : path or mapping
        Folder of the standard schedules, or cycle name -> schedule file.
    measured : DataFrame, optional
        Canonical test results (:func:`simulate.results.read_measured`); its ``mpg_avg`` gives the
        measured change where both weights have the phase.
    runs : sequence of RunResult, optional
        Runs already simulated (:func:`simulate.results.simulate_vehicle`'s). A run of a test
        weight's own model that followed the schedule is the base or the other weight's run here
        (the same model, schedule, phases and step, so the same numbers), and is not simulated again.

    Returns
    -------
    DataFrame
        One row per other test weight, shared cycle and phase, columns :data:`COLUMNS`: mpg at the
        base (the kit's first test weight) and at the other weight, the change [%], the change with
        the other's mass alone and with its road load alone [%], the interaction (change minus the
        two) [%], and the measured mpg and change (NaN where a weight has no result). Empty (the
        columns only) for a kit with one test weight.
    """
    weights = list(setup.test_weights)
    meas = _measured_mpg(measured)
    rows = []
    if len(weights) < 2:
        return pd.DataFrame(columns=list(COLUMNS))
    # each test weight's own run on the schedule, where the caller has simulated it already
    done = {(r.test_weight, r.cycle): _run_mpg(r, setup) for r in runs if r.target == "schedule"}
    base_tw = weights[0]
    base = derived.model(setup, base_tw, params)
    base_cycles = setup.test_weights[base_tw][1]
    scheds: dict[str, tuple[float, np.ndarray]] = {}
    for tw in weights[1:]:
        other = derived.model(setup, tw, params)
        variants = {"model": other, "mass": with_scalars_of(base, other, MASS),
                    "road_load": with_scalars_of(base, other, ROAD_LOAD)}
        for cyc in (c for c in base_cycles if c in setup.test_weights[tw][1]):
            if cyc not in scheds:
                path = Path(cycles[cyc]) if isinstance(cycles, Mapping) else cycle_path(setup, cyc, cycles)
                scheds[cyc] = read_cycle(path)
            sdt, sched = scheds[cyc]
            mpg0 = done.get((base_tw, cyc))
            mpg0 = _phase_mpg(base, setup, base_tw, cyc, sdt, sched) if mpg0 is None else mpg0
            mpg = {k: done[tw, cyc] if k == "model" and (tw, cyc) in done else _phase_mpg(m, setup, tw, cyc, sdt, sched)
                   for k, m in variants.items()}
            for ph in mpg0.index:
                change = {k: float(_change_pct(v[ph], mpg0[ph])) for k, v in mpg.items()}
                m0, m1 = meas.get((base_tw, cyc, ph), np.nan), meas.get((tw, cyc, ph), np.nan)
                rows.append({
                    "base_weight": base_tw, "test_weight": tw, "cycle": cyc, "phase": ph, "target": "schedule",
                    "model_mpg_base": float(mpg0[ph]), "model_mpg": float(mpg["model"][ph]),
                    "model_change_pct": change["model"], "mass_change_pct": change["mass"],
                    "road_load_change_pct": change["road_load"],
                    "interaction_pct": change["model"] - change["mass"] - change["road_load"],
                    "measured_mpg_base": m0, "measured_mpg": m1, "measured_change_pct": float(_change_pct(m1, m0)),
                })
    return pd.DataFrame(rows, columns=list(COLUMNS))
