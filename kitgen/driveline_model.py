"""Physical models of an automatic transmission, its torque converter and a coastdown.

Used by the kit generators to write stand and vehicle-lab data from a known
truth. Every function works on arrays or floats; speeds in rpm or m/s as the
names say, torques in Nm, pressures in bar, oil temperature in °C.

The transmission truth is

.. math:: T_{out} = (T_{in} - T_{spin}(g, \\vartheta, p, N))\\,\\eta_g(g, \\vartheta)\\, i_g\\, i_{fd}

with the spin loss the oil pump's torque plus the gear's own drag
(:func:`spin_loss_Nm`), and the gear efficiency a mesh loss proportional to
the transmitted torque.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = [
    "atf_viscosity_cSt",
    "pump_loss_Nm",
    "gear_drag_Nm",
    "spin_loss_Nm",
    "gear_efficiency",
    "output_torque_Nm",
    "k_factor",
    "torque_ratio",
    "line_pressure_bar",
    "coastdown",
]


def atf_viscosity_cSt(oil_temp_C, nu_40_cSt: float, nu_100_cSt: float):
    """Kinematic viscosity of the transmission fluid, Walther (ASTM D341) [cSt].

    Parameters
    ----------
    oil_temp_C : array_like
        Oil temperature [°C].
    nu_40_cSt, nu_100_cSt : float
        The fluid's viscosity at 40 °C and 100 °C [cSt], its data-sheet values.

    Returns
    -------
    ndarray
        Kinematic viscosity [cSt].

    Notes
    -----
    .. math:: \\log_{10}\\log_{10}(\\nu + 0.7) = A - B \\log_{10} T_K

    with A, B through the two data-sheet points.

    References
    ----------
    ASTM D341, Standard Practice for Viscosity-Temperature Equations and
    Charts for Liquid Petroleum or Hydrocarbon Products.
    """
    t1, t2 = math.log10(40.0 + 273.15), math.log10(100.0 + 273.15)
    y1, y2 = math.log10(math.log10(nu_40_cSt + 0.7)), math.log10(math.log10(nu_100_cSt + 0.7))
    b = (y1 - y2) / (t2 - t1)
    a = y1 + b * t1
    tk = np.log10(np.asarray(oil_temp_C, dtype=float) + 273.15)
    return 10.0 ** (10.0 ** (a - b * tk)) - 0.7


def pump_loss_Nm(input_speed_rpm, line_pressure_bar, viscosity_ratio, displacement_cm3: float,
                 mech_efficiency: float, leakage_per_krpm: float, viscous_Nm_per_krpm: float):
    """Drive torque of a fixed-displacement oil pump on the input shaft [Nm].

    Parameters
    ----------
    input_speed_rpm : array_like
        Pump (transmission input) speed [rpm].
    line_pressure_bar : array_like
        Line pressure [bar].
    viscosity_ratio : array_like
        Oil viscosity over its value at the reference temperature [-].
    displacement_cm3 : float
        Pump displacement per revolution [cm³].
    mech_efficiency : float
        Mechanical efficiency of the pressure work at low speed [-].
    leakage_per_krpm : float
        Rise of the pressure torque per 1000 rpm (flow losses) [-].
    viscous_Nm_per_krpm : float
        Viscous drag of the pump at the reference viscosity per 1000 rpm [Nm].

    Returns
    -------
    ndarray
        Pump torque [Nm].

    Notes
    -----
    .. math::
        T_{pump} = \\frac{D\\,p}{2\\pi\\,\\eta_m}\\,(1 + k_l N/1000)
        + c_v\\,\\frac{\\nu}{\\nu_{ref}}\\,N/1000
    """
    n_k = np.asarray(input_speed_rpm, dtype=float) / 1000.0
    pressure_torque = displacement_cm3 * 1e-6 * np.asarray(line_pressure_bar, dtype=float) * 1e5 / (
        2.0 * math.pi * mech_efficiency)
    return pressure_torque * (1.0 + leakage_per_krpm * n_k) + viscous_Nm_per_krpm * np.asarray(viscosity_ratio) * n_k


def gear_drag_Nm(input_speed_rpm, viscosity_ratio, drag_Nm_per_krpm, viscosity_exponent: float):
    """Drag of a gear's open clutches, bearings and churning at the input [Nm].

    Parameters
    ----------
    input_speed_rpm : array_like
        Input speed [rpm].
    viscosity_ratio : array_like
        Oil viscosity over its value at the reference temperature [-].
    drag_Nm_per_krpm : array_like
        The gear's drag per 1000 rpm at the reference viscosity [Nm].
    viscosity_exponent : float
        How strongly drag follows viscosity [-].

    Notes
    -----
    .. math:: T_{drag} = c_g\\,(\\nu/\\nu_{ref})^{m}\\,N/1000
    """
    n_k = np.asarray(input_speed_rpm, dtype=float) / 1000.0
    return np.asarray(drag_Nm_per_krpm) * np.asarray(viscosity_ratio) ** viscosity_exponent * n_k


def spin_loss_Nm(pump_Nm, drag_Nm):
    """Spin loss at the input with no output load: pump plus gear drag [Nm].

    Notes
    -----
    .. math:: T_{spin} = T_{pump} + T_{drag}
    """
    return np.asarray(pump_Nm) + np.asarray(drag_Nm)


def gear_efficiency(mesh_efficiency, viscosity_ratio, cold_penalty: float):
    """Torque efficiency of the gear train (mesh loss proportional to torque) [-].

    Parameters
    ----------
    mesh_efficiency : array_like
        The gear's efficiency at the reference viscosity [-].
    viscosity_ratio : array_like
        Oil viscosity over its reference value [-].
    cold_penalty : float
        Efficiency lost per unit of viscosity ratio above 1 [-].

    Notes
    -----
    .. math:: \\eta_g = \\eta_{g,ref} - k\\,(\\nu/\\nu_{ref} - 1)
    """
    return np.asarray(mesh_efficiency) - cold_penalty * (np.asarray(viscosity_ratio) - 1.0)


def output_torque_Nm(input_torque_Nm, spin_Nm, efficiency, overall_ratio):
    """Transmission output torque (both half-shafts) [Nm].

    Notes
    -----
    .. math:: T_{out} = (T_{in} - T_{spin})\\,\\eta_g\\, i_g i_{fd}
    """
    return (np.asarray(input_torque_Nm) - np.asarray(spin_Nm)) * np.asarray(efficiency) * np.asarray(overall_ratio)


def k_factor(speed_ratio, stall_k: float, capacity_exponent: float):
    """Torque converter capacity factor K [rpm/sqrt(Nm)].

    Parameters
    ----------
    speed_ratio : array_like
        Turbine over impeller speed [-], in [0, 1).
    stall_k : float
        K at stall (speed ratio 0) [rpm/sqrt(Nm)].
    capacity_exponent : float
        Shape of the capacity fall towards coupling [-].

    Notes
    -----
    The impeller absorbs :math:`T_p = (N_p/K)^2`; its capacity falls to zero
    as the speed ratio approaches 1:

    .. math:: K(SR) = K_0 / \\sqrt{1 - SR^{m}}
    """
    sr = np.asarray(speed_ratio, dtype=float)
    return stall_k / np.sqrt(1.0 - sr**capacity_exponent)


def torque_ratio(speed_ratio, stall_torque_ratio: float, coupling_speed_ratio: float, shape: float):
    """Torque converter torque ratio (turbine over impeller torque) [-].

    Notes
    -----
    Multiplication falls from its stall value to 1 at the coupling point and
    stays 1 above it (the stator freewheels):

    .. math:: TR = 1 + (TR_0 - 1)\\,\\max(0, 1 - SR/SR_c)^{s}
    """
    sr = np.asarray(speed_ratio, dtype=float)
    return 1.0 + (stall_torque_ratio - 1.0) * np.maximum(0.0, 1.0 - sr / coupling_speed_ratio) ** shape


def line_pressure_bar(engine_torque_Nm, base_bar, slope_bar_per_Nm, max_bar: float):
    """Line pressure the controller commands in a gear [bar].

    Parameters
    ----------
    engine_torque_Nm : array_like
        Engine torque [Nm]; negative (coasting) counts as 0.
    base_bar, slope_bar_per_Nm : array_like
        The gear's pressure at zero torque [bar] and its rise with torque [bar/Nm].
    max_bar : float
        The regulator's ceiling [bar].

    Notes
    -----
    .. math:: p = \\min(p_{max},\\; p_0 + k \\max(T_e, 0))
    """
    t = np.maximum(np.asarray(engine_torque_Nm, dtype=float), 0.0)
    return np.minimum(max_bar, np.asarray(base_bar) + np.asarray(slope_bar_per_Nm) * t)


def coastdown(speed0_mps: float, speed_end_mps: float, dt_s: float, mass_kg: float,
              force_N: Callable[[float], float]):
    """Coastdown from one speed to another, RK4 integration.

    Parameters
    ----------
    speed0_mps, speed_end_mps : float
        Start and end speed [m/s].
    dt_s : float
        Step and output interval [s].
    mass_kg : float
        Effective mass, including rotating inertia [kg].
    force_N : callable
        Resisting force at a speed, speed [m/s] -> [N] (positive: it slows the car).

    Returns
    -------
    time_s, speed_mps : ndarray
        Samples from the start to the last one above ``speed_end_mps``.

    Notes
    -----
    .. math:: m_{eff}\\, \\frac{dv}{dt} = -F(v)
    """
    def f(v):
        return -force_N(v) / mass_kg

    speeds = [float(speed0_mps)]
    v = float(speed0_mps)
    while True:
        k1 = f(v)
        k2 = f(v + 0.5 * dt_s * k1)
        k3 = f(v + 0.5 * dt_s * k2)
        k4 = f(v + dt_s * k3)
        v = v + dt_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if v <= speed_end_mps:
            break
        speeds.append(v)
        if len(speeds) > 10_000_000:
            raise RuntimeError("coastdown did not slow down: the resisting force must be positive")
    return np.arange(len(speeds)) * dt_s, np.array(speeds)
