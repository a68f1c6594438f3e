"""Assemble the validation report from the stages' outputs.

:func:`build_report` gathers the tables and records, makes the figures and
renders ``templates/report.html.j2``. Everything shown is read from files the
earlier rules wrote; the report computes nothing a reader could not trace
back to one of them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import jinja2
import numpy as np
import pandas as pd
import yaml

from pipeline.kit.calibration import read_calibration
from pipeline.workflow.config import ReportConfig
from reporting import figures as F
from reporting import traces as T
from reporting import verdict as V
from reporting.runs import run_section
from simulate.columns import SINK_TERMS, check_columns

TEMPLATES = Path(__file__).with_name("templates")
ROOT = Path(__file__).resolve().parent.parent

#: what each model-input figure shows, in the order the report lists them
FIGURE_TITLES = {
    "engine_fuel_map": "Engine fuel map with the measured points",
    "engine_bsfc_map": "BSFC map with contours",
    "engine_operating_area": "Operating area inside the full table",
    "engine_max_torque": "Max torque: engine dyno (old) and chassis dyno (new)",
    "engine_spindown": "Spin-down: measured and fitted inertia",
    "trans_gear_efficiency": "Gear efficiencies (warm oil)",
    "trans_spin_loss": "Spin losses by gear and line pressure",
    "tc_curves": "Torque converter: K factor and torque ratio, drive and back-drive",
    "line_pressure": "Line pressure: logged points and per-gear fits",
    "coastdown": "Coastdown in drive: measured against the model, before and after the offset",
    "shift_table": "Shift table",
}


def _git_version() -> dict[str, str]:
    def git(*args):
        try:
            return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10,
                                  check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    return {"commit": git("rev-parse", "--short=12", "HEAD") or "unknown",
            "date": git("log", "-1", "--format=%cs") or "unknown"}


def _fmt(x: Any, nd: int = 2) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return f"{x:,.{nd}f}"
    return str(x)


def _read_json(path: Path) -> dict:
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def _weight_name(test_weight: str, weights_lb: Mapping[str, float]) -> str:
    """``"emissions (4,000 lb)"``: a test weight's name with its equivalent test weight."""
    lb = weights_lb.get(test_weight)
    return f"{test_weight} ({lb:,.0f} lb)" if lb is not None and np.isfinite(lb) else str(test_weight)


def verdict_rows(table: pd.DataFrame, band_pct: float = F.BAND_PCT, ref: pd.DataFrame | None = None,
                 models: Sequence[str] = (), weights_lb: Mapping[str, float] | None = None) -> list[dict]:
    """One row per test weight, cycle and phase: measured against model, its role, other models beside.

    ``table`` is :func:`reporting.verdict.verdict_table`; ``ref`` is
    :func:`reporting.verdict.reference_errors` of ``models``.
    """
    weights_lb = weights_lb or {}
    ref_by = {} if ref is None else {(r.model, r.test_weight, r.cycle, int(r.phase)): r for r in ref.itertuples()}
    rows = []
    for _, r in table.iterrows():
        meas = r.get("mpg_avg")
        has = meas is not None and pd.notna(meas)
        err = r.get("error_pct") if has else None
        refs = []
        for m in models:
            x = ref_by.get((m, r["test_weight"], r["cycle"], int(r["phase"])))
            refs.append({"mpg": _fmt(x.mpg) if x is not None else "–",
                         "error": _fmt(x.error_pct) if x is not None and pd.notna(x.error_pct) else ""})
        rows.append({
            "test_weight": r["test_weight"], "weight": _weight_name(r["test_weight"], weights_lb),
            "cycle": r["cycle"], "phase": r["phase"], "role": r.get("role", "validation" if has else "prediction"),
            "fitted": str(r.get("fitted_parameters", "") or "").replace(";", ", "),
            "measured": _fmt(meas) if has else "not measured (prediction)",
            "range": (f"{_fmt(r.get('mpg_min'))}–{_fmt(r.get('mpg_max'))}"
                      if has and r.get("mpg_max") != r.get("mpg_min") else ("one test" if has else "")),
            "model": _fmt(r["mpg"]), "error": _fmt(err) if has else "",
            "interval": (f"{_fmt(r.get('mpg_lo95'))}–{_fmt(r.get('mpg_hi95'))}"
                         if pd.notna(r.get("mpg_lo95", np.nan)) else ""),
            "interval_note": str(r.get("interval_note", "") or ""),
            "status": ("" if not has else ("within" if abs(err) <= band_pct else "outside")),
            "refs": refs,
            "co2": _fmt(r.get("co2_g_per_mi"), 0), "off_trace": _fmt(r.get("pct_time_off_trace_2mph"), 2),
            "shifts": f"{_fmt(r.get('upshifts'))} / {_fmt(r.get('downshifts'))}",
        })
    return rows


def error_chart_uri(table: pd.DataFrame, ref: pd.DataFrame | None = None, band_pct: float = F.BAND_PCT,
                    weights_lb: Mapping[str, float] | None = None) -> str | None:
    """The error chart of the measured phases, calibration targets and validation apart."""
    m = table[table["mpg_avg"].notna()] if "mpg_avg" in table else table.iloc[0:0]
    if m.empty:
        return None
    role = m["role"] if "role" in m else pd.Series("validation", index=m.index)
    order = np.argsort(np.where(role.to_numpy() == "calibration", 0, 1), kind="stable")
    m = m.iloc[order]
    role = role.iloc[order]
    weights_lb = weights_lb or {}
    rows = pd.DataFrame({
        "label": [f"{_weight_name(r.test_weight, weights_lb)} {r.cycle} ph{r.phase}" for r in m.itertuples()],
        "error_pct": m["error_pct"].to_numpy(float),
        "measured_lo_pct": (100 * (m["mpg_min"] / m["mpg_avg"] - 1)).to_numpy(float),
        "measured_hi_pct": (100 * (m["mpg_max"] / m["mpg_avg"] - 1)).to_numpy(float),
        "role": role.to_numpy(),
    })
    if "mpg_lo95" in m:
        rows["model_lo_pct"] = (100 * (m["mpg_lo95"] / m["mpg_avg"] - 1)).to_numpy(float)
        rows["model_hi_pct"] = (100 * (m["mpg_hi95"] / m["mpg_avg"] - 1)).to_numpy(float)
    if ref is not None and len(ref):
        for model, g in ref.groupby("model", sort=False):
            look = {(r.test_weight, r.cycle, int(r.phase)): r.error_pct for r in g.itertuples()}
            rows[f"ref:{model}"] = [look.get((r.test_weight, r.cycle, int(r.phase)), np.nan) for r in m.itertuples()]
    return F.png_data_uri(F.error_chart(rows, band_pct))


#: prefix of uncertainty.csv's shares of the prediction's variance (pipeline.uncertainty.validation.with_prediction_interval)
U2_PREFIX = "u2_share_"


def uncertainty_section(unc: pd.DataFrame, weights_lb: Mapping[str, float]) -> dict:
    """The report's uncertainty section: a row per phase (interval, dominant input) and the sensitivity chart.

    With ``uncertainty.csv``'s prediction interval (``mpg_input_lo95`` beside ``mpg_lo95``) a row also shows
    the input-only interval, the method's bias and the parts ranked by their share of the prediction's
    variance, and the chart stacks those shares (step, each input, each derivation's method error); otherwise
    the inputs' variance shares.
    """
    dom = V.dominant_inputs(unc)
    share_cols = [c for c in unc.columns if str(c).startswith(V.SHARE_PREFIX)]
    labels = [f"{_weight_name(r.test_weight, weights_lb)} {r.cycle} ph{r.phase}" for r in unc.itertuples()]
    prediction = "mpg_input_lo95" in unc.columns
    rows = []
    for r, d in zip(unc.itertuples(), dom.itertuples()):
        row = {"weight": _weight_name(r.test_weight, weights_lb), "cycle": r.cycle, "phase": r.phase,
               "mpg": _fmt(r.mpg), "lo": _fmt(r.mpg_lo95), "hi": _fmt(r.mpg_hi95),
               "half_pct": _fmt(50 * (r.mpg_hi95 - r.mpg_lo95) / r.mpg, 2),
               "dominant": d.dominant_input, "share": _fmt(100 * d.dominant_share, 0),
               "additivity": _fmt(r.additivity, 2), "n": int(r.n_replicates)}
        if prediction:
            row.update({"input_lo": _fmt(r.mpg_input_lo95), "input_hi": _fmt(r.mpg_input_hi95),
                        "method_bias": _signed(r.method_bias_pct, 2), "ranking": str(r.ranking or "")})
        rows.append(row)
    u2_cols = [c for c in unc.columns if str(c).startswith(U2_PREFIX)]
    if prediction and u2_cols:
        shares = unc[u2_cols].rename(columns=lambda c: c.removeprefix(U2_PREFIX))
        chart = F.sensitivity_chart(labels, shares, "share of u_num² + u_input² + u_method² of phase mpg [%]")
    else:
        shares = unc[share_cols].rename(columns=lambda c: c.removeprefix(V.SHARE_PREFIX))
        chart = F.sensitivity_chart(labels, shares)
    return {"rows": rows, "chart": F.png_data_uri(chart), "prediction": prediction,
            "inputs": [c.removeprefix(V.SHARE_PREFIX) for c in share_cols],
            "interval_kind": str(unc["interval"].iloc[0]) if "interval" in unc.columns and len(unc) else "",
            "k": f"{float(unc['k'].iloc[0]):g}" if "k" in unc.columns and len(unc) else "2"}


#: the parts of u_val in words, for the report's sensitivity view
PART_WORDS = {"num": "u_num (the step)", "input": "u_input (the raw data's scatter)",
              "D": "u_D (the test's repeatability)", "method": "u_method (the derivation)",
              **{f"method_{d}": f"u_method of the {d.replace('_', ' ')} derivation"
                 for d in ("engine_map", "torque_converter", "transmission", "line_pressure", "road_load")}}


def budget_section(vv: pd.DataFrame, weights_lb: Mapping[str, float]) -> dict:
    """The V&V 20 section's sensitivity view: each phase's parts of u_val² ranked (``validation.csv``'s
    ``share_*``, the method split by derivation where ``share_method_<d>`` is there), the stacked bar chart of
    those shares, and per part the phases it dominates, in words."""
    derivations = [c.removeprefix("share_method_") for c in vv.columns if str(c).startswith("share_method_")]
    parts = ["num", "input", *([f"method_{d}" for d in derivations] or ["method"]), "D"]
    shares = vv[[f"share_{p}" for p in parts]].rename(columns=lambda c: c.removeprefix("share_"))
    labels = [f"{_weight_name(r.test_weight, weights_lb)} {r.cycle} ph{r.phase}" for r in vv.itertuples()]
    rows, by_part = [], {}
    for r, label in zip(vv.to_dict("records"), labels):
        rows.append({"label": label, "role": r["role"], "ranking": str(r.get("ranking") or ""),
                     "better": str(r.get("to_measure_better") or "")})
        if r["largest_part"]:
            by_part.setdefault(r["largest_part"], []).append(label)
    words = []
    for p, ph in sorted(by_part.items(), key=lambda kv: -len(kv[1])):
        if len(ph) == len(vv):
            words.append(f"{PART_WORDS.get(p, p)} is the largest part on every phase")
        elif 2 * len(ph) > len(vv):
            others = [lab for lab in labels if lab not in ph]
            words.append(f"{PART_WORDS.get(p, p)} is the largest on {len(ph)} of {len(vv)} phases (all but "
                         f"{', '.join(others)})")
        else:
            words.append(f"{PART_WORDS.get(p, p)} is the largest on {', '.join(ph)}")
    chart = F.sensitivity_chart(labels, shares, "share of u_val² of the comparison per phase [%]")
    return {"rows": rows, "chart": F.png_data_uri(chart), "words": words, "parts": parts}


def validation_section(vv: pd.DataFrame, weights_lb: Mapping[str, float]) -> dict:
    """The report's V&V 20 section (``reports/<v>/validation.csv``, :func:`pipeline.uncertainty.validation.validation_table`):
    a row per measured phase, the validation phases missed beyond k u_val, the parts not computed."""
    rows, misses = [], []
    for r in vv.itertuples(index=False):
        weight = _weight_name(r.test_weight, weights_lb)
        method = "not computed" if not np.isfinite(r.u_method_pct) else \
            f"{_fmt(r.u_method_pct)} ({_signed(r.method_bias_pct, 2)})"
        largest = f"{r.largest_part} ({_fmt(100 * getattr(r, f'share_{r.largest_part}'), 0)} %)" if r.largest_part else ""
        rows.append({"role": r.role, "weight": weight, "cycle": r.cycle, "phase": r.phase, "S": _fmt(r.S_mpg),
                     "D": _fmt(r.D_mpg), "E": _signed(r.E_pct, 2), "u_num": _fmt(r.u_num_pct),
                     "u_input": _fmt(r.u_input_pct) if np.isfinite(r.u_input_pct) else "not computed",
                     "u_method": method, "u_D": _fmt(r.u_D_pct) if np.isfinite(r.u_D_pct) else "not estimated",
                     "u_val": _fmt(r.u_val_pct), "k_u_val": _fmt(r.k_u_val_pct), "largest": largest,
                     "verdict": r.verdict, "beyond": bool(r.beyond_pct != 0)})
        if r.role == "validation" and r.beyond_pct != 0:
            misses.append(f"{weight} {r.cycle} phase {r.phase} (E {_signed(r.E_pct, 2)} %, "
                          f"k·u_val {_fmt(r.k_u_val_pct)} %)")
    missing = sorted({p for text in vv["parts_missing"].fillna("") for p in str(text).split(";") if p})
    k = float(vv["k"].iloc[0]) if len(vv) else 2.0
    return {"rows": rows, "misses": misses, "missing": missing, "k": f"{k:g}", "fine_factor_text": "16 times finer",
            "budget": budget_section(vv, weights_lb) if "share_num" in vv.columns and len(vv) else None}


def _signed(x: float, nd: int = 1) -> str:
    return f"{x:+.{nd}f}" if x is not None and np.isfinite(x) else "–"


def weight_section(sensitivity: pd.DataFrame | None, reference: pd.DataFrame | None, table: pd.DataFrame,
                   weights_lb: Mapping[str, float]) -> dict | None:
    """The report's comparison between test weights (``reports/<v>/weight_sensitivity.csv``): a row per
    phase with the measured change, the model's and its mass and road-load parts, each reference
    model's change and the roles of the two measurements; the measured phase where the model's change
    is furthest from the measured one. ``None`` for a kit with one test weight."""
    if sensitivity is None or not len(sensitivity):
        return None
    t = V.weight_changes(sensitivity, reference)
    models = [c.removesuffix("_change_pct") for c in t.columns
              if c.endswith("_change_pct") and c not in ("model_change_pct", "mass_change_pct",
                                                         "road_load_change_pct", "measured_change_pct")]
    role = {(r.test_weight, r.cycle, str(r.phase)): r.role for r in table.itertuples()}
    rows = []
    for r in t.itertuples():
        roles = (role.get((r.base_weight, r.cycle, r.phase), "prediction"),
                 role.get((r.test_weight, r.cycle, r.phase), "prediction"))
        rows.append({"base": _weight_name(r.base_weight, weights_lb), "other": _weight_name(r.test_weight, weights_lb),
                     "cycle": r.cycle, "phase": r.phase, "measured": _signed(r.measured_change_pct),
                     "model": _signed(r.model_change_pct), "mass": _signed(r.mass_change_pct),
                     "road_load": _signed(r.road_load_change_pct), "interaction": _signed(r.interaction_pct),
                     "gap": _signed(r.gap_pct), "roles": " → ".join(roles),
                     "refs": [_signed(getattr(r, f"{m}_change_pct")) for m in models]})
    worst = None
    if t["gap_pct"].notna().any():
        w = t.loc[t["gap_pct"].abs().idxmax()]
        worst = {"cycle": w["cycle"], "phase": w["phase"], "other": _weight_name(w["test_weight"], weights_lb),
                 "base": _weight_name(w["base_weight"], weights_lb), "measured": _signed(w["measured_change_pct"]),
                 "model": _signed(w["model_change_pct"]), "mass": _signed(w["mass_change_pct"]),
                 "road_load": _signed(w["road_load_change_pct"]),
                 "mass_exceeds": bool(abs(w["mass_change_pct"]) > abs(w["measured_change_pct"])
                                      and np.sign(w["mass_change_pct"]) == np.sign(w["measured_change_pct"])),
                 "refs": {m: _signed(w[f"{m}_change_pct"]) for m in models}}
    return {"rows": rows, "models": models, "worst": worst}


def map_coverage_section(traces: Mapping[str, Path], engine_attrs: Mapping,
                         weights_lb: Mapping[str, float] | None = None,
                         cycles: Sequence[Mapping] | None = None) -> dict | None:
    """Where each run read the fuel map: per phase, the share of its map fuel burnt outside the hull
    of the measured firing points (:mod:`pipeline.derive.engine_map.coverage`), and the part of that
    below the lowest mapped speed. ``None`` for an ``engine.nc`` that does not record the hull.

    Parameters
    ----------
    traces : mapping of str to path
        Each run's ``reports/<v>/traces/<run>.nc``, by run key.
    engine_attrs : mapping
        ``engine.nc``'s attributes.
    weights_lb : mapping of str to float, optional
        Each test weight's ETW [lb], to name the rows as the verdict does.
    cycles : sequence of mapping, optional
        ``simulation.json``'s ``cycles`` (``name``, ``phases_s`` [s], ``segment_phases``): a row per
        phase (a phase's segments together, US06's phase 1 at both ends); without it, a row per run.
    """
    import xarray as xr

    from pipeline.derive.engine_map.coverage import fuel_outside_pct, region_from_attributes

    region = region_from_attributes(engine_attrs)
    if region is None:
        return None
    by_name = {c["name"]: c for c in (cycles or [])}
    rows = []
    for key, path in traces.items():
        with xr.open_dataset(path, engine="netcdf4") as ds:
            t = ds["time_s"].values
            n, torque, fuel = (ds[v].values for v in ("engine_speed_rpm", "engine_torque_Nm", "fuel_map_g_per_s"))
            weight = _weight_name(str(ds.attrs.get("test_weight", "")), weights_lb or {})
            cycle = str(ds.attrs.get("cycle", ""))
        c = by_name.get(cycle)
        if c is None:
            phases = {"all": np.ones(t.size, bool)}
        else:
            bounds, seg = c["phases_s"], c["segment_phases"]
            phases = {}
            for i, ph in enumerate(seg):
                inside = (t >= bounds[i]) & (t < bounds[i + 1])
                phases[str(ph)] = phases.get(str(ph), np.zeros(t.size, bool)) | inside
        for ph, sel in phases.items():
            share = fuel_outside_pct(region, n[sel], torque[sel], fuel[sel])
            rows.append({"key": key, "test_weight": weight, "cycle": cycle, "phase": ph,
                         "outside": _fmt(share["outside_pct"], 1), "below_speed": _fmt(share["below_speed_pct"], 1),
                         "elsewhere": _fmt(share["outside_pct"] - share["below_speed_pct"], 1)})
    return {"rows": rows, "lowest_mapped_speed_rpm": _fmt(region["lowest_mapped_speed_rpm"], 0),
            "n_vertices": len(region["hull"])}


def audit_tables(audit: pd.DataFrame) -> tuple[list[str], list[dict], list[str]]:
    """Columns, rows (formatted) and the energy columns of the simulator's audit."""
    ids = [c for c in ("test_weight", "cycle", "phase") if c in audit]
    checks = set(check_columns())
    energy = [c for c in audit.columns if c.endswith("_J") and c not in checks]
    cols = ids + energy + [c for c in ("energy_conservation_pct",) if c in audit]
    rows = []
    for _, r in audit.iterrows():
        row = {c: (r[c] if c in ids else (_fmt(r[c] / 1e3, 1) if c.endswith("_J") else _fmt(r[c], 4)))
               for c in cols}
        rows.append(row)
    return cols, rows, energy


def provenance_entries(records: Sequence[Path]) -> list[dict]:
    """Every derived file's record, flattened for the audit-trail section."""
    out = []
    for p in sorted(records, key=lambda x: Path(x).as_posix()):
        rec = _read_json(Path(p))
        files = [(name, f["path"], f["sha256"]) for name, lst in rec.get("inputs", {}).items() for f in lst
                 if not str(f["path"]).endswith((".py", ".smk"))]
        code = [f["path"] for lst in rec.get("inputs", {}).values() for f in lst
                if str(f["path"]).endswith((".py", ".smk"))]
        out.append({
            "output": rec.get("output", Path(p).name.removesuffix(".prov.json")),
            "rule": rec.get("rule", ""), "function": rec.get("function", ""),
            "inputs": files, "code_files": code,
            "params": json.dumps(rec.get("params", {}), sort_keys=True, indent=1),
            "sources": json.dumps(rec.get("sources", {}), sort_keys=True, indent=1) if rec.get("sources") else "",
            "events": rec.get("events", []),
            "commit": rec.get("code", {}).get("git_commit", ""),
            "code_sha256": rec.get("code", {}).get("code_sha256", ""),
        })
    return out


def kit_provenance(path: Path | None) -> dict:
    if path is None or not Path(path).is_file():
        return {"files": {}, "parameters": [], "calibration": []}
    with open(path, encoding="utf-8") as f:
        data = yaml.safe_load(f) or {}
    return {"files": data.get("files", {}) or {}, "parameters": data.get("parameters", []) or [],
            "calibration": data.get("calibration", []) or []}


def key_numbers(name: str, engine_attrs: Mapping, vehicle: Mapping, tc_attrs: Mapping) -> list[tuple[str, str]]:
    """The numbers a reader wants beside each input figure."""
    inertia = vehicle.get("inertia", {})
    acc = vehicle.get("accessories", {})
    rl = vehicle.get("road_load", {})

    def a(k, nd=1, unit=""):
        v = engine_attrs.get(k)
        return _fmt(float(v), nd) + unit if v is not None else "–"

    if name.startswith("engine_") and name != "engine_spindown":
        keys = [("peak torque", a("peak_torque_Nm", 1, " Nm") + " at " + a("peak_torque_speed_rpm", 0, " rpm")),
                ("peak power", a("peak_power_kW", 1, " kW") + " at " + a("peak_power_speed_rpm", 0, " rpm")),
                ("min BSFC (vehicle fuel)", a("min_bsfc_g_per_kWh", 1, " g/kWh")),
                ("peak brake efficiency", a("peak_efficiency_pct", 1, " %")),
                ("idle speed", a("idle_speed_rpm", 0, " rpm"))]
        return [k for k in keys if not k[1].startswith("–")]
    if name == "engine_spindown":
        return [(k.replace("_kgm2", "") + " [kg·m²]", _fmt(v, 4)) for k, v in inertia.items()]
    if name == "tc_curves":
        return [("stall K factor", _fmt(tc_attrs.get("stall_k_factor"), 1) + " rpm/√Nm")]
    if name == "coastdown":
        out = []
        for tw, r in rl.items():
            off = r.get("offset_N", [None, None])
            out.append((f"{tw} offsets", f"{_fmt(off[0], 3)} N, {_fmt(off[1], 4)} N/(m/s)"))
        return out
    if name == "line_pressure" and "brake_at_stop_bar" in vehicle.get("line_pressure", {}):
        return [("braked stop", _fmt(vehicle["line_pressure"]["brake_at_stop_bar"], 2) + " bar")]
    if name == "shift_table":
        return []
    if name.startswith("trans_"):
        return [("rolling radius", _fmt(vehicle.get("rolling_radius_m"), 4) + " m"),
                ("accessory engine load", _fmt(acc.get("engine_load_W"), 0) + " W")] if name == "trans_gear_efficiency" else []
    return []


def comparison_pair(runs: Sequence[Mapping]) -> tuple[str, str] | None:
    """The two runs the comparison view opens with: the first cycle run at two test weights (the
    kit's first two that run it), else the first two runs; ``None`` with fewer than two runs."""
    if len(runs) < 2:
        return None
    for cycle in dict.fromkeys(r["cycle"] for r in runs):
        same = [r["key"] for r in runs if r["cycle"] == cycle and cycle]
        if len(same) >= 2:
            return same[0], same[1]
    return runs[0]["key"], runs[1]["key"]


@contextlib.contextmanager
def drawing_figures(traces: Mapping[str, Path], measured_traces: Mapping[str, pd.DataFrame] | None,
                    workers: int = 1):
    """Draw the runs' sections while the ``with`` block runs; yields a function that returns them.

    Drawing is most of the report's time (two figures per run). With ``workers`` of
    2 or more, processes draw them, started on entry, so they draw while the
    caller builds the rest of the page:

    - in a process with one thread, forked (the figure modules are already imported);
    - in one with threads, such as Snakemake's, where a fork may copy a lock another
      thread holds, ``python -m reporting.runs_worker`` processes, each given every
      ``workers``-th run. A ``multiprocessing`` worker would import the caller's
      ``__main__`` (Snakemake's command line) before its work, whether spawned or
      forked by a fork server.

    Each figure is drawn whole by one process from the same code and settings, so
    its PNG bytes do not depend on ``workers`` or on how the processes start. The
    sections come in the order of ``traces``.
    """
    import multiprocessing
    import threading

    items = [(key, Path(path).resolve(), (measured_traces or {}).get(key)) for key, path in traces.items()]
    n = min(int(workers), len(items))
    if n < 2:
        yield lambda: [run_section(item) for item in items]
        return
    if threading.active_count() == 1 and "fork" in multiprocessing.get_all_start_methods():
        with multiprocessing.get_context("fork").Pool(n) as pool:
            pending = pool.map_async(run_section, items, chunksize=1)
            yield lambda: pending.get()
        return
    with _worker_processes(list(enumerate(items)), n) as collect:
        yield collect


@contextlib.contextmanager
def _worker_processes(indexed: list, n: int):
    """Start ``n`` ``reporting.runs_worker`` processes on ``indexed`` (every ``n``-th item each);
    yields a function returning the sections in index order. A worker that fails raises
    ``RuntimeError`` with its stderr; the others are killed on leaving."""
    import os
    import pickle
    import sys
    import tempfile

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    procs = []
    try:
        for w in range(n):
            # the work and stderr in files, not pipes: writing the work (measured traces
            # included) to a pipe would wait for the worker's imports, and a full stderr
            # pipe would stop the worker
            with tempfile.TemporaryFile() as work:
                pickle.dump(indexed[w::n], work, protocol=pickle.HIGHEST_PROTOCOL)
                work.seek(0)
                err = tempfile.TemporaryFile()
                proc = subprocess.Popen([sys.executable, "-m", "reporting.runs_worker"], stdin=work,
                                        stdout=subprocess.PIPE, stderr=err, env=env)
            procs.append((proc, err))

        def collect() -> list[dict]:
            sections = []
            for proc, err in procs:
                data = proc.stdout.read()
                if proc.wait() != 0:
                    err.seek(0)
                    tail = err.read().decode(errors="replace")[-4000:]
                    raise RuntimeError(f"a report figure worker (python -m reporting.runs_worker) exited with "
                                       f"{proc.returncode}:\n{tail}")
                sections.extend(pickle.loads(data))
            return [section for _, section in sorted(sections, key=lambda s: s[0])]

        yield collect
    finally:
        for proc, err in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            proc.stdout.close()
            err.close()


def run_figures(traces: Mapping[str, Path], measured_traces: Mapping[str, pd.DataFrame] | None,
                workers: int = 1) -> list[dict]:
    """The runs' sections in the order of ``traces``, drawn by ``workers`` processes (:func:`drawing_figures`)."""
    with drawing_figures(traces, measured_traces, workers) as drawn:
        return drawn()


@dataclasses.dataclass(frozen=True)
class ReportInputs:
    """The files the report is built from: the stages' outputs (``workflow/rules/report.smk``).

    Attributes
    ----------
    results_csv, audit_csv : Path
        ``reports/<v>/results.csv`` and ``audit.csv``.
    performance_csv : Path or None
        ``reports/<v>/performance.csv`` (skipped when absent).
    traces : mapping of str to Path
        Each run's trace (``reports/<v>/traces/<test weight>_<cycle>.nc``), by run.
    figures : mapping of str to Path
        The derived inputs' figures (``derived/<v>/figures/<name>.png``), by name.
    provenance_records : sequence of Path
        The derived files' ``.prov.json`` records (the audit trail).
    kit_provenance_yaml : Path or None
        The kit's ``provenance.yaml``.
    measured_csv : Path or None
        ``derived/<v>/test_results.csv``: each measured result with its role; ``None``: no
        calibration declared, every measured phase is validation.
    reference_csv : Path or None
        ``derived/<v>/reference_models.csv``: other models' results.
    uncertainty_csv : Path or None
        ``reports/<v>/uncertainty.csv``: the model's 95 % interval per phase (error bars in the
        verdict chart, a sentence where a measurement lies outside it) and each input's share of
        the variance.
    weight_sensitivity_csv : Path or None
        ``reports/<v>/weight_sensitivity.csv``: each phase's change between test weights, measured
        and simulated, with the model's mass and road-load parts (:func:`weight_section`).
    validation_csv : Path or None
        ``reports/<v>/validation.csv``: the V&V 20 table per phase (:func:`validation_section`).
    simulation_json : Path or None
        ``derived/<v>/simulation.json``: each cycle's phase boundaries, for the map's coverage per
        phase (:func:`map_coverage_section`; per run without it).
    """

    results_csv: Path
    audit_csv: Path
    performance_csv: Path | None
    traces: Mapping[str, Path]
    figures: Mapping[str, Path]
    provenance_records: Sequence[Path]
    kit_provenance_yaml: Path | None
    measured_csv: Path | None = None
    reference_csv: Path | None = None
    uncertainty_csv: Path | None = None
    weight_sensitivity_csv: Path | None = None
    validation_csv: Path | None = None
    simulation_json: Path | None = None


@dataclasses.dataclass(frozen=True)
class ReportVehicle:
    """What the report says of the vehicle, already read from its kit and its derived files.

    Attributes
    ----------
    name, kit_name, kit_description : str
        The kit's vehicle name, its ``vehicle.yaml`` name and description.
    measured_traces : mapping of str to DataFrame or None
        The kit's measured runs, by the run they were the target of (drawn beside it).
    engine_attrs, tc_attrs : mapping
        The global attributes of ``engine.nc`` and ``torque_converter.nc``.
    vehicle_json : mapping
        ``derived/<v>/vehicle.json``.
    kit_check : mapping
        ``derived/<v>/kit_check.json`` (the kit's files, accepted bounds).
    sim_parameters : mapping or None
        The kit's ``simulation:`` values with their sources.
    test_weight_lb : mapping of str to float or None
        The equivalent test weight of each test weight [lb], shown beside its name.
    """

    name: str
    kit_name: str
    kit_description: str
    measured_traces: Mapping[str, pd.DataFrame] | None
    engine_attrs: Mapping
    tc_attrs: Mapping
    vehicle_json: Mapping
    kit_check: Mapping
    sim_parameters: Mapping[str, Any] | None = None
    test_weight_lb: Mapping[str, float] | None = None


def build_report(inputs: ReportInputs, vehicle: ReportVehicle, config: ReportConfig = ReportConfig(), *,
                 workers: int = 1) -> str:
    """Render the report; returns the HTML text (see the module docstring).

    Parameters
    ----------
    inputs : ReportInputs
        The files it is built from.
    vehicle : ReportVehicle
        What it says of the vehicle.
    config : ReportConfig
        The workflow's ``report`` block (``band_pct``: the verdict's band [%]).
    workers : int
        Processes that draw the runs' figures (:func:`drawing_figures`).
    """
    with drawing_figures(inputs.traces, vehicle.measured_traces, workers) as drawn:  # drawn while the rest is built
        results = pd.read_csv(inputs.results_csv)
        audit = pd.read_csv(inputs.audit_csv)
        perf_csv = inputs.performance_csv
        perf = pd.read_csv(perf_csv) if perf_csv and Path(perf_csv).is_file() else None
        measured_roles = (pd.read_csv(inputs.measured_csv, keep_default_na=False, na_values=[""])
                          if inputs.measured_csv else None)
        if measured_roles is not None and "fitted_parameters" in measured_roles:
            measured_roles["fitted_parameters"] = measured_roles["fitted_parameters"].fillna("").astype(str)
        reference = pd.read_csv(inputs.reference_csv) if inputs.reference_csv else None
        unc = pd.read_csv(inputs.uncertainty_csv) if inputs.uncertainty_csv else None
        table = V.with_intervals(V.verdict_table(results, measured_roles), unc)
        ref = V.reference_errors(table, reference)
        models = list(pd.unique(ref["model"])) if len(ref) else []
        weights_lb = dict(vehicle.test_weight_lb or {})
        rows = verdict_rows(table, config.band_pct, ref, models, weights_lb)
        measured = [r for r in rows if r["status"]]
        within = sum(r["status"] == "within" for r in measured)
        summary = V.role_summary(table, config.band_pct)
        ref_summary = {m: V.role_summary(V.reference_table(table, ref, m), config.band_pct) for m in models}
        ref_summary = {m: st for m, st in ref_summary.items() if st["calibration"]["n"] or st["validation"]["n"]}
        fitted = read_calibration(inputs.kit_provenance_yaml)
        labels = V.label_values(table, ref)
        label_rows = [{"weight": _weight_name(r.test_weight, weights_lb), "source": r.source, "basis": r.basis,
                       "city": _fmt(r.city_mpg), "highway": _fmt(r.highway_mpg), "combined": _fmt(r.combined_mpg)}
                      for r in labels.itertuples()]

        uncertainty = uncertainty_section(unc, weights_lb) if unc is not None else None
        vv = (pd.read_csv(inputs.validation_csv, keep_default_na=False, na_values=[""])
              if inputs.validation_csv else None)
        validation = validation_section(vv, weights_lb) if vv is not None else None
        sens = pd.read_csv(inputs.weight_sensitivity_csv) if inputs.weight_sensitivity_csv else None
        between = weight_section(sens, reference, table, weights_lb)
        cycles = (_read_json(Path(inputs.simulation_json)).get("cycles") if inputs.simulation_json else None)
        coverage = map_coverage_section(inputs.traces, vehicle.engine_attrs, weights_lb, cycles)

        cols, arows, energy = audit_tables(audit)
        closure = (audit["energy_conservation_pct"].to_numpy(float) if "energy_conservation_pct" in audit
                   else np.array([]))
        bar = None
        whole = audit[audit["phase"].astype(str) == "all"] if "phase" in audit else audit.iloc[0:0]
        sink_cols = [c for c in SINK_TERMS if c in whole]
        if len(whole) and sink_cols:
            lab = [f"{r.test_weight} {r.cycle}" for r in whole.itertuples()]
            bar = F.png_data_uri(F.energy_bar(whole.assign(label=lab), sink_cols, source="engine_positive_work_J"))
        kp = kit_provenance(inputs.kit_provenance_yaml)
        reconstructed = {f: {"status": (v or {}).get("status", "not stated"), **(v or {})}
                         for f, v in kp["files"].items() if (v or {}).get("status") not in ("measured", "published")}
        figs = []
        for name, path in inputs.figures.items():
            prov_path = Path(str(path) + ".prov.json")
            prov = _read_json(prov_path) if prov_path.is_file() else {}
            figs.append({"name": name, "title": FIGURE_TITLES.get(name, name.replace("_", " ")),
                         "uri": F.file_data_uri(path), "rule": prov.get("rule", ""),
                         "function": prov.get("function", ""), "path": Path(path).as_posix(),
                         "numbers": key_numbers(name, vehicle.engine_attrs, vehicle.vehicle_json, vehicle.tc_attrs)})

        error_chart = error_chart_uri(table, ref, config.band_pct, weights_lb)

        env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True,
                                 undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
        template = env.get_template("report.html.j2")

        runs = drawn()  # all of the page that does not need the runs' sections is built by now
        html = template.render(
            vehicle=vehicle.name, kit_name=vehicle.kit_name, kit_description=vehicle.kit_description,
            version=_git_version(),
            rows=rows, n_measured=len(measured), n_within=within, band_pct=config.band_pct, summary=summary,
            ref_summary=ref_summary, models=models, fitted=fitted, label_rows=label_rows,
            roles=[("calibration", "Calibration targets: a parameter was fitted to these"),
                   ("validation", "Independent validation: nothing was fitted to these"),
                   ("prediction", "Predictions: not measured")],
            error_chart=error_chart, runs=runs,
            closure_min=float(np.min(closure)) if closure.size else None,
            closure_max=float(np.max(closure)) if closure.size else None,
            audit_cols=cols, audit_rows=arows, energy_bar=bar,
            perf=perf.to_dict("records") if perf is not None else [],
            perf_cols=list(perf.columns) if perf is not None else [],
            figures=figs, provenance=provenance_entries(inputs.provenance_records), kit_prov=kp,
            reconstructed=reconstructed,
            kit_files=vehicle.kit_check.get("files", {}), sim_parameters=vehicle.sim_parameters or {}, fmt=_fmt,
            plausibility_accepted=vehicle.kit_check.get("plausibility_accepted", []),
            uncertainty=uncertainty, interval_notes=[r for r in rows if r["interval_note"]],
            between=between, coverage=coverage, pair=comparison_pair(runs), assets=T.page_assets(), validation=validation,
        )
        return html
