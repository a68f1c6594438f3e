"""Engine and torque-converter rotating inertias.

The engine-plus-impeller inertia is fitted to an ignition-off spin-down in
park (``engine_spindown.csv``): the inertia that makes a spin-down simulated
from the logged (negative) CAN torque follow the logged speed down to an end
speed. The converter's own inertia is estimated from its mass and diameter
and split between impeller and turbine; the engine alone is the fitted total
less the impeller's part.

References
----------
SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
Using ALPHA.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError
from pipeline.units import RPM_TO_RADPS

SPINDOWN_COLUMNS = ("time_s", "speed_rpm", "torque_Nm")


def converter_inertia_kgm2(mass_kg: float, diameter_m: float, k: float) -> float:
    """Estimate a torque converter's rotating inertia from its mass and diameter.

    Parameters
    ----------
    mass_kg : float
        Converter mass [kg].
    diameter_m : float
        Converter outer diameter [m].
    k : float
        Shape coefficient of :math:`J = k m r^2` [-].

    Returns
    -------
    float
        Inertia [kg·m²].

    Notes
    -----
    .. math:: J = k \\, m \\, r^2, \\quad r = D / 2

    The study's estimate (12.568 kg, 0.273 m -> 0.0585 kg·m²) reproduces
    with :math:`k = 0.25` (12.568 · 0.1365² · 0.25 = 0.05854), i.e.
    :math:`J = m D^2 / 16`. That is the coefficient of a thin disc about a
    diameter, not about its spin axis (0.5); for a converter it reads best as
    an empirical allowance for mass concentrated towards the hub and the
    fluid not spinning as a rigid body. It is a parameter because it is an
    assumption, not a measurement.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (converter inertia estimated from mass and diameter).
    """
    if not (mass_kg > 0 and diameter_m > 0 and k > 0):
        raise ValueError(f"mass, diameter and k must be > 0, got {mass_kg} kg, {diameter_m} m, k={k}")
    return k * mass_kg * (diameter_m / 2.0) ** 2


def split_converter_inertia(tc_total_kgm2: float, impeller_share: float) -> tuple[float, float]:
    """Split a converter's inertia into impeller (engine side) and turbine parts.

    Parameters
    ----------
    tc_total_kgm2 : float
        Converter inertia [kg·m²].
    impeller_share : float
        Fraction on the impeller, in (0, 1] [-].

    Returns
    -------
    impeller_kgm2, turbine_kgm2 : float
        [kg·m²], summing to ``tc_total_kgm2``.

    Notes
    -----
    :math:`J_{imp} = s J_{tc}`, :math:`J_{tur} = (1 - s) J_{tc}`.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (split 2/3 impeller, 1/3 turbine).
    """
    if not (0 < impeller_share <= 1):
        raise ValueError(f"impeller_share must be in (0, 1], got {impeller_share}")
    imp = tc_total_kgm2 * impeller_share
    return imp, tc_total_kgm2 - imp


def simulate_spindown(time_s, torque_Nm, inertia_kgm2: float, speed0_rpm: float) -> np.ndarray:
    """Speed of a free spin-down driven by a logged torque.

    Parameters
    ----------
    time_s : array_like
        Sample times, increasing [s].
    torque_Nm : array_like
        Torque acting on the rotating mass at each time (negative: drag) [Nm].
    inertia_kgm2 : float
        Rotating inertia [kg·m²].
    speed0_rpm : float
        Speed at ``time_s[0]`` [rpm].

    Returns
    -------
    numpy.ndarray
        Speed at each time [rpm].

    Notes
    -----
    :math:`J \\, d\\omega/dt = T(t)`, so
    :math:`\\omega(t) = \\omega_0 + \\frac{1}{J} \\int_{t_0}^{t} T \\, dt`;
    the integral is the trapezoidal rule, exact for torque linear between
    samples.
    """
    t = np.asarray(time_s, dtype=float)
    tq = np.asarray(torque_Nm, dtype=float)
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (tq[1:] + tq[:-1]) * np.diff(t))])
    return speed0_rpm + impulse / inertia_kgm2 / RPM_TO_RADPS


@dataclasses.dataclass(frozen=True)
class SpindownFit:
    """Result of :func:`fit_spindown_inertia`.

    Attributes
    ----------
    inertia_kgm2 : float
        Fitted inertia [kg·m²].
    speed0_rpm : float
        Fitted speed at the window's first sample [rpm].
    start_index, end_index : int
        Positions (0-based, into the given arrays) of the fit window,
        inclusive: from the peak speed to the last sample at or above the end
        speed.
    rms_error_rpm : float
        RMS of simulated minus logged speed over the window [rpm].
    n_points : int
        Samples in the window.
    """

    inertia_kgm2: float
    speed0_rpm: float
    start_index: int
    end_index: int
    rms_error_rpm: float
    n_points: int


def check_spindown(df: pd.DataFrame, file: str = "engine_spindown.csv") -> None:
    """Check a spin-down log's columns and numbers.

    Raises
    ------
    KitError
        A missing column, a non-finite number or time not strictly
        increasing (naming the line).
    """
    for c in SPINDOWN_COLUMNS:
        if c not in df.columns:
            raise KitError(file, f"a column '{c}'", column=c, found="missing")
    for c in SPINDOWN_COLUMNS:
        v = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(v)
        if bad.any():
            i = df.index[bad][0]
            raise KitError(file, "a finite number", column=c, line=int(i), found=df[c].loc[i])
    t = df["time_s"].to_numpy(dtype=float)
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = df.index[back[0] + 1]
        raise KitError(file, "time strictly increasing", column="time_s", line=int(i), found=t[back[0] + 1])


def fit_spindown_inertia(
    time_s, speed_rpm, torque_Nm, end_speed_rpm: float = 500.0, file: str = "engine_spindown.csv"
) -> SpindownFit:
    """Fit the rotating inertia that makes a simulated spin-down match the log.

    Parameters
    ----------
    time_s, speed_rpm, torque_Nm : array_like
        The logged spin-down [s], [rpm], [Nm] (CAN torque, negative).
    end_speed_rpm : float
        The fit uses samples from the peak speed down to this speed [rpm].
    file : str
        File name for error messages.

    Returns
    -------
    SpindownFit

    Raises
    ------
    PipelineError
        The log never falls to ``end_speed_rpm`` after its peak, has fewer
        than 3 samples in the window, or its torque does not decelerate the
        engine (net drag impulse not negative).

    Notes
    -----
    With :math:`I(t) = \\int_{t_0}^{t} T \\, dt` (trapezoidal), the simulated
    speed is :math:`\\omega(t) = \\omega_0 + x I(t)` with :math:`x = 1/J`.
    Both :math:`\\omega_0` and :math:`x` are fitted by linear least squares
    over the window, so one noisy first sample does not bias the inertia.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (inertia fitted to an ignition-off spin-down in park down to
    500 rpm).
    """
    t = np.asarray(time_s, dtype=float)
    n = np.asarray(speed_rpm, dtype=float)
    tq = np.asarray(torque_Nm, dtype=float)
    if len(t) < 3:
        raise PipelineError(file, f"a spin-down needs at least 3 samples, found {len(t)}")
    i0 = int(np.argmax(n))
    below = np.flatnonzero(n[i0:] < end_speed_rpm)
    if below.size == 0:
        raise PipelineError(file, f"the spin-down never falls below {end_speed_rpm:g} rpm after its peak "
                                  f"{n[i0]:g} rpm (lowest {n[i0:].min():g} rpm): the fit needs the log down to "
                                  "that speed")
    i1 = i0 + int(below[0]) - 1
    if i1 - i0 + 1 < 3:
        raise PipelineError(file, f"only {i1 - i0 + 1} samples between the peak speed and {end_speed_rpm:g} rpm; "
                                  "the fit needs at least 3")
    tw, nw, qw = t[i0:i1 + 1], n[i0:i1 + 1], tq[i0:i1 + 1]
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (qw[1:] + qw[:-1]) * np.diff(tw))])
    if impulse[-1] >= 0:
        raise PipelineError(file, "the logged torque does not decelerate the engine (net impulse >= 0 N·m·s): "
                                  "a spin-down needs negative (drag) CAN torque")
    a = np.column_stack([np.ones_like(impulse), impulse])
    (w0, x), *_ = np.linalg.lstsq(a, nw * RPM_TO_RADPS, rcond=None)
    if not x > 0:
        raise PipelineError(file, "the logged speed does not fall with the logged drag torque: "
                                  "no positive inertia fits")
    j = 1.0 / float(x)
    speed0 = float(w0) / RPM_TO_RADPS
    sim = simulate_spindown(tw, qw, j, speed0)
    rms = float(np.sqrt(np.mean((sim - nw) ** 2)))
    return SpindownFit(j, speed0, i0, i1, rms, int(i1 - i0 + 1))


def inertia_entries(total_kgm2: float, tc_total_kgm2: float, impeller_share: float) -> dict[str, float]:
    """The ``inertia`` entries of ``vehicle.json``.

    Parameters
    ----------
    total_kgm2 : float
        Fitted engine-plus-impeller inertia [kg·m²].
    tc_total_kgm2 : float
        Converter inertia [kg·m²].
    impeller_share : float
        Impeller's fraction of it [-].

    Returns
    -------
    dict
        ``total_kgm2``, ``engine_kgm2``, ``tc_total_kgm2``,
        ``tc_impeller_kgm2``, ``tc_turbine_kgm2``.

    Notes
    -----
    :math:`J_{engine} = J_{total} - J_{imp}`: the spin-down's fitted inertia
    counts the engine and the impeller, which is bolted to the crankshaft;
    the turbine, coupled only through the fluid, is not counted.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (0.2 - 2/3 · 0.0585 = 0.161 kg·m²).
    """
    imp, tur = split_converter_inertia(tc_total_kgm2, impeller_share)
    engine = total_kgm2 - imp
    if not engine > 0:
        raise PipelineError("engine_spindown.csv", f"fitted total inertia {total_kgm2:.4g} kg·m² is not above the "
                                                   f"impeller's estimated {imp:.4g} kg·m²")
    return {"total_kgm2": float(total_kgm2), "engine_kgm2": float(engine), "tc_total_kgm2": float(tc_total_kgm2),
            "tc_impeller_kgm2": float(imp), "tc_turbine_kgm2": float(tur)}
