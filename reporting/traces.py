"""The runs' traces as data for the report's interactive plots.

Each run's section carries its trace, and the kit's measured trace of the same
test weight and cycle where there is one, as a compact, deterministic JSON
payload that ``static/traces.js`` decodes and draws with uPlot (vendored in
``static/``, see ``static/README.md``). The static PNG panel of the run
(:func:`reporting.figures.trace_panel`) stays in the page for print and for a
browser without scripts.

Encoding: every channel is rounded to a fixed number of decimals (:data:`PANELS`:
0.01 mph, 1 rpm, 0.1 Nm, 0.1 mg/s, 1 mg; finer than a reader reads off a plot),
stored as the int32 differences of its successive values, all channels of a run
concatenated, split into byte planes (the lowest byte of every value, then the
next, ...: the upper planes are almost all 0 or 255), compressed with zlib
(level 7, :data:`ZLIB_LEVEL`) and written as base64. The same trace gives the same bytes; the
browser inflates it with its own ``DecompressionStream`` (no library). A
1,369 s UDDS run, ten channels at 10 Hz, takes about 100 kB of the page (its
float32 values, 550 kB; the differences unsplit, 114 kB).

The sample rate is the trace file's own: :data:`SAMPLE_STEP_S` (0.1 s, the
simulator's ``trace_every`` of 10 at its 0.01 s step). A shift lasts about
0.3 s, three samples; at 0.2 s it would be one or two, at 1 s none.
"""

from __future__ import annotations

import base64
import json
import zlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

#: the stored sample step [s]: every sample of the simulator's trace (``simulate.core.default_options``:
#: ``trace_every=10`` at ``step_s=0.01``). Coarser, and a 0.3 s shift loses its samples.
SAMPLE_STEP_S = 0.1

#: decimals of the stored time [s] (1 ms: a measured trace may be logged faster than the model's)
TIME_DECIMALS = 3

MPS_TO_MPH = 3600.0 / 1609.344

#: zlib's level for the byte planes. Measured on the Malibu's UDDS run (712 kB of planes): level 9
#: takes 0.24 s for 74.7 kB, 7 takes 0.03 s for 78.8 kB, 6 takes 0.02 s for 80.0 kB; the runs'
#: payloads are on the report's critical path, eight of them, so 7: 5 % more bytes, an eighth the time
ZLIB_LEVEL = 7

#: the panels of a run, top to bottom: ``(id, label, kind, series)``; each series is
#: ``(source, variable, name, decimals)``, ``source`` ``"model"`` (the trace file, variables of
#: ``simulate.results.trace_dataset``, speeds shown in mph) or ``"test"`` (the kit's measured trace,
#: ``pipeline.kit.readers`` spec ``trace``). ``kind``: ``"line"``, ``"step"`` (gear) or ``"state"`` (0 / 1).
PANELS: tuple[tuple[str, str, str, tuple[tuple[str, str, str, int], ...]], ...] = (
    ("speed", "vehicle speed [mph]", "line", (("model", "target_speed_mph", "target", 2),
                                              ("model", "vehicle_speed_mph", "model", 2),
                                              ("test", "vehicle_speed_mph", "test", 2))),
    ("gear", "gear", "step", (("model", "gear", "model", 0), ("test", "gear", "test", 0))),
    ("engine_speed", "engine speed [rpm]", "line", (("model", "engine_speed_rpm", "model", 0),
                                                    ("test", "engine_speed_rpm", "test", 0))),
    ("slip", "converter slip [rpm]", "line", (("model", "converter_slip_rpm", "model", 0),
                                              ("test", "tc_slip_rpm", "test", 0))),
    ("engine_torque", "engine torque [Nm]", "line", (("model", "engine_torque_Nm", "model", 1),)),
    ("output_torque", "transmission output torque [Nm]", "line", (("model", "trans_output_torque_Nm", "model", 0),
                                                                  ("test", "trans_output_torque_Nm", "test", 0))),
    ("fuel_rate", "fuel rate [g/s]", "line", (("model", "fuel_map_g_per_s", "map only", 4),
                                              ("model", "fuel_g_per_s", "with transient terms", 4),
                                              ("test", "fuel_g_per_s", "test", 4))),
    ("cumulative_fuel", "cumulative fuel [g]", "line", (("model", "cumulative_fuel_g", "model", 3),)),
    ("lockup", "lockup clutch (1: applied, 0: open)", "state", (("model", "lockup", "model", 0),)),
    ("fuel_cut", "decel fuel cut-off (1: fuel cut, 0: fuelled)", "state", (("model", "fuel_cut", "model", 0),)),
)


def model_series(ds, name: str) -> np.ndarray | None:
    """A variable of a simulator trace in the report's units (speeds in mph), or None if absent."""
    if name == "target_speed_mph":
        return ds["target_speed_mps"].values.astype(float) * MPS_TO_MPH if "target_speed_mps" in ds else None
    if name == "vehicle_speed_mph":
        return ds["speed_mps"].values.astype(float) * MPS_TO_MPH if "speed_mps" in ds else None
    return ds[name].values.astype(float) if name in ds else None


def _every(time_s: np.ndarray, step_s: float) -> np.ndarray:
    """Indices keeping one sample per ``step_s`` [s] (all of them when the trace is that fine or coarser)."""
    if len(time_s) < 2:
        return np.arange(len(time_s))
    dt = float(np.median(np.diff(time_s)))
    k = max(1, int(round(step_s / dt))) if dt > 0 else 1
    return np.arange(0, len(time_s), k)


class _Packer:
    """Channels as rounded int32 differences, concatenated (see the module docstring)."""

    def __init__(self):
        self.parts: list[np.ndarray] = []
        self.offset = 0

    def add(self, values: np.ndarray, decimals: int) -> dict:
        x = np.asarray(values, dtype=float)
        missing = ~np.isfinite(x)
        q = np.zeros(len(x), dtype=np.int64)
        q[~missing] = np.round(x[~missing] * 10.0 ** decimals).astype(np.int64)
        if missing.any():  # a gap repeats the last value (so its differences are zero) and is listed
            idx = np.where(~missing, np.arange(len(x)), 0)
            np.maximum.accumulate(idx, out=idx)
            q = q[idx]
            if missing[0]:
                q[: int(np.argmin(missing))] = 0
        d = np.diff(q, prepend=0)
        if np.abs(d).max(initial=0) >= 2**31:
            raise ValueError(f"a trace channel does not fit {decimals} decimals in int32 differences")
        spec = {"offset": self.offset, "n": len(x), "decimals": int(decimals), "gaps": _runs(missing)}
        self.parts.append(d.astype("<i4"))
        self.offset += len(x)
        return spec

    def blob(self) -> str:
        ints = np.concatenate(self.parts) if self.parts else np.zeros(0, "<i4")
        planes = ints.view(np.uint8).reshape(-1, 4).T.tobytes()  # byte 0 of every value, then byte 1, ...
        return base64.b64encode(zlib.compress(planes, ZLIB_LEVEL)).decode("ascii")


def _runs(mask: np.ndarray) -> list[list[int]]:
    """``[[start, stop), ...]`` of the True runs of ``mask``."""
    if not mask.any():
        return []
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return [[int(a), int(b)] for a, b in zip(edges[::2], edges[1::2])]


def _range_text(values: list[np.ndarray], decimals: int) -> str:
    x = np.concatenate([v[np.isfinite(v)] for v in values]) if values else np.array([])
    if not x.size:
        return "no values"
    return f"{np.min(x):,.{min(decimals, 2)}f} to {np.max(x):,.{min(decimals, 2)}f}"


def run_payload(key: str, title: str, ds, measured: pd.DataFrame | None = None,
                step_s: float = SAMPLE_STEP_S) -> dict:
    """One run's traces for the interactive plots: panels, series and the encoded data.

    Parameters
    ----------
    key : str
        The run's key (``<test weight>_<cycle>``, the trace file's stem).
    title : str
        The run's title.
    ds : xarray.Dataset
        The simulator's trace (``reports/<v>/traces/<key>.nc``).
    measured : DataFrame, optional
        The kit's measured trace of the same test weight and cycle (``traces/<test_id>.csv``).
    step_s : float
        The stored sample step [s] (:data:`SAMPLE_STEP_S`).

    Returns
    -------
    dict
        ``key``, ``title``, ``sources`` (per source: the stored time's spec), ``panels`` (each with
        ``id``, ``label``, ``kind``, ``description`` for a screen reader and its ``series``: ``id``,
        ``source``, ``name``, the channel's spec) and ``data`` (base64 of the zlib-compressed int32
        differences).
    """
    pack = _Packer()
    t_model = ds["time_s"].values.astype(float)
    keep = {"model": _every(t_model, step_s)}
    sources = {"model": {"time": pack.add(t_model[keep["model"]], TIME_DECIMALS)}}
    frames = {"model": None}
    if measured is not None and "time_s" in measured and len(measured):
        t_test = measured["time_s"].to_numpy(float)
        keep["test"] = _every(t_test, step_s)
        sources["test"] = {"time": pack.add(t_test[keep["test"]], TIME_DECIMALS)}
        frames["test"] = measured
    panels = []
    for pid, label, kind, series in PANELS:
        out, ranges = [], []
        for source, var, name, decimals in series:
            if source not in sources:
                continue
            if source == "model":
                y = model_series(ds, var)
            else:
                y = frames["test"][var].to_numpy(float) if var in frames["test"] else None
            if y is None or not np.isfinite(y).any():
                continue
            y = y[keep[source]]
            out.append({"id": f"{source}:{var}", "source": source, "variable": var, "name": name,
                        **pack.add(y, decimals)})
            ranges.append((name, y, decimals))
        if not any(s["source"] == "model" for s in out):
            continue
        if kind == "state":
            words = "; ".join(f"{name} 1 during {100 * np.nanmean(y > 0.5):.1f} % of the run" for name, y, _ in ranges)
        else:
            words = "; ".join(f"{name} {_range_text([y], d)}" for name, y, d in ranges)
        panels.append({"id": pid, "label": label, "kind": kind, "series": out,
                       "description": f"{label} against time, {title}: {words}."})
    return {"key": key, "title": title, "step_s": float(step_s), "sources": sources, "panels": panels,
            "data": pack.blob()}


def payload_json(payload: Mapping) -> str:
    """The payload as JSON text safe inside ``<script type="application/json">`` (no ``</``)."""
    return json.dumps(payload, sort_keys=True, separators=(",", ":"), ensure_ascii=True).replace("</", "<\\/")


STATIC = Path(__file__).with_name("static")

#: the vendored plotting library (``static/README.md``: name, version, SHA-256, licence)
UPLOT_VERSION = "1.6.32"


def page_assets() -> dict[str, str]:
    """The scripts and styles a page inlines: uPlot's (its banner's address shortened to
    ``github.com/leeoniya/uPlot``: the page holds no address) and the report's own ``traces.js``."""
    def text(name):
        return (STATIC / name).read_text(encoding="utf-8")

    js = text("uPlot.iife.min.js")
    banner = f"/*! https://github.com/leeoniya/uPlot (v{UPLOT_VERSION}) */"
    if not js.startswith(banner):
        raise ValueError(f"static/uPlot.iife.min.js is not uPlot {UPLOT_VERSION} (static/README.md)")
    js = f"/*! uPlot v{UPLOT_VERSION}, MIT licence, github.com/leeoniya/uPlot */" + js[len(banner):]
    for name, body in (("uPlot", js), ("traces", text("traces.js"))):
        if "</script" in body.lower():
            raise ValueError(f"static {name} script holds '</script'")
    return {"uplot_js": js, "uplot_css": text("uPlot.min.css"), "traces_js": text("traces.js")}
