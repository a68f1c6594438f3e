"""Validation in the sense of ASME V&V 20: the comparison error against every uncertainty of the comparison.

Per test weight, cycle and phase the simulation S (model mpg) is compared with
the data D (the measured average): :math:`E = S - D`, here in % of D. Its
*validation uncertainty* combines the parts the standard names, each estimated
here from evidence:

* ``u_num``: the step's numerical error (:func:`numerical_uncertainty`, from
  ``simulate.diagnostics.convergence_table``);
* ``u_input``: the raw data's scatter carried through the derivation
  (``reports/<v>/uncertainty.csv``, ``pipeline.uncertainty.resampling``);
* ``u_method``: the derivation's own error on this kit's test plan, by a
  parametric bootstrap of each derivation against a smooth truth (the map:
  :func:`method_truth_engine`, :func:`method_frames`; the converter,
  transmission, line pressure and road load against their derived inputs:
  :func:`method_data`; :func:`method_summary_all`);
* ``u_D``: the test's repeatability (:func:`repeatability`).

:math:`u_{val} = \\sqrt{u_{num}^2 + u_{input}^2 + u_{method}^2 + u_D^2}`
(V&V 20 eq. 7-9, with the method's own error counted among the input
uncertainties: the parts are taken as independent, the standard's assumption).
A phase is *within the uncertainty of the comparison* where
:math:`|E| \\le k\\,u_{val}` (k = 2 for about 95 %), else the model errs by
about :math:`E \\pm k\\,u_{val}`.

References
----------
ASME V&V 20-2009 (R2016), *Standard for Verification and Validation in
Computational Fluid Dynamics and Heat Transfer*, sec. 1-5 (E = S - D, u_val,
the independence of its parts), sec. 2 (u_num), sec. 7-5 (k = 2 for about
95 % when the distribution of the error is not known).
ASTM E2587-16, *Standard Practice for Use of Control Charts in Statistical
Process Control*, table 1 (d2: expected range of n normal samples over their
standard deviation).
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from pipeline.derive.engine_map import surfaces as em
from pipeline.provenance import write_netcdf
from pipeline.uncertainty.resampling import _gcv_fuel_surface, residual_bootstrap

KEYS = ["test_weight", "cycle", "phase"]
#: coverage factor of the verdict: about 95 % (V&V 20 sec. 7-5, when the error's distribution is not known)
K_95 = 2.0
#: ASTM E2587 table 1: d2(n) = E[range of n normal samples] / sigma
D2 = {2: 1.128, 3: 1.693, 4: 2.059, 5: 2.326, 6: 2.534, 7: 2.704, 8: 2.847, 9: 2.970, 10: 3.078}
#: how close the average of two tests lies to the midpoint of their min and max, three values each
#: rounded to 0.005 mpg [mpg]
MIDPOINT_TOL_MPG = 0.0101
WITHIN = "within the uncertainty of the comparison"
NOT_COMPUTED = "not computed"
#: the parts of u_val, in the order of validation.csv
PART_NAMES = ("num", "input", "method", "D")


# ---------------------------------------------------------------- u_D: the test's repeatability


def _n_tests(n, lo, avg, hi) -> tuple[int, bool]:
    """``(n, stated)``: the kit's ``n_tests``, or the smallest n consistent with min/avg/max."""
    if pd.notna(n) and int(n) >= 1:
        return int(n), True
    if not (hi > lo):
        return 1, False
    return (2 if abs(avg - 0.5 * (lo + hi)) <= MIDPOINT_TOL_MPG else 3), False


def repeatability(measured: pd.DataFrame, default_pct: float | None = None,
                  default_source: str = "") -> pd.DataFrame:
    r"""The uncertainty of each measured average from the tests' own repeats [% of the average].

    Parameters
    ----------
    measured : DataFrame
        ``derived/<v>/test_results.csv``: ``test_weight, cycle, phase, lab, n_tests, mpg_min, mpg_avg,
        mpg_max``.
    default_pct : float, optional
        A declared repeatability (standard deviation of one test [%]) for a single test of a phase
        no test of the same lab repeats.
    default_source : str
        Where ``default_pct`` comes from (said in the table).

    Returns
    -------
    DataFrame
        ``test_weight, cycle, phase, n_tests_used, sd_one_test_pct, u_D_pct, u_D_source``.

    Notes
    -----
    With n repeats whose range is R, one test's standard deviation is
    :math:`s = R / d_2(n)` (ASTM E2587 table 1) and the average's
    :math:`u_D = s / \sqrt{n}`. Where ``n_tests`` is not stated it is taken as
    the smallest n the three values allow (2 when the average is the midpoint
    of min and max within rounding, else 3): the largest u_D they allow.
    A single test (or min = max) takes :math:`u_D = s_p`, pooled over the same
    lab's repeated tests of the same cycle and phase at the other test weights,
    :math:`s_p^2 = \sum (n_i - 1) s_i^2 / \sum (n_i - 1)` with each
    :math:`s_i` in % of its average (repeatability taken as relative and the
    same at every test weight); failing that ``default_pct`` if declared, else
    not estimated.
    """
    rows = []
    for r in measured.itertuples(index=False):
        n, stated = _n_tests(r.n_tests, r.mpg_min, r.mpg_avg, r.mpg_max)
        if n >= 2 and r.mpg_max > r.mpg_min:
            s = 100.0 * (r.mpg_max - r.mpg_min) / D2[min(n, 10)] / r.mpg_avg
            src = (f"{n} tests' range: s = R/d2({n}), u = s/sqrt({n})" if stated else
                   f"n_tests not stated: n = {n}, the smallest the min/avg/max allow; s = R/d2({n}), "
                   f"u = s/sqrt({n})")
            rows.append((r.test_weight, r.cycle, int(r.phase), r.lab, n, s, s / math.sqrt(n), src))
        else:
            rows.append((r.test_weight, r.cycle, int(r.phase), r.lab, n, np.nan, np.nan, ""))
    t = pd.DataFrame(rows, columns=[*KEYS, "lab", "n_tests_used", "sd_one_test_pct", "u_D_pct", "u_D_source"])
    repeated = t.loc[t["sd_one_test_pct"].notna()]
    for i in t.index[t["sd_one_test_pct"].isna()]:
        r = t.loc[i]
        same = repeated.loc[(repeated["lab"] == r["lab"]) & (repeated["cycle"] == r["cycle"])
                            & (repeated["phase"] == r["phase"])]
        n_tests = int(r["n_tests_used"])
        if len(same):
            dof = same["n_tests_used"] - 1
            sp = math.sqrt(float(np.sum(dof * same["sd_one_test_pct"] ** 2) / np.sum(dof)))
            t.loc[i, "sd_one_test_pct"] = sp
            t.loc[i, "u_D_pct"] = sp / math.sqrt(n_tests)
            weights = ", ".join(pd.unique(same["test_weight"]))
            t.loc[i, "u_D_source"] = (f"{'single test' if n_tests == 1 else f'{n_tests} equal tests'}: "
                                      f"pooled repeatability of {r['lab']}'s {int(same['n_tests_used'].sum())} "
                                      f"tests of this phase at {weights}")
        elif default_pct is not None:
            t.loc[i, "sd_one_test_pct"] = float(default_pct)
            t.loc[i, "u_D_pct"] = float(default_pct) / math.sqrt(n_tests)
            t.loc[i, "u_D_source"] = f"declared default {default_pct:g} % ({default_source or 'no source given'})"
        else:
            t.loc[i, "u_D_source"] = ("not estimated: a single test, no repeats of this phase by this lab, "
                                      "no declared default")
    return t.drop(columns="lab")


# ---------------------------------------------------------------- u_num: the step's error


def numerical_uncertainty(convergence: pd.DataFrame) -> pd.DataFrame:
    """The step's error per phase [% of mpg], from ``simulate.diagnostics.convergence_table``.

    Returns
    -------
    DataFrame
        ``test_weight, cycle, phase, num_diff_pct, num_diff_half_pct, u_num_pct``.

    Notes
    -----
    :math:`u_{num} = \\max(|\\delta(h)|, |\\delta(h/2)|)`, the fuel of the
    default step h and of h/2 against a reference 16 times finer (its own
    error neglected); mpg moves by the same fraction as fuel to first order.
    The larger of the two is taken because a step change can flip a shift
    decision (US06 at 4,000 lb): there the error does not fall with the step
    and one step's error can be small by chance (V&V 20 sec. 2-4: where the
    observed order is not the method's, estimate u_num conservatively).
    """
    c = convergence.loc[convergence["phase"].astype(str) != "all"].copy()
    c["phase"] = c["phase"].astype(int)
    out = c[KEYS].copy()
    out["num_diff_pct"] = c["diff_pct"].to_numpy(float)
    out["num_diff_half_pct"] = c["diff_half_pct"].to_numpy(float)
    out["u_num_pct"] = np.maximum(np.abs(out["num_diff_pct"]), np.abs(out["num_diff_half_pct"]))
    return out.reset_index(drop=True)


# ---------------------------------------------------------------- u_method: the parametric bootstrap


def truth_surface(engine_map: pd.DataFrame, degree: int):
    """The smooth truth of the map: the derivation's own loose surface fit (:func:`engine_map.fit_fuel_surface`)
    through the kit's firing points, in the stand's (map) fuel [g/s]; curved between the test points."""
    firing = engine_map["kind"].astype(str).to_numpy() != "motoring"
    s, t, q = (engine_map.loc[firing, c].to_numpy(float) for c in ("speed_rpm", "torque_Nm", "fuel_g_per_s"))
    surface, _ = em.fit_fuel_surface(s, t, q, degree)
    return surface


def method_truth_engine(nominal_engine_nc: str | Path, engine_map: pd.DataFrame, degree: int,
                        out_path: str | Path) -> Path:
    """``engine.nc`` of the truth: the nominal map with fuel, inside the tested speed range above the motoring
    curve, replaced by :func:`truth_surface` (not gridded: the surface itself at every grid node).

    The nominal file's fuel basis (the vehicle's fuel by energy, as :func:`engine_map.kit_engine_map`
    converts it) is kept: the surface is scaled by the median ratio of the nominal grid to the stand's fuel
    at the firing points. Outside the tested speeds and at or below motoring torque the nominal values stay
    (idle, fuel cut): the truth differs from the derivation only where the stand measured.
    """
    with xr.open_dataset(nominal_engine_nc, engine="netcdf4") as f:
        ds = f.load()
    surface = truth_surface(engine_map, degree)
    firing = engine_map["kind"].astype(str).to_numpy() != "motoring"
    s, t, q = (engine_map.loc[firing, c].to_numpy(float) for c in ("speed_rpm", "torque_Nm", "fuel_g_per_s"))
    nominal_at = ds["fuel_g_per_s"].interp(speed_rpm=xr.DataArray(s), torque_Nm=xr.DataArray(t)).to_numpy()
    ok = np.isfinite(nominal_at) & (q > 0)
    basis = float(np.median(nominal_at[ok] / q[ok]))
    sp, tq = np.meshgrid(ds["speed_rpm"].to_numpy().astype(float), ds["torque_Nm"].to_numpy().astype(float), indexing="ij")
    truth = basis * surface(sp, tq)
    mot = ds["motoring_torque_Nm"].to_numpy().astype(float)[:, None]
    top = ds["max_torque_Nm"].to_numpy().astype(float)[:, None]
    inside = (sp >= s.min()) & (sp <= s.max()) & (tq > mot) & (tq <= top) & (truth > 0)
    fuel = ds["fuel_g_per_s"].to_numpy().astype(float)
    fuel[inside] = truth[inside]
    ds["fuel_g_per_s"] = (ds["fuel_g_per_s"].dims, fuel, ds["fuel_g_per_s"].attrs)
    ds.attrs["method_truth"] = (f"fuel inside the tested speeds above motoring: the loose surface of degree "
                                f"{degree} through the stand points, x {basis:.6g} (map to vehicle fuel basis)")
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    write_netcdf(out_path, ds)
    return out_path


def method_frames(engine_map: pd.DataFrame, degree: int, rng: np.random.Generator | None) -> pd.DataFrame:
    """Raw map data generated from the truth at the kit's own test points, with the kit's own scatter.

    Each firing point's fuel becomes :func:`truth_surface` at its speed and torque times
    :math:`(1 + e^*)`, :math:`e^*` drawn with replacement from the kit's relative residuals about its
    smoothest fit of least GCV (``pipeline.uncertainty.resampling._gcv_fuel_surface``, inflated for its
    coefficients, as the input resampling draws them). ``rng=None`` gives the noise-free data. The
    motoring points, setpoints and every other column stay as measured.
    """
    out = engine_map.copy()
    firing = engine_map["kind"].astype(str).to_numpy() != "motoring"
    s, t, q = (engine_map.loc[firing, c].to_numpy(float) for c in ("speed_rpm", "torque_Nm", "fuel_g_per_s"))
    true = truth_surface(engine_map, degree)(s, t)
    if rng is None:
        out.loc[firing, "fuel_g_per_s"] = true
        return out
    fitted, p = _gcv_fuel_surface(s, t, q, 8)
    rel = q / fitted  # the kit's scatter, moved onto the truth: y* = truth (1 + e*)
    out.loc[firing, "fuel_g_per_s"] = residual_bootstrap(true * rel, true, rng, n_params=p, relative=True)
    return out


def method_rng(seed: int, replicate: int) -> np.random.Generator:
    """The draw of one method replicate (its own stream, apart from the input resampling's)."""
    return np.random.default_rng([int(seed), int(replicate), 1000])


def method_summary(replicates: pd.DataFrame, truth: pd.DataFrame, noise_free: pd.DataFrame | None = None
                   ) -> pd.DataFrame:
    r"""The derivation's error against the truth per phase: bias, spread and u_method [%].

    Parameters
    ----------
    replicates : DataFrame
        ``replicate, test_weight, cycle, phase, mpg``: the simulation on each replicate's derived set.
    truth : DataFrame
        ``test_weight, cycle, phase, mpg``: the simulation on the truth.
    noise_free : DataFrame, optional
        The simulation on the set derived from noise-free truth data (the interpolation bias alone).

    Returns
    -------
    DataFrame
        ``test_weight, cycle, phase, mpg_truth, method_bias_pct, method_sd_pct, method_n,
        method_noise_free_pct, u_method_pct``.

    Notes
    -----
    With :math:`\delta_r = S_r / S_T - 1`, the bias is :math:`\bar\delta` and the spread
    :math:`s_\delta`. The spread is the map's scatter carried through the method, which
    ``u_input`` already holds (its ``engine_map`` share); so the part of the method's error the input
    resampling cannot see, and the one counted in u_val, is the bias, not corrected (it is known on
    the truth, not on the car) and with its Monte-Carlo error:
    :math:`u_{method} = \sqrt{\bar\delta^2 + s_\delta^2 / n}`.
    """
    t = truth[KEYS + ["mpg"]].rename(columns={"mpg": "mpg_truth"})
    r = replicates.merge(t, on=KEYS)
    r["delta_pct"] = 100.0 * (r["mpg"] / r["mpg_truth"] - 1.0)
    g = r.groupby(KEYS, sort=False)["delta_pct"]
    out = pd.DataFrame({"method_bias_pct": g.mean(), "method_sd_pct": g.std(ddof=1), "method_n": g.count()})
    out = t.merge(out.reset_index(), on=KEYS, how="left")
    if noise_free is not None:
        nf = noise_free[KEYS + ["mpg"]].merge(t, on=KEYS)
        out = out.merge(nf.assign(method_noise_free_pct=100.0 * (nf["mpg"] / nf["mpg_truth"] - 1.0))
                        [KEYS + ["method_noise_free_pct"]], on=KEYS, how="left")
    else:
        out["method_noise_free_pct"] = np.nan
    out["u_method_pct"] = np.sqrt(out["method_bias_pct"] ** 2 + out["method_sd_pct"].fillna(0) ** 2
                                  / out["method_n"])
    return out


def copy_nominal(nominal_dir: str | Path, out_dir: str | Path, files) -> Path:
    """A derived set in ``out_dir`` made of the nominal ``files`` (and its ``parts/``)."""
    nominal_dir, out_dir = Path(nominal_dir), Path(out_dir)
    (out_dir / "parts").mkdir(parents=True, exist_ok=True)
    for name in files:
        shutil.copyfile(nominal_dir / name, out_dir / name)
    for p in (nominal_dir / "parts").glob("*.json"):
        shutil.copyfile(p, out_dir / "parts" / p.name)
    return out_dir


# ---------------------------------------------------------------- u_method of the other derivations
#
# For the converter, the transmission tables, the line-pressure fit and the road-load offsets the truth is the
# kit's own derived input (the nominal file): raw data are generated from it at the kit's own test points, with
# the residuals of the kit's own data about the fit the input resampling uses (pipeline.uncertainty), and derived
# again. The replicates' mean against the simulation on the truth is the derivation's bias on this test plan:
# averaging per setpoint, a maximum taken over noisy points (the converter's coupling K), the extrapolation
# below the tested speed ratios, the smoothing of the spin losses, the trapezoidal integrals of the coastdown
# fit over a noisy trace. The engine map's truth is its loose surface (above): its derived map, gridded from
# the points, would hide the interpolation bias between them.


def truth_set_of(derivation: str) -> str:
    """The set of ``method_truth.csv`` that is the truth of ``derivation``: ``truth`` (the nominal set with the
    map's smooth truth, :func:`method_truth_engine`) for the engine map, ``nominal`` for the others."""
    return "truth" if derivation == "engine_map" else "nominal"


def _draw_about(true: np.ndarray, y: np.ndarray, fit: np.ndarray, rng, **kw) -> np.ndarray:
    """``true`` plus the kit's residuals ``y - fit`` redrawn as :func:`residual_bootstrap` draws them."""
    return residual_bootstrap(np.asarray(true, float) + (np.asarray(y, float) - np.asarray(fit, float)),
                              np.asarray(true, float), rng, **kw)


def method_frames_converter(sweep: pd.DataFrame, truth_nc: str | Path, rng: np.random.Generator | None
                            ) -> pd.DataFrame:
    r"""Converter sweep data from the truth table at the kit's own speed ratios and impeller speeds.

    :math:`T_{in} = (n_{in} / K(SR))^2`, :math:`T_{out} = TR(SR)\,T_{in}` with K and TR interpolated linearly
    on the truth's speed-ratio axis (as the simulator reads them); each torque then gets the kit's own residual
    about its polynomial of least GCV, with a random sign (the wild bootstrap of
    ``pipeline.uncertainty.resampling.resample_converter``). ``rng=None``: the noise-free data.
    """
    from pipeline.uncertainty.resampling import CONVERTER_MAX_DEGREE, gcv_polynomial_fit

    with xr.open_dataset(truth_nc, engine="netcdf4") as f:
        ds = f.load()
    grid = ds["speed_ratio"].to_numpy().astype(float)
    k = ds["k_factor_norm"].to_numpy().astype(float) * float(ds.attrs["stall_k_factor"])
    sr = sweep["speed_ratio"].to_numpy(float)
    t_in = (sweep["input_speed_rpm"].to_numpy(float) / np.interp(sr, grid, k)) ** 2
    tr_at = np.interp(sr, grid, ds["torque_ratio"].to_numpy().astype(float))
    true = {"input_torque_Nm": t_in, "output_torque_Nm": tr_at * t_in}
    out = sweep.copy()
    for col, t in true.items():
        if rng is None:
            out[col] = t
            continue
        y = sweep[col].to_numpy(float)
        fit, p = gcv_polynomial_fit(sr, y, CONVERTER_MAX_DEGREE)
        out[col] = _draw_about(t, y, fit, rng, n_params=p, wild=True)
    return out


def _per_setpoint(df: pd.DataFrame, column: str, x_columns, degree: int, true: np.ndarray, rng) -> np.ndarray:
    """``true`` plus the kit's residuals of ``column`` about its polynomial per gear, oil temperature and pressure
    (as ``pipeline.uncertainty.resampling._per_setpoint_residual_bootstrap`` draws them)."""
    from pipeline.uncertainty.resampling import _setpoint_groups, polynomial_fit

    groups = _setpoint_groups(df, ["gear", "oil_temp_C", "line_pressure_bar"])
    y = df[column].to_numpy(float)
    new = np.asarray(true, float).copy()
    for g in np.unique(groups):
        i = np.flatnonzero(groups == g)
        fit, p = polynomial_fit([df[c].to_numpy(float)[i] for c in x_columns], y[i], degree)
        new[i] = _draw_about(true[i], y[i], fit, rng, n_params=p)
    return new


def method_frames_transmission(efficiency: pd.DataFrame, spin_loss: pd.DataFrame, truth_nc: str | Path,
                               gear_ratios, final_drive_ratio: float, rng: np.random.Generator | None
                               ) -> dict[str, pd.DataFrame]:
    r"""Stand data from the truth tables at the kit's own stand points (gear, oil temperature, line pressure,
    speed, torque).

    Spin loss :math:`T_{spin}(g, \vartheta, p, n)` and loaded output torque
    :math:`T_{out} = T_{in}\,R\,\eta_{total}` (``transmission.interp_spin_loss_Nm``, ``total_efficiency``:
    the tables interpolated multilinearly), each plus the kit's own residual about the quadratic the input
    resampling fits per setpoint (``resample_trans_spin``, ``resample_trans_efficiency``). Output speed and
    every setpoint stay as logged. ``rng=None``: the noise-free data.
    """
    from pipeline.derive import transmission as tr
    from pipeline.uncertainty.resampling import SPIN_DEGREE, TRANS_EFF_DEGREE

    with xr.open_dataset(truth_nc, engine="netcdf4") as f:
        ds = f.load()
    s = spin_loss
    true_spin = tr.interp_spin_loss_Nm(ds["spin_loss_Nm"], s["gear"].to_numpy().astype(int),
                                       s["oil_temp_C"].to_numpy(float), s["line_pressure_bar"].to_numpy(float),
                                       s["input_speed_rpm"].to_numpy(float))
    e = efficiency
    gear = e["gear"].to_numpy().astype(int)
    ratio = np.asarray(gear_ratios, float)[gear - 1] * float(final_drive_ratio)
    t_in = e["input_torque_Nm"].to_numpy(float)
    true_out = t_in * ratio * tr.total_efficiency(ds, gear, e["oil_temp_C"].to_numpy(float),
                                                  e["line_pressure_bar"].to_numpy(float),
                                                  e["input_speed_rpm"].to_numpy(float), t_in)
    out_s, out_e = s.copy(), e.copy()
    if rng is None:
        out_s["loss_torque_Nm"], out_e["output_torque_Nm"] = true_spin, true_out
    else:
        out_e["output_torque_Nm"] = _per_setpoint(e, "output_torque_Nm", ["input_speed_rpm", "input_torque_Nm"],
                                                  TRANS_EFF_DEGREE, true_out, rng)
        out_s["loss_torque_Nm"] = _per_setpoint(s, "loss_torque_Nm", ["input_speed_rpm"], SPIN_DEGREE, true_spin,
                                                rng)
    return {"trans_efficiency": out_e, "trans_spin_loss": out_s}


def _line_pressure_truth(log: pd.DataFrame, truth_part: Mapping, ctx: Mapping):
    """``(truth, kit fit, groups)`` at the log's samples: the truth's curves and the kit's own fit (as
    ``resample_line_pressure`` makes it: per gear, braked stops about their median)."""
    from pipeline.derive.line_pressure import braked_stop_mask, line_pressure_fit, pressure_for_gear

    gear = log["gear"].to_numpy()
    torque = log["engine_torque_Nm"].to_numpy(float)
    y = log["line_pressure_bar"].to_numpy(float)
    stop = braked_stop_mask(gear, log["brake"].to_numpy(), torque)
    kit_part = line_pressure_fit(log, ctx["n_gears"], n_breakpoints=ctx["line_pressure_breakpoints"])[0]
    true, fit = y.copy(), y.copy()
    for g in np.unique(gear[~stop]):
        sel = (gear == g) & ~stop
        true[sel] = pressure_for_gear(truth_part, int(g), torque[sel])
        fit[sel] = pressure_for_gear(kit_part["line_pressure"], int(g), torque[sel])
    true[stop] = float(truth_part["brake_at_stop_bar"])
    fit[stop] = np.median(y[stop]) if stop.any() else fit[stop]
    return true, fit, np.where(stop, "stop", gear.astype(str))


def method_frames_line_pressure(log: pd.DataFrame, truth_part: Mapping, ctx: Mapping,
                                rng: np.random.Generator | None, _truth=None) -> pd.DataFrame:
    """The in-car pressure log from the truth's per-gear curves (and braked-stop pressure) at the logged gear
    and engine torque, plus the kit's own residuals about its fit (as ``resample_line_pressure`` draws them:
    per gear, braked stops among themselves). ``rng=None``: the noise-free data.

    With the nominal fit as truth this is the input resampling's draw of the log: the fit is linear in the
    pressures (breakpoints set by the torques), so its bias is what the rest of the chain (transmission
    pressure axis, road load) makes of it."""
    true, fit, groups = _truth if _truth is not None else _line_pressure_truth(log, truth_part, ctx)
    out = log.copy()
    if rng is None:
        out["line_pressure_bar"] = true
    else:
        out["line_pressure_bar"] = _draw_about(true, log["line_pressure_bar"].to_numpy(float), fit, rng,
                                               n_params=ctx["line_pressure_breakpoints"], groups=groups)
    return out


def coast_truth_speed_mph(kit, coast: pd.DataFrame, nominal_dir: str | Path, ctx: Mapping) -> np.ndarray:
    r"""The coastdown in drive the truth gives at the kit's own samples [mph]: the model's coast
    (``road_load.simulate_coastdown``: adjusted A, B, C of the nominal ``road_load`` part, the nominal
    driveline drag, the logged gear held between samples) from each one-gear stretch's fitted start speed, as
    the derivation splits the runs (``road_load.fit_coastdown_offsets``). Samples of no stretch keep their
    logged speed."""
    import json

    from pipeline.derive import chain
    from pipeline.derive.road_load import simulate_coastdown, split_runs
    from pipeline.units import MPH_TO_MPS

    nominal_dir = Path(nominal_dir)
    with open(nominal_dir / "parts" / "line_pressure.json", encoding="utf-8") as f:
        lp = json.load(f)["line_pressure"]
    with open(nominal_dir / "parts" / "rolling_radius.json", encoding="utf-8") as f:
        radius = json.load(f)["rolling_radius_m"]
    with xr.open_dataset(nominal_dir / "transmission.nc", engine="netcdf4") as f:
        trans = f.load()
    part, fits, _, force, _ = chain.road_load_piece(kit, coast, trans, lp, radius, nominal_dir / "engine.nc", ctx)
    speed = coast["vehicle_speed_mph"].to_numpy(float).copy()
    names = coast["test_weight"].astype(str)
    for name, fit in fits.items():
        sel = coast.loc[names == name]
        if "run" in sel.columns:
            sel = sel.sort_values(["run", "time_s"], kind="stable")
        t, g = sel["time_s"].to_numpy(float), sel["gear"].to_numpy(int)
        rows = coast.index.get_indexer(sel.index)
        segs = [seg for run_idx in split_runs(t, sel["run"].to_numpy() if "run" in sel.columns else None)
                for seg in np.split(run_idx, np.flatnonzero(np.diff(g[run_idx]) != 0) + 1) if seg.size > 1]
        a, b, c = part["road_load"][name]["adjusted_N"]
        for seg, v0 in zip(segs, fit["start_speed_mps"]):
            v = simulate_coastdown(t[seg], v0, fit["mass_kg"], a, b, c, gear=g[seg], spin_force_N=force)
            speed[rows[seg]] = v / MPH_TO_MPS
    return speed


def method_frames_road_load(coast: pd.DataFrame, truth_mph: np.ndarray, rng: np.random.Generator | None
                            ) -> pd.DataFrame:
    """The coastdown from the truth's speed (:func:`coast_truth_speed_mph`) plus the kit's own residuals about
    its degree-5 polynomial per run (as ``resample_coastdown`` draws them). ``rng=None``: the noise-free data."""
    from pipeline.derive.road_load import split_runs
    from pipeline.uncertainty.resampling import COAST_DEGREE, polynomial_fit

    out = coast.copy()
    if rng is None:
        out["vehicle_speed_mph"] = truth_mph
        return out
    y = coast["vehicle_speed_mph"].to_numpy(float)
    t = coast["time_s"].to_numpy(float)
    run = coast["run"].to_numpy() if "run" in coast.columns else None
    tw = coast["test_weight"].astype(str).to_numpy()
    new = np.asarray(truth_mph, float).copy()
    for idx in split_runs(t, None if run is None else np.char.add(tw, np.asarray(run).astype(str))):
        fit, p = polynomial_fit([t[idx]], y[idx], COAST_DEGREE)
        new[idx] = _draw_about(new[idx], y[idx], fit, rng, n_params=p)
    out["vehicle_speed_mph"] = np.maximum(new, 0.0)
    return out


def method_data(derivation: str, kit, nominal_dir: str | Path, ctx: Mapping,
                frames: Mapping[str, pd.DataFrame] | None = None):
    """The raw data of one derivation's parametric bootstrap: ``draw(rng) -> {kind: DataFrame}`` (``rng=None``:
    the noise-free data), for ``pipeline.uncertainty.resampling.derive_set``.

    The truth's values at the kit's points are computed once here; a replicate only draws the residuals.
    ``frames`` (kind -> DataFrame) replaces files as read (a generated kit's, in the coverage study).
    """
    import json

    from pipeline.kit.readers import read
    from pipeline.uncertainty.sets import METHOD_KINDS

    nominal_dir = Path(nominal_dir)
    df = {k: (frames[k] if frames is not None and k in frames else read(kit, k)[0]) for k in METHOD_KINDS[derivation]}
    if derivation == "engine_map":
        degree = method_settings(ctx)
        return lambda rng: {"engine_map": method_frames(df["engine_map"], degree, rng)}
    if derivation == "torque_converter":
        return lambda rng: {"torque_converter": method_frames_converter(df["torque_converter"],
                                                                      nominal_dir / "torque_converter.nc", rng)}
    if derivation == "transmission":
        tr = kit.config.transmission
        args = (df["trans_efficiency"], df["trans_spin_loss"], nominal_dir / "transmission.nc",
                tr.gear_ratios.value, tr.final_drive_ratio.value)
        return lambda rng: method_frames_transmission(*args, rng)
    if derivation == "line_pressure":
        with open(nominal_dir / "parts" / "line_pressure.json", encoding="utf-8") as f:
            part = json.load(f)["line_pressure"]
        pre = _line_pressure_truth(df["line_pressure"], part, ctx)
        return lambda rng: {"line_pressure": method_frames_line_pressure(df["line_pressure"], part, ctx, rng, pre)}
    if derivation == "road_load":
        truth_mph = coast_truth_speed_mph(kit, df["coastdown_drive"], nominal_dir, ctx)
        return lambda rng: {"coastdown_drive": method_frames_road_load(df["coastdown_drive"], truth_mph, rng)}
    raise ValueError(f"a derivation of the method's bootstrap is one of {', '.join(METHOD_KINDS)}, "
                     f"found {derivation!r}")


def derivation_rng(seed: int, replicate: int, derivation: str) -> np.random.Generator:
    """The draw of one method replicate of one derivation (the engine map's is :func:`method_rng`, as before)."""
    from pipeline.uncertainty.sets import METHOD_NAMES

    if derivation == "engine_map":
        return method_rng(seed, replicate)
    return np.random.default_rng([int(seed), int(replicate), 1000 + METHOD_NAMES.index(derivation)])


def method_truth_table(kit, nominal_dir: str | Path, ctx: Mapping, work_dir: str | Path, simulate,
                       derivations, truth_engine_nc: str | Path, frames: Mapping[str, pd.DataFrame] | None = None
                       ) -> pd.DataFrame:
    """The simulations the method's bootstrap compares with, per phase: ``set, test_weight, cycle, phase, mpg``.

    Sets: ``nominal`` (the truth of every derivation but the map's), ``truth`` (the nominal set with the map's
    smooth truth, ``truth_engine_nc``, :func:`method_truth_engine`, written here) and ``noise_free_<derivation>``
    (each derivation run on its truth's own data without scatter: its bias without the noise).

    Parameters
    ----------
    simulate : callable
        ``simulate(derived_dir) -> DataFrame`` of ``test_weight, cycle, phase, mpg`` (``simulate.results.phase_mpg``
        with the schedules and targets bound; the pipeline does not import the simulator).
    derivations : sequence of str
        The derivations run (:func:`pipeline.uncertainty.sets.present_derivations`).
    """
    from pipeline.kit.readers import read
    from pipeline.uncertainty.resampling import DERIVED_FILES, derive_set

    nominal_dir, work_dir = Path(nominal_dir), Path(work_dir)
    em_df = frames["engine_map"] if frames is not None and "engine_map" in frames else read(kit, "engine_map")[0]
    method_truth_engine(nominal_dir / "engine.nc", em_df, method_settings(ctx), truth_engine_nc)
    truth_dir = copy_nominal(nominal_dir, work_dir / "truth", DERIVED_FILES)
    shutil.copyfile(truth_engine_nc, truth_dir / "engine.nc")
    tables = [simulate(nominal_dir).assign(set="nominal"), simulate(truth_dir).assign(set="truth")]
    for d in derivations:
        data = method_data(d, kit, nominal_dir, ctx, frames)
        out = derive_set(kit, data(None), nominal_dir, work_dir / f"noise_free_{d}", ctx)
        tables.append(simulate(out).assign(set=f"noise_free_{d}"))
    return pd.concat(tables, ignore_index=True)[["set", *KEYS, "mpg"]]


def method_replicates(derivation: str, kit, nominal_dir: str | Path, ctx: Mapping, work_dir: str | Path, simulate,
                      seed: int, replicates, frames: Mapping[str, pd.DataFrame] | None = None, log=None
                      ) -> pd.DataFrame:
    """Replicates of one derivation's bootstrap: data drawn, derived (``pipeline.uncertainty.resampling.derive_set``: only
    what depends on them rederived), simulated: ``derivation, replicate, test_weight, cycle, phase, mpg``."""
    from pipeline.uncertainty.resampling import derive_set

    data = method_data(derivation, kit, nominal_dir, ctx, frames)
    rows = []
    for r in replicates:
        d = derive_set(kit, data(derivation_rng(seed, r, derivation)), nominal_dir, Path(work_dir) / f"{r:05d}", ctx)
        out = simulate(d)
        out.insert(0, "replicate", int(r))
        out.insert(0, "derivation", derivation)
        rows.append(out)
        if log is not None:
            log(f"{derivation} replicate {r}: " + " ".join(f"{m:.3f}" for m in out["mpg"]))
    return pd.concat(rows, ignore_index=True)


def method_summary_all(replicates: pd.DataFrame, truth: pd.DataFrame) -> pd.DataFrame:
    r"""Every derivation's error against its truth per phase, and their combination: ``method.csv``.

    Parameters
    ----------
    replicates : DataFrame
        ``derivation, replicate, test_weight, cycle, phase, mpg`` (:func:`method_replicates`).
    truth : DataFrame
        ``set, test_weight, cycle, phase, mpg`` (:func:`method_truth_table`).

    Returns
    -------
    DataFrame
        Per phase: ``mpg_nominal``; for each derivation *d* run, ``bias_<d>_pct, sd_<d>_pct, n_<d>,
        noise_free_<d>_pct, u_method_<d>_pct`` (:func:`method_summary` against :func:`truth_set_of` *d*); then
        ``method_bias_pct`` (:math:`\sum_d b_d`), ``method_sd_pct`` (:math:`\sqrt{\sum_d s_d^2}`),
        ``u_method_pct`` and ``largest_derivation`` (the *d* of largest :math:`u_{method,d}`).

    Notes
    -----
    :math:`u_{method}^2 = \sum_d u_{method,d}^2`, :math:`u_{method,d} = \sqrt{b_d^2 + s_d^2 / n_d}`: each
    derivation is run alone (the others at their truth), from its own test rig's data, so their errors are
    taken as independent (V&V 20 sec. 1-5, as for the parts of u_val); a bias is an uncertainty, not a
    correction, so biases of opposite sign do not cancel in u_method. The signed sum of the biases is shown
    (``method_bias_pct``): to first order the shift of the whole derivation from its truth.
    """
    from pipeline.uncertainty.sets import METHOD_NAMES

    nominal = truth.loc[truth["set"] == "nominal", KEYS + ["mpg"]].rename(columns={"mpg": "mpg_nominal"})
    out = nominal.reset_index(drop=True)
    done = [d for d in METHOD_NAMES if d in set(replicates["derivation"])]
    if not done:
        raise ValueError("method replicates: no derivation found in the column 'derivation'")
    for d in done:
        t = truth.loc[truth["set"] == truth_set_of(d)]
        nf = truth.loc[truth["set"] == f"noise_free_{d}"]
        s = method_summary(replicates.loc[replicates["derivation"] == d], t, nf if len(nf) else None)
        s = s[KEYS + ["method_bias_pct", "method_sd_pct", "method_n", "method_noise_free_pct", "u_method_pct"]]
        out = out.merge(s.rename(columns={"method_bias_pct": f"bias_{d}_pct", "method_sd_pct": f"sd_{d}_pct",
                                          "method_n": f"n_{d}", "method_noise_free_pct": f"noise_free_{d}_pct",
                                          "u_method_pct": f"u_method_{d}_pct"}), on=KEYS, how="left")
    out["method_bias_pct"] = sum(out[f"bias_{d}_pct"] for d in done)
    out["method_sd_pct"] = np.sqrt(sum(out[f"sd_{d}_pct"].fillna(0.0) ** 2 for d in done))
    u = np.column_stack([out[f"u_method_{d}_pct"].to_numpy(float) for d in done])
    out["u_method_pct"] = np.sqrt(np.sum(u ** 2, axis=1))
    out["largest_derivation"] = [done[j] for j in np.argmax(u, axis=1)]
    return out


def method_derivations(table: pd.DataFrame) -> list[str]:
    """The derivations a ``method.csv`` holds (its ``u_method_<d>_pct`` columns), in derivation order."""
    from pipeline.uncertainty.sets import METHOD_NAMES

    return [d for d in METHOD_NAMES if f"u_method_{d}_pct" in table.columns]


# ---------------------------------------------------------------- the V&V 20 table


def _role(measured: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for key, g in measured.groupby(KEYS, sort=False):
        rows.append((*key, "calibration" if (g["role"] == "calibration").any() else "validation"))
    out = pd.DataFrame(rows, columns=[*KEYS, "role"])
    out["phase"] = out["phase"].astype(int)
    return out


def validation_table(results: pd.DataFrame, measured: pd.DataFrame, u_num: pd.DataFrame | None,
                     u_input: pd.DataFrame | None, u_method: pd.DataFrame | None, k: float = K_95,
                     default_pct: float | None = None, default_source: str = "") -> pd.DataFrame:
    r"""ASME V&V 20's comparison per measured phase: S, D, E, each u, u_val, the verdict and the role.

    Parameters
    ----------
    results : DataFrame
        ``reports/<v>/results.csv`` (``mpg``: S).
    measured : DataFrame
        ``derived/<v>/test_results.csv`` (``mpg_avg``: D; ``role``: calibration or validation).
    u_num, u_input, u_method : DataFrame or None
        :func:`numerical_uncertainty`; ``reports/<v>/uncertainty.csv`` (its ``mpg_sd``, ``bias_pct``);
        :func:`method_summary`. ``None``: that part was not computed (said in ``parts_missing`` and in
        the verdict; u_val is then of the parts present).
    k : float
        Coverage factor of the verdict.

    Returns
    -------
    DataFrame
        ``test_weight, cycle, phase, role, S_mpg, D_mpg, E_pct, u_num_pct, u_input_pct, u_method_pct,
        method_bias_pct, u_D_pct, u_D_source, u_val_pct, k, k_u_val_pct, beyond_pct, verdict,
        parts_missing``, ``share_num, share_input, share_method, share_D`` (each part's share of
        :math:`u_{val}^2`), ``largest_part``, and ``pred_lo95_mpg, pred_hi95_mpg`` (the car's own mpg under
        this model, :func:`prediction_interval`); with a ``method.csv`` of several derivations
        (:func:`method_summary_all`) ``share_method_<d>`` (each derivation's part of ``share_method``), then
        ``ranking`` (the parts, the method's split by derivation, largest first with their shares) and
        ``to_measure_better`` (:data:`IMPROVE` of the largest): every u in % of D, a standard uncertainty.

    Notes
    -----
    :math:`E = 100\,(S - D)/D`,
    :math:`u_{val} = \sqrt{u_{num}^2 + u_{input}^2 + u_{method}^2 + u_D^2}` with the parts
    independent (V&V 20 sec. 1-5). ``beyond_pct`` is :math:`\mathrm{sign}(E)\max(0, |E| - k u_{val})`:
    the least model error the comparison shows.
    """
    res = results[KEYS + ["mpg", "mpg_avg"]].copy()
    res["phase"] = res["phase"].astype(int)
    res = res.loc[res["mpg_avg"].notna()]
    t = res.merge(_role(measured), on=KEYS, how="left", validate="one_to_one")
    t = t.rename(columns={"mpg": "S_mpg", "mpg_avg": "D_mpg"})
    t["E_pct"] = 100.0 * (t["S_mpg"] - t["D_mpg"]) / t["D_mpg"]
    # every u is relative to S or D: at |E| of a few % the difference between the two bases is negligible
    missing = []
    if u_num is not None:
        t = t.merge(u_num[KEYS + ["u_num_pct"]], on=KEYS, how="left")
    else:
        t["u_num_pct"] = np.nan
        missing.append("u_num")
    if u_input is not None:
        ui = u_input[KEYS + ["mpg", "mpg_sd"]].copy()
        ui["phase"] = ui["phase"].astype(int)
        ui["u_input_pct"] = 100.0 * ui["mpg_sd"] / ui["mpg"]
        t = t.merge(ui[KEYS + ["u_input_pct"]], on=KEYS, how="left")
    else:
        t["u_input_pct"] = np.nan
        missing.append("u_input")
    derivations = method_derivations(u_method) if u_method is not None else []
    if u_method is not None:
        um = u_method[KEYS + ["u_method_pct", "method_bias_pct"] + [f"u_method_{d}_pct" for d in derivations]].copy()
        um["phase"] = um["phase"].astype(int)
        t = t.merge(um, on=KEYS, how="left")
    else:
        t["u_method_pct"] = np.nan
        t["method_bias_pct"] = np.nan
        missing.append("u_method")
    rep = repeatability(measured, default_pct, default_source)
    t = t.merge(rep[KEYS + ["u_D_pct", "u_D_source"]], on=KEYS, how="left")
    parts = t[["u_num_pct", "u_input_pct", "u_method_pct", "u_D_pct"]].to_numpy(float)
    t["u_val_pct"] = np.sqrt(np.nansum(parts ** 2, axis=1))
    # what to measure better: each part's share of u_val^2 (they add: the parts are independent)
    var = np.where(np.isfinite(parts), parts ** 2, 0.0)
    total = var.sum(axis=1)
    for j, name in enumerate(PART_NAMES):
        t[f"share_{name}"] = np.where(total > 0, var[:, j] / np.where(total > 0, total, 1.0), 0.0)
    t["largest_part"] = [PART_NAMES[j] if tot > 0 else "" for j, tot in zip(var.argmax(axis=1), total)]
    # the method's part split by derivation (u_method^2 = sum of u_method_d^2): which derivation to improve
    for d in derivations:
        t[f"share_method_{d}"] = np.where(total > 0, t[f"u_method_{d}_pct"].fillna(0.0).to_numpy(float) ** 2
                                          / np.where(total > 0, total, 1.0), 0.0)
    fine = [n for n in PART_NAMES if n != "method"] + ([f"method_{d}" for d in derivations] or ["method"])
    fine_shares = np.column_stack([t[f"share_{n}"].to_numpy(float) for n in fine])
    finest, t["ranking"] = _ranking(fine, fine_shares)
    t["to_measure_better"] = [IMPROVE.get(n, "") for n in finest]
    t["k"] = float(k)
    t["pred_lo95_mpg"], t["pred_hi95_mpg"] = prediction_interval(t["S_mpg"], t["u_input_pct"], t["u_method_pct"], k)
    t["k_u_val_pct"] = k * t["u_val_pct"]
    excess = np.maximum(0.0, t["E_pct"].abs() - t["k_u_val_pct"])
    t["beyond_pct"] = np.where(excess > 0, np.sign(t["E_pct"]) * excess, 0.0)
    row_missing = []
    verdicts = []
    for r in t.itertuples(index=False):
        miss = list(missing) + [n for n, v in (("u_num", r.u_num_pct), ("u_input", r.u_input_pct),
                                                ("u_method", r.u_method_pct), ("u_D", r.u_D_pct))
                                if n not in missing and not np.isfinite(v)]
        row_missing.append(";".join(miss))
        if abs(r.E_pct) <= r.k_u_val_pct:
            v = WITHIN
        else:
            v = f"model error of about {r.E_pct:+.2f} ± {r.k_u_val_pct:.2f} %"
        if miss:
            v += f" ({', '.join(miss)} {NOT_COMPUTED})"
        verdicts.append(v)
    t["verdict"] = verdicts
    t["parts_missing"] = row_missing
    cols = [*KEYS, "role", "S_mpg", "D_mpg", "E_pct", "u_num_pct", "u_input_pct", "u_method_pct", "method_bias_pct",
            "u_D_pct", "u_D_source", "u_val_pct", "k", "k_u_val_pct", "beyond_pct", "verdict", "parts_missing",
            "pred_lo95_mpg", "pred_hi95_mpg", *[f"share_{n}" for n in PART_NAMES], "largest_part",
            *[f"share_method_{d}" for d in derivations], "ranking", "to_measure_better"]
    return t[cols]


def prediction_interval(mpg, u_input_pct, u_method_pct, k: float = K_95):
    r"""The interval of the car's own mpg under this model: the input's and the method's uncertainty.

    .. math:: S \left(1 \pm k \sqrt{u_{input}^2 + u_{method}^2} / 100\right)

    centred on the nominal S (the method's bias is counted in u_method, not corrected: it is known on
    the truth of the method study, not on the car). A part given as NaN counts as zero.

    Returns
    -------
    lo, hi : ndarray
        [mpg].
    """
    mpg = np.asarray(mpg, float)
    ui = np.nan_to_num(np.asarray(u_input_pct, float))
    um = np.nan_to_num(np.asarray(u_method_pct, float))
    half = k * np.sqrt(ui ** 2 + um ** 2) / 100.0
    return mpg * (1.0 - half), mpg * (1.0 + half)


#: what would shrink each part of the uncertainty (the sensitivity view: what to measure better)
IMPROVE = {
    "num": "a finer step",
    "input": "less scatter in the raw data",
    "D": "more repeated tests of this phase",
    "method": "more test points where the derivation's bias is",
    "method_engine_map": "more map points where the map's interpolation bias is (between the test points)",
    "method_torque_converter": "more converter sweep points (towards stall and coupling)",
    "method_transmission": "more transmission stand points",
    "method_line_pressure": "a longer in-car line-pressure log",
    "method_road_load": "more coastdown runs",
}


def _ranking(names, shares: np.ndarray) -> tuple[list[str], list[str]]:
    """Per row: the largest part's name and ``"a 61 %, b 30 %, ..."`` (parts above 0.5 %, largest first)."""
    largest, text = [], []
    for row in np.atleast_2d(shares):
        v = np.nan_to_num(row)
        order = np.argsort(-v, kind="stable")
        largest.append(names[order[0]] if v[order[0]] > 0 else "")
        text.append(", ".join(f"{names[j]} {100 * v[j]:.0f} %" for j in order if v[j] >= 0.005))
    return largest, text


def with_prediction_interval(unc_table: pd.DataFrame, method: pd.DataFrame | None = None,
                             numerics: pd.DataFrame | None = None, k: float = K_95) -> pd.DataFrame:
    r"""``reports/<v>/uncertainty.csv``: the prediction interval of the car's own mpg, the input-only interval
    beside it, and every part's share of the prediction's variance, ranked.

    Parameters
    ----------
    unc_table : DataFrame
        :func:`pipeline.uncertainty.resampling.summarise` (or any table with ``test_weight, cycle, phase, mpg, mpg_lo95,
        mpg_hi95, mpg_sd``; ``share_<input>`` columns split u_input by input where present).
    method : DataFrame, optional
        ``derived/<v>/validation/method.csv`` (:func:`method_summary_all`); None: u_method not computed.
    numerics : DataFrame, optional
        ``derived/<v>/validation/numerics.csv`` (:func:`numerical_uncertainty`); None: u_num not computed.
    k : float
        Coverage factor (2: about 95 %).

    Returns
    -------
    DataFrame
        The table with ``mpg_lo95, mpg_hi95`` the **prediction interval** (:func:`prediction_interval`: input
        and method), ``mpg_input_lo95, mpg_input_hi95`` the percentile interval of the joint replicates (the
        input alone: ``unc_table``'s ``mpg_lo95, mpg_hi95``), ``u_input_pct, u_method_pct, method_bias_pct,
        u_num_pct, k, interval``; ``u2_share_num``, ``u2_share_input_<input>`` (or ``u2_share_input``),
        ``u2_share_method_<derivation>`` (or ``u2_share_method``): each part's share of
        :math:`u_{num}^2 + u_{input}^2 + u_{method}^2` (summing to 1), ``largest_part`` and ``ranking``.

    Notes
    -----
    u_input is the joint replicates' standard deviation over the nominal; each input's part of
    :math:`u_{input}^2` is its first-order share (``share_<input>``). Each derivation's part of
    :math:`u_{method}^2` is :math:`u_{method,d}^2`. u_num is not in the interval (the car's own mpg under this
    model at its step), but ranks beside the others: a finer step is one of the things to measure better.
    """
    t = unc_table.copy()
    t["phase"] = t["phase"].astype(int)
    mpg = t["mpg"].to_numpy(float)
    pos = list(t.columns).index("mpg_lo95")
    t = t.rename(columns={"mpg_lo95": "mpg_input_lo95", "mpg_hi95": "mpg_input_hi95"})
    t["u_input_pct"] = 100.0 * t["mpg_sd"].to_numpy(float) / mpg
    derivations = []
    if method is not None:
        m = method.copy()
        m["phase"] = m["phase"].astype(int)
        derivations = method_derivations(m)
        cols = ["u_method_pct", "method_bias_pct"] + [f"u_method_{d}_pct" for d in derivations]
        t = t.merge(m[KEYS + cols], on=KEYS, how="left", validate="one_to_one")
    else:
        t["u_method_pct"], t["method_bias_pct"] = np.nan, np.nan
    if numerics is not None:
        n = numerics[KEYS + ["u_num_pct"]].copy()
        n["phase"] = n["phase"].astype(int)
        t = t.merge(n, on=KEYS, how="left", validate="one_to_one")
    else:
        t["u_num_pct"] = np.nan
    lo, hi = prediction_interval(mpg, t["u_input_pct"], t["u_method_pct"], k)
    t.insert(pos, "mpg_hi95", hi)
    t.insert(pos, "mpg_lo95", lo)
    t["k"] = float(k)
    t["interval"] = np.where(np.isfinite(t["u_method_pct"].to_numpy(float)), "prediction: input and method",
                             "input only: u_method not computed")
    # the budget: u_num^2 + u_input^2 (split by input) + u_method^2 (split by derivation)
    inputs = [c.removeprefix("share_") for c in unc_table.columns if str(c).startswith("share_")]
    ui2 = np.nan_to_num(t["u_input_pct"].to_numpy(float)) ** 2
    parts = {"num": np.nan_to_num(t["u_num_pct"].to_numpy(float)) ** 2}
    if inputs:
        for name in inputs:
            parts[f"input_{name}"] = np.nan_to_num(t[f"share_{name}"].to_numpy(float)) * ui2
    else:
        parts["input"] = ui2
    if derivations:
        for d in derivations:
            parts[f"method_{d}"] = np.nan_to_num(t[f"u_method_{d}_pct"].to_numpy(float)) ** 2
    else:
        parts["method"] = np.nan_to_num(t["u_method_pct"].to_numpy(float)) ** 2
    var = np.column_stack(list(parts.values()))
    total = var.sum(axis=1)
    shares = np.where(total[:, None] > 0, var / np.where(total > 0, total, 1.0)[:, None], 0.0)
    for j, name in enumerate(parts):
        t[f"u2_share_{name}"] = shares[:, j]
    t["largest_part"], t["ranking"] = _ranking(list(parts), shares)
    return t


def method_settings(ctx: Mapping) -> int:
    """The degree of the truth surface: the derivation's own loose fit (``engine.fit_degree``)."""
    return int(ctx["grid"]["fit_degree"])
