"""Tire rolling radius from the size printed on the sidewall.

The radius links vehicle speed to wheel (and so engine) speed and wheel
torque to tractive force, so every force and speed in the simulator depends
on it.
"""

from __future__ import annotations

import math
import re

from pipeline.errors import KitError
from pipeline.units import INCH_M

__all__ = ["parse_tire_size", "unloaded_radius_m", "rolling_radius_m"]

_SIZE = re.compile(r"^\s*(?:P|LT)?\s*(\d{3})\s*/\s*(\d{2,3})\s*Z?R\s*(\d{2}(?:\.\d)?)\s*$", re.IGNORECASE)


def parse_tire_size(size: str, *, file: str = "vehicle.yaml") -> tuple[float, float, float]:
    """Section width, aspect ratio and rim diameter of a metric tire size.

    Parameters
    ----------
    size : str
        Metric size such as ``"215/60R16"`` (also ``P215/60 R16``, ``ZR``).
    file : str, optional
        Named in errors.

    Returns
    -------
    width_mm, aspect_pct, rim_in : float
        Section width [mm], sidewall height per width [%], rim diameter [in].

    Raises
    ------
    KitError
        If ``size`` is not a metric size.
    """
    m = _SIZE.match(str(size))
    if not m:
        raise KitError(file, "a metric tire size like 215/60R16 (width/aspect R rim)", column="tire.size", found=size)
    return float(m.group(1)), float(m.group(2)), float(m.group(3))


def unloaded_radius_m(width_mm: float, aspect_pct: float, rim_in: float) -> float:
    """Free (unloaded) radius of a tire [m].

    Parameters
    ----------
    width_mm : float
        Section width [mm].
    aspect_pct : float
        Sidewall height as a percentage of the width [%].
    rim_in : float
        Rim diameter [in].

    Returns
    -------
    float
        Radius [m].

    Notes
    -----
    .. math:: r_0 = \\tfrac{1}{2}\\, d_{rim} \\cdot 0.0254 + w \\cdot \\frac{a}{100} \\cdot 10^{-3}

    (half the rim diameter plus one sidewall height).
    """
    return 0.5 * rim_in * INCH_M + width_mm * 1e-3 * aspect_pct / 100.0


def rolling_radius_m(size: str | None = None, *, given_m: float | None = None,
                     factor: float, file: str = "vehicle.yaml") -> float:
    """Rolling radius: the kit's own value, else the size's radius times a factor.

    Parameters
    ----------
    size : str, optional
        Metric tire size (``"215/60R16"``); needed when ``given_m`` is None.
    given_m : float, optional
        A measured rolling radius from the kit [m]; returned unchanged.
    factor : float
        Rolling radius per unloaded radius [-] (the workflow's
        ``driveline.rolling_radius_factor``: assumed about 0.98, a loaded,
        rolling radial tire runs about 2 % below its free radius).
    file : str, optional
        Named in errors.

    Returns
    -------
    float
        Rolling radius [m].

    Notes
    -----
    .. math:: r = f \\cdot r_0

    with :math:`r_0` from :func:`unloaded_radius_m`.
    """
    if given_m is not None:
        if not (math.isfinite(given_m) and given_m > 0):
            raise KitError(file, "rolling radius > 0 m", column="tire.rolling_radius_m", found=given_m)
        return float(given_m)
    if size is None:
        raise KitError(file, "tire.size or tire.rolling_radius_m", column="tire")
    if not (0.5 < factor <= 1.0):
        raise KitError(file, "a rolling-radius factor in (0.5, 1]", column="rolling_radius_factor", found=factor)
    return factor * unloaded_radius_m(*parse_tire_size(size, file=file))
