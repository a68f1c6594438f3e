"""Torque converter: K factor and torque ratio against speed ratio.

The stand drives the impeller at a fixed speed and sweeps the turbine speed
(speed ratio SR = turbine / impeller speed) with the converter unlocked, in
the drive direction only. This module turns those points into one table on a
speed-ratio axis from 0 to 2 that a simulator can use in both directions:

* SR in [0, 1]: drive (impeller faster). Below the lowest tested SR the
  curves are extrapolated from the low-SR end of the data.
* SR in (1, 2]: back-drive (turbine faster: coasting). No stand data exist;
  the curves follow the study's rule: torque ratio constant, K the drive K
  mirrored about SR 1 and raised by a gain.
* SR = 1 (coupling, no torque transmitted): K large but finite so a solver
  stays stable, a multiple of the highest drive K.

K is stored normalised by its stall value (SR 0), so another converter of the
same design can be modelled by a new stall K alone.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import Event

__all__ = ["k_factor", "extrapolate_low_speed_ratio", "mirror_backdrive", "converter_table"]

#: why the curves are extended to stall as they are (the reason of the ``extrapolated`` event)
_WHY_STALL = (" (K flat at stall; the torque ratio close to linear in SR from stall, as the stator's reaction "
              "torque falls with turbine speed: docs/driveline.md)")


def k_factor(speed_rpm, torque_Nm):
    """Capacity (K) factor of a converter pump.

    Parameters
    ----------
    speed_rpm : array_like
        Impeller (input) speed [rpm].
    torque_Nm : array_like
        Impeller (input) torque [Nm], > 0.

    Returns
    -------
    ndarray
        K factor [rpm/sqrt(Nm)].

    Notes
    -----
    .. math:: K = \\frac{n_{imp}}{\\sqrt{T_{imp}}}

    At a given speed ratio K is constant for a converter: the pump absorbs a
    torque proportional to the square of its speed.
    """
    return np.asarray(speed_rpm, dtype=float) / np.sqrt(np.asarray(torque_Nm, dtype=float))


def extrapolate_low_speed_ratio(sr_data, y_data, sr_out, *, span: float, degree: int,
                                even: bool = False, file: str = "torque_converter.csv"):
    """Extend a curve to speed ratios below the tested range by a polynomial fit.

    Parameters
    ----------
    sr_data, y_data : array_like
        Tested speed ratios and values (K [rpm/sqrt(Nm)] or torque ratio [-]).
    sr_out : array_like
        Speed ratios to evaluate, below the tested range [-].
    span : float
        Width of speed ratio, from the lowest tested one up, whose points are
        fitted [-].
    degree : int
        Polynomial degree (1: straight-line extension); in :math:`SR^2` when
        ``even``.
    even : bool, optional
        Fit a polynomial in :math:`SR^2`: zero slope at stall.
    file : str, optional
        Named in errors.

    Returns
    -------
    values : ndarray
        The fitted curve at ``sr_out``.
    coefficients : ndarray
        Polynomial coefficients, highest power first (of :math:`SR^2` when
        ``even``).

    Notes
    -----
    Least squares :math:`y \\approx \\sum_k c_k\\, SR^k` (or
    :math:`\\sum_k c_k\\, SR^{2k}`) over
    :math:`SR_{min} \\le SR \\le SR_{min} + span`.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (data below SR 0.35 extrapolated from the higher-SR data).
    """
    sr = np.asarray(sr_data, dtype=float)
    y = np.asarray(y_data, dtype=float)
    sel = sr <= sr.min() + span + 1e-12
    if sel.sum() < degree + 1:
        raise PipelineError(file, f"at least {degree + 1} tested speed ratios within {span} of the lowest "
                                  f"({sr.min():.3f}) to extrapolate towards stall, found {int(sel.sum())}")
    power = 2.0 if even else 1.0
    coef = np.polyfit(sr[sel] ** power, y[sel], degree)
    return np.polyval(coef, np.asarray(sr_out, dtype=float) ** power), coef


def mirror_backdrive(speed_ratio, k_drive, *, gain: float):
    """Back-drive K from the drive K mirrored about SR 1.

    Parameters
    ----------
    speed_ratio : array_like
        Back-drive speed ratios, in (1, 2] [-].
    k_drive : callable
        Drive K as a function of speed ratio in [0, 1) [rpm/sqrt(Nm)].
    gain : float
        Back-drive K per mirrored drive K [-].

    Returns
    -------
    ndarray
        Back-drive K [rpm/sqrt(Nm)].

    Notes
    -----
    .. math:: K(1 + x) = g \\cdot K(1 - x), \\quad 0 < x \\le 1

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (back-drive K mirrored and raised 70 %).
    """
    sr = np.asarray(speed_ratio, dtype=float)
    return gain * np.asarray(k_drive(2.0 - sr), dtype=float)


def _tested_points(df: pd.DataFrame, min_torque_fraction: float,
                   file: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[Event]]:
    """Checked stand points, averaged per speed ratio: ``(speed ratio, K, torque ratio, events)``."""
    events: list[Event] = []
    sr = df["speed_ratio"].to_numpy(dtype=float)
    n_in = df["input_speed_rpm"].to_numpy(dtype=float)
    t_in = df["input_torque_Nm"].to_numpy(dtype=float)
    t_out = df["output_torque_Nm"].to_numpy(dtype=float)
    for col, x, ok, what in (("speed_ratio", sr, (sr >= 0) & (sr <= 1), "a drive speed ratio in [0, 1]"),
                             ("input_speed_rpm", n_in, n_in > 0, "impeller speed > 0 rpm"),
                             ("input_torque_Nm", t_in, t_in > 0, "impeller torque > 0 Nm in drive")):
        bad = ~(np.isfinite(x) & ok)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise KitError(file, what, column=col, line=int(df.index[i]), found=float(x[i]))
    keep = t_in >= min_torque_fraction * t_in.max()
    if (~keep).any():
        events.append(Event("dropped", f"{file} lines {', '.join(str(int(x)) for x in df.index[~keep])}",
                            f"impeller torque below {min_torque_fraction:g} x the largest "
                            f"({min_torque_fraction * t_in.max():.2f} Nm): K undefined near coupling",
                            {"speed_ratio": sr[~keep], "input_torque_Nm": t_in[~keep]}))
    pts = pd.DataFrame({"sr": np.round(sr[keep], 9), "k": k_factor(n_in[keep], t_in[keep]),
                        "tr": t_out[keep] / t_in[keep]}).groupby("sr", sort=True).mean()
    if len(pts) < 2:
        raise PipelineError(file, f"at least two speed ratios with usable torque, found {len(pts)}")
    sr_t = pts.index.to_numpy(dtype=float)
    k_t = pts["k"].to_numpy()
    tr_t = pts["tr"].to_numpy()
    return sr_t, k_t, tr_t, events


def _converter_dataset(grid, k, tr, tested, attrs: dict) -> xr.Dataset:
    """The converter table on its speed-ratio axis, with CF attributes."""
    stall = attrs["stall_k_factor"]
    ds = xr.Dataset(
        {
            "k_factor_norm": ("speed_ratio", k / stall, {"units": "1", "long_name": "K factor / K factor at stall"}),
            "torque_ratio": ("speed_ratio", tr, {"units": "1", "long_name": "turbine torque / impeller torque"}),
            "k_factor": ("speed_ratio", k, {"units": "rpm/sqrt(Nm)",
                                            "long_name": "impeller speed / sqrt(impeller torque)"}),
            "tested": ("speed_ratio", tested, {"units": "1", "long_name": "1 where interpolated from stand data"}),
        },
        coords={"speed_ratio": ("speed_ratio", grid, {"units": "1",
                                                      "long_name": "turbine speed / impeller speed "
                                                                   "(<= 1 drive, > 1 back-drive)"})},
        attrs=attrs,
    )
    return ds


def _coupling_and_backdrive(grid, cap, tr, sr_t, tr_t, hi, k_coupling, highest_drive_k, *, coupling_k_multiple,
                            backdrive_k_gain, backdrive_torque_ratio):
    """K on the whole axis from the drive capacity: the coupling point at SR 1, then the mirrored back-drive."""
    i_one = len(cap) - 1
    events = []
    cap[i_one] = 1.0 / k_coupling**2
    k = np.empty_like(grid)
    k[: i_one + 1] = 1.0 / np.sqrt(cap)
    k[i_one] = k_coupling
    tr[i_one] = np.interp(1.0, sr_t, tr_t) if sr_t.max() >= 1.0 else np.interp(hi, sr_t, tr_t)
    events.append(Event("added", "speed ratio 1 (coupling)",
                        f"K = {coupling_k_multiple:g} x the highest tested drive K, large but finite for a stable "
                        "solver", {"k_factor": k_coupling, "highest_drive_k": highest_drive_k}))
    back = grid > 1.0
    drive_k = k[: i_one + 1].copy()
    # the mirror of a grid point above 1 is a grid point below 1: index arithmetic is exact
    k[back] = backdrive_k_gain * drive_k[::-1][1:]
    tr[back] = backdrive_torque_ratio
    events.append(Event("added", f"speed ratio above 1 to {grid[-1]:g} (back-drive)",
                        f"no back-drive tests: K mirrored about SR 1 x {backdrive_k_gain:g}, "
                        f"torque ratio {backdrive_torque_ratio:g}", {}))
    return k, tr, events


def hold_efficiency_at_most_one(speed_ratio, torque_ratio) -> list[Event]:
    """Hold the drive torque ratio where the converter would create energy; returns the event (if any).

    Parameters
    ----------
    speed_ratio : ndarray
        Increasing grid [-].
    torque_ratio : ndarray
        Torque ratio on it [-]; changed in place.

    Notes
    -----
    A converter never creates energy: drive efficiency :math:`TR \\cdot SR \\le 1`
    wherever the simulator interpolates TR linearly. Each node is held at
    :math:`1/SR`; then on a segment
    :math:`[SR_i, SR_{i+1}]` where it does not hold (:math:`TR(s) s` is quadratic:
    its largest value is at an end or its vertex), both ends are held at
    :math:`1/SR_{i+1}`: TR is then below :math:`1/SR` on the whole segment, and
    lowering an end only lowers the next segment. TR at SR 1 is at most 1. Stand
    points near coupling (their scatter) can exceed it.
    """
    grid, tr = speed_ratio, torque_ratio
    before = tr.copy()
    nodes = (grid > 0.0) & (grid <= 1.0)
    tr[nodes] = np.minimum(tr[nodes], 1.0 / grid[nodes])
    for i in np.flatnonzero(grid[:-1] < 1.0):
        s0, s1 = grid[i], min(grid[i + 1], 1.0)
        slope = (np.interp(s1, grid, tr) - tr[i]) / (s1 - s0)
        # TR(s) s is quadratic on the segment: its largest value is at an end or at its vertex
        cand = [s0, s1]
        if slope < 0:
            cand.append(min(max(-(tr[i] - slope * s0) / (2 * slope), s0), s1))
        if max(s * (tr[i] + slope * (s - s0)) for s in cand) > 1.0 + 1e-12:
            tr[i] = min(tr[i], 1.0 / s1)
            if grid[i + 1] <= 1.0:
                tr[i + 1] = min(tr[i + 1], 1.0 / s1)
    at_one = np.isclose(grid, 1.0)
    tr[at_one] = np.minimum(tr[at_one], 1.0)
    over = tr != before
    if not over.any():
        return []
    event = Event("replaced", f"torque ratio at speed ratio {grid[over][0]:g} to {grid[over][-1]:g}",
                  "above 1 / (next speed ratio), so that a converter efficiency TR x SR above 1 (which "
                  "would create energy) cannot occur between grid points: held at that bound",
                  {"speed_ratio": grid[over].tolist(), "torque_ratio": before[over].tolist()})
    return [event]


def converter_table(
    df: pd.DataFrame,
    *,
    speed_ratio_step: float,
    fit_span: float,
    capacity_degree: int,
    torque_ratio_degree: int,
    min_torque_fraction: float,
    backdrive_torque_ratio: float,
    backdrive_k_gain: float,
    coupling_k_multiple: float,
    file: str = "torque_converter.csv",
) -> tuple[xr.Dataset, list[Event]]:
    """Drive and back-drive converter curves on one speed-ratio axis, 0 to 2.

    Parameters
    ----------
    df : DataFrame
        ``torque_converter.csv``: ``speed_ratio, input_speed_rpm,
        input_torque_Nm, output_torque_Nm``, file line as index.
    speed_ratio_step : float
        Grid step [-]; 1 must be a whole number of steps.
    fit_span : float
        Width of speed ratio above the lowest tested one whose points
        define the extrapolation towards stall [-].
    capacity_degree : int
        Degree of the polynomial in :math:`SR^2` fitted to the capacity
        :math:`1/K^2` for the extrapolation (1: :math:`a + c\\,SR^2`).
    torque_ratio_degree : int
        Degree of the polynomial in SR fitted to the torque ratio.
    min_torque_fraction : float
        Points whose input torque is below this fraction of the largest one
        are dropped: near coupling the torque is close to zero and K is
        dominated by noise.
    backdrive_torque_ratio : float
        Torque ratio for SR > 1 [-] (the kit's ``torque_converter.backdrive_torque_ratio``).
    backdrive_k_gain : float
        Back-drive K per mirrored drive K (:func:`mirror_backdrive`; the kit's
        ``torque_converter.backdrive_k_gain``).
    coupling_k_multiple : float
        K at SR 1 as a multiple of the highest tested drive K (the kit's
        ``torque_converter.coupling_k_multiple``).
    file : str, optional
        Named in errors and events.

    Returns
    -------
    ds : xarray.Dataset
        ``k_factor_norm(speed_ratio)`` [-], ``torque_ratio(speed_ratio)`` [-],
        ``k_factor(speed_ratio)`` [rpm/sqrt(Nm)], ``tested(speed_ratio)``
        (1 inside the tested range); attribute ``stall_k_factor``
        [rpm/sqrt(Nm)].
    events : list of Event
        Dropped points and every extrapolated or added region.

    Raises
    ------
    KitError
        Non-positive input speed or torque, or a speed ratio outside [0, 1].
    PipelineError
        Too few usable points, or a stall K that is not positive.

    Notes
    -----
    Tested points are averaged per speed ratio. Between them, and to
    extrapolate below the lowest, the curve is taken in the capacity
    :math:`C = T_{imp}/n_{imp}^2 = 1/K^2`, which is smooth in SR: the impeller
    torque of a converter is close to a quadratic form in impeller and
    turbine speed, :math:`T = a n_p^2 + b n_p n_t + c n_t^2`, so
    :math:`C(SR) = a + b\\,SR + c\\,SR^2` (Kotwicki), where K itself bends
    sharply towards coupling. C is interpolated linearly between tested
    points. Below them it is extended by a least-squares fit over the
    lowest ``fit_span`` of SR with no linear term, :math:`C = a + c\\,SR^2`
    (assumed: K flat at stall, :math:`dK/dSR = 0` at SR 0, as converter
    curves are; a slope fitted far from stall would be extrapolated over a
    third of the range); the torque ratio by a polynomial in SR.
    Between the highest tested SR below 1 and SR 1, C falls linearly to the
    coupling value (K = ``coupling_k_multiple`` x the highest tested K) and
    the torque ratio is held; the back-drive side follows
    :func:`mirror_backdrive` (so it mirrors those values too), with the
    torque ratio ``backdrive_torque_ratio``. Then
    :math:`K_{norm}(SR) = K(SR) / K(0)`.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (K normalised at stall; back-drive TR 0.98, K mirrored and
    raised 70 %; K at SR 1 = 7.5 x the highest drive K).
    A. J. Kotwicki, Dynamic Models for Torque Converter Equipped Vehicles,
    SAE 820393 (1982) (impeller torque quadratic in pump and turbine speed).
    """
    n_steps = 1.0 / speed_ratio_step
    if not (speed_ratio_step > 0 and abs(n_steps - round(n_steps)) < 1e-9):
        raise PipelineError(file, f"a speed-ratio step that divides 1 evenly, got {speed_ratio_step}")
    n_steps = int(round(n_steps))
    sr_t, k_t, tr_t, events = _tested_points(df, min_torque_fraction, file)
    below_one = sr_t < 1.0
    if not below_one.any():
        raise PipelineError(file, "a tested speed ratio below 1")
    k_coupling = coupling_k_multiple * k_t[below_one].max()

    grid = np.round(np.arange(2 * n_steps + 1) / n_steps, 12)
    i_one = n_steps
    drive = grid[: i_one + 1]
    cap_t = 1.0 / k_t**2
    cap = np.empty(i_one + 1)
    tr = np.empty_like(grid)
    lo, hi = sr_t.min(), sr_t[below_one].max()
    inside = (drive >= lo) & (drive <= hi)
    cap[inside] = np.interp(drive[inside], sr_t, cap_t)
    tr[: i_one + 1][inside] = np.interp(drive[inside], sr_t, tr_t)
    low = drive < lo
    if low.any():
        cap[low], ck = extrapolate_low_speed_ratio(sr_t, cap_t, drive[low], span=fit_span,
                                                   degree=capacity_degree, even=True, file=file)
        tr[: i_one + 1][low], ct = extrapolate_low_speed_ratio(sr_t, tr_t, drive[low], span=fit_span,
                                                               degree=torque_ratio_degree, file=file)
        if not np.all(cap[low] > 0):
            raise PipelineError(file, "a positive converter capacity (1/K^2) extrapolated towards stall; "
                                      "try a lower tc_capacity_degree or a wider tc_extrapolation_span")
        events.append(Event("extrapolated", f"speed ratio {drive[low][0]:g} to {drive[low][-1]:g} (below the "
                            f"lowest tested {lo:g})",
                            f"capacity 1/K^2 (degree {capacity_degree} in SR^2) and torque ratio (degree "
                            f"{torque_ratio_degree}) fitted in SR over {lo:g} to {lo + fit_span:g}{_WHY_STALL}",
                            {"capacity_coefficients": ck, "torque_ratio_coefficients": ct}))
    gap = (drive > hi) & (drive < 1.0)
    cap[gap] = np.interp(drive[gap], [hi, 1.0], [np.interp(hi, sr_t, cap_t), 1.0 / k_coupling**2])
    tr[: i_one + 1][gap] = np.interp(hi, sr_t, tr_t)
    if gap.any():
        events.append(Event("extrapolated", f"speed ratio {drive[gap][0]:g} to {drive[gap][-1]:g} (above the "
                            f"highest tested below coupling, {hi:g})",
                            "capacity 1/K^2 linear to its coupling value, torque ratio held", {}))
    k, tr, more = _coupling_and_backdrive(grid, cap, tr, sr_t, tr_t, hi, k_coupling, float(k_t[below_one].max()),
                                          coupling_k_multiple=coupling_k_multiple, backdrive_k_gain=backdrive_k_gain,
                                          backdrive_torque_ratio=backdrive_torque_ratio)
    events += more + hold_efficiency_at_most_one(grid, tr)
    stall = float(k[0])
    if not (np.isfinite(stall) and stall > 0):
        raise PipelineError(file, f"a positive K at stall from the extrapolation, got {stall}")
    if not np.all(np.isfinite(k) & (k > 0)) or not np.all(np.isfinite(tr) & (tr > 0)):
        raise PipelineError(file, "positive K and torque ratio at every speed ratio after extrapolation "
                                  "(try tc_extrapolation_degree 1 or a wider span)")
    tested = np.zeros(grid.size, dtype=np.int8)
    tested[: i_one + 1][inside] = 1
    ds = _converter_dataset(grid, k, tr, tested, attrs={
        "stall_k_factor": stall, "stall_k_factor_units": "rpm/sqrt(Nm)",
        "backdrive_torque_ratio": float(backdrive_torque_ratio),
        "backdrive_k_gain": float(backdrive_k_gain), "coupling_k_multiple": float(coupling_k_multiple),
        "tested_speed_ratio_min": float(lo), "tested_speed_ratio_max": float(sr_t.max())})
    return ds, events
