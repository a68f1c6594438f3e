"""Rule engine_inertia: parts/inertia.json (spin-down fit, converter estimate) and figures/engine_spindown.png."""

import logging

import numpy as np

from pipeline.derive import chain, figures, inertia
from pipeline.kit import plausibility
from pipeline.kit.readers import read
from pipeline.kit.schema import load_kit
from pipeline.provenance import Event, write_json, write_png, write_provenance

log = logging.getLogger("engine_inertia")


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    df, meta = read(kit, "engine_spindown")
    inertia.check_spindown(df, meta["file"])
    end_rpm = smk.params.end_speed_rpm
    part, fit, tc_total = chain.inertia_piece(kit, df, end_rpm, meta["file"])
    entries = part["inertia"]
    tc = kit.config.torque_converter
    k = tc.inertia_k.value
    accepted = plausibility.check_inertia(kit, fit.inertia_kgm2, meta["file"])
    log.info("spin-down fit: %.4f kg m2 over %d samples (rms %.1f rpm); converter %.4f kg m2; engine %.4f kg m2",
             fit.inertia_kgm2, fit.n_points, fit.rms_error_rpm, tc_total, entries["engine_kgm2"])

    lines = df.index.to_numpy()
    events = []
    if fit.start_index > 0:
        events.append(Event("dropped", f"{meta['file']} lines {lines[0]}-{lines[fit.start_index - 1]}",
                            "before the peak speed: not part of the free spin-down",
                            {"n_rows": fit.start_index}))
    if fit.end_index < len(df) - 1:
        events.append(Event("dropped", f"{meta['file']} lines {lines[fit.end_index + 1]}-{lines[-1]}",
                            f"below {end_rpm:g} rpm: the fit matches the spin-down down to that speed only",
                            {"n_rows": len(df) - 1 - fit.end_index}))
    events.append(Event("estimated", "torque converter inertia",
                        f"from mass and diameter as J = k m r^2 with k = {k:g}, split {tc.impeller_share.value:.4g} "
                        "impeller / rest turbine",
                        {"mass_kg": tc.mass_kg.value, "diameter_m": tc.diameter_m.value, "k": k,
                         "tc_total_kgm2": tc_total}))
    events += accepted
    write_json(smk.output.part, part)
    inputs = {"engine_spindown": meta["files"], "vehicle": str(kit.yaml_path)}
    params = {"end_speed_rpm": end_rpm, "converter_k": k, "fit_start_line": int(lines[fit.start_index]),
              "fit_end_line": int(lines[fit.end_index]), "fit_rms_error_rpm": fit.rms_error_rpm,
              "fit_speed0_rpm": fit.speed0_rpm,
              "fit_n_points": fit.n_points}
    sources = {"torque_converter.mass_kg": tc.mass_kg.source, "torque_converter.diameter_m": tc.diameter_m.source,
               "torque_converter.impeller_share": tc.impeller_share.source,
               "torque_converter.inertia_k": tc.inertia_k.source}
    write_provenance(smk.output.part, rule=smk.rule, function="pipeline.derive.inertia.fit_spindown_inertia",
                     inputs=inputs, params=params, events=events, sources=sources)

    t = df["time_s"].to_numpy(float)
    n = df["speed_rpm"].to_numpy(float)
    q = df["torque_Nm"].to_numpy(float)
    w = slice(fit.start_index, fit.end_index + 1)
    sim = inertia.simulate_spindown(t[w], q[w], fit.inertia_kgm2, fit.speed0_rpm)
    fig = figures.spindown_figure(t, n, q, w, sim, fit.inertia_kgm2, end_rpm, kit.config.name)
    write_png(smk.output.figure, fig)
    write_provenance(smk.output.figure, rule=smk.rule, function="pipeline.derive.figures.spindown_figure",
                     inputs=inputs, params={"inertia_kgm2": fit.inertia_kgm2, "rms_error_rpm": fit.rms_error_rpm,
                                            "max_abs_error_rpm": float(np.max(np.abs(sim - n[w])))})
