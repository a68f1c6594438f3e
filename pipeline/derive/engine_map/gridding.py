"""Gridding scattered fuel: the grid's axes and edge points, one function per gridding method, and their
registry (:data:`GRIDDING_METHODS`, config ``engine.gridding_method``).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable

import numpy as np
from scipy.interpolate import CloughTocher2DInterpolator, LinearNDInterpolator
from scipy.spatial import QhullError

from pipeline.errors import PipelineError
from pipeline.units import RPM_TO_RADPS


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
