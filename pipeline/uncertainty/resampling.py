"""Uncertainty of the derived inputs: resample each raw file, rerun its derivation.

Each resampled input (:data:`INPUTS`) is one kit file whose scatter the
pipeline sees. A *replicate* of that file keeps its rows, setpoints and file
lines and redraws the measured values the scatter allows:

* **residual bootstrap** (most stand and vehicle files): the measured value is
  split into a smooth fit over its setpoints (the pipeline's own fit where it
  has one) plus a residual; a replicate is the fit plus residuals drawn with
  replacement from the same group (gear, oil temperature, line pressure, run),
  inflated by :math:`\\sqrt{n/(n-p)}` for the degrees of freedom the fit used;
  where a fixed low degree would miss the curve (engine map, converter), the
  degree is chosen by GCV, so that the residuals are scatter, not misfit;
* **case bootstrap** (files of whole repeated tests: ``fuel_meter``,
  ``accessory_load``): whole tests drawn with replacement.

A replicate of the derived set (``engine.nc``, ``transmission.nc``,
``torque_converter.nc``, ``vehicle.json``) is then made by the same pipeline
functions, with the same arguments, as the workflow's rule scripts
(:func:`derive_set`; ``workflow/scripts/engine_map.py`` and the others):
only the inputs downstream of a resampled file are rederived, the rest are the
nominal files. Drawing is keyed by ``(seed, replicate, input)``
(:func:`input_rng`), so the joint replicate ``r`` combines exactly the
one-at-a-time draws ``r`` of each input.

What each resampling represents and what it does not cover is in
``docs/uncertainty.md``.

References
----------
Efron, B. and Tibshirani, R. J. (1993), *An Introduction to the Bootstrap*,
Chapman & Hall, ch. 9 (bootstrapping regression: cases and residuals) and
ch. 13 (percentile intervals). Davison, A. C. and Hinkley, D. V. (1997),
*Bootstrap Methods and their Application*, Cambridge, sec. 6.2.3 (residuals
inflated for leverage), sec. 7.6 (residuals of a curve fit). Craven, P. and
Wahba, G. (1979), Smoothing noisy data with spline functions, *Numerische
Mathematik* 31, 377-403 (generalised cross-validation).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from pipeline.derive import chain
from pipeline.derive.engine_map import surfaces as em
from pipeline.derive import inertia as inertia_mod
from pipeline.errors import PipelineError
from pipeline.kit.kinds import KINDS
from pipeline.derive.line_pressure import braked_stop_mask, line_pressure_fit, pressure_for_gear
from pipeline.provenance import write_json, write_netcdf
from pipeline.kit.readers import read
from pipeline.uncertainty.sets import INPUT_KINDS, INPUT_NAMES, JOINT, present_inputs  # noqa: F401 (re-exported)
from pipeline.derive.road_load import split_runs
from pipeline.derive.transmission import SETPOINT_TOL, setpoints

#: derived files of one set, as the simulator reads them (simulate.inputs.load_derived)
DERIVED_FILES = ("engine.nc", "transmission.nc", "torque_converter.nc", "vehicle.json", "simulation.json")
#: polynomial degrees of the smooth fits that split measured values into fit + residual
#: highest total degree tried for the fuel-per-revolution surface; the degree used is the one of least GCV
ENGINE_FUEL_MAX_DEGREE = 8
MOTORING_DEGREE = 2
TRANS_EFF_DEGREE = 2
SPIN_DEGREE = 2
#: highest polynomial degree tried for the converter sweep's torques; the degree used is the one of least GCV
CONVERTER_MAX_DEGREE = 8
COAST_DEGREE = 5


# ---------------------------------------------------------------- the two bootstraps


def polynomial_fit(columns: Sequence[np.ndarray], y: np.ndarray, degree: int) -> tuple[np.ndarray, int]:
    """Least-squares polynomial of total ``degree`` in the columns (each scaled to unit range).

    Returns
    -------
    fitted : ndarray
        The fit at the data [same unit as ``y``].
    n_terms : int
        Coefficients fitted (lowered with the degree until the points determine them all).
    """
    y = np.asarray(y, float)
    xs = []
    for c in columns:
        c = np.asarray(c, float)
        span = np.ptp(c)
        xs.append((c - c.mean()) / span if span > 0 else np.zeros_like(c))
    for d in range(int(degree), -1, -1):
        terms = [np.ones_like(y)]
        for k in range(1, d + 1):
            if len(xs) == 1:
                terms.append(xs[0] ** k)
            else:
                for i in range(k + 1):
                    terms.append(xs[0] ** (k - i) * xs[1] ** i)
        a = np.column_stack(terms)
        if a.shape[1] < y.size and np.linalg.matrix_rank(a) == a.shape[1]:
            coef, *_ = np.linalg.lstsq(a, y, rcond=None)
            return a @ coef, a.shape[1]
    return np.full_like(y, y.mean()), 1


def gcv_polynomial_fit(x: np.ndarray, y: np.ndarray, max_degree: int) -> tuple[np.ndarray, int]:
    """Polynomial in one column whose degree (up to ``max_degree``) has the least generalised cross-validation.

    Returns
    -------
    fitted : ndarray
        The fit at the data [same unit as ``y``].
    n_terms : int
        Coefficients of the degree chosen.

    Notes
    -----
    :math:`GCV(p) = n\\,RSS_p / (n - p)^2` (Craven & Wahba 1979), over the
    degrees whose p coefficients the points determine with two to spare. A
    fixed low degree leaves the curve's misfit in the residuals; a residual
    bootstrap would redraw that misfit as if it were scatter (Davison &
    Hinkley 1997, sec. 7.6: residuals from a fit that follows the curve).
    """
    y = np.asarray(y, float)
    best = None
    for d in range(1, int(max_degree) + 1):
        if d + 3 > y.size:
            break
        fitted, p = polynomial_fit([x], y, d)
        if p != d + 1:
            break
        rss = float(np.sum((y - fitted) ** 2))
        gcv = y.size * rss / (y.size - p) ** 2
        if best is None or gcv < best[0]:
            best = (gcv, fitted, p)
    if best is None:
        return polynomial_fit([x], y, max_degree)
    return best[1], best[2]


def residual_bootstrap(y, fitted, rng: np.random.Generator, *, n_params: int = 0, groups=None,
                       relative: bool = False, wild: bool = False) -> np.ndarray:
    r"""New values at the same points: the fit plus residuals drawn with replacement within each group.

    Parameters
    ----------
    y, fitted : array_like
        Measured values and the smooth fit at the same points.
    rng : numpy.random.Generator
        The draw.
    n_params : int, optional
        Coefficients the fit used in each group (the residuals are inflated by
        :math:`\sqrt{n/(n-p)}`, n points of the group).
    groups : array_like, optional
        Residuals are exchanged only within a group (default: one group).
    relative : bool, optional
        Residuals as fractions of the fit, :math:`y^* = f (1 + e^*)`, for
        scatter that grows with the value (fuel flow).
    wild : bool, optional
        Each point keeps its own residual with a random sign,
        :math:`e^*_i = \pm e_i` (the wild bootstrap, Davison & Hinkley 1997,
        sec. 6.2.4): for scatter whose size changes along the curve, where
        exchanging residuals between points would misplace it.

    Returns
    -------
    ndarray
        :math:`y^*_i = f_i + e^*_i`, :math:`e^*` drawn from the group's residuals.

    Notes
    -----
    The residual bootstrap of Efron & Tibshirani (1993), sec. 9.5; the
    inflation of Davison & Hinkley (1997), eq. 6.9, with the mean leverage p/n.
    """
    y = np.asarray(y, float)
    f = np.asarray(fitted, float)
    g = np.zeros(y.size, int) if groups is None else pd.factorize(np.asarray(groups), sort=True)[0]
    out = y.copy()
    for k in np.unique(g):
        idx = np.flatnonzero(g == k)
        n = idx.size
        if n <= n_params or n < 2:
            continue  # too few points to tell scatter from the fit: kept as measured
        e = (y[idx] / f[idx] - 1.0) if relative else (y[idx] - f[idx])
        e = e * np.sqrt(n / (n - n_params))
        draw = e * rng.choice((-1.0, 1.0), n) if wild else e[rng.integers(0, n, n)]
        out[idx] = f[idx] * (1.0 + draw) if relative else f[idx] + draw
    return out


def case_bootstrap(groups, rng: np.random.Generator, strata=None) -> list[np.ndarray]:
    """Whole groups (tests, runs) drawn with replacement, within each stratum.

    Returns
    -------
    list of ndarray
        Row positions of each drawn group, in draw order.
    """
    g = np.asarray(groups)
    s = np.zeros(g.size, int) if strata is None else pd.factorize(np.asarray(strata), sort=True)[0]
    out = []
    for k in np.unique(s):
        names = pd.unique(g[s == k])
        for j in rng.integers(0, names.size, names.size):
            out.append(np.flatnonzero((g == names[j]) & (s == k)))
    return out


# ---------------------------------------------------------------- one resampler per kit file


def _setpoint_groups(df: pd.DataFrame, cols: Sequence[str]) -> np.ndarray:
    """One group label per row: the setpoints (nominal values) of ``cols``, as the transmission method snaps them."""
    keys = []
    for c in cols:
        if c in SETPOINT_TOL:
            rel, ab = SETPOINT_TOL[c]
            keys.append(setpoints(df[c].to_numpy(float), rel_tol=rel, abs_tol=ab)[1].astype(str))
        else:
            keys.append(df[c].astype(str).to_numpy())
    return np.array(["|".join(t) for t in zip(*keys)])


def _gcv_fuel_surface(s, t, q, max_degree: int) -> tuple[np.ndarray, int]:
    """The fuel surface (``engine_map.fit_fuel_surface``) of the degree, up to ``max_degree``, of least GCV of
    its relative residuals (:func:`gcv_polynomial_fit`): ``(fit at the points [g/s], coefficients)``."""
    best = None
    for d in range(1, int(max_degree) + 1):
        surface, used = em.fit_fuel_surface(s, t, q, d)
        p = (used + 1) * (used + 2) // 2
        if used != d or p + 2 > q.size:
            break
        fitted = surface(s, t)
        rss = float(np.sum((q / fitted - 1.0) ** 2))
        gcv = q.size * rss / (q.size - p) ** 2
        if best is None or gcv < best[0]:
            best = (gcv, fitted, p)
    if best is None:
        surface, used = em.fit_fuel_surface(s, t, q, 1)
        return surface(s, t), (used + 1) * (used + 2) // 2
    return best[1], best[2]


def resample_engine_map(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Fuel of the firing points about a smooth fuel-per-revolution surface of the degree of least GCV
    (relative residuals, all points exchangeable); motoring torque about a quadratic in speed."""
    out = df.copy()
    kind = df["kind"].astype(str).to_numpy()
    firing = kind != "motoring"
    s, t, q = (df.loc[firing, c].to_numpy(float) for c in ("speed_rpm", "torque_Nm", "fuel_g_per_s"))
    fitted, p = _gcv_fuel_surface(s, t, q, ENGINE_FUEL_MAX_DEGREE)
    out.loc[firing, "fuel_g_per_s"] = residual_bootstrap(q, fitted, rng, n_params=p, relative=True)
    mot = ~firing
    if mot.sum() > MOTORING_DEGREE + 2:
        ms, mt = df.loc[mot, "speed_rpm"].to_numpy(float), df.loc[mot, "torque_Nm"].to_numpy(float)
        fit, p = polynomial_fit([ms], mt, MOTORING_DEGREE)
        out.loc[mot, "torque_Nm"] = residual_bootstrap(mt, fit, rng, n_params=p)
    return out


def resample_spindown(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Speed over the fit window about the pipeline's own fitted spin-down (inertia.fit_spindown_inertia)."""
    out = df.copy()
    t, n, q = (df[c].to_numpy(float) for c in ("time_s", "speed_rpm", "torque_Nm"))
    fit = inertia_mod.fit_spindown_inertia(t, n, q, ctx["end_speed_rpm"])
    w = slice(fit.start_index, fit.end_index + 1)
    sim = inertia_mod.simulate_spindown(t[w], q[w], fit.inertia_kgm2, fit.speed0_rpm)
    new = n.copy()
    new[w] = residual_bootstrap(n[w], sim, rng, n_params=2)
    out["speed_rpm"] = new
    return out


def _per_setpoint_residual_bootstrap(df: pd.DataFrame, column: str, x_columns: Sequence[str], degree: int,
                                     rng) -> pd.DataFrame:
    """``column`` about a polynomial in ``x_columns`` of ``degree``, per gear, oil temperature and pressure."""
    out = df.copy()
    groups = _setpoint_groups(df, ["gear", "oil_temp_C", "line_pressure_bar"])
    y = df[column].to_numpy(float)
    new = y.copy()
    for g in np.unique(groups):
        i = np.flatnonzero(groups == g)
        fit, p = polynomial_fit([df[c].to_numpy(float)[i] for c in x_columns], y[i], degree)
        new[i] = residual_bootstrap(y[i], fit, rng, n_params=p)
    out[column] = new
    return out


def resample_trans_efficiency(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Output torque about a quadratic surface in input speed and torque, per gear, oil temperature and pressure."""
    return _per_setpoint_residual_bootstrap(df, "output_torque_Nm", ["input_speed_rpm", "input_torque_Nm"],
                                            TRANS_EFF_DEGREE, rng)


def resample_trans_spin(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Spin-loss torque about a quadratic in input speed, per gear, oil temperature and pressure."""
    return _per_setpoint_residual_bootstrap(df, "loss_torque_Nm", ["input_speed_rpm"], SPIN_DEGREE, rng)


def resample_converter(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Input and output torque about polynomials in speed ratio (the input speed is held), wild bootstrap.

    The degree of each is chosen by GCV (:func:`gcv_polynomial_fit`): the torque ratio bends sharply where
    it reaches 1 (the coupling point), which a cubic misses by several times the stand's scatter; that
    misfit, sign-flipped by the wild bootstrap, made every replicate a systematically different (lower
    torque ratio near coupling) converter.

    The scatter's size changes along the sweep (relative and absolute stand noise) while the absorbed
    torque falls by an order of magnitude towards coupling: residuals exchanged between points would put a
    high-torque point's scatter on a near-coupling point, where K goes as 1/sqrt(torque). So each point
    keeps its own residual, with a random sign.
    """
    out = df.copy()
    sr = df["speed_ratio"].to_numpy(float)
    for col in ("input_torque_Nm", "output_torque_Nm"):
        y = df[col].to_numpy(float)
        fit, p = gcv_polynomial_fit(sr, y, CONVERTER_MAX_DEGREE)
        out[col] = residual_bootstrap(y, fit, rng, n_params=p, wild=True)
    return out


def resample_line_pressure(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Pressure about the pipeline's own per-gear fit (line_pressure.line_pressure_fit); braked stops among
    themselves."""
    out = df.copy()
    part, _ = line_pressure_fit(df, ctx["n_gears"], n_breakpoints=ctx["line_pressure_breakpoints"])
    gear = df["gear"].to_numpy()
    torque = df["engine_torque_Nm"].to_numpy(float)
    y = df["line_pressure_bar"].to_numpy(float)
    stop = braked_stop_mask(gear, df["brake"].to_numpy(), torque)
    fit = y.copy()
    for g in np.unique(gear[~stop]):
        sel = (gear == g) & ~stop
        fit[sel] = pressure_for_gear(part["line_pressure"], int(g), torque[sel])
    fit[stop] = np.median(y[stop]) if stop.any() else fit[stop]
    n_bp = ctx["line_pressure_breakpoints"]
    groups = np.where(stop, "stop", gear.astype(str))
    out["line_pressure_bar"] = residual_bootstrap(y, fit, rng, n_params=n_bp, groups=groups)
    return out


def resample_coastdown(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Speed about a smooth polynomial in time, per run."""
    out = df.copy()
    y = df["vehicle_speed_mph"].to_numpy(float)
    t = df["time_s"].to_numpy(float)
    run = df["run"].to_numpy() if "run" in df.columns else None
    tw = df["test_weight"].astype(str).to_numpy()
    new = y.copy()
    for idx in split_runs(t, None if run is None else np.char.add(tw, np.asarray(run).astype(str))):
        fit, p = polynomial_fit([t[idx]], y[idx], COAST_DEGREE)
        new[idx] = residual_bootstrap(y[idx], fit, rng, n_params=p)
    out["vehicle_speed_mph"] = new
    return out


def resample_fuel_meter(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Whole tests (rows) drawn with replacement."""
    rows = case_bootstrap(np.arange(len(df)), rng)
    return df.iloc[np.concatenate(rows)]


def resample_accessories(df: pd.DataFrame, rng, ctx) -> pd.DataFrame:
    """Whole tests drawn with replacement among the repeats of one test weight and cycle (the cycle mix is
    the method's, not a scatter); a test drawn twice gets a suffix."""
    ids = df["test_id"].astype(str).to_numpy()
    strata = (df["test_weight"].astype(str) + "|" + df["cycle"].astype(str)).to_numpy()
    parts = []
    for k, rows in enumerate(case_bootstrap(ids, rng, strata=strata)):
        part = df.iloc[rows].copy()
        part["test_id"] = part["test_id"].astype(str) + f"#{k}"
        parts.append(part)
    return pd.concat(parts)


@dataclasses.dataclass(frozen=True)
class ResampledInput:
    """One kit file whose scatter is propagated: its kit kind, its resampler and what it rederives."""

    name: str
    kind: str
    resample: Callable[[pd.DataFrame, np.random.Generator, Mapping], pd.DataFrame]
    method: str


#: every resampled input, in derivation order (docs/uncertainty.md explains each)
INPUTS = (
    ResampledInput("engine_map", "engine_map", resample_engine_map, "residual bootstrap (fuel, motoring torque)"),
    ResampledInput("engine_spindown", "engine_spindown", resample_spindown, "residual bootstrap (speed)"),
    ResampledInput("trans_efficiency", "trans_efficiency", resample_trans_efficiency,
                   "residual bootstrap per gear, temperature, pressure"),
    ResampledInput("trans_spin_loss", "trans_spin_loss", resample_trans_spin,
                   "residual bootstrap per gear, temperature, pressure"),
    ResampledInput("torque_converter", "torque_converter", resample_converter, "wild bootstrap (torques)"),
    ResampledInput("line_pressure", "line_pressure", resample_line_pressure, "residual bootstrap per gear"),
    ResampledInput("coastdown_drive", "coastdown_drive", resample_coastdown, "residual bootstrap per run"),
    ResampledInput("fuel_meter", "fuel_meter", resample_fuel_meter, "case bootstrap of tests"),
    ResampledInput("accessory_load", "accessory_load", resample_accessories,
                   "case bootstrap of tests per test weight and cycle"),
)
if tuple((i.name, i.kind) for i in INPUTS) != tuple(INPUT_KINDS.items()):
    raise ImportError("pipeline.uncertainty.resampling.INPUTS and pipeline.uncertainty.sets.INPUT_KINDS differ")
if {i.kind: i.method for i in INPUTS} != {k.name: k.resampled for k in KINDS.values() if k.resampled}:
    raise ImportError("pipeline.uncertainty.resampling.INPUTS and the registry's resampled kinds (pipeline.kit.kinds) differ")


def input_rng(seed: int, replicate: int, name: str) -> np.random.Generator:
    """The draw of one input in one replicate: the same in the joint and in the one-at-a-time set."""
    return np.random.default_rng([int(seed), int(replicate), INPUT_NAMES.index(name)])


def inputs_of_set(set_name: str, present: Sequence[str]) -> list[str]:
    """Inputs a set resamples: all present ones (``joint``) or the one it is named after."""
    if set_name == JOINT:
        return list(present)
    if set_name not in INPUT_NAMES:
        raise ValueError(f"an uncertainty set is '{JOINT}' or one of {', '.join(INPUT_NAMES)}, found {set_name!r}")
    return [set_name]


def resample_frames(kit, names: Sequence[str], seed: int, replicate: int, ctx: Mapping,
                    frames: Mapping[str, pd.DataFrame] | None = None) -> dict[str, pd.DataFrame]:
    """The kit's files of ``names``, each resampled with its own draw of ``replicate``."""
    by_name = {i.name: i for i in INPUTS}
    out = {}
    for name in names:
        spec = by_name[name]
        df = frames[spec.kind] if frames is not None and spec.kind in frames else read(kit, spec.kind)[0]
        out[spec.kind] = spec.resample(df, input_rng(seed, replicate, name), ctx)
    return out


# ---------------------------------------------------------------- the derivation, as the rule scripts run it


#: which derived pieces each kit file feeds (directly or through another piece)
_FEEDS = {
    "fuel_meter": {"fuel_meter", "engine"},
    "engine_spindown": {"inertia", "engine"},
    "engine_map": {"engine"},
    "wot_dyno": {"engine"},
    "line_pressure": {"line_pressure", "transmission"},
    "trans_efficiency": {"transmission"},
    "trans_spin_loss": {"transmission"},
    "torque_converter": {"converter"},
    "coastdown_drive": {"road_load"},
    "accessory_load": {"accessories"},
}


def _affected(kinds) -> set[str]:
    out = set()
    for k in kinds:
        out |= _FEEDS.get(k, set())
    if out & {"engine", "transmission", "line_pressure"}:
        out.add("road_load")  # the coastdown model uses the spin loss, line pressure and motoring torque
    return out


def derive_set(kit, frames: Mapping[str, pd.DataFrame], nominal_dir: str | Path, out_dir: str | Path,
               ctx: Mapping) -> Path:
    """Write one derived set into ``out_dir``: the pieces downstream of ``frames`` rederived, the rest nominal.

    Parameters
    ----------
    kit : pipeline.kit.schema.Kit
        The kit.
    frames : mapping
        Kit kind -> replacement DataFrame (as :func:`pipeline.kit.readers.read` returns it).
    nominal_dir : path
        ``derived/<vehicle>``: the nominal files and parts.
    out_dir : path
        Where ``engine.nc``, ``transmission.nc``, ``torque_converter.nc``,
        ``vehicle.json``, its ``parts/*.json`` and ``simulation.json`` go
        (no provenance: a replicate is described by its seed, replicate number
        and set).
    ctx : mapping
        The rules' parameters (:func:`derivation_context`).

    Notes
    -----
    Each piece is made by the call its rule script makes, with the same
    arguments: ``inertia.fit_spindown_inertia`` and ``inertia_entries``
    (engine_inertia), ``engine_map.build_engine_map`` and ``engine_attributes``
    (engine_map), ``transmission_tables`` (driveline_transmission),
    ``converter_table`` (driveline_torque_converter), ``line_pressure_fit``,
    ``coast_spin_force`` and ``road_load_part`` (driveline_road_load),
    ``fuel_meter_part``, ``accessory_part``; ``vehicle.json`` merges the
    parts in the order of ``ctx["parts"]`` (vehicle_json).
    """
    nominal_dir, out_dir = Path(nominal_dir), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    todo = _affected(frames)

    def frame(kind):
        return frames[kind] if kind in frames else read(kit, kind)[0]

    parts = {}
    for name in ctx["parts"]:
        with open(nominal_dir / "parts" / f"{name}.json", encoding="utf-8") as f:
            parts[name] = json.load(f)
    if "fuel_meter" in todo:
        parts["fuel_meter"] = chain.fuel_meter_piece(frame("fuel_meter"))
    if "inertia" in todo:
        parts["inertia"], _, _ = chain.inertia_piece(kit, frame("engine_spindown"), ctx["end_speed_rpm"])
    if "line_pressure" in todo:
        parts["line_pressure"], _ = chain.line_pressure_piece(kit, frame("line_pressure"),
                                                              ctx["line_pressure_breakpoints"])
    if "accessories" in todo:
        parts["accessories"], _ = chain.accessories_piece(kit, frame("accessory_load"))

    if "engine" in todo:
        r, _, _ = chain.engine_piece(kit, frame("engine_map"), frame("wot_dyno"), parts["inertia"]["inertia"],
                                     ctx["grid"], chain.fuel_meter_ratio(kit, parts))
        write_netcdf(out_dir / "engine.nc", r.dataset)
    else:
        shutil.copyfile(nominal_dir / "engine.nc", out_dir / "engine.nc")
    if "transmission" in todo:
        ds, _, _, _ = chain.transmission_piece(kit, frame("trans_efficiency"), frame("trans_spin_loss"),
                                               frame("line_pressure"), ctx["transmission"])
        write_netcdf(out_dir / "transmission.nc", ds)
    else:
        shutil.copyfile(nominal_dir / "transmission.nc", out_dir / "transmission.nc")
    if "converter" in todo:
        ds, _, _ = chain.converter_piece(kit, frame("torque_converter"), ctx["converter"])
        write_netcdf(out_dir / "torque_converter.nc", ds)
    else:
        shutil.copyfile(nominal_dir / "torque_converter.nc", out_dir / "torque_converter.nc")
    if "road_load" in todo:
        with xr.open_dataset(out_dir / "transmission.nc", engine="netcdf4") as f:
            trans = f.load()
        parts["road_load"], _, _, _, _ = chain.road_load_piece(
            kit, frame("coastdown_drive"), trans, parts["line_pressure"]["line_pressure"],
            parts["rolling_radius"]["rolling_radius_m"], out_dir / "engine.nc", ctx)

    merged = {}
    (out_dir / "parts").mkdir(exist_ok=True)
    for name in ctx["parts"]:
        merged.update(parts[name])
        write_json(out_dir / "parts" / f"{name}.json", parts[name])
    write_json(out_dir / "vehicle.json", merged)
    shutil.copyfile(nominal_dir / "simulation.json", out_dir / "simulation.json")
    return out_dir


def derive_nominal(kit, out_dir: str | Path, ctx: Mapping) -> Path:
    """A whole nominal derived set of a kit in ``out_dir``, without Snakemake (for studies over generated kits).

    The parts nothing here resamples (``rolling_radius``, ``shift_table``) and
    ``simulation.json`` are made by their rules' calls first; then
    :func:`derive_set` rederives every other piece from the kit's files as read.
    """
    from pipeline.derive.shifts import shift_table
    from pipeline.derive.simulation_setup import simulation_setup
    from pipeline.derive.tire import rolling_radius_m

    out_dir = Path(out_dir)
    (out_dir / "parts").mkdir(parents=True, exist_ok=True)
    tire = kit.config.tire
    radius = rolling_radius_m(tire.size.value if tire.size is not None else None,
                              given_m=tire.rolling_radius_m.value if tire.rolling_radius_m is not None else None,
                              factor=ctx["rolling_radius_factor"])
    write_json(out_dir / "parts" / "rolling_radius.json", {"rolling_radius_m": radius})
    table, _ = shift_table(read(kit, "shift_points")[0], kit.config.transmission.n_gears)
    write_json(out_dir / "parts" / "shift_table.json", {"shift_table": table})
    write_json(out_dir / "simulation.json", simulation_setup(kit))
    frames = {i.kind: read(kit, i.kind)[0] for i in INPUTS if kit.has(i.kind)}
    parts_dir = out_dir / "parts"
    for name in ctx["parts"]:  # placeholders, each replaced by its rederived piece
        if not (parts_dir / f"{name}.json").is_file():
            write_json(parts_dir / f"{name}.json", {})
    staged = out_dir / "staged"
    derive_set(kit, frames, out_dir, staged, ctx)
    for f in staged.glob("*.*"):
        shutil.move(str(f), out_dir / f.name)
    for f in (staged / "parts").iterdir():
        shutil.move(str(f), parts_dir / f.name)
    shutil.rmtree(staged)
    return out_dir


def derivation_context(workflow_config, kit, parts: Sequence[str] | None = None) -> dict:
    """The rules' parameters for :func:`derive_set` and the resamplers, from the validated workflow config."""
    eng, drv = workflow_config.engine, workflow_config.driveline
    return {
        "grid": eng.grid_params(), "end_speed_rpm": eng.spindown_end_speed_rpm,
        "transmission": drv.transmission_params(), "converter": drv.converter_params(),
        "line_pressure_breakpoints": drv.line_pressure_breakpoints,
        "coast_engine_torque_Nm": drv.coast_engine_torque_Nm,
        "n_gears": kit.config.transmission.n_gears, "rolling_radius_factor": drv.rolling_radius_factor,
        "parts": list(parts or workflow_config.vehicle_json_parts
                      or ["inertia", "fuel_meter", "rolling_radius", "line_pressure", "road_load", "shift_table",
                          "accessories"]),
    }


# ---------------------------------------------------------------- summary of the replicate results


def summarise(nominal: pd.DataFrame, replicates: pd.DataFrame, inputs: Sequence[str]) -> pd.DataFrame:
    """Per test weight, cycle and phase: nominal mpg, the 95 % interval, and each input's share of the variance.

    Parameters
    ----------
    nominal : DataFrame
        ``reports/<v>/results.csv`` (``test_weight, cycle, phase, mpg``).
    replicates : DataFrame
        ``set, replicate, test_weight, cycle, phase, mpg``: the joint set and
        one one-at-a-time set per input.
    inputs : sequence of str
        The inputs resampled (each must have its set).

    Returns
    -------
    DataFrame
        ``test_weight, cycle, phase, mpg, mpg_lo95, mpg_hi95`` (the
        percentile interval), ``mpg_basic_lo95, mpg_basic_hi95`` (the basic
        interval),
        ``bias_pct`` (replicate mean over nominal − 1), ``mpg_sd,
        n_replicates, var_joint, var_sum_one_at_a_time, additivity``, and
        ``share_<input>`` for each input (summing to 1 on every row).

    Notes
    -----
    From the 2.5 and 97.5 percentiles :math:`q` of the joint replicates: the
    percentile interval (``mpg_lo95``, ``mpg_hi95``; Efron & Tibshirani 1993,
    ch. 13) and the basic interval :func:`basic_interval`. The first-order
    share of input *i* is :math:`V_i / \\sum_j V_j`, with :math:`V_i` the
    variance of mpg over the replicates where only input *i* is resampled.
    With independent inputs whose effects add, :math:`\\sum_j V_j` equals the
    joint variance; ``additivity`` = :math:`\\sum_j V_j / V_{joint}` shows how
    far that holds (the shares sum to 1 by construction).
    """
    key = ["test_weight", "cycle", "phase"]
    missing = sorted(set(inputs) - set(replicates["set"]))
    if missing or JOINT not in set(replicates["set"]):
        raise PipelineError("uncertainty replicates", f"a joint set and one set per input; missing "
                                                      f"{[JOINT] if JOINT not in set(replicates['set']) else []}"
                                                      f"{missing}")
    joint = replicates.loc[replicates["set"] == JOINT]
    g = joint.groupby(key)["mpg"]
    out = pd.DataFrame({"q025": g.quantile(0.025), "q975": g.quantile(0.975), "mpg_replicate_mean": g.mean(),
                        "mpg_sd": g.std(ddof=1), "n_replicates": g.count(), "var_joint": g.var(ddof=1)})
    var = {}
    for name in inputs:
        var[name] = replicates.loc[replicates["set"] == name].groupby(key)["mpg"].var(ddof=1).reindex(out.index)
    total = sum(var.values())
    out["var_sum_one_at_a_time"] = total
    out["additivity"] = total / out["var_joint"]
    for name in inputs:
        out[f"share_{name}"] = np.where(total > 0, var[name] / total.where(total > 0, 1.0), 0.0)
    out = out.reset_index()
    nom = nominal[key + ["mpg"]].copy()
    res = nom.merge(out, on=key, how="left", validate="one_to_one")
    lo, hi = basic_interval(res["mpg"], res["q025"], res["q975"])
    res.insert(4, "mpg_lo95", res.pop("q025"))
    res.insert(5, "mpg_hi95", res.pop("q975"))
    res.insert(6, "mpg_basic_lo95", lo)
    res.insert(7, "mpg_basic_hi95", hi)
    res.insert(8, "bias_pct", 100 * (res.pop("mpg_replicate_mean") / res["mpg"] - 1))
    return res


def basic_interval(nominal, q_lo, q_hi):
    r"""The basic bootstrap interval :math:`[2\hat\theta - q_{97.5}, 2\hat\theta - q_{2.5}]`.

    It corrects a shift of the replicates from the nominal when the nominal
    is shifted as much from the truth (Davison & Hinkley 1997, eq. 5.6). On
    the synthetic kit the nominal's error against the truth is centred on
    zero (``docs/uncertainty.md``), so :func:`summarise` reports the
    percentile interval and keeps this one beside it.
    """
    nominal = np.asarray(nominal, float)
    return 2 * nominal - np.asarray(q_hi, float), 2 * nominal - np.asarray(q_lo, float)
