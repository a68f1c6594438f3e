"""Measured speed traces as the simulator's targets: ``derived/<vehicle>/targets.csv``.

A kit may hold measured runs, ``traces/<test_id>.csv``. The pipeline ties
each test id to its test weight and cycle (``fuel_meter.csv`` or
``accessory_load.csv`` list ``test_id, test_weight, cycle``), takes the first
test id (sorted) of each pair, and resamples its speed onto a uniform step.
The simulator follows these targets instead of the schedule when its
``simulation.target_speed`` is ``measured_if_present``.

``targets.csv`` holds one row per target sample: ``test_weight, cycle,
test_id, step_s, time_s, speed_mps`` (floats written to round-trip exactly);
a kit without traces gets the header only.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import KitError
from pipeline.kit.schema import Kit
from pipeline.units import MPH_TO_MPS

COLUMNS = ("test_weight", "cycle", "test_id", "step_s", "time_s", "speed_mps")


def trace_target(time_s, speed_mph, file="trace") -> tuple[float, np.ndarray]:
    """A measured speed trace as a uniformly stepped target [m/s].

    The trace is resampled linearly onto ``0, Δ, 2Δ, ...`` up to its last
    time, ``Δ`` its median step (a trace starting after 0 s is held at its
    first speed before); negative speeds read as 0.

    Returns
    -------
    step_s : float
        Target step [s].
    speed_mps : ndarray
        Target speeds [m/s].
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(speed_mph, dtype=float)
    ok = np.isfinite(t) & np.isfinite(v)
    t, v = t[ok], v[ok]
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise KitError(file, "at least two rows with strictly increasing time_s", column="time_s")
    step = float(np.median(np.diff(t)))
    grid = np.arange(0.0, t[-1] + 0.5 * step, step)
    return step, np.interp(grid, t, np.maximum(v, 0.0)) * MPH_TO_MPS


def kit_trace_targets(kit: Kit) -> tuple[dict[tuple[str, str], tuple[str, float, np.ndarray]], list[str]]:
    """Measured traces of a kit, by (test weight, cycle): the first test id (sorted) of each.

    Returns
    -------
    targets : dict
        ``(test_weight, cycle) -> (test_id, step_s, speed_mps)``.
    unmatched : list of str
        Test ids with a trace but no test weight and cycle.
    """
    from pipeline.kit.readers import read, read_trace

    files = kit.trace_files()
    if not files:
        return {}, []
    ids: dict[str, tuple[str, str]] = {}
    for kind in ("fuel_meter", "accessory_load"):
        if kit.has(kind):
            df, _ = read(kit, kind)
            for tid, tw, cyc in zip(df["test_id"], df["test_weight"], df["cycle"]):
                ids.setdefault(str(tid), (str(tw), str(cyc)))
    targets: dict[tuple[str, str], tuple[str, float, np.ndarray]] = {}
    unmatched = []
    for tid in sorted(files):
        if tid not in ids:
            unmatched.append(tid)
            continue
        if ids[tid] in targets:
            continue
        df, _ = read_trace(kit, tid)
        step, v = trace_target(df["time_s"], df["vehicle_speed_mph"], files[tid])
        targets[ids[tid]] = (tid, step, v)
    return targets, unmatched


def targets_table(targets) -> pd.DataFrame:
    """The long table of ``targets.csv`` from :func:`kit_trace_targets`' targets."""
    parts = []
    for (tw, cyc), (tid, step, v) in sorted(targets.items()):
        n = len(v)
        parts.append(pd.DataFrame({"test_weight": [tw] * n, "cycle": [cyc] * n, "test_id": [tid] * n,
                                   "step_s": np.full(n, step), "time_s": np.arange(n) * step, "speed_mps": v}))
    if not parts:
        return pd.DataFrame({c: pd.Series(dtype=object if c in COLUMNS[:3] else float) for c in COLUMNS})
    return pd.concat(parts, ignore_index=True)[list(COLUMNS)]


def targets_csv(table: pd.DataFrame) -> str:
    """CSV text of the targets table; floats in shortest round-trip form (same values, same bytes)."""
    return table.to_csv(index=False, lineterminator="\n")
