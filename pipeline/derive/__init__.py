"""The derivation layer: one module per derived model input, the methods.

Each module takes arrays and DataFrames as the kit layer reads them and returns one piece of
``derived/<vehicle>/``; ``chain`` holds the adapters (kit and settings in, the piece out) that the
rule scripts and the uncertainty step both call, and ``figures`` the derived inputs' figures. It
imports the kit layer and the shared modules (``pipeline.errors``, ``pipeline.units``,
``pipeline.provenance``), never ``pipeline.uncertainty`` or ``pipeline.workflow``.
"""
