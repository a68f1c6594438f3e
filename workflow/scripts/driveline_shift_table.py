"""Rule driveline_shift_table: parts/shift_table.json and figures/shift_table.png."""

import logging

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.kit import load_kit  # noqa: E402
from pipeline.provenance import write_json, write_png, write_provenance  # noqa: E402
from pipeline.readers import read  # noqa: E402
from pipeline.shifts import shift_table  # noqa: E402
from pipeline.workflow import run


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    df, meta = read(kit, "shift_points")
    table, events = shift_table(df, kit.config.transmission.n_gears, file=meta["file"])
    for e in events:
        logging.info("%s: %s (%s)", e.action, e.what, e.reason)
    write_json(sm.output.part, {"shift_table": table})
    inputs = {"shift_points": meta["file"], "vehicle": str(kit.yaml_path)}
    write_provenance(sm.output.part, rule=sm.rule, function="pipeline.shifts.shift_table", inputs=inputs, events=events)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    cmap = plt.get_cmap("viridis")
    n = kit.config.transmission.n_gears
    for d, style in (("up", "-"), ("down", "--")):
        for g, c in table[d].items():
            to = int(g) + (1 if d == "up" else -1)
            ax.plot(c["vehicle_speed_mph"], c["pedal_pct"], style, marker="o", ms=3,
                    color=cmap((min(int(g), to) - 1) / max(n - 1, 1)), label=f"{g}→{to}")
    ax.set_xlabel("vehicle speed [mph]")
    ax.set_ylabel("pedal [%]")
    ax.set_title(f"{kit.config.name}: shift table (solid up, dashed down)")
    ax.legend(ncol=2, fontsize=7)
    ax.grid(alpha=0.3)
    write_png(sm.output.figure, fig)
    write_provenance(sm.output.figure, rule=sm.rule, function="workflow/scripts/driveline_shift_table.py",
                     inputs=inputs)


run(snakemake, main)  # noqa: F821
