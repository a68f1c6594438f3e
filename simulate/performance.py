"""Performance runs: 0-60, 30-50 and 50-70 mph times and the quarter mile, at full pedal.

* 0-60 mph and the quarter mile: one standing start at full pedal from rest
  (brakes released at t = 0).
* 30-50 and 50-70 mph (passing): the car first holds the start speed for
  ``settle_s`` with the driver model (so it is in the gear and lockup state
  of a cruise), then the pedal goes fully down; the time runs from then.

Times are interpolated linearly between steps of the run.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from simulate import core
from simulate.inputs import MPH_TO_MPS, Model

QUARTER_MILE_M = 402.336


def _crossing_time(time_s, values, level):
    """First time ``values`` reaches ``level``, linear between samples; NaN if never."""
    idx = np.flatnonzero(values >= level)
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(time_s[0])
    v0, v1 = values[i - 1], values[i]
    return float(time_s[i - 1] + (level - v0) / (v1 - v0) * (time_s[i] - time_s[i - 1]))


def standing_start(model: Model, duration_s: float = 60.0) -> pd.DataFrame:
    """Full-pedal run from rest; the per-step trace (``simulate.core.TRACE_NAMES``)."""
    n = int(math.ceil(duration_s))
    opts = core.default_options(wot_start_s=0.0, trace_every=1)
    _, tr = core.run(model, np.zeros(n + 1), 1.0, np.array([0.0, float(n)]), opts)
    return pd.DataFrame(tr, columns=list(core.TRACE_NAMES)).dropna(subset=["time_s"])


def passing_time_s(model: Model, from_mph: float, to_mph: float, settle_s: float = 15.0,
                   duration_s: float = 40.0) -> float:
    """Time from full pedal at a steady ``from_mph`` to ``to_mph`` [s].

    Notes
    -----
    The car starts at ``from_mph`` in the gear the strategy picks, holds it
    with the driver model for ``settle_s``, then the pedal is held fully down.
    """
    n = int(math.ceil(settle_s + duration_s))
    v0 = from_mph * MPH_TO_MPS
    opts = core.default_options(v0_mps=v0, wot_start_s=settle_s, trace_every=1)
    _, tr = core.run(model, np.full(n + 1, v0), 1.0, np.array([0.0, float(n)]), opts)
    df = pd.DataFrame(tr, columns=list(core.TRACE_NAMES)).dropna(subset=["time_s"])
    after = df.loc[df["time_s"] >= settle_s - 1e-9]
    t = _crossing_time(after["time_s"].to_numpy(), after["speed_mps"].to_numpy(), to_mph * MPH_TO_MPS)
    return t - settle_s


def performance_times(model: Model) -> dict[str, float]:
    """0-60, 30-50, 50-70 mph times [s], quarter-mile time [s] and trap speed [mph].

    Returns
    -------
    dict
        ``t_0_60_mph_s``, ``t_30_50_mph_s``, ``t_50_70_mph_s``,
        ``quarter_mile_s``, ``quarter_mile_mph`` (NaN when not reached within the run).
    """
    ss = standing_start(model)
    t = ss["time_s"].to_numpy()
    v = ss["speed_mps"].to_numpy()
    d = ss["distance_m"].to_numpy()
    t_q = _crossing_time(t, d, QUARTER_MILE_M)
    v_q = float(np.interp(t_q, t, v)) / MPH_TO_MPS if math.isfinite(t_q) else math.nan
    return {
        "t_0_60_mph_s": _crossing_time(t, v, 60 * MPH_TO_MPS),
        "t_30_50_mph_s": passing_time_s(model, 30.0, 50.0),
        "t_50_70_mph_s": passing_time_s(model, 50.0, 70.0),
        "quarter_mile_s": t_q,
        "quarter_mile_mph": v_q,
    }


def performance_table(models: dict[str, Model]) -> pd.DataFrame:
    """Performance figures per test weight: one row each, columns of :func:`performance_times`.

    Parameters
    ----------
    models : dict
        Test weight name -> its :class:`~simulate.inputs.Model`.
    """
    rows = []
    for tw, model in models.items():
        row = {"test_weight": tw}
        row.update(performance_times(model))
        rows.append(row)
    return pd.DataFrame(rows)
