"""The verdict's numbers: what was fitted, what was not, other models beside ours, label-style values.

Functions on the tables the rules wrote (``reports/<v>/results.csv``,
``derived/<v>/test_results.csv`` with each measured result's role,
``derived/<v>/reference_models.csv``); the report renders what they return.

* :func:`verdict_table`: one row per test weight, cycle and phase, with the
  role of its measurement (``calibration``: a parameter was fitted to it;
  ``validation``: nothing was; ``prediction``: not measured).
* :func:`role_summary`: per role, how many phases lie within the band and
  the RMS error.
* :func:`reference_errors`: another model's mpg and its error against the
  same measured average.
* :func:`label_values`: city, highway and combined mpg per test weight, from
  the phase results, for the model, the measurement and each reference model.

References
----------
40 CFR 600.113-12(a) and 40 CFR 1066.605: the FTP ("city") fuel economy
from the phase-weighted grams per mile, weights 0.43 (cold start: bag 1 with
bag 2) and 0.57 (hot start: bag 3 with bag 2).
40 CFR 600.002 ("combined fuel economy"): the harmonic average of city and
highway weighted 0.55 and 0.45 (used in 40 CFR 600.206-12 and 600.210-12).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

KEYS = ["test_weight", "cycle", "phase"]
#: the cycles of the label values: EPA's city (FTP / UDDS) and highway (HWFET) schedules
CITY_CYCLE = "udds"
HIGHWAY_CYCLE = "hwfet"
#: 40 CFR 600.002: combined = 1 / (0.55 / city + 0.45 / highway)
CITY_SHARE = 0.55
HIGHWAY_SHARE = 0.45


def _roles_by_phase(measured: pd.DataFrame | None) -> pd.DataFrame:
    """Role and fitted parameters per (test weight, cycle, phase) of the measured results.

    Several rows of one phase (several labs) give ``calibration`` when any of
    them was a fitting target, so a fitted phase is never called validation.
    """
    if measured is None or not len(measured):
        return pd.DataFrame(columns=[*KEYS, "role", "fitted_parameters"])
    rows = []
    for key, g in measured.groupby(KEYS, sort=False):
        names: list[str] = []
        for text in g["fitted_parameters"].fillna(""):
            names += [n for n in str(text).split(";") if n and n not in names]
        calibrated = (g["role"] == "calibration").any()
        rows.append((*key, "calibration" if calibrated else "validation", ";".join(names)))
    out = pd.DataFrame(rows, columns=[*KEYS, "role", "fitted_parameters"])
    out["phase"] = out["phase"].astype(int)
    return out


def verdict_table(results: pd.DataFrame, measured: pd.DataFrame | None = None) -> pd.DataFrame:
    """The simulator's phase results with the role of each phase's measurement.

    Parameters
    ----------
    results : DataFrame
        ``reports/<v>/results.csv`` (``test_weight, cycle, phase, mpg, mpg_min,
        mpg_avg, mpg_max, error_pct, distance_mi``, ...).
    measured : DataFrame, optional
        ``derived/<v>/test_results.csv`` with ``role`` and ``fitted_parameters``;
        ``None`` means no calibration was declared: every measured phase is validation.

    Returns
    -------
    DataFrame
        ``results`` in its order, plus ``role`` (``calibration``, ``validation`` or
        ``prediction`` where nothing was measured) and ``fitted_parameters``.
    """
    t = results.copy()
    t["phase"] = t["phase"].astype(int)
    roles = _roles_by_phase(measured)
    t = t.merge(roles, on=KEYS, how="left", validate="one_to_one")
    has = t["mpg_avg"].notna()
    if measured is None:
        t.loc[:, "role"] = np.where(has, "validation", "prediction")
        t.loc[:, "fitted_parameters"] = ""
    else:
        lost = has & t["role"].isna()
        if lost.any():
            r = t.loc[lost].iloc[0]
            raise ValueError(f"results.csv has a measured mpg for {r['test_weight']} {r['cycle']} phase "
                             f"{r['phase']} that test_results.csv does not hold: rebuild both")
        t.loc[~has, "role"] = "prediction"
        t.loc[:, "fitted_parameters"] = t["fitted_parameters"].fillna("")
    return t


def role_summary(table: pd.DataFrame, band_pct: float) -> dict[str, dict]:
    """Per role (``calibration``, ``validation``): phases, phases within ±band, RMS and largest error.

    ``rms_pct`` is :math:`\\sqrt{\\frac{1}{n}\\sum_i e_i^2}` of the phase errors
    :math:`e_i` [%]; ``None`` when the role has no phase.
    """
    out = {}
    for role in ("calibration", "validation"):
        err = table.loc[table["role"] == role, "error_pct"].to_numpy(float)
        n = int(err.size)
        out[role] = {
            "n": n,
            "n_within": int(np.sum(np.abs(err) <= band_pct)),
            "rms_pct": float(math.sqrt(np.mean(err ** 2))) if n else None,
            "max_abs_pct": float(np.max(np.abs(err))) if n else None,
        }
    return out


def reference_errors(table: pd.DataFrame, reference: pd.DataFrame | None) -> pd.DataFrame:
    """Other models' mpg per phase and their error against the same measured average.

    ``error_pct = 100 (mpg_ref − mpg_avg) / mpg_avg``, empty where the phase was
    not measured. Columns: ``model, test_weight, cycle, phase, mpg, error_pct, source``.
    """
    cols = ["model", *KEYS, "mpg", "error_pct", "source"]
    if reference is None or not len(reference):
        return pd.DataFrame(columns=cols)
    ref = reference[["model", *KEYS, "mpg", "source"]].copy()
    ref["phase"] = ref["phase"].astype(int)
    ref = ref.merge(table[[*KEYS, "mpg_avg"]], on=KEYS, how="left")
    ref["error_pct"] = 100.0 * (ref["mpg"] - ref["mpg_avg"]) / ref["mpg_avg"]
    return ref[cols]


def reference_table(table: pd.DataFrame, ref: pd.DataFrame, model: str) -> pd.DataFrame:
    """``table`` with one reference model's mpg and error in place of ours (``nan`` where it has none).

    The roles stay ours, so :func:`role_summary` of it scores the other model on
    the same calibration and validation phases.
    """
    g = ref.loc[ref["model"] == model, [*KEYS, "mpg", "error_pct"]]
    out = table.drop(columns=["mpg", "error_pct"]).merge(g, on=KEYS, how="left", validate="one_to_one")
    return out.loc[out["error_pct"].notna() | (out["role"] == "prediction")]


def cycle_mpg(mpg, distance_mi) -> float:
    """Fuel economy of a whole cycle from its phases: total distance over total fuel [mpg].

    .. math:: \\mathrm{mpg} = \\frac{\\sum_i D_i}{\\sum_i D_i / \\mathrm{mpg}_i}

    ``nan`` when any phase is missing.
    """
    m = np.asarray(mpg, dtype=float)
    d = np.asarray(distance_mi, dtype=float)
    if m.size == 0 or not np.all(np.isfinite(m)) or not np.all(np.isfinite(d)):
        return float("nan")
    return float(np.sum(d) / np.sum(d / m))


def combined_mpg(city_mpg: float, highway_mpg: float) -> float:
    """40 CFR 600.002 combined fuel economy: :math:`1 / (0.55/\\mathrm{city} + 0.45/\\mathrm{highway})` [mpg]."""
    if not (np.isfinite(city_mpg) and np.isfinite(highway_mpg)):
        return float("nan")
    return 1.0 / (CITY_SHARE / city_mpg + HIGHWAY_SHARE / highway_mpg)


def label_values(table: pd.DataFrame, reference: pd.DataFrame | None = None) -> pd.DataFrame:
    """City, highway and combined mpg per test weight (unadjusted, hot start).

    Parameters
    ----------
    table : DataFrame
        :func:`verdict_table` (``mpg``, ``mpg_avg``, ``distance_mi``, ``role``).
    reference : DataFrame, optional
        :func:`reference_errors`: each model's phase mpg.

    Returns
    -------
    DataFrame
        One row per test weight and source (``model``, ``measured``, then each
        reference model): ``test_weight, source, city_mpg, highway_mpg,
        combined_mpg`` and ``basis`` (for the measured rows: ``calibration`` if
        any phase behind them was a fitting target, else ``validation``).

    Notes
    -----
    City is the UDDS over all its phases, each phase weighted by its distance
    (:func:`cycle_mpg`). The FTP composite of 40 CFR 600.113-12 / 1066.605
    weights grams per mile 0.43 × (bag 1 + bag 2) + 0.57 × (bag 3 + bag 2);
    in a hot-start test, as here, the cold-start bag 1 is not run and the
    hot-transient bag 3 (UDDS phase 1) stands for it, so both terms are the
    same hot UDDS and the weighting reduces to fuel over distance of the
    whole UDDS. It therefore carries no cold-start penalty. Highway is the
    HWFET the same way, combined the 55/45 harmonic average
    (:func:`combined_mpg`). None is adjusted to a label (no 5-cycle or 0.9/0.78 factors).
    The phase distances are those of the simulated run (it follows the schedule).
    """
    rows = []
    sources = [("model", "mpg", table)]
    sources.append(("measured", "mpg_avg", table))
    if reference is not None and len(reference):
        for model, g in reference.groupby("model", sort=False):
            merged = table[[*KEYS, "distance_mi"]].merge(g[[*KEYS, "mpg"]], on=KEYS, how="left")
            sources.append((str(model), "mpg", merged))
    for tw in pd.unique(table["test_weight"]):
        for name, col, src in sources:
            vals = {}
            for label, cycle in (("city_mpg", CITY_CYCLE), ("highway_mpg", HIGHWAY_CYCLE)):
                ph = src[(src["test_weight"] == tw) & (src["cycle"] == cycle)]
                vals[label] = cycle_mpg(ph[col], ph["distance_mi"]) if len(ph) else float("nan")
            vals["combined_mpg"] = combined_mpg(vals["city_mpg"], vals["highway_mpg"])
            if not any(np.isfinite(v) for v in vals.values()):
                continue
            basis = ""
            if name == "measured":
                used = table[(table["test_weight"] == tw) & table["cycle"].isin([CITY_CYCLE, HIGHWAY_CYCLE])]
                basis = "calibration" if (used["role"] == "calibration").any() else "validation"
            rows.append({"test_weight": tw, "source": name, **vals, "basis": basis})
    return pd.DataFrame(rows, columns=["test_weight", "source", "city_mpg", "highway_mpg", "combined_mpg", "basis"])


#: columns of reports/<v>/uncertainty.csv the report reads (pipeline.uncertainty.resampling.summarise)
SHARE_PREFIX = "share_"


def with_intervals(table: pd.DataFrame, uncertainty: pd.DataFrame | None) -> pd.DataFrame:
    """The verdict table with the model's 95 % interval per phase (``mpg_lo95``, ``mpg_hi95``; NaN without one).

    A measured phase gets ``interval_note``: a sentence when its measured
    average lies outside the model's interval, empty otherwise. Where the
    average is inside but part of the measured min-max is not, the sentence
    says that instead (it is weaker evidence).
    """
    t = table.copy()
    if uncertainty is None or not len(uncertainty):
        t["mpg_lo95"] = np.nan
        t["mpg_hi95"] = np.nan
        t["interval_note"] = ""
        return t
    u = uncertainty[[*KEYS, "mpg_lo95", "mpg_hi95"]]
    t = t.merge(u, on=KEYS, how="left", validate="one_to_one")
    # uncertainty.csv's interval is the prediction interval (input and method) where it has the input-only one
    # beside it (pipeline.uncertainty.validation.with_prediction_interval), else the raw data's scatter alone
    why = ("neither the raw data's scatter nor the derivation's own error explains the difference"
           if "mpg_input_lo95" in uncertainty.columns else "the scatter of the raw data does not explain the difference")
    notes = []
    for r in t.itertuples():
        avg = getattr(r, "mpg_avg", np.nan)
        lo, hi = r.mpg_lo95, r.mpg_hi95
        if not (pd.notna(avg) and pd.notna(lo)):
            notes.append("")
        elif avg < lo or avg > hi:
            side = "below" if avg < lo else "above"
            notes.append(f"The measured average {avg:.2f} mpg lies {side} the model's 95 % interval "
                         f"[{lo:.2f}, {hi:.2f}]: {why}.")
        elif getattr(r, "mpg_min", avg) < lo or getattr(r, "mpg_max", avg) > hi:
            notes.append(f"The measured average is inside the model's 95 % interval [{lo:.2f}, {hi:.2f}], but the "
                         f"measured range {r.mpg_min:.2f}-{r.mpg_max:.2f} reaches beyond it.")
        else:
            notes.append("")
    t["interval_note"] = notes
    return t


def dominant_inputs(uncertainty: pd.DataFrame) -> pd.DataFrame:
    """Per phase: the input with the largest share of the mpg variance, and that share."""
    cols = [c for c in uncertainty.columns if str(c).startswith(SHARE_PREFIX)]
    shares = uncertainty[cols].to_numpy(float)
    best = np.nanargmax(np.where(np.isfinite(shares), shares, -1.0), axis=1)
    return pd.DataFrame({**{k: uncertainty[k].to_numpy() for k in KEYS},
                         "dominant_input": [cols[i].removeprefix(SHARE_PREFIX) for i in best],
                         "dominant_share": shares[np.arange(len(best)), best]})


def weight_changes(sensitivity: pd.DataFrame, reference: pd.DataFrame | None = None) -> pd.DataFrame:
    """``reports/<v>/weight_sensitivity.csv`` with each reference model's change between the same weights.

    Adds ``<model>_change_pct`` = 100 (mpg at the test weight / mpg at the base weight − 1) for
    every model of ``reference`` (``derived/<v>/reference_models.csv``), NaN where it has only one
    of the two, and ``gap_pct`` = model change − measured change (NaN where not measured).
    """
    out = sensitivity.copy()
    out["phase"] = out["phase"].astype(str)
    out["gap_pct"] = out["model_change_pct"] - out["measured_change_pct"]
    if reference is None or not len(reference) or not len(out):
        return out
    ref = reference.assign(phase=reference["phase"].astype(str))
    for model, g in ref.groupby("model", sort=False):
        mpg = {(r.test_weight, r.cycle, r.phase): float(r.mpg) for r in g.itertuples()}
        base = [mpg.get((r.base_weight, r.cycle, r.phase), np.nan) for r in out.itertuples()]
        other = [mpg.get((r.test_weight, r.cycle, r.phase), np.nan) for r in out.itertuples()]
        out[f"{model}_change_pct"] = 100.0 * (np.asarray(other, float) / np.asarray(base, float) - 1.0)
    return out
