"""Shift table: upshift and downshift vehicle speeds against pedal position.

Upshifts measured on the road and downshifts on the chassis dyno, each at a
set of fixed pedal positions, become one curve per gear pair and direction.
A driver pressing harder shifts up later and kicks down earlier, so each curve
is made non-decreasing in pedal (a measured point that breaks this is
replaced by the least-squares monotone value and reported).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import Event

__all__ = ["isotonic_increasing", "shift_table"]


def isotonic_increasing(y, w=None) -> np.ndarray:
    """Least-squares non-decreasing fit of a sequence (pool adjacent violators).

    Parameters
    ----------
    y : array_like
        Values in the order of their abscissa.
    w : array_like, optional
        Positive weights (default 1).

    Returns
    -------
    ndarray
        The non-decreasing sequence closest to ``y`` in weighted least squares.

    Notes
    -----
    Minimises :math:`\\sum_i w_i (z_i - y_i)^2` subject to
    :math:`z_1 \\le z_2 \\le \\dots`; adjacent blocks that violate the order
    are merged into their weighted mean until none does.

    References
    ----------
    Barlow, Bartholomew, Bremner and Brunk, Statistical Inference under Order
    Restrictions (1972), pool-adjacent-violators algorithm.
    """
    y = np.asarray(y, dtype=float)
    w = np.ones_like(y) if w is None else np.asarray(w, dtype=float)
    means, weights, counts = [], [], []
    for yi, wi in zip(y, w):
        means.append(yi)
        weights.append(wi)
        counts.append(1)
        while len(means) > 1 and means[-2] > means[-1]:
            m2, w2, c2 = means.pop(), weights.pop(), counts.pop()
            m1, w1, c1 = means.pop(), weights.pop(), counts.pop()
            means.append((m1 * w1 + m2 * w2) / (w1 + w2))
            weights.append(w1 + w2)
            counts.append(c1 + c2)
    return np.repeat(means, counts)


def shift_table(df: pd.DataFrame, n_gears: int, *, file: str = "shift_points.csv") -> tuple[dict, list[Event]]:
    """Upshift and downshift speed against pedal, per gear pair.

    Parameters
    ----------
    df : DataFrame
        ``shift_points.csv``: ``pedal_pct, direction, from_gear, to_gear,
        vehicle_speed_mph``, file line as index.
    n_gears : int
        Number of forward gears of the kit (gears are 1..n_gears).
    file : str, optional
        Named in errors and events.

    Returns
    -------
    table : dict
        ``{"up": {"<from gear>": {"pedal_pct": [...], "vehicle_speed_mph":
        [...]}}, "down": {...}}``, pedal strictly increasing, speed
        non-decreasing in pedal. Up keys run 1..n-1 (shift to from+1), down
        keys 2..n (shift to from-1), each where the kit has points.
    events : list of Event
        Points dropped (skip shifts, which this table does not hold) and
        points replaced to make a curve monotone.

    Raises
    ------
    KitError
        Unknown direction, gears outside 1..n_gears, a shift that goes the
        wrong way, or a non-finite speed or pedal.
    PipelineError
        No adjacent upshift at all (a table without upshifts cannot drive).

    Notes
    -----
    Points at the same pedal are averaged. The monotone curve is the
    isotonic least-squares fit (:func:`isotonic_increasing`) weighted by the
    number of points at each pedal.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (upshifts on the road at fixed pedal, downshifts on the dyno).
    """
    events: list[Event] = []
    for col in ("pedal_pct", "vehicle_speed_mph"):
        x = df[col].to_numpy(dtype=float)
        bad = ~np.isfinite(x) | (x < 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise KitError(file, "a finite number >= 0", column=col, line=int(df.index[i]), found=float(x[i]))
    direction = df["direction"].astype(str).str.strip().str.lower()
    bad = ~direction.isin(["up", "down"])
    if bad.any():
        ln = int(df.index[np.flatnonzero(bad.to_numpy())[0]])
        raise KitError(file, "direction 'up' or 'down'", column="direction", line=ln, found=df.loc[ln, "direction"])
    fg = df["from_gear"].to_numpy()
    tg = df["to_gear"].to_numpy()
    for col, g in (("from_gear", fg), ("to_gear", tg)):
        bad = ~np.isin(g, np.arange(1, n_gears + 1))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise KitError(file, f"a gear 1..{n_gears} (transmission.gear_ratios)", column=col,
                           line=int(df.index[i]), found=g[i])
    up = direction.to_numpy() == "up"
    wrong = (up & (tg <= fg)) | (~up & (tg >= fg))
    if wrong.any():
        i = int(np.flatnonzero(wrong)[0])
        raise KitError(file, "to_gear above from_gear for 'up', below for 'down'", column="to_gear",
                       line=int(df.index[i]), found=int(tg[i]))
    skip = np.abs(tg - fg) != 1
    if skip.any():
        events.append(Event("dropped", f"{file} lines {', '.join(str(int(x)) for x in df.index[skip])}",
                            "skip shifts (more than one gear at a time) are not part of the gear-pair table",
                            {"lines": [int(x) for x in df.index[skip]]}))
    table: dict[str, dict] = {"up": {}, "down": {}}
    keep = df.loc[~skip].assign(direction=direction[~skip])
    for (d, g), grp in keep.groupby(["direction", "from_gear"], sort=True):
        agg = grp.groupby("pedal_pct", sort=True)["vehicle_speed_mph"].agg(["mean", "count"])
        pedal = agg.index.to_numpy(dtype=float)
        speed = agg["mean"].to_numpy(dtype=float)
        mono = isotonic_increasing(speed, agg["count"].to_numpy(dtype=float))
        changed = np.abs(mono - speed) > 1e-9
        if changed.any():
            events.append(Event(
                "replaced", f"{file}: {d}shift from gear {int(g)} at pedal "
                            f"{', '.join(f'{p:g}' for p in pedal[changed])} %",
                "shift speed must not fall as pedal rises; isotonic least-squares value used",
                {"pedal_pct": pedal[changed], "measured_mph": speed[changed], "used_mph": mono[changed]}))
        table[d][str(int(g))] = {"pedal_pct": pedal.tolist(), "vehicle_speed_mph": mono.tolist()}
    if not table["up"]:
        raise PipelineError(file, "at least one upshift between adjacent gears")
    table = {d: dict(sorted(v.items(), key=lambda kv: int(kv[0]))) for d, v in table.items()}
    return table, events
