"""The validation report: one self-contained HTML page per vehicle.

Reads only the outputs of earlier stages (``derived/<vehicle>/`` with their
provenance records, ``reports/<vehicle>/`` from the simulator, the kit's
``vehicle.yaml`` and optional ``provenance.yaml``) and writes
``reports/<vehicle>.html``: figures embedded as PNG data URIs, tables as HTML,
rendered with a Jinja2 template. No external request, no date of its own:
the same inputs give the same bytes.
"""
