"""Engine inputs: the gridded fuel map, the max-torque and motoring curves.

From the engine-dyno steady-state points (``engine_map.csv``), the chassis-dyno
full-pedal points (``wot_dyno.csv``) and the idle fuel rate of
``vehicle.yaml``, build the regular (speed, torque) tables the simulator looks
up bilinearly: fuel flow in the vehicle-test fuel, BSFC, and the max-torque and
motoring curves on the same speed axis.

The method is the study's (see ``docs/engine.md``):

1. full-load map points whose throttle is below the car's own full-load
   throttle are dropped (the engine had derated on the stand); the max-torque
   curve comes from the chassis-dyno full-pedal points where they exist and
   from the remaining full-load points elsewhere; fuel along the new curve is
   extrapolated from the remaining points;
2. the idle fuel rate is added at idle speed, on the bag basis and in the map
   fuel;
3. a loose, smooth surface through the measured points estimates fuel at the
   edges of a grid that reaches a little beyond every measured point;
4. the measured points (firing, idle, new max torque, and the motoring points
   at zero fuel) plus those edge estimates are interpolated exactly by
   Delaunay (piecewise-linear on triangles) onto the grid; fuel is zero at or
   below the motoring torque;
5. the grid is converted by energy (lower heating values) to the vehicle-test
   fuel, and BSFC follows.

Every function here takes arrays, floats or DataFrames with the canonical
``engine_map.csv`` / ``wot_dyno.csv`` column names (index = 1-based file line,
as :func:`pipeline.kit.readers.read` gives them), never a configuration object.

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
Using ALPHA.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
from collections.abc import Callable

import numpy as np
import pandas as pd
from scipy.interpolate import CloughTocher2DInterpolator, LinearNDInterpolator
from scipy.spatial import QhullError

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import Event
from pipeline.units import J_PER_KWH, RPM_TO_RADPS

MAP_COLUMNS = ("speed_rpm", "torque_Nm", "fuel_g_per_s", "throttle_pct", "kind")
WOT_COLUMNS = ("engine_speed_rpm", "engine_torque_Nm")
KINDS = ("map", "full_load", "motoring")



# ----------------------------------------------------------------------------
# Fuels


def convert_fuel_by_energy(fuel_g_per_s, from_lhv_MJ_per_kg: float, to_lhv_MJ_per_kg: float):
    """Convert a fuel mass flow to the mass flow of another fuel of equal energy.

    Parameters
    ----------
    fuel_g_per_s : array_like
        Mass flow of the fuel it was measured with [g/s].
    from_lhv_MJ_per_kg : float
        Lower heating value of that fuel [MJ/kg].
    to_lhv_MJ_per_kg : float
        Lower heating value of the target fuel [MJ/kg].

    Returns
    -------
    numpy.ndarray or float
        Mass flow of the target fuel carrying the same chemical energy [g/s].

    Notes
    -----
    The engine is assumed to need the same fuel energy for the same work:

    .. math:: \\dot m_{to} = \\dot m_{from} \\, LHV_{from} / LHV_{to}

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (map fuel and vehicle-test fuel differ; flows are converted by
    energy).
    """
    if not (from_lhv_MJ_per_kg > 0 and to_lhv_MJ_per_kg > 0):
        raise ValueError(f"lower heating values must be > 0 MJ/kg, got {from_lhv_MJ_per_kg}, {to_lhv_MJ_per_kg}")
    out = np.asarray(fuel_g_per_s, dtype=float) * (from_lhv_MJ_per_kg / to_lhv_MJ_per_kg)
    return float(out) if out.ndim == 0 else out


def idle_fuel_on_map_basis(
    idle_fuel_g_per_s: float,
    *,
    instrument: str,
    fuel_lhv_MJ_per_kg: float,
    map_fuel_lhv_MJ_per_kg: float,
    fuel_meter_ratio: float | None = None,
) -> float:
    """Put a kit's idle fuel rate on the engine map's basis (bag basis, map fuel).

    Parameters
    ----------
    idle_fuel_g_per_s : float
        The idle fuel rate as written in ``vehicle.yaml`` [g/s].
    instrument : {"fuel_meter", "bag", "engine_dyno"}
        What measured it. A ``fuel_meter`` figure is divided by the car's
        meter/bag ratio first; ``bag`` and ``engine_dyno`` figures are taken
        as they are.
    fuel_lhv_MJ_per_kg : float
        Lower heating value of the fuel the figure is expressed in [MJ/kg].
    map_fuel_lhv_MJ_per_kg : float
        Lower heating value of the engine map's fuel [MJ/kg].
    fuel_meter_ratio : float, optional
        Fuel-meter reading over bag-emissions fuel [-]; required for a
        ``fuel_meter`` figure.

    Returns
    -------
    float
        Idle fuel rate in the map fuel on the bag basis [g/s].

    Notes
    -----
    .. math:: \\dot m_{idle,map} = \\frac{\\dot m_{idle}}{r_{meter}}
              \\frac{LHV_{fuel}}{LHV_{map}}

    with :math:`r_{meter} = 1` unless the figure came from the fuel meter.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (idle point from the vehicle's fuel meter; meter read 96.56 %
    of bag fuel).
    """
    if instrument == "fuel_meter":
        if fuel_meter_ratio is None or not (fuel_meter_ratio > 0 and math.isfinite(fuel_meter_ratio)):
            raise ValueError(f"a fuel-meter idle figure needs a finite meter/bag ratio > 0, got {fuel_meter_ratio!r}")
        bag_g_per_s = idle_fuel_g_per_s / fuel_meter_ratio
    elif instrument in ("bag", "engine_dyno"):
        bag_g_per_s = idle_fuel_g_per_s
    else:
        raise ValueError(f"instrument must be fuel_meter, bag or engine_dyno, got {instrument!r}")
    return convert_fuel_by_energy(bag_g_per_s, fuel_lhv_MJ_per_kg, map_fuel_lhv_MJ_per_kg)


# ----------------------------------------------------------------------------
# Checks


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


# ----------------------------------------------------------------------------
# Max torque and motoring curves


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


def _merge_by_speed(speed_rpm: np.ndarray, torque_Nm: np.ndarray, tol_rpm: float) -> tuple[np.ndarray, np.ndarray]:
    """Average points whose speeds lie within ``tol_rpm`` of the previous one (sorted)."""
    order = np.argsort(speed_rpm, kind="stable")
    s, t = speed_rpm[order], torque_Nm[order]
    groups = np.concatenate([[0], np.cumsum(np.diff(s) > tol_rpm)])
    ms = np.array([s[groups == g].mean() for g in range(groups[-1] + 1)])
    mt = np.array([t[groups == g].mean() for g in range(groups[-1] + 1)])
    return ms, mt


def max_torque_curve(
    full_load_df: pd.DataFrame,
    wot_df: pd.DataFrame | None,
    merge_tol_rpm: float,
    file: str = "engine_map.csv",
) -> pd.DataFrame:
    """The engine's max-torque curve from chassis-dyno and stand full-load points.

    Parameters
    ----------
    full_load_df : pandas.DataFrame
        The remaining (non-derated) ``full_load`` rows of ``engine_map.csv``
        (``speed_rpm``, ``torque_Nm``).
    wot_df : pandas.DataFrame, optional
        ``wot_dyno.csv`` rows (``engine_speed_rpm``, ``engine_torque_Nm``):
        speed held, full pedal. ``None`` or empty: stand points only.
    merge_tol_rpm : float
        Chassis-dyno points (e.g. in different gears) closer in speed than
        this are averaged [rpm].
    file : str
        File name for error messages.

    Returns
    -------
    pandas.DataFrame
        Columns ``speed_rpm``, ``torque_Nm``, ``source`` (``"wot_dyno"`` or
        ``"engine_map"``), sorted by speed.

    Notes
    -----
    Inside the chassis-dyno speed span :math:`[n_{wot,min}, n_{wot,max}]` the
    curve is the chassis-dyno points; outside it, the stand's full-load
    points.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (max torque re-measured on the chassis dyno at several held
    speeds, full pedal).
    """
    fs = full_load_df["speed_rpm"].to_numpy(dtype=float)
    ft = full_load_df["torque_Nm"].to_numpy(dtype=float)
    parts = []
    if wot_df is not None and len(wot_df):
        ws, wt = _merge_by_speed(wot_df["engine_speed_rpm"].to_numpy(dtype=float),
                                 wot_df["engine_torque_Nm"].to_numpy(dtype=float), merge_tol_rpm)
        if not (np.all(np.isfinite(ws)) and np.all(np.isfinite(wt)) and np.all(wt > 0)):
            raise PipelineError("wot_dyno.csv", "full-pedal points need finite speed and torque > 0 Nm")
        parts.append(pd.DataFrame({"speed_rpm": ws, "torque_Nm": wt, "source": "wot_dyno"}))
        outside = (fs < ws.min() - merge_tol_rpm) | (fs > ws.max() + merge_tol_rpm)
        fs, ft = fs[outside], ft[outside]
    if len(fs):
        ms, mt = _merge_by_speed(fs, ft, 0.0)
        parts.append(pd.DataFrame({"speed_rpm": ms, "torque_Nm": mt, "source": "engine_map"}))
    curve = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=["speed_rpm", "torque_Nm", "source"])
    curve = curve.sort_values("speed_rpm", kind="stable").reset_index(drop=True)
    if curve["speed_rpm"].nunique() < 2:
        raise PipelineError(file, "the max-torque curve needs full-load points (engine map or chassis dyno) "
                                  f"at two speeds or more; found {curve['speed_rpm'].nunique()}")
    return curve


def motoring_curve(map_df: pd.DataFrame, file: str = "engine_map.csv") -> tuple[np.ndarray, np.ndarray]:
    """The motoring (non-firing) torque curve of the stand, one torque per speed.

    Parameters
    ----------
    map_df : pandas.DataFrame
        ``engine_map.csv`` points; only ``kind == "motoring"`` rows are used.

    Returns
    -------
    speed_rpm, torque_Nm : numpy.ndarray
        Sorted speeds [rpm] and the mean motoring torque at each [Nm] (< 0).
    """
    m = map_df.loc[map_df["kind"].astype(str) == "motoring"]
    if len(m) == 0:
        raise PipelineError(file, "no motoring rows for the motoring-torque curve")
    g = m.groupby("speed_rpm", sort=True)["torque_Nm"].mean()
    return g.index.to_numpy(dtype=float), g.to_numpy(dtype=float)


def curve_on_axis(
    curve_speed_rpm, curve_torque_Nm, speed_axis_rpm, *, lower_Nm: float = -np.inf, upper_Nm: float = np.inf
) -> tuple[np.ndarray, np.ndarray]:
    """A torque curve on the grid's speed axis, extrapolated linearly past its ends.

    Parameters
    ----------
    curve_speed_rpm, curve_torque_Nm : array_like
        Curve points [rpm], [Nm], at least two distinct speeds.
    speed_axis_rpm : array_like
        Grid speeds [rpm].
    lower_Nm, upper_Nm : float
        Bounds for the extrapolated part [Nm].

    Returns
    -------
    torque_Nm : numpy.ndarray
        The curve at each grid speed [Nm].
    extrapolated : numpy.ndarray of bool
        True where the grid speed lies outside the curve's speed span.

    Notes
    -----
    Piecewise-linear inside the span; outside, the line through the two end
    points, clipped to ``[lower_Nm, upper_Nm]``.
    """
    s = np.asarray(curve_speed_rpm, dtype=float)
    t = np.asarray(curve_torque_Nm, dtype=float)
    x = np.asarray(speed_axis_rpm, dtype=float)
    order = np.argsort(s, kind="stable")
    s, t = s[order], t[order]
    out = np.interp(x, s, t)
    lo, hi = x < s[0], x > s[-1]
    if lo.any():
        out[lo] = t[0] + (t[1] - t[0]) / (s[1] - s[0]) * (x[lo] - s[0])
    if hi.any():
        out[hi] = t[-1] + (t[-1] - t[-2]) / (s[-1] - s[-2]) * (x[hi] - s[-1])
    ext = lo | hi
    out[ext] = np.clip(out[ext], lower_Nm, upper_Nm)
    return out, ext


# ----------------------------------------------------------------------------
# Fuel surfaces


def _fuel_per_rev(speed_rpm, fuel_g_per_s):
    # fuel per revolution is close to linear in torque (Willans line), so low-order
    # fits and local planes track it far better than fuel flow itself
    return np.asarray(fuel_g_per_s, dtype=float) / (np.asarray(speed_rpm, dtype=float) / 60.0)


def _poly_terms(x: np.ndarray, y: np.ndarray, degree: int) -> np.ndarray:
    return np.column_stack([x**i * y**j for i in range(degree + 1) for j in range(degree + 1 - i)])


def fit_fuel_surface(speed_rpm, torque_Nm, fuel_g_per_s, degree: int) -> tuple[Callable, int]:
    """A loose, smooth least-squares surface of fuel over speed and torque.

    Parameters
    ----------
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        Firing points [rpm], [Nm], [g/s].
    degree : int
        Total degree of the polynomial in speed and torque; lowered
        automatically until the points determine every coefficient.

    Returns
    -------
    surface : callable
        ``surface(speed_rpm, torque_Nm) -> fuel_g_per_s`` [g/s], defined
        everywhere (used to estimate fuel beyond the measured range).
    degree_used : int
        The degree actually fitted.

    Notes
    -----
    Fuel per revolution :math:`q = \\dot m / (n/60)` is fitted as
    :math:`q(\\hat n, \\hat T) = \\sum_{i+j \\le d} c_{ij} \\hat n^i \\hat T^j`
    with speed and torque scaled to unit range, then
    :math:`\\dot m = q \\, n / 60`. It is deliberately loose: it only supplies
    the grid's edge values, never a measured point's value.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (step 1 of the gridding: a surface fit estimates the corners).
    """
    s = np.asarray(speed_rpm, dtype=float)
    t = np.asarray(torque_Nm, dtype=float)
    q = _fuel_per_rev(s, fuel_g_per_s)
    s0, ss = s.mean(), max(np.ptp(s), 1e-9)
    t0, ts = t.mean(), max(np.ptp(t), 1e-9)
    x, y = (s - s0) / ss, (t - t0) / ts
    for d in range(max(int(degree), 1), 0, -1):
        a = _poly_terms(x, y, d)
        if a.shape[0] <= a.shape[1] and d > 1:
            continue
        if np.linalg.matrix_rank(a) < a.shape[1]:
            continue
        coef, *_ = np.linalg.lstsq(a, q, rcond=None)
        break
    else:
        raise PipelineError("engine_map.csv", "the firing points do not determine even a plane of fuel over "
                                              "speed and torque")

    def surface(speed, torque, _c=coef, _d=d):
        sp = np.asarray(speed, dtype=float)
        tq = np.asarray(torque, dtype=float)
        b = _poly_terms(((sp - s0) / ss).ravel(), ((tq - t0) / ts).ravel(), _d)
        return (b @ _c).reshape(np.broadcast(sp, tq).shape) * sp / 60.0

    return surface, d


def fit_willans_surface(speed_rpm, torque_Nm, fuel_g_per_s, motoring_torque_Nm: Callable,
                        degree: int) -> tuple[Callable, int]:
    """A least-squares surface of fuel that is zero on the motoring curve: torque above motoring times a polynomial.

    Parameters
    ----------
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        Firing points [rpm], [Nm], [g/s] (each above the motoring torque at its speed).
    motoring_torque_Nm : callable
        ``motoring_torque_Nm(speed_rpm)``: the motoring curve [Nm].
    degree : int
        Total degree of the polynomial in speed and torque above motoring; lowered automatically until
        the points determine every coefficient.

    Returns
    -------
    surface : callable
        ``surface(speed_rpm, torque_Nm) -> fuel_g_per_s`` [g/s], defined everywhere (negative below
        motoring, where the map is zero anyway).
    degree_used : int

    Notes
    -----
    With :math:`\\Delta T = T - T_{mot}(n)`, fuel per revolution is fitted as

    .. math:: q(n, T) = \\Delta T \\sum_{i+j \\le d} c_{ij} \\hat n^i \\widehat{\\Delta T}^j, \\qquad
              \\dot m = q \\, n / 60

    (speed and :math:`\\Delta T` scaled to unit range): the Willans line (fuel per revolution
    proportional to the indicated work, which is zero on the motoring curve) with a smooth marginal fuel
    per unit torque, :math:`q / \\Delta T`, which falls from light load (slow combustion, throttling)
    and rises again at full load (knock retard, enrichment). So between the motoring curve and the
    lowest mapped load, and between points, it bends the way the engine does rather than the way one
    quadratic through the whole map does.
    """
    s = np.asarray(speed_rpm, dtype=float)
    t = np.asarray(torque_Nm, dtype=float)
    q = _fuel_per_rev(s, fuel_g_per_s)
    dt = t - np.asarray(motoring_torque_Nm(s), dtype=float)
    if not np.all(dt > 0):
        raise PipelineError("engine_map.csv", "a firing point lies at or below the motoring torque")
    s0, ss = s.mean(), max(np.ptp(s), 1e-9)
    d0, ds = dt.mean(), max(np.ptp(dt), 1e-9)
    x, y = (s - s0) / ss, (dt - d0) / ds
    for d in range(max(int(degree), 0), -1, -1):
        a = _poly_terms(x, y, d) * dt[:, None]
        if (a.shape[0] <= a.shape[1] and d > 0) or np.linalg.matrix_rank(a) < a.shape[1]:
            continue
        coef, *_ = np.linalg.lstsq(a, q, rcond=None)
        break
    else:  # pragma: no cover - a single firing point above motoring always determines degree 0
        raise PipelineError("engine_map.csv", "the firing points do not determine a Willans surface")

    def surface(speed, torque, _c=coef, _d=d):
        sp = np.asarray(speed, dtype=float)
        tq = np.asarray(torque, dtype=float)
        sp, tq = np.broadcast_arrays(sp, tq)
        above = tq - np.asarray(motoring_torque_Nm(sp), dtype=float)
        b = _poly_terms(((sp - s0) / ss).ravel(), ((above - d0) / ds).ravel(), _d) * above.ravel()[:, None]
        return (b @ _c).reshape(sp.shape) * sp / 60.0

    return surface, d


def extrapolate_fuel(
    speed_rpm, torque_Nm, points_speed_rpm, points_torque_Nm, points_fuel_g_per_s, n_neighbours: int
) -> np.ndarray:
    """Extrapolate fuel to new operating points from the nearest measured points.

    Parameters
    ----------
    speed_rpm, torque_Nm : array_like
        Where fuel is wanted [rpm], [Nm] (e.g. the re-measured max-torque
        curve).
    points_speed_rpm, points_torque_Nm, points_fuel_g_per_s : array_like
        The measured firing points [rpm], [Nm], [g/s].
    n_neighbours : int
        How many nearest points (in speed and torque scaled to their ranges)
        each local plane is fitted to (at least 3).

    Returns
    -------
    numpy.ndarray
        Fuel [g/s] at each wanted point (never below zero).

    Notes
    -----
    For each wanted point a plane :math:`q = a + b n + c T` in fuel per
    revolution is fitted by least squares to its ``n_neighbours`` nearest
    measured points and evaluated there: :math:`\\dot m = q n / 60`.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (fuel along the re-measured max-torque curve extrapolated
    from the remaining points).
    """
    ps = np.asarray(points_speed_rpm, dtype=float)
    pt = np.asarray(points_torque_Nm, dtype=float)
    pq = _fuel_per_rev(ps, points_fuel_g_per_s)
    qs = np.atleast_1d(np.asarray(speed_rpm, dtype=float))
    qt = np.atleast_1d(np.asarray(torque_Nm, dtype=float))
    ss, ts = max(np.ptp(ps), 1e-9), max(np.ptp(pt), 1e-9)
    k = int(min(max(n_neighbours, 3), len(ps)))
    out = np.empty(qs.shape)
    for i, (s, t) in enumerate(zip(qs, qt)):
        d2 = ((ps - s) / ss) ** 2 + ((pt - t) / ts) ** 2
        idx = np.argsort(d2, kind="stable")[:k]
        a = np.column_stack([np.ones(k), (ps[idx] - s) / ss, (pt[idx] - t) / ts])
        if np.linalg.matrix_rank(a) < 3:
            # neighbours on one line: widen to every point rather than extrapolate a degenerate plane
            idx = np.arange(len(ps))
            a = np.column_stack([np.ones(len(ps)), (ps - s) / ss, (pt - t) / ts])
        coef, *_ = np.linalg.lstsq(a, pq[idx], rcond=None)
        out[i] = max(coef[0], 0.0) * s / 60.0
    return out


# ----------------------------------------------------------------------------
# The grid


def grid_axes(
    speed_min_rpm: float,
    speed_max_rpm: float,
    torque_min_Nm: float,
    torque_max_Nm: float,
    speed_step_rpm: float,
    torque_step_Nm: float,
    speed_anchor_rpm: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Regular speed and torque axes covering the given ranges on round steps.

    Parameters
    ----------
    speed_min_rpm, speed_max_rpm : float
        Speed range the grid must cover [rpm].
    torque_min_Nm, torque_max_Nm : float
        Torque range the grid must cover [Nm].
    speed_step_rpm, torque_step_Nm : float
        Grid resolution [rpm], [Nm].
    speed_anchor_rpm : float
        A speed that must be a node (the idle speed, so a bilinear lookup
        at idle returns the idle point itself) [rpm].

    Returns
    -------
    speed_rpm, torque_Nm : numpy.ndarray
        Axes: ``anchor + k * step`` for speed and multiples of the step for
        torque, from the last node at or below the minimum to the first at
        or above the maximum, so the ranges lie inside.
    """
    if not (speed_step_rpm > 0 and torque_step_Nm > 0):
        raise ValueError(f"grid steps must be > 0, got {speed_step_rpm} rpm, {torque_step_Nm} Nm")
    s0 = math.floor((speed_min_rpm - speed_anchor_rpm) / speed_step_rpm + 1e-9)
    s1 = math.ceil((speed_max_rpm - speed_anchor_rpm) / speed_step_rpm - 1e-9)
    t0 = math.floor(torque_min_Nm / torque_step_Nm + 1e-9)
    t1 = math.ceil(torque_max_Nm / torque_step_Nm - 1e-9)
    speed = speed_anchor_rpm + np.arange(s0, s1 + 1) * float(speed_step_rpm)
    return speed, np.arange(t0, t1 + 1) * float(torque_step_Nm)


def edge_points(speed_axis_rpm, torque_axis_Nm, n_per_side: int) -> tuple[np.ndarray, np.ndarray]:
    """Points along the grid's boundary (corners included) where fuel is estimated.

    Parameters
    ----------
    speed_axis_rpm, torque_axis_Nm : array_like
        The grid axes [rpm], [Nm].
    n_per_side : int
        Points per side, corners included (at least 2).

    Returns
    -------
    speed_rpm, torque_Nm : numpy.ndarray
        Boundary points, each once, on grid nodes.
    """
    sx = np.asarray(speed_axis_rpm, dtype=float)
    tx = np.asarray(torque_axis_Nm, dtype=float)
    n = max(int(n_per_side), 2)
    si = np.unique(np.round(np.linspace(0, len(sx) - 1, n)).astype(int))
    ti = np.unique(np.round(np.linspace(0, len(tx) - 1, n)).astype(int))
    pts = {(sx[i], tx[0]) for i in si} | {(sx[i], tx[-1]) for i in si}
    pts |= {(sx[0], tx[j]) for j in ti} | {(sx[-1], tx[j]) for j in ti}
    arr = np.array(sorted(pts))
    return arr[:, 0], arr[:, 1]


def delaunay_fuel_grid(
    speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm, torque_axis_Nm
) -> np.ndarray:
    """Interpolate scattered fuel points exactly onto a grid by Delaunay triangles.

    Parameters
    ----------
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        Scattered points [rpm], [Nm], [g/s] whose convex hull covers the grid
        (measured points plus the estimated edge points).
    speed_axis_rpm, torque_axis_Nm : array_like
        The grid axes [rpm], [Nm].

    Returns
    -------
    numpy.ndarray
        Fuel on the grid, shape ``(len(speed_axis_rpm), len(torque_axis_Nm))``
        [g/s]; equal to the point values at grid nodes that coincide with
        points.

    Raises
    ------
    PipelineError
        The points cannot be triangulated, or leave a grid node outside their
        hull.

    Notes
    -----
    On the Delaunay triangle holding a node (speed and torque scaled to unit
    range first, so the triangulation does not depend on units), fuel is the
    barycentric combination of the triangle's three vertex values:
    :math:`\\dot m = \\sum_k \\lambda_k \\dot m_k`, exact at the vertices.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (step 2 of the gridding).
    """
    return _interpolate_on_grid(LinearNDInterpolator, speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm,
                                torque_axis_Nm)


def _interpolate_on_grid(interpolator, speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm, torque_axis_Nm):
    """A scipy scattered-data interpolator on the points (scaled to unit range), evaluated on the grid."""
    pts = np.c_[np.asarray(speed_rpm, dtype=float), np.asarray(torque_Nm, dtype=float)]
    try:
        interp = interpolator(pts, np.asarray(fuel_g_per_s, dtype=float), rescale=True)
    except (QhullError, ValueError) as e:
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise PipelineError("engine_map.csv", f"the fuel points cannot be triangulated ({reason})") from None
    ss, tt = np.meshgrid(np.asarray(speed_axis_rpm, float), np.asarray(torque_axis_Nm, float), indexing="ij")
    grid = interp(ss, tt)
    if np.isnan(grid).any():
        i, j = np.argwhere(np.isnan(grid))[0]
        raise PipelineError("engine_map.csv", f"grid node ({ss[i, j]:g} rpm, {tt[i, j]:g} Nm) lies outside the "
                                              "triangulated points: the edge points must span the grid")
    return grid


def clough_tocher_fuel_grid(
    speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm, torque_axis_Nm
) -> np.ndarray:
    """Interpolate scattered fuel points exactly onto a grid by Clough-Tocher patches.

    The same Delaunay triangulation as :func:`delaunay_fuel_grid` (speed and
    torque scaled to unit range), but on each triangle a cubic
    Clough-Tocher patch instead of the plane: the surface is C1 (smooth
    slopes across triangle edges) and still exact at the points.

    Parameters
    ----------
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        Scattered points [rpm], [Nm], [g/s] whose convex hull covers the grid.
    speed_axis_rpm, torque_axis_Nm : array_like
        The grid axes [rpm], [Nm].

    Returns
    -------
    numpy.ndarray
        Fuel on the grid, shape ``(len(speed_axis_rpm), len(torque_axis_Nm))``
        [g/s].

    Raises
    ------
    PipelineError
        The points cannot be triangulated, or leave a grid node outside their
        hull.

    Notes
    -----
    Gradients at the vertices are estimated by scipy's global curvature
    minimisation; each triangle is split into three cubic Bezier
    sub-triangles matching values and gradients at the vertices.

    References
    ----------
    Clough, R. W. and Tocher, J. L., Finite element stiffness matrices for
    analysis of plates in bending, 1965; ``scipy.interpolate.CloughTocher2DInterpolator``.
    """
    return _interpolate_on_grid(CloughTocher2DInterpolator, speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm,
                                torque_axis_Nm)


def surface_residual_fuel_grid(
    speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm, torque_axis_Nm, *, surface: Callable
) -> np.ndarray:
    """Interpolate the points' residuals from the loose surface by Delaunay triangles, then add the surface back.

    Parameters
    ----------
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        Scattered points [rpm], [Nm], [g/s] (or fuel per revolution, [g]: the
        quantity ``surface`` is in) whose convex hull covers the grid.
    speed_axis_rpm, torque_axis_Nm : array_like
        The grid axes [rpm], [Nm].
    surface : callable
        ``surface(speed_rpm, torque_Nm)``: the loose surface of step 1 (see
        :func:`fit_fuel_surface`), in the same quantity as ``fuel_g_per_s``.

    Returns
    -------
    numpy.ndarray
        Fuel on the grid, shape ``(len(speed_axis_rpm), len(torque_axis_Nm))``.

    Raises
    ------
    PipelineError
        As :func:`delaunay_fuel_grid`.

    Notes
    -----
    With :math:`S` the surface and :math:`r_k = \\dot m_k - S(n_k, T_k)` the
    residual of point :math:`k`, on the triangle holding a node

    .. math:: \\dot m(n, T) = S(n, T) + \\sum_k \\lambda_k r_k

    Exact at every point (:math:`\\lambda` is 1 at its own vertex), and between
    points it follows the surface's curvature rather than the triangle's plane:
    a plane through three points of a convex surface reads high between them.
    The residuals are small and smooth where the surface fits, so linear
    triangles carry little error of their own. Points on the grid's edges
    (estimated from the surface) have no residual.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (the two steps: a surface fit, then exact Delaunay
    interpolation of the points).
    """
    s = np.asarray(speed_rpm, dtype=float)
    t = np.asarray(torque_Nm, dtype=float)
    residual = np.asarray(fuel_g_per_s, dtype=float) - surface(s, t)
    grid = _interpolate_on_grid(LinearNDInterpolator, s, t, residual, speed_axis_rpm, torque_axis_Nm)
    ss, tt = np.meshgrid(np.asarray(speed_axis_rpm, float), np.asarray(torque_axis_Nm, float), indexing="ij")
    return surface(ss, tt) + grid


def willans_residual_fuel_grid(
    speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm, torque_axis_Nm, *, willans_surface: Callable
) -> np.ndarray:
    """:func:`surface_residual_fuel_grid` about the Willans surface (:func:`fit_willans_surface`).

    The points' residuals from a surface that is zero on the motoring curve and carries the engine's
    marginal fuel per unit torque are interpolated linearly on the Delaunay triangles, and that surface
    is added back: exact at every point, and between points, or between the motoring curve and the
    lowest mapped load, the surface's bend instead of the triangle's plane.

    Parameters
    ----------
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        Scattered points (as :func:`surface_residual_fuel_grid`).
    speed_axis_rpm, torque_axis_Nm : array_like
        The grid axes [rpm], [Nm].
    willans_surface : callable
        ``willans_surface(speed_rpm, torque_Nm)`` in the same quantity as ``fuel_g_per_s``.

    Returns
    -------
    numpy.ndarray
        Fuel on the grid, shape ``(len(speed_axis_rpm), len(torque_axis_Nm))``.
    """
    return surface_residual_fuel_grid(speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm, torque_axis_Nm,
                                      surface=willans_surface)


def willans_fuel_grid(
    speed_rpm, torque_Nm, fuel_g_per_s, speed_axis_rpm, torque_axis_Nm
) -> np.ndarray:
    """Interpolate fuel power against brake power by Delaunay triangles in (speed, brake power).

    Parameters
    ----------
    speed_rpm, torque_Nm, fuel_g_per_s : array_like
        Scattered points [rpm], [Nm], and fuel per revolution [g] (the
        quantity :func:`grid_fuel` hands a method when ``per_rev``).
    speed_axis_rpm, torque_axis_Nm : array_like
        The grid axes [rpm], [Nm].

    Returns
    -------
    numpy.ndarray
        The same quantity on the grid, shape ``(len(speed_axis_rpm), len(torque_axis_Nm))``.

    Notes
    -----
    Fuel power is close to linear in brake power at a speed (the Willans
    line). The points are triangulated in :math:`(n, P = T\\,2\\pi n/60)`
    (scaled to unit range) and :math:`q\\,n` (proportional to fuel power) is
    interpolated linearly there, then divided by the node's speed. At one
    speed this is the plane in torque; the triangles that join two speeds
    differ.
    """
    s = np.asarray(speed_rpm, dtype=float)
    t = np.asarray(torque_Nm, dtype=float)
    sx = np.asarray(speed_axis_rpm, dtype=float)
    tx = np.asarray(torque_axis_Nm, dtype=float)
    pts = np.c_[s, t * s * RPM_TO_RADPS]
    try:
        interp = LinearNDInterpolator(pts, np.asarray(fuel_g_per_s, dtype=float) * s, rescale=True)
    except (QhullError, ValueError) as e:
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise PipelineError("engine_map.csv", f"the fuel points cannot be triangulated ({reason})") from None
    ss, tt = np.meshgrid(sx, tx, indexing="ij")
    grid = interp(ss, tt * ss * RPM_TO_RADPS) / ss
    if np.isnan(grid).any():
        # (speed, power) hull corners need not hold every node of the (speed, torque) grid
        i, j = np.argwhere(np.isnan(grid))[0]
        raise PipelineError("engine_map.csv", f"grid node ({ss[i, j]:g} rpm, {tt[i, j]:g} Nm) lies outside the "
                                              "points triangulated in (speed, brake power)")
    return grid


#: gridding method name (config ``engine.gridding_method``) -> function(speed, torque, fuel, speed_axis,
#: torque_axis) -> fuel on the grid; a function with a ``surface`` keyword also gets the loose surface of
#: step 1, one with ``willans_surface`` the Willans surface (:data:`SURFACES`), in the quantity it
#: interpolates. A new method is one function and one entry here
GRIDDING_METHODS: dict[str, Callable[..., np.ndarray]] = {
    "delaunay_linear": delaunay_fuel_grid,
    "clough_tocher": clough_tocher_fuel_grid,
    "surface_residual": surface_residual_fuel_grid,
    "willans_linear": willans_fuel_grid,
    "willans_residual": willans_residual_fuel_grid,
}

#: the surfaces a gridding method may ask for by keyword (made by :func:`scattered_points`)
SURFACES = ("surface", "willans_surface")


def _surfaces_taken(function: Callable) -> list[str]:
    return [k for k in SURFACES if k in inspect.signature(function).parameters]


def gridding_function(name: str) -> Callable[..., np.ndarray]:
    """The gridding function registered as ``name`` (see :data:`GRIDDING_METHODS`)."""
    try:
        return GRIDDING_METHODS[name]
    except KeyError:
        raise ValueError(f"unknown gridding method {name!r}: expected one of {sorted(GRIDDING_METHODS)}") from None


def bsfc_g_per_kWh(fuel_g_per_s, speed_rpm, torque_Nm):
    """Brake-specific fuel consumption, NaN where brake power is not positive.

    Parameters
    ----------
    fuel_g_per_s : array_like
        Fuel flow [g/s].
    speed_rpm, torque_Nm : array_like
        Engine speed [rpm] and brake torque [Nm] (broadcast against fuel).

    Returns
    -------
    numpy.ndarray
        BSFC [g/kWh].

    Notes
    -----
    .. math:: BSFC = \\frac{3.6 \\times 10^6 \\, \\dot m}{T \\, \\omega},
              \\quad \\omega = 2 \\pi n / 60

    with :math:`\\dot m` in g/s and :math:`T \\omega` in W.
    """
    power_W = np.asarray(torque_Nm, dtype=float) * np.asarray(speed_rpm, dtype=float) * RPM_TO_RADPS
    fuel = np.asarray(fuel_g_per_s, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(power_W > 0, J_PER_KWH * fuel / power_W, np.nan)
    return out


def brake_efficiency(bsfc_g_per_kWh_, lhv_MJ_per_kg: float):
    """Brake thermal efficiency from BSFC and the fuel's lower heating value.

    Parameters
    ----------
    bsfc_g_per_kWh_ : array_like
        BSFC [g/kWh].
    lhv_MJ_per_kg : float
        Lower heating value of the fuel the BSFC is in [MJ/kg] (= [kJ/g]).

    Returns
    -------
    numpy.ndarray or float
        Efficiency [-].

    Notes
    -----
    .. math:: \\eta = \\frac{3600 \\, \\text{kJ/kWh}}{BSFC \\cdot LHV}
    """
    out = 3600.0 / (np.asarray(bsfc_g_per_kWh_, dtype=float) * lhv_MJ_per_kg)
    return float(out) if np.ndim(out) == 0 else out


# ----------------------------------------------------------------------------
# The whole engine map


@dataclasses.dataclass
class EngineMap:
    """Result of :func:`build_engine_map`.

    Attributes
    ----------
    dataset : xarray.Dataset
        ``fuel_g_per_s``, ``bsfc_g_per_kWh`` on (speed_rpm, torque_Nm);
        ``max_torque_Nm``, ``motoring_torque_Nm`` on speed_rpm; in the
        vehicle-test fuel.
    events : list of Event
        Every point dropped, added, estimated or extrapolated.
    points : pandas.DataFrame
        The scattered points triangulated (map fuel): ``speed_rpm``,
        ``torque_Nm``, ``fuel_g_per_s``, ``origin`` (``measured``, ``idle``,
        ``max_torque``, ``edge``).
    max_torque : pandas.DataFrame
        The new max-torque curve points (see :func:`max_torque_curve`).
    degree_used : int
        Degree of the loose surface fit.
    """

    dataset: object
    events: list
    points: pd.DataFrame
    max_torque: pd.DataFrame
    degree_used: int


def _dedupe(points: pd.DataFrame, file: str) -> tuple[pd.DataFrame, list[Event]]:
    key = points[["speed_rpm", "torque_Nm"]].round(6)
    dup = key.duplicated(keep=False).to_numpy()
    if not dup.any():
        return points, []
    events = []
    pts = points.assign(_s=key["speed_rpm"].to_numpy(), _t=key["torque_Nm"].to_numpy())
    merged = pts.groupby(["_s", "_t"], sort=True, as_index=False).agg(
        speed_rpm=("speed_rpm", "first"), torque_Nm=("torque_Nm", "first"),
        fuel_g_per_s=("fuel_g_per_s", "mean"), origin=("origin", "first"), n=("fuel_g_per_s", "size"))
    for _, r in merged.loc[merged["n"] > 1].iterrows():
        events.append(Event(
            "replaced", f"{file}: {int(r['n'])} points at ({r['speed_rpm']:g} rpm, {r['torque_Nm']:g} Nm)",
            "repeated operating point: one point with the mean fuel (a triangulation needs distinct points)",
            {"speed_rpm": r["speed_rpm"], "torque_Nm": r["torque_Nm"], "fuel_g_per_s": r["fuel_g_per_s"]}))
    return merged[["speed_rpm", "torque_Nm", "fuel_g_per_s", "origin"]], events


@dataclasses.dataclass
class EnginePoints:
    """Step 1 of the method (:func:`prepare_points`): the scattered points and torque curves.

    Attributes
    ----------
    points : pandas.DataFrame
        ``speed_rpm``, ``torque_Nm``, ``fuel_g_per_s`` (map fuel), ``origin``
        (``measured``, ``idle``, ``max_torque``).
    max_torque : pandas.DataFrame
        The new max-torque curve (see :func:`max_torque_curve`).
    motoring_speed_rpm, motoring_torque_Nm : numpy.ndarray
        The motoring curve (see :func:`motoring_curve`).
    events : list of Event
    """

    points: pd.DataFrame
    max_torque: pd.DataFrame
    motoring_speed_rpm: np.ndarray
    motoring_torque_Nm: np.ndarray
    events: list


@dataclasses.dataclass
class GridExtent:
    """Step 2 of the method (:func:`grid_extent`): the axes and the torque curves on them.

    Attributes
    ----------
    speed_rpm, torque_Nm : numpy.ndarray
        Grid axes [rpm], [Nm].
    max_torque_Nm, motoring_torque_Nm : numpy.ndarray
        The curves on the speed axis [Nm].
    events : list of Event
    """

    speed_rpm: np.ndarray
    torque_Nm: np.ndarray
    max_torque_Nm: np.ndarray
    motoring_torque_Nm: np.ndarray
    events: list


def prepare_points(
    map_df: pd.DataFrame,
    wot_df: pd.DataFrame | None,
    *,
    idle_speed_rpm: float,
    idle_fuel_map_g_per_s: float,
    idle_torque_Nm: float,
    full_load_throttle_pct: float,
    throttle_tolerance_pct: float,
    n_neighbours: int,
    wot_merge_tol_rpm: float,
    file: str = "engine_map.csv",
    wot_file: str = "wot_dyno.csv",
) -> EnginePoints:
    """Step 1: the measured points, the idle point, the new max-torque curve with its fuel.

    Derated full-load points are dropped (:func:`drop_derated_full_load`),
    the max-torque curve comes from :func:`max_torque_curve`, the kit's idle
    fuel is added at idle speed, and fuel along the chassis-dyno max-torque
    points is extrapolated (:func:`extrapolate_fuel`). Parameters as in
    :func:`build_engine_map`.

    Returns
    -------
    EnginePoints
    """
    check_engine_map(map_df, file)
    if not (idle_speed_rpm > 0 and idle_fuel_map_g_per_s > 0):
        raise PipelineError(file, f"idle point needs speed > 0 rpm and fuel > 0 g/s, got {idle_speed_rpm}, "
                                  f"{idle_fuel_map_g_per_s}")
    events: list[Event] = []
    kept, dropped = drop_derated_full_load(map_df, full_load_throttle_pct, throttle_tolerance_pct, file)
    events += dropped
    kinds = kept["kind"].astype(str)
    firing = kept.loc[kinds != "motoring"]
    full_load = kept.loc[kinds == "full_load"]
    if len(np.unique(firing[["speed_rpm", "torque_Nm"]].to_numpy(float), axis=0)) < 3:
        raise PipelineError(file, "fewer than 3 firing points remain after removing derated full-load points")
    if wot_df is not None and len(wot_df) == 0:
        wot_df = None
    curve = max_torque_curve(full_load, wot_df, wot_merge_tol_rpm, file)
    mot_s, mot_t = motoring_curve(kept, file)
    if len(mot_s) < 2:
        raise PipelineError(file, f"the motoring curve needs points at two speeds or more; found {len(mot_s)}")

    # measured points plus the idle point, in the map fuel
    pts = pd.DataFrame({
        "speed_rpm": firing["speed_rpm"].to_numpy(float),
        "torque_Nm": firing["torque_Nm"].to_numpy(float),
        "fuel_g_per_s": firing["fuel_g_per_s"].to_numpy(float),
        "origin": "measured",
    })
    idle = pd.DataFrame({"speed_rpm": [float(idle_speed_rpm)], "torque_Nm": [float(idle_torque_Nm)],
                         "fuel_g_per_s": [float(idle_fuel_map_g_per_s)], "origin": ["idle"]})
    events.append(Event("added", f"idle point ({idle_speed_rpm:g} rpm, {idle_torque_Nm:g} Nm)",
                        "the stand has no point at idle: the kit's idle fuel rate (bag basis, map fuel) is added",
                        {"speed_rpm": idle_speed_rpm, "torque_Nm": idle_torque_Nm,
                         "fuel_g_per_s": idle_fuel_map_g_per_s}))
    pts = pd.concat([pts, idle], ignore_index=True)
    pts, new_events = _add_max_torque_fuel(pts, curve, n_neighbours, wot_file)
    return EnginePoints(pts, curve, mot_s, mot_t, events + new_events)


def _add_max_torque_fuel(pts: pd.DataFrame, curve: pd.DataFrame, n_neighbours: int,
                         wot_file: str) -> tuple[pd.DataFrame, list[Event]]:
    """Fuel along the new max-torque curve (chassis-dyno points only: the stand's own are measured)."""
    events = []
    new = curve.loc[curve["source"] == "wot_dyno"]
    if len(new):
        ss, ts = np.ptp(pts["speed_rpm"]), np.ptp(pts["torque_Nm"])
        near = np.array([np.min(((pts["speed_rpm"] - s) / ss) ** 2 + ((pts["torque_Nm"] - t) / ts) ** 2) < 1e-4
                         for s, t in zip(new["speed_rpm"], new["torque_Nm"])])
        new = new.loc[~near]
    if not len(new):
        return pts, events
    base = pts.loc[pts["origin"] == "measured"]
    f_new = extrapolate_fuel(new["speed_rpm"], new["torque_Nm"], base["speed_rpm"], base["torque_Nm"],
                             base["fuel_g_per_s"], n_neighbours)
    for s, t, f in zip(new["speed_rpm"], new["torque_Nm"], f_new):
        events.append(Event("extrapolated", f"max-torque point from {wot_file} ({s:g} rpm, {t:g} Nm)",
                            f"fuel at the re-measured max torque extrapolated from the {n_neighbours} nearest "
                            "remaining map points (local plane in fuel per revolution)",
                            {"speed_rpm": s, "torque_Nm": t, "fuel_g_per_s": f}))
    pts = pd.concat([pts, pd.DataFrame({"speed_rpm": new["speed_rpm"].to_numpy(float),
                                        "torque_Nm": new["torque_Nm"].to_numpy(float),
                                        "fuel_g_per_s": f_new, "origin": "max_torque"})], ignore_index=True)
    return pts, events


def grid_extent(
    prepared: EnginePoints,
    *,
    idle_speed_rpm: float,
    speed_step_rpm: float,
    torque_step_Nm: float,
    idle_margin_frac: float,
    speed_margin_frac: float,
    torque_margin_frac: float,
    file: str = "engine_map.csv",
) -> GridExtent:
    """Step 2: axes from below idle to beyond the top speed, below motoring to above max torque.

    The max-torque and motoring curves are put on the speed axis
    (:func:`curve_on_axis`, linear extrapolation past their ends). Parameters
    as in :func:`build_engine_map`.

    Returns
    -------
    GridExtent

    Raises
    ------
    PipelineError
        Max torque not above motoring torque at some grid speed.
    """
    pts, curve = prepared.points, prepared.max_torque
    mot_s, mot_t = prepared.motoring_speed_rpm, prepared.motoring_torque_Nm
    events = []
    all_speed = np.r_[pts["speed_rpm"], curve["speed_rpm"], mot_s]
    speed_lo = min((1.0 - idle_margin_frac) * idle_speed_rpm, all_speed.min())
    speed_hi = all_speed.max() * (1.0 + speed_margin_frac)
    probe = np.linspace(speed_lo, speed_hi, 64)
    mot_probe, _ = curve_on_axis(mot_s, mot_t, probe, upper_Nm=float(mot_t.max()) if mot_t.max() < 0 else 0.0)
    t_lo_raw = min(mot_probe.min(), pts["torque_Nm"].min())
    t_hi_raw = max(curve["torque_Nm"].max(), pts["torque_Nm"].max())
    span = t_hi_raw - t_lo_raw
    speed_axis, torque_axis = grid_axes(speed_lo, speed_hi, t_lo_raw - torque_margin_frac * span,
                                        t_hi_raw + torque_margin_frac * span, speed_step_rpm, torque_step_Nm,
                                        speed_anchor_rpm=float(idle_speed_rpm))

    mot_grid, mot_ext = curve_on_axis(mot_s, mot_t, speed_axis, lower_Nm=float(torque_axis[0]),
                                      upper_Nm=min(float(mot_t.max()), 0.0))
    tmax_grid, tmax_ext = curve_on_axis(curve["speed_rpm"], curve["torque_Nm"], speed_axis,
                                        lower_Nm=0.5 * float(curve["torque_Nm"].min()),
                                        upper_Nm=float(curve["torque_Nm"].max()))
    if mot_ext.any():
        events.append(Event("extrapolated", f"motoring torque at {mot_ext.sum()} grid speeds outside "
                                            f"{mot_s.min():g}-{mot_s.max():g} rpm",
                            "linear extrapolation of the end segments of the motoring curve (clipped to <= the "
                            "least-negative measured motoring torque)",
                            {"speed_rpm": speed_axis[mot_ext], "torque_Nm": mot_grid[mot_ext]}))
    if tmax_ext.any():
        events.append(Event("extrapolated", f"max torque at {tmax_ext.sum()} grid speeds outside "
                                            f"{curve['speed_rpm'].min():g}-{curve['speed_rpm'].max():g} rpm",
                            "linear extrapolation of the end segments of the max-torque curve (clipped to "
                            "half the lowest .. the highest measured max torque): the first-order continuation "
                            "of the measured end slope, adding no shape the data do not show (docs/engine.md)",
                            {"speed_rpm": speed_axis[tmax_ext], "torque_Nm": tmax_grid[tmax_ext]}))
    if np.any(tmax_grid <= mot_grid):
        i = int(np.argmax(tmax_grid <= mot_grid))
        raise PipelineError(file, f"max torque {tmax_grid[i]:g} Nm is not above motoring torque {mot_grid[i]:g} Nm "
                                  f"at {speed_axis[i]:g} rpm")
    return GridExtent(speed_axis, torque_axis, tmax_grid, mot_grid, events)


def scattered_points(
    prepared: EnginePoints,
    extent: GridExtent,
    *,
    fit_degree: int,
    edge_points_per_side: int,
    motoring_anchors: bool = True,
    fit_motoring: bool = True,
    file: str = "engine_map.csv",
) -> tuple[pd.DataFrame, int, list[Event]]:
    """Step 3: the full scattered set a gridding method interpolates (one triangulation for every method).

    Adds the motoring anchors (fuel 0) and the grid's edge points, whose fuel
    comes from a loose least-squares surface (:func:`fit_fuel_surface`), to
    the points of step 1; repeated points are merged. Parameters as in
    :func:`build_engine_map`.

    Returns
    -------
    points : pandas.DataFrame
        ``speed_rpm``, ``torque_Nm``, ``fuel_g_per_s`` (map fuel), ``origin``.
    degree_used : int
        Degree of the loose surface fit.
    events : list of Event
    surfaces : dict
        ``surface``: the loose surface, ``surface(speed_rpm, torque_Nm) -> fuel_g_per_s`` (map fuel);
        ``willans_surface``: :func:`fit_willans_surface` of the firing and idle points (degree
        ``fit_degree``, the motoring curve on the grid's speed axis): for a method that interpolates
        about one (``surface_residual``, ``willans_residual``).
    """
    pts = prepared.points
    speed_axis, torque_axis, mot_grid = extent.speed_rpm, extent.torque_Nm, extent.motoring_torque_Nm
    mot_s, mot_t = prepared.motoring_speed_rpm, prepared.motoring_torque_Nm
    events = []
    if motoring_anchors:
        # the motoring points are measured points too (fuel 0): with them the triangles between the lowest
        # firing points and the motoring curve fall to zero fuel where the engine stops doing indicated work
        ms = np.r_[speed_axis[0], mot_s, speed_axis[-1]]
        mt = np.r_[mot_grid[0], mot_t, mot_grid[-1]]
        origin = ["motoring_extrapolated"] + ["motoring"] * len(mot_s) + ["motoring_extrapolated"]
        anchors = pd.DataFrame({"speed_rpm": ms, "torque_Nm": mt, "fuel_g_per_s": 0.0, "origin": origin})
        anchors = anchors.drop_duplicates(["speed_rpm"])
        ext = anchors.loc[anchors["origin"] == "motoring_extrapolated"]
        events.append(Event("added", f"motoring curve at {len(ext)} grid end speeds",
                            "zero-fuel anchors where the grid's speed range extends the motoring curve",
                            {"speed_rpm": ext["speed_rpm"].to_numpy(), "torque_Nm": ext["torque_Nm"].to_numpy()}))
        pts = pd.concat([pts, anchors], ignore_index=True)
    pts, dup_events = _dedupe(pts, file)
    events += dup_events

    # a loose surface -> fuel estimates on the grid's edges
    meas = pts.loc[pts["origin"].isin(["measured", "idle"] + (["motoring"] if fit_motoring else []))]
    surface, degree_used = fit_fuel_surface(meas["speed_rpm"], meas["torque_Nm"], meas["fuel_g_per_s"], fit_degree)
    es, et = edge_points(speed_axis, torque_axis, edge_points_per_side)
    # drop edge points that coincide with a scattered point (the measured value wins)
    key = set(zip(np.round(pts["speed_rpm"], 6), np.round(pts["torque_Nm"], 6)))
    keep = np.array([(round(a, 6), round(b, 6)) not in key for a, b in zip(es, et)])
    es, et = es[keep], et[keep]
    ef = surface(es, et)
    events.append(Event("estimated", f"{len(es)} grid edge points",
                        f"fuel at the grid's edges (beyond the measured range) from a degree-{degree_used} "
                        "least-squares surface in fuel per revolution, so the triangulation spans the grid",
                        {"speed_rpm": es, "torque_Nm": et, "fuel_g_per_s": ef}))
    pts = pd.concat([pts, pd.DataFrame({"speed_rpm": es, "torque_Nm": et, "fuel_g_per_s": ef, "origin": "edge"})],
                    ignore_index=True)
    firing = pts.loc[pts["origin"].isin(["measured", "idle"])]
    willans, _ = fit_willans_surface(firing["speed_rpm"], firing["torque_Nm"], firing["fuel_g_per_s"],
                                     lambda n: np.interp(n, speed_axis, mot_grid), fit_degree)
    return pts, degree_used, events, {"surface": surface, "willans_surface": willans}


def grid_fuel(points: pd.DataFrame, extent: GridExtent, *, gridding_method: str, per_rev: bool = True,
              surfaces: dict | None = None) -> np.ndarray:
    """Step 4: fuel on the grid by a named method; zero at or below motoring.

    Parameters
    ----------
    points : pandas.DataFrame
        The scattered set of :func:`scattered_points` (map fuel).
    extent : GridExtent
        The grid of :func:`grid_extent`.
    gridding_method : str
        A name of :data:`GRIDDING_METHODS`.
    per_rev : bool
        Interpolate fuel per revolution and multiply by speed at each node
        (see :func:`build_engine_map`).
    surfaces : dict, optional
        The surfaces of :func:`scattered_points` (fuel flow, map fuel), by name; required by a method
        that takes one (``surface_residual``, ``willans_residual``), which gets it in the quantity it
        interpolates.

    Returns
    -------
    numpy.ndarray
        Fuel on the grid, map fuel [g/s].

    Notes
    -----
    :math:`\\dot m(n, T) = 0` for :math:`T \\le T_{mot}(n)`, otherwise
    :math:`\\max(0, q(n, T) \\, n / 60)` with :math:`q` the interpolated fuel
    per revolution.
    """
    interpolate = gridding_function(gridding_method)
    speed_axis, torque_axis = extent.speed_rpm, extent.torque_Nm
    kw = {}
    for name in _surfaces_taken(interpolate):
        surface = (surfaces or {}).get(name)
        if surface is None:
            raise ValueError(f"gridding method {gridding_method!r} interpolates about a surface ({name}): pass it")
        kw[name] = (lambda n, t, _f=surface: _fuel_per_rev(n, _f(n, t))) if per_rev else surface
    if per_rev:
        q = _fuel_per_rev(points["speed_rpm"], points["fuel_g_per_s"])
        fuel_map = interpolate(points["speed_rpm"], points["torque_Nm"], q, speed_axis, torque_axis, **kw)
        fuel_map = fuel_map * speed_axis[:, None] / 60.0
    else:
        fuel_map = interpolate(points["speed_rpm"], points["torque_Nm"], points["fuel_g_per_s"], speed_axis,
                               torque_axis, **kw)
    fuel_map = np.maximum(fuel_map, 0.0)
    fuel_map[torque_axis[None, :] <= extent.motoring_torque_Nm[:, None]] = 0.0
    return fuel_map


def engine_dataset(fuel_map_g_per_s, extent: GridExtent, *, map_fuel_lhv_MJ_per_kg: float,
                   vehicle_fuel_lhv_MJ_per_kg: float):
    """Step 5: the gridded map in the vehicle-test fuel, with BSFC and the torque curves, as a Dataset.

    Parameters
    ----------
    fuel_map_g_per_s : numpy.ndarray
        Fuel on the grid in the map fuel [g/s] (:func:`grid_fuel`).
    extent : GridExtent
        The grid and its curves.
    map_fuel_lhv_MJ_per_kg, vehicle_fuel_lhv_MJ_per_kg : float
        Lower heating values [MJ/kg].

    Returns
    -------
    xarray.Dataset
        ``fuel_g_per_s``, ``bsfc_g_per_kWh`` on (speed_rpm, torque_Nm);
        ``max_torque_Nm``, ``motoring_torque_Nm`` on speed_rpm.
    """
    import xarray as xr

    speed_axis, torque_axis = extent.speed_rpm, extent.torque_Nm
    fuel_vehicle = convert_fuel_by_energy(fuel_map_g_per_s, map_fuel_lhv_MJ_per_kg, vehicle_fuel_lhv_MJ_per_kg)
    bsfc = bsfc_g_per_kWh(fuel_vehicle, speed_axis[:, None], torque_axis[None, :])
    return xr.Dataset(
        {
            "fuel_g_per_s": (("speed_rpm", "torque_Nm"), fuel_vehicle,
                             {"units": "g/s", "long_name": "fuel mass flow, vehicle-test fuel"}),
            "bsfc_g_per_kWh": (("speed_rpm", "torque_Nm"), bsfc,
                               {"units": "g/kWh", "long_name": "brake-specific fuel consumption, vehicle-test fuel "
                                                               "(NaN where brake power <= 0)"}),
            "max_torque_Nm": (("speed_rpm",), extent.max_torque_Nm,
                              {"units": "Nm", "long_name": "maximum brake torque"}),
            "motoring_torque_Nm": (("speed_rpm",), extent.motoring_torque_Nm,
                                   {"units": "Nm", "long_name": "motoring (non-firing) brake torque"}),
        },
        coords={
            "speed_rpm": ("speed_rpm", speed_axis, {"units": "rpm", "long_name": "engine speed"}),
            "torque_Nm": ("torque_Nm", torque_axis, {"units": "Nm", "long_name": "engine brake torque"}),
        },
    )


def build_engine_map(
    map_df: pd.DataFrame,
    wot_df: pd.DataFrame | None,
    *,
    idle_speed_rpm: float,
    idle_fuel_map_g_per_s: float,
    full_load_throttle_pct: float,
    map_fuel_lhv_MJ_per_kg: float,
    vehicle_fuel_lhv_MJ_per_kg: float,
    throttle_tolerance_pct: float,
    idle_torque_Nm: float,
    speed_step_rpm: float,
    torque_step_Nm: float,
    idle_margin_frac: float,
    speed_margin_frac: float,
    torque_margin_frac: float,
    fit_degree: int,
    edge_points_per_side: int,
    n_neighbours: int,
    wot_merge_tol_rpm: float,
    gridding_method: str,
    motoring_anchors: bool = True,
    fit_motoring: bool = True,
    per_rev: bool = True,
    file: str = "engine_map.csv",
    wot_file: str = "wot_dyno.csv",
):
    """Grid an engine's fuel map and its torque curves (the whole method, its five steps in turn).

    The workflow's settings (every argument from ``throttle_tolerance_pct``
    to ``gridding_method``) come from the validated configuration,
    ``pipeline.workflow.config.EngineConfig.grid_params()``, whose fields
    hold the defaults.

    Parameters
    ----------
    map_df : pandas.DataFrame
        ``engine_map.csv`` (canonical columns, index = file line), map fuel.
    wot_df : pandas.DataFrame or None
        ``wot_dyno.csv`` full-pedal points, or ``None``.
    idle_speed_rpm : float
        Idle speed [rpm].
    idle_fuel_map_g_per_s : float
        Idle fuel rate on the map basis (see :func:`idle_fuel_on_map_basis`) [g/s].
    full_load_throttle_pct : float
        The car's own full-load throttle [%].
    map_fuel_lhv_MJ_per_kg, vehicle_fuel_lhv_MJ_per_kg : float
        Lower heating values of the map fuel and the vehicle-test fuel [MJ/kg].
    throttle_tolerance_pct : float
        See :func:`drop_derated_full_load` [%].
    idle_torque_Nm : float
        Brake torque of the idle point [Nm] (0: idling unloaded).
    speed_step_rpm, torque_step_Nm : float
        Grid resolution [rpm], [Nm].
    idle_margin_frac : float
        The grid starts at ``(1 - idle_margin_frac) * idle_speed_rpm`` (or
        lower, if a point is lower) [-].
    speed_margin_frac : float
        The grid ends this fraction of the top measured speed above it [-].
    torque_margin_frac : float
        The grid's torque axis reaches this fraction of the torque span below
        the lowest motoring torque and above the highest max torque [-].
    fit_degree : int
        Degree of the loose surface (see :func:`fit_fuel_surface`).
    edge_points_per_side : int
        Estimated points per grid side (see :func:`edge_points`).
    n_neighbours : int
        Neighbours for the max-torque fuel extrapolation (see
        :func:`extrapolate_fuel`).
    wot_merge_tol_rpm : float
        See :func:`max_torque_curve` [rpm].
    gridding_method : str
        How the scattered fuel is put on the grid: a name of
        :data:`GRIDDING_METHODS` (``delaunay_linear``, the study's).
    motoring_anchors : bool
        Triangulate the motoring points (fuel 0), with the motoring curve
        extended to the grid's first and last speed, as measured points.
    fit_motoring : bool
        Include the motoring points in the loose surface fit, so its
        extension below the lowest firing torque heads to zero fuel at
        motoring.
    per_rev : bool
        Triangulate fuel per revolution and multiply by speed at each node
        (still exact at the points); fuel per revolution is close to linear
        in torque and flat in speed, so linear triangles follow it better
        than fuel flow, above all in the sparse gap between idle and the
        lowest mapped speed.
    file, wot_file : str
        File names for errors and events.

    Returns
    -------
    EngineMap

    Notes
    -----
    The steps: :func:`prepare_points`, :func:`grid_extent`,
    :func:`scattered_points`, :func:`grid_fuel`, :func:`engine_dataset`; see
    the module docstring and ``docs/engine.md``. Fuel on the grid:
    :math:`\\dot m(n, T) = 0` for :math:`T \\le T_{mot}(n)`, otherwise
    :math:`\\max(0, q(n, T) \\, n / 60)` with :math:`q` the fuel per
    revolution interpolated by the named method (``per_rev``), then
    multiplied by :math:`LHV_{map} / LHV_{vehicle}`.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA.
    """
    gridding_function(gridding_method)  # an unknown name fails before any work
    prepared = prepare_points(map_df, wot_df, idle_speed_rpm=idle_speed_rpm,
                              idle_fuel_map_g_per_s=idle_fuel_map_g_per_s, idle_torque_Nm=idle_torque_Nm,
                              full_load_throttle_pct=full_load_throttle_pct,
                              throttle_tolerance_pct=throttle_tolerance_pct, n_neighbours=n_neighbours,
                              wot_merge_tol_rpm=wot_merge_tol_rpm, file=file, wot_file=wot_file)
    extent = grid_extent(prepared, idle_speed_rpm=idle_speed_rpm, speed_step_rpm=speed_step_rpm,
                         torque_step_Nm=torque_step_Nm, idle_margin_frac=idle_margin_frac,
                         speed_margin_frac=speed_margin_frac, torque_margin_frac=torque_margin_frac, file=file)
    pts, degree_used, point_events, surfaces = scattered_points(
        prepared, extent, fit_degree=fit_degree, edge_points_per_side=edge_points_per_side,
        motoring_anchors=motoring_anchors, fit_motoring=fit_motoring, file=file)
    fuel_map = grid_fuel(pts, extent, gridding_method=gridding_method, per_rev=per_rev, surfaces=surfaces)
    ds = engine_dataset(fuel_map, extent, map_fuel_lhv_MJ_per_kg=map_fuel_lhv_MJ_per_kg,
                        vehicle_fuel_lhv_MJ_per_kg=vehicle_fuel_lhv_MJ_per_kg)
    events = prepared.events + extent.events + point_events
    return EngineMap(ds, events, pts, prepared.max_torque, degree_used)


def key_numbers(
    ds, *, fuel_lhv_MJ_per_kg: float, map_fuel_lhv_MJ_per_kg: float, max_torque: pd.DataFrame,
    firing_speed_range_rpm: tuple[float, float],
) -> dict[str, float]:
    """Headline numbers of a gridded engine: peak torque and power, min BSFC, peak efficiency.

    Parameters
    ----------
    ds : xarray.Dataset
        As made by :func:`build_engine_map` (vehicle-test fuel).
    fuel_lhv_MJ_per_kg, map_fuel_lhv_MJ_per_kg : float
        Lower heating values of the grid's fuel and of the map fuel [MJ/kg].
    max_torque : pandas.DataFrame
        The max-torque curve points (``speed_rpm``, ``torque_Nm``).
    firing_speed_range_rpm : (float, float)
        Measured speed span: min BSFC is sought only inside it and at or
        below max torque, never in the extrapolated margins.

    Returns
    -------
    dict
        ``peak_torque_Nm``, ``peak_torque_speed_rpm``, ``peak_power_kW``,
        ``peak_power_speed_rpm``, ``min_bsfc_g_per_kWh`` (vehicle fuel),
        ``min_bsfc_map_fuel_g_per_kWh``, ``min_bsfc_speed_rpm``,
        ``min_bsfc_torque_Nm``, ``peak_efficiency``.

    Notes
    -----
    Power along the curve, linear in speed between its points, is evaluated
    every 1 rpm: :math:`P = T_{max}(n) \\, 2\\pi n / 60`. Efficiency:
    :math:`\\eta = 3600 / (BSFC \\cdot LHV)`, the same in either fuel since
    the conversion is by energy.
    """
    cs = max_torque["speed_rpm"].to_numpy(float)
    ct = max_torque["torque_Nm"].to_numpy(float)
    i = int(np.argmax(ct))
    n = np.arange(math.ceil(cs.min()), math.floor(cs.max()) + 1, 1.0)
    p = np.interp(n, cs, ct) * n * RPM_TO_RADPS
    j = int(np.argmax(p))
    s = ds["speed_rpm"].to_numpy()
    t = ds["torque_Nm"].to_numpy()
    b = ds["bsfc_g_per_kWh"].to_numpy().copy()
    inside = ((s[:, None] >= firing_speed_range_rpm[0]) & (s[:, None] <= firing_speed_range_rpm[1])
              & (t[None, :] <= ds["max_torque_Nm"].to_numpy()[:, None]) & np.isfinite(b))
    b[~inside] = np.inf
    k = np.unravel_index(int(np.argmin(b)), b.shape)
    bmin = float(b[k])
    return {
        "peak_torque_Nm": float(ct[i]),
        "peak_torque_speed_rpm": float(cs[i]),
        "peak_power_kW": float(p[j] / 1000.0),
        "peak_power_speed_rpm": float(n[j]),
        "min_bsfc_g_per_kWh": bmin,
        "min_bsfc_map_fuel_g_per_kWh": float(bmin * fuel_lhv_MJ_per_kg / map_fuel_lhv_MJ_per_kg),
        "min_bsfc_speed_rpm": float(s[k[0]]),
        "min_bsfc_torque_Nm": float(t[k[1]]),
        "peak_efficiency": brake_efficiency(bmin, fuel_lhv_MJ_per_kg),
    }


def engine_attributes(
    result: EngineMap,
    *,
    title: str,
    vehicle: str,
    fuel_name: str,
    fuel_lhv_MJ_per_kg: float,
    map_fuel_name: str,
    map_fuel_lhv_MJ_per_kg: float,
    idle_speed_rpm: float,
    idle_fuel_map_g_per_s: float,
    engine_inertia_kgm2: float,
    total_inertia_kgm2: float,
    displacement_L: float,
    full_load_throttle_pct: float,
    key_numbers_: dict[str, float],
) -> dict:
    """The global attributes of ``engine.nc``: what the simulator and the report read besides the tables.

    Parameters
    ----------
    result : EngineMap
        As made by :func:`build_engine_map`.
    title, vehicle : str
        Dataset title and the kit's vehicle name.
    fuel_name, fuel_lhv_MJ_per_kg : str, float
        The vehicle-test fuel the grid is in, and its LHV [MJ/kg].
    map_fuel_name, map_fuel_lhv_MJ_per_kg : str, float
        The engine-dyno fuel, and its LHV [MJ/kg].
    idle_speed_rpm : float
        Idle speed [rpm].
    idle_fuel_map_g_per_s : float
        Idle fuel on the map basis, map fuel [g/s] (stored in the vehicle
        fuel).
    engine_inertia_kgm2, total_inertia_kgm2 : float
        Engine alone, and engine with the converter impeller [kg m2].
    displacement_L : float
        Displacement [L].
    full_load_throttle_pct : float
        The car's full-load throttle [%].
    key_numbers_ : dict
        :func:`key_numbers` of the dataset.

    Returns
    -------
    dict
        Flat attributes (strings and numbers; the max-torque points as JSON).
    """
    curve = result.max_torque
    return {
        "title": title,
        "vehicle": vehicle,
        "fuel_name": fuel_name,
        "fuel_lhv_MJ_per_kg": float(fuel_lhv_MJ_per_kg),
        "map_fuel_name": map_fuel_name,
        "map_fuel_lhv_MJ_per_kg": float(map_fuel_lhv_MJ_per_kg),
        "idle_speed_rpm": float(idle_speed_rpm),
        "idle_fuel_g_per_s": float(convert_fuel_by_energy(idle_fuel_map_g_per_s, map_fuel_lhv_MJ_per_kg,
                                                          fuel_lhv_MJ_per_kg)),
        "inertia_kgm2": float(engine_inertia_kgm2),
        "inertia_total_kgm2": float(total_inertia_kgm2),
        "displacement_L": float(displacement_L),
        "full_load_throttle_pct": float(full_load_throttle_pct),
        "surface_fit_degree": int(result.degree_used),
        "max_torque_points_json": json.dumps(
            [{"speed_rpm": float(s), "torque_Nm": float(t), "source": src}
             for s, t, src in zip(curve["speed_rpm"], curve["torque_Nm"], curve["source"])],
            sort_keys=True),
        **{k: float(v) for k, v in key_numbers_.items()},
    }


def kit_engine_map(kit, map_df: pd.DataFrame, wot_df: pd.DataFrame | None, *, inertia: dict, grid: dict,
                   fuel_meter_ratio: float | None = None, **files):
    """``engine.nc`` of a kit as the ``engine_map`` rule makes it: the map, its key numbers and attributes.

    Parameters
    ----------
    kit : Kit
        The vehicle's kit (engine and fuel settings of ``vehicle.yaml``).
    map_df, wot_df : DataFrame
        ``engine_map`` and ``wot_dyno`` as read (or resampled, ``pipeline.uncertainty.resampling``).
    inertia : dict
        ``parts/inertia.json``'s ``inertia`` record (``engine_kgm2``, ``total_kgm2``) [kg m²].
    grid : dict
        The rule's gridding parameters (``config engine``).
    fuel_meter_ratio : float, optional
        Meter over bag fuel [-], when the idle fuel was read by the fuel meter.
    **files
        ``file`` and ``wot_file`` named in the events.

    Returns
    -------
    tuple
        ``(result, key_numbers, idle_fuel_map_g_per_s)``: the :func:`build_engine_map` result, its
        dataset's attributes set (:func:`engine_attributes`), :func:`key_numbers`, and the idle fuel
        on the map's basis [g/s].
    """
    eng = kit.config.engine
    fuels = kit.config.fuels
    map_fuel, veh_fuel = fuels[eng.map_fuel.value], fuels["vehicle"]
    idle = eng.idle_fuel_g_per_s
    idle_map = idle_fuel_on_map_basis(idle.value, instrument=idle.instrument,
                                      fuel_lhv_MJ_per_kg=fuels[idle.fuel].lhv_MJ_per_kg.value,
                                      map_fuel_lhv_MJ_per_kg=map_fuel.lhv_MJ_per_kg.value,
                                      fuel_meter_ratio=fuel_meter_ratio)
    r = build_engine_map(map_df, wot_df, idle_speed_rpm=eng.idle_speed_rpm.value, idle_fuel_map_g_per_s=idle_map,
                         full_load_throttle_pct=eng.full_load_throttle_pct.value,
                         map_fuel_lhv_MJ_per_kg=map_fuel.lhv_MJ_per_kg.value,
                         vehicle_fuel_lhv_MJ_per_kg=veh_fuel.lhv_MJ_per_kg.value, **files, **grid)
    firing = map_df.loc[map_df["kind"].astype(str) != "motoring", "speed_rpm"]
    keys = key_numbers(r.dataset, fuel_lhv_MJ_per_kg=veh_fuel.lhv_MJ_per_kg.value,
                       map_fuel_lhv_MJ_per_kg=map_fuel.lhv_MJ_per_kg.value, max_torque=r.max_torque,
                       firing_speed_range_rpm=(float(firing.min()), float(firing.max())))
    r.dataset.attrs.update(engine_attributes(
        r, title=f"{kit.config.name}: engine fuel map and torque curves", vehicle=kit.vehicle,
        fuel_name=veh_fuel.name, fuel_lhv_MJ_per_kg=veh_fuel.lhv_MJ_per_kg.value, map_fuel_name=map_fuel.name,
        map_fuel_lhv_MJ_per_kg=map_fuel.lhv_MJ_per_kg.value, idle_speed_rpm=eng.idle_speed_rpm.value,
        idle_fuel_map_g_per_s=idle_map, engine_inertia_kgm2=inertia["engine_kgm2"],
        total_inertia_kgm2=inertia["total_kgm2"], displacement_L=eng.displacement_L.value,
        full_load_throttle_pct=eng.full_load_throttle_pct.value, key_numbers_=keys))
    return r, keys, idle_map
