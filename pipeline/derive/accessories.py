"""Accessory loads: the electrical and mechanical power the engine supplies.

The electrical load is logged (voltage and current) over the tests of one
test weight; the engine sees it through the alternator, plus a mechanical
load (pumps, belt drag) the kit states.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError

__all__ = ["mean_electrical_power_W", "engine_accessory_load_W", "accessory_part"]


def mean_electrical_power_W(df: pd.DataFrame, *, file: str = "accessory_load.csv") -> tuple[float, list[dict]]:
    """Time-weighted mean electrical power over one or more logged tests.

    Parameters
    ----------
    df : DataFrame
        Rows of ``accessory_load.csv``: ``test_id, time_s, voltage_V,
        current_A``, file line as index. Each test is integrated on its own.
    file : str, optional
        Named in errors.

    Returns
    -------
    power_W : float
        Total electrical energy over total logged time [W].
    per_test : list of dict
        ``{"test_id", "duration_s", "energy_J", "mean_W"}`` per test, sorted
        by test id.

    Raises
    ------
    KitError
        Non-finite values, or time not strictly increasing within a test.
    PipelineError
        No test with at least two samples.

    Notes
    -----
    Electrical power :math:`P = V I`, integrated per test by the trapezoidal
    rule; the mean over all tests weights each by its duration:

    .. math:: \\bar P = \\frac{\\sum_k \\int_k V I\\, dt}{\\sum_k T_k}

    so a long test counts more than a short one, as in the car's fuel use.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (electrical load averaged over the tests, 491 W).
    """
    if df.empty:
        raise PipelineError(file, "logged samples of the named test weight, found none")
    for col in ("time_s", "voltage_V", "current_A"):
        x = df[col].to_numpy(dtype=float)
        bad = ~np.isfinite(x)
        if bad.any():
            raise KitError(file, "finite numbers", column=col, line=int(df.index[np.flatnonzero(bad)[0]]),
                           found=float(x[bad][0]))
    per_test = []
    energy = duration = 0.0
    for test_id, g in df.groupby("test_id", sort=True):
        t = g["time_s"].to_numpy(dtype=float)
        dt = np.diff(t)
        if (dt <= 0).any():
            i = int(np.flatnonzero(dt <= 0)[0]) + 1
            raise KitError(file, f"time strictly increasing within test {test_id}", column="time_s",
                           line=int(g.index[i]), found=float(t[i]))
        if t.size < 2:
            continue
        p = g["voltage_V"].to_numpy(dtype=float) * g["current_A"].to_numpy(dtype=float)
        e = float(np.sum(0.5 * (p[1:] + p[:-1]) * dt))
        d = float(t[-1] - t[0])
        per_test.append({"test_id": str(test_id), "duration_s": d, "energy_J": e, "mean_W": e / d})
        energy += e
        duration += d
    if duration <= 0:
        raise PipelineError(file, "a test with at least two samples to integrate power over time")
    return energy / duration, per_test


def engine_accessory_load_W(electrical_W: float, alternator_efficiency: float, mechanical_W: float) -> float:
    """Accessory power drawn from the engine [W].

    Parameters
    ----------
    electrical_W : float
        Mean electrical load [W].
    alternator_efficiency : float
        Alternator efficiency, electrical out per shaft power in, (0, 1] [-].
    mechanical_W : float
        Mechanical accessory load on the crankshaft [W].

    Returns
    -------
    float
        Shaft power [W].

    Notes
    -----
    .. math:: P_{eng} = P_{el} / \\eta_{alt} + P_{mech}

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (alternator efficiency 66 %, mechanical load 50 W).
    """
    if not 0 < alternator_efficiency <= 1:
        raise PipelineError("vehicle.yaml", f"alternator efficiency in (0, 1], found {alternator_efficiency}")
    return electrical_W / alternator_efficiency + mechanical_W


def accessory_part(df: pd.DataFrame, test_weight: str, alternator_efficiency: float, mechanical_W: float,
                   *, file: str = "accessory_load.csv") -> tuple[dict, list[dict]]:
    """The ``accessories`` key of ``vehicle.json`` from the accessory log.

    Parameters
    ----------
    df : DataFrame
        All of ``accessory_load.csv`` (file line as index).
    test_weight : str
        The test weight whose tests are averaged (``electrical_load_from``).
    alternator_efficiency : float
        [-].
    mechanical_W : float
        [W].
    file : str, optional
        Named in errors.

    Returns
    -------
    part : dict
        ``{"accessories": {electrical_W, alternator_efficiency, mechanical_W,
        engine_load_W}}``.
    per_test : list of dict
        Per-test means (see :func:`mean_electrical_power_W`).
    """
    sel = df.loc[df["test_weight"].astype(str) == str(test_weight)]
    if sel.empty:
        found = sorted(df["test_weight"].astype(str).unique())
        raise PipelineError(file, f"tests of test weight {test_weight!r} (accessories.electrical_load_from); "
                                  f"the file has {found}")
    el, per_test = mean_electrical_power_W(sel, file=file)
    part = {"accessories": {
        "electrical_W": el,
        "alternator_efficiency": float(alternator_efficiency),
        "mechanical_W": float(mechanical_W),
        "engine_load_W": engine_accessory_load_W(el, alternator_efficiency, mechanical_W),
    }}
    return part, per_test
