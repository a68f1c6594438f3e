"""Road load: dyno-set coefficients from a coastdown in drive.

The target road-load coefficients (A, B, C) describe the whole car coasting,
driveline drag included. The simulator models the transmission's spin losses
itself, so using the targets as they are would count that drag twice. A
coastdown on the chassis dyno with the selector in drive, compared with the
model's own coastdown (targets plus the modelled spin losses at the wheels),
gives offsets on A and B; the simulator's coefficients are the targets minus
the offsets ("dyno-set" coefficients). C is left as it is.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np
import pandas as pd

from pipeline.errors import KitError, PipelineError
from pipeline.provenance import Event
from pipeline.units import LB_TO_KG, MPH_TO_MPS, RADPS_TO_RPM

__all__ = [
    "road_load_force_N",
    "input_speed_rpm",
    "wheel_spin_force_N",
    "simulate_coastdown",
    "split_runs",
    "fit_coastdown_offsets",
    "road_load_part",
    "coast_spin_force",
]

SpinForce = Callable[[np.ndarray, np.ndarray], np.ndarray]


def road_load_force_N(speed_mps, a_N: float, b_N_per_mps: float, c_N_per_mps2: float):
    """Road-load force of the coefficient form.

    Parameters
    ----------
    speed_mps : array_like
        Vehicle speed [m/s].
    a_N, b_N_per_mps, c_N_per_mps2 : float
        Coefficients [N], [N/(m/s)], [N/(m/s)²].

    Returns
    -------
    ndarray
        Force opposing motion [N].

    Notes
    -----
    .. math:: F = A + B v + C v^2
    """
    v = np.asarray(speed_mps, dtype=float)
    return a_N + b_N_per_mps * v + c_N_per_mps2 * v**2


def input_speed_rpm(speed_mps, gear, gear_ratios, final_drive_ratio: float, rolling_radius_m: float):
    """Transmission input (turbine) speed with the wheels driving it in gear [rpm].

    Notes
    -----
    .. math:: n_{in} = \\frac{v}{r}\\, i_g\\, i_{fd}\\, \\frac{60}{2\\pi}
    """
    ratio = np.asarray(gear_ratios, float)[np.asarray(gear, int) - 1] * final_drive_ratio
    return np.asarray(speed_mps, float) / rolling_radius_m * ratio * RADPS_TO_RPM


def wheel_spin_force_N(speed_mps, gear, spin_loss_Nm: Callable, gear_ratios, final_drive_ratio: float,
                       rolling_radius_m: float):
    """Transmission spin loss seen as a force at the tire.

    Parameters
    ----------
    speed_mps : array_like
        Vehicle speed [m/s].
    gear : array_like of int
        Engaged gear, 1-based.
    spin_loss_Nm : callable
        ``f(gear, input_speed_rpm) -> spin loss at the input [Nm]`` (at the
        oil temperature and line pressure of the coastdown).
    gear_ratios : sequence of float
        [-], 1st first.
    final_drive_ratio : float
        [-].
    rolling_radius_m : float
        [m].

    Returns
    -------
    ndarray
        Force opposing motion [N].

    Notes
    -----
    .. math:: F_{spin} = T_{spin}(g, n_{in})\\, i_g\\, i_{fd} / r
    """
    g = np.asarray(gear, int)
    ratio = np.asarray(gear_ratios, float)[g - 1] * final_drive_ratio
    n_in = input_speed_rpm(speed_mps, g, gear_ratios, final_drive_ratio, rolling_radius_m)
    return np.asarray(spin_loss_Nm(g, n_in), float) * ratio / rolling_radius_m


def simulate_coastdown(time_s, speed0_mps: float, mass_kg: float, a_N: float, b_N_per_mps: float,
                       c_N_per_mps2: float, *, gear=None, spin_force_N: SpinForce | None = None,
                       max_step_s: float = 0.05):
    """Coastdown speed at given times, RK4, with the gear held between samples.

    Parameters
    ----------
    time_s : array_like
        Increasing sample times [s]; the first is the start.
    speed0_mps : float
        Speed at the first sample [m/s].
    mass_kg : float
        Effective mass (inertia weight with rotating inertia) [kg].
    a_N, b_N_per_mps, c_N_per_mps2 : float
        Road-load coefficients [N], [N/(m/s)], [N/(m/s)²].
    gear : array_like of int, optional
        Gear at each sample, held until the next (needed with spin force).
    spin_force_N : callable, optional
        ``f(speed_mps, gear) -> N``, added to the road load.
    max_step_s : float, optional
        Largest integration step [s].

    Returns
    -------
    ndarray
        Speed [m/s] at each sample time, floored at 0 (the car stops).

    Notes
    -----
    .. math:: m_{eff}\\,\\frac{dv}{dt} = -\\left[A + B v + C v^2 + F_{spin}(v, g)\\right]

    With only A the solution is :math:`v = v_0 - A t / m_{eff}`.
    """
    t = np.asarray(time_s, float)
    g = np.ones(t.size, int) if gear is None else np.asarray(gear, int)

    def accel(v, gi):
        f = a_N + b_N_per_mps * v + c_N_per_mps2 * v * v
        if spin_force_N is not None:
            f += float(spin_force_N(np.array([v]), np.array([gi]))[0])
        return -f / mass_kg

    out = np.empty(t.size)
    v = float(speed0_mps)
    out[0] = v
    for i in range(1, t.size):
        dt_total = t[i] - t[i - 1]
        n = max(1, int(math.ceil(dt_total / max_step_s - 1e-9)))
        h = dt_total / n
        gi = int(g[i - 1])
        for _ in range(n):
            if v <= 0.0:
                v = 0.0
                break
            k1 = accel(v, gi)
            k2 = accel(v + 0.5 * h * k1, gi)
            k3 = accel(v + 0.5 * h * k2, gi)
            k4 = accel(v + h * k3, gi)
            v += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i] = max(v, 0.0)
    return out


def split_runs(time_s, run=None) -> list[np.ndarray]:
    """Index arrays of the separate runs in a coastdown: where the run number changes, or time restarts."""
    t = np.asarray(time_s, float)
    new = np.diff(t) <= 0
    if run is not None:
        r = np.asarray(run)
        new |= r[1:] != r[:-1]
    cuts = np.flatnonzero(new) + 1
    return [r for r in np.split(np.arange(t.size), cuts) if r.size]


def fit_coastdown_offsets(time_s, speed_mps, gear, mass_kg: float, target, spin_force_N: SpinForce, *,
                          run=None, file: str = "coastdown_drive.csv") -> dict:
    """Offsets on A and B that make the model's coastdown match a measured one.

    Parameters
    ----------
    time_s, speed_mps : array_like
        Measured coastdown [s], [m/s]; several runs may follow one another
        (time restarting marks a new run).
    gear : array_like of int
        Logged gear at each sample.
    mass_kg : float
        Effective mass of the dyno setting [kg].
    target : (float, float, float)
        Target A [N], B [N/(m/s)], C [N/(m/s)²].
    spin_force_N : callable
        ``f(speed_mps, gear) -> N``, the model's driveline drag at the tire.
    run : array_like, optional
        Run number of each sample (several coastdowns in one file).
    file : str, optional
        Named in errors.

    Returns
    -------
    dict
        ``offset_A_N``, ``offset_B_N_per_mps``, ``start_speed_mps`` (fitted,
        per segment), ``rms_residual_mps`` (speed residual), ``n_samples``,
        ``n_segments``, ``speed_range_mps``.

    Raises
    ------
    PipelineError
        Fewer samples than unknowns, or a speed range too narrow to separate
        A from B.

    Notes
    -----
    The model with offsets is
    :math:`m\\,\\dot v = -[(A - \\Delta A) + (B - \\Delta B) v + C v^2 + F_{spin}(v, g)]`.
    Integrated from a run's start :math:`t_0` to each sample :math:`t_j`:

    .. math::
        v_j = v_0 - \\frac{1}{m}\\int_{t_0}^{t_j} (A + B v + C v^2 + F_{spin})\\,dt
        + \\frac{\\Delta A}{m}(t_j - t_0) + \\frac{\\Delta B}{m} \\int_{t_0}^{t_j} v\\,dt

    With the integrals taken over the measured speed and gear (cumulative
    trapezoidal rule) this is linear in the unknowns :math:`v_0` (one per
    run), :math:`\\Delta A` and :math:`\\Delta B`, which least squares over
    every sample gives: the model's coastdown is fitted to the measured speed
    trace itself, so no noisy derivative of speed is needed and the speed
    noise averages out over all samples. A run is cut at each logged gear
    change and each stretch in one gear gets its own :math:`v_0`: the
    instant of a shift between two samples is unknown, and integrating the
    drag's jump across it would bias the offsets. The measured coast force is thereby
    compared with the model's own coast force over the whole speed range.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (coastdown in drive against the model's coastdown; 2.50 N off
    A and 0.750 N/(m/s) off B for that car).
    """
    t = np.asarray(time_s, float)
    v = np.asarray(speed_mps, float)
    g = np.asarray(gear, int)
    a, b, c = (float(x) for x in target)
    used = np.zeros(t.size, bool)
    f_model = road_load_force_N(v, a, b, c) + np.asarray(spin_force_N(v, g), float)
    # a shift between two samples happens at an unknown instant, so the drag's jump cannot be
    # integrated across it: each stretch in one gear starts its own integration (own start speed)
    runs = [seg for run_idx in split_runs(t, run)
            for seg in np.split(run_idx, np.flatnonzero(np.diff(g[run_idx]) != 0) + 1) if seg.size > 1]
    if not runs:
        raise PipelineError(file, "a coastdown with at least two samples in one gear")
    cols = len(runs) + 2
    x = np.zeros((t.size, cols))
    y = np.empty(t.size)
    for k, run in enumerate(runs):
        tr, vr, fr = t[run], v[run], f_model[run]
        dt = np.diff(tr)
        int_f = np.concatenate([[0.0], np.cumsum(0.5 * (fr[1:] + fr[:-1]) * dt)])
        int_v = np.concatenate([[0.0], np.cumsum(0.5 * (vr[1:] + vr[:-1]) * dt)])
        used[run] = True
        x[run, k] = 1.0
        x[run, -2] = (tr - tr[0]) / mass_kg
        x[run, -1] = int_v / mass_kg
        y[run] = vr + int_f / mass_kg
    x, y = x[used], y[used]
    if y.size < cols + 1:
        raise PipelineError(file, f"a coastdown of more than {cols} samples, found {y.size}")
    if np.ptp(v) < 1.0:
        raise PipelineError(file, "a coastdown over a speed range of at least 1 m/s to separate A from B")
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    resid = y - x @ coef
    return {"offset_A_N": float(coef[-2]), "offset_B_N_per_mps": float(coef[-1]),
            "start_speed_mps": [float(c0) for c0 in coef[:-2]],
            "rms_residual_mps": float(np.sqrt(np.mean(resid**2))), "n_samples": int(y.size),
            "n_segments": len(runs), "speed_range_mps": [float(v.min()), float(v.max())]}


def road_load_part(coast: pd.DataFrame, test_weights: Mapping[str, tuple[float, tuple[float, float, float]]],
                   spin_force_N: SpinForce, *, mass_factor: float,
                   file: str = "coastdown_drive.csv") -> tuple[dict, dict, list[Event]]:
    """The ``road_load`` key of ``vehicle.json`` for every test weight of a kit.

    Parameters
    ----------
    coast : DataFrame
        ``coastdown_drive.csv``: ``time_s, vehicle_speed_mph, gear,
        test_weight``, optional ``run`` (file line as index).
    test_weights : mapping
        Name -> ``(etw_lb, (A_N, B_N_per_mps, C_N_per_mps2))`` of every test
        weight of the kit.
    spin_force_N : callable
        ``f(speed_mps, gear) -> N`` (:func:`wheel_spin_force_N` at the
        coastdown's oil temperature and line pressure).
    mass_factor : float
        Effective mass per inertia weight (rotating inertia) [-].
    file : str, optional
        Named in errors and events.

    Returns
    -------
    part : dict
        ``{"road_load": {name: {etw_lb, target_N, offset_N, adjusted_N}}}``,
        lists ``[A, B, C]`` in N, N/(m/s), N/(m/s)²; ``offset_N`` is
        ``[dA, dB, 0]`` and ``adjusted_N = target_N - offset_N``.
    fits : dict
        Per coasted test weight, the result of :func:`fit_coastdown_offsets`.
    events : list of Event
        Test weights without their own coastdown (they take the mean offsets
        of those with one).

    Raises
    ------
    KitError
        A coastdown naming a test weight the kit does not have, or bad values.
    PipelineError
        No coastdown at all.
    """
    for col in ("time_s", "vehicle_speed_mph"):
        xx = coast[col].to_numpy(dtype=float)
        bad = ~np.isfinite(xx) | ((xx < 0) if col == "vehicle_speed_mph" else False)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise KitError(file, "a finite number (speed >= 0)", column=col, line=int(coast.index[i]),
                           found=float(xx[i]))
    names = coast["test_weight"].astype(str)
    unknown = ~names.isin(list(test_weights))
    if unknown.any():
        ln = int(coast.index[np.flatnonzero(unknown.to_numpy())[0]])
        raise KitError(file, f"a test weight of vehicle.yaml ({', '.join(test_weights)})", column="test_weight",
                       line=ln, found=coast.loc[ln, "test_weight"])
    if coast.empty:
        raise PipelineError(file, "a coastdown in drive to derive the road-load offsets")
    fits = {}
    for name in sorted(names.unique()):
        sel = coast.loc[names == name]
        if "run" in sel.columns:
            sel = sel.sort_values(["run", "time_s"], kind="stable")
        etw_lb, target = test_weights[name]
        mass = etw_lb * LB_TO_KG * mass_factor
        fit = fit_coastdown_offsets(sel["time_s"].to_numpy(float),
                                    sel["vehicle_speed_mph"].to_numpy(float) * MPH_TO_MPS,
                                    sel["gear"].to_numpy(int), mass, target, spin_force_N,
                                    run=sel["run"].to_numpy() if "run" in sel.columns else None,
                                    file=file)
        fit["mass_kg"] = mass
        fits[name] = fit
    mean_off = (float(np.mean([f["offset_A_N"] for f in fits.values()])),
                float(np.mean([f["offset_B_N_per_mps"] for f in fits.values()])))
    events = []
    out = {}
    for name, (etw_lb, target) in test_weights.items():
        if name in fits:
            off = (fits[name]["offset_A_N"], fits[name]["offset_B_N_per_mps"])
        else:
            off = mean_off
            events.append(Event("estimated", f"road-load offsets of test weight {name!r}",
                                f"no coastdown of its own in {file}: the offsets of {', '.join(sorted(fits))}",
                                {"offset_A_N": off[0], "offset_B_N_per_mps": off[1]}))
        a, b, c = (float(x) for x in target)
        out[name] = {"etw_lb": float(etw_lb), "target_N": [a, b, c], "offset_N": [off[0], off[1], 0.0],
                     "adjusted_N": [a - off[0], b - off[1], c]}
    return {"road_load": out}, fits, events


def coast_spin_force(transmission, line_pressure: Mapping, gear_ratios, final_drive_ratio: float,
                     rolling_radius_m: float, *, oil_temp_C: float,
                     engine_torque_Nm: float | Callable | None = None) -> tuple[SpinForce, dict]:
    """The model's driveline drag at the tire during a coastdown in drive.

    Parameters
    ----------
    transmission : xarray.Dataset
        ``transmission.nc`` (``spin_loss_Nm``).
    line_pressure : mapping
        The ``line_pressure`` entry of ``vehicle.json``.
    gear_ratios : sequence of float
        [-].
    final_drive_ratio : float
        [-].
    rolling_radius_m : float
        [m].
    oil_temp_C : float
        Oil temperature of the coastdown (warm car) [°C].
    engine_torque_Nm : float or callable, optional
        The coasting (negative) engine torque that sets the line pressure
        [Nm]: a number, or a function of engine speed [rpm] (the engine's
        motoring curve: fuel cut, converter clutch locked, so engine speed is
        the input speed). Default: the lowest torque of each gear's curve.

    Returns
    -------
    spin_force_N : callable
        ``f(speed_mps, gear) -> N`` (:func:`wheel_spin_force_N`).
    pressures : dict
        Line pressure per gear [bar] at the table's speed nodes
        (``{"<gear>": [...]}``), for the audit trail.

    Notes
    -----
    .. math:: F_{spin}(v, g) = T_{spin}(g, \\vartheta, p_{line}(g, T_{e,coast}(n_{in})), n_{in})\\, i_g i_{fd} / r

    with :math:`n_{in}` from :func:`input_speed_rpm`. Per gear the spin
    loss is evaluated at the table's speed nodes and interpolated linearly
    between them.

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (spin losses at the line pressure the car uses).
    """
    from pipeline.derive.line_pressure import pressure_for_gear
    from pipeline.derive.transmission import interp_spin_loss_Nm

    gears = [int(g) for g in transmission["gear"].values]
    speed_nodes = transmission["input_speed_rpm"].to_numpy()
    if engine_torque_Nm is None:
        torque = {g: np.full(speed_nodes.size, line_pressure[str(g)]["engine_torque_Nm"][0]) for g in gears}
    elif callable(engine_torque_Nm):
        torque = {g: np.asarray(engine_torque_Nm(speed_nodes), float) for g in gears}
    else:
        torque = {g: np.full(speed_nodes.size, float(engine_torque_Nm)) for g in gears}
    pressures = {g: np.asarray(pressure_for_gear(line_pressure, g, torque[g]), float) for g in gears}
    curves = {g: interp_spin_loss_Nm(transmission["spin_loss_Nm"], g, oil_temp_C, pressures[g], speed_nodes)
              for g in gears}

    def spin_loss(g, n_in):
        g, n_in = np.broadcast_arrays(np.asarray(g, int), np.asarray(n_in, float))
        out = np.empty(g.shape)
        for gv in np.unique(g):
            m = g == gv
            out[m] = np.interp(n_in[m], speed_nodes, curves[int(gv)])
        return out

    def force(speed_mps, gear):
        return wheel_spin_force_N(speed_mps, gear, spin_loss, gear_ratios, final_drive_ratio, rolling_radius_m)

    return force, {str(g): p.tolist() for g, p in pressures.items()}


def coast_engine_torque(engine_nc, coast_engine_torque_Nm: float | None) -> float | Callable:
    """The engine's torque during a coastdown in drive, as the ``driveline_road_load`` rule takes it [Nm].

    A declared constant (``config driveline.coast_engine_torque_Nm``), or else the engine
    back-driven at the input speed with fuel cut and the converter clutch locked: the
    motoring curve of ``engine_nc`` (a path), constant beyond its ends.
    """
    if coast_engine_torque_Nm is not None:
        return float(coast_engine_torque_Nm)
    import xarray as xr

    with xr.open_dataset(engine_nc, engine="netcdf4") as f:
        mot_speed = f["speed_rpm"].to_numpy()
        mot_torque = f["motoring_torque_Nm"].to_numpy()
    return lambda n: np.interp(n, mot_speed, mot_torque)
