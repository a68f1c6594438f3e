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
  parametric bootstrap of the method against a smooth truth
  (:func:`method_truth_engine`, :func:`method_frames`, :func:`method_summary`);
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
        this model, :func:`prediction_interval`): every u in % of D, a standard uncertainty.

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
    if u_method is not None:
        um = u_method[KEYS + ["u_method_pct", "method_bias_pct"]].copy()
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
            "pred_lo95_mpg", "pred_hi95_mpg", *[f"share_{n}" for n in PART_NAMES], "largest_part"]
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


def method_settings(ctx: Mapping) -> int:
    """The degree of the truth surface: the derivation's own loose fit (``engine.fit_degree``)."""
    return int(ctx["grid"]["fit_degree"])
