"""Fuel bases of the engine map: conversion by energy between fuels, the idle point on the map's basis, BSFC
and brake efficiency.

Every function takes arrays and floats.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.units import J_PER_KWH, RPM_TO_RADPS


def convert_fuel_by_energy(fuel_g_per_s, from_lhv_MJ_per_kg: float, to_lhv_MJ_per_kg: float):
    """Convert a fuel mass flow to the mass flow of another fuel of equal energy.

    Parameters
    ----------
    fuel_g_per_s : array_like
        Mass flow of the fuel it was measured with [g/s].
    from_lhv_MJ_per_kg : float
        Lower heating value of that fuel [MJ/kg].
    to_lhv_MJ_per_kg : float
        Lower heating value of the target fuel [MJ/kg].

    Returns
    -------
    numpy.ndarray or float
        Mass flow of the target fuel carrying the same chemical energy [g/s].

    Notes
    -----
    The engine is assumed to need the same fuel energy for the same work:

    .. math:: \\dot m_{to} = \\dot m_{from} \\, LHV_{from} / LHV_{to}

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (map fuel and vehicle-test fuel differ; flows are converted by
    energy).
    """
    if not (from_lhv_MJ_per_kg > 0 and to_lhv_MJ_per_kg > 0):
        raise ValueError(f"lower heating values must be > 0 MJ/kg, got {from_lhv_MJ_per_kg}, {to_lhv_MJ_per_kg}")
    out = np.asarray(fuel_g_per_s, dtype=float) * (from_lhv_MJ_per_kg / to_lhv_MJ_per_kg)
    return float(out) if out.ndim == 0 else out


def idle_fuel_on_map_basis(
    idle_fuel_g_per_s: float,
    *,
    instrument: str,
    fuel_lhv_MJ_per_kg: float,
    map_fuel_lhv_MJ_per_kg: float,
    fuel_meter_ratio: float | None = None,
) -> float:
    """Put a kit's idle fuel rate on the engine map's basis (bag basis, map fuel).

    Parameters
    ----------
    idle_fuel_g_per_s : float
        The idle fuel rate as written in ``vehicle.yaml`` [g/s].
    instrument : {"fuel_meter", "bag", "engine_dyno"}
        What measured it. A ``fuel_meter`` figure is divided by the car's
        meter/bag ratio first; ``bag`` and ``engine_dyno`` figures are taken
        as they are.
    fuel_lhv_MJ_per_kg : float
        Lower heating value of the fuel the figure is expressed in [MJ/kg].
    map_fuel_lhv_MJ_per_kg : float
        Lower heating value of the engine map's fuel [MJ/kg].
    fuel_meter_ratio : float, optional
        Fuel-meter reading over bag-emissions fuel [-]; required for a
        ``fuel_meter`` figure.

    Returns
    -------
    float
        Idle fuel rate in the map fuel on the bag basis [g/s].

    Notes
    -----
    .. math:: \\dot m_{idle,map} = \\frac{\\dot m_{idle}}{r_{meter}}
              \\frac{LHV_{fuel}}{LHV_{map}}

    with :math:`r_{meter} = 1` unless the figure came from the fuel meter.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (idle point from the vehicle's fuel meter; meter read 96.56 %
    of bag fuel).
    """
    if instrument == "fuel_meter":
        if fuel_meter_ratio is None or not (fuel_meter_ratio > 0 and math.isfinite(fuel_meter_ratio)):
            raise ValueError(f"a fuel-meter idle figure needs a finite meter/bag ratio > 0, got {fuel_meter_ratio!r}")
        bag_g_per_s = idle_fuel_g_per_s / fuel_meter_ratio
    elif instrument in ("bag", "engine_dyno"):
        bag_g_per_s = idle_fuel_g_per_s
    else:
        raise ValueError(f"instrument must be fuel_meter, bag or engine_dyno, got {instrument!r}")
    return convert_fuel_by_energy(bag_g_per_s, fuel_lhv_MJ_per_kg, map_fuel_lhv_MJ_per_kg)


def bsfc_g_per_kWh(fuel_g_per_s, speed_rpm, torque_Nm):
    """Brake-specific fuel consumption, NaN where brake power is not positive.

    Parameters
    ----------
    fuel_g_per_s : array_like
        Fuel flow [g/s].
    speed_rpm, torque_Nm : array_like
        Engine speed [rpm] and brake torque [Nm] (broadcast against fuel).

    Returns
    -------
    numpy.ndarray
        BSFC [g/kWh].

    Notes
    -----
    .. math:: BSFC = \\frac{3.6 \\times 10^6 \\, \\dot m}{T \\, \\omega},
              \\quad \\omega = 2 \\pi n / 60

    with :math:`\\dot m` in g/s and :math:`T \\omega` in W.
    """
    power_W = np.asarray(torque_Nm, dtype=float) * np.asarray(speed_rpm, dtype=float) * RPM_TO_RADPS
    fuel = np.asarray(fuel_g_per_s, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(power_W > 0, J_PER_KWH * fuel / power_W, np.nan)
    return out


def brake_efficiency(bsfc_g_per_kWh_, lhv_MJ_per_kg: float):
    """Brake thermal efficiency from BSFC and the fuel's lower heating value.

    Parameters
    ----------
    bsfc_g_per_kWh_ : array_like
        BSFC [g/kWh].
    lhv_MJ_per_kg : float
        Lower heating value of the fuel the BSFC is in [MJ/kg] (= [kJ/g]).

    Returns
    -------
    numpy.ndarray or float
        Efficiency [-].

    Notes
    -----
    .. math:: \\eta = \\frac{3600 \\, \\text{kJ/kWh}}{BSFC \\cdot LHV}
    """
    out = 3600.0 / (np.asarray(bsfc_g_per_kWh_, dtype=float) * lhv_MJ_per_kg)
    return float(out) if np.ndim(out) == 0 else out
