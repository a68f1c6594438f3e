"""Rule targets: derived/<vehicle>/targets.csv, measured speed traces as the simulator's targets."""

from pipeline.kit.schema import load_kit
from pipeline.provenance import Event, write_provenance, write_text
from pipeline.derive.targets import kit_trace_targets, targets_csv, targets_table


def main(smk):
    kit = load_kit(smk.params.vehicle)
    targets, unmatched = kit_trace_targets(kit)
    write_text(smk.output.targets, targets_csv(targets_table(targets)))
    events = [Event("dropped", f"traces/{tid}.csv", "no test_weight and cycle for its test id in "
                    "fuel_meter.csv or accessory_load.csv; the schedule is followed") for tid in unmatched]
    write_provenance(smk.output.targets, rule="targets", function="pipeline.derive.targets.kit_trace_targets",
                     inputs={"traces": list(smk.input.traces), "vehicle_yaml": smk.input.vehicle_yaml},
                     params={"targets": {f"{tw}|{cyc}": tid for (tw, cyc), (tid, _, _) in sorted(targets.items())}},
                     events=events)
