"""A kit's own drive schedule, validated and cached beside the standard ones."""

from pipeline.kit.cycles import distance_mi, to_csv_text
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_provenance, write_text
from pipeline.kit.readers import read_cycle


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    df, meta = read_cycle(kit, smk.wildcards.cycle)
    write_text(smk.output.csv, to_csv_text(df))
    write_provenance(smk.output.csv, rule="kit_cycle", function="pipeline.kit.readers.read_cycle",
                     inputs={"schedule": smk.input.schedule},
                     params={"samples": len(df), "distance_mi": distance_mi(df["time_s"], df["speed_mph"])})
