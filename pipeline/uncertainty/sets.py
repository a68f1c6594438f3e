"""The uncertainty step's sets, by name, without the resampling code (docs/uncertainty.md).

The workflow reads these when it parses its rules (``workflow/rules/uncertainty.smk``:
the ``set`` wildcard, the batches of a vehicle), so this module imports nothing
heavy: importing :mod:`pipeline.uncertainty.resampling` (pandas, xarray, the derivations)
at parse time cost every build, a no-op included, about 0.6 s.
:mod:`pipeline.uncertainty.resampling` checks that its ``INPUTS`` are these, in this order.
"""

from __future__ import annotations

#: each resampled input's name and the kit file (``KIT.md`` kind) it redraws, in derivation order
INPUT_KINDS: dict[str, str] = {
    "engine_map": "engine_map",
    "engine_spindown": "engine_spindown",
    "trans_efficiency": "trans_efficiency",
    "trans_spin_loss": "trans_spin_loss",
    "torque_converter": "torque_converter",
    "line_pressure": "line_pressure",
    "coastdown_drive": "coastdown_drive",
    "fuel_meter": "fuel_meter",
    "accessory_load": "accessory_load",
}
INPUT_NAMES = tuple(INPUT_KINDS)
#: the set in which every present input is resampled (the interval)
JOINT = "joint"


def present_inputs(kit) -> list[str]:
    """The resampled inputs this kit has a file for."""
    return [name for name, kind in INPUT_KINDS.items() if kit.has(kind)]


#: the derivations the V&V 20 step's parametric bootstrap of the method runs (docs/validation.md), each with the
#: kit files it generates from its truth at the kit's own test points, in derivation order
METHOD_KINDS: dict[str, tuple[str, ...]] = {
    "engine_map": ("engine_map",),
    "torque_converter": ("torque_converter",),
    "transmission": ("trans_efficiency", "trans_spin_loss"),
    "line_pressure": ("line_pressure",),
    "road_load": ("coastdown_drive",),
}
METHOD_NAMES = tuple(METHOD_KINDS)


def present_derivations(kit) -> list[str]:
    """The derivations of the method's bootstrap this kit has every file for."""
    return [name for name, kinds in METHOD_KINDS.items() if all(kit.has(k) for k in kinds)]
