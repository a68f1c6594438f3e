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

This module is the build: the five steps (:func:`prepare_points`,
:func:`grid_extent`, :func:`scattered_points`, :func:`grid_fuel`,
:func:`engine_dataset`), :func:`build_engine_map` that runs them, the key
numbers and ``engine.nc``'s attributes, and :func:`kit_engine_map`, the
rule's call. The methods it runs are its neighbours, one concern each:
``checks`` (the raw map, derated full load), ``curves`` (max torque,
motoring), ``surfaces`` (the loose and Willans surfaces, extrapolation),
``gridding`` (axes, edge points, the gridding methods and their registry),
``fuels`` (conversion by energy, the idle point's basis, BSFC) and
``coverage`` (the hull of the measured points, where the map interpolates).

Every function of the package takes arrays, floats or DataFrames with the canonical
``engine_map.csv`` / ``wot_dyno.csv`` column names (index = 1-based file line,
as :func:`pipeline.kit.readers.read` gives them), never a configuration object.

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
Using ALPHA.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.provenance import Event
from pipeline.units import RPM_TO_RADPS
from pipeline.derive.engine_map.fuels import (brake_efficiency, bsfc_g_per_kWh, convert_fuel_by_energy,
                                             idle_fuel_on_map_basis)
from pipeline.derive.engine_map.checks import check_engine_map, drop_derated_full_load
from pipeline.derive.engine_map.coverage import measured_region, region_attributes
from pipeline.derive.engine_map.curves import curve_on_axis, max_torque_curve, motoring_curve
from pipeline.derive.engine_map.surfaces import _fuel_per_rev, extrapolate_fuel, fit_fuel_surface, fit_willans_surface
from pipeline.derive.engine_map.gridding import _surfaces_taken, edge_points, grid_axes, gridding_function


@dataclasses.dataclass(frozen=True)
class KitEngine:
    """What the method takes from the kit: the idle point, the full-load throttle and the two fuels.

    Attributes
    ----------
    idle_speed_rpm : float
        Idle speed [rpm].
    idle_fuel_map_g_per_s : float
        Idle fuel rate on the map basis (see :func:`~pipeline.derive.engine_map.fuels.idle_fuel_on_map_basis`)
        [g/s].
    full_load_throttle_pct : float
        The car's own full-load throttle [%].
    map_fuel_lhv_MJ_per_kg, vehicle_fuel_lhv_MJ_per_kg : float
        Lower heating values of the map fuel and the vehicle-test fuel [MJ/kg].
    """

    idle_speed_rpm: float
    idle_fuel_map_g_per_s: float
    full_load_throttle_pct: float
    map_fuel_lhv_MJ_per_kg: float
    vehicle_fuel_lhv_MJ_per_kg: float


@dataclasses.dataclass(frozen=True)
class GridSettings:
    """The method's settings: the workflow's ``engine`` block, whose fields hold the defaults.

    Made from ``EngineConfig.grid_params()`` (:mod:`pipeline.workflow.config`), the dict the
    ``engine_map`` rule passes through ``params:``: ``GridSettings(**grid_params)``.

    Attributes
    ----------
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
        Degree of the loose surface (see :func:`~pipeline.derive.engine_map.surfaces.fit_fuel_surface`).
    edge_points_per_side : int
        Estimated points per grid side (see :func:`~pipeline.derive.engine_map.gridding.edge_points`).
    n_neighbours : int
        Neighbours for the max-torque fuel extrapolation (see
        :func:`~pipeline.derive.engine_map.surfaces.extrapolate_fuel`).
    throttle_tolerance_pct : float
        See :func:`~pipeline.derive.engine_map.checks.drop_derated_full_load` [%].
    idle_torque_Nm : float
        Brake torque of the idle point [Nm] (0: idling unloaded).
    wot_merge_tol_rpm : float
        See :func:`~pipeline.derive.engine_map.curves.max_torque_curve` [rpm].
    gridding_method : str
        How the scattered fuel is put on the grid: a name of
        :data:`~pipeline.derive.engine_map.gridding.GRIDDING_METHODS` (``delaunay_linear``, the study's).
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
    """

    speed_step_rpm: float
    torque_step_Nm: float
    idle_margin_frac: float
    speed_margin_frac: float
    torque_margin_frac: float
    fit_degree: int
    edge_points_per_side: int
    n_neighbours: int
    throttle_tolerance_pct: float
    idle_torque_Nm: float
    wot_merge_tol_rpm: float
    gridding_method: str
    motoring_anchors: bool = True
    fit_motoring: bool = True
    per_rev: bool = True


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


def build_engine_map(map_df: pd.DataFrame, wot_df: pd.DataFrame | None, engine: KitEngine, grid: GridSettings, *,
                     file: str = "engine_map.csv", wot_file: str = "wot_dyno.csv"):
    """Grid an engine's fuel map and its torque curves (the whole method, its five steps in turn).

    Parameters
    ----------
    map_df : pandas.DataFrame
        ``engine_map.csv`` (canonical columns, index = file line), map fuel.
    wot_df : pandas.DataFrame or None
        ``wot_dyno.csv`` full-pedal points, or ``None``.
    engine : KitEngine
        The kit's idle point, full-load throttle and fuels.
    grid : GridSettings
        The workflow's settings of the method (``EngineConfig.grid_params()``).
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
    gridding_function(grid.gridding_method)  # an unknown name fails before any work
    prepared = prepare_points(map_df, wot_df, idle_speed_rpm=engine.idle_speed_rpm,
                              idle_fuel_map_g_per_s=engine.idle_fuel_map_g_per_s, idle_torque_Nm=grid.idle_torque_Nm,
                              full_load_throttle_pct=engine.full_load_throttle_pct,
                              throttle_tolerance_pct=grid.throttle_tolerance_pct, n_neighbours=grid.n_neighbours,
                              wot_merge_tol_rpm=grid.wot_merge_tol_rpm, file=file, wot_file=wot_file)
    extent = grid_extent(prepared, idle_speed_rpm=engine.idle_speed_rpm, speed_step_rpm=grid.speed_step_rpm,
                         torque_step_Nm=grid.torque_step_Nm, idle_margin_frac=grid.idle_margin_frac,
                         speed_margin_frac=grid.speed_margin_frac, torque_margin_frac=grid.torque_margin_frac,
                         file=file)
    pts, degree_used, point_events, surfaces = scattered_points(
        prepared, extent, fit_degree=grid.fit_degree, edge_points_per_side=grid.edge_points_per_side,
        motoring_anchors=grid.motoring_anchors, fit_motoring=grid.fit_motoring, file=file)
    fuel_map = grid_fuel(pts, extent, gridding_method=grid.gridding_method, per_rev=grid.per_rev, surfaces=surfaces)
    ds = engine_dataset(fuel_map, extent, map_fuel_lhv_MJ_per_kg=engine.map_fuel_lhv_MJ_per_kg,
                        vehicle_fuel_lhv_MJ_per_kg=engine.vehicle_fuel_lhv_MJ_per_kg)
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
        Flat attributes (strings and numbers; the max-torque points and the measured points' hull
        as JSON, :mod:`pipeline.derive.engine_map.coverage`).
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
        # where the map interpolates between measured points (the report's share of fuel outside it)
        **region_attributes(measured_region(result.points)),
    }


def kit_engine_map(kit, map_df: pd.DataFrame, wot_df: pd.DataFrame | None, *, inertia: dict, grid: GridSettings,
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
    grid : GridSettings
        The rule's gridding settings (``config engine``).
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
    engine = KitEngine(idle_speed_rpm=eng.idle_speed_rpm.value, idle_fuel_map_g_per_s=idle_map,
                       full_load_throttle_pct=eng.full_load_throttle_pct.value,
                       map_fuel_lhv_MJ_per_kg=map_fuel.lhv_MJ_per_kg.value,
                       vehicle_fuel_lhv_MJ_per_kg=veh_fuel.lhv_MJ_per_kg.value)
    r = build_engine_map(map_df, wot_df, engine, grid, **files)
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
