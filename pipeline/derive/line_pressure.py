"""Line pressure against engine torque, per gear, from the in-car log.

The transmission's spin losses depend on line pressure, and the car sets its
line pressure by gear and load. A pressure sensor logged in the car over the
drive cycles gives, per gear, one curve of pressure against engine torque; the
spin losses are then taken at that pressure. Stops with the brake applied in
the lowest gear have their own (low) pressure and are kept out of that gear's
curve.

The curve is stored as piecewise-linear breakpoints and is constant beyond
its ends (:func:`line_pressure_bar`), so any consumer evaluates it the same way.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import Event

__all__ = ["braked_stop_mask", "breakpoints_for", "fit_piecewise_linear", "line_pressure_bar", "line_pressure_fit",
           "pressure_for_gear"]


def breakpoints_for(x, n_breakpoints: int = 10) -> np.ndarray:
    """Breakpoint positions for a piecewise-linear fit of samples at x.

    Parameters
    ----------
    x : array_like
        Sample abscissae (engine torque [Nm]).
    n_breakpoints : int, optional
        Number of evenly spaced breakpoints from the lowest to the highest
        sample, ends included.

    Returns
    -------
    ndarray
        Strictly increasing breakpoints.

    Notes
    -----
    Evenly spaced (a log clusters at idle and coasting, so quantiles would
    leave the gaps between clusters without a breakpoint), plus one at 0
    when the samples span it: the controller's drive/coast boundary, where
    the pressure's dependence on torque typically changes (a uniform one
    within an eighth of the spacing of 0 gives way to it). While an interval
    holds fewer than max(3, 0.5 % of the samples), an interior breakpoint
    next to it is dropped (its value would be undetermined): across a gap in
    the log the curve is a straight line.
    """
    x = np.asarray(x, dtype=float)
    lo, hi = float(x.min()), float(x.max())
    if hi <= lo:
        return np.array([lo])
    n = max(2, int(n_breakpoints))
    knots = np.linspace(lo, hi, n)
    if lo < 0.0 < hi:
        spacing = (hi - lo) / (n - 1)
        knots = np.sort(np.concatenate([knots[np.abs(knots) > spacing / 8.0], [0.0]]))
    # an interval with (almost) no samples leaves its breakpoints undetermined: merge it with a
    # neighbour by dropping the interior breakpoint whose two intervals hold the fewest samples
    min_count = max(3, int(0.005 * x.size))
    while knots.size > 2:
        counts, _ = np.histogram(x, knots)
        i = int(np.argmin(counts))
        if counts[i] >= min_count:
            break
        cands = [k for k in (i, i + 1) if 0 < k < knots.size - 1]
        k = min(cands, key=lambda j: counts[j - 1] + counts[j])
        knots = np.delete(knots, k)
    return knots


def fit_piecewise_linear(x, y, n_breakpoints: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Continuous piecewise-linear least-squares fit.

    Parameters
    ----------
    x, y : array_like
        Samples (engine torque [Nm], line pressure [bar]).
    n_breakpoints : int, optional
        See :func:`breakpoints_for`.

    Returns
    -------
    x_knots, y_knots : ndarray
        Breakpoints, strictly increasing in x.

    Notes
    -----
    With the breakpoints :math:`x_k` of :func:`breakpoints_for` and hat
    functions :math:`\\phi_k` (1 at :math:`x_k`, 0 at its neighbours), the
    fit is :math:`\\hat y(x) = \\sum_k y_k \\phi_k(x)` and the :math:`y_k`
    solve the linear least-squares problem
    :math:`\\min \\sum_i (y_i - \\hat y(x_i))^2`.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    knots = breakpoints_for(x, n_breakpoints)
    if knots.size == 1:
        return knots, np.array([float(np.mean(y))])
    basis = np.column_stack([np.interp(x, knots, np.eye(knots.size)[k]) for k in range(knots.size)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return knots, coef


def line_pressure_bar(engine_torque_Nm, torque_knots_Nm, pressure_knots_bar):
    """Evaluate a stored line-pressure curve.

    Parameters
    ----------
    engine_torque_Nm : array_like
        Engine torque [Nm].
    torque_knots_Nm, pressure_knots_bar : array_like
        The curve's breakpoints (``engine_torque_Nm``, ``line_pressure_bar``
        of one gear in ``vehicle.json``).

    Returns
    -------
    ndarray or float
        Line pressure [bar]: linear between breakpoints, constant beyond the
        ends.
    """
    return np.interp(engine_torque_Nm, np.asarray(torque_knots_Nm, float), np.asarray(pressure_knots_bar, float))


def pressure_for_gear(part: dict, gear: int, engine_torque_Nm):
    """Line pressure [bar] of one gear from a ``line_pressure`` entry of ``vehicle.json``.

    Parameters
    ----------
    part : dict
        The ``line_pressure`` value (``{"<gear>": {...}, "brake_at_stop_bar": x}``).
    gear : int
        Gear, 1-based.
    engine_torque_Nm : array_like
        Engine torque [Nm].
    """
    c = part[str(int(gear))]
    return line_pressure_bar(engine_torque_Nm, c["engine_torque_Nm"], c["line_pressure_bar"])


def braked_stop_mask(gear, brake, engine_torque_Nm) -> np.ndarray:
    """Samples of a braked stop: gear 1, brake applied, engine torque >= 0 (see :func:`line_pressure_fit`)."""
    return (np.asarray(gear) == 1) & (np.asarray(brake) == 1) & (np.asarray(engine_torque_Nm, float) >= 0)


def line_pressure_fit(df: pd.DataFrame, n_gears: int, *, n_breakpoints: int,
                      file: str = "line_pressure.csv") -> tuple[dict, list[Event]]:
    """One line-pressure curve per gear, and the braked-stop pressure.

    Parameters
    ----------
    df : DataFrame
        ``line_pressure.csv``: ``time_s, gear, engine_torque_Nm,
        line_pressure_bar, brake``, file line as index.
    n_gears : int
        Forward gears of the kit (1..n_gears).
    n_breakpoints : int
        Breakpoints per curve (:func:`fit_piecewise_linear`).
    file : str, optional
        Named in errors and events.

    Returns
    -------
    part : dict
        ``{"line_pressure": {"<gear>": {"engine_torque_Nm": [...],
        "line_pressure_bar": [...]}, "brake_at_stop_bar": x}}``.
    events : list of Event
        Braked-stop samples set aside; gears the log never visits (their
        curve is the fit over all gears, an estimate).

    Raises
    ------
    KitError
        Non-finite values, gears outside 1..n_gears, brake not 0/1.
    PipelineError
        No samples at all outside braked stops.

    Notes
    -----
    Braked stops are the samples in gear 1 with the brake applied and the
    engine torque not negative (at a stop the idling engine drives the
    converter against the held turbine; a braked deceleration back-drives
    the engine, and those samples stay in the gear's curve). Their pressure
    is the median of those samples (robust to the brief spikes at brake
    release). Without any, the value is the gear-1 curve at its lowest
    torque and an event says so.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (line pressure by gear and load; low at a braked stop).
    """
    events: list[Event] = []
    for col in ("engine_torque_Nm", "line_pressure_bar"):
        x = df[col].to_numpy(dtype=float)
        bad = ~np.isfinite(x)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise KitError(file, "a finite number", column=col, line=int(df.index[i]), found=float(x[i]))
    gear = df["gear"].to_numpy()
    bad = ~np.isin(gear, np.arange(1, n_gears + 1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise KitError(file, f"a gear 1..{n_gears}", column="gear", line=int(df.index[i]), found=gear[i])
    brake = df["brake"].to_numpy()
    bad = ~np.isin(brake, [0, 1])
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise KitError(file, "brake 0 or 1", column="brake", line=int(df.index[i]), found=brake[i])
    torque = df["engine_torque_Nm"].to_numpy(dtype=float)
    stop = braked_stop_mask(gear, brake, torque)
    pressure = df["line_pressure_bar"].to_numpy(dtype=float)
    if (~stop).sum() == 0:
        raise PipelineError(file, "samples outside braked stops to fit line pressure against torque")
    curves: dict[str, dict] = {}
    all_knots = fit_piecewise_linear(torque[~stop], pressure[~stop], n_breakpoints)
    for g in range(1, n_gears + 1):
        sel = (gear == g) & ~stop
        if sel.sum() == 0:
            kx, ky = all_knots
            events.append(Event("estimated", f"line pressure in gear {g}",
                                f"{file} has no samples in gear {g}: the fit over all gears is used", {}))
        else:
            kx, ky = fit_piecewise_linear(torque[sel], pressure[sel], n_breakpoints)
        curves[str(g)] = {"engine_torque_Nm": kx.tolist(), "line_pressure_bar": ky.tolist()}
    if stop.any():
        brake_bar = float(np.median(pressure[stop]))
        events.append(Event("dropped", f"{file}: {int(stop.sum())} samples in gear 1 with the brake applied "
                                       "and engine torque >= 0 (braked stops)",
                            "braked stops have their own line pressure (brake_at_stop_bar), not part of the "
                            "gear-1 curve", {"n_samples": int(stop.sum()), "brake_at_stop_bar": brake_bar}))
    else:
        c = curves["1"]
        brake_bar = float(c["line_pressure_bar"][0])
        events.append(Event("estimated", "brake_at_stop_bar",
                            f"{file} has no braked stop in gear 1: the gear-1 curve at its lowest torque", {}))
    return {"line_pressure": {**curves, "brake_at_stop_bar": brake_bar}}, events
