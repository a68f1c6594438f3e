"""Fuel meter against bag emissions: the meter's calibration ratio.

The in-car fuel meter and the bag-emissions (carbon balance) fuel of the same
tests differ by a near-constant factor. The pipeline needs it to put any
fuel-meter figure (the idle fuel, a measured trace) on the bag basis the
fuel-economy results use.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError

__all__ = ["fuel_meter_ratio", "fuel_meter_part"]


def fuel_meter_ratio(
    bag_fuel_g, meter_fuel_g, *, file: str = "fuel_meter.csv", lines=None
) -> tuple[float, float]:
    """Ratio of meter fuel to bag fuel, fitted through the origin, and its R².

    Parameters
    ----------
    bag_fuel_g : array_like
        Fuel of each test from the bag emissions [g].
    meter_fuel_g : array_like
        Fuel of the same tests from the in-car meter [g].
    file : str, optional
        The kit file the values came from, named in errors.
    lines : array_like of int, optional
        The file line of each value (a reader's DataFrame index), named in
        errors.

    Returns
    -------
    ratio : float
        Meter fuel per bag fuel [-] (0.9656 means the meter reads 96.56 %).
    r2 : float
        Coefficient of determination of the fit [-].

    Raises
    ------
    KitError
        A non-finite or non-positive bag fuel, or a negative meter fuel.
    PipelineError
        Fewer than two tests, or all tests equal (no R² is defined).

    Notes
    -----
    Least squares through the origin, ``m = r b``:

    .. math:: r = \\frac{\\sum_i b_i m_i}{\\sum_i b_i^2}

    and, against the mean of the meter readings (the stricter of the two
    usual definitions for a fit through the origin),

    .. math:: R^2 = 1 - \\frac{\\sum_i (m_i - r b_i)^2}{\\sum_i (m_i - \\bar m)^2}

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (meter against bag fuel, ratio 96.56 %, R² 0.9999).
    """
    b = np.asarray(bag_fuel_g, dtype=float)
    m = np.asarray(meter_fuel_g, dtype=float)
    if b.shape != m.shape or b.ndim != 1:
        raise PipelineError(file, f"bag and meter fuel as two 1-D arrays of equal length, got {b.shape} and {m.shape}")
    ln = np.arange(2, b.size + 2) if lines is None else np.asarray(lines)
    for name, x, ok in (("bag_fuel_g", b, np.isfinite(b) & (b > 0)), ("meter_fuel_g", m, np.isfinite(m) & (m >= 0))):
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise KitError(file, "bag fuel > 0 g" if name == "bag_fuel_g" else "meter fuel >= 0 g",
                           column=name, line=int(ln[i]), found=float(x[i]))
    if b.size < 2:
        raise PipelineError(file, f"at least two tests to fit the meter/bag ratio, found {b.size}")
    ratio = float(np.dot(b, m) / np.dot(b, b))
    ss_tot = float(np.sum((m - m.mean()) ** 2))
    if ss_tot == 0.0:
        raise PipelineError(file, "tests of different fuel amounts (all meter readings are equal, R² undefined)")
    r2 = 1.0 - float(np.sum((m - ratio * b) ** 2)) / ss_tot
    return ratio, r2


def fuel_meter_part(df: pd.DataFrame, *, file: str = "fuel_meter.csv") -> dict:
    """The ``vehicle.json`` keys of the fuel meter from a reader's DataFrame.

    Parameters
    ----------
    df : DataFrame
        ``fuel_meter.csv`` with columns ``bag_fuel_g, meter_fuel_g`` and the
        file line as index.
    file : str, optional
        Named in errors.

    Returns
    -------
    dict
        ``{"fuel_meter_ratio": r, "fuel_meter_r2": R²}``.
    """
    ratio, r2 = fuel_meter_ratio(df["bag_fuel_g"].to_numpy(), df["meter_fuel_g"].to_numpy(),
                                 file=file, lines=df.index.to_numpy())
    return {"fuel_meter_ratio": ratio, "fuel_meter_r2": r2}
