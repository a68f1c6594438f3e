"""Teardown-kit pipeline: raw benchmarking data in, simulator inputs out.

Each module turns one kind of raw measurement into one derived model input
(``engine_map`` grids fuel, ``torque_converter`` mirrors K for back-drive, ...).
Orchestration lives in the Snakefile and ``workflow/``; this package holds the
methods, the kit contract (``kit``, ``readers``) and the audit trail
(``provenance``).
"""

__version__ = "0.1.0"
