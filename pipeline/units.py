"""Unit conversion at the kit's edge: a lab's units to ours, read by pint.

Our units are the suffixes of the kit contract's column names (``_rpm``,
``_Nm``, ``_g_per_s``, ...). A lab that logs in other units declares them in
``vehicle.yaml`` (``columns:``) and :func:`to_ours` converts, so no user
edits a number by hand. Any unit string pint understands is accepted
(``kg/h``, ``lbf*ft``, ``kPa``, ``degF``, ``rad/s``, ``km/h``, ...), plus the
spellings labs write that pint reads otherwise (``Nm`` is a torque here, not
nanometres; ``C`` and ``F`` are temperatures in a temperature column, not
coulomb and farad; see :data:`LAB_SPELLINGS`). A unit of another dimension
than the column's (``kg/h`` for a torque) is a :class:`UnitError`.

A rotational speed given as a plain frequency (``Hz``, ``1/min``, ``1/s``)
counts revolutions: 1 Hz is 60 rpm, while ``rad/s`` is 60/(2 pi) rpm.

The registry loads on the first conversion only (about 0.5 s), so a kit
written in our units never pays for it. The constants below are exact
definitions (NIST SP 811) kept as plain floats for the methods that use them.
"""

from __future__ import annotations

import functools
import math
import re

import numpy as np

# plain named constants, for code that converts inside a method (exact definitions, NIST SP 811)
RPM_TO_RADPS = 2.0 * math.pi / 60.0  #: [rad/s] per [rpm]
RADPS_TO_RPM = 60.0 / (2.0 * math.pi)  #: [rpm] per [rad/s]
J_PER_KWH = 3.6e6  #: [J] per [kWh]
INCH_M = 0.0254  #: [m] per [in]

_LBF_N = 4.4482216152605
_FT_M = 0.3048
_LB_KG = 0.45359237
_MILE_M = 1609.344

LBF_TO_N = _LBF_N
MPH_TO_MPS = _MILE_M / 3600.0
LB_TO_KG = _LB_KG
MILE_M = _MILE_M
GALLON_L = 3.785411784

#: our unit (column suffix) -> its pint spelling
PINT_UNITS: dict[str, str] = {
    "rpm": "revolution / minute", "Nm": "newton * meter", "g_per_s": "gram / second", "s": "second",
    "mph": "mile / hour", "bar": "bar", "C": "degC", "pct": "percent", "V": "volt", "A": "ampere", "W": "watt",
    "kg": "kilogram", "g": "gram", "m": "meter", "N": "newton",
}

#: display spelling of our units
OUR_SPELLING = {"rpm": "rpm", "Nm": "Nm", "g_per_s": "g/s", "s": "s", "mph": "mph", "bar": "bar", "C": "C",
                "pct": "%", "V": "V", "A": "A", "W": "W", "kg": "kg", "g": "g", "m": "m", "N": "N"}

#: a few spellings a lab may give for each of our units (for messages; pint accepts many more)
EXAMPLES: dict[str, tuple[str, ...]] = {
    "rpm": ("rpm", "1/min", "rad/s", "Hz"), "Nm": ("Nm", "N.m", "lbf.ft", "lb-ft", "kNm"),
    "g_per_s": ("g/s", "kg/h", "g/h", "mg/s", "lb/h"), "s": ("s", "ms", "min", "h"),
    "mph": ("mph", "km/h", "kph", "m/s"), "bar": ("bar", "mbar", "kPa", "MPa", "psi"),
    "C": ("C", "degC", "K", "F", "degF"), "pct": ("%", "pct", "fraction"), "V": ("V", "mV"), "A": ("A", "mA"),
    "W": ("W", "kW", "hp"), "kg": ("kg", "g", "lb"), "g": ("g", "kg", "mg", "lb"), "m": ("m", "mm", "in", "ft"),
    "N": ("N", "kN", "lbf"),
}

#: lab spellings pint would read as something else, by our unit (case-folded, spaces removed)
LAB_SPELLINGS: dict[str, dict[str, str]] = {
    "Nm": {"nm": "newton * meter", "n-m": "newton * meter", "knm": "kilonewton * meter",
           "lb-ft": "lbf * foot", "lb.ft": "lbf * foot", "lbft": "lbf * foot", "lbs-ft": "lbf * foot",
           "ft-lb": "foot * lbf", "ft.lb": "foot * lbf", "ftlb": "foot * lbf", "ft-lbf": "foot * lbf",
           "lbf-ft": "lbf * foot", "ft-lbs": "foot * lbf"},
    "C": {"°c": "degC", "°f": "degF", "c": "degC", "degc": "degC", "degreec": "degC", "deg.c": "degC", "f": "degF", "degf": "degF",
          "degreef": "degF", "deg.f": "degF", "k": "kelvin"},
    "pct": {"pct": "percent", "fraction": "dimensionless", "-": "dimensionless"},
    "rpm": {"rpm": "revolution / minute", "min-1": "revolution / minute", "min^-1": "revolution / minute", "1/min": "revolution / minute",
            "r/min": "revolution / minute", "u/min": "revolution / minute", "rev/min": "revolution / minute",
            "rev/s": "revolution / second"},
    "mph": {"mph": "mile / hour", "kph": "kilometer / hour", "kmh": "kilometer / hour", "km/h": "kilometer / hour",
            "km/hr": "kilometer / hour"},
    "g_per_s": {"g/s": "gram / second", "g/h": "gram / hour", "kg/h": "kilogram / hour", "g/hr": "gram / hour",
                "kg/hr": "kilogram / hour", "lb/hr": "pound / hour", "lb/h": "pound / hour"},
    # upper-case spellings of test-cell software (RPM, PSI, KPA) that pint, case-sensitive, does not read
    "bar": {"psi": "psi", "kpa": "kilopascal", "bar": "bar", "mbar": "millibar"},
}


_POWER_OF_LENGTH = re.compile(r"\b(mm|cm|dm|m)([23])\b")
_CUBIC_CENTIMETRE = re.compile(r"\bccm?\b")


def _pint_text(unit: str) -> str:
    """A lab's unit text as pint reads it: ``·`` a product, ``cm3``/``dm3``/``m3`` and ``³`` powers, ``cc`` and
    ``ccm`` (German *Kubikzentimeter*) cubic centimetres."""
    text = unit.strip().replace("·", "*").replace("³", "**3").replace("²", "**2")
    text = _CUBIC_CENTIMETRE.sub("cm**3", text)
    return _POWER_OF_LENGTH.sub(r"\1**\2", text)


class UnitError(ValueError):
    """A unit string that is unknown, or of another dimension than its column."""


@functools.lru_cache(maxsize=1)
def registry():
    """The pint registry (loaded on first use)."""
    import pint

    return pint.UnitRegistry()


def unit_of(column: str) -> str | None:
    """Our unit of a canonical column, from its name's suffix (``None`` if unitless)."""
    for unit in sorted(PINT_UNITS, key=len, reverse=True):
        if column.endswith("_" + unit):
            return unit
    return None


def _parse(our_unit: str, their_unit: str):
    ureg = registry()
    folded = their_unit.strip().lower().replace(" ", "")
    spelled = LAB_SPELLINGS.get(our_unit, {}).get(folded, their_unit.strip())
    try:
        parsed = ureg.parse_units(_pint_text(spelled))
    except Exception:  # pint raises several types (UndefinedUnitError, TypeError on "a-b", ...)
        raise UnitError(f"a unit convertible to {OUR_SPELLING[our_unit]} that pint knows "
                        f"(e.g. {', '.join(EXAMPLES[our_unit])}); '{their_unit}' is not one") from None
    angle = "radian" in ureg.Quantity(1.0, parsed).to_root_units().units._units
    if our_unit == "rpm" and not angle:
        parsed = parsed * ureg.revolution  # a plain frequency (Hz, 1/min) counts revolutions
    if our_unit == "pct" and angle:  # pint's radian is dimensionless: 20 deg would pass as 34.9 %
        raise UnitError(f"a unit convertible to % (a fraction, e.g. {', '.join(EXAMPLES[our_unit])}); '{their_unit}' "
                        "is an angle (a throttle plate or pedal angle is no percentage of its travel: convert it "
                        "with the angle of full travel)")
    ours = ureg.parse_units(PINT_UNITS[our_unit])
    if parsed.dimensionality != ours.dimensionality:
        raise UnitError(f"a unit convertible to {OUR_SPELLING[our_unit]} ({_dimension_words(our_unit)}, e.g. "
                        f"{', '.join(EXAMPLES[our_unit])}); '{their_unit}' is {parsed.dimensionality}, "
                        "another dimension")
    return parsed, ours


_DIMENSION_WORDS = {"rpm": "rotational speed", "Nm": "torque", "g_per_s": "mass flow", "s": "time",
                    "mph": "speed", "bar": "pressure", "C": "temperature", "pct": "a fraction", "V": "voltage",
                    "A": "current", "W": "power", "kg": "mass", "g": "mass", "m": "length", "N": "force"}


def _dimension_words(our_unit: str) -> str:
    return _DIMENSION_WORDS[our_unit]


@functools.lru_cache(maxsize=256)
def conversion_or_raise(our_unit: str, their_unit: str) -> tuple[float, float]:
    """``(scale, offset)`` with ``ours = scale * theirs + offset``.

    Raises
    ------
    UnitError
        If ``their_unit`` is unknown or of another dimension than ``our_unit``.
    """
    ureg = registry()
    parsed, ours = _parse(our_unit, their_unit)
    at0 = float(ureg.Quantity(0.0, parsed).to(ours).magnitude)
    at1000 = float(ureg.Quantity(1000.0, parsed).to(ours).magnitude)
    return (at1000 - at0) / 1000.0, at0


def conversion(our_unit: str, their_unit: str) -> tuple[float, float] | None:
    """``(scale, offset)`` taking ``their_unit`` to ``our_unit``, or ``None`` if not convertible."""
    try:
        return conversion_or_raise(our_unit, their_unit)
    except UnitError:
        return None


def to_ours(values, our_unit: str, their_unit: str) -> np.ndarray:
    """Convert an array from a lab's unit to ours.

    Raises
    ------
    UnitError
        If ``their_unit`` cannot be converted to ``our_unit``.
    """
    scale, offset = conversion_or_raise(our_unit, their_unit)
    return np.asarray(values, dtype=float) * scale + offset


def same_quantity(a: str, b: str) -> bool:
    """Whether two unit spellings mean one unit for some column of ours (``rpm`` and ``1/min``, ``C`` and ``degC``).

    Used where the column is not known yet (a units row under a header that names a unit too); the column's own
    conversion checks the dimension later.
    """
    if a.strip() == b.strip():
        return True
    for our_unit in PINT_UNITS:
        ca, cb = conversion(our_unit, a), conversion(our_unit, b)
        if ca is not None and cb is not None and all(math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12)
                                                     for x, y in zip(ca, cb)):
            return True
    return False


def lbf_per_mph_to_N_per_mps(x: float) -> float:
    """Road-load B coefficient [lbf/mph] to [N/(m/s)]."""
    return x * _LBF_N / MPH_TO_MPS


def lbf_per_mph2_to_N_per_mps2(x: float) -> float:
    """Road-load C coefficient [lbf/mph²] to [N/(m/s)²]."""
    return x * _LBF_N / MPH_TO_MPS**2


@functools.lru_cache(maxsize=1024)
def known_unit(text: str) -> bool:
    """Whether a cell reads as a unit: a lab spelling of :data:`LAB_SPELLINGS` or a unit pint parses.

    Used to tell a units row from a header; the conversion itself checks the dimension.
    """
    folded = text.strip().lower().replace(" ", "")
    if not folded or any(folded in spellings for spellings in LAB_SPELLINGS.values()):
        return bool(folded)
    if folded in ("%", "percent"):
        return True
    try:
        registry().parse_units(_pint_text(text))
    except Exception:  # pint raises several types for text that is not a unit
        return False
    return True


#: volume-flow and volume units a fuel column may be given in, converted with the fuel's density
_VOLUME_OF = {"g_per_s": "[length] ** 3 / [time]", "g": "[length] ** 3"}


def is_volume_for(our_unit: str, their_unit: str) -> bool:
    """Whether ``their_unit`` is a volume (or volume flow) where ``our_unit`` is a mass (or mass flow)."""
    if our_unit not in _VOLUME_OF:
        return False
    try:
        parsed = registry().parse_units(_pint_text(their_unit))
    except Exception:  # not a unit pint knows: the mass conversion names it
        return False
    return parsed.dimensionality == registry().get_dimensionality(_VOLUME_OF[our_unit])


def volume_to_mass(values, our_unit: str, their_unit: str, density_kg_per_L: float) -> tuple[np.ndarray, float]:
    """A volume (flow) to our mass (flow) with the fuel's density: ``g = L * density [kg/L] * 1000``.

    Returns
    -------
    values : numpy.ndarray
        In ``our_unit`` (g/s or g).
    scale : float
        Our unit per their unit (the factor applied), for the audit trail.
    """
    ureg = registry()
    parsed = ureg.parse_units(_pint_text(their_unit))
    target = ureg.parse_units("liter / second" if our_unit == "g_per_s" else "liter")
    litres_per_theirs = float(ureg.Quantity(1.0, parsed).to(target).magnitude)
    scale = litres_per_theirs * density_kg_per_L * 1000.0
    return np.asarray(values, dtype=float) * scale, scale
