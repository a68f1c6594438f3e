"""Obtain one EPA schedule (download or mirror), check it, cache it.

The mirror folder comes from the config, not from params: the source is not a rerun trigger (see
workflow/rules/cycles.smk), since the content is checked against EPA's figures either way.
"""

from pipeline.kit.cycles import SCHEDULES, obtain, to_csv_text
from pipeline.provenance import write_provenance, write_text


def main(smk):
    name = smk.wildcards.cycle
    mirror = smk.config.get("cycles_mirror")
    df, origin = obtain(name, mirror, smk.params.timeout_s)
    write_text(smk.output.csv, to_csv_text(df))
    inputs = {"mirrored": [origin["location"]]} if origin["kind"] == "mirror" else {}
    write_provenance(smk.output.csv, rule="cycle", function="pipeline.kit.cycles.obtain", inputs=inputs,
                     params={"mirror": mirror, "epa_url": SCHEDULES[name].url},
                     sources={"schedule": origin})
