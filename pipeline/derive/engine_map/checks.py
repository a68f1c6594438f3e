"""Checks of the raw engine map (``engine_map.csv``) and the full-load points its stand derated.

Every function takes the canonical ``engine_map.csv`` columns (index = 1-based file line, as
:func:`pipeline.kit.readers.read` gives them) and names the file, column and line of what it refuses or drops.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import Event


MAP_COLUMNS = ("speed_rpm", "torque_Nm", "fuel_g_per_s", "throttle_pct", "kind")


WOT_COLUMNS = ("engine_speed_rpm", "engine_torque_Nm")


KINDS = ("map", "full_load", "motoring")


def _line(idx) -> int | None:
    try:
        return int(idx)
    except (TypeError, ValueError):
        return None


def check_engine_map(map_df: pd.DataFrame, file: str = "engine_map.csv") -> None:
    """Check the engine-map points are usable by the gridding method.

    Parameters
    ----------
    map_df : pandas.DataFrame
        ``engine_map.csv`` with canonical columns; index = file line.
    file : str
        File name for error messages.

    Raises
    ------
    KitError
        A missing column, an unknown ``kind``, a non-finite number, a
        motoring row with fuel or non-negative torque, a firing row with
        fuel <= 0 or negative speed (naming the line).
    PipelineError
        Too few firing points for a triangulation, all firing points at one
        speed or one torque (collinear), or no motoring row.
    """
    for c in MAP_COLUMNS:
        if c not in map_df.columns:
            raise KitError(file, f"a column '{c}'", column=c, found="missing")
    if len(map_df) == 0:
        raise KitError(file, "engine-dyno points (at least one data row)", found="no rows")
    kinds = map_df["kind"].astype(str)
    bad = ~kinds.isin(KINDS)
    if bad.any():
        i = map_df.index[bad.to_numpy()][0]
        raise KitError(file, f"kind one of {', '.join(KINDS)}", column="kind", line=_line(i), found=kinds.loc[i])
    for c in ("speed_rpm", "torque_Nm", "fuel_g_per_s"):
        v = pd.to_numeric(map_df[c], errors="coerce").to_numpy(dtype=float)
        nf = ~np.isfinite(v)
        if nf.any():
            i = map_df.index[nf][0]
            raise KitError(file, "a finite number", column=c, line=_line(i), found=map_df[c].loc[i])
    speed = map_df["speed_rpm"].to_numpy(dtype=float)
    torque = map_df["torque_Nm"].to_numpy(dtype=float)
    fuel = map_df["fuel_g_per_s"].to_numpy(dtype=float)
    mot = (kinds == "motoring").to_numpy()
    firing = ~mot
    checks = [
        (speed <= 0, "speed_rpm", "speed > 0 rpm"),
        (mot & (fuel != 0), "fuel_g_per_s", "fuel 0 g/s on a motoring row (the engine is not firing)"),
        (mot & (torque >= 0), "torque_Nm", "torque < 0 Nm on a motoring row (the dyno drives the engine)"),
        (firing & (fuel <= 0), "fuel_g_per_s", "fuel > 0 g/s on a firing (map or full_load) row"),
    ]
    for mask, col, expected in checks:
        if mask.any():
            i = map_df.index[mask][0]
            raise KitError(file, expected, column=col, line=_line(i), found=map_df[col].loc[i])
    if not mot.any():
        raise PipelineError(file, "no motoring rows: the motoring-torque curve (fuel zero at or below it) needs them")
    s, t = speed[firing], torque[firing]
    if len(np.unique(np.c_[s, t], axis=0)) < 3:
        raise PipelineError(file, f"{firing.sum()} firing point(s) at fewer than 3 distinct (speed, torque): "
                                  "a triangulation needs at least 3 points not on one line")
    if np.unique(s).size < 2:
        raise PipelineError(file, f"all firing points at one speed ({s[0]:g} rpm): the map needs at least two speeds")
    if np.unique(t).size < 2:
        raise PipelineError(file, f"all firing points at one torque ({t[0]:g} Nm): the map needs at least two torques")
    # collinear in (speed, torque): the triangulation would be degenerate
    a = np.c_[s - s.mean(), t - t.mean()]
    a = a / np.maximum(np.abs(a).max(axis=0), 1e-300)
    if np.linalg.svd(a, compute_uv=False)[-1] < 1e-9 * max(1.0, math.sqrt(len(s))):
        raise PipelineError(file, "all firing points lie on one line in (speed, torque): nothing to triangulate")


def drop_derated_full_load(
    map_df: pd.DataFrame,
    full_load_throttle_pct: float,
    tolerance_pct: float,
    file: str = "engine_map.csv",
) -> tuple[pd.DataFrame, list[Event]]:
    """Remove full-load points whose throttle is below the car's full-load throttle.

    Parameters
    ----------
    map_df : pandas.DataFrame
        ``engine_map.csv`` points (canonical columns, index = file line).
    full_load_throttle_pct : float
        The throttle the car itself reaches at full load [%].
    tolerance_pct : float
        A full-load point is kept when its throttle is at least
        ``full_load_throttle_pct - tolerance_pct`` [%].
    file : str
        File name for the events.

    Returns
    -------
    kept : pandas.DataFrame
        The map without the derated full-load points.
    events : list of Event
        One ``dropped`` event per removed point, naming its line.

    Notes
    -----
    A point of kind ``full_load`` is derated when
    :math:`\\theta < \\theta_{fl} - \\Delta\\theta`.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (full-load map points with a lower throttle than in the car
    were removed).
    """
    threshold = full_load_throttle_pct - tolerance_pct
    derated = (map_df["kind"].astype(str) == "full_load") & (map_df["throttle_pct"].astype(float) < threshold)
    events = []
    for i, row in map_df.loc[derated].iterrows():
        events.append(Event(
            "dropped",
            f"{file} line {i} ({row['speed_rpm']:g} rpm, {row['torque_Nm']:g} Nm, throttle {row['throttle_pct']:g} %)",
            f"full-load point with throttle below the car's full-load throttle "
            f"{full_load_throttle_pct:g} % - {tolerance_pct:g} % tolerance: the engine had derated on the stand",
            {"line": _line(i), "speed_rpm": float(row["speed_rpm"]), "torque_Nm": float(row["torque_Nm"]),
             "fuel_g_per_s": float(row["fuel_g_per_s"]), "throttle_pct": float(row["throttle_pct"]),
             "threshold_pct": threshold},
        ))
    return map_df.loc[~derated], events
