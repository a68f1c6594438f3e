"""The bundled vehicle simulator: forward-looking, energy-audited, numba-compiled.

``simulate`` reads only ``derived/<vehicle>/`` and the kit's ``vehicle.yaml``
and writes ``reports/<vehicle>/`` (results, energy audit, traces,
performance). See ``docs/simulator.md``.
"""
