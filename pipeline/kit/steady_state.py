"""Steady points from a continuous stand log: find the holds, drop the settling, average the end of each.

A lab may deliver an engine-dyno, transmission-stand or converter-stand run as
a continuous log (10 Hz, say: ramps between operating points, settling,
holds) instead of one averaged row per point. :func:`find_steady_points`
finds the holds in such a log from the data alone and reduces each to one
point the way test-cell software does: wait until the point has settled,
check that it is stable, average the last part of the hold.
:class:`SteadyCriteria` holds the criteria, each with its default and source.

This is a pure method module: it reads a DataFrame already in our column
names and units and returns frames and plain dicts; it knows nothing of kits,
readers or plausibility bounds.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, model_validator

from pipeline.errors import KitError
from pipeline.provenance import Event

__all__ = ["SteadyCriteria", "SteadyPoints", "find_steady_points"]


class SteadyCriteria(BaseModel):
    """When a stretch of a stand log counts as one steady operating point.

    Every field can be overridden by a kit (same names). A band is a
    half-width: ``±band`` about the window's mean.

    Parameters
    ----------
    settle_s : float
        Settling delay [s] dropped from the start of each hold (counted from
        the moment the held channels are back within their band). Default 5 s:
        the minimum stabilisation time per step of the converter test of
        Regulation (EU) 2017/2400, Annex VI, 4.2.7.2.5 (which allows up to
        60 s). ISO 1585:2020, 5.3.7, asks for torque, speed and temperature
        substantially constant for at least 1 min before data are taken on a
        full-load power run; a lab that settles that long sets 60.
    min_window_s : float
        Shortest averaging window [s]; a hold with less steady time is
        rejected as too short. Default 5 s: the lower end of the 5-15 s
        recording per point of Regulation (EU) 2017/2400, Annex VI, 4.2.7.2.6.
    max_window_s : float
        Longest averaging window [s]: the last ``max_window_s`` of the steady
        part is averaged, as test-cell software averages the end of a hold
        (ETAS ASCMO-MOCA "Average Last"). Default 15 s, the upper end of the
        same 5-15 s.
    filter_s : float
        Length [s] of a moving mean applied before the band checks (0: the
        raw samples are checked, as a reading is). Default 0. Test-cell
        stability checks often run on a filtered signal; a lab with a noisy
        10 Hz torque sets e.g. 1.
    speed_band_rpm, speed_band_pct : float
        Band of a speed channel (``*_rpm``) [rpm] and [% of its mean],
        whichever is larger. Default ±10 rpm or ±1 %, the speed tolerance
        during a reading of ISO 1585 (5.3.8) and SAE J1349; the numbers are
        as those codes are commonly quoted (the copy of ISO 1585:2020 found
        was cut off in 5.3.8, and no text of J1349 giving them was found).
    torque_band_Nm, torque_band_pct : float
        Band of a torque channel (``*_Nm``) [Nm] and [%], whichever is larger.
        Default ±2 % or ±2 Nm. The 2 % follows 40 CFR 91.410(b) (speed and
        load of a steady mode held within ±2 % of point); the 2 Nm floor is an
        assumption: ISO 1585:2020 4.1's ±1 % torque accuracy on a 200 Nm
        range, so a point near zero torque is not judged on sensor noise.
    ratio_band : float
        Band of a dimensionless ratio (a channel named ``*ratio``, e.g.
        ``speed_ratio``) [-]. Default ±0.005, an assumption: converter stand
        points lie 0.02-0.1 apart in speed ratio, and ±0.005 is about five
        times the noise of a 10 Hz speed ratio, so a step between points is
        seen as one while the noise is not.
    other_band_pct : float
        Band of a held channel of any other unit [% of its mean]. Default 2 %
        (assumption, as for torque).
    drift_pct : float
        Drift limit of a monitored channel [% of its mean]: the change across
        the window of a straight line fitted to it. Default 1 %, an
        assumption: ISO 1585:2020 4.3 asks ±1 % accuracy of the fuel flow
        measurement, so a trend larger than that within one reading means the
        point has not settled (oil still warming).
    drift_floor_g_per_s, drift_floor_rpm, drift_floor_Nm, drift_floor_pct : float
        Absolute floor of the drift limit of a monitored fuel [g/s], speed
        [rpm], torque [Nm] and percent [pct] channel (the larger of floor and
        percent applies; other units have no floor). Defaults 0.005 g/s,
        2 rpm, 0.05 Nm, 0.2 pct: assumptions, about the resolution of such a
        signal near zero (idle fuel, spin-loss torque, closed throttle), so a
        point near zero is not rejected for the last digit.
    temperature_band_C, pressure_band_bar : float
        Band of a slow monitored channel: temperature (``*_C``) [°C] and
        pressure (``*_bar``) [bar]. Defaults ±2 °C and ±0.2 bar: assumptions
        (Regulation (EU) 2017/2400 Annex VI holds the oil within temperature
        limits during stabilisation, 4.2.7.2.5, but the limits of its 4.1.2
        were not found).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    settle_s: float = Field(5.0, ge=0)
    min_window_s: float = Field(5.0, gt=0)
    max_window_s: float = Field(15.0, gt=0)
    filter_s: float = Field(0.0, ge=0)
    speed_band_rpm: float = Field(10.0, gt=0)
    speed_band_pct: float = Field(1.0, ge=0)
    torque_band_Nm: float = Field(2.0, gt=0)
    torque_band_pct: float = Field(2.0, ge=0)
    ratio_band: float = Field(0.005, gt=0)
    other_band_pct: float = Field(2.0, gt=0)
    drift_pct: float = Field(1.0, gt=0)
    drift_floor_g_per_s: float = Field(0.005, ge=0)
    drift_floor_rpm: float = Field(2.0, ge=0)
    drift_floor_Nm: float = Field(0.05, ge=0)
    drift_floor_pct: float = Field(0.2, ge=0)
    temperature_band_C: float = Field(2.0, gt=0)
    pressure_band_bar: float = Field(0.2, gt=0)

    @model_validator(mode="after")
    def _window_order(self):
        if self.max_window_s < self.min_window_s:
            raise ValueError(f"max_window_s ({self.max_window_s}) is below min_window_s ({self.min_window_s})")
        return self


#: channel kind -> unit as messages write it
_UNITS = {"speed": "rpm", "torque": "Nm", "ratio": "", "temperature": "C", "pressure": "bar",
          "fuel": "g/s", "percent": "pct", "other": ""}


def _kind(channel: str) -> str:
    """What a channel measures, from the unit its name ends in."""
    for suffix, kind in (("_rpm", "speed"), ("_Nm", "torque"), ("_C", "temperature"), ("_bar", "pressure"),
                         ("_g_per_s", "fuel"), ("_pct", "percent")):
        if channel.endswith(suffix):
            return kind
    return "ratio" if channel.endswith("ratio") else "other"


def _band(channel: str, level, c: SteadyCriteria):
    """Half-width of the stability band [channel unit] of ``channel`` at ``level`` (scalar or array)."""
    size = np.abs(level)
    kind = _kind(channel)
    if kind == "speed":
        return np.maximum(c.speed_band_rpm, c.speed_band_pct / 100 * size)
    if kind == "torque":
        return np.maximum(c.torque_band_Nm, c.torque_band_pct / 100 * size)
    if kind == "ratio":
        return np.full_like(size, c.ratio_band, dtype=float)
    if kind == "temperature":
        return np.full_like(size, c.temperature_band_C, dtype=float)
    if kind == "pressure":
        return np.full_like(size, c.pressure_band_bar, dtype=float)
    return c.other_band_pct / 100 * size


def _drift_floor(channel: str, c: SteadyCriteria) -> float:
    return {"fuel": c.drift_floor_g_per_s, "speed": c.drift_floor_rpm, "torque": c.drift_floor_Nm,
            "percent": c.drift_floor_pct}.get(_kind(channel), 0.0)


@dataclasses.dataclass(frozen=True)
class SteadyPoints:
    """What :func:`find_steady_points` found.

    Attributes
    ----------
    points : pandas.DataFrame
        One row per accepted window, in time order: the mean of every numeric
        column of the log but time, the setpoint values as they were, indexed
        by the file line of the window's first sample. A text column that is
        not a setpoint is left out.
    windows : list of dict
        Every candidate window, accepted and rejected, JSON-able: ``start_s,
        end_s, first_line, last_line, n_samples, status, reason, hold_start_s,
        setpoints, mean, std``.
    criteria : dict
        The criteria used (:class:`SteadyCriteria` as a dict).
    file : str
        The log, as the user would find it.
    min_window_raised : dict or None
        Where the log was too slow for the stated minimum window: ``stated_s``, ``used_s`` and ``reason``.
    """

    points: pd.DataFrame
    windows: list[dict[str, Any]]
    criteria: dict[str, float]
    file: str = ""
    min_window_raised: dict[str, Any] | None = None

    def events(self) -> list[Event]:
        """One ``dropped`` audit event per window not used: rejected, or set aside by the reader (neutral)."""
        return [Event("dropped", f"{self.file} lines {w['first_line']}-{w['last_line']} "
                                 f"({w['start_s']:.1f}-{w['end_s']:.1f} s)", w["reason"], w)
                for w in self.windows if w["status"] != "accepted"]


def _moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean over ``n`` samples along the last axis, the window clipped at both ends."""
    if n <= 1:
        return x.astype(float)
    length = x.shape[-1]
    s = np.concatenate([np.zeros(x.shape[:-1] + (1,)), np.cumsum(x, axis=-1)], axis=-1)
    i = np.arange(length)
    lo = np.clip(i - n // 2, 0, length)
    hi = np.clip(i - n // 2 + n, 0, length)
    return (s[..., hi] - s[..., lo]) / (hi - lo)


def _check_log(log, time_col, hold, monitor, setpoints, file):
    """Raise :class:`KitError` naming the line for a log the method cannot read."""
    if not hold:
        raise ValueError("hold names no channel: at least one channel must define the operating point")
    for col in (time_col, *hold, *monitor, *setpoints):
        if col not in log.columns:
            raise KitError(file, f"a column '{col}' in the stand log", column=col, found=list(map(str, log.columns)))
    if len(log) < 2:
        raise KitError(file, "a stand log of at least two samples", column=time_col, found=len(log))
    lines = log.index.to_numpy()
    t = log[time_col].to_numpy(dtype=float)
    for col in (time_col, *hold):
        bad = np.flatnonzero(~np.isfinite(log[col].to_numpy(dtype=float)))
        if bad.size:
            raise KitError(file, "a number in every sample", column=col, line=int(lines[bad[0]]),
                           found=str(log[col].iloc[bad[0]]))
    for col in setpoints:
        bad = np.flatnonzero(log[col].isna().to_numpy())
        if bad.size:
            raise KitError(file, "a setpoint value in every sample", column=col, line=int(lines[bad[0]]), found="empty")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = back[0] + 1
        raise KitError(file, f"{time_col} strictly increasing", column=time_col, line=int(lines[i]),
                       found=f"{t[i]:g} s after {t[i - 1]:g} s at line {int(lines[i - 1])}")
    return t, lines


def _setpoint_starts(log: pd.DataFrame, setpoints: Sequence[str]) -> np.ndarray:
    """True at every sample where any setpoint differs from the sample before (and at the first)."""
    new = np.zeros(len(log), dtype=bool)
    new[0] = True
    for col in setpoints:
        codes = pd.factorize(log[col])[0]
        new[1:] |= codes[1:] != codes[:-1]
    return new


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` sample of each run of True in ``mask``, inclusive."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.diff(padded)
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def _quiet(x: np.ndarray, hold: Sequence[str], m: int, c: SteadyCriteria) -> np.ndarray:
    """True where no held channel is changing.

    That is, the means of the ``m`` samples before and after agree within half the band.
    """
    length = x.shape[1]
    s = np.concatenate([np.zeros((x.shape[0], 1)), np.cumsum(x, axis=1)], axis=1)
    i = np.arange(length)
    lo, hi = np.clip(i - m, 0, length), np.clip(i + m, 0, length)
    before = (s[:, i] - s[:, lo]) / np.maximum(i - lo, 1)
    before[:, 0] = x[:, 0]
    after = (s[:, hi] - s[:, i]) / np.maximum(hi - i, 1)
    quiet = np.ones(length, dtype=bool)
    for j, ch in enumerate(hold):
        quiet &= np.abs(after[j] - before[j]) <= _band(ch, x[j], c) / 2
    for a, b in _runs(~quiet):  # a blip of noise shorter than m/2 inside a hold is not a ramp
        if a > 0 and b < length - 1 and b - a + 1 < m / 2:
            quiet[a:b + 1] = True
    return quiet


def _last_outside(y: np.ndarray, ref: np.ndarray, band: np.ndarray, first: int, end: int) -> int:
    """Last sample in ``[first, end]`` where a held channel is outside ``ref ± band`` (``first - 1`` if none).

    Searches back from ``end`` in blocks that double, so a hold costs about its own length.
    """
    k, hi = 32, end
    while True:
        lo = max(first, hi - k + 1)
        out = (np.abs(y[:, lo:hi + 1] - ref[:, None]) > band[:, None]).any(axis=0)
        hits = np.flatnonzero(out)
        if hits.size:
            return lo + int(hits[-1])
        if lo == first:
            return first - 1
        hi, k = lo - 1, k * 2


def _holds(x, hold, quiet_runs, m, c):
    """``(first, last)`` sample of every hold: a quiet run split wherever a held level moves out of its band.

    Each run is walked back from its end (the part that is averaged): the hold
    reaches back while every held channel (moving mean over ``m`` samples)
    stays within the band about its value at the end. A piece shorter than
    ``m`` samples is a transient, not a hold.
    """
    holds = []
    for a, b in quiet_runs:
        y = _moving_mean(x[:, a:b + 1], m)
        end = b - a
        while end >= m - 1:
            ref = y[:, end]
            band = np.array([_band(ch, ref[j], c) for j, ch in enumerate(hold)], dtype=float)
            start = _last_outside(y, ref, band, 0, end) + 1
            if end - start + 1 >= m:
                holds.append((a + start, a + end))
            end = start - 1
    return sorted(holds)


def _stats(frame: dict[str, np.ndarray]) -> tuple[dict, dict]:
    """Mean and standard deviation of each channel of a window, NaN samples left out, as plain floats (None if none)."""
    def num(v):
        return float(v) if math.isfinite(v) else None
    mean, std = {}, {}
    for ch, x in frame.items():
        x = x[np.isfinite(x)]
        mean[ch] = num(x.mean()) if x.size else None
        std[ch] = num(x.std(ddof=1)) if x.size > 1 else None
    return mean, std


def _judge(t, frame, hold, monitor, n_filter, c) -> list[str]:
    """The reasons a window is not steady (empty: it is)."""
    reasons = []
    for ch in monitor:
        k = int(np.isnan(frame[ch]).sum())
        if k:
            reasons.append(f"missing: {ch} has {k} empty samples in the window")
    if reasons:
        return reasons
    slow = [ch for ch in monitor if _kind(ch) in ("temperature", "pressure")]
    for ch in (*hold, *slow):
        x = frame[ch]
        mean = x.mean()
        dev = float(np.max(np.abs(_moving_mean(x, n_filter) - mean)))
        limit = float(_band(ch, mean, c))
        if dev > limit:
            unit = _UNITS[_kind(ch)]
            reasons.append(f"outside limits: {ch} band ±{dev:.3g}{' ' + unit if unit else ''} (limit ±{limit:.3g})")
    tc = t - t.mean()
    for ch in hold:  # a window on a slow ramp stays within the band but trends across it
        x = frame[ch]
        change = abs(float(np.dot(tc, x - x.mean()) / np.dot(tc, tc) * (t[-1] - t[0])))
        limit = float(_band(ch, x.mean(), c)) / 2
        if change > limit:
            unit = _UNITS[_kind(ch)]
            reasons.append(f"drift: {ch} changed {change:.3g}{' ' + unit if unit else ''} across the window "
                           f"(limit {limit:.3g}, half its band)")
    for ch in (ch for ch in monitor if ch not in slow):
        x = frame[ch]
        mean = x.mean()
        change = abs(float(np.dot(tc, x - mean) / np.dot(tc, tc) * (t[-1] - t[0])))
        by_pct, floor = c.drift_pct / 100 * abs(mean), _drift_floor(ch, c)
        if change > max(by_pct, floor):
            unit = _UNITS[_kind(ch)]
            if by_pct >= floor:
                reasons.append(f"drift: {ch} changed {100 * change / abs(mean):.1f} % across the window "
                               f"(limit {c.drift_pct:g} %)")
            else:
                reasons.append(f"drift: {ch} changed {change:.3g} {unit} across the window (limit {floor:g} {unit})")
    return reasons


def _window(data, steps, t, lines, first, last, hold, monitor, dt, c):
    """The candidate window of the hold ``[first, last]``: its dict, and whether it was accepted."""
    steady = np.flatnonzero(t[first:last + 1] >= t[first] + c.settle_s - dt / 2) + first
    steady_s = float(t[last] - t[steady[0]] + dt) if steady.size else 0.0
    if steady_s < c.min_window_s - dt / 2:
        lo, reasons = (steady[0] if steady.size else first), [
            f"too short: {steady_s:.1f} s steady (at least {c.min_window_s:g} s)"]
    else:
        lo = int(steady[np.searchsorted(t[steady], t[last] - c.max_window_s + dt / 2)])
        reasons = None
    frame = {ch: x[lo:last + 1] for ch, x in data.items()}
    if reasons is None:
        reasons = _judge(t[lo:last + 1], frame, hold, monitor, max(1, round(c.filter_s / dt)), c)
    mean, std = _stats(frame)
    window = {
        "start_s": float(t[lo]), "end_s": float(t[last]), "hold_start_s": float(t[first]),
        "first_line": int(lines[lo]), "last_line": int(lines[last]), "n_samples": int(last - lo + 1),
        "status": "rejected" if reasons else "accepted", "reason": "; ".join(reasons),
        "setpoints": {sp: _plain(v[lo]) for sp, v in steps.items()}, "mean": mean, "std": std,
    }
    return window, lo


def _plain(v):
    """A numpy or pandas scalar as a plain Python value."""
    return v.item() if hasattr(v, "item") else v


def find_steady_points(log: pd.DataFrame, *, hold: Sequence[str], monitor: Sequence[str] = (),
                       setpoints: Sequence[str] = (), criteria: SteadyCriteria = SteadyCriteria(),
                       time_col: str = "time_s", file: str = "") -> SteadyPoints:
    """Find the steady windows of a continuous stand log and average each into one point.

    Parameters
    ----------
    log : pandas.DataFrame
        The log in our column names and units, one row per sample, indexed by
        the sample's 1-based line in its file (header = line 1).
    hold : sequence of str
        Channels that define an operating point (``speed_rpm, torque_Nm``):
        a change of any of them beyond its band ends a hold.
    monitor : sequence of str, optional
        Channels that must be steady but do not define the point (fuel,
        output torque, oil temperature): temperatures (``*_C``) and pressures
        (``*_bar``) must stay within their band, the others must not drift.
    setpoints : sequence of str, optional
        Discrete channels (gear, a ``kind`` label) constant through a window:
        a change of any of them always ends a hold.
    criteria : SteadyCriteria, optional
        The criteria; defaults documented on :class:`SteadyCriteria`.
    time_col : str, optional
        The time channel [s].
    file : str, optional
        The log as the user would find it, for messages.

    Returns
    -------
    SteadyPoints
        ``points`` (accepted windows averaged), ``windows`` (every candidate
        with its status and reason), ``criteria``.

    Raises
    ------
    KitError
        Time not strictly increasing, an empty (NaN) held or setpoint sample,
        a missing column, or no accepted window; the message names the line.

    Notes
    -----
    With Δt the median sample interval and m the samples in half the minimum
    window (at least :data:`MIN_HALF_WINDOW_SAMPLES`: a slower log has its
    minimum window widened to that, and ``min_window_raised`` says so; with
    m = 2, a 1 Hz log under the 5 s default, noise split holds into two
    points):

    1. *Quiet*: a sample is quiet when, for every held channel x with band
       b(x), the means of the m samples before and after it differ by at most
       b/2 (a non-quiet blip shorter than m/2 samples inside a quiet stretch
       is noise and taken as quiet). A ramp of a step larger than b that
       lasts up to half the minimum window is never quiet.
    2. *Holds*: quiet runs are cut at every setpoint change, then walked back
       from their end: a hold reaches back while every held channel's moving
       mean over m samples stays within ±b of its value at the hold's end.
       A piece shorter than m samples is a transient and not a candidate.
    3. *Settling*: the first ``settle_s`` of a hold are dropped. If less than
       ``min_window_s`` is left the hold is rejected as too short.
    4. *Window*: the last ``max_window_s`` of what is left (at least
       ``min_window_s``), the samples with t > t_end - max_window_s.
    5. *Checks* on the window: every held channel and every monitored
       temperature and pressure within ±b of the window's mean (after a
       moving mean over ``filter_s``); every held channel's change across
       the window, slope × duration of a least-squares line, at most b/2 (a
       window on a slow ramp); every other monitored channel's change at most
       max(drift_pct · |mean|, floor).

    Two consecutive points equal in every held channel and setpoint are one
    hold, unless the stand moved between them.

    A ramp slower than about b per half minimum window is not told from a
    hold by step 1: its pieces are listed as rejected windows (too short, or
    drift), and the hold it leaves can merge with its start and be rejected
    for drift; it never yields a point.

    A window's duration counts each sample as Δt. The point is the mean of
    every numeric column over the accepted window; setpoints are carried.
    Everything is vectorised but a loop over holds.

    References
    ----------
    .. [1] ISO 1585:2020, Road vehicles - Engine test code - Net power,
       4.1-4.3 (accuracy of torque ±1 %, speed ±0.5 %, fuel flow ±1 %), 5.3.2
       (data under stabilized operating conditions), 5.3.7 (no data until
       torque, speed and temperature have been substantially constant for at
       least 1 min), 5.3.8 (speed during a reading).
    .. [2] SAE J1349, Engine Power Test Code - Spark Ignition and Compression
       Ignition - As Installed Net Power Rating (aligned with ISO 1585).
    .. [3] Commission Regulation (EU) 2017/2400, Annex VI, 4.2.7.2.5-4.2.7.2.6:
       at least 5 s (up to 60 s) stabilisation per step, then 5-15 s recorded.
    .. [4] 40 CFR 91.410(b): steady modes held within ±50 rpm or ±2 % of point.
    .. [5] ETAS ASCMO-MOCA documentation, "Steady State": a time until steady
       state, then "Average Last" seconds averaged.
    .. [6] CyFlex test-cell software, stability specifications of a spec file:
       a time delay, then a channel's range or standard deviation over a
       window against a tolerance (the same shape as steps 3-5).

    The stability settings of AVL PUMA and Horiba STARS, and stabilisation
    numbers in ISO 3046 or ISO 15550, were looked for and not found; no
    default rests on them.
    """
    file = str(file)
    hold, monitor, setpoints = tuple(hold), tuple(monitor), tuple(setpoints)
    t, lines = _check_log(log, time_col, hold, monitor, setpoints, file)
    dt = float(np.median(np.diff(t)))
    raised = None
    if round(criteria.min_window_s / 2 / dt) < MIN_HALF_WINDOW_SAMPLES:
        # too few samples per half window: step 1's means of m samples are noise, the blip rule (m/2) never
        # applies, and one hold splits into two points (seen at 1 Hz with the 5 s default): the window is
        # widened to the fewest samples the test needs, and the audit trail says so
        used = 2 * MIN_HALF_WINDOW_SAMPLES * dt
        raised = {"stated_s": criteria.min_window_s, "used_s": used,
                  "reason": f"{criteria.min_window_s:g} s holds {criteria.min_window_s / dt:g} samples at {1 / dt:g} "
                            f"Hz; the quiet test needs {2 * MIN_HALF_WINDOW_SAMPLES} (with fewer, noise splits one "
                            "hold into two points)"}
        criteria = criteria.model_copy(update={"min_window_s": used,
                                               "max_window_s": max(criteria.max_window_s, used)})
    m = round(criteria.min_window_s / 2 / dt)
    x = np.vstack([log[ch].to_numpy(dtype=float) for ch in hold])
    starts = _setpoint_starts(log, setpoints)
    quiet = _quiet(x, hold, m, criteria)
    runs = []
    for a, b in _runs(quiet):  # cut every quiet run at its setpoint changes
        cuts = [a, *(np.flatnonzero(starts[a + 1:b + 1]) + a + 1), b + 1]
        runs.extend((lo, hi - 1) for lo, hi in zip(cuts[:-1], cuts[1:]) if hi > lo)
    data = {ch: log[ch].to_numpy(dtype=float) for ch in (*hold, *monitor)}
    steps = {sp: log[sp].to_numpy() for sp in setpoints}
    windows, firsts = [], []
    for first, last in _holds(x, hold, runs, m, criteria):
        window, lo = _window(data, steps, t, lines, first, last, hold, monitor, dt, criteria)
        windows.append(window)
        firsts.append((lo, last))
    accepted = [(lo, last) for (lo, last), w in zip(firsts, windows) if w["status"] == "accepted"]
    if not accepted:
        found = (f"{len(windows)} candidate windows, none accepted; the first "
                 f"(lines {windows[0]['first_line']}-{windows[0]['last_line']}): {windows[0]['reason']}"
                 if windows else "no hold of the held channels " + ", ".join(hold))
        raise KitError(file, "at least one steady window in the stand log",
                       line=windows[0]["first_line"] if windows else None, found=found)
    return SteadyPoints(_average(log, accepted, time_col, setpoints), windows, criteria.model_dump(), file, raised)


#: the fewest samples in half the minimum window (m): below it step 1 cannot tell noise from a ramp
MIN_HALF_WINDOW_SAMPLES = 5


def _average(log, accepted, time_col, setpoints) -> pd.DataFrame:
    """One row per accepted window: numeric columns averaged, setpoints carried, indexed by first line."""
    numeric = [c for c in log.columns if c != time_col and c not in setpoints
               and pd.api.types.is_numeric_dtype(log[c])]
    values = log[numeric].to_numpy(dtype=float)
    rows = np.array([np.nanmean(values[lo:hi + 1], axis=0) for lo, hi in accepted]).reshape(len(accepted), -1)
    firsts = [lo for lo, _ in accepted]
    points = pd.DataFrame(rows, columns=numeric, index=pd.Index(log.index[firsts], name=log.index.name))
    for sp in setpoints:
        points.loc[:, sp] = log[sp].iloc[firsts].to_numpy()
    order = [c for c in log.columns if c in numeric or c in setpoints]
    return points[order]
