"""Export steady points as a lab's stand software would log them: a continuous 10 Hz stand log.

:func:`stand_log` turns a table of steady points (the rows of an
``engine_map.csv``, ``trans_efficiency.csv``, ...) into the continuous log a
test cell records while it runs them in order: a linear ramp from each point
to the next, a first-order settling transient at the start of each hold, the
hold itself with Gaussian measurement noise about the point's value, and the
discrete columns (gear, kind) stepped at the middle of each ramp. One point's
channel may drift linearly through its hold, as fuel does while the oil is
still warming, so that the point is not steady. The log is the synthetic
truth :func:`pipeline.kit.steady_state.find_steady_points` is tested against.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
import pandas as pd

__all__ = ["Drift", "default_noise", "stand_log"]


class Drift(NamedTuple):
    """A channel that drifts linearly through one point's hold.

    Parameters
    ----------
    point : int
        The point, by position in the points table (0-based).
    channel : str
        The drifting channel.
    fraction : float
        Its change across the whole hold, as a fraction of the point's value
        (0.05: rising 5 %), centred on the value.
    """

    point: int
    channel: str
    fraction: float


def default_noise(channel: str, level: np.ndarray) -> np.ndarray:
    """Standard deviation [channel unit] of a 10 Hz stand signal at ``level``, from the unit its name ends in.

    Assumed, typical of a stand's speed pickup, load cell, Coriolis fuel
    meter and thermocouples: speed 2 rpm; torque 0.2 % + 0.05 Nm; fuel 0.5 %;
    percent (throttle) 0.1 pct; temperature 0.1 °C; pressure 0.02 bar; a
    ratio 0.001; anything else 0.2 %. A signal that is exactly zero at a
    point (fuel cut when motoring, closed throttle) stays zero.
    """
    size = np.abs(level)
    if channel.endswith("_rpm"):
        sigma = np.full_like(size, 2.0)
    elif channel.endswith("_Nm"):
        sigma = 0.002 * size + 0.05
    elif channel.endswith("_g_per_s"):
        sigma = 0.005 * size
    elif channel.endswith("_pct"):
        sigma = np.full_like(size, 0.1)
    elif channel.endswith("_C"):
        sigma = np.full_like(size, 0.1)
    elif channel.endswith("_bar"):
        sigma = np.full_like(size, 0.02)
    elif channel.endswith("ratio"):
        sigma = np.full_like(size, 0.001)
    else:
        sigma = 0.002 * size
    return np.where(level == 0, 0.0, sigma)


def _timeline(n_points, rate_Hz, ramp_s, hold_s):
    """Per sample: its point, whether it is on the ramp into that point, and its time in the ramp or hold [s]."""
    holds = np.broadcast_to(np.asarray(hold_s, dtype=float), (n_points,))
    n_ramp = int(round(ramp_s * rate_Hz))
    n_hold = np.maximum(np.round(holds * rate_Hz).astype(int), 1)
    ramp_counts = np.where(np.arange(n_points) == 0, 0, n_ramp)
    point = np.repeat(np.arange(n_points), ramp_counts + n_hold)
    block_start = np.concatenate([[0], np.cumsum(ramp_counts + n_hold)[:-1]])
    local = np.arange(point.size) - block_start[point]
    on_ramp = local < ramp_counts[point]
    tau = np.where(on_ramp, (local + 1) / rate_Hz, (local - ramp_counts[point] + 1) / rate_Hz)
    return point, on_ramp, tau, n_hold / rate_Hz


def stand_log(points: pd.DataFrame, *, hold: Sequence[str], rate_Hz: float = 10.0, ramp_s: float = 5.0,
              settle_s: float = 1.0, hold_s: float | Sequence[float] = 30.0,
              noise: Mapping[str, float] | None = None, drift: Drift | tuple | None = None,
              overshoot: float = 0.05, excursion: float = 0.05, seed: int = 0) -> pd.DataFrame:
    """A continuous stand log that runs ``points`` in order.

    Parameters
    ----------
    points : pandas.DataFrame
        Steady points, one row each, in our column names. Float columns are
        signals; any other column (gear, kind) is carried as it is.
    hold : sequence of str
        The channels that define an operating point (for the excursion).
    rate_Hz : float, optional
        Sample rate [Hz].
    ramp_s : float, optional
        Duration [s] of the linear ramp from one point to the next.
    settle_s : float, optional
        Time constant [s] of the first-order settling transient at the start of
        each hold.
    hold_s : float or sequence of float, optional
        Duration [s] of each hold (settling included), one for all or one per point.
    noise : mapping of str to float, optional
        Standard deviation [channel unit] of the white noise per channel;
        channels not named get :func:`default_noise`.
    drift : Drift or (point, channel, fraction), optional
        One point's channel drifting linearly through its hold.
    overshoot : float, optional
        The transient's start as a fraction of the step into the point: > 0
        overshoots, < 0 lags.
    excursion : float, optional
        Between consecutive points whose held channels all differ by less than
        2 % (a repeat, or only a setpoint changes), the first held channel dips
        by this fraction of its level mid-ramp, as a stand does when it
        re-approaches a point. 0: no excursion.
    seed : int, optional
        Seed of the noise; the same seed gives the same log.

    Returns
    -------
    pandas.DataFrame
        ``time_s`` from 0 and the points' columns, indexed by the 1-based file
        line of each sample (header = line 1), index name ``line``.

    Notes
    -----
    For point k with value b, previous point a and step Δ = b - a, the ramp
    runs linearly from a to b + oΔ (o = ``overshoot``) over ``ramp_s``, then
    the hold follows x(τ) = b + oΔ e^(-τ/τ_s) (τ_s = ``settle_s``), plus the
    drift ``f b (τ/T - 1/2)`` on the drifting channel of the drifting point (T
    its hold). The excursion adds -e·max(|b|, span) sin(π s) to the first held
    channel along the ramp, s from 0 to 1. Noise is added last.
    """
    points = points.reset_index(drop=True)
    signals = [c for c in points.columns if pd.api.types.is_float_dtype(points[c])]
    values = points[signals].to_numpy(dtype=float)
    n = len(points)
    point, on_ramp, tau, hold_T = _timeline(n, rate_Hz, ramp_s, hold_s)
    prev = values[np.maximum(point - 1, 0)]
    target = values[point]
    step = np.where((point > 0)[:, None], target - prev, 0.0)
    ramp_end = target + overshoot * step
    frac = np.clip(tau * rate_Hz / max(round(ramp_s * rate_Hz), 1), 0, 1)[:, None]
    x = np.where(on_ramp[:, None], prev + (ramp_end - prev) * frac,
                 target + overshoot * step * np.exp(-tau / settle_s)[:, None])
    x += _excursion(values, signals, hold, point, on_ramp, frac[:, 0], excursion)
    if drift is not None:
        d = Drift(*drift)
        j = signals.index(d.channel)
        mine = (point == d.point) & ~on_ramp
        x[mine, j] += d.fraction * values[d.point, j] * (tau[mine] / hold_T[d.point] - 0.5)
    rng = np.random.default_rng(seed)
    for j, ch in enumerate(signals):
        sigma = np.full(len(x), noise[ch]) if noise and ch in noise else default_noise(ch, target[:, j])
        x[:, j] += rng.normal(0.0, 1.0, len(x)) * sigma
    shown = np.where(on_ramp & (frac[:, 0] <= 0.5), np.maximum(point - 1, 0), point)
    log = pd.DataFrame({"time_s": np.arange(len(x)) / rate_Hz})
    for c in points.columns:
        log.loc[:, c] = x[:, signals.index(c)] if c in signals else points[c].to_numpy()[shown]
    log.index = pd.RangeIndex(2, len(log) + 2, name="line")
    return log


def _excursion(values, signals, hold, point, on_ramp, frac, size):
    """The dip of the first held channel on the ramps between points that would otherwise merge."""
    out = np.zeros((len(point), len(signals)))
    held = [signals.index(h) for h in hold if h in signals]
    if size == 0 or not held or len(values) < 2:
        return out
    level = np.abs(values[:, held])
    same = np.all(np.abs(np.diff(values[:, held], axis=0)) <= 0.02 * np.maximum(level[1:], 1e-9), axis=1)
    same = np.concatenate([[False], same])
    j = held[0]
    span = np.ptp(values[:, j]) or 1.0
    depth = size * np.maximum(np.abs(values[:, j]), span)
    on = on_ramp & same[point]
    out[on, j] = -depth[point[on]] * np.sin(np.pi * frac[on])
    return out
