"""Rule driveline_line_pressure: parts/line_pressure.json and figures/line_pressure.png."""

from pipeline.derive import chain, figures
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_json, write_png, write_provenance
from pipeline.kit.readers import read


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    n_gears = kit.config.transmission.n_gears
    df, meta = read(kit, "line_pressure")
    n_bp = sm.params.breakpoints
    part, events = chain.line_pressure_piece(kit, df, n_bp, meta["file"])
    lp = part["line_pressure"]
    write_json(sm.output.part, part)
    inputs = {"line_pressure": meta["files"], "vehicle": str(kit.yaml_path)}
    write_provenance(sm.output.part, rule=sm.rule, function="pipeline.derive.line_pressure.line_pressure_fit",
                     inputs=inputs, params={"breakpoints": n_bp}, events=events)

    fig = figures.line_pressure_figure(df, lp, n_gears, kit.config.name)
    write_png(sm.output.figure, fig)
    write_provenance(sm.output.figure, rule=sm.rule, function="pipeline.derive.figures.line_pressure_figure",
                     inputs=inputs, params={"breakpoints": n_bp})
