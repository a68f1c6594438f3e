"""Smooth fuel surfaces through the scattered points: the loose polynomial, the Willans surface, and the
extrapolation of fuel onto the new max-torque curve.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pipeline.errors import PipelineError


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
