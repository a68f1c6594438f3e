"""One run's section of the report: its figures, its interactive traces and its notes.

Apart from :mod:`reporting.build` so that the processes drawing the runs' sections
(:mod:`reporting.runs_worker`, started by :func:`reporting.build.drawing_figures`) import only what
drawing needs: matplotlib, xarray and the two figure modules, not the page's templates, tables and
settings (about 0.2 s less of a worker's start).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from reporting import figures as F
from reporting import traces as T


def run_section(item: tuple[str, Path, pd.DataFrame | None]) -> dict:
    """One run's section: its trace panel and fuel histograms (PNG data URIs), its traces for the
    interactive plots (:func:`reporting.traces.run_payload`, JSON text) and its notes.

    Parameters
    ----------
    item : tuple
        ``(key, path, measured)``: the run's key (``<test weight>_<cycle>``), its trace file
        (``reports/<vehicle>/traces/<key>.nc``) and the measured trace drawn beside it, or ``None``.
    """
    import xarray as xr

    key, path, meas = item
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
    title = ds.attrs.get("title", key)
    return {
        "key": key,
        "title": title,
        "test_weight": str(ds.attrs.get("test_weight", "")),
        "cycle": str(ds.attrs.get("cycle", "")),
        "panel": F.png_data_uri(F.trace_panel(ds, title, meas), tight=False),
        "hist": F.png_data_uri(F.fuel_histograms(ds, title), tight=False),
        "traces": T.payload_json(T.run_payload(key, title, ds, meas)),
        "has_measured": meas is not None,
        "notes": {k: v for k, v in ds.attrs.items() if k.endswith(("_g", "_pct", "_s"))},
    }
