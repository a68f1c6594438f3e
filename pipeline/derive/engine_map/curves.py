"""The engine's torque curves: max torque (chassis-dyno full pedal and the stand's full load) and motoring,
and a curve on the grid's speed axis.
"""

from __future__ import annotations


import numpy as np
import pandas as pd

from pipeline.errors import PipelineError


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
