"""The engine lab: a kit's engine-dyno map, its spin-down, from an engine model and a parameter table.

The table (a dict by parameter name, as :func:`kitgen.parameters.table`
makes) names the engine model's parameters and the test plan's; every
function here takes it as its first argument, so any kit's generator runs
the same procedure on its own engine.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from kitgen import engine_model as em
from kitgen.generators.files import seeded_rng


def engine_parameters(p: dict) -> em.EngineParameters:
    """The engine model's parameters from the table."""
    return em.EngineParameters(
        displacement_m3=p["displacement_L"] * 1e-3, stroke_m=p["stroke_m"],
        lhv_J_per_kg=p["map_fuel_lhv_MJ_per_kg"] * 1e6,
        peak_torque_Nm=p["peak_torque_Nm"], peak_torque_speed_rpm=p["peak_torque_speed_rpm"],
        rated_power_W=p["rated_power_W"], rated_power_speed_rpm=p["rated_power_speed_rpm"],
        low_speed_torque_Nm=p["low_speed_torque_Nm"], low_speed_rpm=p["low_speed_rpm"],
        indicated_efficiency=p["indicated_efficiency"], heat_loss_coeff=p["heat_loss_coeff"],
        heat_loss_ref_speed_rpm=p["heat_loss_ref_speed_rpm"], light_load_coeff=p["light_load_coeff"],
        light_load_imep_Pa=p["light_load_imep_Pa"], knock_max_loss=p["knock_max_loss"],
        knock_end_speed_rpm=p["knock_end_speed_rpm"], knock_onset_load=p["knock_onset_load"],
        enrichment_lambda_min=p["enrichment_lambda_min"], enrichment_start_speed_rpm=p["enrichment_start_speed_rpm"],
        enrichment_onset_load=p["enrichment_onset_load"], fmep_a_Pa=p["fmep_a_Pa"], fmep_b=p["fmep_b"],
        fmep_c_Pa_s_per_m=p["fmep_c_Pa_s_per_m"], fmep_d_Pa_s2_per_m2=p["fmep_d_Pa_s2_per_m2"],
        exhaust_pressure_Pa=p["exhaust_pressure_Pa"],
        exhaust_backpressure_Pa_s2_per_m2=p["exhaust_backpressure_Pa_s2_per_m2"],
        closed_throttle_manifold_Pa=p["closed_throttle_manifold_Pa"], wot_manifold_Pa=p["wot_manifold_Pa"],
        throttle_shape=p["throttle_shape"], efficiency_scale=p["efficiency_scale"],
        friction_scale=p["friction_scale"], plateau_end_speed_rpm=p.get("plateau_end_speed_rpm"),
        boost_start_speed_rpm=p.get("boost_start_speed_rpm"),
        natural_wot_manifold_Pa=p.get("natural_wot_manifold_Pa"),
    )


def max_torque_of(e: em.EngineParameters, speed_rpm):
    """True full-load torque curve [Nm] of an engine model (:func:`kitgen.engine_model.max_torque_Nm`)."""
    return em.max_torque_Nm(speed_rpm, e.peak_torque_Nm, e.peak_torque_speed_rpm, e.rated_power_W,
                            e.rated_power_speed_rpm, e.low_speed_torque_Nm, e.low_speed_rpm, e.plateau_end_speed_rpm)


def max_torque(p: dict, speed_rpm):
    """True full-load torque [Nm] of the table's engine."""
    return max_torque_of(engine_parameters(p), speed_rpm)


def gen_engine_map(p: dict, *, engine=None, rng=None, dense_until_rpm=3000.0, full_load_gap_Nm=12.0,
                   throttle_max_pct=98.0) -> pd.DataFrame:
    """Steady-state engine dyno points: map, full-load (some derated) and motoring rows.

    ``engine`` (default: the table's own models), ``rng`` and the test-plan settings let another kit's
    generator run the same engine-dyno procedure on its own engine: part-load points are
    denser up to ``dense_until_rpm`` and stop ``full_load_gap_Nm`` below full load, where the
    throttle is at most ``throttle_max_pct``.
    """
    rng = rng if rng is not None else seeded_rng(p["seed"], "engine_map")
    e = engine if engine is not None else engine_parameters(p)
    rows = []
    derated = dict(zip(p["derated_speeds_rpm"], zip(p["derated_torque_factor"], p["derated_throttle_pct"])))

    n_min = float(min(p["map_speeds_rpm"]))

    def measured(n_true, t_true, kind, throttle):
        fuel = 0.0
        # the stand logged nothing below its lowest speed (BRIEF: none below 1000 rpm)
        n_true = n_min + abs(n_true - n_min) if n_true < n_min else n_true
        if kind != "motoring":
            fuel = float(em.fuel_rate_g_per_s(e, n_true, t_true))
            fuel = fuel * (1.0 + p["noise_fuel_rel"] * rng.standard_normal()) + p["noise_fuel_g_per_s"] * rng.standard_normal()
        n_meas = n_true + p["noise_can_speed_rpm"] * 0.5 * rng.standard_normal()
        rows.append({"speed_rpm": n_min + abs(n_meas - n_min) if n_meas < n_min else n_meas,
                     "torque_Nm": t_true + p["noise_torque_Nm"] * rng.standard_normal(),
                     "fuel_g_per_s": fuel, "throttle_pct": throttle, "kind": kind})

    for n_set in p["map_speeds_rpm"]:
        step = p["map_torque_step_low_Nm"] if n_set <= dense_until_rpm else p["map_torque_step_high_Nm"]
        t_max = float(max_torque_of(e, n_set))
        t_set = p["map_min_torque_Nm"]
        while t_set <= t_max - full_load_gap_Nm:
            n = n_set + p["noise_setpoint_speed_rpm"] * rng.standard_normal()
            t = t_set + p["noise_setpoint_torque_Nm"] * rng.standard_normal()
            th = float(em.throttle_pct(e, n, t, p["max_speed_rpm"])) + p["noise_throttle_pct"] * rng.standard_normal()
            measured(n, t, "map", float(np.clip(th, 0.5, throttle_max_pct)))
            t_set += step
        # full load: the throttle wide open, torque whatever the engine makes
        n = n_set + p["noise_setpoint_speed_rpm"] * rng.standard_normal()
        if n_set in derated:
            factor, th = derated[n_set]
            t = factor * float(max_torque_of(e, n))
            th = th + p["noise_throttle_pct"] * rng.standard_normal()
        else:
            t = float(max_torque_of(e, n))
            th = 100.0 - abs(p["noise_throttle_pct"] * rng.standard_normal())
        measured(n, t, "full_load", th)
    for n_set in p["map_speeds_rpm"]:
        n = n_set + p["noise_setpoint_speed_rpm"] * rng.standard_normal()
        measured(n, float(em.motoring_torque_Nm(e, n)), "motoring", 0.0)
    return pd.DataFrame(rows)


def gen_engine_spindown(p: dict, *, engine=None, rng=None) -> pd.DataFrame:
    """Ignition-off spin-down in park, J dω/dt = T_motoring(ω), with CAN torque
    (``engine`` and ``rng`` as in :func:`gen_engine_map`)."""
    rng = rng if rng is not None else seeded_rng(p["seed"], "engine_spindown")
    e = engine if engine is not None else engine_parameters(p)
    t, n = em.spindown(p["spindown_start_rpm"], p["total_inertia_kgm2"],
                       lambda x: em.motoring_torque_Nm(e, max(x, 0.0)), 1.0 / p["spindown_rate_Hz"])
    torque = em.motoring_torque_Nm(e, n) + p["noise_can_torque_Nm"] * rng.standard_normal(n.size)
    res = p["can_torque_resolution_Nm"]
    torque = np.minimum(np.round(torque / res) * res, -res)
    speed = np.maximum(n + p["noise_can_speed_rpm"] * rng.standard_normal(n.size), 0.0)
    return pd.DataFrame({"time_s": t, "speed_rpm": speed, "torque_Nm": torque})
