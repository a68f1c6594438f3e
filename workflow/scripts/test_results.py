"""Validated, canonical copy of the kit's measured fuel economy (may be empty), each row with its role.

``role`` is ``calibration`` for a result the kit's calibration declaration
(``provenance.yaml``, ``calibration:``) says a parameter was fitted to, else
``validation``; ``fitted_parameters`` names the parameters (pipeline/kit/calibration.py).
"""

import pandas as pd

from pipeline.kit.calibration import assign_roles, provenance_path, read_calibration
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_provenance, write_text
from pipeline.kit.readers import SPECS, read


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    cols = [c.name for c in SPECS["test_results"].columns]
    if kit.has("test_results"):
        df, _ = read(kit, "test_results")
        inputs = {"test_results": kit.path("test_results")}
    else:
        df = pd.DataFrame(columns=cols)
        inputs = {}
    declaration = provenance_path(kit)
    fitted = read_calibration(declaration, kit)
    if declaration.is_file():
        inputs["provenance"] = declaration
    out = assign_roles(df[cols], fitted, declaration)
    write_text(smk.output.csv, out.to_csv(index=False, lineterminator="\n"))
    write_provenance(smk.output.csv, rule="test_results", function="pipeline.kit.calibration.assign_roles",
                     inputs=inputs, params={"present": kit.has("test_results"),
                                            "fitted_parameters": [f.parameter for f in fitted]})
