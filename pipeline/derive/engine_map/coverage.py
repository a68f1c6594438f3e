"""Where the stand measured: the region of the fuel map that interpolates between measured points.

Delaunay interpolation through the measured firing points (``engine_map.csv``'s
map and full-load rows that were kept, and the idle point) covers exactly their
convex hull. Outside it, the grid's fuel comes from what the method adds: the
motoring curve at zero fuel, the loose surface's edge estimates and the fuel
extrapolated along a re-measured max-torque curve. The cycles' share of fuel
burnt outside the hull is how much of a run rests on those estimates.

On synthetic kits whose truth is known (``docs/engine.md``, "The test plan sets
the bias"), a test plan with no point below 1000 rpm and none under its
lowest load step left about 10 % of the cycles' fuel outside, and biased phase
mpg with every gridding method: +0.05 to +0.15 % on naturally aspirated
engines, −0.4 to −0.5 % on a turbo. Mapping the idle speed and 0 Nm at every
speed (the study's lesson) took the bias away.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

#: origins of :attr:`~pipeline.derive.engine_map.build.EngineMap.points` that were measured firing
MEASURED_ORIGINS = ("measured", "idle")


def measured_region(points: pd.DataFrame) -> dict | None:
    """The convex hull of the measured firing points, and the lowest speed the stand mapped.

    Parameters
    ----------
    points : pandas.DataFrame
        The scattered points the map was triangulated from (``speed_rpm`` [rpm], ``torque_Nm``
        [Nm], ``origin``; :attr:`~pipeline.derive.engine_map.build.EngineMap.points`).

    Returns
    -------
    dict or None
        ``hull`` (the hull's vertices, counter-clockwise, as ``[speed_rpm, torque_Nm]`` pairs) and
        ``lowest_mapped_speed_rpm`` (the lowest speed of a measured point other than the idle point);
        ``None`` when the measured points span no area (fewer than three, or all on one line): the map
        then interpolates between measurements nowhere, and ``engine.nc`` records no hull.

    Notes
    -----
    The hull is found in coordinates scaled by each axis's range (rpm and Nm differ by a factor
    of about 20), which gives the same vertices as the raw coordinates, better conditioned.
    """
    from scipy.spatial import ConvexHull, QhullError

    firing = points.loc[points["origin"].isin(MEASURED_ORIGINS), ["speed_rpm", "torque_Nm"]].to_numpy(float)
    if len(firing) < 3:
        return None
    scale = np.ptp(firing, axis=0)
    if not (scale > 0).all():
        return None
    try:
        hull = ConvexHull(firing / scale)
    except QhullError:  # every point on one line
        return None
    stand = points.loc[points["origin"] == "measured", "speed_rpm"]
    return {"hull": [[float(s), float(t)] for s, t in firing[hull.vertices]],
            "lowest_mapped_speed_rpm": float(stand.min())}


def region_attributes(region: dict | None) -> dict:
    """:func:`measured_region` as ``engine.nc`` attributes (flat: the hull as JSON text); none for ``None``."""
    if region is None:
        return {}
    return {"measured_hull_json": json.dumps(region["hull"]),
            "lowest_mapped_speed_rpm": float(region["lowest_mapped_speed_rpm"])}


def region_from_attributes(attrs) -> dict | None:
    """The region :func:`region_attributes` wrote, or ``None`` for an ``engine.nc`` without it."""
    if "measured_hull_json" not in attrs:
        return None
    return {"hull": json.loads(attrs["measured_hull_json"]),
            "lowest_mapped_speed_rpm": float(attrs["lowest_mapped_speed_rpm"])}


def inside_hull(region: dict, speed_rpm, torque_Nm) -> np.ndarray:
    """Whether each operating point lies in the hull (its edges included), as a bool array."""
    hull = np.asarray(region["hull"], float)
    scale = np.ptp(hull, axis=0)
    h = hull / scale
    x = np.column_stack([np.asarray(speed_rpm, float), np.asarray(torque_Nm, float)]) / scale
    # counter-clockwise vertices: a point is inside when it is left of (or on) every edge
    a, b = h, np.roll(h, -1, axis=0)
    cross = ((b[:, 0] - a[:, 0])[None, :] * (x[:, 1:2] - a[:, 1][None, :])
             - (b[:, 1] - a[:, 1])[None, :] * (x[:, 0:1] - a[:, 0][None, :]))
    return np.all(cross >= -1e-12, axis=1)


def fuel_outside_pct(region: dict, speed_rpm, torque_Nm, fuel_g_per_s) -> dict[str, float]:
    """The share of a run's map fuel burnt outside the measured hull [%].

    Parameters
    ----------
    region : dict
        :func:`measured_region` (or :func:`region_from_attributes`).
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        The run's samples, equally spaced in time: engine speed [rpm], brake torque [Nm] and the
        map's fuel flow [g/s] (0 while the fuel is cut).

    Returns
    -------
    dict
        ``outside_pct``: fuel outside the hull over all the run's fuel [%]; ``below_speed_pct``: the
        part of it below the lowest mapped speed (idle and loaded idle) [%]. Both 0 for a run that
        burnt no fuel.
    """
    n, t, f = (np.asarray(a, float) for a in (speed_rpm, torque_Nm, fuel_g_per_s))
    total = float(f.sum())
    if total <= 0.0:
        return {"outside_pct": 0.0, "below_speed_pct": 0.0}
    out = ~inside_hull(region, n, t)
    below = out & (n < region["lowest_mapped_speed_rpm"])
    return {"outside_pct": 100.0 * float(f[out].sum()) / total,
            "below_speed_pct": 100.0 * float(f[below].sum()) / total}
