"""Transmission losses: spin loss, pump loss and gear efficiency tables.

Convention (the simulator and the docs rely on it). For positive input torque

    output_torque = (input_torque - spin_loss) x gear_efficiency x gear_ratio x final_drive_ratio

where the stand's output torque is at the half-shafts (the final drive is part
of the transaxle) and ``spin_loss`` is the whole no-load loss of the gear,
oil pump included. The pump's share (``pump_loss_Nm``, the lowest spin loss
common to all gears) is stored too; it is part of, not added to, the spin loss.

Derivation, per gear and oil temperature:

1. Spin loss (no output load) against input speed at each tested line
   pressure, then against line pressure (a straight line through the tested
   pressures, so any pressure between and beyond them has a value), on a grid
   of input speed from 0 to above the highest speed a car reaches.
2. Each loaded stand point: its torque loss; minus the spin loss at the same
   gear, oil temperature, line pressure and input speed, the rest is the gear
   loss, hence a gear efficiency.
3. Gear efficiency on a full grid of input speed and torque: a smooth loss
   model fitted to the points gives values everywhere, and the residuals at
   the points are interpolated on top so the tested points are reproduced.
   Cells outside the tested region are extrapolated and listed.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr
from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator
from scipy.spatial import QhullError

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import Event

__all__ = [
    "make_grid",
    "setpoints",
    "smooth_curve",
    "spin_loss_table",
    "pump_loss_table",
    "interp_spin_loss_Nm",
    "gear_efficiency_points",
    "fit_gear_loss_model",
    "gear_efficiency_table",
    "transmission_tables",
    "total_efficiency",
]


def make_grid(lo: float, hi: float, step: float, include=()) -> np.ndarray:
    """Uniform grid from lo to hi with the given values added.

    Parameters
    ----------
    lo, hi, step : float
        Range and spacing; ``hi`` is included (rounded up to a whole step).
    include : array_like, optional
        Values that must be nodes (tested set points, rounded to a tenth of
        ``step``), so interpolation is exact at them; uniform nodes closer than a quarter step to one of
        them are left out (``lo`` is always kept).

    Returns
    -------
    ndarray
        Sorted unique nodes.
    """
    n = int(np.ceil((hi - lo) / step - 1e-9))
    base = lo + step * np.arange(n + 1)
    inc = np.asarray(include, dtype=float)
    # a logged set point (499.6 rpm) becomes the round value it was set to (500 rpm)
    fine = step / 10.0
    inc = np.unique(np.round(inc / fine) * fine)
    if inc.size:
        # a uniform node within a quarter step of a required one would only add a sliver cell
        near = np.min(np.abs(base[:, None] - inc[None, :]), axis=1) < 0.25 * step
        near[0] = near[0] and np.any(np.isclose(inc, base[0]))
        base = base[~near]
    return np.unique(np.round(np.concatenate([base, inc]), 9))


def setpoints(values, *, rel_tol: float = 0.03, abs_tol: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Group measured values into the set points a stand held them at.

    A stand holds speed, torque, pressure or temperature at a set point but
    logs what it achieved (499.6 rpm, 24.93 Nm); points of one set point are
    grouped so they can be averaged and the set point becomes a grid node.

    Parameters
    ----------
    values : array_like
        Logged values.
    rel_tol, abs_tol : float, optional
        A sorted value starts a new group when it exceeds the group's first
        value by more than ``max(abs_tol, rel_tol * |first|)``.

    Returns
    -------
    centers : ndarray
        Mean of each group, increasing.
    labels : ndarray of int
        Group of each value.
    """
    x = np.asarray(values, float)
    order = np.argsort(x, kind="stable")
    labels = np.empty(x.size, int)
    centers = []
    start = None
    members: list[int] = []
    for i in order:
        if start is None or x[i] - start > max(abs_tol, rel_tol * abs(start)):
            if members:
                centers.append(float(np.mean(x[members])))
            start = x[i]
            members = []
        members.append(i)
        labels[i] = len(centers)
    if members:
        centers.append(float(np.mean(x[members])))
    return np.round(np.asarray(centers), 6), labels


#: grouping tolerances of the stand's set points: (relative, absolute)
SETPOINT_TOL = {"input_speed_rpm": (0.03, 20.0), "input_torque_Nm": (0.03, 2.0),
                "line_pressure_bar": (0.03, 0.3), "oil_temp_C": (0.0, 3.0)}


def _setpoints(df, col):
    rel, ab = SETPOINT_TOL[col]
    return setpoints(df[col].to_numpy(float), rel_tol=rel, abs_tol=ab)


def _snap(values, nodes, col):
    """Move values to the nearest grid node when within the set-point tolerance of ``col``."""
    rel, ab = SETPOINT_TOL[col]
    v = np.asarray(values, float)
    i = np.clip(np.searchsorted(nodes, v), 1, nodes.size - 1)
    near = np.where(np.abs(nodes[i - 1] - v) <= np.abs(nodes[i] - v), nodes[i - 1], nodes[i])
    return np.where(np.abs(near - v) <= np.maximum(ab, rel * np.abs(v)), near, v)


def smooth_curve(x, y, x_out, degree: int = 2):
    """Least-squares polynomial through noisy (x, y), continued beyond the data along its end tangents.

    Parameters
    ----------
    x, y : array_like
        Samples.
    x_out : array_like
        Where to evaluate.
    degree : int, optional
        Polynomial degree (lowered when there are fewer than degree + 2
        distinct x).

    Returns
    -------
    ndarray

    Notes
    -----
    Inside :math:`[x_{min}, x_{max}]`: :math:`\\hat y = \\sum_k c_k x^k`. Beyond: the
    tangent line at the nearer end, so a curvature fitted to the data is not
    carried into the extrapolation.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    x_out = np.asarray(x_out, float)
    deg = int(min(degree, max(np.unique(x).size - 2, 0)))
    if deg == 0:
        return np.full(x_out.shape, float(np.mean(y)))
    c = np.polyfit(x, y, deg)
    dc = np.polyder(c)
    lo, hi = x.min(), x.max()
    out = np.polyval(c, np.clip(x_out, lo, hi))
    out = np.where(x_out < lo, np.polyval(c, lo) + np.polyval(dc, lo) * (x_out - lo), out)
    return np.where(x_out > hi, np.polyval(c, hi) + np.polyval(dc, hi) * (x_out - hi), out)


def _ranges(values) -> str:
    v = np.asarray(values, float)
    return f"{v.min():g} to {v.max():g}" if v.size else "none"


def _check_finite(df, cols, file):
    for col in cols:
        x = df[col].to_numpy(dtype=float)
        bad = ~np.isfinite(x)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise KitError(file, "a finite number", column=col, line=int(df.index[i]), found=float(x[i]))


def _check_gears(df, n_gears, file):
    g = df["gear"].to_numpy()
    bad = ~np.isin(g, np.arange(1, n_gears + 1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise KitError(file, f"a gear 1..{n_gears} (transmission.gear_ratios)", column="gear",
                       line=int(df.index[i]), found=g[i])


def spin_loss_table(
    spin: pd.DataFrame,
    n_gears: int,
    speed_grid_rpm,
    pressure_grid_bar,
    *,
    speed_degree: int = 2,
    file: str = "trans_spin_loss.csv",
) -> tuple[xr.DataArray, list[Event]]:
    """Spin loss on a grid of gear, oil temperature, line pressure and input speed.

    Parameters
    ----------
    spin : DataFrame
        ``trans_spin_loss.csv``: ``gear, oil_temp_C, line_pressure_bar,
        input_speed_rpm, loss_torque_Nm``, file line as index.
    n_gears : int
        Forward gears (1..n_gears); every one needs spin tests.
    speed_grid_rpm, pressure_grid_bar : array_like
        Grid nodes [rpm], [bar].
    speed_degree : int, optional
        Degree of the least-squares polynomial in speed per tested pressure
        (:func:`smooth_curve`).
    file : str, optional
        Named in errors and events.

    Returns
    -------
    spin_loss_Nm : DataArray
        ``(gear, oil_temp_C, line_pressure_bar, input_speed_rpm)`` [Nm], >= 0.
    events : list of Event
        Extrapolated speed and pressure ranges per gear and temperature;
        cells raised to 0 Nm.

    Raises
    ------
    KitError
        Non-finite values, negative loss, unknown gear.
    PipelineError
        A gear not tested at every oil temperature of the file.

    Notes
    -----
    At each tested pressure the loss is a least-squares polynomial in speed
    (degree ``speed_degree``: the stand's scatter would otherwise pass into
    every derived gear efficiency and the road-load offsets) and continues
    beyond the tested speeds along its end tangents (spin losses grow about
    linearly with speed). At
    each speed the loss is then a least-squares straight line in pressure
    through the tested pressures (the pump's pressure work is proportional to
    pressure), which also gives it beyond them; with one tested pressure it
    is held constant in pressure.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (spin losses per gear at 5 and 10 bar, 37 and 93 °C; taken at
    the car's line pressure, between and beyond the tested pressures).
    """
    _check_finite(spin, ["oil_temp_C", "line_pressure_bar", "input_speed_rpm", "loss_torque_Nm"], file)
    _check_gears(spin, n_gears, file)
    neg = spin["loss_torque_Nm"].to_numpy() < 0
    if neg.any():
        i = int(np.flatnonzero(neg)[0])
        raise KitError(file, "spin loss >= 0 Nm (a loss)", column="loss_torque_Nm", line=int(spin.index[i]),
                       found=float(spin["loss_torque_Nm"].iloc[i]))
    speed = np.asarray(speed_grid_rpm, float)
    pres = np.asarray(pressure_grid_bar, float)
    temps, t_lab = _setpoints(spin, "oil_temp_C")
    p_sets, p_lab = _setpoints(spin, "line_pressure_bar")
    spin = spin.assign(_t=t_lab, _p=p_lab)
    out = np.empty((n_gears, temps.size, pres.size, speed.size))
    events: list[Event] = []
    for gi, g in enumerate(range(1, n_gears + 1)):
        for ti, th in enumerate(temps):
            sel = spin.loc[(spin["gear"] == g) & (spin["_t"] == ti)]
            if sel.empty:
                raise PipelineError(file, f"spin-loss tests of gear {g} at {th:g} °C (every gear at every oil "
                                          f"temperature of the file {list(temps)})")
            p_in = np.unique(sel["_p"].to_numpy())
            tested_p = np.array([sel.loc[sel["_p"] == k, "line_pressure_bar"].mean() for k in p_in])
            by_p = np.empty((tested_p.size, speed.size))
            smin, smax = np.inf, -np.inf
            for pi, pk in enumerate(p_in):
                c = sel.loc[sel["_p"] == pk].groupby("input_speed_rpm")["loss_torque_Nm"].mean()
                x = c.index.to_numpy(float)
                smin, smax = min(smin, x.min()), max(smax, x.max())
                by_p[pi] = smooth_curve(x, c.to_numpy(float), speed, speed_degree)
            if tested_p.size >= 2:
                coef = np.polyfit(tested_p, by_p, 1)  # one line per speed column
                grid = coef[0][None, :] * pres[:, None] + coef[1][None, :]
            else:
                grid = np.repeat(by_p, pres.size, axis=0)
            clipped = grid < 0
            if clipped.any():
                events.append(Event("replaced", f"spin loss gear {g}, {th:g} °C: {int(clipped.sum())} cells",
                                    "the straight-line extension went below 0 Nm; set to 0",
                                    {"line_pressure_bar": _ranges(np.broadcast_to(pres[:, None], grid.shape)[clipped]),
                                     "input_speed_rpm": _ranges(np.broadcast_to(speed[None, :], grid.shape)[clipped])}))
                grid = np.maximum(grid, 0.0)
            out[gi, ti] = grid
            ext_s = (speed < smin) | (speed > smax)
            ext_p = (pres < tested_p.min()) | (pres > tested_p.max())
            in_pressure = ("straight line in pressure beyond the tested pressures" if tested_p.size >= 2 else
                           "held constant in pressure (one tested pressure: the stand gives no pressure dependence)")
            events.append(Event(
                "extrapolated", f"spin loss gear {g}, {th:g} °C",
                f"tested {smin:g} to {smax:g} rpm at {', '.join(f'{p:g}' for p in tested_p)} bar; tangent-line "
                f"extension in speed beyond the tested speeds, {in_pressure}",
                {"tested_speed_rpm": [smin, smax], "tested_pressure_bar": tested_p,
                 "extrapolated_speed_rpm": [float(v) for v in speed[ext_s]],
                 "extrapolated_pressure_bar": [float(v) for v in pres[ext_p]]}))
    da = xr.DataArray(out, dims=("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm"),
                      coords={"gear": np.arange(1, n_gears + 1), "oil_temp_C": temps,
                              "line_pressure_bar": pres, "input_speed_rpm": speed},
                      name="spin_loss_Nm",
                      attrs={"units": "Nm", "long_name": "spin loss at the input, no output load, pump included"})
    return da, events


def pump_loss_table(spin_loss: xr.DataArray) -> xr.DataArray:
    """Pump loss: the lowest spin loss common to all gears.

    Parameters
    ----------
    spin_loss : DataArray
        ``spin_loss_Nm(gear, oil_temp_C, line_pressure_bar, input_speed_rpm)`` [Nm].

    Returns
    -------
    DataArray
        ``pump_loss_Nm(oil_temp_C, line_pressure_bar, input_speed_rpm)`` [Nm].

    Notes
    -----
    .. math:: T_{pump}(\\vartheta, p, n) = \\min_g T_{spin}(g, \\vartheta, p, n)

    so :math:`T_{pump} \\le T_{spin}` in every gear and cell.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (pump loss as the lowest spin loss common to all gears).
    """
    pump = spin_loss.min("gear")
    pump.name = "pump_loss_Nm"
    pump.attrs = {"units": "Nm", "long_name": "oil pump loss at the input (lowest spin loss of all gears); "
                                              "part of spin_loss_Nm, not additional"}
    return pump


def interp_spin_loss_Nm(spin_loss: xr.DataArray, gear, oil_temp_C, line_pressure_bar, input_speed_rpm):
    """Spin loss at arbitrary points, linear between grid nodes, clamped at the grid's edges.

    Parameters
    ----------
    spin_loss : DataArray
        ``spin_loss_Nm(gear, oil_temp_C, line_pressure_bar, input_speed_rpm)`` [Nm].
    gear : array_like of int
        Gear of each point (must be on the grid).
    oil_temp_C, line_pressure_bar, input_speed_rpm : array_like
        [°C], [bar], [rpm].

    Returns
    -------
    ndarray
        Spin loss [Nm].

    Notes
    -----
    Multilinear interpolation in (oil temperature, pressure, speed) within
    the gear's slice; values beyond the grid take the edge value.
    """
    g, th, p, n = np.broadcast_arrays(np.asarray(gear), np.asarray(oil_temp_C, float),
                                      np.asarray(line_pressure_bar, float), np.asarray(input_speed_rpm, float))
    out = np.empty(g.shape, float)
    coords = [spin_loss[c].to_numpy() for c in ("oil_temp_C", "line_pressure_bar", "input_speed_rpm")]
    from scipy.interpolate import RegularGridInterpolator

    for gv in np.unique(g):
        m = g == gv
        vals = spin_loss.sel(gear=int(gv)).to_numpy()
        pts = [np.clip(x[m], c.min(), c.max()) for x, c in zip((th, p, n), coords)]
        axes = [c for c in coords]
        if axes[0].size == 1:  # one oil temperature: interpolate the other two axes
            f = RegularGridInterpolator(axes[1:], vals[0])
            out[m] = f(np.column_stack(pts[1:]))
        else:
            f = RegularGridInterpolator(axes, vals)
            out[m] = f(np.column_stack(pts))
    return out


def gear_efficiency_points(eff: pd.DataFrame, spin_loss: xr.DataArray, gear_ratios, final_drive_ratio: float,
                           *, file: str = "trans_efficiency.csv") -> tuple[pd.DataFrame, list[Event]]:
    """Gear efficiency of each loaded stand point, spin loss removed.

    Parameters
    ----------
    eff : DataFrame
        ``trans_efficiency.csv`` (file line as index).
    spin_loss : DataArray
        From :func:`spin_loss_table`.
    gear_ratios : sequence of float
        Ratio of each gear, 1st first [-].
    final_drive_ratio : float
        [-].
    file : str, optional
        Named in errors and events.

    Returns
    -------
    points : DataFrame
        Per stand point: ``gear, oil_temp_C, line_pressure_bar,
        input_speed_rpm, input_torque_Nm, total_efficiency, spin_loss_Nm,
        gear_loss_Nm, gear_efficiency`` (file line as index).
    events : list of Event
        Points dropped because the input torque does not exceed the spin
        loss (no gear efficiency is defined).

    Raises
    ------
    KitError
        Bad values, or an oil temperature outside the spin tests'.

    Notes
    -----
    With :math:`R = i_g i_{fd}`, total efficiency
    :math:`\\eta = T_{out} n_{out} / (T_{in} n_{in})`, total torque loss
    :math:`T_{in} - T_{out}/R`, and

    .. math::
        T_{gear} = (T_{in} - T_{spin}) - T_{out}/R, \\qquad
        \\eta_g = \\frac{T_{out}}{R\\,(T_{in} - T_{spin})}

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (total efficiency to torque loss, minus spin loss, to gear
    efficiency).
    """
    cols = ["oil_temp_C", "line_pressure_bar", "input_speed_rpm", "input_torque_Nm", "output_speed_rpm",
            "output_torque_Nm"]
    _check_finite(eff, cols, file)
    n_gears = spin_loss.sizes["gear"]
    _check_gears(eff, n_gears, file)
    temps = spin_loss["oil_temp_C"].to_numpy()
    th = eff["oil_temp_C"].to_numpy(float)
    bad = (th < temps.min() - 1e-9) | (th > temps.max() + 1e-9)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise KitError(file, f"an oil temperature within the spin-loss tests ({_ranges(temps)} °C)",
                       column="oil_temp_C", line=int(eff.index[i]), found=float(th[i]))
    t_in = eff["input_torque_Nm"].to_numpy(float)
    bad = t_in <= 0
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise KitError(file, "input torque > 0 Nm (drive tests)", column="input_torque_Nm",
                       line=int(eff.index[i]), found=float(t_in[i]))
    gear = eff["gear"].to_numpy().astype(int)
    ratio = np.asarray(gear_ratios, float)[gear - 1] * float(final_drive_ratio)
    t_out = eff["output_torque_Nm"].to_numpy(float)
    n_in = eff["input_speed_rpm"].to_numpy(float)
    total = t_out * eff["output_speed_rpm"].to_numpy(float) / (t_in * n_in)
    spin = interp_spin_loss_Nm(spin_loss, gear, th, eff["line_pressure_bar"].to_numpy(float), n_in)
    net = t_in - spin
    gear_loss = net - t_out / ratio
    with np.errstate(divide="ignore", invalid="ignore"):
        eta_g = t_out / (ratio * net)
    pts = pd.DataFrame({"gear": gear, "oil_temp_C": th, "line_pressure_bar": eff["line_pressure_bar"].to_numpy(float),
                        "input_speed_rpm": n_in, "input_torque_Nm": t_in, "total_efficiency": total,
                        "spin_loss_Nm": spin, "gear_loss_Nm": gear_loss, "gear_efficiency": eta_g},
                       index=eff.index)
    events = []
    drop = ~(net > 0) | ~np.isfinite(eta_g) | (eta_g <= 0)
    if drop.any():
        events.append(Event("dropped", f"{file} lines {', '.join(str(int(x)) for x in eff.index[drop])}",
                            "input torque not above the spin loss at its speed and pressure: no gear efficiency",
                            {"input_torque_Nm": t_in[drop], "spin_loss_Nm": spin[drop]}))
    return pts.loc[~drop], events


def fit_gear_loss_model(speed_rpm, torque_Nm, loss_Nm):
    """Least-squares gear-loss surface, bilinear in speed and torque.

    Parameters
    ----------
    speed_rpm, torque_Nm : array_like
        Input speed [rpm] and torque [Nm] of the points.
    loss_Nm : array_like
        Gear loss referred to the input torque, :math:`T_{in}(1 - \\eta_g)` [Nm].

    Returns
    -------
    callable
        ``f(speed_rpm, torque_Nm) -> loss_Nm``.

    Notes
    -----
    .. math:: L = c_0 + c_1 T + c_2 n + c_3 n T

    (constant drag, a mesh loss proportional to torque, and their growth with
    speed). Terms in an axis with a single tested value are left out.
    """
    n = np.asarray(speed_rpm, float) / 1000.0
    t = np.asarray(torque_Nm, float) / 100.0
    y = np.asarray(loss_Nm, float)
    use_n = np.unique(n).size > 1
    use_t = np.unique(t).size > 1

    def basis(n_, t_):
        cols = [np.ones_like(n_)]
        if use_t:
            cols.append(t_)
        if use_n:
            cols.append(n_)
        if use_n and use_t:
            cols.append(n_ * t_)
        return np.column_stack(cols)

    coef, *_ = np.linalg.lstsq(basis(n, t), y, rcond=None)

    def f(speed, torque):
        s = np.asarray(speed, float) / 1000.0
        q = np.asarray(torque, float) / 100.0
        shape = np.broadcast_shapes(s.shape, q.shape)
        s, q = np.broadcast_to(s, shape).ravel(), np.broadcast_to(q, shape).ravel()
        return (basis(s, q) @ coef).reshape(shape)

    f.coefficients = coef  # type: ignore[attr-defined]
    return f


def _regions(mask, speed, torque) -> list[dict]:
    """Merge extrapolated cells of a (speed, torque) mask into rectangles: runs of torque per
    speed, joined over consecutive speeds with the same run."""
    runs_by_speed = []
    for i in range(mask.shape[0]):
        runs = []
        j = 0
        while j < mask.shape[1]:
            if mask[i, j]:
                k = j
                while k + 1 < mask.shape[1] and mask[i, k + 1]:
                    k += 1
                runs.append((j, k))
                j = k + 1
            else:
                j += 1
        runs_by_speed.append(runs)
    regions = []
    open_: dict[tuple, int] = {}
    for i, runs in enumerate(runs_by_speed + [[]]):
        for r in list(open_):
            if r not in runs:
                regions.append({"input_speed_rpm": [float(speed[open_[r]]), float(speed[i - 1])],
                                "input_torque_Nm": [float(torque[r[0]]), float(torque[r[1]])]})
                del open_[r]
        for r in runs:
            open_.setdefault(r, i)
    return sorted(regions, key=lambda d: (d["input_speed_rpm"][0], d["input_torque_Nm"][0]))


def gear_efficiency_table(points: pd.DataFrame, n_gears: int, temps, speed_grid_rpm, torque_grid_Nm, *,
                          efficiency_floor: float = 0.5, file: str = "trans_efficiency.csv"
                          ) -> tuple[xr.DataArray, xr.DataArray, list[Event]]:
    """Gear efficiency on the full grid of gear, oil temperature, input speed and torque.

    Parameters
    ----------
    points : DataFrame
        From :func:`gear_efficiency_points`.
    n_gears : int
        Forward gears; each needs points at each temperature.
    temps : array_like
        Oil temperatures of the grid [°C].
    speed_grid_rpm, torque_grid_Nm : array_like
        Grid nodes [rpm], [Nm].
    efficiency_floor : float, optional
        Lowest efficiency an extrapolated cell may take [-]; the result stays
        in [floor, 1], inside (0, 1].
    file : str, optional
        Named in errors and events.

    Returns
    -------
    gear_efficiency : DataArray
        ``(gear, oil_temp_C, input_speed_rpm, input_torque_Nm)`` [-].
    extrapolated : DataArray of int8
        1 where a cell lies outside the tested points' convex hull.
    events : list of Event
        Per gear and temperature: the extrapolated regions, and cells clipped
        to [floor, 1].

    Raises
    ------
    PipelineError
        A gear without points at some oil temperature.

    Notes
    -----
    Points at the same gear, temperature, speed and torque (the 5 and 10 bar
    tests) are averaged. The loss referred to the input torque,
    :math:`L = T_{in}(1 - \\eta_g)`, is fitted by :func:`fit_gear_loss_model`
    and gives the model efficiency :math:`\\eta_m = 1 - L(n, T)/T`, taken at
    the lowest tested torque and speed for cells below them (a loss model is
    not trusted towards zero torque, where :math:`L/T` diverges). The
    residuals :math:`\\eta_i - \\eta_m` at the points are interpolated
    linearly inside their convex hull (Delaunay) and carried from the nearest
    point outside it, so the table reproduces the tested points and joins
    the model continuously.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (gear efficiency tables extrapolated to the full speed and
    torque range; 1st gear tested only up to 150 Nm).
    """
    speed = np.asarray(speed_grid_rpm, float)
    torque = np.asarray(torque_grid_Nm, float)
    temps = np.asarray(temps, float)
    out = np.empty((n_gears, temps.size, speed.size, torque.size))
    ext = np.zeros(out.shape, np.int8)
    events: list[Event] = []
    S, T = np.meshgrid(speed, torque, indexing="ij")
    for gi, g in enumerate(range(1, n_gears + 1)):
        for ti, th in enumerate(temps):
            same_temp = np.abs(points["oil_temp_C"] - th) <= SETPOINT_TOL["oil_temp_C"][1]
            sel = points.loc[(points["gear"] == g) & same_temp]
            if sel.empty:
                raise PipelineError(file, f"efficiency tests of gear {g} at {th:g} °C (each gear at each oil "
                                          "temperature of the spin-loss tests)")
            # the 5 and 10 bar tests of one set point give one gear efficiency
            _, n_lab = _setpoints(sel, "input_speed_rpm")
            _, t_lab = _setpoints(sel, "input_torque_Nm")
            avg = sel.assign(_n=n_lab, _t=t_lab).groupby(["_n", "_t"], sort=True)[
                ["input_speed_rpm", "input_torque_Nm", "gear_efficiency"]].mean()
            # each set point sits on its grid node (the logged values scatter around it), so the
            # table reproduces it at the node and the tested region's edge runs along grid lines
            n_p = _snap(avg["input_speed_rpm"].to_numpy(float), speed, "input_speed_rpm")
            t_p = _snap(avg["input_torque_Nm"].to_numpy(float), torque, "input_torque_Nm")
            e_p = avg["gear_efficiency"].to_numpy(float)
            model = fit_gear_loss_model(n_p, t_p, t_p * (1.0 - e_p))
            n_lo, t_lo = n_p.min(), t_p.min()

            def eta_model(s, q):
                s = np.maximum(s, n_lo)
                q = np.maximum(q, t_lo)
                return 1.0 - model(s, q) / q

            resid = e_p - eta_model(n_p, t_p)
            # scale axes alike so the triangulation and "nearest" do not favour one unit
            sn, st = max(np.ptp(n_p), 1.0), max(np.ptp(t_p), 1.0)
            xy = np.column_stack([n_p / sn, t_p / st])
            q = np.column_stack([S.ravel() / sn, T.ravel() / st])
            try:
                inside = LinearNDInterpolator(xy, resid)(q)
            except (QhullError, ValueError):
                inside = np.full(q.shape[0], np.nan)  # points on a line: no hull
                on = np.isin(S.ravel(), n_p) & np.isin(T.ravel(), t_p)
                inside[on] = NearestNDInterpolator(xy, resid)(q[on])
            outside = ~np.isfinite(inside)
            r = np.where(outside, NearestNDInterpolator(xy, resid)(q), inside).reshape(S.shape)
            eta = eta_model(S, T) + r
            outside = outside.reshape(S.shape)
            clipped = (eta < efficiency_floor) | (eta > 1.0)
            if clipped.any():
                events.append(Event(
                    "replaced", f"gear efficiency gear {g}, {th:g} °C: {int(clipped.sum())} cells",
                    f"outside [{efficiency_floor:g}, 1]; clipped",
                    {"regions": _regions(clipped, speed, torque)}))
            out[gi, ti] = np.clip(eta, efficiency_floor, 1.0)
            ext[gi, ti] = outside
            if outside.any():
                events.append(Event(
                    "extrapolated", f"gear efficiency gear {g}, {th:g} °C: {int(outside.sum())} of {outside.size} "
                                    "cells outside the tested points",
                    f"tested {n_lo:g} to {n_p.max():g} rpm, {t_lo:g} to {t_p.max():g} Nm; bilinear gear-loss "
                    "model (held below the lowest tested speed and torque) plus the nearest point's residual",
                    {"loss_model_coefficients": model.coefficients, "regions": _regions(outside, speed, torque)}))
    da = xr.DataArray(out, dims=("gear", "oil_temp_C", "input_speed_rpm", "input_torque_Nm"),
                      coords={"gear": np.arange(1, n_gears + 1), "oil_temp_C": temps, "input_speed_rpm": speed,
                              "input_torque_Nm": torque},
                      name="gear_efficiency",
                      attrs={"units": "1", "long_name": "gear efficiency after spin loss: output = (input - "
                                                        "spin_loss) x gear_efficiency x ratio x final drive"})
    flag = xr.DataArray(ext, dims=da.dims, coords=da.coords, name="gear_efficiency_extrapolated",
                        attrs={"units": "1", "long_name": "1 where gear_efficiency is extrapolated beyond the "
                                                          "tested points"})
    return da, flag, events


def transmission_tables(
    eff: pd.DataFrame,
    spin: pd.DataFrame,
    gear_ratios,
    final_drive_ratio: float,
    *,
    speed_max_rpm: float,
    speed_step_rpm: float,
    torque_max_Nm: float | None,
    torque_step_Nm: float,
    pressure_step_bar: float,
    efficiency_floor: float,
    spin_speed_degree: int,
    pressure_range_bar=None,
    eff_file: str = "trans_efficiency.csv",
    spin_file: str = "trans_spin_loss.csv",
) -> tuple[xr.Dataset, pd.DataFrame, list[Event]]:
    """The whole ``transmission.nc`` from the stand's loaded and no-load tests.

    Parameters
    ----------
    eff, spin : DataFrame
        ``trans_efficiency.csv`` and ``trans_spin_loss.csv`` (file line as index).
    gear_ratios : sequence of float
        [-], 1st first; the number of gears is its length.
    final_drive_ratio : float
        [-].
    speed_max_rpm : float
        The speed grid runs from 0 to the larger of this and the highest
        tested speed [rpm].
    speed_step_rpm : float
        [rpm]; tested speeds are added as nodes.
    torque_max_Nm : float or None
        The torque grid runs from 0 to the larger of this and the highest
        tested torque; None: twice the highest tested torque (a converter
        multiplies engine torque at launch) [Nm].
    torque_step_Nm : float
        [Nm]; tested torques are added as nodes.
    pressure_range_bar : (float, float), optional
        Line pressures the car uses (from its log) [bar]; the grid covers
        these and the tested pressures.
    pressure_step_bar : float
        [bar]; tested pressures are added as nodes.
    efficiency_floor : float
        See :func:`gear_efficiency_table`.
    spin_speed_degree : int
        See :func:`spin_loss_table`.

    Returns
    -------
    ds : xarray.Dataset
        ``gear_efficiency``, ``spin_loss_Nm``, ``pump_loss_Nm``,
        ``gear_efficiency_extrapolated``, coordinate ``gear_ratio(gear)``;
        attribute ``final_drive_ratio``.
    points : DataFrame
        The stand points with their spin loss and gear efficiency.
    events : list of Event

    Notes
    -----
    See the module docstring for the convention and the derivation.
    """
    n_gears = len(gear_ratios)
    s_max = max(float(speed_max_rpm), float(eff["input_speed_rpm"].max()), float(spin["input_speed_rpm"].max()))
    both = pd.concat([eff[["input_speed_rpm", "line_pressure_bar"]], spin[["input_speed_rpm", "line_pressure_bar"]]])
    speeds = make_grid(0.0, s_max, speed_step_rpm, _setpoints(both, "input_speed_rpm")[0])
    t_test = eff["input_torque_Nm"].to_numpy(float)
    t_max = 2.0 * t_test.max() if torque_max_Nm is None else max(float(torque_max_Nm), t_test.max())
    t_sets = _setpoints(eff, "input_torque_Nm")[0]
    torques = make_grid(0.0, t_max, torque_step_Nm, t_sets[t_sets > 0])
    p_test = _setpoints(both, "line_pressure_bar")[0]
    p_lo, p_hi = p_test.min(), p_test.max()
    if pressure_range_bar is not None:
        p_lo, p_hi = min(p_lo, float(pressure_range_bar[0])), max(p_hi, float(pressure_range_bar[1]))
    p_lo = np.floor(p_lo / pressure_step_bar) * pressure_step_bar
    pressures = make_grid(max(p_lo, 0.0), p_hi, pressure_step_bar, p_test)
    spin_da, events = spin_loss_table(spin, n_gears, speeds, pressures, speed_degree=spin_speed_degree,
                                      file=spin_file)
    points, ev = gear_efficiency_points(eff, spin_da, gear_ratios, final_drive_ratio, file=eff_file)
    events += ev
    eta, flag, ev = gear_efficiency_table(points, n_gears, spin_da["oil_temp_C"].to_numpy(), speeds, torques,
                                          efficiency_floor=efficiency_floor, file=eff_file)
    events += ev
    pump = pump_loss_table(spin_da)
    ds = xr.Dataset({"gear_efficiency": eta, "spin_loss_Nm": spin_da, "pump_loss_Nm": pump,
                     "gear_efficiency_extrapolated": flag})
    ds = ds.assign_coords(gear_ratio=("gear", np.asarray(gear_ratios, float), {"units": "1",
                                                                              "long_name": "gear ratio"}))
    for c, (u, ln) in {"gear": ("1", "forward gear, 1 = first"), "oil_temp_C": ("degC", "oil temperature"),
                       "input_speed_rpm": ("rpm", "transmission input speed"),
                       "input_torque_Nm": ("Nm", "transmission input torque"),
                       "line_pressure_bar": ("bar", "line pressure")}.items():
        ds[c].attrs = {"units": u, "long_name": ln}
    ds.attrs = {"final_drive_ratio": float(final_drive_ratio),
                "convention": "for input torque > 0: output_torque = (input_torque - spin_loss_Nm) * "
                              "gear_efficiency * gear_ratio * final_drive_ratio; output at the half-shafts; "
                              "pump_loss_Nm is part of spin_loss_Nm"}
    return ds, points, events


def total_efficiency(ds: xr.Dataset, gear, oil_temp_C, line_pressure_bar, input_speed_rpm, input_torque_Nm):
    """Total efficiency rebuilt from the tables (output power / input power).

    Parameters
    ----------
    ds : Dataset
        ``transmission.nc``.
    gear : array_like of int
    oil_temp_C, line_pressure_bar, input_speed_rpm, input_torque_Nm : array_like
        [°C], [bar], [rpm], [Nm] (> 0).

    Returns
    -------
    ndarray
        [-]

    Notes
    -----
    .. math:: \\eta = \\frac{T_{in} - T_{spin}}{T_{in}}\\,\\eta_g(n, T_{in})

    with both tables interpolated multilinearly.
    """
    from scipy.interpolate import RegularGridInterpolator

    g, th, p, n, t = np.broadcast_arrays(np.asarray(gear), *(np.asarray(x, float) for x in
                                                             (oil_temp_C, line_pressure_bar, input_speed_rpm,
                                                              input_torque_Nm)))
    spin = interp_spin_loss_Nm(ds["spin_loss_Nm"], g, th, p, n)
    eta = np.empty(g.shape)
    ax = [ds[c].to_numpy() for c in ("oil_temp_C", "input_speed_rpm", "input_torque_Nm")]
    for gv in np.unique(g):
        m = g == gv
        vals = ds["gear_efficiency"].sel(gear=int(gv)).to_numpy()
        pts = [np.clip(x[m], a.min(), a.max()) for x, a in zip((th, n, t), ax)]
        if ax[0].size == 1:
            eta[m] = RegularGridInterpolator(ax[1:], vals[0])(np.column_stack(pts[1:]))
        else:
            eta[m] = RegularGridInterpolator(ax, vals)(np.column_stack(pts))
    return (t - spin) / t * eta
