"""The kit layer: the raw inputs' contract, their readers and their checks.

``schema`` (``vehicle.yaml`` and ``provenance.yaml``, the kit loader), ``kinds`` (one record per kit
file kind), ``readers`` (with ``labtext``, ``labfiles`` and ``steady_state`` for the lab's own formats),
``plausibility`` and ``calibration`` (what a kit may say), ``cycles`` (EPA's schedules),
``scaffold`` (a new kit) and ``check_cache`` (a kit that passed, remembered). It imports nothing
from ``pipeline.derive``, ``pipeline.uncertainty`` or ``pipeline.workflow``.
"""
