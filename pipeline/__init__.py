"""Teardown-kit pipeline: raw benchmarking data in, simulator inputs out.

Four layers, one sub-package each, each importing only the ones below it and the
shared base (``errors``, ``units``, ``provenance``: the audit trail):
``kit`` (the kit contract, its readers and checks), ``derive`` (one module per
derived model input: ``engine_map`` grids fuel, ``torque_converter`` mirrors K
for back-drive, ...), ``uncertainty`` (resampling, V&V 20 validation) and
``workflow`` (the glue of the Snakemake rules in ``workflow/``).
"""

__version__ = "0.1.0"
