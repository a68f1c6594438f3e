"""A physical spark-ignition engine model for reconstructed kits.

Brake torque and speed in, fuel flow out, built from mean effective pressures
(MEP): the indicated work the fuel must supply is the brake work plus the
friction work (a Chen-Flynn-style law) plus the pumping work (throttling
losses that grow at part load). The indicated efficiency falls at low speed
(heat loss per cycle), at light load (slow combustion), in a knock-limited
region at low speed and full load (retarded spark) and the fuel flow rises
with enrichment at high speed and full load.

The full-load (maximum) brake torque is an input curve, shaped so that its
peak and the peak of the power curve sit where a kit's ratings put them.

Two global factors, ``efficiency_scale`` and ``friction_scale`` of
:class:`EngineParameters`, are the knobs a later calibration may turn; every
other parameter stays as reconstructed.

Every function here works on arrays or floats in SI (pressures in Pa) except
where the name says otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from pipeline.units import RADPS_TO_RPM

__all__ = [
    "EngineParameters",
    "mean_piston_speed_mps",
    "bmep_Pa",
    "torque_from_mep_Nm",
    "max_torque_Nm",
    "friction_mep_Pa",
    "exhaust_pressure_Pa",
    "motoring_bmep_Pa",
    "load_fraction",
    "pumping_mep_Pa",
    "indicated_efficiency",
    "enrichment_lambda",
    "fuel_rate_g_per_s",
    "motoring_torque_Nm",
    "brake_efficiency",
    "throttle_pct",
    "spindown",
]


@dataclasses.dataclass(frozen=True)
class EngineParameters:
    """Every parameter of the engine model (SI; pressures in Pa).

    The kit generator builds one from its parameter table; see
    ``kitgen/README.md`` for the meaning and origin of each.
    """

    displacement_m3: float
    stroke_m: float
    lhv_J_per_kg: float
    # full-load torque curve
    peak_torque_Nm: float
    peak_torque_speed_rpm: float
    rated_power_W: float
    rated_power_speed_rpm: float
    low_speed_torque_Nm: float
    low_speed_rpm: float
    # indicated efficiency
    indicated_efficiency: float
    heat_loss_coeff: float
    heat_loss_ref_speed_rpm: float
    light_load_coeff: float
    light_load_imep_Pa: float
    knock_max_loss: float
    knock_end_speed_rpm: float
    knock_onset_load: float
    enrichment_lambda_min: float
    enrichment_start_speed_rpm: float
    enrichment_onset_load: float
    # friction (Chen-Flynn)
    fmep_a_Pa: float
    fmep_b: float
    fmep_c_Pa_s_per_m: float
    fmep_d_Pa_s2_per_m2: float
    # pumping
    exhaust_pressure_Pa: float
    exhaust_backpressure_Pa_s2_per_m2: float
    closed_throttle_manifold_Pa: float
    wot_manifold_Pa: float
    # throttle map (cosmetic: the throttle column of the map)
    throttle_shape: float
    # the two global calibration factors
    efficiency_scale: float = 1.0
    friction_scale: float = 1.0
    # end of a flat full-load plateau (a turbocharged engine's torque held by boost control); ``None``:
    # no plateau, the cubic tail starts at the peak-torque speed
    plateau_end_speed_rpm: float | None = None
    # a turbocharger's boost threshold: below this speed the exhaust cannot drive the turbine, so the
    # manifold at full load is at most ``natural_wot_manifold_Pa``, and boost builds up linearly to
    # ``wot_manifold_Pa`` at the peak-torque (spool-up) speed; ``None``: ``wot_manifold_Pa`` at every speed
    boost_start_speed_rpm: float | None = None
    natural_wot_manifold_Pa: float | None = None


def mean_piston_speed_mps(speed_rpm, stroke_m: float):
    """Mean piston speed [m/s].

    Parameters
    ----------
    speed_rpm : array_like
        Engine speed [rpm].
    stroke_m : float
        Stroke [m].

    Returns
    -------
    ndarray
        Mean piston speed [m/s].

    Notes
    -----
    .. math:: \\bar S_p = 2 S N / 60
    """
    return 2.0 * stroke_m * np.asarray(speed_rpm, dtype=float) / 60.0


def bmep_Pa(torque_Nm, displacement_m3: float):
    """Brake mean effective pressure of a four-stroke engine [Pa].

    Notes
    -----
    .. math:: p_{me} = 4 \\pi T / V_d
    """
    return 4.0 * math.pi * np.asarray(torque_Nm, dtype=float) / displacement_m3


def torque_from_mep_Nm(mep_Pa, displacement_m3: float):
    """Torque of a four-stroke engine from a mean effective pressure [Nm].

    Notes
    -----
    .. math:: T = p_{me} V_d / (4 \\pi)
    """
    return np.asarray(mep_Pa, dtype=float) * displacement_m3 / (4.0 * math.pi)


def _cubic_tail(peak_torque_Nm, peak_speed_rpm, rated_power_W, rated_speed_rpm):
    """Coefficients (alpha, beta) of ``T = T_p - alpha x^2 - beta x^3``, ``x = N - N_T``.

    Chosen so the curve passes through the rated power at the rated speed and
    the power has its maximum there (dP/dN = 0, i.e. dT/dN = -T/N).
    """
    x = rated_speed_rpm - peak_speed_rpm
    if x <= 0:
        raise ValueError("rated-power speed must lie above the peak-torque speed")
    t_rated = rated_power_W / (rated_speed_rpm * 2.0 * math.pi / 60.0)
    a = np.array([[x**2, x**3], [2.0 * x, 3.0 * x**2]])
    rhs = np.array([peak_torque_Nm - t_rated, t_rated / rated_speed_rpm])
    alpha, beta = np.linalg.solve(a, rhs)
    return float(alpha), float(beta)


def max_torque_Nm(speed_rpm, peak_torque_Nm: float, peak_torque_speed_rpm: float, rated_power_W: float,
                  rated_power_speed_rpm: float, low_speed_torque_Nm: float, low_speed_rpm: float,
                  plateau_end_speed_rpm: float | None = None):
    """Full-load brake torque curve [Nm].

    Parameters
    ----------
    speed_rpm : array_like
        Engine speed [rpm].
    peak_torque_Nm, peak_torque_speed_rpm : float
        Maximum torque [Nm] and the speed it occurs at [rpm].
    rated_power_W, rated_power_speed_rpm : float
        Maximum power [W] and the speed it occurs at [rpm].
    low_speed_torque_Nm, low_speed_rpm : float
        Full-load torque at a low reference speed [Nm], [rpm].
    plateau_end_speed_rpm : float, optional
        End of a flat plateau at the peak torque [rpm] (a turbocharged
        engine's boost-limited torque); ``None``: no plateau.

    Returns
    -------
    ndarray
        Full-load torque [Nm].

    Notes
    -----
    Below the peak-torque speed a parabola, above it a cubic in
    :math:`x = N - N_T`:

    .. math::
        T(N) = T_p - (T_p - T_{lo}) \\left(\\frac{N_T - N}{N_T - N_{lo}}\\right)^2
        \\quad (N \\le N_T),\\qquad
        T(N) = T_p - \\alpha x^2 - \\beta x^3 \\quad (N > N_T)

    with :math:`\\alpha, \\beta` solving :math:`T(N_P) = P/\\omega_P` and
    :math:`dT/dN|_{N_P} = -T(N_P)/N_P` (power maximal at :math:`N_P`). With a
    plateau end :math:`N_E`, :math:`T = T_p` on :math:`[N_T, N_E]` and the
    cubic starts at :math:`N_E` (:math:`x = N - N_E`).
    """
    n = np.asarray(speed_rpm, dtype=float)
    tail_start = peak_torque_speed_rpm if plateau_end_speed_rpm is None else float(plateau_end_speed_rpm)
    alpha, beta = _cubic_tail(peak_torque_Nm, tail_start, rated_power_W, rated_power_speed_rpm)
    low = peak_torque_Nm - (peak_torque_Nm - low_speed_torque_Nm) * (
        (peak_torque_speed_rpm - n) / (peak_torque_speed_rpm - low_speed_rpm)) ** 2
    x = n - tail_start
    high = peak_torque_Nm - alpha * x**2 - beta * x**3
    if plateau_end_speed_rpm is not None:
        high = np.where(n <= tail_start, peak_torque_Nm, high)
    return np.where(n <= peak_torque_speed_rpm, low, high)


def friction_mep_Pa(speed_rpm, bmep, stroke_m: float, a_Pa: float, b: float, c_Pa_s_per_m: float,
                    d_Pa_s2_per_m2: float):
    """Friction mean effective pressure, Chen-Flynn form [Pa].

    Parameters
    ----------
    speed_rpm : array_like
        Engine speed [rpm].
    bmep : array_like
        Brake mean effective pressure [Pa]; stands in for the peak cylinder
        pressure term (which grows with load). Negative values count as 0.
    stroke_m : float
        Stroke [m].
    a_Pa, b, c_Pa_s_per_m, d_Pa_s2_per_m2 : float
        Constant [Pa], load [-], linear [Pa·s/m] and quadratic [Pa·s²/m²]
        coefficients.

    Returns
    -------
    ndarray
        FMEP [Pa].

    Notes
    -----
    .. math:: FMEP = a + b\\,\\max(p_{me}, 0) + c\\,\\bar S_p + d\\,\\bar S_p^2

    References
    ----------
    Chen, S.K. and Flynn, P.F., "Development of a Single Cylinder Compression
    Ignition Research Engine", SAE 650733, 1965 (the form; the load term uses
    BMEP in place of the peak cylinder pressure here).
    """
    sp = mean_piston_speed_mps(speed_rpm, stroke_m)
    load = np.maximum(np.asarray(bmep, dtype=float), 0.0)
    return a_Pa + b * load + c_Pa_s_per_m * sp + d_Pa_s2_per_m2 * sp**2


def exhaust_pressure_Pa(speed_rpm, stroke_m: float, base_Pa: float, backpressure_Pa_s2_per_m2: float):
    """Mean exhaust pressure during the exhaust stroke [Pa].

    Notes
    -----
    .. math:: p_{exh} = p_{exh,0} + k \\bar S_p^2

    (the exhaust system's flow resistance grows with the square of the flow).
    """
    sp = mean_piston_speed_mps(speed_rpm, stroke_m)
    return base_Pa + backpressure_Pa_s2_per_m2 * sp**2


def _fmep(p: EngineParameters, speed_rpm, bmep):
    return p.friction_scale * friction_mep_Pa(speed_rpm, bmep, p.stroke_m, p.fmep_a_Pa, p.fmep_b,
                                              p.fmep_c_Pa_s_per_m, p.fmep_d_Pa_s2_per_m2)


def motoring_bmep_Pa(p: EngineParameters, speed_rpm):
    """Brake MEP of the non-firing engine, closed throttle [Pa] (negative).

    Notes
    -----
    .. math:: p_{me,mot} = -(FMEP(N, 0) + p_{exh}(N) - p_{man,closed})
    """
    n = np.asarray(speed_rpm, dtype=float)
    pexh = exhaust_pressure_Pa(n, p.stroke_m, p.exhaust_pressure_Pa, p.exhaust_backpressure_Pa_s2_per_m2)
    return -(_fmep(p, n, 0.0) + pexh - p.closed_throttle_manifold_Pa)


def motoring_torque_Nm(p: EngineParameters, speed_rpm):
    """Torque the non-firing engine absorbs at closed throttle [Nm] (negative).

    Notes
    -----
    .. math:: T_{mot} = p_{me,mot} V_d / (4\\pi)
    """
    return torque_from_mep_Nm(motoring_bmep_Pa(p, speed_rpm), p.displacement_m3)


def _max_torque(p: EngineParameters, speed_rpm):
    return max_torque_Nm(speed_rpm, p.peak_torque_Nm, p.peak_torque_speed_rpm, p.rated_power_W,
                         p.rated_power_speed_rpm, p.low_speed_torque_Nm, p.low_speed_rpm, p.plateau_end_speed_rpm)


def load_fraction(p: EngineParameters, speed_rpm, torque_Nm):
    """Where a point sits between motoring (0) and full load (1) [-].

    Notes
    -----
    .. math:: x = \\frac{p_{me} - p_{me,mot}}{p_{me,max} - p_{me,mot}}

    clipped to [0, 1]. It stands for the intake manifold filling.
    """
    bm = bmep_Pa(torque_Nm, p.displacement_m3)
    bmot = motoring_bmep_Pa(p, speed_rpm)
    bmax = bmep_Pa(_max_torque(p, speed_rpm), p.displacement_m3)
    return np.clip((bm - bmot) / (bmax - bmot), 0.0, 1.0)


def pumping_mep_Pa(p: EngineParameters, speed_rpm, load):
    """Pumping mean effective pressure [Pa].

    Parameters
    ----------
    p : EngineParameters
    speed_rpm : array_like
        Engine speed [rpm].
    load : array_like
        Load fraction from :func:`load_fraction` [-].

    Notes
    -----
    The manifold pressure rises linearly with load from the closed-throttle
    to the wide-open value; the pumping loop is the exhaust minus manifold
    pressure:

    .. math:: PMEP = p_{exh}(N) - [p_{man,closed} + (p_{man,wot} - p_{man,closed})\\,x]
    """
    pexh = exhaust_pressure_Pa(speed_rpm, p.stroke_m, p.exhaust_pressure_Pa, p.exhaust_backpressure_Pa_s2_per_m2)
    pman = p.closed_throttle_manifold_Pa + (wot_manifold_Pa(p, speed_rpm) - p.closed_throttle_manifold_Pa) * np.asarray(load)
    return pexh - pman


def wot_manifold_Pa(p: EngineParameters, speed_rpm):
    """Intake manifold pressure at full load [Pa].

    Notes
    -----
    Without a boost threshold, ``wot_manifold_Pa`` at every speed. A turbocharged engine
    (``boost_start_speed_rpm`` :math:`N_b`) has no boost below :math:`N_b`: the exhaust energy there
    cannot drive the turbine, so the manifold at full load holds the natural (unboosted) value
    :math:`p_{nat}`; boost builds up to :math:`p_{wot}` at the spool-up speed :math:`N_T` (the
    peak-torque speed, where the boost-limited plateau starts):

    .. math:: p_{man,wot}(N) = p_{nat} + (p_{wot} - p_{nat})\\,
              \\mathrm{clip}\\left(\\frac{N - N_b}{N_T - N_b}, 0, 1\\right)
    """
    if p.boost_start_speed_rpm is None:
        return p.wot_manifold_Pa
    natural = p.wot_manifold_Pa if p.natural_wot_manifold_Pa is None else p.natural_wot_manifold_Pa
    ramp = np.clip((np.asarray(speed_rpm, dtype=float) - p.boost_start_speed_rpm)
                   / (p.peak_torque_speed_rpm - p.boost_start_speed_rpm), 0.0, 1.0)
    return natural + (p.wot_manifold_Pa - natural) * ramp


def indicated_efficiency(p: EngineParameters, speed_rpm, imep_Pa, load):
    """Gross indicated fuel conversion efficiency, stoichiometric basis [-].

    Notes
    -----
    .. math::
        \\eta_i = s_\\eta\\,\\eta_{i,0}\\,
        \\frac{1 - k_{h}\\sqrt{N_{ref}/N}}{1 - k_h}\\,
        (1 - k_{l} e^{-IMEP/p_l})\\,(1 - k_{knock}\\, f_N f_x)

    with the knock factors :math:`f_N = \\mathrm{clip}((N_k - N)/(N_k - N_{lo}), 0, 1)`
    and :math:`f_x = \\mathrm{clip}((x - x_k)/(1 - x_k), 0, 1)^2`, and
    :math:`s_\\eta` the global efficiency scale.
    """
    n = np.maximum(np.asarray(speed_rpm, dtype=float), 1.0)
    heat = (1.0 - p.heat_loss_coeff * np.sqrt(p.heat_loss_ref_speed_rpm / n)) / (1.0 - p.heat_loss_coeff)
    light = 1.0 - p.light_load_coeff * np.exp(-np.maximum(imep_Pa, 0.0) / p.light_load_imep_Pa)
    fn = np.clip((p.knock_end_speed_rpm - n) / (p.knock_end_speed_rpm - p.low_speed_rpm), 0.0, 1.0)
    fx = np.clip((np.asarray(load) - p.knock_onset_load) / (1.0 - p.knock_onset_load), 0.0, 1.0) ** 2
    knock = 1.0 - p.knock_max_loss * fn * fx
    return p.efficiency_scale * p.indicated_efficiency * heat * light * knock


def enrichment_lambda(p: EngineParameters, speed_rpm, load):
    """Air-fuel equivalence ratio lambda (1 = stoichiometric, < 1 rich) [-].

    Notes
    -----
    Component protection enriches at high speed and high load:

    .. math:: \\lambda = 1 - (1 - \\lambda_{min})\\, e_N e_x

    with :math:`e_N = \\mathrm{clip}((N - N_e)/(N_P - N_e), 0, 1)` and
    :math:`e_x = \\mathrm{clip}((x - x_e)/(1 - x_e), 0, 1)`.
    """
    n = np.asarray(speed_rpm, dtype=float)
    en = np.clip((n - p.enrichment_start_speed_rpm) / (p.rated_power_speed_rpm - p.enrichment_start_speed_rpm),
                 0.0, 1.0)
    ex = np.clip((np.asarray(load) - p.enrichment_onset_load) / (1.0 - p.enrichment_onset_load), 0.0, 1.0)
    return 1.0 - (1.0 - p.enrichment_lambda_min) * en * ex


def fuel_rate_g_per_s(p: EngineParameters, speed_rpm, torque_Nm):
    """Fuel mass flow of the firing engine [g/s].

    Parameters
    ----------
    p : EngineParameters
    speed_rpm : array_like
        Engine speed [rpm].
    torque_Nm : array_like
        Brake torque [Nm].

    Returns
    -------
    ndarray
        Fuel flow [g/s]; zero at or below the motoring torque.

    Notes
    -----
    .. math::
        IMEP_g = p_{me} + FMEP + PMEP, \\qquad
        \\dot m_f = \\frac{IMEP_g\\, V_d\\, N / 120}{\\eta_i\\, LHV\\, \\lambda}

    (one power stroke per two revolutions; with :math:`\\lambda < 1` the
    excess fuel adds no work).
    """
    n = np.asarray(speed_rpm, dtype=float)
    t = np.asarray(torque_Nm, dtype=float)
    bm = bmep_Pa(t, p.displacement_m3)
    x = load_fraction(p, n, t)
    imep = bm + _fmep(p, n, bm) + pumping_mep_Pa(p, n, x)
    eta = indicated_efficiency(p, n, imep, x)
    lam = enrichment_lambda(p, n, x)
    fuel_kg_s = np.maximum(imep, 0.0) * p.displacement_m3 * n / 120.0 / (eta * p.lhv_J_per_kg * lam)
    return 1000.0 * fuel_kg_s


def brake_efficiency(p: EngineParameters, speed_rpm, torque_Nm):
    """Brake fuel conversion efficiency [-] (NaN where no fuel flows).

    Notes
    -----
    .. math:: \\eta_b = T\\omega / (\\dot m_f\\, LHV)
    """
    n = np.asarray(speed_rpm, dtype=float)
    t = np.asarray(torque_Nm, dtype=float)
    fuel = fuel_rate_g_per_s(p, n, t) / 1000.0
    power = t * n * 2.0 * math.pi / 60.0
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(fuel > 0, power / (fuel * p.lhv_J_per_kg), np.nan)


def throttle_pct(p: EngineParameters, speed_rpm, torque_Nm, max_speed_rpm: float):
    """Throttle opening the engine needs for a load [%].

    Notes
    -----
    At low speed the air flow is small, so a small opening already fills the
    manifold; the law is a speed-dependent power of the load fraction:

    .. math:: \\theta = 100\\, x^{1 + k (N_{max}/N - 1)}
    """
    n = np.maximum(np.asarray(speed_rpm, dtype=float), 1.0)
    x = load_fraction(p, n, torque_Nm)
    return 100.0 * x ** (1.0 + p.throttle_shape * (max_speed_rpm / n - 1.0))


def spindown(start_speed_rpm: float, inertia_kgm2: float, friction_torque_Nm: Callable, dt_s: float,
             stop_speed_rpm: float = 0.0):
    """Ignition-off spin-down of a rotating assembly, RK4 integration.

    Parameters
    ----------
    start_speed_rpm : float
        Speed at ignition off [rpm].
    inertia_kgm2 : float
        Total rotating inertia [kg·m²].
    friction_torque_Nm : callable
        Torque on the assembly as a function of speed [rpm] -> [Nm]
        (negative: it decelerates).
    dt_s : float
        Output and integration step [s].
    stop_speed_rpm : float
        Integration ends at the last step above this speed [rpm].

    Returns
    -------
    time_s, speed_rpm : ndarray
        Samples from ignition off to the last one above ``stop_speed_rpm``.

    Notes
    -----
    .. math:: J \\frac{d\\omega}{dt} = T_f(\\omega)
    """
    k = RADPS_TO_RPM

    def f(n_rpm):
        return k * float(friction_torque_Nm(n_rpm)) / inertia_kgm2

    times, speeds = [0.0], [float(start_speed_rpm)]
    n = float(start_speed_rpm)
    while True:
        k1 = f(n)
        k2 = f(n + 0.5 * dt_s * k1)
        k3 = f(n + 0.5 * dt_s * k2)
        k4 = f(n + dt_s * k3)
        n = n + dt_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if n <= stop_speed_rpm:
            break
        times.append(len(times) * dt_s)
        speeds.append(n)
        if len(times) > 10_000_000:
            raise RuntimeError("spin-down did not stop: friction torque must be negative")
    return np.array(times), np.array(speeds)
